"""Noisy and hardware-like execution: noise specs, noisy backends, fake devices, noise-sweep.

Runs on the smallest scenario of the reference lattice: 3 primitives per class,
depth 2, goal (1, 2) - 8 qubits, N = 16, M = 2.
"""

import json
from dataclasses import replace

import numpy as np
import pytest
from helpers_noise import write_small_scenario

from qlattice_planner.backends import make_backend
from qlattice_planner.backends.aer import AerStatevectorBackend, _simulator
from qlattice_planner.classical import enumerate_sequences
from qlattice_planner.cli import main
from qlattice_planner.noise import NoiseSpecError, parse_noise
from qlattice_planner.noise.circuits import cx_u_block, saved_circuit
from qlattice_planner.noise.model import apply_readout
from qlattice_planner.noise.stats import Estimate, Verdict
from qlattice_planner.planning import PlannerConfig
from qlattice_planner.results import as_json
from qlattice_planner.scenario import Goal
from qlattice_planner.studies.noise_report import find_threshold
from qlattice_planner.studies.noise_sweep import NoisyPoint, log_grid

pytestmark = pytest.mark.aer

PRIMS = {"low": [{"dx": 0, "dy": 1, "to": "low"}, {"dx": -1, "dy": 1, "to": "low"},
                 {"dx": 1, "dy": 1, "to": "low"}],
         "high": [{"dx": 0, "dy": 3, "to": "high"}, {"dx": -1, "dy": 3, "to": "high"},
                  {"dx": 1, "dy": 3, "to": "high"}]}


@pytest.fixture(scope="module")
def small(paper):
    few = replace(paper.primitives, by_class=tuple(b[:3] for b in paper.primitives.by_class))
    return paper.with_changes(primitives=few, depth=2, goals=(Goal(1, 2),), name="small")


@pytest.fixture(scope="module")
def small_file(tmp_path_factory, paper):
    root = tmp_path_factory.mktemp("noise")
    return str(write_small_scenario(root, PRIMS))


def test_small_scenario_is_what_the_tests_assume(small):
    enum = enumerate_sequences(small)
    assert (enum.search_space, enum.num_solutions) == (16, 2)
    assert small.primitives.by_class[0][1].dx == PRIMS["low"][1]["dx"]


# ---------------------------------------------------------------- specs

def test_parse_noise_terms():
    spec = parse_noise(["depolarizing:1e-4,1e-3", "readout:0.01"])
    assert (spec.p1, spec.p2, spec.readout, spec.device) == (1e-4, 1e-3, 0.01, None)
    assert parse_noise(spec.text) == spec
    assert parse_noise("depolarizing:0,0").is_zero
    assert parse_noise("") is None and parse_noise("none") is None
    assert parse_noise("device:torino").device == "fake_torino"


@pytest.mark.parametrize("text, fragment", [
    ("depolarizing:0.1", "expected depolarizing:P1,P2"),
    ("depolarizing:0.1,1.5", "0..1"),
    ("readout:x", "not a number"),
    ("readout:0.1 readout:0.2", "given twice"),
    ("thermal:0.1", "unknown noise term"),
    ("depolarizing", "is not one of"),
    ("device:nosuch_device", "unknown device 'nosuch_device'"),
    ("device:fake_torino;readout:0.1", "do not combine"),
])
def test_bad_noise_specs_are_one_line(text, fragment):
    with pytest.raises(NoiseSpecError) as err:
        parse_noise(text)
    assert fragment in str(err.value) and "\n" not in str(err.value)


def test_config_noise_model_is_validated():
    assert PlannerConfig(noise_model="depolarizing:0.001,0.01").noise.p2 == 0.01
    assert PlannerConfig().noise_model == "" and PlannerConfig().noise is None
    with pytest.raises(ValueError, match="noise_model: noise term 'readout:2'") as err:
        PlannerConfig(noise_model="readout:2")
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("argv, fragment", [
    (["plan", "--noise", "depolarizing:0.1"], "--noise: noise term 'depolarizing:0.1'"),
    (["sweep", "--noise", "readout:-1"], "--noise: noise term 'readout:-1'"),
    (["plan", "--noise", "device:nosuch"], "unknown device 'nosuch'"),
    (["plan", "--noise", "depolarizing:0.1,0.1", "--backend", "ideal"], "backend ideal is emulated"),
    (["noise-sweep", "--devices", "fake_nosuch"], "unknown device 'fake_nosuch'"),
    (["noise-sweep", "--p2", "0.5,2"], "expected probabilities in (0, 1]"),
])
def test_cli_bad_noise_exits_2_with_one_line(capsys, argv, fragment):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert fragment in err and err.count("\n") == 1 and err.startswith("qlattice-plan: error:")


