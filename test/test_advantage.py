"""Issue 16: the advantage study, its points independent and its arithmetic checked."""

import dataclasses
import json
import math

import pytest

from qlattice_planner.classical import astar, enumerate_sequences
from qlattice_planner.cli import main
from qlattice_planner.planning.bbht import bbht_expected_calls, known_m_expected_calls
from qlattice_planner.quantum import fault_tolerant as ft
from qlattice_planner.studies.advantage import (
    AdvantageRow,
    ProblemSpec,
    crossover,
    evaluate,
    map_segment,
)

MEASURED = {"astar_s_per_expansion", "check_s_per_guess", "astar_s", "random_s", "quantum_s",
            "break_even_s"}


def test_reference_point(paper):
    r = evaluate(paper, repeats=2)
    enum = enumerate_sequences(paper)
    search = astar(paper)
    assert (r.search_space, r.num_solutions, r.b_max) == (512, enum.num_solutions, 8)
    assert r.b_avg == search.successors / search.branching_expansions
    assert r.paper_condition == (r.b_avg > math.sqrt(8))
    assert r.bbht_calls == pytest.approx(bbht_expected_calls(16, 512))
    assert r.known_m_calls == pytest.approx(known_m_expected_calls(16, 512))
    assert r.random_guesses == 32.0 and r.astar_expansions == search.expansions
    assert r.circuit_qubits == 13 and r.astar_found
    assert r.astar_s == pytest.approx(r.astar_expansions * r.astar_s_per_expansion)
    if ft.available():
        assert r.quantum_s == pytest.approx(r.bbht_calls * r.iteration_runtime_s)
        assert r.break_even_s == pytest.approx(r.quantum_s / r.astar_expansions)
        assert r.astar_speedup == pytest.approx(r.quantum_s / r.astar_s)
    json.dumps(r.to_dict())


def test_points_are_pure_functions_of_their_spec():
    """Two evaluations of one spec agree on everything but the measured times."""
    spec = ProblemSpec(8, 16, 3, 0.2, seed=7)
    a, b = (dataclasses.asdict(evaluate(spec, repeats=1)) for _ in range(2))
    for key in set(a) - MEASURED:
        assert a[key] == b[key], key
    scenario = spec.scenario()
    assert enumerate_sequences(scenario).num_solutions == a["num_solutions"] >= 1
    assert ProblemSpec(8, 16, 3, 0.2, seed=8).scenario().occupied.tolist() != \
        scenario.occupied.tolist()


def _row(n: float, quantum: float, classical: float) -> AdvantageRow:
    return AdvantageRow(
        label=f"n{n:g}", width=4, height=8, depth=3, search_space=n, num_solutions=1, b_max=8,
        b_avg=4.0, circuit_qubits=10, iteration_cx=100, bbht_calls=1.0, known_m_calls=1.0,
        astar_expansions=10, astar_found=True, random_guesses=float(n), oracle_states=10,
        iteration_runtime_s=0.1, physical_qubits=1000, t_count_per_iteration=10,
        assumptions={}, paper_condition=True, astar_s_per_expansion=1e-6,
        check_s_per_guess=1e-6, quantum_s=quantum, astar_s=classical, random_s=classical,
        break_even_s=quantum / 10, timing="")


def test_crossover_is_measured_where_quantum_gets_faster_and_extrapolated_otherwise():
    # quantum ~ N^0.5, classical ~ N: they cross where 1e2 N^0.5 = 1e-3 N -> N = 1e10
    rows = [_row(n, 1e2 * n ** 0.5, 1e-3 * n) for n in (1e2, 1e4, 1e6)]
    c = crossover(rows, "astar")
    assert c.measured is None and c.extrapolated_n == pytest.approx(1e10, rel=1e-6)
    assert c.slopes == pytest.approx((0.5, 1.0))
    rows.append(_row(1e12, 1e2 * 1e6, 1e-3 * 1e12))
    assert crossover(rows, "astar").measured == "n1e+12"
    flat = [_row(n, 1.0 * n, 1e-3 * n ** 0.5) for n in (1e2, 1e4)]
    assert crossover(flat, "random").extrapolated_n is None


def test_map_segment_is_a_window_around_the_start(paper):
    sc = map_segment("test/data/maps/nav2_smoothers_world/smoothers_world.yaml",
                     (1.0, 1.0, 0.0), (13.0, 13.0), 2)
    assert sc.depth == 2 and sc.goals and not sc.occupied[sc.start.y, sc.start.x]
    with pytest.raises(ValueError, match="outside the map"):
        map_segment("test/data/maps/nav2_smoothers_world/smoothers_world.yaml",
                    (-100.0, 1.0, None), (13.0, 13.0), 2)


def test_cli_advantage_json_and_curve_plot(capsys, tmp_path):
    assert main(["advantage", "--json", "--repeats", "1"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["rows"][0]["search_space"] == 512 and "crossover_astar" in out
    plot = tmp_path / "adv.png"
    assert main(["advantage", "--curve", "--sizes", "4x8", "--depths", "2-3", "--repeats", "1",
                 "--plot", str(plot)]) == 0
    text = capsys.readouterr().out
    assert "crossover against astar" in text and "break-even" in text or not ft.available()
    assert plot.is_file() and plot.stat().st_size > 10_000


@pytest.mark.slow
def test_curve_counts_are_the_same_on_one_and_two_workers_and_resume_from_a_checkpoint(tmp_path):
    """Issue 18: the points' counts and estimates are tasks (identical for any worker
    count, checkpointed); only the measured classical times are taken afterwards."""
    from qlattice_planner.studies.advantage import COUNTS_CODEC, advantage_curve
    from qlattice_planner.tasks import Checkpoint, EngineOptions, TaskEngine
    specs = [ProblemSpec(4, 8, d, 0.1, seed=3) for d in (2, 3)]
    one = advantage_curve(specs, repeats=1, engine=TaskEngine(EngineOptions(workers=1)))
    path = tmp_path / "adv.jsonl"
    with TaskEngine(EngineOptions(workers=2, progress=False),
                    Checkpoint(path, "advantage", {"n": 2})) as engine:
        two = advantage_curve(specs, repeats=1, engine=engine)
    for a, b in zip(one.rows, two.rows):
        da, db = dataclasses.asdict(a), dataclasses.asdict(b)
        assert {k: da[k] for k in set(da) - MEASURED} == {k: db[k] for k in set(db) - MEASURED}
    done = Checkpoint(path, "advantage", {"n": 2}).done
    assert len(done) == 2
    assert sorted(COUNTS_CODEC.decode(v).search_space for v in done.values()) == [64, 512]
