"""Every Grover run reports its oracle's CX count (issue 23.9): gate-level runs from the
circuit they built, transpiled as every count is quoted (cx + u, level 1); the ``ideal``
emulation builds no circuit and says "not counted" (None). The reference figure is
computed here with Qiskit's own transpiler on an oracle built apart."""

from __future__ import annotations

from pathlib import Path

import pytest
from qiskit import transpile

from qlattice_planner.lattice import PrimitiveSet, make_primitive
from qlattice_planner.mapplan import MapPlanOptions, Pose2D, plan_on_map
from qlattice_planner.maps import load_map_yaml, map_to_occupied
from qlattice_planner.planning import PlannerConfig, plan
from qlattice_planner.quantum.oracle import build_oracle
from qlattice_planner.results import Accounting, Fidelity

DATA = Path(__file__).parent / "data"


def _cx(scenario) -> int:
    circuit = transpile(build_oracle(scenario).circuit(), basis_gates=["cx", "u"],
                        optimization_level=1, qubits_initially_zero=False, seed_transpiler=0)
    return int(circuit.count_ops().get("cx", 0))


@pytest.mark.aer
def test_gate_level_runs_count_their_oracles_cx_and_ideal_says_not_counted(paper):
    want = _cx(paper)
    assert want == 352   # the reference oracle at depth 3 (quantum.oracle.layout's doc)
    for backend in ("aer-statevector", "emulated-oracle"):
        res = plan(paper, PlannerConfig(backend=backend, policy="bbht", seed=1))
        assert res.accounting.oracle_cx == want
    res = plan(paper, PlannerConfig(backend="ideal", policy="bbht", seed=1))
    assert res.accounting.oracle_cx is None


def test_combined_cx_is_the_largest_counted_one():
    a = Accounting.of_run(Fidelity.GATE_LEVEL, 3, oracle_cx=120)
    b = Accounting.of_run(Fidelity.EMULATED, 5)
    c = Accounting.of_run(Fidelity.GATE_LEVEL, 1, oracle_cx=80)
    assert Accounting.combine([a, b, c]).oracle_cx == 120
    assert Accounting.combine([b, b]).oracle_cx is None


@pytest.mark.aer
def test_map_segments_do_not_count_cx():
    """A whole-map plan's segments say "not counted" (None) for CX on every backend: a
    transpile per segment made gate-level map plans 7x slower (the node's corridor test
    8 s -> over its 60 s limit); ``plan`` on one scenario counts it (above)."""
    moves = [(1, 0), (0, 1), (-1, 0), (0, -1)]
    prims = PrimitiveSet(("default",), (tuple(make_primitive(dx, dy, 0, 0) for dx, dy in moves),))
    grid = map_to_occupied(load_map_yaml(DATA / "maps" / "lse_arena" / "lse_arena.yaml"), 0.25,
                           robot_radius_m=0.1)
    s, g = Pose2D(0.4, 0.4), Pose2D(1.1, 0.9)
    for backend in ("aer-statevector", "ideal"):
        config = PlannerConfig(backend=backend, policy="bbht", shots=4, seed=2)
        result = plan_on_map(grid, s, g, MapPlanOptions(prims, depth=2, config=config))
        out = result.to_dict()
        assert out["segments"]
        for seg in out["segments"]:
            counts = [r["oracle_cx"] for r in seg["runs"]]
            assert counts == [None] * len(counts) and seg["oracle_cx"] is None
