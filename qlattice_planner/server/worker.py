"""The planning worker: warm planning processes that the node stops, not kills.

A gate-level simulation holds the GIL and cannot be interrupted, so planning
never runs in the node's process. :class:`PlannerWorker` keeps :data:`POOL_SIZE`
:class:`~.process.PlanningProcess` es from a ``forkserver`` (fresh interpreters
that imported Qiskit and Aer once, never forks of the node with its DDS
threads). A keeper thread

- reads the ``ready`` reports of starting processes and starts a replacement
  for every process that died or was killed, in the background;
- notices an idle process that died (``kill -9``, the OOM killer) and replaces it
  before the next request needs it;
- sends the current map's grid to idle processes ahead of the next job;
- watches processes that were told to stop (STOPPING): one serves again as soon as
  its stopped job's answer arrives; one that does not stop within
  :data:`STOP_GRACE_S` is killed (the last resort) and replaced.

**A timeout never costs the next goal.** :meth:`PlannerWorker.run` (the
dispatcher thread) blocks for one job. At the job's deadline, or when ``abort()``
turns true (superseded, cancelled, drained, re-planned), it sets the process's
stop token (a shared ``multiprocessing.Value`` that the plan's ``should_stop``
callables poll between stages and Grover rounds) and answers at once; the
process stops in the background and serves the next job, warm and holding the
map. A request waiting for a free process honours ``abort()`` and its deadline
while it waits. Nothing here touches ROS.
"""

from __future__ import annotations

import multiprocessing
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from ..maps.lattice_builder import LatticeGrid
from ..results import ErrorCode, PlanningError
from .job import JobResult, PlanJob
from .process import PlanningProcess, ProcessState

#: Planning processes kept: one plans, the others wait warm.
POOL_SIZE = 2
#: Seconds a stopped job may take to end in its process before the process is killed (the
#: stages poll the stop token every few ms of CPU; this covers a loaded machine and one
#: uninterruptible simulator call).
STOP_GRACE_S = 2.0
#: Seconds past the deadline the job's own answer is awaited (the plan's own time check
#: fires :data:`~.dispatcher.PLAN_MARGIN_S` before the deadline and says where the time went).
ANSWER_GRACE_S = 0.05
#: Seconds to wait for a process to import, warm up and report ready (no deadline given).
START_TIMEOUT_S = 120.0
#: Modules the forkserver imports once, so that every process starts warm.
PRELOAD = ["qlattice_planner.server.job", "qlattice_planner.backends.aer", "qiskit_aer",
           "qlattice_planner.mapplan.astar", "scipy.sparse.csgraph", "scipy.ndimage"]
#: Poll interval of the parent while a job runs, and of the keeper (s).
POLL_S = 0.01
KEEPER_POLL_S = 0.05


class WorkerError(PlanningError, RuntimeError):
    """A job ended without a result from a process; ``code`` is the status to answer."""


class _DiedIdleError(WorkerError):
    """The process died before it took the job (it was dying while idle): retried."""


@dataclass
class RunInfo:
    """Where one job's time went before and around the planning process (s); filled in by
    :meth:`PlannerWorker.run` for the caller's own request (never shared between requests)."""

    pid: int | None = None
    wait_process_s: float = 0.0
    send_map_s: float = 0.0
    run_s: float = 0.0


