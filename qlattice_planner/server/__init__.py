"""The ROS-free planning service the node drives: jobs, the worker process, the status.

- :mod:`.job`         what one request asks (:class:`PlanJob`), what it answers
                      (:class:`JobResult`, typed), and :func:`run_job`, which plans it
- :mod:`.worker`      :class:`PlannerWorker`: a warm, reusable planning process with a
                      memory limit, that is cancelled, killed at a deadline and restarted
- :mod:`.mapstore`    the current map and its lattice grid, built off the caller's thread
- :mod:`.dispatcher`  latest wins, exactly one :class:`Outcome` per request
- :mod:`.status`      the status document of an answered request

May import: results, params, lattice, maps, scenario, classical, quantum, noise, backends,
    planning, mapplan
"""

from .job import JobResult, PlanJob, run_job
from .worker import PlannerWorker, WorkerState

__all__ = ["JobResult", "PlanJob", "PlannerWorker", "WorkerState", "run_job"]
