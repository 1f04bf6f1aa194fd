"""One planning process: started from a forkserver, warmed up, limited in memory, watched.

:class:`PlanningProcess` owns one child process, its job pipe and its stderr. The
child (:func:`_worker_main`) warms up with a tiny plan, reports ``ready`` with its
base address-space size, then answers jobs (:class:`~.job.PlanJob`) one at a time.
Its stderr goes through a pipe to a reader thread here, which forwards every line
to this process's stderr and keeps the last lines: when the child dies, the exit
signal *and* what it printed decide the reason (:func:`death_reason`), so an abort
after ``std::bad_alloc`` under the memory limit reads QUBIT_BUDGET and a ``kill
-9`` from outside reads UNKNOWN. The memory limit (RLIMIT_AS: base size +
``max_memory_mb``) is set by this process with ``prlimit``, so a new limit applies
to a running child without a restart. Nothing here touches ROS.
"""

from __future__ import annotations

import collections
import os
import resource
import signal
import sys
import threading
import time
from dataclasses import dataclass
from enum import Enum
from functools import partial
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from typing import Any

from ..backends.estimates import proc_field_mb
from ..results import ErrorCode
from .job import MEMORY_FAILURE_MARKERS, JobResult, PlanJob

#: Lines of a child's stderr kept to explain its death.
STDERR_TAIL_LINES = 20


class ProcessState(str, Enum):
    STARTING = "starting"
    READY = "ready"
    BUSY = "busy"
    STOPPING = "stopping"   #: told to stop a job that was answered already; serves again once it has
    DEAD = "dead"


@dataclass(frozen=True)
class Death:
    """Why a planning process ended: the code to answer and the reason in words."""

    code: ErrorCode
    reason: str


def _vm_size_mb() -> float:
    """This process's virtual memory size (VmSize), MB; 0 when unknown."""
    return proc_field_mb("/proc/self/status", "VmSize") or 0.0


def warm_up() -> None:
    """Plan a tiny problem once so the first job does not pay for imports and caches."""
    import numpy as np

    from ..lattice import Configuration, Lattice, MotionPrimitive, PrimitiveSet
    from ..params import BackendName
    from ..planning import PlannerConfig, plan
    from ..scenario import Goal, Scenario
    prims = PrimitiveSet(("default",), ((MotionPrimitive(1, 0, 0, 0, ((1, 0),), 1.0),),))
    scenario = Scenario(Lattice(2, 1), prims, Configuration(0, 0, 0), (Goal(1, 0),), 1,
                        np.zeros((1, 2), dtype=bool), "warm-up")
    for backend in (BackendName.STATEVECTOR, BackendName.IDEAL):
        plan(scenario, PlannerConfig(backend=backend, device="CPU", seed=0))


def _is_canceled(cancel, request_id: int) -> bool:
    """True once the parent set the shared cancel flag to this request."""
    return bool(cancel.value == request_id)


