"""Issue 16: the advantage study, its points independent and its arithmetic checked."""

import dataclasses
import json
import math

import pytest

from qlattice_planner.classical import astar, enumerate_sequences
from qlattice_planner.cli import main
from qlattice_planner.planning.bbht import bbht_expected_calls, known_m_expected_calls
from qlattice_planner.quantum import fault_tolerant as ft
from qlattice_planner.results import as_json
from qlattice_planner.studies.advantage import (
    AdvantageRow,
    PointCounts,
    ProblemSpec,
    Spread,
    Verdict,
    classical_times,
    combine,
    crossover,
    evaluate,
    map_segment,
)

MEASURED = {"astar_s_per_expansion", "check_s_per_guess", "astar_s", "random_s", "quantum_s",
            "break_even_s", "astar_spread_s", "random_spread_s", "verdict_astar",
            "verdict_random", "timing_rounds", "timing"}


def test_reference_point(paper):
    r = evaluate(paper, repeats=2)
    enum = enumerate_sequences(paper)
    search = astar(paper)
    # b_max: primitives leaving a configuration (6 per class in paper_velocity.yaml),
    # not the 2^3 codes per step of the register
    assert (r.search_space, r.num_solutions, r.b_max) == (512, enum.num_solutions, 6)
    assert r.codes_per_step == 8 and r.b_max == max(len(p) for p in paper.primitives.by_class)
    assert r.b_avg == search.successors / search.branching_expansions
    assert r.paper_condition == (r.b_avg > math.sqrt(6))
    assert r.bbht_calls == pytest.approx(bbht_expected_calls(16, 512))
    assert r.known_m_calls == pytest.approx(known_m_expected_calls(16, 512))
    assert r.random_guesses == 32.0 and r.astar_expansions == search.expansions
    assert r.circuit_qubits == 13 and r.astar_found
    assert r.astar_s == pytest.approx(r.astar_expansions * r.astar_s_per_expansion)
    if ft.available():
        assert r.quantum_s == pytest.approx(r.bbht_calls * r.iteration_runtime_s)
        assert r.break_even_s == pytest.approx(r.quantum_s / r.astar_expansions)
        assert r.astar_speedup == pytest.approx(r.quantum_s / r.astar_s)
    json.dumps(as_json(r))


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
        label=f"n{n:g}", width=4, height=8, depth=3, search_space=n, num_solutions=1, b_max=6,
        codes_per_step=8, b_avg=4.0, circuit_qubits=10, iteration_cx=100, bbht_calls=1.0, known_m_calls=1.0,
        astar_expansions=10, astar_found=True, random_guesses=float(n), oracle_states=10,
        iteration_runtime_s=0.1, physical_qubits=1000, t_count_per_iteration=10,
        assumptions={}, paper_condition=True, astar_s_per_expansion=1e-6,
        check_s_per_guess=1e-6, quantum_s=quantum, astar_s=classical, random_s=classical,
        break_even_s=quantum / 10, astar_spread_s=Spread(classical, classical, classical),
        random_spread_s=Spread(classical, classical, classical), verdict_astar=Verdict.of(
            quantum, Spread(classical, classical, classical)),
        verdict_random=Verdict.of(quantum, Spread(classical, classical, classical)),
        timing_rounds=1, timing="")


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


@pytest.mark.slow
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


def test_spread_and_verdict_against_independent_arithmetic():
    s = Spread.of([5.0, 1.0, 4.0, 2.0, 3.0])   # sorted 1..5: quartiles 2, 3, 4
    assert (s.q1, s.median, s.q3) == (2.0, 3.0, 4.0)
    assert s.times(10.0) == Spread(30.0, 20.0, 40.0)
    assert Verdict.of(1.9, s) is Verdict.QUANTUM and Verdict.of(4.1, s) is Verdict.CLASSICAL
    assert Verdict.of(2.0, s) is Verdict.of(4.0, s) is Verdict.NO_CLEAR_WINNER
    assert Verdict.of(None, s) is Verdict.of(1.0, None) is Verdict.NOT_ESTIMATED


def _counts() -> PointCounts:
    """A point whose quantum time is 1 ms (1 BBHT call x 1 ms) against 1000 guesses."""
    row = dataclasses.replace(_row(512, 1e-3, 1e-3), bbht_calls=1.0, iteration_runtime_s=1e-3,
                              random_guesses=1000.0)
    return PointCounts(**{f.name: getattr(row, f.name) for f in dataclasses.fields(PointCounts)})


def _fake_clock(monkeypatch, check_batch_s: list[float]) -> None:
    """Timed calls alternate A* search (always 1 s), then a batch of checks (given)."""
    from qlattice_planner.studies import advantage
    calls = iter(x for c in check_batch_s for x in (1.0, c))
    monkeypatch.setattr(advantage, "_seconds", lambda fn: next(calls))


def test_timing_stops_when_the_verdict_has_held_for_three_rounds(monkeypatch, paper):
    from qlattice_planner.studies.advantage import CHECK_GUESSES, STABLE_ROUNDS
    _fake_clock(monkeypatch, [4e-3] * 50)
    times = classical_times(paper, _counts(), repeats=1)
    assert times.rounds == STABLE_ROUNDS
    # one slow round first: random's interquartile range holds 1 ms for two rounds (no
    # clear winner), then lies below it; timing goes on until that held three rounds
    _fake_clock(monkeypatch, [4e-3] + [1e-3] * 49)
    times = classical_times(paper, _counts(), repeats=1)
    row = combine(_counts(), times)
    assert times.rounds == 6 and row.verdict_random is Verdict.CLASSICAL
    assert row.random_spread_s == Spread.of([t / CHECK_GUESSES * 1000 for t in
                                             [4e-3] + [1e-3] * 5])
    assert row.timing_rounds == 6 and "6 rounds" in row.timing


def test_timing_gives_up_at_the_limit_without_a_clear_winner(monkeypatch, paper):
    # batches alternating 1 ms / 4 ms (random 0.5 / 2 ms around Grover's 1 ms): inside
    _fake_clock(monkeypatch, [1e-3, 4e-3] * 25)
    row = combine(_counts(), classical_times(paper, _counts(), repeats=5, max_repeats=8))
    assert row.verdict_random is Verdict.NO_CLEAR_WINNER and 5 <= row.timing_rounds <= 8
