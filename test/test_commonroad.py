"""CommonRoad in and out: primitives checked by the drivability checker's feasibility test,
scenario loading, solution round trip, checker-valid plans of A* and Grover on small
scenarios built with commonroad-io, a scenario whose solutions must wait, and no invalid
trajectory returned as success. Skipped without the commonroad extra."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("commonroad_dc.feasibility.solution_checker")
pytest.importorskip("triangle")

import helpers_commonroad as cr_helpers  # noqa: E402

from qlattice_planner.commonroad import planner as crp  # noqa: E402
from qlattice_planner.commonroad.lattice import RoadLattice  # noqa: E402
from qlattice_planner.commonroad.problem import CommonRoadInputError, rectangle_discs  # noqa: E402
from qlattice_planner.commonroad.solution import (  # noqa: E402
    Check,
    check_solution,
    read_solution,
    write_solution,
)
from qlattice_planner.planning import PlannerConfig  # noqa: E402
from qlattice_planner.vehicle import KSParameters, MoveKind, integrate_ks  # noqa: E402
from qlattice_planner.vehicle.primitives import class_moves  # noqa: E402


@pytest.fixture(scope="module")
def scenarios(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cr")
    return {"straight": cr_helpers.straight(tmp), "slower": cr_helpers.slower_car(tmp),
            "crossing": cr_helpers.crossing(tmp), "dir": tmp}


@pytest.fixture(scope="module")
def prims():
    return crp.primitives_for(0.1)


def _options(planner: crp.RoadPlannerKind) -> crp.RoadPlanOptions:
    return crp.RoadPlanOptions.defaults().replaced(planner=planner.value)


ASTAR = _options(crp.RoadPlannerKind.ASTAR)


def _ks_trajectory(states: np.ndarray):
    from commonroad.scenario.state import KSState
    from commonroad.scenario.trajectory import Trajectory
    return Trajectory(0, [KSState(position=np.array(r[:2]), steering_angle=r[2], velocity=r[3],
                                  orientation=r[4], time_step=k) for k, r in enumerate(states)])


def test_cached_primitives_are_the_published_vehicle_and_regenerate(prims):
    published = KSParameters.published()
    assert prims.vehicle == published
    assert prims.max_moves <= 7            # 3 qubits a step with the null code
    for i in (0, 12):                      # the file holds what the generator makes
        again = class_moves(prims.spec, published, i)
        assert [p.kind for p in again] == [p.kind for p in prims.by_class[i]]
        for a, b in zip(again, prims.by_class[i]):
            assert np.allclose(a.array(), b.array(), atol=1e-8)
    assert prims.move(0, MoveKind.KEEP).array()[:, 0].max() == 0.0    # class 0 waits
    assert prims.move(1, MoveKind.SHIFT_LEFT) is None  # no lateral shift at 2 m/s
    assert prims.move(12, MoveKind.SHIFT_LEFT) is not None


def test_primitive_states_follow_their_inputs(prims):
    """Each stored state list is what the KS model gives for the stored inputs (integrated
    again here with 4x the sub-steps would differ by < 1e-6 m)."""
    for moves in prims.by_class[::5]:
        for p in moves:
            start = np.array([0.0, 0.0, 0.0, prims.spec.speed_mps(p.start_class), 0.0])
            again = integrate_ks(prims.vehicle, start, np.array(p.inputs), prims.spec.dt_s)
            assert np.allclose(again, p.array(), atol=1e-7)
            end = p.array()[-1]
            assert abs(end[2]) < 1e-9 and abs(end[4]) < 1e-9        # aligned, zero steering
            assert math.isclose(end[3], prims.spec.speed_mps(p.end_class), abs_tol=1e-9)
            assert math.isclose(end[1], p.lateral_cells * prims.spec.lateral_cell_m,
                                abs_tol=1e-6)


def test_drivability_checker_finds_chained_primitives_feasible(prims):
    """Every move of a highway class, chained, is KS-feasible for the BMW 320i according to
    commonroad_dc's own feasibility checker."""
    from commonroad.common.solution import VehicleType
    from commonroad_dc.feasibility.feasibility_checker import trajectory_feasibility
    from commonroad_dc.feasibility.vehicle_dynamics import VehicleDynamics
    rows = [np.array([0.0, 0.0, 0.0, prims.spec.speed_mps(12), 0.0])]
    for kind in (MoveKind.SHIFT_LEFT, MoveKind.SHIFT_RIGHT, MoveKind.KEEP, MoveKind.SLOW_DOWN):
        cls = int(round(rows[-1][3] / prims.spec.speed_step_mps))
        rel = prims.move(cls, kind).array().copy()
        rel[:, :2] += rows[-1][:2]
        rows.extend(rel)
    rows.extend(prims.move(11, MoveKind.BRAKE_HARD).array()
                + np.array([rows[-1][0], rows[-1][1], 0, 0, 0]))
    feasible, _ = trajectory_feasibility(_ks_trajectory(np.asarray(rows)),
                                         VehicleDynamics.KS(VehicleType.BMW_320i), 0.1)
    assert feasible


