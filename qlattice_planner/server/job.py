"""One planning request as the worker process sees it, and how it is planned.

Everything here is plain data that pickles: the node sends a :class:`PlanJob`
(poses in metres in the map frame, the validated settings, a map version) to
the worker process, which plans it with
:func:`~qlattice_planner.mapplan.plan_on_map` on the lattice grid of that map
version and answers a :class:`JobResult` with a Nav2-style error code.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

from ..backends import BudgetError, TimeBudgetError
from ..mapplan import MapPlanError, MapPlanOptions, MapPlanResult, PlannerKind, Pose2D, plan_on_map
from ..maps.lattice_builder import LatticeGrid
from ..results import ErrorCode


@dataclass(frozen=True)
class PlanJob:
    """One request: start and goal in metres (map frame), what to plan with, and
    which map version and settings version it was asked on."""

    request_id: int
    map_version: int
    settings_version: int
    start: Pose2D
    goal: Pose2D
    settings: MapPlanOptions  #: without a timeout; ``timeout_s`` is this request's
    timeout_s: float | None
    #: the Grover segments, or the classical lattice A* (the node's second planner id)
    planner: PlannerKind = PlannerKind.GROVER


@dataclass(frozen=True)
class JobResult:
    """What the worker answers: an error code (``NONE`` on success), a message, and
    the typed plan (None when nothing was planned; without the cost-to-go grid,
    which stays in the worker)."""

    request_id: int
    map_version: int
    settings_version: int
    code: ErrorCode
    message: str
    plan: MapPlanResult | None = None
    planning_time_s: float = 0.0

    @property
    def path(self) -> list[list[float]] | None:
        """``[[x, y, yaw], ...]`` (metres, radians) on success, else None."""
        if self.code is not ErrorCode.NONE or self.plan is None:
            return None
        return [list(map(float, p)) for p in self.plan.path]

    @property
    def warnings(self) -> list[str]:
        return [] if self.plan is None else list(self.plan.warnings)


def run_job(grid: LatticeGrid, job: PlanJob,
            should_cancel: Callable[[], bool] | None = None) -> JobResult:
    """Plan one job on a lattice grid; never raises for a request's fault.

    MemoryError (the worker's memory limit, RLIMIT_AS) answers QUBIT_BUDGET;
    resource estimates over budget answer QUBIT_BUDGET (TIMEOUT for time);
    anything unexpected answers UNKNOWN with the exception.
    """
    t0 = time.perf_counter()

    def answer(code: ErrorCode, message: str, plan: MapPlanResult | None = None) -> JobResult:
        if plan is not None:
            plan = replace(plan, cost_to_go=None)
        return JobResult(job.request_id, job.map_version, job.settings_version, code, message,
                         plan, time.perf_counter() - t0)

    try:
        options = replace(job.settings, timeout_s=job.timeout_s)
        if job.planner is PlannerKind.LATTICE_ASTAR:
            from ..mapplan.astar import plan_astar_on_map
            result = plan_astar_on_map(grid, job.start, job.goal, options,
                                       should_cancel=should_cancel)
        else:
            result = plan_on_map(grid, job.start, job.goal, options, should_cancel=should_cancel)
    except MapPlanError as exc:
        return answer(exc.code, exc.message)
    except TimeBudgetError as exc:
        return answer(ErrorCode.TIMEOUT, str(exc))
    except BudgetError as exc:
        return answer(ErrorCode.QUBIT_BUDGET, str(exc))
    except MemoryError as exc:
        return answer(ErrorCode.QUBIT_BUDGET, f"the planning process ran out of its memory "
                                              f"limit (max_memory_mb): {exc or 'MemoryError'}")
    except Exception as exc:  # a bug or an unforeseen input: answered, never fatal
        return answer(ErrorCode.UNKNOWN, f"internal error while planning: {exc!r}")
    code = result.error_code
    return answer(code, "" if code is ErrorCode.NONE else result.message, result)
