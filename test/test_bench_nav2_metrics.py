"""bench_nav2_metrics without navigation2: it skips in one line; its changes to the copies of
Nav2's files are exact-line replacements that refuse a file they do not fit."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from benchmarks import bench_nav2_metrics as bench

ROOT = Path(__file__).resolve().parents[1]


def test_skips_in_one_line_without_a_repository(tmp_path):
    env = {"PATH": "/usr/bin:/bin", "PYTHONPATH": str(ROOT)}
    for args in ([], ["--navigation2", str(tmp_path)]):
        proc = subprocess.run([sys.executable, "-m", "benchmarks.bench_nav2_metrics", *args],
                              capture_output=True, text=True, env=env, cwd=ROOT, timeout=120)
        assert proc.returncode == 0, proc.stderr
        assert proc.stdout.count("\n") == 1 and "skipped" in proc.stdout, proc.stdout


def test_a_repository_without_the_pinned_commit_is_refused(tmp_path):
    subprocess.run(["git", "init", "-q", str(tmp_path)], check=True)
    git, why = bench.navigation2_repo(str(tmp_path))
    assert git is None and bench.PINNED in why


def test_changes_are_exact_lines():
    text = f"x\n{bench.METRICS_PLANNERS[0]}\n{bench.METRICS_PAIRS}\n"
    out = bench.patched(text, *bench.METRICS_PLANNERS, "metrics.py")
    assert "['GridBased', 'LatticeAStar']" in out and bench.METRICS_PLANNERS[0] not in out
    with pytest.raises(SystemExit, match="exactly once"):
        bench.patched(out, *bench.METRICS_PLANNERS, "metrics.py")


def test_average_cost_is_summed_in_int64():
    """process_data.py's line sums uint8 costs, which wrap at 256 under NumPy 2; the copy's does
    not (both lines run here on the same costs)."""
    averages = []
    for line in bench.PROCESS_SUM:
        scope = {"np": np, "costs": [np.uint8(200), np.uint8(200)], "k": 0,
                 "num_of_planners": 1, "average_path_costs": [[]]}
        with np.errstate(over="ignore"):
            exec(line.strip(), scope)
        averages.append(scope["average_path_costs"][0][0])
    assert averages == [(400 - 256) / 2, 200.0]


def test_node_answers_are_counted_from_its_log(tmp_path):
    lines = ["[WARN] [1.0] [planner_server]: request 3: TIMEOUT: planning_timeout 5 s reached",
             "[INFO] [2.0] [planner_server]: request 4: NONE in 0.3 s",
             "[WARN] [3.0] [planner_server]: request 5: TIMEOUT: no planning process was ready "
             "(2 starting)",
             "[INFO] [4.0] [planner_server]: a plan mentioning TIMEOUT in its text"]
    (tmp_path / "node.log").write_text("\n".join(lines) + "\n")
    assert bench.node_answers(tmp_path).startswith(
        "node answers: 2 TIMEOUT, 1 'no planning process was ready'")


def test_the_load_sampler_states_the_start_and_end_of_its_block():
    import os

    from benchmarks.common import LoadSampler
    with LoadSampler(every_s=0.01) as load:
        sum(range(10000))
    summary = load.summary()
    assert len(load.samples) >= 2
    assert summary["min"] <= summary["median"] <= summary["max"]
    assert all(v >= 0 for v in summary.values()) and os.getloadavg()[0] >= 0
