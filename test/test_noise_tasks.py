"""noise-sweep on the task layer: the same JSON for 1 and 2 workers, resumed or not.

Each run is a separate ``qlattice-plan`` process (as a user runs it); the outputs are
compared byte for byte, and a checkpoint cut after its first points is resumed.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from helpers_noise import write_small_scenario

pytestmark = [pytest.mark.aer, pytest.mark.slow]

PRIMS = {"low": [{"dx": 0, "dy": 1, "to": "low"}, {"dx": -1, "dy": 1, "to": "low"},
                 {"dx": 1, "dy": 1, "to": "high"}],
         "high": [{"dx": 0, "dy": 2, "to": "high"}, {"dx": 0, "dy": 1, "to": "low"},
                  {"dx": 1, "dy": 2, "to": "high"}]}


@pytest.fixture(scope="module")
def small_file(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("noise_tasks")
    return write_small_scenario(root, PRIMS)


def sweep(small_file: Path, *extra: str) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "qlattice_planner", "noise-sweep", str(small_file),
           "--p2", "1e-4,1e-2,1e-1", "--devices", "none", "--trajectories", "24",
           "--threshold-per-decade", "2", "--seed", "5", "--json", *extra]
    return subprocess.run(cmd, capture_output=True, timeout=300, check=False)


def test_one_and_two_workers_give_byte_identical_json(small_file, tmp_path):
    one = sweep(small_file, "--workers", "1")
    two = sweep(small_file, "--workers", "2")
    assert one.returncode == 0, one.stderr.decode()
    assert two.returncode == 0, two.stderr.decode()
    assert one.stdout == two.stdout
    out = json.loads(one.stdout)
    assert out["seed"] == 5 and len(out["points"]) == 3
    th = out["threshold"]
    assert th["rounds"] >= 1 and th["last_beating_p2"] < th["first_failing_p2"]
    seeds = [p["seed"] for p in out["points"]]
    assert len(set(seeds)) == 3               # each point its own seed, from (seed, model)


def test_a_cut_checkpoint_resumes_to_the_same_json_and_other_arguments_are_refused(
        small_file, tmp_path):
    path = tmp_path / "sweep.jsonl"
    whole = sweep(small_file, "--workers", "1", "--checkpoint", str(path))
    assert whole.returncode == 0, whole.stderr.decode()
    lines = path.read_text().splitlines()
    assert len(lines) >= 4 and json.loads(lines[0])["study"] == "noise-sweep"
    path.write_text("\n".join(lines[:3]) + "\n" + lines[3][:20])   # killed mid-write
    resumed = sweep(small_file, "--workers", "2", "--checkpoint", str(path))
    assert resumed.returncode == 0, resumed.stderr.decode()
    assert resumed.stdout == whole.stdout
    keys = [json.loads(line)["key"] for line in path.read_text().splitlines()[1:]]
    assert len(keys) == len(set(keys)) == len(lines) - 1     # nothing recorded twice
    other = subprocess.run([sys.executable, "-m", "qlattice_planner", "noise-sweep",
                            str(small_file), "--p2", "1e-4,1e-2,1e-1", "--devices", "none",
                            "--trajectories", "32", "--seed", "5", "--json", "--workers", "1",
                            "--checkpoint", str(path)], capture_output=True, text=True,
                           timeout=300, check=False)
    assert other.returncode == 2 and other.stdout == ""
    assert "was written with other arguments" in other.stderr
    assert other.stderr.count("\n") == 1
