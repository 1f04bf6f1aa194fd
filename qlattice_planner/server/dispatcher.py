"""Requests to the worker: the latest wins, every request gets exactly one outcome.

The caller (the node's executor) only queues: :meth:`Dispatcher.submit` and
:meth:`Dispatcher.cancel` take a lock and return. Request ids are given by the
caller on receipt, so "latest" is arrival order. One dispatcher thread takes the
newest request, waits for its map version's grid, runs it on the
:class:`~.worker.PlannerWorker` and reports an :class:`Outcome` through
``on_done``. A request that a newer one supersedes gets ``CANCELED`` at once
(queued, or waiting for a free planning process) or as soon as its planning
process was told to stop (running: the process stops in the background).

**Settings are passed in, never fetched**: the node calls
:meth:`Dispatcher.set_settings` with every planner's :class:`~.request.PlannerSettings`
whenever a parameter changes. A change that reaches the running request's planner
(a plan-relevant value, ``planning_timeout``) stops its plan and plans it again
with the new values at once.

**Nothing is published from stale inputs.** A result planned on a map version or
on plan settings that changed meanwhile is never reported: the request is
planned again on the new ones, up to :data:`MAX_REPLANS` times, then answered
``CANCELED`` with the reason. The check and the report happen under the map
store's gate, which a new map (and a parameter change) also takes: no map can
slip in between. Settings that cannot change a plan (the memory limit, ...) do not
bump the settings version and force no re-plan.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace

from ..results import ErrorCode
from .job import JobResult, PlanJob
from .mapstore import MapState, MapStore
from .request import PlannerSettings, PlanRequest, RequestHead
from .worker import PlannerWorker, RunInfo, WorkerError

#: Re-plans of one request when its map or parameters change while it is planned.
MAX_REPLANS = 2
#: Seconds before the deadline at which the plan's own timeout check fires (the process
#: is told to stop at the deadline if it has not answered by then).
PLAN_MARGIN_S = 0.03


@dataclass(frozen=True)
class Outcome:
    """The one answer of a request (``head``: which), when it was made (monotonic)."""

    head: RequestHead
    code: ErrorCode
    message: str
    result: JobResult | None = None
    map_version: int = 0
    replans: int = 0
    finished: float = field(default_factory=time.monotonic)
    worker_pid: int | None = None


@dataclass
class _Run:
    """The dispatcher's own state of one request (mutable, under the dispatcher's lock
    or written by one thread): why it must stop, and where its time went."""

    request: PlanRequest
    canceled: str | None = None   #: superseded, cancelled, drained: answered CANCELED
    replan: str | None = None     #: its planner's settings changed: planned again
    started: float | None = None
    answered: bool = False
    replans: int = 0
    queued_s: float = 0.0
    map_wait_s: float = 0.0
    run: RunInfo = field(default_factory=RunInfo)

    def stop_asked(self) -> bool:
        return self.canceled is not None or self.replan is not None

    def timeout_text(self, settings: PlannerSettings) -> str:
        """Where this request's time went (its own figures, never an earlier request's)."""
        limit = f"{settings.timeout_s:g} s" if settings.timeout_s is not None else "the limit"
        spent = time.monotonic() - self.request.head.received
        r = self.run
        return (f"planning_timeout {limit} reached after {spent:.2f} s: {self.queued_s:.2f} s "
                f"queued, {self.map_wait_s:.2f} s waiting for the map's lattice, "
                f"{r.wait_process_s:.2f} s waiting for a planning process, {r.send_map_s:.2f} s "
                f"sending the map, {r.run_s:.2f} s planning")


class Dispatcher:
    """See the module docstring.

    Parameters
    ----------
    maps : MapStore
    settings : mapping
        planner id -> :class:`~.request.PlannerSettings` in force (replaced by
        :meth:`set_settings`).
    on_done : callable
        Receives every :class:`Outcome` (on the submitting thread for requests
        superseded while queued, else on the dispatcher thread).
    worker : PlannerWorker, optional
    """

    def __init__(self, maps: MapStore, settings: Mapping[str, PlannerSettings],
                 on_done: Callable[[Outcome], None], worker: PlannerWorker | None = None) -> None:
        self.maps = maps
        self._settings = dict(settings)
        self._on_done = on_done
        self.worker = worker or PlannerWorker()
        self._cond = threading.Condition()
        self._pending: _Run | None = None
        self._running: _Run | None = None
        self._stopping = False
        self._idle = threading.Event()
        self._idle.set()
        self._thread = threading.Thread(target=self._run, name="qlattice-dispatcher", daemon=True)

    def start(self) -> None:
        self.worker.start()
        self._thread.start()

    def settings(self, planner_id: str) -> PlannerSettings:
        with self._cond:
            return self._settings[planner_id]

    def set_settings(self, settings: Mapping[str, PlannerSettings]) -> None:
        """New settings (call under the map store's gate): a running request whose planner's
        settings changed (version or timeout) is stopped and planned again with them."""
        with self._cond:
            old, self._settings = self._settings, dict(settings)
            run = self._running
            if run is None or run.canceled is not None:
                return
            pid = run.request.head.planner_id
            before, after = old.get(pid), self._settings.get(pid)
            if after is not None and (before is None or before.version != after.version
                                      or before.timeout_s != after.timeout_s):
                run.replan = "its planner's parameters changed"

    def submit(self, request: PlanRequest) -> None:
        """Queue a request; the one it supersedes is answered CANCELED."""
        run = _Run(request)
        reason = f"superseded by request {request.request_id}"
        with self._cond:
            superseded, self._pending = self._pending, run
            self._idle.clear()
            if self._running is not None and self._running.canceled is None:
                self._running.canceled = reason
            self._cond.notify_all()
        if superseded is not None:
            self._on_done(Outcome(superseded.request.head, ErrorCode.CANCELED, reason))

    def cancel(self, request_id: int, reason: str) -> None:
        """Cancel a queued or running request (no effect on one already answered)."""
        with self._cond:
            queued = self._pending if self._pending is not None and \
                self._pending.request.request_id == request_id else None
            if queued is not None:
                self._pending = None
                self._idle_if_done()
            elif self._running is not None and self._running.request.request_id == request_id \
                    and self._running.canceled is None:
                self._running.canceled = reason
        if queued is not None:
            self._on_done(Outcome(queued.request.head, ErrorCode.CANCELED, reason))

    def cancel_all(self, reason: str) -> None:
        with self._cond:
            ids = [r.request.request_id for r in (self._pending, self._running) if r is not None]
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
                run, self._pending = self._pending, None
                assert run is not None  # the wait above ends with one unless stopping
                self._running = run
            run.started = time.monotonic()
            run.queued_s = run.started - run.request.head.received
            try:
                self._plan(run)
            except Exception as exc:  # never dies on a request
                if not run.answered:
                    self._finish(run, Outcome(run.request.head, ErrorCode.UNKNOWN,
                                              f"internal error: {exc!r}"))
            with self._cond:
                self._running = None
                self._idle_if_done()

    def _finish(self, run: _Run, outcome: Outcome) -> None:
        with self._cond:
            self._running = None
        run.answered = True
        self._on_done(outcome)

    def _end(self, run: _Run, code: ErrorCode, message: str, version: int = 0,
             result: JobResult | None = None) -> None:
        self._finish(run, Outcome(run.request.head, code, message, result, version,
                                  run.replans, worker_pid=run.run.pid))

    def _plan(self, run: _Run) -> None:
        planner_id = run.request.head.planner_id
        while True:
            if run.canceled is not None:
                return self._end(run, ErrorCode.CANCELED, run.canceled)
            state = self._wait_map(run)
            if state is None:
                continue
            run.replan = None
            settings = self.settings(planner_id)
            deadline = settings.deadline(run.request.head.received)
            if not self._map_usable(run, state, settings, deadline):
                return None
            assert state.grid is not None  # usable: the grid is built
            self.worker.set_memory_limit(settings.memory_limit_mb)
            self.worker.set_map(state.version, state.grid)
            left = None if deadline is None else deadline - time.monotonic()
            if left is not None and left <= PLAN_MARGIN_S:
                return self._end(run, ErrorCode.TIMEOUT, run.timeout_text(settings),
                                 state.version)
            job = PlanJob(run.request, state.version, settings.version, settings.options,
                          None if left is None else left - PLAN_MARGIN_S, settings.timeout_s)
            if self._run_job(run, job, deadline, settings, state.version):
                return None
            run.replans += 1
            if run.replans > MAX_REPLANS:
                return self._end(run, ErrorCode.CANCELED, f"the map or parameters changed "
                                 f"{run.replans} times while request {run.request.request_id} "
                                 "was planned", state.version)

    def _wait_map(self, run: _Run) -> MapState | None:
        """The current map version once built, or at the deadline or a cancel (None: a newer
        version came meanwhile)."""
        deadline = self.settings(run.request.head.planner_id).deadline(run.request.head.received)
        t_map = time.monotonic()
        state = self.maps.wait(self.maps.current().version, deadline,
                               abort=lambda: run.canceled is not None)
        run.map_wait_s += time.monotonic() - t_map
        if state.ready or run.canceled is not None or \
                (deadline is not None and time.monotonic() >= deadline):
            return state
        return None

    def _map_usable(self, run: _Run, state: MapState, settings: PlannerSettings,
                    deadline: float | None) -> bool:
        """True when the request can be planned on ``state``; else it is answered here."""
        if run.canceled is not None:
            self._end(run, ErrorCode.CANCELED, run.canceled, state.version)
        elif not state.ready:   # the deadline passed while the map's lattice was built
            self._end(run, ErrorCode.TIMEOUT, run.timeout_text(settings), state.version)
        elif state.version == 0:
            self._end(run, ErrorCode.INVALID_MAP, "no map received yet on the map topic")
        elif state.error is not None:
            self._end(run, ErrorCode.INVALID_MAP, f"the last map was rejected: {state.error}",
                      state.version)
        else:
            return True
        return False

    def _run_job(self, run: _Run, job: PlanJob, deadline: float | None,
                 settings: PlannerSettings, version: int) -> bool:
        """Plan one job; True when the request was answered, False to plan it again."""
        try:
            result = self.worker.run(job, deadline, abort=run.stop_asked, times=run.run)
        except WorkerError as exc:
            if run.canceled is None and exc.code is ErrorCode.CANCELED and run.replan:
                return False
            if run.canceled is not None:
                self._end(run, ErrorCode.CANCELED, run.canceled, version)
            else:
                self._end(run, exc.code, f"{run.timeout_text(settings)}; {exc.message}"
                          if exc.code is ErrorCode.TIMEOUT else exc.message, version)
            return True
        if result.code is ErrorCode.CANCELED and run.stop_asked():
            if run.canceled is None:
                return False   # stopped for a re-plan
            self._end(run, ErrorCode.CANCELED, run.canceled, version, result)
            return True
        if result.code is ErrorCode.TIMEOUT:
            result = replace(result, message=f"{run.timeout_text(settings)}; {result.message}")
        with self.maps.gate:  # no new map or plan setting between this check and the report
            if self.maps.current().version == version and \
                    self.settings(run.request.head.planner_id).version == job.settings_version:
                self._end(run, result.code, result.message, version, result)
                return True
        return False
