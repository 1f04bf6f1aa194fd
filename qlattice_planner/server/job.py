"""One planning request as the planning process sees it, and how it is planned.

Everything here is plain data that pickles: the node sends a :class:`PlanJob`
(poses in metres in the map frame, the validated settings, a map version, the
planner kind) to a planning process, which plans it with :func:`run_job` on the
lattice grid of that map version and answers a :class:`JobResult` with a
Nav2-style error code.

- **Planner kinds** (:class:`~qlattice_planner.mapplan.PlannerKind`): what a node
  ``planner_id`` plans with. ``GROVER`` is :func:`~qlattice_planner.mapplan.plan_on_map`
  (the Grover segments), ``LATTICE_ASTAR`` the classical
  :func:`~qlattice_planner.mapplan.astar.plan_astar_on_map` on the same lattice,
  primitives, costs and goal region; a kind is one enum member, its Nav2 plugin name
  in :data:`PLUGINS` and a branch in :func:`_plan_leg`.
- **Via-points** (``ComputePathThroughPoses``): the legs start -> goal 1 -> ... ->
  goal n are planned in order, each from the configuration the previous one
  reached, within one time limit; the path joins them (the junction pose once).
- **Big maps**: on a lattice of more than :data:`WINDOW_MIN_CELLS` cells a leg is
  planned on a window around its start and goal (:func:`planning_window`), grown
  4x whenever the goal is not connected to the start inside it, up to the whole
  grid: the classical cost-to-go then costs the window, not 25 million cells.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

from ..backends import MEMORY_FAILURE_MARKERS
from ..mapplan import MapPlanError, MapPlanOptions, MapPlanResult, PlannerKind, Pose2D, plan_on_map
from ..mapplan.astar import plan_astar_on_map
from ..maps.lattice_builder import LatticeGrid, window
from ..maps.moving import MetricObstacle
from ..results import Accounting, ErrorCode, Limit, PlanningError
from .request import MovingInputs, PlanRequest
from .windows import WINDOWS

#: Lattices of more cells than this are planned on windows around start and goal.
WINDOW_MIN_CELLS = 250_000
#: Cells added around the start-goal box of the first window, and at least this fraction
#: of the start-goal distance.
WINDOW_MARGIN_CELLS = 64
WINDOW_MARGIN_FRACTION = 0.5
__all__ = ["MEMORY_FAILURE_MARKERS", "JobResult", "MovingInputs", "PlanJob", "run_job"]
#: Side factor by which a window grows when the goal is not connected inside it.
WINDOW_GROWTH = 4


#: Nav2 ``<planner_id>.plugin`` names of the kinds (Nav2's own plugins are not ours).
PLUGINS: dict[str, PlannerKind] = {
    "qlattice_planner::GroverLatticePlanner": PlannerKind.GROVER,
    "qlattice_planner::LatticeAStarPlanner": PlannerKind.LATTICE_ASTAR,
}
#: The plugin name a planner id gets when its ``plugin`` parameter is not given.
DEFAULT_PLUGIN = "qlattice_planner::GroverLatticePlanner"


@dataclass(frozen=True)
class PlanJob:
    """One request as a planning process plans it: the node's
    :class:`~.request.PlanRequest` as it was handed on, and the map version, settings
    (version and values) and time it is planned with.

    ``timeout_s`` is the time the process may use; ``limit_s`` the request's own limit
    (``planning_timeout``) that messages name.
    """

    request: PlanRequest
    map_version: int
    settings_version: int
    settings: MapPlanOptions  #: without a timeout; ``timeout_s`` is this request's
    timeout_s: float | None
    limit_s: float | None = None

    @property
    def request_id(self) -> int:
        return self.request.request_id

    @property
    def start(self) -> Pose2D:
        return self.request.start

    @property
    def goal(self) -> Pose2D:
        return self.request.goal

    @property
    def via(self) -> tuple[Pose2D, ...]:
        return self.request.via

    @property
    def planner(self) -> PlannerKind:
        return self.request.head.kind

    @property
    def moving(self) -> MovingInputs:
        return self.request.moving

    @property
    def goals(self) -> tuple[Pose2D, ...]:
        """The goals in order (via-points, then the goal)."""
        return self.via + (self.goal,)


@dataclass(frozen=True)
class JobResult:
    """What the process answers: an error code (``NONE`` on success), a message, and
    the typed plan of every leg planned (without the cost-to-go grids, which stay in
    the process). ``window`` names the planning window on a big lattice."""

    request_id: int
    map_version: int
    settings_version: int
    code: ErrorCode
    message: str
    plan: MapPlanResult | None = None
    planning_time_s: float = 0.0
    legs: tuple[MapPlanResult, ...] = ()
    windows: tuple[str, ...] = ()

    @property
    def plans(self) -> tuple[MapPlanResult, ...]:
        """Every leg's plan (one for ComputePathToPose)."""
        return self.legs or (() if self.plan is None else (self.plan,))

    @property
    def path(self) -> list[list[float]] | None:
        """``[[x, y, yaw], ...]`` (metres, radians) on success, else None; legs joined,
        the pose where one ends and the next starts once."""
        if self.code is not ErrorCode.NONE or not self.plans:
            return None
        poses: list[list[float]] = []
        for i, leg in enumerate(self.plans):
            part = [list(map(float, p)) for p in leg.path]
            poses.extend(part if i == 0 else part[1:])
        return poses

    @property
    def path_times(self) -> list[float] | None:
        """The planned time of every pose of :attr:`path` (s from the plan start), legs one
        after the other; None when a leg has no step timing."""
        if self.code is not ErrorCode.NONE or not self.plans or \
                not all(leg.path_times_s for leg in self.plans):
            return None
        times: list[float] = []
        for i, leg in enumerate(self.plans):
            offset = times[-1] if times else 0.0
            part = [offset + t for t in leg.path_times_s]
            times.extend(part if i == 0 else part[1:])
        return times

    @property
    def warnings(self) -> list[str]:
        out = [f"leg {i + 1}: {w}" if len(self.plans) > 1 else w
               for i, leg in enumerate(self.plans) for w in leg.warnings]
        return out + [f"planned on {w}" for w in self.windows]

    @property
    def accounting(self) -> Accounting:
        return Accounting.combine(p.accounting for p in self.plans)


