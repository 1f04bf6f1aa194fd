"""The task layer: identical output for any worker count, resumable checkpoints, a killed
worker's task run again, other arguments refused."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from helpers_tasks import CODEC, die_once, draw

from qlattice_planner.tasks import Checkpoint, CheckpointError, EngineOptions, Task, run_tasks

ROOT = Path(__file__).resolve().parents[1]


def tasks(n: int = 6, log: str = "", sleep_s: float = 0.0) -> list[Task]:
    return [Task(f"draw-{i:02d}", draw, (f"draw-{i:02d}", 100 + i, 5, log, sleep_s))
            for i in range(n)]


def dumped(results) -> str:
    return json.dumps([CODEC.encode(r) for r in results], sort_keys=True)


def test_one_worker_runs_in_process_in_task_order():
    results = run_tasks(tasks(), CODEC, EngineOptions(workers=1, progress=False))
    assert [r.key for r in results] == [f"draw-{i:02d}" for i in range(6)]
    assert results[0] == draw("draw-00", 100, 5)   # a pure function of its arguments


@pytest.mark.slow
def test_one_and_two_workers_give_byte_identical_output(tmp_path):
    """Completion order differs on two workers (later tasks are quicker here); the output
    is in task order either way."""
    slow_first = [Task(t.key, draw, t.args[:4] + (0.3 * (5 - i),)) for i, t in enumerate(tasks())]
    one = run_tasks(slow_first, CODEC, EngineOptions(workers=1, progress=False))
    two = run_tasks(slow_first, CODEC, EngineOptions(workers=2, progress=False))
    assert dumped(one) == dumped(two)


def test_checkpoint_records_and_skips_what_is_done(tmp_path):
    path, log = tmp_path / "study.jsonl", tmp_path / "runs.log"
    args = {"n": 6, "seed": 100}
    first = run_tasks(tasks(3, str(log)), CODEC, EngineOptions(workers=1, progress=False),
                      Checkpoint(path, "toy", args))
    again = run_tasks(tasks(6, str(log)), CODEC, EngineOptions(workers=1, progress=False),
                      Checkpoint(path, "toy", args))
    assert again[:3] == first
    assert log.read_text().split() == [f"draw-{i:02d}" for i in range(6)]  # each ran once
    lines = path.read_text().splitlines()
    assert json.loads(lines[0])["study"] == "toy" and len(lines) == 7


def test_other_arguments_are_refused_in_one_line(tmp_path):
    path = tmp_path / "study.jsonl"
    Checkpoint(path, "toy", {"n": 6, "p2": [0.001, 0.01]})
    with pytest.raises(CheckpointError) as err:
        Checkpoint(path, "toy", {"n": 7, "p2": [0.001, 0.01]})
    assert "n 6 there, 7 now" in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(CheckpointError, match="checkpoint of 'toy', not of 'other'"):
        Checkpoint(path, "other", {"n": 6, "p2": [0.001, 0.01]})
    bad = tmp_path / "notes.txt"
    bad.write_text("hello\n")
    with pytest.raises(CheckpointError, match="not a qlattice_planner checkpoint"):
        Checkpoint(bad, "toy", {})


def test_a_partial_last_line_is_dropped(tmp_path):
    path = tmp_path / "study.jsonl"
    run_tasks(tasks(2), CODEC, EngineOptions(workers=1, progress=False), Checkpoint(path, "toy", {}))
    with open(path, "a") as fh:
        fh.write('{"key": "draw-02", "res')          # killed while writing
    cp = Checkpoint(path, "toy", {})
    assert sorted(cp.done) == ["draw-00", "draw-01"]
    assert path.read_text().endswith("\n")
    assert dumped(run_tasks(tasks(4), CODEC, EngineOptions(workers=1, progress=False), cp)) == \
        dumped(run_tasks(tasks(4), CODEC, EngineOptions(workers=1, progress=False)))


SCRIPT = textwrap.dedent("""
    import sys
    sys.path.insert(0, {test!r})
    from helpers_tasks import CODEC, draw
    from qlattice_planner.tasks import Checkpoint, EngineOptions, Task, run_tasks

    if __name__ == "__main__":   # worker processes are spawned: they import this file
        tasks = [Task(f"draw-{{i:02d}}", draw, (f"draw-{{i:02d}}", 100 + i, 5, {log!r}, 0.4))
                 for i in range(8)]
        out = run_tasks(tasks, CODEC, EngineOptions(workers={workers}, progress=False),
                        Checkpoint({path!r}, "toy", {{"n": 8}}))
        print([r.mean for r in out])
""")


@pytest.mark.slow
@pytest.mark.parametrize("workers", [1, 2])
def test_a_killed_run_resumes_to_the_same_output_without_rerunning_done_tasks(tmp_path, workers):
    path, log = tmp_path / "study.jsonl", tmp_path / "runs.log"
    script = tmp_path / "study.py"
    script.write_text(SCRIPT.format(test=str(ROOT / "test"), log=str(log), workers=workers,
                                    path=str(path)))
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and (not path.exists()
                                            or len(path.read_text().splitlines()) < 4):
        time.sleep(0.05)
    proc.kill()
    proc.wait()
    recorded = {json.loads(line)["key"] for line in path.read_text().splitlines()[1:]
                if line.endswith("}")}
    assert 3 <= len(recorded) < 8, recorded
    done_before = log.read_text().split()
    resumed = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                             timeout=180)
    assert resumed.returncode == 0, resumed.stderr
    ran_again = log.read_text().split()[len(done_before):]
    assert not set(ran_again) & recorded          # nothing recorded was run again
    fresh = run_tasks([Task(f"draw-{i:02d}", draw, (f"draw-{i:02d}", 100 + i, 5))
                       for i in range(8)], CODEC, EngineOptions(workers=1, progress=False))
    assert resumed.stdout.strip() == str([r.mean for r in fresh])


@pytest.mark.slow
def test_a_worker_that_dies_has_its_task_run_elsewhere_once(tmp_path):
    path = tmp_path / "study.jsonl"
    marker = tmp_path / "died"
    study = tasks(4) + [Task("dies", die_once, ("dies", 7, str(marker)))]
    out = run_tasks(study, CODEC, EngineOptions(workers=2, progress=False),
                    Checkpoint(path, "toy", {}))
    assert marker.exists()                          # the first attempt killed its worker
    assert out[-1] == draw("dies", 7, 3)
    keys = [json.loads(line)["key"] for line in path.read_text().splitlines()[1:]]
    assert sorted(keys) == sorted(t.key for t in study)   # each result recorded once


def test_the_default_worker_count_runs_in_process_without_dask(monkeypatch, capsys):
    """Without Dask distributed the default (the cores) falls back to this process and says
    so once; an explicit worker count > 1 needs Dask and says how to get it."""
    from qlattice_planner.tasks import TaskEngine, engine
    monkeypatch.setattr(engine, "_have_distributed", lambda: False)
    tasks = [Task(f"draw-{i}", draw, (f"draw-{i}", i, 2)) for i in range(3)]
    with TaskEngine(EngineOptions(workers=None, progress=False)) as e:
        assert [r.seed for r in e.run(tasks, CODEC)] == [0, 1, 2]
        e.run(tasks[:1], CODEC)
    assert capsys.readouterr().err.count("Dask distributed is not installed") == 1
