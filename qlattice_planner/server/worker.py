"""The planning worker: a separate, warm, reusable process that the node can kill.

A gate-level simulation holds the GIL and cannot be interrupted, so planning
never runs in the node's process. :class:`PlannerWorker` starts one process
from a ``forkserver`` (a fresh interpreter that imported Qiskit and Aer once,
never a fork of the node with its DDS threads), warms it up with a tiny plan,
limits its address space (``RLIMIT_AS``: the warmed-up size plus
``max_memory_mb``) and then runs one :class:`~.job.PlanJob` at a time:

- the job's map version is sent first when the worker does not hold it yet;
- a cancel sets a shared flag that the plan polls between Grover rounds; a
  worker that does not answer within :data:`CANCEL_GRACE_S` is killed;
- at the job's deadline the worker is killed (SIGKILL) and restarted;
- a worker that dies (a C++ allocation failure aborts it, say) is reported with
  its exit signal and restarted on the next job.

The caller (the node's dispatcher thread) blocks in :meth:`PlannerWorker.run`;
nothing here touches ROS.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Callable
from enum import Enum
from functools import partial
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess

from ..maps.lattice_builder import LatticeGrid
from ..results import ErrorCode
from .job import JobResult, PlanJob

#: Seconds a cancelled job may take to notice the flag before its worker is killed.
CANCEL_GRACE_S = 0.3
#: Seconds to wait for a new worker to import, warm up and report ready.
START_TIMEOUT_S = 120.0
#: Modules the forkserver imports once, so that every worker starts warm.
PRELOAD = ["qlattice_planner.server.job", "qlattice_planner.backends.aer", "qiskit_aer",
           "qlattice_planner.mapplan.astar", "scipy.sparse.csgraph", "scipy.ndimage"]
#: Poll interval of the parent while a job runs (s).
POLL_S = 0.01


class WorkerState(str, Enum):
    STOPPED = "stopped"
    STARTING = "starting"
    READY = "ready"
    BUSY = "busy"


class WorkerError(RuntimeError):
    """A job ended without a result from the worker; ``code`` is the status to answer."""

    def __init__(self, code: ErrorCode, message: str) -> None:
        super().__init__(message)
        self.code = code
        self.message = message


def _vm_size_mb() -> float:
    """This process's virtual memory size (VmSize), MB; 0 when unknown."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmSize:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return 0.0


def _warm_up() -> None:
    """Plan a tiny problem once so the first job does not pay for imports and caches."""
    import numpy as np

    from ..lattice import Configuration, Lattice, MotionPrimitive, PrimitiveSet
    from ..planning import PlannerConfig, plan
    from ..scenario import Goal, Scenario
    prims = PrimitiveSet(("default",), ((MotionPrimitive(1, 0, 0, 0, ((1, 0),), 1.0),),))
    scenario = Scenario(Lattice(2, 1), prims, Configuration(0, 0, 0), (Goal(1, 0),), 1,
                        np.zeros((1, 2), dtype=bool), "warm-up")
    for backend in ("aer-statevector", "ideal"):
        plan(scenario, PlannerConfig(backend=backend, device="CPU", seed=0))


