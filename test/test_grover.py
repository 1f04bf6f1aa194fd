"""Grover on every backend against theory: the sin^2 law and the reference result.

theta = asin(sqrt(M/N)); after t iterations a shot is valid with probability
sin^2((2t+1) theta), and all marked sequences are equally likely.
"""

import math

import numpy as np
import pytest
from helpers_lattice import build_scenario, lattice_specs
from hypothesis import given, settings

from qlattice_planner.backends import EmulatedOracleBackend, IdealBackend, success_probability
from qlattice_planner.backends.aer import AerMPSBackend, AerStatevectorBackend, QiskitBackend
from qlattice_planner.classical import enumerate_sequences
from qlattice_planner.quantum.bitsim import run_oracle
from qlattice_planner.quantum.grover import diffuser, native_oracle_circuit
from qlattice_planner.quantum.oracle import build_oracle
from qlattice_planner.scenario import Goal

pytestmark = pytest.mark.aer
AerSimulator = pytest.importorskip("qiskit_aer").AerSimulator

SHOTS = 1000
THETA = math.asin(math.sqrt(16 / 512))


def _valid(counts, marked):
    return sum(k for idx, k in counts.items() if marked[idx])


def _within_4_sigma(valid, t, shots=SHOTS):
    p = math.sin((2 * t + 1) * THETA) ** 2
    sigma = math.sqrt(shots * p * (1 - p))
    return abs(valid - shots * p) <= max(4 * sigma, 1.0)


def _two_primitive_counts(paper, counts):
    """Shots per goal-reaching 2-primitive trajectory (its 3 sequences pooled)."""
    m, d = paper.bits_per_step, paper.depth
    split = {}
    for idx, k in counts.items():
        codes = [(idx >> (m * s)) & ((1 << m) - 1) for s in range(d)]
        traj = paper.follow(codes)
        if traj is not None and traj.num_primitives == 2 and paper.is_solution(codes):
            split[traj.codes] = split.get(traj.codes, 0) + k
    return split


@pytest.fixture(scope="module")
def oracle(paper):
    return build_oracle(paper)


@pytest.fixture(scope="module")
def marked(paper):
    return enumerate_sequences(paper).marked


BACKENDS = {
    "aer-statevector": lambda s, o: AerStatevectorBackend(s, oracle=o),
    "aer-mps": lambda s, o: AerMPSBackend(s, oracle=o),
    "emulated-oracle": lambda s, o: EmulatedOracleBackend(s, oracle=o),
}


@pytest.mark.parametrize("name", list(BACKENDS))
def test_reference_sweep_follows_sin2_law(paper, oracle, marked, name):
    backend = BACKENDS[name](paper, oracle)
    counts = backend.sweep(list(range(1, 8)), SHOTS, seed=11)
    for t, c in zip(range(1, 8), counts):
        assert sum(c.values()) == SHOTS
        assert _within_4_sigma(_valid(c, marked), t), (name, t, _valid(c, marked))
    at4 = counts[3]
    assert _valid(at4, marked) >= 990
    split = _two_primitive_counts(paper, at4)
    assert sorted(split) == [(4, 3), (6, 1)]
    for k in split.values():
        assert 137 <= k <= 237


def test_reference_t4_with_simulator_shots(paper, oracle, marked):
    """Aer's own measurement (not shots drawn from the saved probabilities)."""
    counts = AerStatevectorBackend(paper, oracle=oracle).run_shots(4, SHOTS, seed=5)
    assert _valid(counts, marked) >= 990
    split = _two_primitive_counts(paper, counts)
    assert sorted(split) == [(4, 3), (6, 1)]
    assert all(137 <= k <= 237 for k in split.values())


@pytest.mark.slow
def test_mps_t4_with_simulator_shots(paper, oracle, marked):
    counts = AerMPSBackend(paper, oracle=oracle).run_shots(4, SHOTS, seed=5)
    assert _valid(counts, marked) >= 990


def test_compiled_evolution_equals_explicit_numpy_grover(paper, oracle):
    """The emulator's two-dimensional evolution against the full 2**n-amplitude
    Grover iteration in numpy with the oracle's verified phase (an independent
    computation), on the reference and on a random marked set."""
    comp = EmulatedOracleBackend(paper, oracle=oracle)
    rng = np.random.default_rng(4)
    for marked in (comp.marked, rng.random(512) < 0.1):
        state = np.full(marked.size, 1 / math.sqrt(marked.size))
        for t in range(12):
            if marked is comp.marked:
                got = comp.distribution(t)
            else:
                from qlattice_planner.backends.emulated import grover_distribution
                got = grover_distribution(marked, t)
            assert np.allclose(state ** 2, got, atol=1e-12), t
            state = np.where(marked, -state, state)
            state = 2 * state.mean() - state


