"""Iteration policies, retries, bounds and decoding of the planning loop."""

import math

import numpy as np
import pytest
from helpers_lattice import is_goal, load_paper_spec, naive_walk

from qlattice_planner.backends import EmulatedOracleBackend, IdealBackend, QubitBudgetError
from qlattice_planner.backends.aer import AerStatevectorBackend
from qlattice_planner.classical import enumerate_sequences, unpack_codes
from qlattice_planner.planning import PlannerConfig, bbht_bound, optimal_iterations, plan
from qlattice_planner.planning.bbht import BBHT_CAPPED_ROUNDS, bbht_ranges
from qlattice_planner.results import ErrorCode
from qlattice_planner.scenario import Goal, config_dir


@pytest.fixture(scope="module")
def paper_spec():
    return load_paper_spec(config_dir())


@pytest.mark.parametrize("m,n", [(16, 512), (1, 512), (3, 64), (1, 4), (5, 8), (100, 4096)])
def test_optimal_iterations_formula(m, n):
    t = optimal_iterations(m, n)
    assert t == math.floor(math.pi / (4 * math.asin(math.sqrt(m / n))))
    # it is (close to) the maximiser of sin^2((2t+1) theta) among t <= T
    theta = math.asin(math.sqrt(m / n))
    p = [math.sin((2 * k + 1) * theta) ** 2 for k in range(t + 2)]
    assert p[t] >= max(p[: t + 1]) - 1e-12


def test_optimal_iterations_reference_and_edges():
    assert optimal_iterations(16, 512) == 4
    assert optimal_iterations(0, 512) == 0
    assert optimal_iterations(512, 512) == 0


@pytest.mark.parametrize("policy", ["optimal", "fixed", "bbht", "schedule"])
def test_every_policy_returns_a_valid_goal_trajectory(paper, paper_spec, policy):
    cfg = PlannerConfig(backend="emulated-oracle", policy=policy, iterations=4, schedule=(1, 2, 4),
                        shots=64, seed=7)
    res = plan(paper, cfg)
    assert res.code is ErrorCode.NONE
    traj = res.trajectory
    walk = naive_walk(paper_spec, traj.codes)
    assert walk is not None and is_goal(paper_spec, walk[0][-1])
    assert [list(c) for c in walk[0]] == traj.as_lists()
    assert math.isclose(walk[1], traj.cost)
    assert res.accounting.attempts == len(res.accounting.iterations_used) >= 1
    shots = 1 if policy == "bbht" else cfg.shots   # BBHT measures once per round
    assert res.accounting.oracle_calls == sum(res.accounting.iterations_used) * shots
    assert res.accounting.shots == res.accounting.attempts * shots
    assert sum(s.count for s in res.samples) == shots
    assert res.valid_shots == sum(s.count for s in res.samples if s.valid)
    assert (res.num_solutions == 16) == (policy == "optimal")


def test_result_is_the_cheapest_valid_sample(paper):
    res = plan(paper, PlannerConfig(backend="ideal", policy="optimal", shots=1000, seed=1))
    valid_costs = [paper.follow(s.codes).cost for s in res.samples if s.valid]
    assert res.trajectory.cost == min(valid_costs)


def test_invalid_results_trigger_retries_up_to_max_attempts(paper):
    # t = 0 and one shot: each attempt succeeds with probability 16/512 only.
    cfg = PlannerConfig(backend="ideal", policy="fixed", iterations=0, shots=1, seed=3,
                        max_attempts=6)
    res = plan(paper, cfg)
    acc = res.accounting
    assert 1 <= acc.attempts <= 6 and acc.iterations_used == (0,) * acc.attempts
    if res.code is ErrorCode.NONE:
        assert paper.is_solution(res.samples[0].codes)
    else:
        assert res.accounting.attempts == 6 and res.trajectory is None
    retried = [plan(paper, PlannerConfig(backend="ideal", policy="fixed", iterations=0, shots=1,
                                         seed=s, max_attempts=4)) for s in range(40)]
    assert any(r.accounting.attempts > 1 for r in retried)
    assert all(r.accounting.attempts == 4 for r in retried if r.code is not ErrorCode.NONE)


def test_schedule_stops_at_first_success(paper):
    res = plan(paper, PlannerConfig(backend="ideal", policy="schedule", schedule=(4, 1, 2),
                                    shots=100, seed=0))
    assert res.accounting.iterations_used == (4,) and res.code is ErrorCode.NONE


def test_bbht_reports_no_valid_trajectory_within_bound(paper):
    far = paper.with_changes(goals=(Goal(3, 7),), depth=2)
    assert enumerate_sequences(far).num_solutions == 0
    res = plan(far, PlannerConfig(backend="emulated-oracle", policy="bbht", seed=1))
    assert res.code is ErrorCode.NO_VALID_PATH
    assert "no valid trajectory within depth 2" in res.message
    assert res.accounting.oracle_calls == sum(res.accounting.iterations_used) <= bbht_bound(far.search_space)
    assert res.accounting.shots == res.accounting.attempts == len(res.accounting.iterations_used)
    # the range grows by 6/5 up to sqrt(N); it stops after the capped rounds all failed
    ranges = bbht_ranges(far.search_space)
    assert res.accounting.attempts == len(ranges) - 1 + BBHT_CAPPED_ROUNDS
    assert all(t < r for t, r in zip(res.accounting.iterations_used, ranges + [ranges[-1]] * 99))