def _shifted(obstacles: tuple[MetricObstacle, ...], seconds: float) -> tuple[MetricObstacle, ...]:
    """The obstacles with the clock started ``seconds`` later (a later leg's start)."""
    if not seconds:
        return obstacles
    return tuple(replace(o, start_time_s=o.start_time_s - seconds) for o in obstacles)


def planning_window(grid: LatticeGrid, start: Pose2D, goal: Pose2D,
                    margin_cells: int) -> tuple[LatticeGrid, tuple[int, int]] | None:
    """The sub-grid holding the start and goal cells with ``margin_cells`` around their
    box (clipped to the grid), or None when it would be the whole grid or a pose lies
    outside (the planner then answers for the whole grid). A window of the same content
    as a recent one is that one (:mod:`.windows`)."""
    a = grid.world_to_cell(start.x_m, start.y_m)
    b = grid.world_to_cell(goal.x_m, goal.y_m)
    if a is None or b is None:
        return None
    w = abs(a[0] - b[0]) + 1 + 2 * margin_cells
    h = abs(a[1] - b[1]) + 1 + 2 * margin_cells
    if w >= grid.width and h >= grid.height:
        return None
    w, h = min(w, grid.width), min(h, grid.height)
    # the same window again (same content): the same grid object, so that what is built
    # once per grid (successor table, cost graphs) is reused
    return WINDOWS.window(grid, (*a, *b, w, h), lambda: window(grid, [a, b], w, h))


def _first_margin(grid: LatticeGrid, start: Pose2D, goal: Pose2D) -> int:
    span = math.hypot(goal.x_m - start.x_m, goal.y_m - start.y_m) / grid.lattice_resolution_m
    return max(WINDOW_MARGIN_CELLS, math.ceil(WINDOW_MARGIN_FRACTION * span))


def _plan_leg(grid: LatticeGrid, start: Pose2D, goal: Pose2D, options: MapPlanOptions,
              kind: PlannerKind, should_cancel: Callable[[], bool] | None,
              windows: list[str]) -> MapPlanResult:
    """One leg with the kind's planner, on windows of a big grid (grown until the goal
    is connected)."""
    if kind is PlannerKind.LATTICE_ASTAR:
        plan = plan_astar_on_map
    elif kind is PlannerKind.GROVER:
        plan = plan_on_map
    else:  # pragma: no cover - every kind has a branch
        raise MapPlanError(ErrorCode.INVALID_PLANNER, f"planner kind {kind.value} is not known")
    if grid.width * grid.height <= WINDOW_MIN_CELLS:
        return plan(grid, start, goal, options, should_cancel=should_cancel)
    t0 = time.perf_counter()
    margin = _first_margin(grid, start, goal)
    while True:
        found = planning_window(grid, start, goal, margin)
        if found is None:
            return plan(grid, start, goal, options, should_cancel=should_cancel)
        sub, (ox, oy) = found
        left = None if options.timeout_s is None else options.timeout_s - (time.perf_counter() - t0)
        if left is not None and left <= 0:
            raise TimeoutError
        result = plan(sub, start, goal, replace(options, timeout_s=left),
                      should_cancel=should_cancel)
        connected = result.cost_to_go_start_m is not None
        if connected or result.code is not ErrorCode.NO_VALID_PATH:
            windows.append(f"a {sub.width}x{sub.height} window at cell ({ox}, {oy}) of the "
                           f"{grid.width}x{grid.height} lattice")
            return result
        margin = margin * WINDOW_GROWTH + max(sub.width, sub.height)