@settings(max_examples=60, deadline=None)
@given(st.floats(0.5, 20), st.floats(0.3, 5), st.floats(-math.pi, math.pi),
       st.floats(-1, 1), st.floats(-1, 1))
def test_rectangle_discs_cover_the_rectangle(length, width, heading, u, v):
    centers, radii = rectangle_discs(np.zeros(2), heading, length, width)
    c, s = math.cos(heading), math.sin(heading)
    point = np.array([u * length / 2 * c - v * width / 2 * s, u * length / 2 * s + v * width / 2 * c])
    assert (np.linalg.norm(centers - point, axis=1) <= radii + 1e-9).any()


def test_scenario_loading(scenarios):
    problem = crp.load_problem(scenarios["slower"])
    assert problem.dt_s == pytest.approx(0.1)
    assert problem.start_xy == (10.0, cr_helpers.LANE_WIDTH_M / 2) and problem.start_speed_mps == 20.0
    assert problem.goals[0].time_steps == (0, 150) and problem.goals[0].position is not None
    cover = problem.obstacles_at(0)
    assert len(cover.radii) and cover.centers[:, 0].min() < 40 < cover.centers[:, 0].max()
    at_50 = problem.obstacles_at(50)      # the car moved 12 m/s x 5 s
    assert at_50.centers[:, 0].mean() == pytest.approx(40 + 60, abs=0.1)
    with pytest.raises(CommonRoadInputError, match="no planning problem 7"):
        crp.load_problem(scenarios["slower"], 7)


@pytest.mark.parametrize("planner", [
    crp.RoadPlannerKind.ASTAR,
    pytest.param(crp.RoadPlannerKind.GROVER, marks=pytest.mark.slow)])  # ~10-28 s here
def test_plans_are_checker_valid(scenarios, planner):
    problem = crp.load_problem(scenarios["slower"])
    result, solution = crp.plan_problem(problem, _options(planner), config=PlannerConfig(seed=3))
    assert result.status is crp.RoadPlanStatus.SOLVED, result.message
    assert result.verdict is not None and result.verdict.valid
    assert {c.check for c in result.verdict.checks} == set(Check)
    assert result.cost_jb1 is not None and result.cost_jb1 > 0
    if planner is crp.RoadPlannerKind.GROVER:
        assert result.segments and all(s.found for s in result.segments)
        assert all(0 < s.circuit_qubits <= 28 for s in result.segments)


def test_a_tight_turn_is_driven_within_the_steering_rate(scenarios):
    """A junction-radius turn at 6 m/s: keeping the speed through it needs about 0.48 rad/s
    of steering rate from the road's curvature change alone (the BMW 320i allows 0.4); the
    lattice drops such moves, so the plan slows down and the checker's KS feasibility
    accepts it (before the steering-rate test it was INVALID)."""
    from qlattice_planner.commonroad.lattice import STEERING_RATE_SHARE
    problem = crp.load_problem(cr_helpers.curve(scenarios["dir"]))
    result, _ = crp.plan_problem(problem, ASTAR)
    assert result.status is crp.RoadPlanStatus.SOLVED, result.message
    assert result.plane is not None
    vehicle = crp.primitives_for(problem.dt_s).vehicle
    rate = np.abs(np.diff(result.plane[:, 2])) / problem.dt_s
    assert rate.max() <= STEERING_RATE_SHARE * vehicle.steering_rate_max_rad_s + 1e-9
    assert np.abs(result.plane[:, 2]).max() > 0.2      # it did drive the turn


def test_a_route_starting_off_the_vehicles_heading_gives_way_to_its_own_lanelet():
    from qlattice_planner.commonroad.frenet import ReferencePath
    from qlattice_planner.commonroad.problem import route_polyline
    scenario, problems = cr_helpers.overlapping_start(0.3)
    problem = problems.planning_problem_dict[1]
    path = ReferencePath.from_polyline(route_polyline(scenario, problem))
    _, lateral, heading = path.project(3.0, 0.0)
    assert abs(heading) < 0.05 and abs(lateral) < 0.05


@pytest.mark.skipif(not hasattr(__import__("os"), "fork"), reason="needs fork")
def test_a_check_that_crashes_its_process_fails_and_the_caller_lives_on():
    import os
    import signal

    from qlattice_planner.commonroad.solution import isolated

    def crash():   # pytest's faulthandler would print a "Fatal Python error" into the log
        import faulthandler
        faulthandler.disable()
        os.kill(os.getpid(), signal.SIGSEGV)

    def raises():
        raise ValueError("no lanelet\nsecond line")

    assert isolated(crash) == (False, "the drivability checker crashed (SIGSEGV)")
    assert isolated(raises) == (False, "ValueError: no lanelet")
    assert isolated(lambda: 1) == (True, "")
    assert isolated(lambda: []) == (False, "")


