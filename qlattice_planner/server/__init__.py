"""The ROS-free planning service the node drives: jobs, the worker process, the status.

- :mod:`.job`         what one request asks (:class:`PlanJob`), what it answers
                      (:class:`JobResult`, typed), and :func:`run_job`, which plans it
- :mod:`.process`     :class:`PlanningProcess`: one warm planning process, its memory
                      limit, its stderr, and why it died
- :mod:`.worker`      :class:`PlannerWorker`: the pool; a stopped job stops inside its
                      process (a stop token), which then serves the next one
- :mod:`.mapstore`    the current map and its lattice grid, built off the caller's thread
- :mod:`.request`     :class:`PlanRequest`: one request from the node, built complete, and
                      the :class:`PlannerSettings` the node passes to the dispatcher
- :mod:`.dispatcher`  latest wins, exactly one :class:`Outcome` per request
- :mod:`.status`      the status document of an answered request
- :mod:`.windows`     planning windows of big maps kept by content (per-grid caches hit)

May import: results, params, lattice, maps, scenario, classical, quantum, noise, backends,
    planning, mapplan
"""

from .job import JobResult, PlanJob, PlannerKind, run_job
from .process import PlanningProcess, ProcessState
from .worker import PlannerWorker

__all__ = ["JobResult", "PlanJob", "PlannerKind", "PlannerWorker", "PlanningProcess",
           "ProcessState", "run_job"]
