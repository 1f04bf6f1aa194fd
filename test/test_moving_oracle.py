"""The gate-level oracle with step-indexed V (issue 17): verified on every basis state.

With moving obstacles the oracle walks (step, configuration) states (V_k of step k, the
static P), so time costs no qubits. Checked against the independent spatiotemporal brute
force of ``helpers_moving`` (written from the issue's semantics, never the project's tables):
the marked set on every basis state of the primitive registers, clean ancillas, the
cost-bounded oracle of Grover adaptive search, and the width against the static oracle's.
Replaces phase 1's pinned refusal.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from helpers_lattice import lattice_specs, pack
from helpers_moving import load_moving_case, moving_cases, naive_timed_solutions
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from qlattice_planner.cli import main
from qlattice_planner.quantum.bitsim import run_oracle
from qlattice_planner.quantum.oracle import build_oracle, oracle_layout
from qlattice_planner.quantum.resources import verify_oracle
from qlattice_planner.results import ErrorCode
from qlattice_planner.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "config" / "scenarios"
SETTINGS = settings(max_examples=120, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _marked(oracle) -> list[int]:
    check = run_oracle(oracle.circuit(), oracle.layout.prim_qubits, oracle.layout.phase)
    assert check.dirty_qubits == [] and check.phase_errors == 0, check.dirty_qubits
    return sorted(np.flatnonzero(check.marked).tolist())


@pytest.mark.slow
@SETTINGS
@given(moving_cases(lattice_specs(max_depth=3, max_prims=5, max_side=5)))
def test_oracle_marks_the_timed_brute_force_on_every_basis_state(tmp_path_factory, case):
    spec, obstacles, scenario = load_moving_case(case, tmp_path_factory)
    m = scenario.bits_per_step
    expected = sorted(pack(codes, m) for codes in naive_timed_solutions(spec, obstacles))
    oracle = build_oracle(scenario)
    assert _marked(oracle) == expected
    assert oracle_layout(scenario).num_qubits == oracle.num_qubits


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(moving_cases(lattice_specs(max_depth=3, max_prims=4, max_side=5)), st.floats(0.0, 8.0))
def test_cost_bounded_oracle_with_moving_obstacles(tmp_path_factory, case, bound):
    """Grover adaptive search's oracle marks the timed solutions cheaper than the bound."""
    spec, obstacles, scenario = load_moving_case(case, tmp_path_factory)
    m = scenario.bits_per_step
    expected = sorted(pack(codes, m) for codes, cost in
                      naive_timed_solutions(spec, obstacles).items() if cost < bound - 1e-9)
    assert _marked(build_oracle(scenario, cost_below=bound)) == expected


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(moving_cases(lattice_specs(max_depth=4, max_prims=3, max_side=4)))
def test_deeper_oracles_with_moving_obstacles(tmp_path_factory, case):
    """Depth 4: middle steps whose update is planned on each step's own V_k."""
    spec, obstacles, scenario = load_moving_case(case, tmp_path_factory)
    if scenario.search_space > 1 << 12:
        return
    m = scenario.bits_per_step
    expected = sorted(pack(codes, m) for codes in naive_timed_solutions(spec, obstacles))
    assert _marked(build_oracle(scenario)) == expected


@pytest.mark.parametrize("name, solutions", [("crossing", 4), ("crossing_slow", 6)])
def test_crossing_scenarios_verify(name, solutions):
    scenario = load_scenario(SCENARIOS / f"{name}.yaml")
    report = verify_oracle(scenario)
    assert report.ok and report.marked == report.num_solutions == solutions, report
    assert report.phase_errors == 0 and report.dirty_qubits == ()
    static = load_scenario(SCENARIOS / f"{name}.yaml").with_changes(moving_obstacles=())
    # no time register: at most the static oracle's width plus one flag per extra flagged step
    extra = scenario.depth - 1
    assert report.qubits <= verify_oracle(static).qubits + extra


def test_verify_and_resources_run_with_moving_obstacles(capsys):
    assert main(["verify", str(SCENARIOS / "crossing.yaml")]) == 0
    out = capsys.readouterr().out
    assert out.startswith("OK: oracle marks 4 of 512 sequences, classical reference 4"), out
    assert main(["resources", str(SCENARIOS / "crossing.yaml"), "--json"]) == 0


