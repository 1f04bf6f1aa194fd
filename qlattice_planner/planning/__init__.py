"""Grover planning of one scenario: settings, iteration policies and the planning loop.

- :mod:`.config`   :class:`PlannerConfig` (checked by the parameter declarations)
- :mod:`.bbht`     optimal iteration counts and BBHT's schedule
- :mod:`.result`   :class:`PlanResult`, :class:`Sample`
- :mod:`.planner`  :func:`plan`: sample, check classically, retry, per policy

May import: results, params, lattice, scenario, classical, quantum, noise, backends
"""

from ..params import IterationPolicy
from .bbht import bbht_bound, optimal_iterations
from .config import BACKENDS, PlannerConfig
from .planner import check_counts, plan
from .result import PlanResult, Sample

__all__ = ["BACKENDS", "IterationPolicy", "PlanResult", "PlannerConfig", "Sample",
           "bbht_bound", "check_counts", "optimal_iterations", "plan"]
