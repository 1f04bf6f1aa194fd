"""Requests to the worker: the latest wins, every request gets exactly one outcome.

The caller (the node's executor) only queues: :meth:`Dispatcher.submit` and
:meth:`Dispatcher.cancel` take a lock and return. Request ids are given by the
caller on receipt, so "latest" is arrival order. One dispatcher thread takes the
newest request, waits for its map version's grid, runs it on the
:class:`~.worker.PlannerWorker` and reports an :class:`Outcome` through
``on_done``. A request that a newer one supersedes gets ``CANCELED`` at once
(queued) or as soon as the planning process stops (running).

**Nothing is published from stale inputs.** A result planned on a map version or
on plan settings that changed meanwhile is never reported: the request is
planned again on the new ones, up to :data:`MAX_REPLANS` times, then answered
``CANCELED`` with the reason. The check and the report happen under the map
store's gate, which a new map (and a plan-relevant parameter change) also takes:
no map can slip in between. Settings that cannot change a plan (the timeout, the
memory limit, ...) do not bump the settings version and force no re-plan.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..mapplan import MapPlanOptions, Pose2D
from ..results import ErrorCode
from .job import JobResult, MovingInputs, PlanJob, PlannerKind
from .mapstore import MapStore
from .worker import PlannerWorker, RunInfo, WorkerError

#: Re-plans of one request when its map or parameters change while it is planned.
MAX_REPLANS = 2
#: Seconds before the deadline at which the plan's own timeout check fires (the process
#: is killed only if it has not answered by the deadline).
PLAN_MARGIN_S = 0.03

#: (settings version, plan options, memory limit in MB) of a planner id.
SettingsOf = Callable[[str], tuple[int, MapPlanOptions, float]]


@dataclass
class Ticket:
    """One request: poses in metres, when it arrived and must end (``time.monotonic()``),
    which planner plans it, and the caller's own context (an action goal handle, ...).

    ``via`` are goals before ``goal`` (ComputePathThroughPoses); ``limit_s`` is the
    request's planning_timeout (None: no limit)."""

    request_id: int
    start: Pose2D
    goal: Pose2D
    received: float
    deadline: float | None
    context: Any = None
    canceled: str | None = None
    started: float | None = None
    planner_id: str = ""
    kind: PlannerKind = PlannerKind.GROVER   #: what the request's planner id plans with
    via: tuple[Pose2D, ...] = ()
    limit_s: float | None = None
    answered: bool = False
    moving: MovingInputs = field(default_factory=MovingInputs)


@dataclass
class Outcome:
    """The one answer of a ticket."""

    ticket: Ticket
    code: ErrorCode
    message: str
    result: JobResult | None = None
    map_version: int = 0
    replans: int = 0
    finished: float = field(default_factory=time.monotonic)
    worker_pid: int | None = None


@dataclass
class _Times:
    """Where a request's time went, for TIMEOUT messages."""

    queued: float = 0.0
    map_wait: float = 0.0
    run: RunInfo = field(default_factory=RunInfo)

    def text(self, ticket: Ticket) -> str:
        limit = f"{ticket.limit_s:g} s" if ticket.limit_s is not None else "the limit"
        spent = time.monotonic() - ticket.received
        r = self.run
        return (f"planning_timeout {limit} reached after {spent:.2f} s: {self.queued:.2f} s "
                f"queued, {self.map_wait:.2f} s waiting for the map's lattice, "
                f"{r.wait_process_s:.2f} s waiting for a planning process, {r.send_map_s:.2f} s "
                f"sending the map, {r.run_s:.2f} s planning")


