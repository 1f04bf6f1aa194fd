"""The scenario keys of moving obstacles (``moving_obstacles``, ``step_duration_s``), their
one-line errors, the shipped crossing scenarios and what ``solutions``, ``astar`` and
``plan`` print for them (issue 17, phase 1)."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest
import yaml

from qlattice_planner.classical import astar, enumerate_sequences
from qlattice_planner.cli import main
from qlattice_planner.lattice import MovingObstacle
from qlattice_planner.scenario import ScenarioError, StartOccupiedError, load_scenario

CONFIG = Path(__file__).resolve().parents[1] / "config"
CROSSING = CONFIG / "scenarios" / "crossing.yaml"
CROSSING_SLOW = CONFIG / "scenarios" / "crossing_slow.yaml"

#: A small valid file with both obstacle forms.
BASE = {
    "lattice": {"width": 4, "height": 4},
    "primitives": [{"dx": 0, "dy": 1}, {"dx": 1, "dy": 0}],
    "start": [0, 0],
    "goals": [[1, 2]],
    "depth": 3,
    "step_duration_s": 0.5,
    "moving_obstacles": [
        {"name": "car", "cells": [[-1, 1]], "velocity": [1, 0]},
        {"schedule": [[[3, 3]], [[3, 2], [2, 2]], []]},
    ],
}


def _write(tmp_path: Path, data) -> Path:
    path = tmp_path / "scenario.yaml"
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def _with(**changes) -> dict:
    data = copy.deepcopy(BASE)
    data.update(changes)
    return data


def _entry(**entry) -> dict:
    return _with(moving_obstacles=[entry])


def test_both_forms_load(tmp_path):
    scenario = load_scenario(_write(tmp_path, BASE))
    car, other = scenario.moving_obstacles
    assert car == MovingObstacle(cells=((-1, 1),), velocity=(1, 0), name="car")
    assert other.form == "schedule" and other.name == "moving_obstacles[1]"
    assert other.cells_at(2) == () and other.cells_at(9) == ()  # the last entry holds
    assert other.cells_during(0) == {(3, 3), (3, 2), (2, 2)}
    assert scenario.step_duration_s == 0.5
    plain = load_scenario(_write(tmp_path, _with(moving_obstacles=None, step_duration_s=None)))
    assert plain.moving_obstacles == () and plain.step_duration_s == 1.0


#: (id, file contents, key the one-line message must name, words it must contain)
ERROR_CASES = [
    ("not-a-list", _with(moving_obstacles={"cells": [[0, 1]]}), "moving_obstacles", "list"),
    ("entry-not-mapping", _with(moving_obstacles=[[[0, 1]]]), "moving_obstacles[0]",
     "mapping"),
    ("unknown-key", _entry(cells=[[0, 1]], velocity=[1, 0], speed=2), "moving_obstacles[0]",
     "unknown keys ['speed']"),
    ("both-forms", _entry(cells=[[0, 1]], velocity=[1, 0], schedule=[[[0, 1]]]),
     "moving_obstacles[0]", "not both"),
    ("no-form", _entry(name="ghost"), "moving_obstacles[0]", "cells and velocity, or a schedule"),
    ("cells-without-velocity", _entry(cells=[[0, 1]]), "moving_obstacles[0].velocity",
     "required with cells"),
    ("velocity-without-cells", _entry(velocity=[1, 0]), "moving_obstacles[0].cells",
     "required with velocity"),
    ("cells-empty", _entry(cells=[], velocity=[1, 0]), "moving_obstacles[0].cells",
     "at least one cell"),
    ("cells-not-list", _entry(cells=3, velocity=[1, 0]), "moving_obstacles[0].cells", "list"),
    ("cell-shape", _entry(cells=[[0, 1], [2]], velocity=[1, 0]), "moving_obstacles[0].cells[1]",
     "[x, y]"),
    ("cell-float", _entry(cells=[[0.5, 1]], velocity=[1, 0]), "moving_obstacles[0].cells[0]",
     "integer"),
    ("velocity-float", _entry(cells=[[0, 1]], velocity=[1.5, 0]), "moving_obstacles[0].velocity",
     "integer"),
    ("velocity-shape", _entry(cells=[[0, 1]], velocity=[1, 0, 0]),
     "moving_obstacles[0].velocity", "[vx, vy]"),
    ("velocity-bool", _entry(cells=[[0, 1]], velocity=[True, 0]), "moving_obstacles[0].velocity",
     "integer"),
    ("velocity-too-fast", _entry(cells=[[0, 1]], velocity=[5000, 0]),
     "moving_obstacles[0].velocity", "faster than 1024"),
    ("schedule-empty", _entry(schedule=[]), "moving_obstacles[0].schedule", "boundary 0"),
    ("schedule-not-list", _entry(schedule="soon"), "moving_obstacles[0].schedule", "list"),
    ("schedule-entry-not-list", _entry(schedule=[[[0, 1]], 7]), "moving_obstacles[0].schedule[1]",
     "list"),
    ("schedule-cell-shape", _entry(schedule=[[[0, 1]], [[0, 1, 2]]]),
     "moving_obstacles[0].schedule[1][0]", "[x, y]"),
    ("schedule-flat-cells", _entry(schedule=[[0, 1]]), "moving_obstacles[0].schedule[0][0]",
     "[x, y]"),
    ("name-not-string", _entry(name=7, cells=[[0, 1]], velocity=[1, 0]),
     "moving_obstacles[0].name", "string"),
    ("name-empty", _entry(name="", cells=[[0, 1]], velocity=[1, 0]), "moving_obstacles[0].name",
     "string"),
    ("name-duplicate", _with(moving_obstacles=[{"name": "a", "cells": [[0, 1]], "velocity": [0, 0]},
                                               {"name": "a", "schedule": [[[1, 1]]]}]),
     "moving_obstacles[1].name", "moving_obstacles[0]"),
    ("step-duration-zero", _with(step_duration_s=0), "step_duration_s", "> 0"),
    ("step-duration-negative", _with(step_duration_s=-1.5), "step_duration_s", "> 0"),
    ("step-duration-string", _with(step_duration_s="1s"), "step_duration_s", "number"),
    ("step-duration-inf", _with(step_duration_s=float("inf")), "step_duration_s", "finite"),
    ("start-occupied", _entry(name="bus", cells=[[0, 0]], velocity=[0, 1]), "start",
     "START_OCCUPIED"),
]


@pytest.mark.parametrize("contents, key, words", [c[1:] for c in ERROR_CASES],
                         ids=[c[0] for c in ERROR_CASES])
def test_malformed_moving_obstacles(tmp_path, capsys, contents, key, words):
    path = _write(tmp_path, contents)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.key == key
    assert words in str(info.value) and "\n" not in str(info.value)
    for command in ("solutions", "astar"):
        assert main([command, str(path), "--json"]) == 2
        out, err = capsys.readouterr()
        assert out == "" and err.count("\n") == 1 and "Traceback" not in err, err
        assert err.startswith("qlattice-plan: error: ") and f": {key}: " in err, err


def test_start_occupied_carries_its_code(tmp_path):
    with pytest.raises(StartOccupiedError) as info:
        load_scenario(_write(tmp_path, _entry(name="bus", cells=[[0, 0]], velocity=[0, 1])))
    assert info.value.code.nav2_code == 205 and "'bus'" in str(info.value)
    with pytest.raises(StartOccupiedError):  # a static obstacle on the start: the same code
        load_scenario(_write(tmp_path, _with(obstacles=[[0, 0]], moving_obstacles=None)))


# ---------------------------------------------------------------- the crossing scenarios

def _json(capsys, argv):
    assert main(argv + ["--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_crossing_the_planner_must_wait(capsys):
    """The fast car blocks every route during one step: 4 of the 16 reference sequences
    remain, the 2-primitive paths with their wait where the car passes, over 2 paths in
    space; A* waits first and crosses behind it at the static optimum's cost."""
    out = _json(capsys, ["solutions", str(CROSSING)])
    assert (out["search_space"], out["num_solutions"], out["paths_in_space"]) == (512, 4, 2)
    assert {tuple(s) for s in out["solutions"]} == {(6, 0, 1), (0, 6, 1), (4, 0, 3), (0, 4, 3)}
    assert out["moving_obstacles"] == ["car"] and out["step_duration_s"] == 1.0
    best = _json(capsys, ["astar", str(CROSSING)])
    assert best["codes"] == [0, 4, 3] and best["primitives"] == [4, 3]
    assert best["cost"] == pytest.approx(2 + 10 ** 0.5)
    assert best["arrival_steps"] == [0, 2, 3]
    assert best["configurations"] == [[0, 0, "low"], [0, 2, "high"], [1, 5, "high"]]


