"""PINNED for issue 17 phase 1: the gate-level oracle refuses moving obstacles.

Until the oracle has step-indexed V operations (issue 17 phase 2), everything that builds
or runs it must refuse a scenario with moving obstacles with one clear line instead of
silently planning on the static obstacles alone: ``build_oracle``, ``oracle_layout``
(through ``Scenario.tables``), every backend that runs the oracle (aer-statevector,
aer-mps, emulated-oracle, the noisy backends, a Qiskit target) and ``resources``/``verify``;
``ideal`` plans from the enumerated spatiotemporal marked set and says so, and ``auto``
picks it. Phase 2 must replace this module by the oracle's verification on every basis
state with moving obstacles (and the sin^2 law at gate level).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from qlattice_planner.backends import BackendLimits, EmulatedOracleBackend, IdealBackend, make_backend
from qlattice_planner.cli import main
from qlattice_planner.planning import PlannerConfig, PlanStatus, plan
from qlattice_planner.quantum.oracle import build_oracle, oracle_layout
from qlattice_planner.scenario import load_scenario

CROSSING = Path(__file__).resolve().parents[1] / "config" / "scenarios" / "crossing.yaml"
REFUSAL = "does not support moving obstacles yet"


@pytest.fixture(scope="module")
def crossing():
    return load_scenario(CROSSING)


def test_oracle_and_its_layout_refuse(crossing):
    for build in (build_oracle, oracle_layout):
        with pytest.raises(ValueError, match=REFUSAL) as info:
            build(crossing)
        assert "\n" not in str(info.value) and "step_tables" in str(info.value)
    with pytest.raises(ValueError, match=REFUSAL):
        build_oracle(crossing, cost_below=10.0)
    with pytest.raises(ValueError, match="Scenario.tables"):
        _ = crossing.tables


@pytest.mark.parametrize("name", ["aer-statevector", "aer-mps", "emulated-oracle"])
def test_backends_that_run_the_oracle_refuse(crossing, name):
    with pytest.raises(ValueError, match=f"backend {name} .it runs the gate-level oracle. {REFUSAL}"):
        make_backend(name, crossing, BackendLimits())


@pytest.mark.parametrize("name", ["auto", "aer-statevector", "aer-mps"])
def test_noisy_backends_refuse(crossing, name):
    limits = BackendLimits(noise_model="depolarizing:1e-4,1e-3")
    with pytest.raises(ValueError, match=f"with noise depolarizing.*{REFUSAL}"):
        make_backend(name, crossing, limits)


def test_a_backend_given_a_prebuilt_static_oracle_refuses_too(crossing, paper):
    """An oracle built for the static scenario must not be run on the moving one."""
    static_oracle = build_oracle(paper)
    with pytest.raises(ValueError, match=REFUSAL):
        EmulatedOracleBackend(crossing, static_oracle)
    with pytest.raises(ValueError, match=REFUSAL):
        make_backend("emulated-oracle", crossing, BackendLimits(), static_oracle)


@pytest.mark.aer
def test_gate_level_and_noisy_classes_refuse(crossing, paper):
    from qlattice_planner.backends.aer import AerStatevectorBackend, QiskitBackend
    from qlattice_planner.backends.noisy import NoisyAerBackend
    from qlattice_planner.noise.spec import parse_noise
    static_oracle = build_oracle(paper)
    with pytest.raises(ValueError, match=REFUSAL):
        AerStatevectorBackend(crossing, static_oracle)
    with pytest.raises(ValueError, match=REFUSAL):
        NoisyAerBackend(crossing, parse_noise("depolarizing:1e-4,1e-3"), static_oracle)
    from qiskit_aer import AerSimulator
    with pytest.raises(ValueError, match=REFUSAL):
        QiskitBackend(crossing, AerSimulator(), static_oracle)


@pytest.mark.parametrize("argv", [
    ["plan", "--backend", "aer-statevector"],
    ["plan", "--backend", "emulated-oracle", "--policy", "adaptive"],
    ["plan", "--noise", "depolarizing:1e-4,1e-3"],
    ["sweep", "--backend", "aer-mps"],
    ["resources"],
    ["verify"],
], ids=["statevector", "compiled-adaptive", "noisy-auto", "sweep-mps", "resources", "verify"])
def test_cli_refuses_with_one_line(capsys, argv):
    assert main(argv[:1] + [str(CROSSING)] + argv[1:]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and REFUSAL in err and "Traceback" not in err


@pytest.mark.parametrize("policy", ["bbht", "adaptive", "optimal", "counting"])
def test_ideal_plans_on_the_spatiotemporal_marked_set_and_says_so(crossing, policy):
    result = plan(crossing, PlannerConfig(backend="ideal", policy=policy, seed=3, shots=16))
    assert result.status is PlanStatus.FOUND
    assert crossing.is_solution(result.trajectory.step_codes)
    acc = result.accounting
    assert acc.backend == "ideal" and acc.fidelity == "emulated" and acc.circuit_qubits == 0
    assert any("no gate-level oracle with step-indexed V" in c for c in acc.classical_inputs)
    if policy == "adaptive":  # Grover adaptive search ends at the spatiotemporal optimum
        assert result.trajectory.cost == pytest.approx(2 + 10 ** 0.5)


def test_auto_picks_ideal_and_says_why(crossing):
    backend = make_backend("auto", crossing, BackendLimits())
    assert isinstance(backend, IdealBackend) and backend.requested == "auto"
    assert "no step-indexed V yet" in backend.reason and "ideal" in backend.reason
    result = plan(crossing, PlannerConfig(seed=1))
    assert result.status is PlanStatus.FOUND and result.backend == "ideal"
