"""``qlattice-plan plan --map``: the command-line contract."""

import json
from pathlib import Path

import pytest

from qlattice_planner.cli import main

DATA = Path(__file__).parent / "data"
LSE = str(DATA / "maps" / "lse_arena" / "lse_arena.yaml")
COMMON = ["--backend", "ideal", "--policy", "bbht", "--shots", "8", "--seed", "2",
          "--robot-radius", "0.1"]


def test_json_output_has_the_map_plan_fields(capsys, tmp_path):
    plot = tmp_path / "plan.png"
    rc = main(["plan", "--map", LSE, "--start", "0.5,0.5,0", "--goal", "3.4,2.4,1.57",
               "--json", "--plot", str(plot)] + COMMON)
    out = capsys.readouterr()
    doc = json.loads(out.out)  # stdout is exactly one JSON object, no progress text
    assert rc == 0 and doc["status"] == "FOUND" and doc["reached"]
    assert doc["path"][0] == [0.5, 0.5, 0.0]
    assert doc["length_m"] > 2.9 and doc["segments"]
    seg = doc["segments"][0]
    for key in ("configurations", "circuit_qubits", "simulated_qubits", "oracle_calls", "runs"):
        assert key in seg
    assert set(doc["time"]) == {"cost_to_go_s", "classical_s", "simulation_s", "total_s"}
    assert plot.is_file() and plot.stat().st_size > 10_000


def test_movingai_map_takes_cells(capsys):
    rc = main(["plan", "--map", str(DATA / "movingai" / "arena.map"), "--start", "5,43,0",
               "--goal", "40,8", "--goal-tolerance", "1.0", "--depth", "3", "--json"] + COMMON)
    doc = json.loads(capsys.readouterr().out)
    assert rc == 0 and doc["reached"]
    assert doc["path"][0][:2] == [5.5, 5.5]  # row 43 from the top of 49 rows is y = 5


@pytest.mark.parametrize("args,text", [
    (["--start", "1,x", "--goal", "2,2"], "X,Y[,YAW]"),
    (["--goal", "2,2"], "--start and --goal"),
    (["--start=-5,1", "--goal", "2,2"], "START_OUTSIDE_MAP"),
    (["--start", "1,1", "--goal", "2,2", "--resolution-policy", "refuse"], "refuse"),
    (["--start", "1,1", "--goal", "2,2", "--lattice-resolution", "0.01"], "lattice_resolution"),
])
def test_bad_map_requests_are_one_line_exit_2(capsys, args, text):
    rc = main(["plan", "--map", LSE] + args + COMMON)
    err = capsys.readouterr().err
    assert rc == 2 and text in err and err.count("\n") == 1


def _shifted_map(tmp_path: Path) -> Path:
    """lse_arena with its origin at (-2, -1.5) m, as most map_server maps have one."""
    src = DATA / "maps" / "lse_arena"
    (tmp_path / "lse_arena.pgm").write_bytes((src / "lse_arena.pgm").read_bytes())
    text = (src / "lse_arena.yaml").read_text().replace(
        "origin: [0.000000, 0.000000, 0.000000]", "origin: [-2.0, -1.5, 0.0]")
    assert "-2.0" in text
    path = tmp_path / "shifted.yaml"
    path.write_text(text)
    return path


def test_negative_coordinates_as_users_type_them(capsys, tmp_path):
    """``--start -1.5,-1.0,0`` (a separate argument starting with a minus sign) is a pose,
    not an option, and plans the same as ``--start=-1.5,-1.0,0``."""
    shifted = str(_shifted_map(tmp_path))
    docs = []
    for start in (["--start", "-1.5,-1.0,0"], ["--start=-1.5,-1.0,0"]):
        rc = main(["plan", "--map", shifted, *start, "--goal", "1.4,0.9,1.57", "--json"]
                  + COMMON)
        docs.append(json.loads(capsys.readouterr().out))
        assert rc == 0
    assert docs[0]["path"][0] == [-1.5, -1.0, 0.0] and docs[0]["reached"]
    assert docs[0]["path"] == docs[1]["path"]


@pytest.mark.parametrize("args, needle", [
    (["--start", "-1.5,x", "--goal", "1,1"], "argument --start: expected X,Y[,YAW]"),
    (["--start", "-1.5,-1.0", "--goal", "-9,-9"], "GOAL_OUTSIDE_MAP"),
    (["--start", "-1.5,-1.0", "--goal", "-1,2,3,4"], "argument --goal"),
    (["--start", "-1.5,-1.0", "--goal"], "argument --goal: expected one argument"),
])
def test_negative_coordinate_errors_name_the_flag(capsys, tmp_path, args, needle):
    rc = main(["plan", "--map", str(_shifted_map(tmp_path))] + args + COMMON)
    err = capsys.readouterr().err
    assert rc == 2 and needle in err and err.count("\n") == 1, err


def test_astar_map_prints_the_plan_map_json_shape(capsys):
    """``astar --map``: the classical lattice A* on the same lattice, the same JSON shape
    as ``plan --map`` (planner says which ran), never costlier than the Grover plan."""
    common = ["--map", LSE, "--start", "0.5,0.5,0", "--goal", "3.4,2.4,1.57", "--json",
              "--robot-radius", "0.1"]
    assert main(["astar"] + common) == 0
    astar = json.loads(capsys.readouterr().out)
    assert main(["plan"] + common + ["--backend", "ideal", "--seed", "2"]) == 0
    grover = json.loads(capsys.readouterr().out)
    assert set(astar) == set(grover)
    assert astar["planner"] == "lattice-astar" and grover["planner"] == "grover-segments"
    assert astar["reached"] and astar["path"][0] == [0.5, 0.5, 0.0]
    assert astar["expansions"] > 0 and astar["segments"] == [] and astar["oracle_calls"] == 0
    assert astar["cost"] <= grover["cost"] + 1e-9
    assert astar["time"]["simulation_s"] == 0.0
    # bad input is one line and exit 2, as for plan --map
    assert main(["astar", "--map", LSE, "--start", "0.5,0.5", "--goal", "9,9", "--json"]) == 2
    assert "GOAL_OUTSIDE_MAP" in capsys.readouterr().err
