"""Honest accounting: widths, fidelity, classical inputs, budgets, BBHT and counting vs theory."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from qlattice_planner.backends import (
    EmulatedOracleBackend,
    IdealBackend,
    MemoryBudgetError,
    QubitBudgetError,
    aer_installed,
    make_backend,
)
from qlattice_planner.backends.aer import AerMPSBackend, AerStatevectorBackend, available_devices
from qlattice_planner.backends.emulated import success_probability
from qlattice_planner.classical import enumerate_sequences
from qlattice_planner.planning import PlannerConfig, plan
from qlattice_planner.planning.bbht import BBHT_CAPPED_ROUNDS, bbht_bound, bbht_expected_bound, bbht_ranges
from qlattice_planner.quantum.counting import counting_distribution, precision_bound
from qlattice_planner.quantum.oracle import build_oracle, oracle_layout
from qlattice_planner.results import ErrorCode, as_json
from qlattice_planner.scenario import Goal

pytestmark = pytest.mark.aer

#: Simulated width and fidelity per backend: the emulations hold no qubit state (a
#: probability table of the marked set), so they simulate 0 qubits (issue 23.9).
WIDTHS = {"aer-statevector": (13, "gate-level"), "aer-mps": (13, "gate-level"),
          "emulated-oracle": (0, "emulated"), "ideal": (0, "emulated")}


@pytest.mark.parametrize("name", list(WIDTHS))
def test_reference_fields_on_every_backend(paper, name):
    simulated, fidelity = WIDTHS[name]
    res = plan(paper, PlannerConfig(backend=name, policy="optimal", shots=50, seed=2))
    out = as_json(res)
    assert out["circuit_qubits"] == 13 and "qubits" not in out
    assert out["simulated_qubits"] == simulated and out["fidelity"] == fidelity
    assert out["backend"] == name and out["backend_reason"] == "requested"
    assert any("M = 16 from classical enumeration" in s for s in out["classical_inputs"])
    assert (len(out["classical_inputs"]) == 2) == (fidelity == "emulated")
    assert out["estimate"]["simulated_qubits"] == simulated


@pytest.mark.parametrize("name", ["aer-statevector", "emulated-oracle", "ideal"])
def test_bbht_takes_nothing_classical_and_adaptive_reports_its_width(paper, name):
    res = plan(paper, PlannerConfig(backend=name, policy="bbht", seed=1))
    assert res.code is ErrorCode.NONE
    gate_level = name == "aer-statevector"
    assert (res.accounting.classical_inputs == ()) == gate_level
    if name != "aer-statevector":  # the gate-level adaptive run takes half a minute
        res = plan(paper, PlannerConfig(backend=name, policy="adaptive", seed=1))
        # the widest circuit run: the plain oracle's 13 qubits; the cost-bounded ones rank
        # their budget class per configuration and are not wider here
        widths = [oracle_layout(paper).num_qubits] + [
            oracle_layout(paper, cost_below=c).num_qubits for c in res.cost_history]
        assert res.accounting.circuit_qubits == max(widths) == 13 and res.accounting.simulated_qubits == 0


def test_auto_chooses_by_circuit_width_and_says_why(paper):
    res = plan(paper, PlannerConfig(backend="auto", policy="bbht", seed=3))
    assert res.accounting.backend == "aer-statevector" and res.backend_requested == "auto"
    assert "fits gate_level_max_qubits" in res.backend_reason and res.accounting.fidelity == "gate-level"
    res = plan(paper, PlannerConfig(backend="auto", gate_level_max_qubits=12, seed=3))
    assert res.accounting.backend == "ideal" and "exceeds gate_level_max_qubits = 12" in \
        res.backend_reason and res.accounting.fidelity == "emulated"
    assert "marked set from the lattice's V/P tables" in res.backend_reason
    # the width reported is the gate-level circuit's, from its layout (nothing synthesised)
    assert res.accounting.circuit_qubits == oracle_layout(paper).num_qubits == 13
    res = plan(paper, PlannerConfig(backend="auto", auto_emulator="emulated-oracle",
                                    gate_level_max_qubits=12, seed=3))
    assert res.accounting.backend == "emulated-oracle" and "run bit by bit" in res.backend_reason
    with pytest.warns(FutureWarning, match="aer-compiled"):  # the old name, with a warning
        cfg = PlannerConfig(backend="auto", auto_emulator="aer-compiled", seed=3)
    assert cfg.auto_emulator == "emulated-oracle"


def test_auto_falls_back_to_the_emulator_when_gate_level_would_be_too_slow(paper):
    cfg = PlannerConfig(backend="auto", policy="fixed", iterations=5000, shots=10, seed=1)
    res = plan(paper, cfg, timeout_s=5.0)
    assert res.accounting.backend == "ideal" and "more than the time limit" in res.backend_reason


def test_auto_keeps_gate_level_within_gate_level_max_seconds(paper):
    """bbht's worst case (sqrt(N) simulated iterations, a search that finds nothing) is
    estimated against gate_level_max_seconds: over it, auto emulates and says why; the
    estimate is the backend's own, so the limit is set from it, not from a constant."""
    sv = AerStatevectorBackend(paper)
    worst = sv.estimate(math.ceil(math.sqrt(paper.search_space))).time_s
    res = plan(paper, PlannerConfig(backend="auto", policy="bbht", seed=3,
                                    gate_level_max_seconds=2.0 * worst))
    assert res.accounting.backend == "aer-statevector"
    res = plan(paper, PlannerConfig(backend="auto", policy="bbht", seed=3,
                                    gate_level_max_seconds=0.5 * worst))
    assert res.accounting.backend == "ideal" and res.accounting.fidelity == "emulated"
    assert "more than gate_level_max_seconds" in res.backend_reason, res.backend_reason
    res = plan(paper, PlannerConfig(backend="auto", policy="bbht", seed=3,
                                    gate_level_max_seconds=0.0))
    assert res.accounting.backend == "aer-statevector"


