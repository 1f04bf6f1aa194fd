"""The status of one answered request: what ran, what it cost, what was answered (ROS-free).

The node publishes one JSON object per request on ``~/plan_status``: the typed
:class:`StatusDocument`, built by :func:`status_document` from the
:class:`~.dispatcher.Outcome` and the plan's
:class:`~qlattice_planner.results.Accounting` (never from a parsed report) and written
by :func:`status_json` field by field (:func:`~qlattice_planner.results.as_json`).
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from typing import Any

from ..mapplan import Fallback, MapPlanResult, MapPlanTimes, PlannerKind
from ..results import OMIT_IF_NONE, Accounting, ErrorCode, Fidelity, as_json, json_meta
from .dispatcher import Outcome


@dataclass(frozen=True)
class PathSummary:
    """The published Path of a request: poses, first and last pose, arrival time."""

    num_poses: int
    path_start: list[float]
    path_end: list[float]
    arrival_time_s: float


def _no_calls() -> dict[str, int]:
    return {f.value: 0 for f in Fidelity}


@dataclass(frozen=True)
class PlanSummary:
    """What ran and what it cost over every leg (:func:`plan_summary`); every value None
    or empty when nothing was planned. ``circuit_qubits`` is the widest circuit of an
    executed segment, or the width a segment was refused for."""

    backend: str | None = None
    policy: str | None = None
    circuit_qubits: int | None = None
    simulated_qubits: int | None = None
    fidelity: str | None = None
    search_space: int | None = None
    iterations_used: tuple[int, ...] = ()
    oracle_calls: int = 0
    simulated_iterations: int = 0
    oracle_calls_by_fidelity: dict[str, int] = field(default_factory=_no_calls)
    segments_by_fidelity: dict[str, int] = field(default_factory=_no_calls)
    backends_run: tuple[str, ...] = ()
    shots: int = 0
    attempts: int = 0
    grover_searches: int = 0
    segments: int = 0
    legs: int = 0
    cost: float | None = None
    length_m: float | None = None
    final_position_error_m: float | None = None
    final_yaw_error_rad: float | None = None
    time: MapPlanTimes | None = None
    fallbacks: tuple[Fallback, ...] = ()
    expansions: int | None = None


def plan_summary(plan: MapPlanResult | None,
                 legs: tuple[MapPlanResult, ...] = ()) -> PlanSummary:
    """What ran and what it cost: backends, widths, fidelity, oracle calls, shots, the
    segments and the path. With ``legs`` (ComputePathThroughPoses) the counts cover every
    leg; ``plan`` is the last."""
    if plan is None:
        return PlanSummary()
    plans = legs or (plan,)
    acc = Accounting.combine(p.accounting for p in plans)
    segments = [s for p in plans for s in p.segments]
    width = max(max((s.accounting.circuit_qubits for s in segments), default=0),
                max((p.refused_circuit_qubits or 0) for p in plans))
    expansions = [p.expansions for p in plans if p.expansions is not None]
    return PlanSummary(
        backend=acc.backend or plan.backend, policy=plan.policy,
        circuit_qubits=width or None,
        simulated_qubits=max((s.accounting.simulated_qubits for s in segments), default=0) or None,
        fidelity=acc.fidelity or None, search_space=acc.search_space or None,
        iterations_used=acc.iterations_used, oracle_calls=acc.oracle_calls,
        simulated_iterations=acc.simulated_iterations,
        oracle_calls_by_fidelity=acc.calls_by_fidelity,
        segments_by_fidelity=_segments_by_fidelity(plans), backends_run=acc.backends,
        shots=acc.shots, attempts=acc.attempts,
        grover_searches=sum(len(s.runs) for s in segments), segments=len(segments),
        legs=len(plans), cost=sum(p.cost for p in plans),
        length_m=sum(p.length_m for p in plans),
        final_position_error_m=plan.final_position_error_m,
        final_yaw_error_rad=plan.final_yaw_error_rad, time=plan.times,
        fallbacks=tuple(f for p in plans for f in p.fallbacks),
        expansions=sum(expansions) if expansions else None)


def _segments_by_fidelity(plans: tuple[MapPlanResult, ...]) -> dict[str, int]:
    """Executed segments per fidelity over every leg (``mixed`` where a leg has one)."""
    out: dict[str, int] = {}
    for p in plans:
        for key, n in p.segments_by_fidelity.items():
            out[key] = out.get(key, 0) + n
    return out


@dataclass(frozen=True)
class StatusDocument:
    """One answered request's status (the keys of ``~/plan_status``, in this order; the
    summary's keys are written at the top level, after ``warnings``).

    ``planner`` names what planned (``grover-segments`` or ``lattice-astar``); a
    classical lattice A* plan says ``backend: classical`` with no requested backend,
    policy, qubits or oracle calls (it ran none). ``search_time_s`` and
    ``planning_window`` appear when a planning process answered (and planned on a
    window); the path's keys when a path was published.
    """

    request_id: int
    interface: str
    error_code: ErrorCode
    error_msg: str
    backend_requested: str | None
    goal_stamp: float
    planning_time_s: float
    map_version: int
    replans: int
    planner: PlannerKind
    warnings: tuple[str, ...]
    summary: PlanSummary = field(metadata=json_meta(flatten=True))
    planner_id: str
    worker_pid: int | None
    moving_obstacles: dict[str, Any]
    search_time_s: float | None = field(default=None, metadata=OMIT_IF_NONE)
    planning_window: tuple[str, ...] | None = field(default=None, metadata=OMIT_IF_NONE)
    path: PathSummary | None = field(default=None,
                                     metadata=json_meta(omit_if_none=True, flatten=True))


def status_document(outcome: Outcome, interface: str, goal_stamp_s: float,
                    backend_requested: str, policy: str, warnings: list[str],
                    path: PathSummary | None, moving_obstacles: dict[str, Any]) -> StatusDocument:
    """The status of one answered request (see :class:`StatusDocument`)."""
    ticket, result = outcome.head, outcome.result
    summary = plan_summary(None if result is None else result.plan,
                           () if result is None else result.legs)
    requested: str | None = backend_requested
    if ticket.kind is PlannerKind.LATTICE_ASTAR:  # classical: no backend, policy or qubits
        summary = dataclasses.replace(summary, backend="classical", policy=None)
        requested = None
    else:
        summary = dataclasses.replace(summary, backend=summary.backend or backend_requested,
                                      policy=summary.policy or policy)
    notes = list(warnings)
    if result is not None:
        notes += [w for w in result.warnings if w not in notes]
    return StatusDocument(
        request_id=ticket.request_id, interface=interface, error_code=outcome.code,
        error_msg="" if outcome.code is ErrorCode.NONE else outcome.message,
        backend_requested=requested, goal_stamp=goal_stamp_s,
        planning_time_s=outcome.finished - ticket.received, map_version=outcome.map_version,
        replans=outcome.replans, planner=ticket.kind, warnings=tuple(notes), summary=summary,
        planner_id=ticket.planner_id, worker_pid=outcome.worker_pid,
        moving_obstacles=moving_obstacles,
        search_time_s=None if result is None else result.planning_time_s,
        planning_window=tuple(result.windows) if result is not None and result.windows else None,
        path=path)


def status_json(status: StatusDocument) -> str:
    """One line of JSON; non-finite numbers become null (JSON has none)."""
    return json.dumps(_json_safe(as_json(status)), separators=(", ", ": "), allow_nan=False)


def _json_safe(value: Any) -> Any:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if hasattr(value, "item"):  # numpy scalars
        return _json_safe(value.item())
    return value
