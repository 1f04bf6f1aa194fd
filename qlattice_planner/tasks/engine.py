"""Run a study's tasks: in this process, or on Dask distributed; results in task order.

**Why Dask distributed** (not Ray): its wheels are pure Python (dask 1.5 MB +
distributed 1.0 MB against Ray's ~70 MB with a C++ core), a local cluster of worker
processes starts in about a second on a laptop, a worker is an ordinary Python
process in which numpy and Qiskit Aer run as they do here, and the same code joins
a lab's cluster by the scheduler's address (``dask scheduler`` / ``dask worker``,
or a batch system through dask-jobqueue). A worker that dies has its tasks run
again elsewhere by the scheduler (up to ``distributed.scheduler.allowed-failures``
times); since results are recorded by key, none is recorded twice.

Each worker process runs one task at a time with ``threads_per_worker`` Aer threads
(``QLATTICE_AER_THREADS``, read by :mod:`qlattice_planner.backends.aer_settings`),
so workers x threads never exceed the cores.
"""

from __future__ import annotations

import os
import sys
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

from ..params.environment import AER_THREADS_ENV
from .checkpoint import Checkpoint
from .spec import Codec, Task

R = TypeVar("R")


def default_workers() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


@dataclass(frozen=True)
class EngineOptions:
    """Where and how a study runs.

    Attributes
    ----------
    workers : int or None
        Worker processes of a local cluster; None: the cores; 1: in this process,
        no engine started.
    cluster : str or None
        Address of an existing Dask scheduler (``tcp://host:8786``) to run on instead.
    threads_per_worker : int or None
        Aer threads per worker; None: cores // workers (at least 1).
    progress : bool
        A progress bar on stderr (only when it is a terminal).
    label : str
        The bar's label.
    """

    workers: int | None = None
    cluster: str | None = None
    threads_per_worker: int | None = None
    progress: bool = True
    label: str = "tasks"

    @property
    def n_workers(self) -> int:
        return self.workers if self.workers is not None else default_workers()

    @property
    def threads(self) -> int:
        if self.threads_per_worker is not None:
            return self.threads_per_worker
        return max(1, default_workers() // self.n_workers)

    def __post_init__(self) -> None:
        if self.workers is not None and self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers}")
        if self.threads_per_worker is not None and self.threads_per_worker < 1:
            raise ValueError(f"threads_per_worker must be >= 1, got {self.threads_per_worker}")