# ---------------------------------------------------------------- readout and statistics

def test_apply_readout_is_the_kronecker_confusion():
    rng = np.random.default_rng(0)
    probs = rng.random(8)
    probs /= probs.sum()
    m = [np.array([[0.9, 0.1], [0.2, 0.8]]), None, np.array([[0.7, 0.3], [0.05, 0.95]])]
    full = np.kron(np.kron(m[2], np.eye(2)), m[0])   # bit 0 is the lowest index bit
    np.testing.assert_allclose(apply_readout(probs, m), probs @ full, atol=1e-12)
    rows = np.stack([probs, probs[::-1]])
    np.testing.assert_allclose(apply_readout(rows, m)[1], probs[::-1] @ full, atol=1e-12)


def _point(p2: float, beats: bool) -> NoisyPoint:
    est = Estimate(0.5, 0.0, 0.4 if beats else 0.0, 0.6, 10, "shots")
    return NoisyPoint(f"p{p2}", p2, (), Verdict(1, est, 0.1, beats, 1), {}, 8)


@pytest.mark.parametrize("batch", [1, 2, 3])
@pytest.mark.parametrize("true_threshold", [3e-5, 1e-3, 4e-2])
def test_threshold_search_brackets_the_change(true_threshold, batch):
    """Rounds of ``batch`` points: the bracket is the grid step around the change, never
    more than ``batch`` new points a round, and for batch 1 a binary search's count."""
    grid = log_grid(per_decade=4)
    ran: list[float] = []
    rounds: list[int] = []

    def run_many(p2s):
        assert len(p2s) <= max(batch, 2)
        ran.extend(p2s)
        rounds.append(len(p2s))
        return [_point(p2, p2 <= true_threshold) for p2 in p2s]
    th = find_threshold(run_many, grid, batch=batch)
    assert th.last_beating <= true_threshold < th.first_failing
    assert grid.index(th.first_failing) == grid.index(th.last_beating) + 1
    assert th.monotone and th.rounds == len(rounds) and len(set(ran)) == len(ran)
    if batch == 1:
        assert len(ran) <= 2 + int(np.ceil(np.log2(len(grid))))
    else:
        assert len(rounds) <= 2 + int(np.ceil(np.log(len(grid)) / np.log(batch + 1)))
    known = {1e-4: _point(1e-4, true_threshold >= 1e-4), 1e-2: _point(1e-2, true_threshold >= 1e-2)}
    ran.clear()
    seeded = find_threshold(run_many, grid, known.get, batch=batch)
    assert (seeded.last_beating, seeded.first_failing) == (th.last_beating, th.first_failing)
    assert not set(ran) & set(known)


def test_threshold_outside_the_grid():
    grid = log_grid(per_decade=1)
    never = find_threshold(lambda p2s: [_point(p, False) for p in p2s], grid)
    assert never.last_beating is None
    th = find_threshold(lambda p2s: [_point(p, True) for p in p2s], grid)
    assert th.first_failing is None and th.last_beating == grid[-1]


# ---------------------------------------------------------------- noisy runs

def test_zero_noise_reproduces_the_noiseless_counts(small):
    plain = make_backend("aer-statevector", small, PlannerConfig().limits)
    zero = make_backend("aer-statevector", small,
                        PlannerConfig(noise_model="depolarizing:0,0").limits)
    assert zero.sweep([0, 1, 2], 500, 11) == plain.sweep([0, 1, 2], 500, 11)
    assert zero.noise["model"] == "depolarizing:0,0" and plain.noise is None


