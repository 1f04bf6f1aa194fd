"""Iteration policies and the planning loop over any backend."""

from .config import BACKENDS, IterationPolicy, PlannerConfig
from .planner import (PlanResult, PlanStatus, Sample, bbht_bound, check_counts,
                      optimal_iterations, plan)

__all__ = ["BACKENDS", "IterationPolicy", "PlanResult", "PlanStatus", "PlannerConfig", "Sample",
           "bbht_bound", "check_counts", "optimal_iterations", "plan"]