# ---------------------------------------------------------------- gate level, every backend

CROSSING_SOLUTIONS = {(6, 0, 1), (0, 6, 1), (4, 0, 3), (0, 4, 3)}


@pytest.fixture(scope="module")
def crossing():
    return load_scenario(SCENARIOS / "crossing.yaml")


@pytest.mark.aer
@pytest.mark.slow
def test_crossing_amplifies_as_the_sin2_law_says_at_gate_level(crossing):
    """M = 4 of N = 512 from the spatiotemporal enumeration: the statevector's exact
    probabilities of the marked (timed) set follow sin^2((2t+1) theta), every marked
    sequence alike; sampled shots agree within 4 sigma, and T = 8 gives ~all valid."""
    from qlattice_planner.backends import success_probability
    from qlattice_planner.backends.aer import AerStatevectorBackend
    from qlattice_planner.classical import enumerate_sequences
    marked = enumerate_sequences(crossing).marked
    assert int(marked.sum()) == 4 and marked.size == 512
    backend = AerStatevectorBackend(crossing)
    assert backend.circuit_qubits == oracle_layout(crossing).num_qubits
    ts = list(range(0, 9))
    probs = backend.probabilities(ts)
    for t in ts:
        p = success_probability(t, 4, 512)
        law = np.where(marked, p / 4, (1 - p) / 508)
        assert np.allclose(probs[t], law, atol=1e-9), t
    counts = backend.sweep([1, 4, 8], 1000, seed=3)
    for t, c in zip([1, 4, 8], counts):
        valid = sum(n for k, n in c.items() if marked[k])
        p = success_probability(t, 4, 512)
        assert abs(valid - 1000 * p) <= 4 * (1000 * p * (1 - p)) ** 0.5 + 1, (t, valid)
    assert success_probability(8, 4, 512) > 0.995


@pytest.mark.aer
@pytest.mark.slow
@pytest.mark.parametrize("backend", ["aer-statevector", "aer-mps", "emulated-oracle", "ideal",
                                     "auto"])
@pytest.mark.parametrize("policy", ["bbht", "adaptive", "counting", "optimal"])
def test_every_backend_and_policy_plans_the_crossing(crossing, backend, policy):
    from qlattice_planner.planning import PlannerConfig, plan
    if (backend, policy) == ("aer-mps", "counting"):
        pytest.skip("counting on MPS (a 25-qubit controlled circuit) takes ~45 s; "
                    "aer-statevector covers its gate-level counting")
    result = plan(crossing, PlannerConfig(backend=backend, policy=policy, seed=5, shots=200))
    assert result.code is ErrorCode.NONE, result.message
    codes = tuple(result.trajectory.step_codes)
    assert codes in CROSSING_SOLUTIONS, codes
    if policy == "adaptive":  # the cheapest timed trajectories: [4, 3] with a wait
        assert codes in {(4, 0, 3), (0, 4, 3)}
    acc = result.accounting
    width = oracle_layout(crossing).num_qubits  # the step-indexed oracle; counting and
    if policy in ("bbht", "optimal"):         # adaptive's cost-bounded one are wider
        assert acc.circuit_qubits == width
    else:
        assert acc.circuit_qubits >= width
    if backend != "auto":  # auto says which it chose (counting's wider circuit: emulated)
        gate_level = backend in ("aer-statevector", "aer-mps")
        assert (acc.fidelity == "gate-level") == gate_level, acc.fidelity
    assert result.backend_reason


@pytest.mark.aer
@pytest.mark.slow
def test_noisy_gate_level_run_with_moving_obstacles(crossing):
    from qlattice_planner.planning import PlannerConfig, plan
    result = plan(crossing, PlannerConfig(backend="aer-statevector", policy="optimal", seed=2,
                                          shots=300, noise_model="depolarizing:0.0005,0.002"))
    assert result.noise is not None
    assert result.accounting.fidelity == "gate-level"
    if result.trajectory is not None:  # every sampled sequence is checked in space-time
        assert tuple(result.trajectory.step_codes) in CROSSING_SOLUTIONS
