"""The quantum commands' contract: plan, sweep, resources, verify."""

import json
import math
import subprocess
import sys

import pytest

from qlattice_planner.cli import main


def run_json(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr().out
    return code, json.loads(out)


def test_plan_json_contract(capsys):
    code, out = run_json(capsys, "plan", "--backend", "emulated-oracle", "--policy", "optimal",
                         "--shots", "1000", "--seed", "4", "--json")
    assert code == 0
    for key in ("backend", "circuit_qubits", "search_space", "num_solutions", "policy",
                "iterations_used", "oracle_calls", "attempts", "shots", "valid_shots",
                "samples", "trajectory"):
        assert key in out
    assert out["backend"] == "emulated-oracle" and out["search_space"] == 512
    assert out["circuit_qubits"] == 13 and "qubits" not in out and out["simulated_qubits"] == 0
    assert out["fidelity"] == "emulated" and len(out["classical_inputs"]) == 2
    assert out["num_solutions"] == 16 and out["iterations_used"] == [4]
    assert out["shots"] == 1000 and out["valid_shots"] >= 990
    assert sum(s["count"] for s in out["samples"]) == 1000
    assert all(len(s["primitives"]) == 3 for s in out["samples"])
    traj = out["trajectory"]
    assert traj["configurations"][0] == [0, 0, "low"] and traj["configurations"][-1][:2] == [1, 5]
    assert 0 not in traj["primitives"]


def test_plan_bbht_has_null_num_solutions(capsys):
    code, out = run_json(capsys, "plan", "--backend", "ideal", "--policy", "bbht", "--shots", "2",
                         "--seed", "1", "--json")
    assert code == 0 and out["num_solutions"] is None and out["policy"] == "bbht"


def test_plan_schedule_and_fixed(capsys):
    code, out = run_json(capsys, "plan", "--backend", "ideal", "--policy", "schedule",
                         "--schedule", "4,1", "--seed", "1", "--json")
    assert out["iterations_used"] == [4]
    code, out = run_json(capsys, "plan", "--backend", "ideal", "--policy", "fixed",
                         "--iterations", "2", "--max-attempts", "2", "--seed", "1", "--json")
    assert out["iterations_used"][0] == 2 and out["attempts"] <= 2


def test_plan_without_trajectory_exits_1(tmp_path, capsys):
    path = tmp_path / "far.yaml"
    path.write_text("lattice: {width: 4, height: 8}\nprimitives: [{dx: 0, dy: 1}]\n"
                    "start: [0, 0]\ngoals: [[3, 7]]\ndepth: 2\n")
    code, out = run_json(capsys, "plan", str(path), "--backend", "ideal", "--policy", "optimal",
                         "--json")
    assert code == 1 and out["trajectory"] is None and out["num_solutions"] == 0
    code, out = run_json(capsys, "plan", str(path), "--backend", "ideal", "--json")  # bbht
    assert code == 1 and out["trajectory"] is None and out["num_solutions"] is None
    assert "chance of missing it is below 0.001" in out["message"]


def test_sweep_json_and_plot(tmp_path, capsys):
    png = tmp_path / "sweep.png"
    code, out = run_json(capsys, "sweep", "--iterations", "1-7", "--shots", "1000",
                         "--backend", "emulated-oracle", "--seed", "2", "--json", "--plot", str(png))
    assert code == 0 and png.stat().st_size > 10_000
    assert [r["iterations"] for r in out["rows"]] == list(range(1, 8))
    theta = math.asin(math.sqrt(16 / 512))
    for r in out["rows"]:
        assert r["shots"] == 1000
        assert math.isclose(r["expected_valid"], 1000 * math.sin((2 * r["iterations"] + 1) * theta) ** 2)
    best = max(out["rows"], key=lambda r: r["valid_shots"])
    assert best["iterations"] == 4
    counts = {tuple(tc["primitives"]): tc["count"] for tc in out["trajectory_counts"]}
    assert len(counts) == 12 and sum(counts.values()) == best["valid_shots"]
    assert 137 <= counts[(6, 1)] <= 237 and 137 <= counts[(4, 3)] <= 237


def test_resources_json(capsys, tmp_path):
    qasm = tmp_path / "oracle.qasm"
    code, out = run_json(capsys, "resources", "--json", "--qasm", str(qasm))
    assert code == 0 and out["qubits"] <= 15 and out["oracle"]["cx"] <= 450
    assert set(out["oracle"]) >= {"cx", "u", "depth", "ops"}
    assert out["iteration"]["cx"] >= out["oracle"]["cx"]
    assert out["qasm"] == {"path": str(qasm), "openqasm": 2}
    assert qasm.read_text().startswith("OPENQASM 2.0;")
    assert out["expected_oracle_calls"]["num_solutions"] == 16
    from qlattice_planner.quantum.fault_tolerant import available
    ftc = out["fault_tolerant"]
    if not available():
        assert ftc is None and "not installed" in out["fault_tolerant_note"]
        return
    for part in ("oracle_call", "iteration", "search"):
        assert set(ftc[part]) >= {"physical_qubits", "runtime_s", "logical_qubits", "t_count",
                                  "toffoli_count", "code_distance"}
    assert ftc["assumptions"]["qubit_model"] == "qubit_gate_ns_e3"
    code, out = run_json(capsys, "resources", "--json", "--qubit-model", "qubit_gate_us_e4",
                         "--error-budget", "0.01")
    assert out["fault_tolerant"]["assumptions"]["error_budget"] == 0.01
    assert out["fault_tolerant"]["oracle_call"]["runtime_s"] > ftc["oracle_call"]["runtime_s"]


def test_verify_exit_status(capsys):
    assert main(["verify"]) == 0
    assert "OK" in capsys.readouterr().out


@pytest.mark.parametrize("argv,needle", [
    (["plan", "--iterations", "-1"], "--iterations"),
    (["plan", "--schedule", "a,b"], "--schedule"),
    (["plan", "--backend", "nope"], "--backend"),
    (["plan", "--shots", "0"], "--shots"),
    (["plan", "--policy", "sometimes"], "--policy"),
    (["sweep", "--iterations", "5-2"], "--iterations"),
    (["plan", "--backend", "aer-statevector", "--max-qubits", "5"], "max_qubits"),
])
def test_bad_arguments_one_line_exit_2(argv, needle):
    proc = subprocess.run([sys.executable, "-m", "qlattice_planner", *argv],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in proc.stderr


def test_unwritable_plot_path_is_one_line(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    proc = subprocess.run([sys.executable, "-m", "qlattice_planner", "sweep", "--backend", "ideal",
                           "--plot", str(blocker / "sweep.png")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "error" in lines[0] and "Traceback" not in proc.stderr
