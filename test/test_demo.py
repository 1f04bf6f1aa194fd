"""The main job (``python -m qlattice_planner.demo``): it waits for the node to be active and
ready before its goal counts, asks again while no planning process was ready, within a bound,
and ends with a path; the retry rule on scripted answers, the whole job across processes."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

pytestmark = pytest.mark.ros
pytest.importorskip("rclpy")

from rcl_interfaces.msg import Log  # noqa: E402

from qlattice_planner.ros.demo_client import (  # noqa: E402
    NOT_READY_MARK,
    POLL_S,
    NodeReports,
    build_parser,
    plan_when_ready,
)

ROOT = Path(__file__).resolve().parents[1]
NOT_READY = {"error_code": "TIMEOUT", "error_msg": f"planning_timeout 5 s reached after 5.01 s: "
             f"...; {NOT_READY_MARK} (2 starting)"}
FOUND = {"error_code": "NONE", "error_msg": ""}


class Script:
    """Answers in order, on a clock that each answer moves on by ``cost_s``."""

    def __init__(self, answers, cost_s=5.0):
        self.answers, self.cost_s, self.now, self.asked, self.said = list(answers), cost_s, 0.0, [], []

    def request(self, timeout_s):
        self.asked.append(timeout_s)
        self.now += self.cost_s
        answer = self.answers.pop(0) if len(self.answers) > 1 else self.answers[0]
        return answer, ("path" if answer is FOUND else None)

    def pause(self, seconds):
        self.now += seconds

    def plan(self, ready_by, answer_timeout_s=15.0):
        return plan_when_ready(self.request, ready_by, answer_timeout_s, self.said.append,
                               self.pause, lambda: self.now)


def test_a_goal_that_found_no_ready_process_is_asked_again_until_planned():
    script = Script([NOT_READY, NOT_READY, FOUND])
    assert script.plan(ready_by=120.0) == (FOUND, "path")
    assert script.asked == [15.0, 15.0, 15.0] and len(script.said) == 2
    assert "still starting; asking again" in script.said[0] and NOT_READY_MARK in script.said[0]


@pytest.mark.parametrize("answer", [
    {"error_code": "NO_VALID_PATH", "error_msg": "no path"},
    {"error_code": "TIMEOUT", "error_msg": "planning_timeout 5 s reached after 5.01 s: 4.9 s planning"},
    {"error_code": "INVALID_MAP", "error_msg": NOT_READY_MARK},  # the mark only counts for TIMEOUT
])
def test_any_other_answer_is_the_answer_at_once(answer):
    script = Script([answer, FOUND])
    assert script.plan(ready_by=120.0) == (answer, None)
    assert len(script.asked) == 1 and script.said == []


def test_asking_again_ends_at_the_readiness_bound():
    script = Script([NOT_READY])
    status, path = script.plan(ready_by=32.0)
    assert status is NOT_READY and path is None
    # every ask costs 5 s plus the pause; none starts once the bound is (about to be) passed
    assert len(script.asked) == 6 and script.now <= 32.0 + 5.0 + POLL_S


def test_reports_of_this_node_only():
    subscribed = []
    node = SimpleNamespace(create_subscription=lambda *a, **k: subscribed.append(a[1]))
    reports = NodeReports(SimpleNamespace(node_name="qlattice_planner", node=node))
    assert subscribed == ["/rosout"]
    reports.on_log(Log(name="other_node", msg="ready: planning processes [1] warm"))
    reports.on_log(Log(name="ns.qlattice_planner", msg="configured: planners GridBased"))
    assert reports.configured and not reports.ready
    reports.on_log(Log(name="ns.qlattice_planner", msg="planning process 12 ready (3 s)"))
    assert not reports.ready
    reports.on_log(Log(name="ns.qlattice_planner", msg="ready: planning processes [12] warm"))
    assert reports.ready


@pytest.mark.parametrize("argv, needle", [(["--timeout", "0"], "> 0"),
                                          (["--ready-timeout", "nan"], "> 0"),
                                          (["--timeout", "soon"], "expected seconds")])
def test_bad_time_limits_are_refused_in_one_line(argv, needle, capsys):
    with pytest.raises(SystemExit):
        build_parser().parse_args(argv)
    assert needle in capsys.readouterr().err


@pytest.mark.slow
def test_the_main_job_plans_the_reference_scenario_through_the_node(tmp_path):
    """``python -m qlattice_planner.demo`` as a user runs it: the node in its own process, the
    client in another; exit 0 with a Path and the picture, within the time it allows itself."""
    out = tmp_path / "demo.png"
    env = dict(os.environ)
    env.pop("ROS_DOMAIN_ID", None)  # the demo picks its own
    proc = subprocess.run([sys.executable, "-m", "qlattice_planner.demo", "--out", str(out),
                           "--timeout", "30"], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=400)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "error_code       NONE" in proc.stdout and "path in 'map':" in proc.stdout
    assert "plan limit 30 s" in proc.stdout
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
