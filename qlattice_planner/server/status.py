"""The status of one answered request: what ran, what it cost, what was answered (ROS-free).

The node publishes :func:`status_document` as one JSON object per request on
``~/plan_status``; it is built from the typed :class:`~.dispatcher.Outcome` and the
plan's :class:`~qlattice_planner.results.Accounting`, never from a parsed report.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

from ..mapplan import MapPlanResult, PlannerKind
from ..results import Accounting
from .dispatcher import Outcome


@dataclass(frozen=True)
class PathSummary:
    """The published Path of a request: poses, first and last pose, arrival time."""

    num_poses: int
    path_start: list[float]
    path_end: list[float]
    arrival_time_s: float


def plan_summary(plan: MapPlanResult | None,
                 legs: tuple[MapPlanResult, ...] = ()) -> dict[str, Any]:
    """What ran and what it cost: backends, widths, fidelity, oracle calls, shots, the
    segments and the path (every value None or empty when nothing was planned). With
    ``legs`` (ComputePathThroughPoses) the counts cover every leg; ``plan`` is the last."""
    if plan is None:
        return {"backend": None, "policy": None, "circuit_qubits": None, "qubits": None,
                "simulated_qubits": None, "fidelity": None, "search_space": None,
                "iterations_used": [], "oracle_calls": 0, "simulated_iterations": 0,
                "oracle_calls_by_fidelity": {"gate-level": 0, "emulated": 0},
                "segments_by_fidelity": {"gate-level": 0, "emulated": 0}, "backends_run": [],
                "shots": 0, "attempts": 0,
                "grover_searches": 0, "segments": 0, "legs": 0, "cost": None, "length_m": None,
                "final_position_error_m": None, "final_yaw_error_rad": None, "time": None,
                "fallbacks": [], "expansions": None}
    plans = legs or (plan,)
    acc = Accounting.combine(p.accounting for p in plans)
    segments = [s for p in plans for s in p.segments]
    width = max(max((s.circuit_qubits for s in segments), default=0),
                max((p.refused_circuit_qubits or 0) for p in plans))
    expansions = [p.expansions for p in plans if p.expansions is not None]
    return {
        "backend": acc.backend or plan.backend,
        "policy": plan.policy,
        "circuit_qubits": width or None,
        "qubits": width or None,
        "simulated_qubits": max((s.simulated_qubits for s in segments), default=0) or None,
        "fidelity": acc.fidelity or None,
        "search_space": acc.search_space or None,
        "iterations_used": list(acc.iterations_used),
        "oracle_calls": acc.oracle_calls,
        "simulated_iterations": acc.simulated_iterations,
        "oracle_calls_by_fidelity": acc.calls_by_fidelity,
        "segments_by_fidelity": _segments_by_fidelity(plans),
        "backends_run": list(acc.backends),
        "shots": acc.shots,
        "attempts": acc.attempts,
        "grover_searches": sum(len(s.runs) for s in segments),
        "segments": len(segments),
        "legs": len(plans),
        "cost": sum(p.cost for p in plans),
        "length_m": sum(p.length_m for p in plans),
        "final_position_error_m": plan.final_position_error_m,
        "final_yaw_error_rad": plan.final_yaw_error_rad,
        "time": plan.times.to_dict(),
        "fallbacks": [f.to_dict() for p in plans for f in p.fallbacks],
        "expansions": sum(expansions) if expansions else None,
    }


def _segments_by_fidelity(plans: tuple[MapPlanResult, ...]) -> dict[str, int]:
    """Executed segments per fidelity over every leg (``mixed`` where a leg has one)."""
    out: dict[str, int] = {}
    for p in plans:
        for key, n in p.segments_by_fidelity.items():
            out[key] = out.get(key, 0) + n
    return out


def status_document(outcome: Outcome, interface: str, goal_stamp_s: float,
                    backend_requested: str, policy: str, warnings: list[str],
                    path: PathSummary | None) -> dict[str, Any]:
    """The status of one answered request (the keys of ``~/plan_status``).

    ``planner`` names what planned (``grover-segments`` or ``lattice-astar``); a
    classical lattice A* plan says ``backend: classical`` with no requested backend,
    policy, qubits or oracle calls (it ran none)."""
    ticket, result = outcome.head, outcome.result
    plan = None if result is None else result.plan
    status: dict[str, Any] = {
        "request_id": ticket.request_id, "interface": interface,
        "error_code": outcome.code.value,
        "error_msg": "" if outcome.code.value == "NONE" else outcome.message,
        "backend_requested": backend_requested, "goal_stamp": goal_stamp_s,
        "planning_time_s": outcome.finished - ticket.received,
        "map_version": outcome.map_version, "replans": outcome.replans,
        "planner": ticket.kind.value, "warnings": list(warnings)}
    status.update(plan_summary(plan, () if result is None else result.legs))
    if ticket.kind is PlannerKind.LATTICE_ASTAR:  # classical: no backend, policy or qubits
        status.update(backend="classical", backend_requested=None, policy=None)
    else:
        status["backend"] = status["backend"] or backend_requested
        status["policy"] = status["policy"] or policy
    if result is not None:
        status["warnings"] += [w for w in result.warnings if w not in status["warnings"]]
        status["search_time_s"] = result.planning_time_s
        if result.windows:
            status["planning_window"] = list(result.windows)
    if path is not None:
        status.update(num_poses=path.num_poses, path_start=path.path_start,
                      path_end=path.path_end, arrival_time_s=path.arrival_time_s)
    return status


def status_json(status: dict[str, Any]) -> str:
    """One line of JSON; non-finite numbers become null (JSON has none)."""
    return json.dumps(_json_safe(status), separators=(", ", ": "), allow_nan=False)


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
