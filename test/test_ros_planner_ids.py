"""The node's two planner ids, Nav2 style, from a separate-process client (issue 15).

``GridBased`` plans with the Grover segments, ``LatticeAStar`` with the classical lattice
A* on the same lattice, primitives, costs and goal region; a goal picks one by its
``planner_id`` (both actions) or by its topic (``goal_pose/<planner_id>``). Checked
against independent facts: the A* (guided by the 16-connected grid cost-to-go) is within
the grid's metric error of the lattice optimum (test_lattice_astar checks that against the
exact lattice Dijkstra), so its path cost is at most the Grover plan's times that error;
every path pose lies in a free cell of the map the test sent; the classical plan's status
claims no backend, qubits or oracle call.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]
pytest.importorskip("rclpy")
pytest.importorskip("nav2_msgs.action")

from action_msgs.msg import GoalStatus  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402
from nav2_msgs.action import ComputePathThroughPoses, ComputePathToPose  # noqa: E402
from test_ros_node import GOAL, RES, START, H, W, node_process, path_cells, xy  # noqa: E402

from qlattice_planner.mapplan.costtogo import METRIC_ERROR  # noqa: E402
from qlattice_planner.maps.lattice_builder import LatticeGrid  # noqa: E402

FREE = LatticeGrid(np.zeros((H, W), dtype=bool), RES)


@pytest.fixture(scope="module")
def node(tmp_path_factory):
    with node_process(tmp_path_factory) as h:
        assert h.client.wait_for_node(30.0), "node topics not matched"
        assert h.client.wait_for_action(30.0), "action server not matched"
        assert h.client.wait_for_action(30.0, through_poses=True)
        h.restore()
        yield h


def _docs(c) -> list[dict]:
    return [json.loads(m.msg.data) for m in c.statuses]


def _status_of(c, newer_than: int, planner_id: str | None = None) -> dict:
    """The status of the request after ``newer_than`` (a request id) that names
    ``planner_id`` (statuses of earlier requests may still be on their way)."""
    def found() -> list[dict]:
        return [d for d in _docs(c) if d["request_id"] > newer_than
                and (planner_id is None or d.get("planner_id") == planner_id)]
    assert c.spin_until(lambda: bool(found()), 30.0), "no status"
    return max(found(), key=lambda d: d["request_id"])


def _last_id(c) -> int:
    c.spin_for(0.2)
    return max((d["request_id"] for d in _docs(c)), default=0)


def _what_ran(status: dict) -> str:
    """The fields that say what a plan ran, for an assertion's message."""
    keys = ("request_id", "planner", "planner_id", "backend", "backend_requested", "segments",
            "grover_searches", "oracle_calls", "circuit_qubits", "fallbacks", "warnings",
            "replans", "num_poses", "path_start", "path_end", "time")
    return json.dumps({k: status.get(k) for k in keys})


def _plan(c, planner_id: str, named: str | None = None):
    n = _last_id(c)
    status, result = c.action_result(c.send_action_goal(*xy(GOAL), planner_id=planner_id))
    assert status == GoalStatus.STATUS_SUCCEEDED, (planner_id, result.error_msg)
    return result, _status_of(c, n, named or planner_id)


def test_both_planner_ids_plan_the_same_request_and_say_what_ran(node):
    """A/B on one map: both reach the goal cell on free cells; the lattice A*'s cost is at
    most the Grover plan's times the grid's metric error (on this map the Grover plan is
    1.4 % cheaper: 2 + sqrt 10 against 3 + sqrt 5 cells); the A*'s status is classical,
    the Grover one's names its circuit and oracle calls."""
    c = node.client
    grover, g = _plan(c, "GridBased")
    astar, a = _plan(c, "LatticeAStar")
    for result in (grover, astar):
        cells = path_cells(result.path, FREE)
        assert cells[0] == START and cells[-1] == GOAL
        assert all(cell is not None for cell in cells)
    assert g["planner"] == "grover-segments" and g["planner_id"] == "GridBased"
    # a Grover search ran; BBHT's first draw may be at t = 0 (a uniform guess, no oracle
    # call) and succeed, so oracle_calls may be 0 with the default random seed
    assert g["grover_searches"] > 0 and g["oracle_calls"] >= 0, _what_ran(g)
    assert g["circuit_qubits"] > 0 and g["backend"] != "classical", _what_ran(g)
    assert a["planner"] == "lattice-astar" and a["planner_id"] == "LatticeAStar"
    assert a["backend"] == "classical" and a["backend_requested"] is None
    assert a["policy"] is None and a["circuit_qubits"] is None and "qubits" not in a
    assert a["oracle_calls"] == 0 and a["shots"] == 0 and a["grover_searches"] == 0
    assert a["segments"] == 0 and a["expansions"] > 0
    assert a["cost"] <= g["cost"] * METRIC_ERROR[16] + 1e-9, (a["cost"], g["cost"])
    empty, e = _plan(c, "", "GridBased")
    assert e["planner"] == "grover-segments", "an empty planner_id is the first planner's"


