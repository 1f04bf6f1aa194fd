"""The CommonRoad benchmark's reference planner (CommonRoad's reactive planner): its
reference path covers a whole horizon ahead, and its trajectory goes through the same
drivability-checker verdict as the project's planners (solved only when every check
passes). The planner's run is skipped without the commonroad extras."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from benchmarks.commonroad_reference import extended


@settings(max_examples=40, deadline=None)
@given(st.floats(-math.pi, math.pi), st.floats(0.5, 50), st.floats(0, 300))
def test_extension_keeps_the_end_directions(heading, back_m, ahead_m):
    direction = np.array([math.cos(heading), math.sin(heading)])
    points = np.array([[0.0, 0.0], [1.0, 0.5], [2.0, 0.0]]) @ np.array(
        [[direction[0], direction[1]], [-direction[1], direction[0]]])
    out = extended(points, back_m, ahead_m)
    assert np.allclose(out[1:-1], points)
    assert math.isclose(np.linalg.norm(out[0] - points[0]), back_m, rel_tol=1e-9)
    assert math.isclose(np.linalg.norm(out[-1] - points[-1]), ahead_m, rel_tol=1e-9, abs_tol=1e-9)
    before, after = points[0] - points[1], points[-1] - points[-2]
    assert np.cross(out[0] - points[0], before) == pytest.approx(0, abs=1e-6)
    assert np.cross(out[-1] - points[-1], after) == pytest.approx(0, abs=1e-6)


@pytest.mark.slow
def test_reference_result_is_the_checkers_verdict(tmp_path):
    pytest.importorskip("commonroad_rp.reactive_planner")
    pytest.importorskip("commonroad_dc.feasibility.solution_checker")
    pytest.importorskip("triangle")
    import helpers_commonroad as cr_helpers

    from benchmarks.commonroad_reference import plan_reference
    from qlattice_planner.commonroad import planner as crp
    from qlattice_planner.commonroad.solution import Check
    problem = crp.load_problem(cr_helpers.straight(tmp_path))
    ref = plan_reference(problem, 60.0)
    # a straight empty road: the reactive planner drives it, and the same verdict as the
    # project's planners (every check, run again here) accepts it
    assert ref.status is crp.RoadPlanStatus.SOLVED, ref.message
    assert ref.cycles >= 1 and ref.num_states >= 2
    assert ref.verdict is not None and {c.check for c in ref.verdict.checks} == set(Check)
    assert all(c.passed for c in ref.verdict.checks)