class Dispatcher:
    """See the module docstring.

    Parameters
    ----------
    maps : MapStore
    settings : callable
        ``settings(planner_id)`` -> (version, MapPlanOptions, memory limit in MB) of the
        settings in force for that planner.
    on_done : callable
        Receives every :class:`Outcome` (on the submitting thread for tickets
        superseded while queued, else on the dispatcher thread).
    worker : PlannerWorker, optional
    """

    def __init__(self, maps: MapStore, settings: SettingsOf, on_done: Callable[[Outcome], None],
                 worker: PlannerWorker | None = None, memory_limit_mb: float = 0.0) -> None:
        self.maps = maps
        self._settings = settings
        self._on_done = on_done
        self.worker = worker or PlannerWorker(memory_limit_mb)
        self._cond = threading.Condition()
        self._pending: Ticket | None = None
        self._running: Ticket | None = None
        self._stopping = False
        self._idle = threading.Event()
        self._idle.set()
        self._thread = threading.Thread(target=self._run, name="qlattice-dispatcher", daemon=True)

    def start(self) -> None:
        self.worker.start()
        self._thread.start()

    def submit(self, ticket: Ticket) -> None:
        """Queue a request; the one it supersedes is answered CANCELED."""
        with self._cond:
            superseded, self._pending = self._pending, ticket
            self._idle.clear()
            if self._running is not None and self._running.canceled is None:
                self._running.canceled = f"superseded by request {ticket.request_id}"
            self._cond.notify_all()
        if superseded is not None:
            self._on_done(Outcome(superseded, ErrorCode.CANCELED,
                                  f"superseded by request {ticket.request_id}"))

    def cancel(self, request_id: int, reason: str) -> None:
        """Cancel a queued or running request (no effect on one already answered)."""
        with self._cond:
            queued = self._pending if self._pending is not None and \
                self._pending.request_id == request_id else None
            if queued is not None:
                self._pending = None
                self._idle_if_done()
            elif self._running is not None and self._running.request_id == request_id \
                    and self._running.canceled is None:
                self._running.canceled = reason
        if queued is not None:
            self._on_done(Outcome(queued, ErrorCode.CANCELED, reason))

    def cancel_all(self, reason: str) -> None:
        with self._cond:
            ids = [t.request_id for t in (self._pending, self._running) if t is not None]
        for request_id in ids:
            self.cancel(request_id, reason)

    def drain(self, reason: str, timeout_s: float = 5.0) -> bool:
        """Cancel everything and wait until every request has its outcome; True when idle."""
        self.cancel_all(reason)
        return self._idle.wait(timeout_s)

    def stop(self) -> None:
        """Answer what is queued or running, stop the thread and the planning processes."""
        self.drain("the planner is shutting down")
        with self._cond:
            self._stopping = True
            self._cond.notify_all()
        if self._thread.is_alive():
            self._thread.join(timeout=10.0)
        self.worker.close()

    def _idle_if_done(self) -> None:
        if self._pending is None and self._running is None:
            self._idle.set()

    # ------------------------------------------------------------------ thread

    def _run(self) -> None:
        while True:
            with self._cond:
                while self._pending is None and not self._stopping:
                    self._cond.wait()
                if self._stopping:
                    return
                ticket, self._pending = self._pending, None
                assert ticket is not None  # the wait above ends with one unless stopping
                self._running = ticket
            ticket.started = time.monotonic()
            try:
                self._plan(ticket)
            except Exception as exc:  # never dies on a request
                if not ticket.answered:
                        self._finish(Outcome(ticket, ErrorCode.UNKNOWN, f"internal error: {exc!r}"))
            with self._cond:
                self._running = None
                self._idle_if_done()

    def _finish(self, outcome: Outcome) -> None:
        with self._cond:
            self._running = None
        outcome.ticket.answered = True
        self._on_done(outcome)

    def _plan(self, ticket: Ticket) -> None:
        replans = 0
        times = _Times(queued=(ticket.started or time.monotonic()) - ticket.received)
        while True:
            if ticket.canceled is not None:
                return self._finish(Outcome(ticket, ErrorCode.CANCELED, ticket.canceled,
                                            replans=replans))
            t_map = time.monotonic()
            state = self.maps.wait(self.maps.current().version, ticket.deadline)
            times.map_wait += time.monotonic() - t_map
            if not state.ready:
                if ticket.deadline is not None and time.monotonic() >= ticket.deadline:
                    return self._finish(Outcome(ticket, ErrorCode.TIMEOUT, times.text(ticket),
                                                map_version=state.version))
                continue
            if state.version == 0:
                return self._finish(Outcome(ticket, ErrorCode.INVALID_MAP,
                                            "no map received yet on the map topic"))
            if state.error is not None:
                return self._finish(Outcome(ticket, ErrorCode.INVALID_MAP,
                                            f"the last map was rejected: {state.error}",
                                            map_version=state.version))
            assert state.grid is not None  # ready and no error: the grid is built
            version, settings, memory_mb = self._settings(ticket.planner_id)
            self.worker.set_memory_limit(memory_mb)
            self.worker.set_map(state.version, state.grid)
            left = None if ticket.deadline is None else ticket.deadline - time.monotonic()
            if left is not None and left <= PLAN_MARGIN_S:
                return self._finish(Outcome(ticket, ErrorCode.TIMEOUT, times.text(ticket),
                                            map_version=state.version, replans=replans))
            job = PlanJob(ticket.request_id, state.version, version, ticket.start, ticket.goal,
                          settings, None if left is None else left - PLAN_MARGIN_S, ticket.via,
                          ticket.kind, ticket.limit_s, ticket.moving)
            try:
                result = self.worker.run(job, ticket.deadline,
                                         abort=lambda: ticket.canceled is not None)
            except WorkerError as exc:
                times.run = self.worker.last
                return self._finish(self._failed(ticket, exc, times, state.version, replans))
            times.run = self.worker.last
            pid = self.worker.last.pid
            if result.code is ErrorCode.CANCELED and ticket.canceled is not None:
                return self._finish(Outcome(ticket, ErrorCode.CANCELED, ticket.canceled, result,
                                            state.version, replans, worker_pid=pid))
            if result.code is ErrorCode.TIMEOUT:
                result = _with_message(result, f"{times.text(ticket)}; {result.message}")
            with self.maps.gate:  # no new map or plan setting between this check and the report
                changed = []
                if self.maps.current().version != state.version:
                    changed.append("map")
                if self._settings(ticket.planner_id)[0] != version:
                    changed.append("parameters")
                if not changed:
                    return self._finish(Outcome(ticket, result.code, result.message, result,
                                                state.version, replans, worker_pid=pid))
            replans += 1
            if replans > MAX_REPLANS:
                return self._finish(Outcome(
                    ticket, ErrorCode.CANCELED, f"the {' and '.join(changed)} changed "
                    f"{replans} times while request {ticket.request_id} was planned",
                    map_version=state.version, replans=replans))

    @staticmethod
    def _failed(ticket: Ticket, exc: WorkerError, times: _Times, version: int,
                replans: int) -> Outcome:
        if exc.code is ErrorCode.CANCELED and ticket.canceled:
            message = ticket.canceled
        elif exc.code is ErrorCode.TIMEOUT:
            message = f"{times.text(ticket)}; {exc.message}"
        else:
            message = exc.message
        return Outcome(ticket, exc.code, message, map_version=version, replans=replans,
                       worker_pid=times.run.pid)


def _with_message(result: JobResult, message: str) -> JobResult:
    from dataclasses import replace
    return replace(result, message=message)