def _worker_main(conn, err, cancel) -> None:
    """The child: stderr to the parent's reader, warm up, then answer jobs until told to stop."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the node stops its planning processes itself
    os.dup2(err.fileno(), 2)
    from .job import run_job
    from .memory import trim  # no pinned mmap threshold here: it slows Aer's allocations
    from .windows import WINDOWS
    info: dict = {"pid": os.getpid()}
    try:
        warm_up()
    except Exception as exc:  # answered by every job instead of a hang
        info["warm_up_error"] = repr(exc)
    info["base_vm_mb"] = _vm_size_mb()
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
            grid = None  # the old grid goes before the new one is held
            version, grid, refused = msg[1], msg[2], None
            WINDOWS.digest(grid)  # the windows' content key, before the first job needs it
            trim()
            continue
        job: PlanJob = msg[1]
        try:  # the parent retries a job whose process died before this (it was dying idle)
            conn.send(("started", job.request_id))
        except (BrokenPipeError, OSError):
            return
        if refused is not None:
            result = JobResult(job.request_id, job.map_version, job.settings_version,
                               ErrorCode.QUBIT_BUDGET, f"{refused} exceeds the planning "
                               "process's memory limit (max_memory_mb)")
        elif grid is None or version != job.map_version:
            result = JobResult(job.request_id, job.map_version, job.settings_version,
                               ErrorCode.UNKNOWN, f"the planning process holds map version "
                               f"{version}, not {job.map_version}")
        else:
            result = run_job(grid, job, partial(_is_canceled, cancel, job.request_id))
        try:
            conn.send(("result", result))
        except (BrokenPipeError, OSError):
            return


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


def death_reason(exitcode: int | None, stderr_tail: list[str], limit_mb: float,
                 base_mb: float) -> Death:
    """The answer for a planning process that died on its own (not killed by us).

    QUBIT_BUDGET only when it ran out of its memory limit: it had one and its last
    output names an allocation failure. A SIGKILL is said to come from outside this
    node (our own kills are answered TIMEOUT or CANCELED before this is asked).
    """
    how = describe_exit(exitcode)
    memory_line = next((line for line in reversed(stderr_tail)
                        if any(m in line for m in MEMORY_FAILURE_MARKERS)), None)
    if memory_line is not None and limit_mb > 0:
        return Death(ErrorCode.QUBIT_BUDGET,
                     f"{how} after running out of its memory limit (max_memory_mb "
                     f"{limit_mb:g} MB over its {base_mb:.0f} MB base): {memory_line.strip()}")
    if exitcode == -signal.SIGKILL:
        how += " from outside this node (kill -9, or the kernel's out-of-memory killer)"
    last = stderr_tail[-1].strip() if stderr_tail else ""
    return Death(ErrorCode.UNKNOWN, how + (f" (its last output: {last})" if last else ""))


class PlanningProcess:
    """One child process (see the module docstring); the caller serialises its use."""

    def __init__(self, ctx: Any, memory_limit_mb: float) -> None:
        parent, child = ctx.Pipe()
        #: The stop token of this process: the id of the request it must stop (-1: none),
        #: polled by the plan's stages through their ``should_stop``.
        self.cancel = ctx.Value("q", -1, lock=False)
        err_read, err_write = ctx.Pipe(duplex=False)
        self.proc: BaseProcess = ctx.Process(target=_worker_main, args=(child, err_write,
                                                                         self.cancel),
                                             name="qlattice-planner-worker", daemon=True)
        self.started_at = time.monotonic()
        self.proc.start()
        child.close()
        err_write.close()
        self.conn: Connection = parent
        self.state = ProcessState.STARTING
        self.info: dict = {}
        self.sent_version: int | None = None
        self.memory_limit_mb = float(memory_limit_mb)
        self.killed_by_us = False
        self.stop_by: float | None = None   # STOPPING: killed if not stopped by then (monotonic)
        self.stopping_request: int | None = None
        self.reported = False          # its death was answered by the job it ran
        self.lock = threading.Lock()   # one user of the job pipe at a time
        self._tail: collections.deque[str] = collections.deque(maxlen=STDERR_TAIL_LINES)
        self._stderr_done = threading.Event()
        threading.Thread(target=self._forward_stderr, args=(err_read,),
                         name=f"qlattice-worker-stderr-{self.proc.pid}", daemon=True).start()

    @property
    def pid(self) -> int | None:
        return self.proc.pid

    def alive(self) -> bool:
        return self.proc.is_alive()

    # ------------------------------------------------------------------ stderr

    def _forward_stderr(self, conn: Connection) -> None:
        fd, pending = conn.fileno(), b""
        out = getattr(sys.stderr, "buffer", None)
        while True:
            try:
                chunk = os.read(fd, 65536)
            except OSError:
                chunk = b""
            if not chunk:
                break
            if out is not None:
                try:
                    out.write(chunk)
                    out.flush()
                except (OSError, ValueError):
                    pass
            pending += chunk
            *lines, pending = pending.split(b"\n")
            self._tail.extend(line.decode(errors="replace") for line in lines if line.strip())
        if pending.strip():
            self._tail.append(pending.decode(errors="replace"))
        conn.close()
        self._stderr_done.set()

    def stderr_tail(self, wait_s: float = 0.5) -> list[str]:
        """The last lines the child printed (waits briefly for the pipe to drain after death)."""
        self._stderr_done.wait(wait_s)
        return list(self._tail)

    # ------------------------------------------------------------------ lifecycle

    def poll_ready(self) -> bool:
        """Read the child's ``ready`` report if it has arrived; True once ready."""
        if self.state is not ProcessState.STARTING:
            return self.state in (ProcessState.READY, ProcessState.BUSY)
        try:
            if self.conn.poll(0):
                kind, info = self.conn.recv()
                if kind == "ready":
                    self.info = info
                    self.state = ProcessState.READY
                    self.apply_memory_limit(self.memory_limit_mb)
                    return True
        except (EOFError, OSError):
            self.state = ProcessState.DEAD
        return False

    def request_stop(self, request_id: int) -> None:
        """Set the stop token: the job of ``request_id`` stops at its stages' next poll."""
        self.cancel.value = request_id

    def drain_stopped(self) -> bool:
        """Read what a STOPPING child sent; True once the stopped job's result arrived
        (the pipe is then clean for the next job)."""
        try:
            while self.conn.poll(0):
                kind, _ = self.conn.recv()
                if kind == "result":
                    return True
        except (EOFError, OSError):
            return False
        return False

    def apply_memory_limit(self, memory_limit_mb: float) -> None:
        """RLIMIT_AS of the child: its base size + ``memory_limit_mb`` (0: unlimited)."""
        self.memory_limit_mb = float(memory_limit_mb)
        base = float(self.info.get("base_vm_mb", 0.0))
        if self.pid is None or base <= 0:
            return
        limit = resource.RLIM_INFINITY if memory_limit_mb <= 0 else \
            int((base + memory_limit_mb) * (1 << 20))
        try:  # the soft limit only: raising it later needs no privilege
            _, hard = resource.prlimit(self.pid, resource.RLIMIT_AS)
            if hard != resource.RLIM_INFINITY:
                limit = min(limit, hard)
            resource.prlimit(self.pid, resource.RLIMIT_AS, (limit, hard))
        except (OSError, ValueError):
            return
        self.info["limit_vm_mb"] = 0.0 if memory_limit_mb <= 0 else base + memory_limit_mb

    def kill(self) -> None:
        """SIGKILL (marked as ours) and reap."""
        self.killed_by_us = True
        if self.proc.is_alive():
            self.proc.kill()
        self.proc.join(timeout=2.0)
        self.state = ProcessState.DEAD
        self.conn.close()

    def stop(self) -> None:
        """Ask the child to stop, then make sure it did."""
        if self.proc.is_alive():
            try:
                self.conn.send(("stop",))
                self.proc.join(timeout=2.0)
            except (BrokenPipeError, OSError):
                pass
        self.kill()

    def death(self) -> Death:
        """Why the child ended (call once it is dead)."""
        self.proc.join(timeout=1.0)
        self.state = ProcessState.DEAD
        return death_reason(self.proc.exitcode, self.stderr_tail(), self.memory_limit_mb,
                            float(self.info.get("base_vm_mb", 0.0)))

    def rss_mb(self) -> float:
        """Resident memory of the child (VmRSS), MB; 0 when unknown."""
        return proc_field_mb(f"/proc/{self.pid}/status", "VmRSS") or 0.0