def test_grover_falls_back_to_shallower_segments(scenarios, monkeypatch):
    """Where depth-3 segments find no plan, the planner tries depth 2 and reports every
    segment that ran; the real depth-2 run must then be checker-valid."""
    from qlattice_planner.commonroad import planner as module
    real = module.plan_grover
    depths, reported = [], []

    def fail_at_three(lattice, depth, config, deadline, should_cancel):
        depths.append(depth)
        steps, reports, why = real(lattice, depth, config, deadline, should_cancel)
        reported.append(len(reports))
        return ([], reports, "no goal within the horizon") if depth == 3 else (steps, reports,
                                                                                why)

    monkeypatch.setattr(module, "plan_grover", fail_at_three)
    problem = crp.load_problem(scenarios["straight"])
    options = _options(crp.RoadPlannerKind.GROVER).replaced(depth=3)
    result, _ = crp.plan_problem(problem, options, config=PlannerConfig(seed=3))
    assert depths == [3, 2]
    assert result.status is crp.RoadPlanStatus.SOLVED, result.message
    assert len(result.segments) == sum(reported) and reported[0] > 0


def test_solution_round_trip(scenarios, tmp_path):
    problem = crp.load_problem(scenarios["straight"])
    result, solution = crp.plan_problem(problem, ASTAR, check=False)
    path = write_solution(solution, tmp_path / "solution.xml")
    back = read_solution(path)
    a = solution.planning_problem_solutions[0]
    b = back.planning_problem_solutions[0]
    assert (b.vehicle_model, b.vehicle_type, b.cost_function) == \
        (a.vehicle_model, a.vehicle_type, a.cost_function)
    assert len(b.trajectory.state_list) == len(a.trajectory.state_list) == result.num_states
    for s, t in zip(a.trajectory.state_list, b.trajectory.state_list):
        assert s.time_step == t.time_step
        assert np.allclose(s.position, t.position) and math.isclose(s.velocity, t.velocity)
        assert math.isclose(s.orientation, t.orientation, abs_tol=1e-12)


def _passing_step(result, x_line: float) -> int:
    """First time step the vehicle's centre is past x_line."""
    return int(np.argmax(result.plane[:, 0] > x_line))


def test_crossing_car_must_be_waited_for(scenarios, tmp_path):
    """With a car crossing ahead the valid plan passes the crossing later than the plan on
    the same road without it (the independent fact: the free road's own optimum)."""
    problem = crp.load_problem(scenarios["crossing"])
    result, _ = crp.plan_problem(problem, ASTAR)
    assert result.solved, result.message
    scen, pps = cr_helpers.road_scenario("Free", 38.0, 0.0, (70.0, 100.0), lanes=1, goal_steps=(0, 120))
    free = cr_helpers.write_scenario(scen, pps, tmp_path / "free.xml")
    free_result, _ = crp.plan_problem(crp.load_problem(free), ASTAR, check=False)
    assert _passing_step(result, 50.0) > _passing_step(free_result, 50.0) + 5
    assert result.lattice_cost > free_result.lattice_cost


def test_a_trajectory_the_checker_rejects_is_not_success(scenarios, monkeypatch):
    """Blind to traffic, the planner drives into the slower car; the checker's collision
    verdict makes it INVALID, never SOLVED."""
    problem = crp.load_problem(scenarios["slower"])
    monkeypatch.setattr(RoadLattice, "_collides",
                        lambda self, configs, ok, step: np.zeros(ok.shape, dtype=bool))
    result, solution = crp.plan_problem(problem, ASTAR)
    assert result.status is crp.RoadPlanStatus.INVALID
    failed = {c.check for c in result.verdict.failed}
    assert Check.COLLISION in failed and "collision" in result.message
    lattice = RoadLattice.build(problem, crp.primitives_for(0.1))
    assert not check_solution(lattice.problem, solution).valid


def test_cli_exit_codes(scenarios, capsys):
    from qlattice_planner.cli import main
    assert main(["commonroad", str(scenarios["straight"]), "--planner", "astar", "--json"]) == 0
    assert '"status": "solved"' in capsys.readouterr().out
    assert main(["commonroad", str(scenarios["dir"] / "missing.xml")]) == 2
    assert "no such scenario file" in capsys.readouterr().err
    assert main(["commonroad", str(scenarios["straight"]), "--planning-problem", "9"]) == 2
    scen, pps = cr_helpers.road_scenario("Far", 10.0, 10.0, (280.0, 299.0), goal_steps=(0, 30))
    far = cr_helpers.write_scenario(scen, pps, scenarios["dir"] / "far.xml")
    assert main(["commonroad", str(far), "--planner", "astar"]) == 1   # 270 m in 3 s: none
    assert "not_found" in capsys.readouterr().out


