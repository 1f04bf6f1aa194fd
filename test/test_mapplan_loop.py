"""The map planner's loop driven step by step (prepare, check_stop, step, finish), checked
against facts recomputed here from the plan state and the grid."""

import math
import time
from pathlib import Path

import numpy as np
import pytest

from qlattice_planner.lattice import PrimitiveSet, make_primitive
from qlattice_planner.mapplan import MapPlanOptions, Pose2D, plan_on_map
from qlattice_planner.mapplan.kinds import GoalSetKind
from qlattice_planner.mapplan.planner import check_stop, finish, initial_end, prepare, step
from qlattice_planner.mapplan.state import PlanEnd, StopToken
from qlattice_planner.maps import load_map_yaml, map_to_occupied
from qlattice_planner.maps.model import MapData
from qlattice_planner.planning import PlannerConfig
from qlattice_planner.results import ErrorCode

LSE = Path(__file__).parent / "data" / "maps" / "lse_arena" / "lse_arena.yaml"
IDEAL = PlannerConfig(backend="ideal", policy="bbht", shots=8, seed=3)


def four_connected() -> PrimitiveSet:
    moves = [(1, 0), (0, 1), (-1, 0), (0, -1)]
    return PrimitiveSet(("default",), (tuple(make_primitive(dx, dy, 0, 0) for dx, dy in moves),))


@pytest.fixture(scope="module")
def grid():
    return map_to_occupied(load_map_yaml(LSE), 0.1, robot_radius_m=0.1)


def drive(grid, start, goal, options, should_cancel=None, progress=None):
    """plan_on_map's loop written out, checking the state after every step."""
    t0 = time.perf_counter()
    inputs, state = prepare(grid, start, goal, options, StopToken(should_cancel, None),
                            progress, t0)
    assert state.cur == inputs.origin and state.visited == {inputs.origin}
    end = initial_end(inputs, state)
    ends = []
    while end is None and (end := check_stop(inputs, state)) is None:
        before = len(state.segments)
        end = step(inputs, state)
        if len(state.segments) == before:
            continue
        seg = state.segments[-1]
        # the state moved to the segment's end, its steps are those of every segment
        assert seg.end == inputs.conf(state.cur)
        assert len(state.steps) == sum(len(s.codes) for s in state.segments)
        assert state.steps_done == len(state.timed) == len(state.steps)
        # each executed step starts where the previous ended, inside the free grid
        for (a, pa), (b, _) in zip(state.steps, state.steps[1:]):
            assert (a.x + pa.dx, a.y + pa.dy) == (b.x, b.y)
            assert not grid.occupied[b.y, b.x]
        if seg.goal_set is GoalSetKind.PROGRESS:   # a progress end lowers the cost-to-go
            assert seg.cost_to_go_end < seg.cost_to_go_start
        ends.append(seg.end)
    assert isinstance(end, PlanEnd)
    return finish(inputs, state, end), ends


def test_the_written_out_loop_is_plan_on_map(grid):
    options = MapPlanOptions(four_connected(), depth=3, config=IDEAL)
    s, g = Pose2D(0.45, 0.45), Pose2D(3.35, 2.45)
    driven, ends = drive(grid, s, g, options)
    whole = plan_on_map(grid, s, g, options)
    assert driven.code is ErrorCode.NONE and driven.reached
    assert driven.path == whole.path and driven.cost == whole.cost
    assert [x.codes for x in driven.segments] == [x.codes for x in whole.segments]
    assert len(set(map(tuple, ends))) == len(ends)   # no segment end twice
    # the path's cost is the primitives' length on 4-connected unit moves
    assert driven.cost == pytest.approx(sum(len(x.codes) for x in driven.segments))
    last = driven.segments[-1].end
    assert math.hypot((last[0] + 0.5) * 0.1 - g.x_m, (last[1] + 0.5) * 0.1 - g.y_m) \
        <= options.goal_tolerance_m + 1e-9


def test_a_cancel_after_the_first_segment_keeps_it(grid):
    options = MapPlanOptions(four_connected(), depth=3, config=IDEAL)
    reports = []   # progress after each segment; the cancel comes with the first

    result, ends = drive(grid, Pose2D(0.45, 0.45), Pose2D(3.35, 2.45), options,
                         lambda: bool(reports), reports.append)
    assert result.code is ErrorCode.CANCELED and not result.reached
    assert len(result.segments) == len(ends) == len(reports) == 1
    assert reports[0].segments_done == 1
    assert reports[0].distance_left_m < reports[0].cost_to_go_start_m
    # the path ends where the executed segments end
    x, y = result.segments[-1].end[:2]
    assert np.allclose(result.path[-1][:2], grid.cell_center(x, y))


def test_a_goal_behind_a_wall_ends_before_any_segment():
    occ = np.zeros((12, 12), dtype=np.int8)
    occ[:, 6] = 100   # a wall across the map: the goal side is not connected
    walled = map_to_occupied(MapData(occ, 1.0), 1.0)
    options = MapPlanOptions(four_connected(), depth=3, config=IDEAL)
    inputs, state = prepare(walled, Pose2D(1.5, 1.5), Pose2D(10.5, 1.5), options,
                            StopToken(None, None), None, time.perf_counter())
    end = initial_end(inputs, state)
    assert end is not None and end.code is ErrorCode.NO_VALID_PATH
    assert math.isinf(inputs.h0) and not state.segments
