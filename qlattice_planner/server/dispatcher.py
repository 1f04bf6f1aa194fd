"""Requests to the worker: the latest wins, every request gets exactly one outcome.

The caller (the node's executor) only queues: :meth:`Dispatcher.submit` and
:meth:`Dispatcher.cancel` take a lock and return. One dispatcher thread takes
the newest request, waits for its map version's grid, runs it on the
:class:`~.worker.PlannerWorker` and reports an :class:`Outcome` through
``on_done``. A request that a newer one supersedes gets ``CANCELED`` at once
(queued) or as soon as the worker stops (running). A result planned on a map
or on parameters that changed meanwhile is never reported: the request is
planned again on the new ones, up to :data:`MAX_REPLANS` times, then answered
``CANCELED`` with the reason.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..mapplan import MapPlanOptions, PlannerKind, Pose2D
from ..results import ErrorCode
from .job import JobResult, PlanJob
from .mapstore import MapStore
from .worker import PlannerWorker, WorkerError

#: Re-plans of one request when its map or parameters change while it is planned.
MAX_REPLANS = 2


@dataclass
class Ticket:
    """One request: poses in metres, when it arrived and must end (``time.monotonic()``),
    and the caller's own context (message stamps, an action goal handle, ...)."""

    request_id: int
    start: Pose2D
    goal: Pose2D
    received: float
    deadline: float | None
    context: Any = None
    canceled: str | None = None
    started: float | None = None
    planner: PlannerKind = PlannerKind.GROVER   #: which planner the request named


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


class Dispatcher:
    """See the module docstring.

    Parameters
    ----------
    maps : MapStore
    settings : callable
        Returns (version, MapPlanOptions, memory limit in MB) of the parameters in force.
    on_done : callable
        Receives every :class:`Outcome` (on the submitting thread for tickets
        superseded while queued, else on the dispatcher thread).
    worker : PlannerWorker, optional
    """

    def __init__(self, maps: MapStore, settings: Callable[[], tuple[int, MapPlanOptions, float]],
                 on_done: Callable[[Outcome], None], worker: PlannerWorker | None = None) -> None:
        self.maps = maps
        self._settings = settings
        self._on_done = on_done
        self.worker = worker or PlannerWorker(settings()[2])
        self._cond = threading.Condition()
        self._pending: Ticket | None = None
        self._running: Ticket | None = None
        self._stopping = False
        self._thread = threading.Thread(target=self._run, name="qlattice-dispatcher", daemon=True)

    def start(self) -> None:
        self.worker.start()
        self._thread.start()

    def submit(self, ticket: Ticket) -> None:
        """Queue a request; the one it supersedes is answered CANCELED."""
        with self._cond:
            superseded, self._pending = self._pending, ticket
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

    def stop(self) -> None:
        """Answer what is queued, stop the thread and the worker."""
        self.cancel_all("the planner is shutting down")
        with self._cond:
            self._stopping = True
            self._cond.notify_all()
        if self._thread.is_alive():
            self._thread.join(timeout=10.0)
        self.worker.close()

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
                outcome = self._plan(ticket)
            except Exception as exc:  # never dies on a request
                outcome = Outcome(ticket, ErrorCode.UNKNOWN, f"internal error: {exc!r}")
            with self._cond:
                self._running = None
            self._on_done(outcome)

    def _plan(self, ticket: Ticket) -> Outcome:
        replans = 0
        while True:
            if ticket.canceled is not None:
                return Outcome(ticket, ErrorCode.CANCELED, ticket.canceled, replans=replans)
            state = self.maps.wait(self.maps.current().version, ticket.deadline)
            if not state.ready:
                if ticket.deadline is not None and time.monotonic() >= ticket.deadline:
                    return Outcome(ticket, ErrorCode.TIMEOUT, "planning timeout reached while the map's "
                                   "lattice was being built", map_version=state.version)
                continue
            if state.version == 0:
                return Outcome(ticket, ErrorCode.INVALID_MAP, "no map received yet on the map topic")
            if state.error is not None:
                return Outcome(ticket, ErrorCode.INVALID_MAP, f"the last map was rejected: {state.error}",
                               map_version=state.version)
            assert state.grid is not None  # ready and no error: the grid is built
            version, settings, memory_mb = self._settings()
            self.worker.set_memory_limit(memory_mb)
            self.worker.set_map(state.version, state.grid)
            left = None if ticket.deadline is None else ticket.deadline - time.monotonic()
            if left is not None and left <= 0:
                return Outcome(ticket, ErrorCode.TIMEOUT, "planning timeout reached before planning "
                               "started", map_version=state.version, replans=replans)
            job = PlanJob(ticket.request_id, state.version, version, ticket.start, ticket.goal,
                          settings, left, ticket.planner)
            try:
                result = self.worker.run(job, ticket.deadline,
                                         abort=lambda: ticket.canceled is not None)
            except WorkerError as exc:
                message = ticket.canceled if exc.code is ErrorCode.CANCELED and ticket.canceled else \
                    exc.message
                return Outcome(ticket, exc.code, message, map_version=state.version,
                               replans=replans)
            if result.code is ErrorCode.CANCELED and ticket.canceled is not None:
                return Outcome(ticket, ErrorCode.CANCELED, ticket.canceled, result, state.version, replans)
            changed = []
            if self.maps.current().version != state.version:
                changed.append("map")
            if self._settings()[0] != version:
                changed.append("parameters")
            if not changed:
                return Outcome(ticket, result.code, result.message, result, state.version,
                               replans)
            replans += 1
            if replans > MAX_REPLANS:
                return Outcome(ticket, ErrorCode.CANCELED, f"the {' and '.join(changed)} changed "
                               f"{replans} times while request {ticket.request_id} was planned",
                               map_version=state.version, replans=replans)
