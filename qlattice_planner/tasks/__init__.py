"""One task layer for every study: independent tasks, typed results, resumable, any engine.

A study (a noise sweep, a benchmark's pair loop, an advantage curve) is a list of
:class:`Task` s, each a pure function of its arguments (a seed among them) that returns
a typed result. :func:`run_tasks` runs them in this process (one worker) or on a Dask
cluster (a local one of N worker processes, or an existing scheduler), writes each
result to an append-only checkpoint as it arrives, and returns the results **in task
order**, so the output is identical for 1, 2 or N workers and any completion order.

- :mod:`.spec`        :class:`Task`, :class:`Codec` (a result to JSON and back) and
                      :func:`task_seed` (a task's seed from the study's and its key)
- :mod:`.checkpoint`  the JSON-lines checkpoint: header with the study's arguments, one
                      line per finished task, fsynced; resume and refusal of other arguments
- :mod:`.engine`      :func:`run_tasks` and :class:`TaskEngine` (one engine for several
                      batches): in-process or Dask distributed, progress, threads

May import: results, params
"""

from .checkpoint import Checkpoint, CheckpointError
from .engine import EngineOptions, TaskEngine, default_workers, run_tasks
from .spec import Codec, Task, task_seed

__all__ = ["Checkpoint", "CheckpointError", "Codec", "EngineOptions", "Task", "TaskEngine",
           "default_workers", "run_tasks", "task_seed"]