@pytest.mark.slow
def test_exact_distributions_agree_across_backends(paper, oracle, marked):
    """Statevector, MPS and compiled give the same exact probabilities, and
    they equal the amplitude law used by the ideal backend."""
    ts = [0, 1, 3]
    sv = AerStatevectorBackend(paper, oracle=oracle).probabilities(ts)
    mps = AerMPSBackend(paper, oracle=oracle).probabilities(ts)
    comp = EmulatedOracleBackend(paper, oracle=oracle).probabilities(ts)
    n, mk = marked.size, int(marked.sum())
    for t in ts:
        p = success_probability(t, mk, n)
        law = np.where(marked, p / mk, (1 - p) / (n - mk))
        for probs in (sv[t], mps[t], comp[t]):
            assert np.allclose(probs, law, atol=1e-9)


def test_small_scenario_same_sampled_distribution_on_every_backend(paper):
    """Chi-square homogeneity of sampled counts (fixed seeds) across backends."""
    small = paper.with_changes(depth=2, goals=(Goal(1, 2),))
    enum = enumerate_sequences(small)
    assert enum.num_solutions > 0
    o = build_oracle(small)
    backends = [AerStatevectorBackend(small, oracle=o), AerMPSBackend(small, oracle=o),
                EmulatedOracleBackend(small, oracle=o), IdealBackend(small),
                QiskitBackend(small, AerSimulator(), oracle=o)]
    shots = 4000
    results = [b.sample(1, shots, seed=100 + i) for i, b in enumerate(backends)]
    # Pool outcomes: each marked sequence, and "any unmarked" as one bin.
    bins = [int(i) for i in enum.solution_indices]
    table = []
    for c in results:
        row = [c.get(i, 0) for i in bins]
        row.append(shots - sum(row))
        table.append(row)
    table = np.array(table, dtype=float)
    expected = table.sum(axis=0, keepdims=True) * table.sum(axis=1, keepdims=True) / table.sum()
    keep = expected.min(axis=0) > 0
    chi2 = (((table - expected) ** 2)[:, keep] / expected[:, keep]).sum()
    dof = (table.shape[0] - 1) * (keep.sum() - 1)
    # p < 1e-4 threshold: chi2 > dof + 4.5 * sqrt(2 dof) (normal approximation)
    assert chi2 < dof + 4.5 * math.sqrt(2 * dof), (chi2, dof)


def test_diffuser_is_inversion_about_the_mean():
    from qiskit.quantum_info import Operator
    n = 3
    op = Operator(diffuser(n)).data
    s = np.full((1 << n, 1), 1 / math.sqrt(1 << n))
    ref = 2 * s @ s.T - np.eye(1 << n)
    phase = op[0, 0] / ref[0, 0]
    assert abs(abs(phase) - 1) < 1e-9
    assert np.allclose(op, phase * ref, atol=1e-9)


def test_qiskit_sampler_v2_path(paper, oracle, marked):
    """The hardware path: a SamplerV2 (Aer's here) runs the full circuit."""
    from qiskit_aer.primitives import SamplerV2
    backend = QiskitBackend(paper, SamplerV2(seed=3), oracle=oracle)
    counts = backend.sample(4, 500, seed=None)
    assert sum(counts.values()) == 500 and _valid(counts, marked) >= 490
    assert backend.qubits == oracle.num_qubits


def test_line_routed_circuit_uses_neighbours_only(oracle):
    from qlattice_planner.quantum.grover import line_routed_grover_circuit
    qc = line_routed_grover_circuit(oracle, 2)
    for inst in qc.data:
        qubits = [qc.find_bit(q).index for q in inst.qubits]
        if inst.operation.name in ("cx", "swap"):
            assert abs(qubits[0] - qubits[1]) == 1, inst
        elif inst.operation.name not in ("measure", "barrier"):
            assert len(qubits) == 1, inst.operation.name


@settings(max_examples=40, deadline=None)
@given(lattice_specs(max_depth=3))
def test_native_oracle_circuit_computes_the_same_phase(spec):
    """The X-frame form Aer runs (X and all-ones MCX only) marks exactly the
    classical solution set and leaves every other qubit clean."""
    scenario = build_scenario(spec)
    oracle = build_oracle(scenario)
    qc = native_oracle_circuit(oracle)
    for inst in qc.data:
        op = inst.operation
        assert op.name in ("x", "cx", "ccx", "mcx") and getattr(op, "ctrl_state", 0) in (
            0, (1 << getattr(op, "num_ctrl_qubits", 0)) - 1)
    check = run_oracle(qc, oracle.layout.prim_qubits, oracle.layout.phase)
    assert check.clean
    assert np.array_equal(check.marked, enumerate_sequences(scenario).marked)


def test_distribution_cache_continues_runs_exactly(paper, oracle):
    """Any order of requested t gives the exact law; the statevector continues
    from its saved state (t_max iterations in all), MPS re-runs."""
    sv = AerStatevectorBackend(paper, oracle=oracle)
    comp = EmulatedOracleBackend(paper, oracle=oracle)
    ts = [0, 2, 1, 5, 3, 9, 4, 9, 6]
    for t in ts:
        assert np.allclose(sv.distribution(t), comp.distribution(t), atol=1e-9), t
    assert sv.simulated_iterations == max(ts)
