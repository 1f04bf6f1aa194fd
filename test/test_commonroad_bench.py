"""bench_commonroad's accounting: a problem the road lattice cannot take counts as a failure
of the planner (UNSUPPORTED), a file without a planning problem is listed and not counted.
Scenarios are built with commonroad-io (no scenario file is copied). Skipped without the
commonroad extra."""

from __future__ import annotations

import pytest

pytest.importorskip("commonroad_dc.feasibility.solution_checker")
pytest.importorskip("triangle")

import helpers_commonroad as cr_helpers  # noqa: E402

from benchmarks import bench_commonroad as bench  # noqa: E402
from qlattice_planner.commonroad.options import RoadPlanOptions  # noqa: E402


def _options() -> RoadPlanOptions:
    return RoadPlanOptions.defaults().replaced(timeout_s=30.0, seed=0)


def test_a_heading_off_the_route_counts_as_a_failure(tmp_path):
    scenario, problems = cr_helpers.road_scenario("Skewed", 20.0, 10.0, (140.0, 170.0))
    problems.planning_problem_dict[1].initial_state.orientation = 0.3   # > 0.1 rad off
    path = cr_helpers.write_scenario(scenario, problems, tmp_path / "skewed.xml")
    row = bench.run_one(path, bench.BenchPlanner.ASTAR, _options())
    assert row.status == bench.UNSUPPORTED, row.message
    assert "initial heading" in row.message
    assert row.counted
    total = bench.summary([row], bench.BenchPlanner.ASTAR, 20)
    assert (total.scenarios, total.found, total.checker_valid) == (1, 0, 0)


def test_a_file_without_a_planning_problem_is_not_counted(tmp_path):
    from commonroad.planning.planning_problem import PlanningProblemSet
    scenario, _ = cr_helpers.road_scenario("Empty", 20.0, 10.0, (140.0, 170.0))
    path = cr_helpers.write_scenario(scenario, PlanningProblemSet([]), tmp_path / "empty.xml")
    row = bench.run_one(path, bench.BenchPlanner.ASTAR, _options())
    assert row.status == bench.INPUT_ERROR
    assert "no planning problem" in row.message
    assert not row.counted
    assert bench.summary([row], bench.BenchPlanner.ASTAR, 20).scenarios == 0