def test_a_planner_id_the_node_lacks_is_one_line_with_nav2s_code(node):
    c = node.client
    n = _last_id(c)
    status, result = c.action_result(c.send_action_goal(*xy(GOAL), planner_id="SmacLattice"))
    assert status == GoalStatus.STATUS_ABORTED
    assert result.error_code == ComputePathToPose.Result.INVALID_PLANNER == 201
    msg = result.error_msg
    assert "\n" not in msg and "SmacLattice" in msg and "GridBased" in msg and "LatticeAStar" in msg
    assert _status_of(c, n)["error_code"] == "INVALID_PLANNER"
    status, result = c.action_result(c.send_through_poses([(*xy(GOAL), 0.0)],
                                                          planner_id="SmacLattice"))
    assert result.error_code == ComputePathThroughPoses.Result.INVALID_PLANNER == 301
    assert "\n" not in result.error_msg
    assert _plan(c, "LatticeAStar")[1]["error_code"] == "NONE", "the node still plans"


def test_through_poses_with_the_lattice_astar_visits_the_goals_in_order(node):
    c = node.client
    vias = [(1, 3), (0, 6)]
    n = _last_id(c)
    status, result = c.action_result(c.send_through_poses([(*xy(v), 0.0) for v in vias],
                                                          planner_id="LatticeAStar"))
    assert status == GoalStatus.STATUS_SUCCEEDED, result.error_msg
    cells = path_cells(result.path, FREE)
    assert cells[0] == START and cells[-1] == vias[-1]
    assert vias[0] in cells and cells.index(vias[0]) < len(cells) - 1
    doc = _status_of(c, n, "LatticeAStar")
    assert doc["planner"] == "lattice-astar" and doc["legs"] == 2 and doc["oracle_calls"] == 0


def test_the_goal_topic_of_a_planner_id_plans_with_it(node):
    """goal_pose plans with the first planner, goal_pose/LatticeAStar with the lattice A*."""
    c = node.client
    pub = c.node.create_publisher(PoseStamped, "goal_pose/LatticeAStar", 10)
    try:
        assert c.spin_until(lambda: pub.get_subscription_count() >= 1, 10.0)
        n = _last_id(c)
        msg = PoseStamped()
        msg.header.frame_id = "map"
        msg.pose.position.x, msg.pose.position.y = xy(GOAL)
        msg.pose.orientation.w = 1.0
        pub.publish(msg)
        doc = _status_of(c, n)
        assert doc["interface"] == "topic" and doc["planner"] == "lattice-astar", doc
        assert doc["error_code"] == "NONE" and doc["oracle_calls"] == 0
        status, _ = c.request(*xy(GOAL))
        assert status["planner"] == "grover-segments" and status["error_code"] == "NONE"
    finally:
        c.node.destroy_publisher(pub)


def test_nav2_mode_with_both_plugins(tmp_path_factory, tmp_path):
    """planner_plugins ["GridBased", "LatticeAStar"] with their plugins: each id plans with
    its kind; with two planners an empty planner_id is INVALID_PLANNER (Nav2's rule)."""
    params = tmp_path / "two_planners.yaml"
    params.write_text("""/**/planner_server:
  ros__parameters:
    autostart: true
    planner_plugins: ["GridBased", "LatticeAStar"]
    lattice_resolution: 0.0
    GridBased:
      plugin: "qlattice_planner::GroverLatticePlanner"
      lattice_filepath: primitives/paper_velocity.yaml
      depth: 3
      tolerance: 0.0
      backend: ideal
    LatticeAStar:
      plugin: "qlattice_planner::LatticeAStarPlanner"
      lattice_filepath: primitives/paper_velocity.yaml
      tolerance: 0.0
""")
    from qlattice_planner.scenario import config_dir
    with node_process(tmp_path_factory, "-r", "__node:=planner_server",
                      params=[str(config_dir() / "nav2_params.yaml"), str(params)],
                      node_name="planner_server") as h:
        c = h.client
        assert c.wait_for_action(30.0)
        assert c.spin_until(lambda: c.map_pub.get_subscription_count() >= 1, 30.0)
        h.restore()
        _, g = _plan(c, "GridBased")
        _, a = _plan(c, "LatticeAStar")
        assert g["planner"] == "grover-segments" and g["grover_searches"] > 0, _what_ran(g)
        assert a["planner"] == "lattice-astar" and a["backend"] == "classical"
        status, result = c.action_result(c.send_action_goal(*xy(GOAL), planner_id=""))
        assert status == GoalStatus.STATUS_ABORTED
        assert result.error_code == ComputePathToPose.Result.INVALID_PLANNER
        assert "GridBased" in result.error_msg and "LatticeAStar" in result.error_msg