class PlannerWorker:
    """The pool of planning processes (see the module docstring).

    Parameters
    ----------
    memory_limit_mb : float
        Address space each process may use beyond its warmed-up size (0: no limit).
    on_event : callable, optional
        Receives one line per process event (ready, died idle, replaced) for the log.
    """

    def __init__(self, memory_limit_mb: float = 0.0,
                 on_event: Callable[[str], None] | None = None) -> None:
        self._ctx = multiprocessing.get_context("forkserver")
        self._ctx.set_forkserver_preload(PRELOAD)
        self.memory_limit_mb = float(memory_limit_mb)
        self._on_event = on_event or (lambda line: None)
        self._lock = threading.Condition()
        self._procs: list[PlanningProcess] = []
        self._map: tuple[int, LatticeGrid] | None = None
        self._stopping = False
        self._keeper: threading.Thread | None = None
        self.restarts = 0
        self.stopped_in_place = 0   #: jobs stopped by their token, the process kept
        self.killed_after_grace = 0   #: processes killed because a stopped job went on

    # ------------------------------------------------------------------ the pool

    def start(self) -> None:
        """Start the processes and the keeper (returns at once; :meth:`wait_ready` waits)."""
        with self._lock:
            if self._keeper is not None:
                return
            self._stopping = False
            self._fill()
            self._keeper = threading.Thread(target=self._keep, name="qlattice-worker-keeper",
                                            daemon=True)
            self._keeper.start()

    def _fill(self) -> None:
        """Start processes until the pool is full (lock held)."""
        while len(self._procs) < POOL_SIZE and not self._stopping:
            self._procs.append(PlanningProcess(self._ctx, self.memory_limit_mb))

    def _keep(self) -> None:
        while True:
            with self._lock:
                if self._stopping:
                    return
                for p in list(self._procs):
                    self._watch(p)
                self._fill()
                self._lock.notify_all()
                idle = [p for p in self._procs if p.state is ProcessState.READY]
                todo = self._map
                stopping = any(p.state is ProcessState.STOPPING for p in self._procs)
            for p in idle:  # the next job's map, ahead of it (outside the pool lock)
                if todo is not None and p.sent_version != todo[0] and p.lock.acquire(blocking=False):
                    try:
                        if p.state is ProcessState.READY and p.alive():
                            self._send_map(p, todo)
                    finally:
                        p.lock.release()
            time.sleep(POLL_S if stopping else KEEPER_POLL_S)

    def _watch(self, p: PlanningProcess) -> None:
        """Ready reports and idle deaths of one process (lock held)."""
        if p.state is ProcessState.STARTING and p.poll_ready():
            self._on_event(f"planning process {p.pid} ready "
                           f"({time.monotonic() - p.started_at:.1f} s to start and warm up)")
        if p.state is ProcessState.BUSY:
            return   # run() owns it
        if p.state is ProcessState.STOPPING and p.alive():
            self._watch_stopping(p)
        if p.state is ProcessState.DEAD or not p.alive():
            if not (p.killed_by_us or p.reported):
                death = p.death()
                self._on_event(f"planning process {p.pid} {death.reason} while idle; a new "
                               "one is started")
            self._procs.remove(p)
            self.restarts += 1

    def _watch_stopping(self, p: PlanningProcess) -> None:
        """A process told to stop: READY once its job's answer came, killed after the grace."""
        if not p.lock.acquire(blocking=False):
            return
        try:
            if p.drain_stopped():
                p.state, p.stop_by = ProcessState.READY, None
                self.stopped_in_place += 1
                return
        finally:
            p.lock.release()
        if p.stop_by is not None and time.monotonic() > p.stop_by:
            self._on_event(f"planning process {p.pid} did not stop request "
                           f"{p.stopping_request} within {STOP_GRACE_S:g} s: killed, a new one "
                           "is started")
            self.killed_after_grace += 1
            p.kill()

    def _stop_in_background(self, p: PlanningProcess, request_id: int) -> None:
        """Set the stop token; the keeper takes the process back once the job has stopped."""
        p.request_stop(request_id)
        with self._lock:
            p.stopping_request = request_id
            p.stop_by = time.monotonic() + STOP_GRACE_S
            p.state = ProcessState.STOPPING
            self._lock.notify_all()

    def wait_ready(self, timeout_s: float = START_TIMEOUT_S,
                   abort: Callable[[], bool] = lambda: False) -> bool:
        """True once a process is ready; False at the timeout or once ``abort()`` is true."""
        self.start()
        end = time.monotonic() + timeout_s
        with self._lock:
            while not any(p.state is ProcessState.READY for p in self._procs):
                left = end - time.monotonic()
                if left <= 0 or self._stopping or abort():
                    return False
                self._lock.wait(min(left, KEEPER_POLL_S))
        return True

    @property
    def info(self) -> dict:
        """The ready report of a ready process (pid, base and limit of its address space)."""
        with self._lock:
            ready = [p for p in self._procs if p.state is ProcessState.READY]
            return dict(ready[0].info) if ready else {}

    @property
    def pids(self) -> list[int]:
        with self._lock:
            return [p.pid for p in self._procs if p.pid is not None]

    def forkserver_pid(self) -> int | None:
        """The forkserver's pid once it runs (multiprocessing keeps it privately)."""
        from multiprocessing import forkserver
        return getattr(forkserver._forkserver, "_forkserver_pid", None)

    def rss_mb(self) -> dict[int, float]:
        with self._lock:
            return {p.pid: p.rss_mb() for p in self._procs if p.pid is not None}

    def close(self) -> None:
        """Stop the keeper and every process."""
        with self._lock:
            self._stopping = True
            procs, self._procs = list(self._procs), []
            keeper, self._keeper = self._keeper, None
            self._lock.notify_all()
        if keeper is not None and keeper is not threading.current_thread():
            keeper.join(timeout=5.0)
        for p in procs:
            p.stop()

    def kill(self) -> None:
        """Kill every process now (the keeper starts new ones)."""
        with self._lock:
            procs = list(self._procs)
        for p in procs:
            p.kill()

    # ------------------------------------------------------------------ settings

    def set_map(self, version: int, grid: LatticeGrid) -> None:
        """The lattice grid of a map version; idle processes get it ahead of the next job."""
        with self._lock:
            self._map = (version, grid)

    def clear_map(self) -> None:
        """Drop the held grid (processes keep theirs until the next map replaces it)."""
        with self._lock:
            self._map = None

    def set_memory_limit(self, memory_limit_mb: float) -> None:
        """A new limit applies to every process at once (prlimit), no restart."""
        with self._lock:
            if float(memory_limit_mb) == self.memory_limit_mb:
                return
            self.memory_limit_mb = float(memory_limit_mb)
            procs = list(self._procs)
        for p in procs:
            if p.state is not ProcessState.STARTING:
                p.apply_memory_limit(memory_limit_mb)
            else:
                p.memory_limit_mb = float(memory_limit_mb)

    # ------------------------------------------------------------------ jobs

    def _send_map(self, p: PlanningProcess, todo: tuple[int, LatticeGrid]) -> None:
        try:
            p.conn.send(("map", todo[0], todo[1]))
            p.sent_version = todo[0]
        except (BrokenPipeError, OSError):
            pass

    def _take(self, map_version: int, deadline: float | None,
              abort: Callable[[], bool]) -> PlanningProcess:
        """A ready process (one holding the map version first), marked busy; TIMEOUT at the
        deadline and CANCELED on ``abort()`` while waiting for one."""
        end = deadline if deadline is not None else time.monotonic() + START_TIMEOUT_S
        self.start()
        with self._lock:
            while True:
                ready = [p for p in self._procs if p.state is ProcessState.READY and p.alive()]
                if ready:
                    ready.sort(key=lambda p: p.sent_version != map_version)
                    chosen = ready[0]
                    chosen.state = ProcessState.BUSY
                    return chosen
                if abort():
                    raise WorkerError(ErrorCode.CANCELED, "canceled while waiting for a "
                                      "planning process")
                left = end - time.monotonic()
                if left <= 0 or self._stopping:
                    raise WorkerError(ErrorCode.TIMEOUT if deadline is not None else
                                      ErrorCode.UNKNOWN,
                                      f"no planning process was ready ({self.census()})")
                self._lock.wait(min(left, POLL_S))

    def census(self) -> str:
        """How many processes start, stop a previous request and plan, in words."""
        with self._lock:   # re-entrant: also called with it held
            states = [p.state for p in self._procs]
        return (f"{states.count(ProcessState.STARTING)} starting, "
                f"{states.count(ProcessState.STOPPING)} stopping a previous request, "
                f"{states.count(ProcessState.BUSY)} busy")

    def run(self, job: PlanJob, deadline: float | None,
            abort: Callable[[], bool] = lambda: False, times: RunInfo | None = None) -> JobResult:
        """Run one job; blocks until its result, its deadline (``time.monotonic()``) or
        ``abort()`` turning true. ``times`` (the caller's own) says where the time went.

        Raises
        ------
        WorkerError
            TIMEOUT at the deadline, CANCELED on abort (the process is told to stop and
            serves again once it has; the answer does not wait for it), QUBIT_BUDGET (its
            memory limit) / UNKNOWN when the process died; the message says why.
        """
        times = times if times is not None else RunInfo()
        with self._lock:
            todo = self._map
        if todo is None or todo[0] != job.map_version:
            raise WorkerError(ErrorCode.UNKNOWN, f"map version {job.map_version} was never given")
        for _ in range(POOL_SIZE + 1):
            try:
                return self._run_once(job, deadline, abort, todo, times)
            except _DiedIdleError as exc:
                self._on_event(exc.message)
        raise WorkerError(ErrorCode.UNKNOWN, "every planning process died before it took the job")

    def _run_once(self, job: PlanJob, deadline: float | None, abort: Callable[[], bool],
                  todo: tuple[int, LatticeGrid], times: RunInfo) -> JobResult:
        t0 = time.monotonic()
        p = self._take(job.map_version, deadline, abort)
        t1 = time.monotonic()
        times.pid, times.wait_process_s = p.pid, times.wait_process_s + (t1 - t0)
        try:
            with p.lock:
                if p.sent_version != job.map_version:
                    self._send_map(p, todo)
                t2 = time.monotonic()
                times.send_map_s += t2 - t1
                p.cancel.value = -1
                try:
                    p.conn.send(("job", job))
                except (BrokenPipeError, OSError):
                    death = p.death()
                    p.reported = True
                    raise _DiedIdleError(death.code, f"planning process {p.pid} {death.reason} while "
                                    f"idle; request {job.request_id} goes to another one") from None
                try:
                    return self._wait(p, job, deadline, abort)
                finally:
                    times.run_s += time.monotonic() - t2
        finally:
            with self._lock:
                if p.state is ProcessState.BUSY:
                    p.state = ProcessState.READY
                self._lock.notify_all()

    def _wait(self, p: PlanningProcess, job: PlanJob, deadline: float | None,
              abort: Callable[[], bool]) -> JobResult:
        started = told_to_stop = False
        while True:
            try:
                if p.conn.poll(POLL_S):
                    kind, result = p.conn.recv()
                    if kind == "started":
                        started = True
                        continue
                    if told_to_stop and result.code is ErrorCode.CANCELED:
                        with self._lock:
                            self.stopped_in_place += 1
                        raise WorkerError(ErrorCode.TIMEOUT, f"the planning process {p.pid} "
                                          "stopped the plan at the deadline")
                    return result
            except (EOFError, OSError):
                pass
            if not p.alive():
                if not started:
                    death = p.death()
                    p.reported = True
                    raise _DiedIdleError(death.code, f"planning process {p.pid} {death.reason} while "
                                    f"idle; request {job.request_id} goes to another one")
                raise self._died(p, job)
            now = time.monotonic()
            if deadline is not None and now >= deadline and not told_to_stop:
                p.request_stop(job.request_id)
                told_to_stop = True
            if deadline is not None and now >= deadline + ANSWER_GRACE_S:
                self._stop_in_background(p, job.request_id)
                raise WorkerError(ErrorCode.TIMEOUT, f"the planning process {p.pid} was told to "
                                  "stop at the deadline and serves the next request once it has")
            if abort():
                self._stop_in_background(p, job.request_id)
                raise WorkerError(ErrorCode.CANCELED, "canceled (the planning process "
                                  f"{p.pid} stops the plan in the background)")

    def _died(self, p: PlanningProcess, job: PlanJob) -> WorkerError:
        death = p.death()
        p.reported = True
        return WorkerError(death.code, f"the planning process {p.pid} {death.reason} while "
                           f"planning request {job.request_id}; a warm spare took over")