@pytest.mark.parametrize("name", ["aer-statevector", "aer-mps", "emulated-oracle", "ideal", "auto"])
def test_max_qubits_applies_to_the_circuit_width_on_every_backend(paper, name):
    with pytest.raises(QubitBudgetError, match="circuit needs 13 qubits, more than max_qubits = 12"):
        make_backend(name, paper, PlannerConfig(backend=name, max_qubits=12).limits)


def test_memory_budget_is_checked_before_running(paper):
    cfg = PlannerConfig(backend="aer-statevector", max_memory_mb=100)
    with pytest.raises(MemoryBudgetError, match=r"about .* MB .*more than max_memory_mb = 100"):
        plan(paper, cfg)


def test_estimates_follow_the_state_size(paper):
    oracle = build_oracle(paper)
    sv = AerStatevectorBackend(paper, oracle).estimate(10)
    mps = AerMPSBackend(paper, oracle).estimate(10)
    comp = EmulatedOracleBackend(paper, oracle).estimate(10)
    ideal = IdealBackend(paper).estimate(10)
    assert sv.memory_mb > 16 * 2 ** 13 / 2 ** 20     # the 13-qubit state, 128 kB
    assert mps.memory_mb >= sv.memory_mb and mps.time_s > sv.time_s
    assert comp.simulated_qubits == ideal.simulated_qubits == 0   # no qubit state held
    # 10x the iterations, about 10x the time on a gate-level backend
    assert AerStatevectorBackend(paper, oracle).estimate(100).time_s > 5 * sv.time_s