def test_crossing_slow_the_planner_goes_around(capsys):
    """The slow car blocks (0,3) when the cheapest route [4, 3] crosses it and waiting does
    not help within the depth: A* takes the other side, [6, 1], at a higher cost."""
    out = _json(capsys, ["solutions", str(CROSSING_SLOW)])
    assert (out["num_solutions"], out["paths_in_space"]) == (6, 6)
    assert not any(tuple(c for c in s if c) == (4, 3) for s in out["solutions"])
    best = _json(capsys, ["astar", str(CROSSING_SLOW)])
    assert best["codes"] == [6, 1, 0] and best["cost"] == pytest.approx(5 ** 0.5 + 3)
    static = astar(load_scenario(CROSSING_SLOW).with_changes(moving_obstacles=()))
    assert best["cost"] > static.cost + 0.05


def test_crossing_text_output(capsys):
    assert main(["solutions", str(CROSSING)]) == 0
    out = capsys.readouterr().out
    assert "4 timed trajectories (code 0 = wait one step) over 2 path(s) in space" in out
    assert "codes [0, 4, 3]  ->  2 primitives, cost 5.162, end [1, 5, 'high'], arrives at step 3" in out
    assert main(["astar", str(CROSSING)]) == 0
    out = capsys.readouterr().out
    assert "codes per step [0, 4, 3] (0 = wait one step of 1 s)" in out
    assert "(0, 2, high) at step 2 (2 s)" in out


