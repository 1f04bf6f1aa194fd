"""The ``qlattice-plan`` command line (a contract) and the colcon package build."""

from __future__ import annotations

import importlib.util
import json
import math
import os
import random
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from helpers_lattice import load_paper_spec, naive_solutions

from benchmarks.bench_refusals import huge_lattice, long_primitive, paper_lattice_file
from qlattice_planner.cli import main
from qlattice_planner.demo import stop

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"
PAPER = CONFIG / "scenarios" / "paper.yaml"
PACKAGE = "qlattice_planner"


def _env(**extra) -> dict:
    """Environment in which ``-m qlattice_planner`` imports this checkout."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT)] + ([env["PYTHONPATH"]]
                                                      if env.get("PYTHONPATH") else []))
    env.update(extra)
    return env


def _run_module(*args, cwd) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", PACKAGE, *map(str, args)], cwd=cwd, env=_env(),
                          capture_output=True, text=True, timeout=120)


def _json_out(capsys, argv) -> dict:
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert out.count("\n") == 1  # one JSON object on one line
    return json.loads(out)


# ---------------------------------------------------------------- JSON contracts

def test_solutions_json_paper(capsys):
    data = _json_out(capsys, ["solutions", str(PAPER), "--json"])
    assert list(data) == ["depth", "bits_per_step", "search_space", "num_solutions", "solutions"]
    assert data["depth"] == 3
    assert data["bits_per_step"] == 3
    assert data["search_space"] == 512
    assert data["num_solutions"] == 16
    sols = data["solutions"]
    assert len(sols) == 16 and all(isinstance(s, list) and len(s) == 3 for s in sols)
    assert all(isinstance(c, int) and 0 <= c < 8 for s in sols for c in s)
    assert [4, 0, 3] in sols
    assert {tuple(s) for s in sols} == set(naive_solutions(load_paper_spec(CONFIG)))


def test_solutions_default_scenario_is_paper(capsys):
    assert _json_out(capsys, ["solutions", "--json"]) == \
        _json_out(capsys, ["solutions", str(PAPER), "--json"])


def test_astar_json_paper(capsys):
    data = _json_out(capsys, ["astar", str(PAPER), "--json"])
    assert list(data) == ["found", "cost", "primitives", "configurations", "expansions"]
    assert data["found"] is True
    assert data["cost"] == pytest.approx(2 + math.sqrt(10))
    assert data["cost"] == pytest.approx(min(naive_solutions(load_paper_spec(CONFIG)).values()))
    assert data["primitives"] == [4, 3]
    assert data["configurations"] == [[0, 0, "low"], [0, 2, "high"], [1, 5, "high"]]
    assert isinstance(data["expansions"], int) and data["expansions"] >= 1


def test_astar_json_unreachable(tmp_path, capsys):
    path = tmp_path / "far.yaml"
    path.write_text(yaml.safe_dump({"lattice": {"width": 2, "height": 9},
                                    "primitives": [{"dx": 0, "dy": 1}],
                                    "start": [0, 0], "goals": [[0, 8]], "depth": 3}))
    data = _json_out(capsys, ["astar", str(path), "--json"])
    assert data["found"] is False and data["cost"] is None
    assert data["primitives"] == [] and data["configurations"] == []
    sol = _json_out(capsys, ["solutions", str(path), "--json"])
    assert (sol["num_solutions"], sol["solutions"], sol["search_space"]) == (0, [], 2 ** 3)
    assert main(["astar", str(path)]) == 0
    assert "no trajectory" in capsys.readouterr().out


def test_text_output(capsys):
    assert main(["solutions", str(PAPER)]) == 0
    out = capsys.readouterr().out
    assert "512" in out and "16 valid sequences" in out
    assert len(out.strip().splitlines()) == 1 + 16
    assert main(["astar", str(PAPER)]) == 0
    out = capsys.readouterr().out
    assert "cost 5.162" in out and "[4, 3]" in out and "(1, 5, high)" in out


@pytest.mark.parametrize("argv", [["plan-everything"], [], ["solutions", "--colour"]],
                         ids=["unknown-command", "no-command", "unknown-option"])
def test_usage_errors(capsys, argv):
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "Traceback" not in err


# ---------------------------------------------------------------- as a subprocess

def test_module_subprocess_solutions(tmp_path):
    proc = _run_module("solutions", PAPER, "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert (data["search_space"], data["num_solutions"], data["bits_per_step"], data["depth"]) == \
        (512, 16, 3, 3)


_SUBPROCESS_ERRORS = [
    ("malformed-yaml", "lattice: {width: 4\n", "yaml"),
    ("missing-depth", {"lattice": {"width": 4, "height": 8}, "primitives": [{"dx": 0, "dy": 1}],
                       "start": [0, 0], "goals": [[0, 2]]}, "depth"),
    ("unknown-start-class", {"lattice": {"width": 4, "height": 8, "classes": ["low", "high"]},
                             "primitives": "../prims.yaml", "start": [0, 0, "medium"],
                             "goals": [[1, 5]], "depth": 3}, "start"),
    ("depth-zero", {"lattice": {"width": 4, "height": 8}, "primitives": [{"dx": 0, "dy": 1}],
                    "start": [0, 0], "goals": [[0, 2]], "depth": 0}, "depth"),
    ("bad-primitives-path", {"lattice": {"width": 4, "height": 8, "classes": ["low", "high"]},
                             "primitives": "no/such/file.yaml", "start": [0, 0, "low"],
                             "goals": [[1, 5]], "depth": 3}, "primitives"),
    ("goal-out-of-range", {"lattice": {"width": 4, "height": 8}, "primitives": [{"dx": 0, "dy": 1}],
                           "start": [0, 0], "goals": [[0, 8]], "depth": 2}, "goals[0]"),
]


@pytest.mark.parametrize("contents, key", [c[1:] for c in _SUBPROCESS_ERRORS],
                         ids=[c[0] for c in _SUBPROCESS_ERRORS])
def test_module_subprocess_errors(tmp_path, contents, key):
    shutil.copy(CONFIG / "primitives" / "paper_velocity.yaml", tmp_path / "prims.yaml")
    sub = tmp_path / "scen"
    sub.mkdir()
    path = sub / "bad.yaml"
    path.write_text(contents if isinstance(contents, str) else yaml.safe_dump(contents))
    proc = _run_module("solutions", path, "--json", cwd=tmp_path)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert f": {key}: " in proc.stderr, proc.stderr


# ---------------------------------------------------------------- guards before allocation

def _assert_refused_in_one_line(capsys, argv: list[str], needle: str) -> None:
    """``main(argv)`` exits 2 with nothing on stdout and one stderr line holding ``needle``."""
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and needle in err, err


def _wide_deep(tmp_path) -> Path:
    return paper_lattice_file(tmp_path, "deep", 100000, 8, 12)


@pytest.mark.parametrize("command", ["solutions", "astar", "plan", "resources", "sweep"])
@pytest.mark.parametrize("make, needle", [
    (huge_lattice, "lattice: lattice of 30000x30000 cells x 2 classes has 1,800,000,000 "
                    "configurations"),
    (long_primitive, "primitives[0]: primitive (0, 100000000) is longer than 1024 cells"),
], ids=["30000x30000-lattice", "primitive-dy-1e8"])
def test_size_guards_answer_one_line_before_allocating(tmp_path, capsys, command, make, needle):
    """Lattices and primitives above the limits are refused while reading the file: one
    line, exit 2, no MemoryError and no hang (how fast: benchmarks/bench_refusals.py)."""
    _assert_refused_in_one_line(capsys, [command, str(make(tmp_path))], needle)


@pytest.mark.parametrize("command, needle", [
    ("solutions", "too large to enumerate"),
    ("plan", "more than max_qubits"),
])
def test_enumeration_and_width_guards_on_a_wide_deep_lattice(tmp_path, capsys, command, needle):
    """Width 100000 itself is fine (1.6 M configurations); depth 12 over it is refused by
    the enumeration limit and by the circuit-width budget, in one line."""
    _assert_refused_in_one_line(capsys, [command, str(_wide_deep(tmp_path))], needle)


@pytest.mark.parametrize("value, needle", [
    ("", "needs a file name"),
    ("{dir}", "is a directory"),
    ("{dir}/plot.txt", "has no picture suffix"),
    ("{file}/plot.png", "is not a directory"),
], ids=["empty", "existing-dir", "no-picture-suffix", "parent-is-a-file"])
@pytest.mark.parametrize("command", ["sweep", "plan-map"])
def test_plot_writes_exactly_the_named_file_or_fails(tmp_path, capsys, value, needle, command):
    (tmp_path / "afile").write_text("x")
    plot = value.format(dir=tmp_path, file=tmp_path / "afile")
    if command == "sweep":
        argv = ["sweep", "--backend", "ideal", "--plot", plot]
    else:
        argv = ["plan", "--map", str(ROOT / "test" / "data" / "maps" / "lse_arena" /
                                     "lse_arena.yaml"), "--start", "0,0", "--goal", "1,1",
                "--plot", plot]
    _assert_refused_in_one_line(capsys, argv, needle)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_non_utf8_scenario_names_the_file(tmp_path, capsys):
    path = tmp_path / "binary.yaml"
    path.write_bytes(b"\xff\xfe\x00lattice")
    assert main(["plan", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and "not UTF-8" in err, err


def test_seed_minus_one_is_random(capsys):
    """planner.yaml documents seed -1 as random: three sweeps of 1000 shots per t do not
    all draw the same counts (equal by chance with probability far below 1e-9)."""
    runs = []
    for _ in range(3):
        assert main(["sweep", "--backend", "ideal", "--seed", "-1", "--json"]) == 0
        runs.append([r["valid_shots"] for r in json.loads(capsys.readouterr().out)["rows"]])
    assert runs[0] != runs[1] or runs[1] != runs[2], runs


# ---------------------------------------------------------------- colcon package build

def _colcon() -> list[str] | None:
    """colcon for this interpreter: ``python -m colcon``, else the script beside it or on PATH."""
    if importlib.util.find_spec("colcon_core") is not None:
        return [sys.executable, "-m", "colcon"]
    beside = Path(sys.executable).parent / "colcon"
    if beside.is_file() and os.access(beside, os.X_OK):
        return [str(beside)]
    found = shutil.which("colcon")
    return [found] if found else None


_COPY_REQUIRED = ["package.xml", "setup.py", "setup.cfg", "resource", PACKAGE, "config"]
_COPY_OPTIONAL = ["launch", "README.md", "LICENSE"]


@pytest.mark.ros
@pytest.mark.slow
def test_colcon_build_installs_runnable_package(tmp_path):
    colcon = _colcon()
    if colcon is None:
        pytest.skip("colcon is not installed (pip install colcon-common-extensions colcon-ros)")
    src = tmp_path / "ws" / "src" / PACKAGE
    src.mkdir(parents=True)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info", ".hypothesis")
    for name in _COPY_REQUIRED + [n for n in _COPY_OPTIONAL if (ROOT / n).exists()]:
        origin = ROOT / name
        assert origin.exists(), f"{name} is missing from the package"
        if origin.is_dir():
            shutil.copytree(origin, src / name, ignore=ignore)
        else:
            shutil.copy2(origin, src / name)

    ws = tmp_path / "ws"
    env = dict(os.environ)
    env.pop("COLCON_DEFAULTS_FILE", None)
    env["COLCON_HOME"] = str(tmp_path / "colcon_home")  # no user defaults or mixins
    env.pop("PYTHONPATH", None)
    proc = subprocess.run(colcon + ["build", "--base-paths", "src"], cwd=ws, env=env,
                          capture_output=True, text=True, timeout=300)
    log = ws / "log" / "latest_build" / PACKAGE / "stdout_stderr.log"
    assert proc.returncode == 0, (proc.stdout[-3000:], proc.stderr[-3000:],
                                  log.read_text()[-3000:] if log.is_file() else "")

    prefix = ws / "install" / PACKAGE
    script = prefix / "lib" / PACKAGE / "qlattice-plan"  # where `ros2 run` looks
    assert script.is_file() and os.access(script, os.X_OK)
    assert script.read_text().startswith("#!")
    share = prefix / "share" / PACKAGE
    assert (share / "package.xml").is_file()
    assert (share / "config" / "scenarios" / "paper.yaml").is_file()
    assert (share / "config" / "primitives" / "paper_velocity.yaml").is_file()
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / PACKAGE).is_file()
    site = sorted(p for p in prefix.glob("**/*-packages") if (p / PACKAGE).is_dir())
    assert site, f"no site-packages with {PACKAGE} under {prefix}"

    # run the installed tree only (what `source install/setup.bash` puts on PYTHONPATH)
    run_env = dict(env, PYTHONPATH=os.pathsep.join(map(str, site)))
    where = subprocess.run(
        [sys.executable, "-c", "import qlattice_planner.cli as c, qlattice_planner.scenario as s; "
                               "print(c.__file__); print(s.default_scenario_path())"],
        cwd=tmp_path, env=run_env, capture_output=True, text=True, timeout=60)
    assert where.returncode == 0, where.stderr
    module_file, scenario_file = where.stdout.split("\n")[:2]
    assert Path(module_file).resolve().is_relative_to(prefix.resolve())
    assert Path(scenario_file).resolve() == \
        (share / "config" / "scenarios" / "paper.yaml").resolve()

    proc = subprocess.run([sys.executable, str(script), "solutions", "--json"], cwd=tmp_path,
                          env=run_env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["num_solutions"] == 16 and data["search_space"] == 512

    # the ROS way: source the workspace's setup script, then run the installed script
    bash = shutil.which("bash")
    if bash:
        env_no_path = {k: v for k, v in env.items() if k not in ("PYTHONPATH", "AMENT_PREFIX_PATH",
                                                                   "COLCON_PREFIX_PATH")}
        proc = subprocess.run(
            [bash, "-c", 'source install/setup.bash && exec "$0" "$1" solutions --json',
             sys.executable, str(script)],
            cwd=ws, env=env_no_path, capture_output=True, text=True, timeout=60)
        assert proc.returncode == 0, proc.stderr
        assert json.loads(proc.stdout)["num_solutions"] == 16

    # the node executable that `ros2 run qlattice_planner qlattice_planner_node` would start
    node = prefix / "lib" / PACKAGE / "qlattice_planner_node"
    assert node.is_file() and os.access(node, os.X_OK)
    assert (share / "config" / "planner.yaml").is_file()
    assert (share / "launch" / "qlattice_planner.launch.py").is_file()
    proc = subprocess.run([sys.executable, str(node), "--help"], cwd=tmp_path, env=run_env,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and "planning_timeout" in proc.stdout, proc.stderr
    log = tmp_path / "colcon_node.log"
    node_env = dict(run_env, ROS_DOMAIN_ID=str(random.SystemRandom().randint(101, 200)),
                    ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    with open(log, "w") as fh:
        started = subprocess.Popen([sys.executable, str(node), "--ros-args", "-p", "backend:=ideal"],
                                   cwd=tmp_path, env=node_env, stdout=fh, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 60
        primitives = str((share / "config" / "primitives").resolve())
        # the processes' "ready" lines come before configure's summary naming the primitives
        while primitives not in log.read_text() and started.poll() is None \
                and time.monotonic() < deadline:
            time.sleep(0.2)
        assert "ready" in log.read_text(), log.read_text()
        # defaults and primitives come from the install tree, not from this checkout
        assert primitives in log.read_text(), log.read_text()
    finally:
        stop(started, timeout_s=15.0)