def _run_cli(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    """A fresh CLI process (``timeout`` only stops a hang; how fast the refusals are is
    benchmarks/bench_refusals.py's table: a wall-clock bound failed on a busy machine)."""
    return subprocess.run([sys.executable, "-m", "qlattice_planner", *args], capture_output=True,
                          text=True, timeout=timeout)


@pytest.mark.slow
def test_depth_8_is_refused_before_running(tmp_path):
    from qlattice_planner.scenario import default_scenario_path
    text = default_scenario_path().read_text().replace("depth: 3", "depth: 8")
    text = text.replace("primitives: ../primitives/",
                        f"primitives: {default_scenario_path().parents[1]}/primitives/")
    path = tmp_path / "deep.yaml"
    path.write_text(text)
    for extra in ([], ["--policy", "fixed", "--iterations", "100000"]):
        proc = _run_cli("plan", str(path), "--backend", "emulated-oracle", *extra)
        assert proc.returncode == 2, proc.stderr
        line = proc.stderr.strip()
        assert "\n" not in line and "more than max_qubits = 36" in line, line
        assert proc.stdout == ""   # refused before anything ran: no plan, no progress


@pytest.mark.slow
def test_huge_iteration_counts_never_crash():
    """100000 iterations: instant on the emulator (no per-iteration state copies),
    refused before running on a gate-level backend (estimated hours)."""
    proc = _run_cli("plan", "--backend", "emulated-oracle", "--policy", "fixed",
                    "--iterations", "100000", "--seed", "1", "--json")
    assert proc.returncode in (0, 1), proc.stderr
    assert 100000 in json.loads(proc.stdout)["iterations_used"], proc.stdout[-2000:]
    proc = _run_cli("plan", "--backend", "aer-statevector", "--policy", "fixed",
                    "--iterations", "100000")
    assert proc.returncode == 2 and "refused before running" in proc.stderr
    assert proc.stderr.count("\n") == 1


@pytest.mark.skipif(aer_installed() and "GPU" in available_devices(), reason="a GPU is present")
def test_gpu_requested_without_one_is_one_line():
    proc = _run_cli("plan", "--device", "GPU", "--backend", "aer-statevector")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert "device GPU was requested" in proc.stderr


# --------------------------------------------------------------------------- BBHT vs theory


def bbht_exact(num_marked: int, space: int, horizon: int = 400):
    """Exact law of BBHT on the reference statistics: distribution of the oracle calls
    spent until the first valid measurement, and P(success with no iteration at all)."""
    theta = math.asin(math.sqrt(num_marked / space))
    ranges = bbht_ranges(space)
    alive = np.zeros(horizon)       # mass of runs still searching, by calls spent so far
    alive[0] = 1.0
    done = np.zeros(horizon)
    zero_success, zero_alive = 0.0, 1.0
    for r in range(200):
        width = ranges[min(r, len(ranges) - 1)]
        new_alive = np.zeros(horizon)
        for t in range(width):
            p = math.sin((2 * t + 1) * theta) ** 2
            shifted = np.zeros(horizon)
            shifted[t:] = alive[:horizon - t]
            done += shifted * p / width
            new_alive += shifted * (1 - p) / width
        zero_success += zero_alive * (1 / width) * (num_marked / space)
        zero_alive *= (1 / width) * (1 - num_marked / space)
        alive = new_alive
    return done, zero_success


def test_bbht_over_200_seeds_matches_its_exact_law(paper):
    """Oracle calls to the first valid trajectory: mean within the published bound
    (9/2) sqrt(N/M) and within statistics of BBHT's exact expectation; the share of
    runs that succeed without any Grover iteration (only t = 0 rounds) as theory says."""
    runs = [plan(paper, PlannerConfig(backend="ideal", policy="bbht", seed=s)) for s in range(200)]
    assert all(r.code is ErrorCode.NONE for r in runs)
    calls = np.array([r.accounting.oracle_calls for r in runs], dtype=float)
    dist, p_zero = bbht_exact(16, 512)
    assert dist.sum() == pytest.approx(1.0, abs=1e-9)
    k = np.arange(dist.size)
    mean, sd = (k * dist).sum(), math.sqrt(((k - (k * dist).sum()) ** 2 * dist).sum())
    assert calls.mean() <= bbht_expected_bound(16, 512)
    assert abs(calls.mean() - mean) <= 4 * sd / math.sqrt(len(runs)), (calls.mean(), mean)
    no_iteration = sum(1 for r in runs if max(r.accounting.iterations_used) == 0)
    assert all(r.accounting.oracle_calls == sum(r.accounting.iterations_used) for r in runs)
    expected = 200 * p_zero
    assert abs(no_iteration - expected) <= 4 * math.sqrt(200 * p_zero * (1 - p_zero)) + 1
    # every other success used at least one Grover iteration
    assert all(max(r.accounting.iterations_used) >= 1 for r in runs if r.accounting.oracle_calls > 0)


def test_bbht_bound_is_reached_only_without_solutions():
    space = 512
    ranges = bbht_ranges(space)
    assert ranges[0] == 1 and ranges[-1] == math.ceil(math.sqrt(space))
    assert bbht_bound(space) == sum(r - 1 for r in ranges[:-1]) + BBHT_CAPPED_ROUNDS * 22
    # P(a capped round fails) <= 3/4 when 0 < M <= 3N/4 (BBHT Lemma 2), checked exactly
    for m in (1, 16, 100, 384):
        theta = math.asin(math.sqrt(m / space))
        fail = 1 - np.mean([math.sin((2 * t + 1) * theta) ** 2 for t in range(ranges[-1])])
        assert fail <= 0.75 + 1e-12


# --------------------------------------------------------------------------- counting


def test_counting_estimates_m16_within_its_precision(paper):
    """Emulated counting on the reference: the BHMT bound holds with probability
    >= 8/pi^2, the stated interval covers M = 16 at least as often as its stated
    confidence over 400 seeds, and the outcomes follow the exact phase-estimation law."""
    backend = EmulatedOracleBackend(paper)
    c = 7
    runs = [backend.count(c, seed) for seed in range(400)]
    bound = precision_bound(16, 512, c)
    within = np.mean([abs(r.estimate - 16) <= bound for r in runs])
    assert within >= 8 / math.pi ** 2 - 3 * math.sqrt(0.19 * 0.81 / 400)
    confidence = runs[0].confidence
    covered = np.mean([r.interval_low <= 16 <= r.interval_high for r in runs])
    assert confidence == 0.95
    assert covered >= confidence - 3 * math.sqrt(confidence * (1 - confidence) / 400)
    assert all(r.interval_low <= r.estimate <= r.interval_high and r.precision == max(
        r.estimate - r.interval_low, r.interval_high - r.estimate) for r in runs)
    probs = counting_distribution(16, 512, c)
    hist = np.bincount([r.outcome for r in runs], minlength=1 << c)
    top = np.argsort(probs)[-4:]
    for k in top:
        assert abs(hist[k] - 400 * probs[k]) <= 4 * math.sqrt(400 * probs[k]) + 2
    assert all(r.oracle_calls == 127 and r.circuit_qubits == 14 for r in runs)


@pytest.mark.parametrize("space,c", [(512, 7), (64, 4), (1 << 14, 9)])
def test_counting_interval_covers_every_m_with_its_confidence(space, c):
    """Exact coverage from the phase-estimation law: for each M the probability of the
    outcomes whose interval holds M is at least the stated confidence."""
    from qlattice_planner.quantum.counting import COUNTING_CONFIDENCE, confidence_interval
    intervals = [confidence_interval(k, c, space) for k in range(1 << c)]
    for m in sorted({0, 1, 2, 16, space // 7, space // 2, space - 1, space}):
        p = counting_distribution(m, space, c)
        coverage = sum(p[k] for k, (lo, hi) in enumerate(intervals) if lo <= m <= hi)
        assert coverage >= COUNTING_CONFIDENCE - 1e-9, (m, coverage)


def test_gate_level_counting_circuit_has_the_exact_distribution(paper):
    """The iterative phase-estimation circuit on Aer, against the exact law (chi-square)."""
    small = paper.with_changes(depth=2, goals=(Goal(1, 2),))
    m = enumerate_sequences(small).num_solutions
    backend = AerStatevectorBackend(small)
    c, shots = 3, 600
    from qiskit import transpile

    from qlattice_planner.quantum.counting import bit_reversed_outcome, counting_circuit
    qc = transpile(counting_circuit(backend.oracle, c), backend.simulator)
    counts = backend.simulator.run(qc, shots=shots, seed_simulator=5).result().get_counts()
    hist = np.zeros(1 << c)
    for key, v in counts.items():
        hist[bit_reversed_outcome(int(key, 2), c)] += v
    expected = shots * counting_distribution(m, small.search_space, c)
    keep = expected > 5
    chi2 = (((hist - expected) ** 2)[keep] / expected[keep]).sum()
    dof = keep.sum() - 1
    assert chi2 < dof + 4.5 * math.sqrt(2 * dof), (hist, expected)
    one = backend.count(c, seed=1)
    assert one.circuit_qubits == backend.circuit_qubits + 1 and one.fidelity == "gate-level"


def test_counting_policy_reports_its_circuit_and_estimate(paper):
    res = plan(paper, PlannerConfig(backend="ideal", policy="counting", counting_qubits=7, seed=4))
    assert res.code is ErrorCode.NONE
    assert res.counting.oracle_calls == 127 and res.counting.circuit_qubits == 14
    assert res.accounting.circuit_qubits == 14 and res.estimated_solutions == res.counting.estimate
    assert res.accounting.oracle_calls == 127 + sum(res.accounting.iterations_used)
    assert success_probability(res.accounting.iterations_used[0], 16, 512) > 0.5