def _worker_main(conn, cancel, memory_limit_mb: float) -> None:
    """The worker process: warm up, limit memory, then answer jobs until told to stop."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the node stops its worker itself
    from .job import run_job
    info: dict = {"pid": os.getpid()}
    try:
        _warm_up()
    except Exception as exc:  # answered by every job instead of a hang
        info["warm_up_error"] = repr(exc)
    base = _vm_size_mb()
    info["base_vm_mb"] = base
    if memory_limit_mb > 0 and base > 0:
        import resource
        limit = int((base + memory_limit_mb) * (1 << 20))
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        info["limit_vm_mb"] = base + memory_limit_mb
    conn.send(("ready", info))
    grid, version, refused = None, None, None
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        except MemoryError:  # a map larger than the memory limit: jobs on it are refused
            grid, version, refused = None, None, "the map's lattice grid alone"
            continue
        if msg[0] == "stop":
            return
        if msg[0] == "map":
            version, grid, refused = msg[1], msg[2], None
            continue
        job: PlanJob = msg[1]
        if refused is not None:
            result = JobResult(job.request_id, job.map_version, job.settings_version,
                               ErrorCode.QUBIT_BUDGET, f"{refused} exceeds the planning process's memory "
                               f"limit (max_memory_mb = {memory_limit_mb:g})")
        elif grid is None or version != job.map_version:
            result = JobResult(job.request_id, job.map_version, job.settings_version, ErrorCode.UNKNOWN,
                               f"the worker holds map version {version}, not {job.map_version}")
        else:
            result = run_job(grid, job, partial(_is_canceled, cancel, job.request_id))
        try:
            conn.send(("result", result))
        except (BrokenPipeError, OSError):
            return


def _is_canceled(cancel, request_id: int) -> bool:
    """True once the parent set the shared cancel flag to this request."""
    return bool(cancel.value == request_id)


def describe_exit(exitcode: int | None) -> str:
    if exitcode is None:
        return "is still running"
    if exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = str(-exitcode)
        return f"was killed by {name}"
    return f"exited with status {exitcode}"


class PlannerWorker:
    """One planning process at a time (see the module docstring).

    Parameters
    ----------
    memory_limit_mb : float
        Address space the worker may use beyond its warmed-up size (0: no limit).
    """

    def __init__(self, memory_limit_mb: float = 0.0) -> None:
        self._ctx = multiprocessing.get_context("forkserver")
        self._ctx.set_forkserver_preload(PRELOAD)
        self.memory_limit_mb = float(memory_limit_mb)
        self._cancel = self._ctx.Value("q", -1, lock=False)
        self._proc: BaseProcess | None = None
        self._conn: Connection | None = None
        self._map: tuple[int, LatticeGrid] | None = None   # (version, grid) to send to a worker
        self._sent_version: int | None = None
        self.state = WorkerState.STOPPED
        self.info: dict = {}
        self.restarts = 0
        self._ready_lock = threading.Lock()

    # ------------------------------------------------------------------ process

    def _started(self) -> tuple[BaseProcess, Connection]:
        """The process and pipe of the worker that :meth:`start` started."""
        if self._proc is None or self._conn is None:
            raise RuntimeError("no planning process was started")
        return self._proc, self._conn

    def start(self) -> None:
        """Start a worker process (returns at once; :meth:`wait_ready` waits for it)."""
        parent, child = self._ctx.Pipe()
        proc = self._ctx.Process(target=_worker_main, args=(child, self._cancel,
                                                            self.memory_limit_mb),
                                 name="qlattice-planner-worker", daemon=True)
        proc.start()
        child.close()
        self._proc, self._conn = proc, parent
        self._sent_version = None
        self.state = WorkerState.STARTING

    def wait_ready(self, timeout_s: float = START_TIMEOUT_S) -> bool:
        """True once the worker has warmed up; False at the timeout or if it died."""
        if self.state is WorkerState.STOPPED:
            self.start()
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            with self._ready_lock:  # one reader of the pipe at a time (any thread may wait)
                if self.state is not WorkerState.STARTING:
                    return True
                proc, conn = self._started()
                if conn.poll(POLL_S):
                    try:
                        kind, info = conn.recv()
                    except (EOFError, OSError):
                        return False
                    if kind == "ready":
                        self.info = info
                        self.state = WorkerState.READY
                        return True
                if not proc.is_alive():
                    return False
            time.sleep(POLL_S)
        return False

    def kill(self) -> None:
        """Stop the worker now (SIGKILL); the next job starts a new one."""
        if self._proc is not None:
            if self._proc.is_alive():
                self._proc.kill()
            self._proc.join(timeout=5.0)
        if self._conn is not None:
            self._conn.close()
        self._proc = self._conn = None
        self.state = WorkerState.STOPPED

    def restart(self) -> None:
        self.kill()
        self.restarts += 1
        self.start()

    def close(self) -> None:
        """Ask the worker to stop, then make sure it did."""
        if self._conn is not None and self._proc is not None and self._proc.is_alive():
            try:
                self._conn.send(("stop",))
                self._proc.join(timeout=2.0)
            except (BrokenPipeError, OSError):
                pass
        self.kill()

    @property
    def pid(self) -> int | None:
        return None if self._proc is None else self._proc.pid

    # ------------------------------------------------------------------ jobs

    def set_map(self, version: int, grid: LatticeGrid) -> None:
        """The lattice grid of a map version; sent to the worker with the next job."""
        self._map = (version, grid)

    def set_memory_limit(self, memory_limit_mb: float) -> None:
        """A new limit takes effect with a new worker (restarted now if one runs)."""
        if float(memory_limit_mb) != self.memory_limit_mb:
            self.memory_limit_mb = float(memory_limit_mb)
            if self._proc is not None:
                self.restart()

    def run(self, job: PlanJob, deadline: float | None,
            abort: Callable[[], bool] = lambda: False) -> JobResult:
        """Run one job; blocks until its result, its deadline (``time.monotonic()``) or
        ``abort()`` turning true.

        Raises
        ------
        WorkerError
            TIMEOUT at the deadline (the worker is killed and restarted), CANCELED on
            abort, QUBIT_BUDGET / UNKNOWN when the worker died (it is restarted).
        """
        if self._map is None or self._map[0] != job.map_version:
            raise WorkerError(ErrorCode.UNKNOWN, f"map version {job.map_version} was never given")
        left = None if deadline is None else deadline - time.monotonic()
        if not self.wait_ready(START_TIMEOUT_S if left is None else max(0.0, left)):
            reason = self._death_reason()
            self.restart()
            if deadline is not None and time.monotonic() >= deadline:
                raise WorkerError(ErrorCode.TIMEOUT, "planning timeout reached while the planning "
                                  "process was starting")
            raise WorkerError(ErrorCode.UNKNOWN, f"the planning process did not start: {reason}")
        self._cancel.value = -1
        proc, conn = self._started()
        try:
            if self._sent_version != job.map_version:
                conn.send(("map", self._map[0], self._map[1]))
                self._sent_version = job.map_version
            conn.send(("job", job))
        except (BrokenPipeError, OSError):
            reason = self._death_reason()
            self.restart()
            raise WorkerError(ErrorCode.UNKNOWN, f"the planning process {reason}") from None
        self.state = WorkerState.BUSY
        canceled_at = None
        while True:
            try:
                if conn.poll(POLL_S):
                    kind, result = conn.recv()
                    self.state = WorkerState.READY
                    if canceled_at is not None:
                        raise WorkerError(ErrorCode.CANCELED, "canceled")
                    return result
            except (EOFError, OSError):
                pass
            if not proc.is_alive():
                raise self._died(job)
            now = time.monotonic()
            if deadline is not None and now >= deadline:
                self.restart()
                raise WorkerError(ErrorCode.TIMEOUT, "planning timeout reached: the planning process "
                                  "was stopped and restarted")
            if canceled_at is None and abort():
                self._cancel.value = job.request_id
                canceled_at = now
            if canceled_at is not None and now - canceled_at > CANCEL_GRACE_S:
                self.restart()
                raise WorkerError(ErrorCode.CANCELED, "canceled (the planning process was stopped "
                                  "mid-simulation and restarted)")

    def _death_reason(self) -> str:
        if self._proc is None:
            return "is not running"
        self._proc.join(timeout=1.0)
        return describe_exit(self._proc.exitcode)

    def _died(self, job: PlanJob) -> WorkerError:
        reason = self._death_reason()
        exitcode = self._started()[0].exitcode
        self.restart()
        limit = self.info.get("limit_vm_mb")
        if exitcode in (-signal.SIGABRT, -signal.SIGKILL, -signal.SIGSEGV) and limit:
            return WorkerError(ErrorCode.QUBIT_BUDGET, f"the planning process {reason} while planning "
                               f"request {job.request_id}, most likely at its memory limit "
                               f"(max_memory_mb: {self.memory_limit_mb:g} MB over its "
                               f"{self.info.get('base_vm_mb', 0):.0f} MB base); it was restarted")
        return WorkerError(ErrorCode.UNKNOWN, f"the planning process {reason} while planning request "
                           f"{job.request_id}; it was restarted")