def test_noisy_circuit_without_noise_is_the_ideal_distribution(small):
    """The cx+u circuit the depolarizing model acts on, run without errors."""
    ideal = AerStatevectorBackend(small).probabilities([0, 1, 2, 3])
    block = cx_u_block(AerStatevectorBackend(small).oracle)
    assert {inst.operation.name for inst in block.body.data} <= {"cx", "u"}
    data = _simulator(method="statevector").run(
        saved_circuit(block, 3, [0, 1, 2, 3], pershot=False)).result().data(0)
    for t in range(4):
        np.testing.assert_allclose(data[f"t{t}"], ideal[t], atol=1e-9)


def test_plan_with_noise_echoes_the_model(capsys, small_file):
    code = main(["plan", small_file, "--noise", "depolarizing:1e-4,1e-3", "--noise",
                 "readout:0.01", "--policy", "optimal", "--shots", "40", "--seed", "3", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code in (0, 1) and out["backend"] == "aer-statevector" and out["shots"] == 40
    noise = out["noise"]
    assert noise["model"] == "depolarizing:0.0001,0.001;readout:0.01"
    assert noise["trajectories"] >= 40
    last = noise["transpiled"][str(out["iterations_used"][-1])]
    assert last["two_qubit_gates"] > 0 and last["depth"] > 0 and 0 < last["fidelity"] < 1
    code = main(["plan", small_file, "--policy", "optimal", "--shots", "10", "--json"])
    assert json.loads(capsys.readouterr().out)["noise"] is None


def test_full_depolarizing_gives_random_guessing(small):
    config = PlannerConfig(noise_model="depolarizing:1,1", shots=300)
    backend = make_backend("auto", small, config.limits)
    enum = enumerate_sequences(small)
    guess = enum.num_solutions / enum.search_space
    for t, counts in zip([1, 2], backend.sweep([1, 2], 300, 5)):
        valid = sum(c for idx, c in counts.items() if enum.marked[idx])
        sd = np.sqrt(guess * (1 - guess) * 300)
        assert abs(valid - 300 * guess) < 4 * sd, (t, valid)
        rows = backend.rows(t)[:, enum.marked].sum(axis=1)
        assert abs(rows.mean() - guess) < 0.01
    ideal = AerStatevectorBackend(small).distribution(2)[enum.marked].sum()
    assert ideal > 0.9   # without noise the same t would almost always be valid


@pytest.mark.slow
def test_fake_device_run_uses_only_its_gates_and_coupling_map(small):
    from qlattice_planner.noise.devices import fake_backend
    device = fake_backend("fake_torino")
    backend = make_backend("aer-statevector", small,
                           PlannerConfig(noise_model="device:torino").limits)
    dc = backend._device_circuit(2, [0, 1, 2])
    edges = set(device.coupling_map.get_edges())
    allowed = set(device.target.operation_names)
    seen_2q = 0
    for inst in dc.circuit.data:
        name = inst.operation.name
        qubits = tuple(dc.circuit.find_bit(q).index for q in inst.qubits)
        if name.startswith("save_"):
            continue
        assert name in allowed, name
        if len(qubits) == 2:
            seen_2q += 1
            assert qubits in edges, (name, qubits)
        assert len(qubits) <= 2
    assert seen_2q > 0 and dc.circuit.num_qubits == device.num_qubits
    # Routing moves the primitive qubits: the saves follow them (noiseless check).
    ideal = AerStatevectorBackend(small).probabilities([0, 1, 2])
    data = _simulator(method="statevector").run(dc.circuit).result().data(0)
    for t in range(3):
        np.testing.assert_allclose(np.asarray(data[f"t{t}"]).ravel(), ideal[t], atol=1e-9)
    backend.ensure([0, 1], 4, 1)
    rows = backend.rows(1)
    # K trajectories, or one exact row where the density matrix is cheaper
    assert rows.shape == ((1, 16) if backend.exact else (4, 16))
    assert np.allclose(rows.sum(axis=1), 1.0)
    assert backend.noise["device"] == "fake_torino" and backend.noise["two_qubit_gates"] == ["cz"]


@pytest.mark.slow
def test_noise_sweep_json_and_plot(capsys, small_file, tmp_path):
    png = tmp_path / "noise.png"
    code = main(["noise-sweep", small_file, "--p2", "1e-4,1e-1", "--devices", "none",
                 "--trajectories", "30", "--threshold-per-decade", "1", "--seed", "2",
                 "--plot", str(png), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and png.stat().st_size > 0
    assert out["random_guess"] == 2 / 16 and out["optimal_t"] == 2
    assert out["iterations"] == [0, 1, 2, 3, 4]
    assert out["sin2_law"] == pytest.approx(out["noiseless_gate_level"], abs=1e-9)
    low, high = out["points"]
    assert low["verdict"]["beats_random"] and not high["verdict"]["beats_random"]
    assert low["verdict"]["best_t"] == 2 and low["rows"][0]["p_valid"] == pytest.approx(2 / 16)
    assert all(abs(r["p_valid"] - 2 / 16) < 0.05 for r in high["rows"])
    th = out["threshold"]
    assert th["last_beating_p2"] is not None and th["first_failing_p2"] is not None
    assert th["last_beating_p2"] < th["first_failing_p2"] <= 0.1
    assert th["monotone"] and th["budget_p2"] is not None
    row = low["rows"][2]
    assert row["budget_p_valid"] == pytest.approx(
        row["budget_fidelity"] * row["noiseless"] + (1 - row["budget_fidelity"]) * 2 / 16)


def test_trajectories_agree_with_the_exact_density_matrix(small):
    from qlattice_planner.backends.noisy import NoisyAerBackend
    spec = parse_noise("depolarizing:0.002,0.02;readout:0.02")
    exact = NoisyAerBackend(small, spec, simulation="density_matrix")
    sampled = NoisyAerBackend(small, spec, oracle=exact.oracle, trajectories=400,
                              simulation="trajectories")
    assert exact.exact and not sampled.exact
    marked = enumerate_sequences(small).marked
    exact_p = exact.probabilities([0, 1, 2])
    sampled.ensure([0, 1, 2], 400, 9)
    for t in (0, 1, 2):
        assert exact_p[t].sum() == pytest.approx(1.0)
        rows = sampled.rows(t)[:, marked].sum(axis=1)
        se = rows.std(ddof=1) / np.sqrt(rows.size) + 1e-12
        assert abs(rows.mean() - exact_p[t][marked].sum()) < 4 * se + 1e-9, t
    ideal = AerStatevectorBackend(small).distribution(2)[marked].sum()
    assert exact_p[2][marked].sum() < ideal - 0.05   # the noise is visible at all


def test_node_parameter_noise_model_passes_through():
    from qlattice_planner.params import default
    from qlattice_planner.ros.parameters import PARAMETERS, Settings
    values = {k: default(k) for k in PARAMETERS}
    assert values["noise_model"] == "" and Settings.from_values(values).config.noise is None
    job = Settings.from_values({**values, "noise_model": "depolarizing:0.001,0.01"}).job_settings()
    assert job.config.noise.p2 == 0.01
    with pytest.raises(ValueError, match="noise_model: noise term 'readout:7'") as err:
        Settings.from_values({**values, "noise_model": "readout:7"})
    assert "\n" not in str(err.value)


def test_verdict_states_its_confidence_trajectories_and_p_value():
    """Issue 16: a verdict names its confidence level, K and a p-value, the exact binomial
    tail of random guessing (computed here with math.comb), Bonferroni-corrected."""
    import math

    from qlattice_planner.noise.stats import CONFIDENCE, verdict
    k, guess = 32, 1 / 32
    per_t = {0: np.full(k, guess), 1: np.full(k, 0.13), 2: np.full(k, 0.05)}
    v = verdict(per_t, guess, k, trajectories=k)
    successes = math.ceil(0.13 * k)
    tail = sum(math.comb(k, i) * guess ** i * (1 - guess) ** (k - i)
               for i in range(successes, k + 1))
    assert v.best_t == 1 and v.p_value == pytest.approx(min(1.0, 3 * tail), rel=1e-9)
    out = as_json(v)
    assert out["confidence"] == CONFIDENCE and out["p_value"] == v.p_value
    assert out["samples"] == out["trajectories"] == k
    assert "95% confidence" in v.text and "K = 32 shots, one per noise trajectory" in v.text
    assert "p = " in v.text
    # half the shots, the same fraction: a larger p-value, a weaker statement
    assert verdict(per_t, guess, 16).p_value > v.p_value
