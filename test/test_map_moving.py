"""Whole maps among moving obstacles (issue 17): ``plan --map`` and ``astar --map`` with
``--moving-obstacles FILE.yaml``, checked in space-time by the independent reference of
``helpers_metric`` (the obstacles from the file, the vehicle between its pose times)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from helpers_metric import clearance

from qlattice_planner.cli import main
from qlattice_planner.lattice import Configuration, MotionPrimitive
from qlattice_planner.mapplan.geometry import timed_path_poses
from qlattice_planner.mapplan.timed import timed_steps
from qlattice_planner.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
LSE = str(ROOT / "test" / "data" / "maps" / "lse_arena" / "lse_arena.yaml")
CROSSING = ROOT / "config" / "moving" / "lse_crossing.yaml"
ARGS = ["--map", LSE, "--start", "0.5,0.5,0", "--goal", "3.4,2.4,1.57", "--robot-radius", "0.1",
        "--timeout", "0", "--moving-obstacles", str(CROSSING), "--json"]
ROBOT_RADIUS = 0.1


def _run(capsys, command: str, *extra: str) -> tuple[int, dict]:
    rc = main([command, *ARGS, *extra])
    return rc, json.loads(capsys.readouterr().out)


def _timed(out: dict) -> list[tuple[float, float, float]]:
    return [(t, p[0], p[1]) for t, p in zip(out["path_times_s"], out["path"])]


@pytest.mark.slow
@pytest.mark.parametrize("command, extra", [("plan", ("--backend", "ideal", "--seed", "2")),
                                            ("astar", ())])
def test_whole_map_plans_never_meet_a_moving_obstacle(capsys, command, extra):
    rc, out = _run(capsys, command, *extra)
    assert rc == 0 and out["status"] == "FOUND", out["message"]
    assert out["moving_obstacles"] == 2 and out["step_duration_s"] == 1.0
    times = out["path_times_s"]
    assert len(times) == len(out["path"]) and times[0] == 0.0
    assert all(a <= b for a, b in zip(times, times[1:]))
    assert times[-1] == pytest.approx(out["duration_s"]) == out["path_steps"] * 1.0
    entries = yaml.safe_load(CROSSING.read_text())["moving_obstacles"]
    best, when = clearance(entries, _timed(out), samples_per_s=200)
    assert best > ROBOT_RADIUS, (best, when)
    # without the obstacles the same request passes closer to where the cart drives
    assert any("moving obstacles" in c for c in out["classical_inputs"])


@pytest.mark.slow
def test_grover_and_astar_side_by_side_and_absolute_time(capsys):
    _, grover = _run(capsys, "plan", "--backend", "ideal", "--seed", "2")
    _, best = _run(capsys, "astar")
    assert best["cost"] <= grover["cost"] + 1e-9  # the spatiotemporal optimum (its horizon)
    # segments carry absolute time: each starts at the step the ones before reached
    steps = 0
    for seg in grover["segments"]:
        assert seg["first_step"] == steps
        steps += seg["steps"]
    assert steps == grover["path_steps"]


def test_moving_obstacles_file_errors_name_the_key(capsys, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("moving_obstacles:\n  - {shape: box, size: [1, 1], position: [0, 0], "
                   "velocity: [1, 0], colour: red}\n")
    assert main(["plan", *ARGS[:-3], "--moving-obstacles", str(bad)]) == 2
    message = capsys.readouterr().err.strip().splitlines()[-1]
    assert "moving_obstacles[0].colour: unknown key" in message, message
    missing = tmp_path / "missing.yaml"
    assert main(["astar", *ARGS[:-3], "--moving-obstacles", str(missing)]) == 2
    assert "cannot be read" in capsys.readouterr().err


def test_timed_path_poses_waits_repeat_the_pose_with_later_stamps():
    sc = load_scenario(ROOT / "config" / "scenarios" / "crossing.yaml")
    traj = sc.follow([0, 4, 3])
    steps = timed_steps(traj, sc.primitives)
    assert [p.is_null for _, p in steps] == [True, False, False]
    assert steps[0] == (Configuration(0, 0, 0), MotionPrimitive.null(0))
    poses, times = timed_path_poses(steps, sc.start, sc.primitives, 0.5, (0.0, 0.0), 1.0)
    assert times[0] == 0.0 and times[1] == 1.0 and poses[0] == poses[1]  # waited 0-1 s
    assert times[-1] == 3.0 and all(a <= b for a, b in zip(times, times[1:]))
