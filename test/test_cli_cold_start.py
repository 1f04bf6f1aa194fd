"""A command imports only what it runs: ``--help``, ``plan --map`` and ``astar --map`` load
no Qiskit (a separate, fresh process per command; its ``sys.modules`` is the evidence, no
timing here - the cold-start times are in ``benchmarks/bench_cold_start.py``)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LSE = str(ROOT / "test" / "data" / "maps" / "lse_arena" / "lse_arena.yaml")
MAP = ["--map", LSE, "--start", "0.5,0.5,0", "--goal", "3.4,2.4,1.57", "--robot-radius", "0.1",
       "--json"]

#: Runs the command line given as arguments in this process, then prints (on the last line
#: of stdout) its exit status and the Qiskit and numpy modules it imported.
PROBE = """
import json, sys
from qlattice_planner.cli import main
try:
    rc = main(sys.argv[1:])
except SystemExit as exc:  # --help
    rc = exc.code
loaded = sorted(m for m in sys.modules if m.split('.')[0] in ('qiskit', 'qiskit_aer'))
print(json.dumps({'rc': rc, 'qiskit': loaded, 'numpy': 'numpy' in sys.modules}))
"""


def _probe(*argv: str) -> tuple[dict, str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-c", PROBE, *argv], capture_output=True, text=True,
                          env=env, cwd=ROOT, timeout=300)
    lines = done.stdout.strip().splitlines()
    assert lines, done.stderr
    return json.loads(lines[-1]), "\n".join(lines[:-1])


@pytest.mark.parametrize("command", [
    ["plan", *MAP, "--backend", "ideal", "--shots", "8", "--seed", "2"],
    ["astar", *MAP],
])
def test_map_plans_import_no_qiskit(command):
    probe, out = _probe(*command)
    assert probe["rc"] == 0 and json.loads(out)["reached"]
    assert probe["qiskit"] == []


def test_help_imports_neither_qiskit_nor_numpy():
    probe, out = _probe("--help")
    assert probe["rc"] == 0 and "advantage" in out and "noise-sweep" in out
    assert probe["qiskit"] == [] and probe["numpy"] is False


def test_a_gate_level_command_still_loads_qiskit():
    """The probe can see Qiskit: a command that builds a circuit imports it."""
    probe, _ = _probe("verify", "--json")
    assert probe["rc"] == 0 and "qiskit" in probe["qiskit"]