def test_bbht_finds_solutions_with_single_shots(paper):
    found = [plan(paper, PlannerConfig(backend="ideal", policy="bbht", seed=s))
             for s in range(30)]
    assert all(r.code is ErrorCode.NONE for r in found)
    assert all(r.accounting.shots == r.accounting.attempts for r in found)
    assert np.median([r.accounting.oracle_calls for r in found]) <= 4.5 * math.sqrt(512 / 16)


def test_optimal_with_no_solution_runs_nothing(paper):
    far = paper.with_changes(goals=(Goal(3, 7),), depth=1)
    res = plan(far, PlannerConfig(backend="ideal", policy="optimal"))
    assert res.code is ErrorCode.NO_VALID_PATH and res.accounting.attempts == 0 and res.num_solutions == 0


def test_timeout_and_cancel(paper):
    res = plan(paper, PlannerConfig(backend="ideal"), timeout_s=0.0)
    assert res.code is ErrorCode.TIMEOUT and res.trajectory is None
    res = plan(paper, PlannerConfig(backend="ideal"), should_cancel=lambda: True)
    assert res.code is ErrorCode.CANCELED


def test_qubit_budget(paper):
    with pytest.raises(QubitBudgetError, match="needs 13 qubits"):
        plan(paper, PlannerConfig(backend="aer-statevector", max_qubits=12))


def test_config_rejects_bad_values():
    for bad in [dict(backend="nope"), dict(shots=0), dict(max_attempts=0), dict(iterations=-1),
                dict(policy="schedule", schedule=()), dict(device="TPU"),
                dict(max_memory_mb=-1), dict(counting_qubits=17), dict(gate_level_max_qubits=-1)]:
        with pytest.raises(ValueError):
            PlannerConfig(**bad)
    with pytest.raises(ValueError):
        PlannerConfig(policy="sometimes")


@pytest.mark.aer
def test_bit_order_end_to_end(paper):
    """A goal with exactly one solution: the gate-level circuit's most frequent
    measurement, decoded, is that sequence (step 0 in the lowest bits)."""
    lat = paper.lattice
    unique = []
    for x in range(lat.width):
        for y in range(lat.height):
            cand = paper.with_changes(goals=(Goal(x, y),))
            enum = enumerate_sequences(cand)
            if enum.num_solutions == 1 and enum.solutions[0] != enum.solutions[0][::-1]:
                unique.append((cand, enum))
    assert unique, "no goal with a single, non-palindromic solution"
    cand, enum = unique[0]
    codes = enum.solutions[0]
    t = optimal_iterations(1, cand.search_space)
    for backend in (AerStatevectorBackend(cand), EmulatedOracleBackend(cand)):
        counts = backend.sample(t, 200, seed=2)
        top = max(counts, key=counts.get)
        assert unpack_codes(top, 3, 3) == codes
        assert counts[top] >= 190
    assert IdealBackend(cand).sample(t, 10, 1).keys() >= {enum.solution_indices[0]}


def test_cost_bounded_oracle_marks_only_cheaper_solutions(paper):
    from qlattice_planner.quantum.bitsim import run_oracle
    from qlattice_planner.quantum.oracle import build_oracle
    enum = enumerate_sequences(paper)
    for bound in (5.17, 5.3, 6.0):
        oracle = build_oracle(paper, cost_below=bound)
        check = run_oracle(oracle.circuit(), oracle.layout.prim_qubits, oracle.layout.phase)
        assert check.clean
        assert np.array_equal(check.marked, enum.marked & (enum.cost < bound - 1e-9))


@pytest.mark.parametrize("backend", ["ideal", "emulated-oracle"])
def test_adaptive_search_reaches_the_astar_optimum(paper, backend):
    from qlattice_planner.classical import astar
    best = astar(paper)
    for seed in range(3):
        res = plan(paper, PlannerConfig(backend=backend, policy="adaptive", seed=seed))
        assert res.code is ErrorCode.NONE
        assert math.isclose(res.trajectory.cost, best.cost)
        assert list(res.cost_history) == sorted(res.cost_history, reverse=True)
        assert math.isclose(res.cost_history[-1], best.cost)
        assert "optimal with high probability" in res.message


def test_defaults_come_from_planner_yaml():
    """config/planner.yaml is the one source of defaults for node, CLI and PlannerConfig."""
    import yaml

    from qlattice_planner.cli import build_parser
    params = yaml.safe_load((config_dir() / "planner.yaml").read_text())
    params = params["/**/qlattice_planner"]["ros__parameters"]
    cfg = PlannerConfig()
    assert cfg.backend == params["backend"] and cfg.policy.value == params["iteration_policy"]
    assert cfg.shots == params["shots"] and cfg.max_attempts == params["max_attempts"]
    assert list(cfg.schedule) == params["schedule"] and cfg.iterations == params["iterations"]
    assert cfg.max_qubits == params["max_qubits"]
    assert cfg.device == params["device"] and cfg.max_memory_mb == params["max_memory_mb"]
    assert cfg.gate_level_max_qubits == params["gate_level_max_qubits"]
    assert cfg.counting_qubits == params["counting_qubits"]
    args = build_parser().parse_args(["plan"])
    assert (args.backend, args.iteration_policy, args.shots) == (params["backend"],
                                                       params["iteration_policy"], params["shots"])
