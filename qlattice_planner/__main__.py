"""``python -m qlattice_planner`` is the ``qlattice-plan`` command."""

from .cli import main

raise SystemExit(main())
