"""Issue 16: what the device would call and what the simulator ran, per fidelity; the
emulated backend's name says so, its old name is still accepted with a warning."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from qlattice_planner.backends import EmulatedOracleBackend, make_backend
from qlattice_planner.lattice import PrimitiveSet, make_primitive
from qlattice_planner.mapplan import MapPlanOptions, Pose2D, plan_on_map
from qlattice_planner.maps import load_map_yaml, map_to_occupied
from qlattice_planner.params import PARAMETERS, DeprecatedNameWarning, canonical_backend, default
from qlattice_planner.planning import PlannerConfig, plan
from qlattice_planner.results import Accounting, Fidelity, as_json
from qlattice_planner.server.status import plan_summary

DATA = Path(__file__).parent / "data"
RADIUS = 0.1


def four_connected() -> PrimitiveSet:
    moves = [(1, 0), (0, 1), (-1, 0), (0, -1)]
    return PrimitiveSet(("default",), (tuple(make_primitive(dx, dy, 0, 0) for dx, dy in moves),))


def test_combine_keeps_calls_by_fidelity_summing_to_oracle_calls():
    a = Accounting.of_run(Fidelity.GATE_LEVEL, 7, backends=("aer-statevector",),
                          simulated_iterations=3)
    b = Accounting.of_run(Fidelity.EMULATED, 5, backends=("ideal",))
    c = Accounting.of_run(Fidelity.GATE_LEVEL, 2, backends=("aer-statevector",),
                          simulated_iterations=2)
    total = Accounting.combine([a, b, c])
    assert total.oracle_calls == 14 and total.simulated_iterations == 5
    assert total.calls_by_fidelity == {"gate-level": 9, "emulated": 5}
    assert sum(total.calls_by_fidelity.values()) == total.oracle_calls
    assert Accounting().calls_by_fidelity == {"gate-level": 0, "emulated": 0}


@pytest.mark.aer
def test_statevector_bbht_simulates_fewer_iterations_than_a_device_calls(paper):
    """Later BBHT rounds continue from the saved state: over seeds the simulator runs
    no more iterations than the largest round, a device all of them; the emulators
    run none."""
    for seed in range(3):
        res = plan(paper, PlannerConfig(backend="aer-statevector", policy="bbht", seed=seed))
        assert res.accounting.simulated_iterations <= max(res.accounting.iterations_used)
        assert res.accounting.oracle_calls == sum(res.accounting.iterations_used)
        assert res.accounting.calls_by_fidelity == {"gate-level": res.accounting.oracle_calls,
                                                     "emulated": 0}
        out = as_json(res)
        assert out["simulated_iterations"] == res.accounting.simulated_iterations
    for name in ("emulated-oracle", "ideal"):
        res = plan(paper, PlannerConfig(backend=name, policy="bbht", seed=1))
        assert res.accounting.simulated_iterations == 0 and res.accounting.oracle_calls > 0


@pytest.mark.aer
def test_whole_map_plan_splits_calls_and_segments_by_fidelity():
    """auto with a tiny gate_level_max_seconds emulates; with a large one it runs
    gate-level: the per-fidelity figures say which, and sum to the totals."""
    map_data = load_map_yaml(DATA / "maps" / "lse_arena" / "lse_arena.yaml")
    grid = map_to_occupied(map_data, 0.25, robot_radius_m=RADIUS)
    s, g = Pose2D(0.4, 0.4), Pose2D(1.1, 0.9)
    for seconds, fidelity, backend in ((60.0, "gate-level", "aer-statevector"),
                                       (1e-9, "emulated", "ideal")):
        config = PlannerConfig(backend="auto", policy="bbht", shots=4, seed=2,
                               gate_level_max_seconds=seconds)
        result = plan_on_map(grid, s, g, MapPlanOptions(four_connected(), depth=2,
                                                        config=config))
        out = result.to_dict()
        assert out["backend"] == backend and out["backend_requested"] == "auto"
        assert out["backends_run"] == [backend]
        calls = out["oracle_calls_by_fidelity"]
        assert sum(calls.values()) == out["oracle_calls"] == calls[fidelity] > 0
        segs = out["segments_by_fidelity"]
        assert segs[fidelity] == out["num_segments"] and sum(segs.values()) == segs[fidelity]
        assert out["simulated_iterations"] == sum(s["simulated_iterations"]
                                                  for s in out["segments"]) + sum(
            r["simulated_iterations"] for r in out["unused_runs"])
        status = as_json(plan_summary(result))
        assert status["oracle_calls_by_fidelity"] == calls
        assert status["segments_by_fidelity"] == segs and status["backends_run"] == [backend]
        assert status["simulated_iterations"] == out["simulated_iterations"]


def test_old_emulator_name_is_accepted_with_a_warning(paper):
    with pytest.warns(DeprecatedNameWarning, match="aer-compiled.*emulated-oracle"):
        config = PlannerConfig(backend="aer-compiled")
    assert config.backend == "emulated-oracle"
    with pytest.warns(DeprecatedNameWarning):
        backend = make_backend("aer-compiled", paper, PlannerConfig().limits)
    assert isinstance(backend, EmulatedOracleBackend) and backend.name == "emulated-oracle"
    with pytest.warns(DeprecatedNameWarning):
        assert PARAMETERS["backend"].check("aer-compiled") == "emulated-oracle"
    assert canonical_backend("ideal") == "ideal"


def test_old_emulator_name_on_the_command_line_warns_in_one_line():
    proc = subprocess.run([sys.executable, "-m", "qlattice_planner", "plan", "--backend",
                           "aer-compiled", "--policy", "optimal", "--shots", "4", "--json"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    warning = [ln for ln in proc.stderr.splitlines() if "deprecated" in ln]
    assert warning == ["qlattice-plan: warning: backend 'aer-compiled' is deprecated (it runs "
                       "no Aer: the oracle circuit is emulated); use 'emulated-oracle'"]
    assert json.loads(proc.stdout)["backend"] == "emulated-oracle"


def test_old_emulator_name_as_a_node_parameter():
    """The node validates its parameters with the same declaration: the old name is
    taken as the new one (the warning goes to the node's stderr)."""
    from qlattice_planner.ros.parameters import Settings
    values = {name: default(name) for name in PARAMETERS}
    values["backend"] = "aer-compiled"
    with pytest.warns(DeprecatedNameWarning):
        settings = Settings.from_values(values)
    assert settings.config.backend == "emulated-oracle"


@pytest.mark.aer
def test_counting_estimate_is_the_counting_circuits(paper):
    """Gate-level counting simulates the oracle's qubits and the control: its estimate
    says so (it said the oracle's width before)."""
    res = plan(paper, PlannerConfig(backend="aer-statevector", policy="counting", seed=1,
                                    counting_qubits=4))
    assert res.counting is not None and res.counting.circuit_qubits == 14
    assert res.estimate.simulated_qubits == 14 and "counting circuit" in res.estimate.basis
    assert res.accounting.simulated_iterations >= res.counting.oracle_calls == 15
