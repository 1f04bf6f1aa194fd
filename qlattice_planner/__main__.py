"""``python -m qlattice_planner`` is the ``qlattice-plan`` command."""

from .cli import main

if __name__ == "__main__":  # a study's worker processes are spawned and import this module
    raise SystemExit(main())