class _Progress:
    """done/total with an ETA, one tqdm bar on stderr when it is a terminal."""

    def __init__(self, total: int, done: int, options: EngineOptions) -> None:
        self.bar = None
        if options.progress and sys.stderr.isatty():
            from tqdm import tqdm
            self.bar = tqdm(total=total, initial=done, unit="task", desc=options.label,
                            file=sys.stderr, dynamic_ncols=True, leave=False)

    def update(self, key: str) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(key, refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


class TaskEngine:
    """Runs batches of tasks on one engine kept for the whole study.

    A study whose later tasks depend on earlier results (a threshold search in rounds)
    calls :meth:`run` once per round; the local cluster, if any, starts at the first
    batch that has work and stops at :meth:`close` (or the end of a ``with`` block), so
    its workers keep what they built (oracles, tables) across rounds.
    """

    def __init__(self, options: EngineOptions | None = None,
                 checkpoint: Checkpoint | None = None) -> None:
        self.options = options or EngineOptions()
        self.checkpoint = checkpoint
        self._client: Any = None
        self._cluster: Any = None
        self._noted = False

    def __enter__(self) -> TaskEngine:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def in_process(self) -> bool:
        """One worker: asked for, or the default when Dask distributed is not installed
        (then said once on stderr; an explicit ``workers`` > 1 needs it and says so)."""
        options = self.options
        if options.cluster is None and options.n_workers == 1:
            return True
        if options.cluster is None and options.workers is None and not _have_distributed():
            if not self._noted:
                print("tasks: Dask distributed is not installed, so the tasks run in this "
                      "process (pip install 'qlattice_planner[distributed]' for workers)",
                      file=sys.stderr)
                self._noted = True
            return True
        return False

    def run(self, tasks: Sequence[Task[R]], codec: Codec[R],
            on_result: Callable[[Task[R], R], None] | None = None) -> list[R]:
        """Every task's result, in task order (see :func:`run_tasks`)."""
        options, checkpoint = self.options, self.checkpoint
        keys = [t.key for t in tasks]
        if len(set(keys)) != len(keys):
            raise ValueError("task keys must be unique within a study")
        encoded: dict[str, Any] = dict(checkpoint.done) if checkpoint is not None else {}
        todo = [t for t in tasks if t.key not in encoded]
        progress = _Progress(len(tasks), len(tasks) - len(todo), options)

        def finished(task: Task[R], result: R) -> None:
            value = codec.encode(result)
            if checkpoint is not None:
                checkpoint.record(task.key, value)
            encoded[task.key] = value
            progress.update(task.key)
            if on_result is not None:
                on_result(task, codec.decode(value))

        try:
            if todo and self.in_process:
                _run_here(todo, finished, options)
            elif todo:
                self._run_on_dask(todo, finished)
        finally:
            progress.close()
        return [codec.decode(encoded[t.key]) for t in tasks]

    def _connect(self) -> Any:
        if self._client is not None:
            return self._client
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise RuntimeError("more than one worker needs Dask distributed: pip install "
                               "'qlattice_planner[distributed]' (or --workers 1)") from None
        options = self.options
        if options.cluster is not None:
            self._client = Client(options.cluster)
        else:
            env = {AER_THREADS_ENV: str(options.threads), "OMP_NUM_THREADS": str(options.threads),
                   "OPENBLAS_NUM_THREADS": str(options.threads)}
            self._cluster = LocalCluster(n_workers=options.n_workers, threads_per_worker=1,
                                         processes=True, dashboard_address=None, env=env,
                                         silence_logs=40)
            self._client = Client(self._cluster)
        return self._client

    def _run_on_dask(self, tasks: Sequence[Task[R]],
                     finished: Callable[[Task[R], R], None]) -> None:
        """On the cluster; results handed to ``finished`` in completion order (the caller
        orders them)."""
        from distributed import as_completed
        client = self._connect()
        token = uuid.uuid4().hex[:8]
        futures = {client.submit(_call, task, key=f"{task.key}#{token}", pure=False): task
                   for task in tasks}
        for future in as_completed(futures):
            finished(futures[future], future.result())

    def close(self) -> None:
        """Stop the local cluster (if one was started) and disconnect."""
        if self._client is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None


def run_tasks(tasks: Sequence[Task[R]], codec: Codec[R],
              options: EngineOptions | None = None,
              checkpoint: Checkpoint | None = None,
              on_result: Callable[[Task[R], R], None] | None = None) -> list[R]:
    """Every task's result, in task order.

    Tasks already in ``checkpoint`` are not run again; every new result is recorded
    there (fsynced) as it arrives. Results always pass through the codec, those run
    now as those read back, so a resumed run returns exactly what an uninterrupted
    one does. A task that raises stops the study with its key in the message.
    """
    with TaskEngine(options, checkpoint) as engine:
        return engine.run(tasks, codec, on_result)


def _run_here(tasks: Sequence[Task[R]], finished: Callable[[Task[R], R], None],
              options: EngineOptions) -> None:
    """One worker: this process, in task order, no engine started."""
    saved = os.environ.get(AER_THREADS_ENV)
    if options.threads_per_worker is not None:
        os.environ[AER_THREADS_ENV] = str(options.threads_per_worker)
    try:
        for task in tasks:
            finished(task, _call(task))
    finally:
        if options.threads_per_worker is not None:
            if saved is None:
                os.environ.pop(AER_THREADS_ENV, None)
            else:
                os.environ[AER_THREADS_ENV] = saved


def _have_distributed() -> bool:
    import importlib.util
    return importlib.util.find_spec("distributed") is not None


def _call(task: Task[R]) -> R:
    try:
        return task.run()
    except Exception as exc:
        raise RuntimeError(f"task {task.key} failed: {exc!r}") from exc


__all__ = ["EngineOptions", "TaskEngine", "default_workers", "run_tasks"]