def _timeout_detail(plans: list[MapPlanResult]) -> str:
    """What the time of a plan that hit its limit went to (from the plan's own report)."""
    if not plans:
        return "before the first leg was planned"
    t = plans[-1].times
    legs = f"leg {len(plans)}: " if len(plans) > 1 else ""
    return (f"{legs}{len(plans[-1].segments)} segments done; {t.cost_to_go_s:.2f} s classical "
            f"cost-to-go, {t.classical_s - t.cost_to_go_s:.2f} s other classical work, "
            f"{t.simulation_s:.2f} s in the Grover planner")


def run_job(grid: LatticeGrid, job: PlanJob,
            should_cancel: Callable[[], bool] | None = None) -> JobResult:
    """Plan one job on a lattice grid; never raises for a request's fault.

    MemoryError (the process's memory limit, RLIMIT_AS) answers QUBIT_BUDGET;
    resource estimates over budget answer QUBIT_BUDGET (TIMEOUT for time);
    anything unexpected answers UNKNOWN with the exception. A TIMEOUT message
    names the request's limit and what the time went to.
    """
    t0 = time.perf_counter()
    legs: list[MapPlanResult] = []
    windows: list[str] = []

    def answer(code: ErrorCode, message: str) -> JobResult:
        plans = tuple(replace(p, cost_to_go=None) for p in legs)
        if code is ErrorCode.TIMEOUT:
            limit = job.limit_s if job.limit_s is not None else job.timeout_s
            message = (f"planning_timeout {limit:g} s reached: {_timeout_detail(legs)}"
                       + (f" ({message})" if message else ""))
        return JobResult(job.request_id, job.map_version, job.settings_version, code, message,
                         plans[-1] if plans else None, time.perf_counter() - t0,
                         plans if len(job.goals) > 1 else (), tuple(windows))

    start = job.start
    elapsed_s = 0.0  # when the leg starts: moving obstacles keep absolute time across legs
    try:
        for i, goal in enumerate(job.goals):
            left = None if job.timeout_s is None else job.timeout_s - (time.perf_counter() - t0)
            if left is not None and left <= 0:
                return answer(ErrorCode.TIMEOUT, "")
            options = replace(job.settings, timeout_s=left,
                              moving_obstacles=_shifted(job.moving.obstacles, elapsed_s))
            result = _plan_leg(grid, start, goal, options, job.planner, should_cancel, windows)
            legs.append(result)
            code = result.code
            if code is not ErrorCode.NONE:
                where = f"leg {i + 1} of {len(job.goals)}: " if len(job.goals) > 1 else ""
                # the deadline's own message names the time that was left, not the limit
                message = "" if result.limit is Limit.TIME else result.message
                return answer(code, message if code is ErrorCode.TIMEOUT else where + message)
            x, y, yaw = result.path[-1]
            start = Pose2D(float(x), float(y), float(yaw))
            elapsed_s += result.path_times_s[-1] if result.path_times_s else 0.0
    except TimeoutError:
        return answer(ErrorCode.TIMEOUT, "")
    except MapPlanError as exc:
        where = f"leg {len(legs) + 1} of {len(job.goals)}: " if len(job.goals) > 1 else ""
        return answer(exc.code, where + exc.message)
    except PlanningError as exc:   # budgets (QUBIT_BUDGET, TIMEOUT), Aer's memory, bad input
        return answer(exc.code, exc.message)
    except MemoryError as exc:
        return answer(ErrorCode.QUBIT_BUDGET, f"the planning process ran out of its memory "
                                              f"limit (max_memory_mb): {exc or 'MemoryError'}")
    except Exception as exc:  # a bug or an unforeseen input: answered, never fatal
        return answer(ErrorCode.UNKNOWN, f"internal error while planning: {exc!r}")
    return answer(ErrorCode.NONE, "")