def test_crossing_plans_with_ideal_and_says_so(capsys):
    out = _json(capsys, ["plan", str(CROSSING), "--backend", "ideal", "--policy", "optimal",
                         "--shots", "1000", "--seed", "1"])
    assert out["status"] == "FOUND" and out["num_solutions"] == 4
    # the width of the gate-level oracle with step-indexed V it emulates
    from qlattice_planner.quantum.oracle import oracle_layout
    assert out["fidelity"] == "emulated"
    assert out["circuit_qubits"] == oracle_layout(load_scenario(CROSSING)).num_qubits > 9
    assert any("classical enumeration" in c for c in out["classical_inputs"])
    traj = out["trajectory"]
    assert tuple(traj["codes"]) in {(6, 0, 1), (0, 6, 1), (4, 0, 3), (0, 4, 3)}
    assert traj["primitives"] == [c for c in traj["codes"] if c]
    # T = floor(pi / (4 asin sqrt(4/512))) = 8: nearly every shot valid
    assert out["iterations_used"] == [8] and out["valid_shots"] > 990
    for s in out["samples"]:
        assert s["valid"] == (tuple(s["primitives"]) in {(6, 0, 1), (0, 6, 1), (4, 0, 3),
                                                         (0, 4, 3)})


def test_sweep_counts_each_timed_trajectory_apart(capsys):
    """With moving obstacles a null's position is part of the trajectory: the sweep's
    trajectory counts list the 4 timed sequences, not 2 merged paths."""
    out = _json(capsys, ["sweep", str(CROSSING), "--backend", "ideal", "--seed", "1",
                         "--iterations", "8"])
    counted = {tuple(t["primitives"]) for t in out["trajectory_counts"]}
    assert counted == {(6, 0, 1), (0, 6, 1), (4, 0, 3), (0, 4, 3)}


def test_reference_counts_with_and_without_the_crossing_car(paper):
    """The static reference keeps 16 of 512 (12 paths in space: the two 2-primitive paths
    in 3 null positions each); with the car, each sequence is its own timed trajectory."""
    crossing = load_scenario(CROSSING)
    assert crossing.with_changes(moving_obstacles=(), name="paper") == paper
    static, timed = enumerate_sequences(paper), enumerate_sequences(crossing)
    assert (static.num_solutions, timed.num_solutions) == (16, 4)
    assert not (timed.marked & ~static.marked).any()  # the car only removes sequences
