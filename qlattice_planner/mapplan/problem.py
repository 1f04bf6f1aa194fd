"""One segment's search problem: its window, the terminal cost T of its configurations
and the goal sets to try, in order (see :mod:`.segment`).

Every goal set holds only configurations some sequence of the segment ends in.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..classical.lattice_astar import cost_per_cell
from ..lattice import Configuration
from .goals import GoalRegion
from .kinds import GoalSetKind
from .potential import terminal_costs
from .segment import GoalSet, Window, make_window, margins, orient_classes, route_ladder
from .state import PlanInputs, PlanState
from .timed import with_moving_obstacles


@dataclass(frozen=True)
class SegmentProblem:
    """A segment's window, the terminal cost T (classes, h, w) of its configurations and
    the goal sets to search, in order."""

    window: Window
    terminal: np.ndarray
    goal_sets: list[GoalSet]


def _region_goals(region: GoalRegion, win: Window) -> np.ndarray | None:
    """bool (classes, h, w): the goal region's configurations a segment can end in."""
    ox, oy = win.offset
    cells = region.cells[oy:oy + win.grid.height, ox:ox + win.grid.width]
    if not cells.any():
        return None
    mask = np.zeros((len(win.scenario.lattice.classes),) + cells.shape, dtype=bool)
    for c in region.classes:
        mask[c] = cells
    if win.ends is not None:
        mask &= win.ends
    return mask if mask.any() else None


def _orient_goal_set(inputs: PlanInputs, cur: Configuration, cells: np.ndarray,
                     ends: np.ndarray) -> GoalSet | None:
    """At a goal cell with the wrong heading: goal cells whose class is closer to the
    goal yaw than the current one."""
    prims, region, goal_yaw = inputs.primitives, inputs.region, inputs.goal.yaw_rad
    closer = orient_classes(prims, goal_yaw, cur.c) if goal_yaw is not None else []
    mask = np.zeros((len(prims.classes),) + cells.shape, dtype=bool)
    for c in closer:
        if c not in region.classes:
            mask[c] = cells
    mask &= ends
    return GoalSet(GoalSetKind.ORIENT, 0.0, mask) if mask.any() else None


def _route_goal_sets(inputs: PlanInputs, state: PlanState, win: Window, terminal: np.ndarray,
                     t_cur: float, ends: np.ndarray, depth: int) -> list[GoalSet]:
    """The progress goal sets of the on-route ladder (:data:`.segment.ROUTE_LADDER`):
    ends that lower T by a margin and whose excess (T(e) + |e - start| - T(start), a
    lower bound of how much worse than perfect progress a sequence to e is) is small."""
    ws = win.scenario.start
    ys, xs = np.mgrid[0:win.grid.height, 0:win.grid.width]
    ratio = cost_per_cell(inputs.primitives)
    h_start = state.potential.at(state.cur)   # without the start's misalignment
    excess = terminal + ratio * np.hypot(xs - ws.x, ys - ws.y)[None] - h_start
    progress = t_cur - terminal
    out = []
    for k, (margin, most) in enumerate(route_ladder(depth, inputs.primitives)):
        mask = ends & (progress >= margin) & (excess <= most)
        if mask.any():
            out.append(GoalSet(GoalSetKind.PROGRESS, margin, mask, k, most))
    return out


def segment_problem(inputs: PlanInputs, state: PlanState, depth: int,
                    orienting: bool) -> SegmentProblem:
    """The problem of a segment of ``depth`` steps from the current configuration; goal
    sets in order: the goal region, then orient (``orienting``), the adaptive policy's
    "any decrease", or the on-route ladder, and among moving obstacles "hold" last."""
    prims, options, region, cur = inputs.primitives, inputs.options, inputs.region, state.cur
    win = make_window(inputs.grid, prims, cur, depth, options.cost_weight,
                      f"segment {len(state.segments)}", inputs.table)
    if options.moving_obstacles:
        with_moving_obstacles(win, options, state.steps_done)
    ox, oy = win.offset
    cells = region.cells[oy:oy + win.grid.height, ox:ox + win.grid.width]
    terminal = terminal_costs(state.potential, prims, win, cells, inputs.goal.yaw_rad,
                              region.classes)
    ws = win.scenario.start
    t_cur = float(terminal[ws.c, ws.y, ws.x])
    ends = win.ends if win.ends is not None else np.ones(terminal.shape, dtype=bool)
    goal_sets: list[GoalSet] = []
    region_goals = _region_goals(region, win)
    if region_goals is not None:   # promises perfect progress: measured worse, try more
        goal_sets.append(GoalSet(GoalSetKind.GOAL, 0.0, region_goals, excess_cells=0.0))
    if orienting:
        orient = _orient_goal_set(inputs, cur, cells, ends)
        goal_sets += [] if orient is None else [orient]
    elif inputs.adaptive:
        below = (terminal < t_cur - margins(depth, prims)[-1]) & ends
        if below.any():
            goal_sets.append(GoalSet(GoalSetKind.PROGRESS, 0.0, below, 0))
    else:
        goal_sets += _route_goal_sets(inputs, state, win, terminal, t_cur, ends, depth)
    if win.scenario.moving_obstacles:
        # among moving obstacles, last: ends no worse than here, so that the vehicle can
        # wait (or step aside) until the way is clear (see :mod:`.timed`)
        hold = (terminal <= t_cur + 1e-9) & ends
        if hold.any():
            goal_sets.append(GoalSet(GoalSetKind.HOLD, 0.0, hold))
    return SegmentProblem(win, terminal, goal_sets)
