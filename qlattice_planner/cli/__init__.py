"""``qlattice-plan``, the command line of the ROS-free core.

- :mod:`.main`         the entry point, the parser and the one-line errors
- :mod:`.args`         argument types and the options made from the parameter declarations
- :mod:`.output`       JSON output, the accounting lines, :class:`UsageError`
- :mod:`.config`       the PlannerConfig of the plan and sweep options
- :mod:`.scenario`     solutions, astar, plan, sweep, resources, verify
- :mod:`.map_plan`     ``plan --map``: whole-map plans
- :mod:`.noise_sweep`  ``noise-sweep``
- :mod:`.advantage`    ``advantage``: Grover vs classical search in oracle calls and time
- :mod:`.commonroad`   ``commonroad``: CommonRoad scenario XML in, checked solution out
- :mod:`.tasks`        ``--workers``, ``--cluster``, ``--checkpoint`` of the studies

May import: results, params, lattice, maps, scenario, classical, quantum, noise, backends,
    planning, mapplan, studies, plots, tasks, vehicle, commonroad
"""

from .main import build_parser, main

__all__ = ["build_parser", "main"]
