"""``--timeout`` bounds the whole ``plan`` / ``astar`` command (:mod:`qlattice_planner.cli.deadline`).

A slow gate-level backend (aer-statevector) on a long corridor plans for many seconds; with
``--timeout 1`` the command answers TIMEOUT, exit status 1, and the time it reports (its own
clock, from the command's start) is within the limit + 0.25 s. The wall clock under load is
measured in ``benchmarks/bench_cli_timeout.py``, not here.
"""

import json
import math

import pytest

from qlattice_planner.cli import main
from qlattice_planner.cli.deadline import fork_available
from qlattice_planner.cli.main import timeout_option
from qlattice_planner.params import config_dir

pytestmark = pytest.mark.skipif(not fork_available(), reason="the bound needs fork")

PAPER_PRIMS = str(config_dir() / "primitives" / "paper_velocity.yaml")
MARGIN_S = 0.25


def corridor(tmp_path, cells: int = 1000) -> str:
    """A free corridor 4 cells wide and ``cells`` long, 0.5 m cells (map_server files)."""
    (tmp_path / "corridor.pgm").write_bytes(b"P5\n4 %d\n255\n" % cells + bytes([254]) * (4 * cells))
    (tmp_path / "corridor.yaml").write_text(
        "image: corridor.pgm\nresolution: 0.5\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return str(tmp_path / "corridor.yaml")


def _corridor_plan(tmp_path, *extra: str) -> list[str]:
    return ["plan", "--map", corridor(tmp_path), "--start", "1.25,0.75", "--goal", "0.75,497.5",
            "--primitives", PAPER_PRIMS, "--lattice-resolution", "0.5", "--robot-radius", "0",
            "--depth", "3", "--goal-tolerance", "0", "--seed", "1", *extra]


def test_a_slow_gate_level_plan_answers_timeout_at_the_limit(tmp_path, capsys):
    rc = main(_corridor_plan(tmp_path, "--backend", "aer-statevector", "--timeout", "1",
                             "--json"))
    out = capsys.readouterr().out
    doc = json.loads(out)   # one JSON object, nothing of the abandoned work
    assert rc == 1 and doc["status"] == "TIMEOUT" and doc["reached"] is False
    assert doc["timeout_s"] == 1.0 and 1.0 <= doc["time"]["total_s"] <= 1.0 + MARGIN_S
    assert doc["message"].startswith("planning exceeded 1 s")


def test_text_output_of_a_timeout(tmp_path, capsys):
    rc = main(_corridor_plan(tmp_path, "--backend", "aer-statevector", "--timeout", "0.5"))
    out = capsys.readouterr().out.strip().splitlines()
    assert rc == 1 and len(out) == 1 and out[0].startswith("no trajectory: TIMEOUT: planning "
                                                          "exceeded 0.5 s")
    elapsed = float(out[0].rsplit(", ", 1)[1].split(" s ")[0])
    assert 0.5 <= elapsed <= 0.5 + MARGIN_S


def test_a_plan_within_its_limit_answers_as_without_one(tmp_path, capsys):
    """The bounded command's output and status are the work's own (replayed from the child)."""
    common = _corridor_plan(tmp_path, "--backend", "ideal", "--json")
    common[common.index("0.75,497.5")] = "0.75,20.5"
    assert main(common) == 0
    free = json.loads(capsys.readouterr().out)
    assert main(common + ["--timeout", "120"]) == 0
    bounded = json.loads(capsys.readouterr().out)
    assert bounded["status"] == free["status"] == "FOUND"
    assert bounded["path"] == free["path"]   # same seed, same plan
    assert [s["primitives"] for s in bounded["segments"]] == \
        [s["primitives"] for s in free["segments"]]


def test_a_bad_input_of_a_bounded_command_is_still_one_line_and_status_2(tmp_path, capsys):
    rc = main(["plan", "--map", str(tmp_path / "missing.yaml"), "--start", "0,0", "--goal",
               "1,1", "--timeout", "30"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].startswith("qlattice-plan: error:")
    assert main(["plan", "--timeout", "-3"]) == 2   # the parser's own message
    assert "planning_timeout must be" in capsys.readouterr().err


def test_astar_in_process_is_bounded_too(capsys):
    """A scenario command (no map) is bounded as well: its normal answer passes through."""
    assert main(["astar", "--timeout", "60", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("argv,limit", [
    (["plan", "--timeout", "5"], 5.0), (["astar", "--map", "m", "--timeout=2.5"], 2.5),
    (["plan"], None), (["plan", "--timeout", "0"], None), (["plan", "--timeout", "x"], None),
    (["plan", "--timeout", "inf"], None), (["sweep", "--timeout", "5"], None),
])
def test_timeout_option_is_read_before_parsing(argv, limit):
    got = timeout_option(argv)
    assert got == limit or (limit is None and got is None) or math.isclose(got, limit)


def test_the_command_as_a_process_answers_timeout_and_exits_with_1(tmp_path):
    """As its own process (the limit then counts from the process's start) the command
    prints one JSON object and ends with status 1 (no timing asserted here)."""
    import os
    import subprocess
    import sys
    from pathlib import Path
    root = Path(__file__).resolve().parents[1]
    done = subprocess.run([sys.executable, "-m", "qlattice_planner",
                           *_corridor_plan(tmp_path, "--backend", "aer-statevector",
                                           "--timeout", "1", "--json")],
                          capture_output=True, text=True, cwd=root, timeout=300,
                          env={**os.environ, "PYTHONPATH": str(root)})
    doc = json.loads(done.stdout)
    assert done.returncode == 1 and doc["status"] == "TIMEOUT" and doc["time"]["total_s"] >= 1.0
