"""The storm driver's reports (qlattice_planner.ros.storm) against counts made independently:
a sender's report survives its trip between processes, and a storm's totals are the sums of
its senders' (the node-level storm runs in test_ros_server.py)."""

from hypothesis import given
from hypothesis import strategies as st

from qlattice_planner.ros.storm import ACTIONS, SenderReport, StormReport


@st.composite
def sender_reports(draw) -> SenderReport:
    """A report of goals drawn one by one: each rejected, accepted with a result (of a
    drawn status), accepted without, or without any answer."""
    outcomes = draw(st.lists(st.sampled_from(["rejected", "result", "accepted", "none"]),
                             max_size=60))
    statuses = [draw(st.sampled_from([4, 5, 6])) for o in outcomes if o == "result"]
    counts = {s: statuses.count(s) for s in set(statuses)}
    return SenderReport(draw(st.sampled_from(ACTIONS)), 50.0, len(outcomes),
                        sum(o in ("result", "accepted") for o in outcomes),
                        outcomes.count("rejected"), outcomes.count("result"),
                        draw(st.floats(0.0, 100.0)), draw(st.integers(0, 10)), counts)


@given(sender_reports())
def test_a_sender_report_survives_its_json_line(report):
    assert SenderReport.decode(report.encode()) == report


@given(st.lists(st.sampled_from(["rejected", "result", "accepted", "none"]), max_size=80))
def test_unanswered_counts_goals_without_their_final_answer(outcomes):
    report = SenderReport(ACTIONS[0], 50.0, len(outcomes),
                          sum(o in ("result", "accepted") for o in outcomes),
                          outcomes.count("rejected"), outcomes.count("result"), 2.0)
    assert report.unanswered == sum(o in ("accepted", "none") for o in outcomes)
    storm = StormReport(1, 2, (), (report,), 3.0)
    assert storm.all_answered == all(o in ("rejected", "result") for o in outcomes)


@given(sender_reports(), sender_reports())
def test_a_storm_adds_its_senders(a, b):
    storm = StormReport(3, 9, (), (a, b), 10.0)
    assert storm.goals_sent == a.goals_sent + b.goals_sent
    assert storm.answered == a.rejected + a.results + b.rejected + b.results
    assert storm.unanswered == a.unanswered + b.unanswered
    for status in (4, 5, 6):
        assert storm.result_status.get(status, 0) == (a.result_status.get(status, 0)
                                                      + b.result_status.get(status, 0))


def test_the_achieved_rate_is_goals_per_second_of_sending():
    assert SenderReport(ACTIONS[1], 50.0, 250, 0, 250, 0, 5.0).rate_hz == 50.0
    assert SenderReport(ACTIONS[1], 50.0, 0, 0, 0, 0, 0.0).rate_hz == 0.0
