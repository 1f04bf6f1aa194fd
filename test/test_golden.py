"""Outputs pinned across refactors: CLI JSON, the node's status summary, the action codes.

Each case runs a seeded, deterministic request and compares its output with the JSON file
of the same name in ``test/data/golden/`` after dropping what varies from run to run (wall
times). ``QLATTICE_REGEN_GOLDEN=1 pytest test/test_golden.py`` rewrites the files; do that
only for a change that is meant to change an output, and say so in its commit.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import pytest

from qlattice_planner.cli import main

DATA = Path(__file__).parent / "data"
GOLDEN = DATA / "golden"
LSE = str(DATA / "maps" / "lse_arena" / "lse_arena.yaml")
REGEN = os.environ.get("QLATTICE_REGEN_GOLDEN") == "1"

#: Keys whose values are wall-clock measurements (dropped before comparing).
VOLATILE = {"time", "seconds"}


def stable(value):
    """``value`` without wall-clock figures: keys ending in ``_s`` (seconds) and
    :data:`VOLATILE`; time estimates from the cost model stay."""
    if isinstance(value, dict):
        return {k: stable(v) for k, v in value.items()
                if k not in VOLATILE and not (k.endswith("_s") and k != "time_s_estimate")}
    if isinstance(value, list):
        return [stable(v) for v in value]
    if isinstance(value, str):  # e.g. a warning "... (0.012 s, classical)"
        return re.sub(r"\d+\.\d+ s\b", "<seconds> s", value)
    return value


def check_golden(name: str, doc) -> None:
    path = GOLDEN / f"{name}.json"
    doc = stable(doc)
    if REGEN:
        GOLDEN.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")
    expected = json.loads(path.read_text())
    assert doc == expected, f"{name}: output differs from {path}"


def cli_json(capsys, argv: list[str]) -> dict:
    main(argv + ["--json"])
    return json.loads(capsys.readouterr().out)


CLI_CASES = {
    "ref_plan_optimal_statevector": ["plan", "--backend", "aer-statevector", "--policy",
                                     "optimal", "--shots", "1000", "--seed", "1"],
    "ref_plan_bbht_auto": ["plan", "--seed", "3"],
    "ref_plan_adaptive_ideal": ["plan", "--backend", "ideal", "--policy", "adaptive",
                                "--seed", "5"],
    "ref_plan_counting_compiled": ["plan", "--backend", "emulated-oracle", "--policy",
                                   "counting", "--seed", "2"],
    "ref_sweep_statevector": ["sweep", "--backend", "aer-statevector", "--seed", "1"],
    "ref_astar": ["astar"],
    "ref_solutions": ["solutions"],
    "map_plan_lse_ideal": ["plan", "--map", LSE, "--start", "0.5,0.5,0", "--goal",
                           "3.4,2.4,1.57", "--backend", "ideal", "--policy", "bbht", "--seed",
                           "2", "--robot-radius", "0.1", "--timeout", "0"],
    "map_plan_lse_auto_depth2": ["plan", "--map", LSE, "--start", "0.5,0.5,0", "--goal",
                                 "2.0,1.0", "--depth", "2", "--lattice-resolution", "0.25",
                                 "--seed", "4", "--timeout", "0"],
    "map_astar_lse": ["astar", "--map", LSE, "--start", "0.5,0.5,0", "--goal", "3.4,2.4,1.57",
                      "--robot-radius", "0.1", "--timeout", "0"],
}


#: Cases that run gate-level (aer-statevector, or auto's choice where qiskit-aer is there).
GATE_LEVEL = {"ref_plan_optimal_statevector", "ref_plan_bbht_auto", "ref_sweep_statevector",
              "map_plan_lse_auto_depth2"}


@pytest.mark.parametrize("name", [pytest.param(n, marks=[pytest.mark.aer] * (n in GATE_LEVEL))
                                  for n in sorted(CLI_CASES)])
def test_cli_json_is_pinned(capsys, name):
    check_golden(name, cli_json(capsys, CLI_CASES[name]))


def _job_result():
    """The worker's answer to one map request, planned in this process."""
    from qlattice_planner.mapplan import MapPlanOptions, Pose2D
    from qlattice_planner.maps import load_map_yaml, map_to_occupied
    from qlattice_planner.planning import PlannerConfig
    from qlattice_planner.scenario import config_dir, load_primitive_file
    from qlattice_planner.server.job import PlanJob, PlannerKind, run_job
    from qlattice_planner.server.request import Interface, PlanRequest, RequestHead
    grid = map_to_occupied(load_map_yaml(LSE), 0.1, 65, False, 0.1)
    prims = load_primitive_file(config_dir() / "primitives/nav2/5cm_resolution_0.5m_turning_radius_diff.json")
    options = MapPlanOptions(prims, depth=3, config=PlannerConfig(backend="ideal", seed=2))
    request = PlanRequest(RequestHead(7, Interface.ACTION, "GridBased", PlannerKind.GROVER, 0.0),
                          Pose2D(0.5, 0.5, 0.0), Pose2D(3.4, 2.4, 1.57))
    job = PlanJob(request, 1, 1, options, None)
    return run_job(grid, job)


def test_node_status_summary_is_pinned():
    """What the node's status reports of a plan (the summary fields and the answer)."""
    from qlattice_planner.results import as_json
    from qlattice_planner.server.status import plan_summary
    result = _job_result()
    doc = {"code": result.code, "message": result.message, "warnings": result.warnings,
           "path": result.path, "summary": as_json(plan_summary(result.plan))}
    check_golden("node_status_lse_ideal", doc)


#: Nav2 ComputePathToPose error code of every status code (Jazzy's numbers).
NAV2_CODES = {
    "NONE": 0, "UNKNOWN": 200, "INVALID_PLANNER": 201, "TF_ERROR": 202,
    "START_OUTSIDE_MAP": 203, "GOAL_OUTSIDE_MAP": 204, "START_OCCUPIED": 205,
    "GOAL_OCCUPIED": 206, "TIMEOUT": 207, "NO_VALID_PATH": 208,
    "FRAME_MISMATCH": 202, "INVALID_MAP": 200, "QUBIT_BUDGET": 200, "CANCELED": 200,
    "INVALID_PARAMETER": 200, "INVALID_POSE": 200, "NO_VIAPOINTS_GIVEN": 200,
}


def test_action_codes_are_pinned():
    from qlattice_planner.results import ErrorCode
    assert {code.value: code.nav2_code for code in ErrorCode} == NAV2_CODES