def test_grover_segment_marks_exactly_the_valid_sequences(scenarios):
    """The segment's scenario (window lattice, adopted step tables) has exactly the
    solutions a brute-force walk of all 8^d code sequences on the road lattice finds: each
    move valid in its own step by RoadLattice.valid_moves, the end in the goal set."""
    import itertools

    from qlattice_planner.classical import enumerate_sequences
    from qlattice_planner.commonroad import grover
    from qlattice_planner.commonroad.lattice import MOVES
    problem = crp.load_problem(scenarios["slower"])
    lattice = RoadLattice.build(problem, crp.primitives_for(0.1))
    start, k0, depth = (0, 0, lattice.start_class), 1, 3
    reach = grover._reach(lattice, start, k0, depth)
    _, goals = grover._goal_set(lattice, reach, k0, depth)
    win = grover._window(lattice, reach, start, k0, depth, goals)
    goal_set = {tuple(g) for g in goals.tolist()}
    count = 0
    for codes in itertools.product(range(8), repeat=depth):
        cur, ok = np.array(start), True
        for q, code in enumerate(codes):
            wclass = int(cur[2]) - win.class_lo
            if not 0 <= wclass < len(win.codes) or code > len(win.codes[wclass]) or \
                    (code == 0 and int(cur[2]) != win.frame_class):
                ok = False
                break
            mv = MOVES.index(win.move_of(wclass, code))
            if not lattice.valid_moves(cur[None], k0 + q)[0, mv]:
                ok = False
                break
            cur = lattice.move_targets(cur[None])[0, mv]
        count += ok and tuple(int(v) for v in cur) in goal_set
    assert count > 0
    assert enumerate_sequences(win.scenario).num_solutions == count
    other = next(c for c in range(len(win.codes)) if c + win.class_lo != win.frame_class)
    assert not win.scenario.step_tables(0).valid[0, other * win.scenario.lattice.width
                                                 * win.scenario.lattice.height]


def test_a_tiny_timeout_bounds_the_whole_command(scenarios, capsys):
    """--timeout covers loading too: a limit shorter than reading the scenario answers
    TIMEOUT (the forked command's bound), exit status 1, JSON and text alike."""
    from qlattice_planner.cli import main
    from qlattice_planner.cli.deadline import EXIT_TIMEOUT
    path = str(scenarios["slower"])
    assert main(["commonroad", path, "--timeout", "0.001"]) == EXIT_TIMEOUT
    assert "TIMEOUT" in capsys.readouterr().out
    assert main(["commonroad", path, "--timeout", "0.001", "--json"]) == EXIT_TIMEOUT
    assert '"status": "TIMEOUT"' in capsys.readouterr().out


def test_every_stage_checks_the_deadline(scenarios, capsys):
    """In the work itself (no fork): a deadline already passed stops reading the problem
    (CommonRoadTimeoutError, the TIMEOUT code) and planning (a TIMEOUT result, no solution)."""
    import time

    from qlattice_planner.cli import build_parser
    from qlattice_planner.cli.commonroad import cmd_commonroad
    from qlattice_planner.results import ErrorCode, Limit
    past = time.perf_counter() - 1.0
    with pytest.raises(crp.CommonRoadTimeoutError) as info:
        crp.load_problem(scenarios["slower"], deadline_s=past)
    assert info.value.code is ErrorCode.TIMEOUT and info.value.limit is Limit.TIME
    problem = crp.load_problem(scenarios["slower"])
    result, solution = crp.plan_problem(problem, ASTAR, deadline_s=past)
    assert result.status is crp.RoadPlanStatus.TIMEOUT and solution is None
    assert "time limit passed while" in result.message
    args = build_parser(["commonroad"]).parse_args(["commonroad", str(scenarios["slower"])])
    assert cmd_commonroad(args, deadline_s=past) == 1
    assert "TIMEOUT" in capsys.readouterr().out


def test_primitives_are_the_cached_file_of_the_scenarios_dt():
    """Each dt's file is used as generated (its own primitive duration: 6 steps at dt 0.2),
    whatever planner the options name."""
    from qlattice_planner.params.files import config_dir
    from qlattice_planner.vehicle import load_primitives
    path = config_dir() / "primitives" / "car" / "ks_vehicle2_dt0.2.json"
    cached = load_primitives(path)
    for planner in crp.RoadPlannerKind:
        got = crp.primitives_for(0.2, _options(planner))
        assert got.spec == cached.spec and got.vehicle == cached.vehicle
        assert [len(m) for m in got.by_class] == [len(m) for m in cached.by_class]
