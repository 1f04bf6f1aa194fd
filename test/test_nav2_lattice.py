"""Nav2 Smac State Lattice primitive files as heading-class primitive sets."""

import json
import math

import pytest
from helpers_lattice import expected_cells

from qlattice_planner.classical import astar, enumerate_sequences
from qlattice_planner.quantum.resources import verify_oracle
from qlattice_planner.scenario import ScenarioError, config_dir, load_primitive_file, load_scenario

RES = 0.05
CONFIG = config_dir()


def _straight(start: int, dx: int, dy: int, samples: int = 4) -> dict:
    """A straight primitive in Nav2's form: poses in metres, start pose left out."""
    yaw = math.atan2(dy, dx)
    poses = [[dx * RES * k / samples, dy * RES * k / samples, yaw] for k in range(1, samples + 1)]
    return {"trajectory_id": 0, "start_angle_index": start, "end_angle_index": start,
            "left_turn": False, "trajectory_radius": 0.0,
            "trajectory_length": math.hypot(dx, dy) * RES, "arc_length": 0.0,
            "straight_length": math.hypot(dx, dy) * RES, "poses": poses}


def _turn(start: int, end: int, dx: int, dy: int) -> dict:
    prim = _straight(start, dx, dy)
    prim["end_angle_index"] = end
    prim["left_turn"] = True
    prim["trajectory_length"] = 1.2 * math.hypot(dx, dy) * RES
    return prim


def _lattice_file(tmp_path, primitives, headings=4):
    data = {"version": 1.0, "date_generated": "2026-12-12",
            "lattice_metadata": {"motion_model": "ackermann", "turning_radius": 0.1,
                                 "grid_resolution": RES, "stopping_threshold": 5,
                                 "num_of_headings": headings,
                                 "heading_angles": [i * 2 * math.pi / headings
                                                    for i in range(headings)],
                                 "number_of_trajectories": len(primitives)},
            "primitives": primitives}
    path = tmp_path / "lattice.json"
    path.write_text(json.dumps(data))
    return path


def _four_heading_set():
    # headings 0: +x, 1: +y, 2: -x, 3: -y; straight 2 cells, and a left turn
    moves = {0: (2, 0), 1: (0, 2), 2: (-2, 0), 3: (0, -2)}
    prims = []
    for h, (dx, dy) in moves.items():
        prims.append(_straight(h, dx, dy))
        tx, ty = moves[(h + 1) % 4]
        prims.append(_turn(h, (h + 1) % 4, (dx + tx) // 2, (dy + ty) // 2))
    return prims


def test_headings_become_classes_with_cells_and_costs(tmp_path):
    prims = load_primitive_file(_lattice_file(tmp_path, _four_heading_set()))
    assert prims.classes == ("h0", "h1", "h2", "h3")
    assert prims.bits_per_step == 2  # codes 0..2
    straight, turn = prims.by_class[0]
    assert (straight.dx, straight.dy, straight.end_class) == (2, 0, 0)
    assert list(straight.cells) == expected_cells(2, 0)
    assert math.isclose(straight.cost, 2.0)
    assert (turn.dx, turn.dy, turn.end_class) == (1, 1, 1)
    assert math.isclose(turn.cost, 1.2 * math.sqrt(2))


def test_scenario_with_a_nav2_lattice_file_plans_and_verifies(tmp_path):
    path = _lattice_file(tmp_path, _four_heading_set())
    scen = tmp_path / "s.yaml"
    scen.write_text(f"lattice: {{width: 5, height: 5, classes: [h0, h1, h2, h3]}}\n"
                    f"primitives: {path.name}\nstart: [0, 0, h0]\ngoals: [[1, 3]]\ndepth: 3\n"
                    f"obstacles: [[2, 0]]\n")
    s = load_scenario(scen)
    enum = enumerate_sequences(s)
    best = astar(s)
    assert best.found and enum.num_solutions > 0
    assert math.isclose(best.cost, enum.cost[enum.marked].min())
    report = verify_oracle(s)
    assert report.ok, report


@pytest.mark.parametrize("mutate,key", [
    (lambda d: d.pop("lattice_metadata"), "lattice_metadata"),
    (lambda d: d["lattice_metadata"].update(grid_resolution=0), "grid_resolution"),
    (lambda d: d["lattice_metadata"].update(num_of_headings=0), "num_of_headings"),
    (lambda d: d["primitives"][0].update(start_angle_index=9), "start_angle_index"),
    (lambda d: d["primitives"][0]["poses"][-1].__setitem__(0, 0.033), "not on a lattice cell"),
    (lambda d: d["primitives"][1].update(poses=[]), "poses"),
])
def test_malformed_nav2_files_name_the_key(tmp_path, mutate, key):
    path = _lattice_file(tmp_path, _four_heading_set())
    data = json.loads(path.read_text())
    mutate(data)
    path.write_text(json.dumps(data))
    with pytest.raises(ScenarioError) as err:
        load_primitive_file(path)
    assert key in str(err.value) and "\n" not in str(err.value)
    assert str(path) in str(err.value)


def test_start_heading_class_follows_the_start_yaw(tmp_path):
    prims = load_primitive_file(_lattice_file(tmp_path, _four_heading_set()))
    assert prims.class_headings_rad == pytest.approx((0.0, math.pi / 2, math.pi, 3 * math.pi / 2))
    assert prims.nearest_heading_class(0.1) == 0
    assert prims.nearest_heading_class(math.pi / 2 - 0.3) == 1
    assert prims.nearest_heading_class(-math.pi / 2) == 3      # wraps around
    assert prims.nearest_heading_class(3.0) == 2
    velocity = load_primitive_file(CONFIG / "primitives" / "paper_velocity.yaml")
    assert velocity.nearest_heading_class(1.0) is None


@pytest.mark.ros
def test_start_class_from_the_yaw_unless_the_node_parameter_names_one(tmp_path):
    """A heading lattice starts in the class nearest the start yaw; the node's start_class
    parameter, when set, wins and travels to the planning process."""
    pytest.importorskip("rclpy")
    import numpy as np

    from qlattice_planner.mapplan import Pose2D
    from qlattice_planner.mapplan.goals import start_class
    from qlattice_planner.params import default
    from qlattice_planner.ros.parameters import PARAMETERS, Settings
    path = _lattice_file(tmp_path, _four_heading_set())
    values = {k: default(k) for k in PARAMETERS}
    values.update(primitives_file=str(path))
    job = Settings.from_values(values).job_settings()
    h = np.zeros((3, 3))
    assert job.start_class is None
    assert start_class(job.primitives, Pose2D(0.5, 0.5, math.pi), h, (1, 1), None)[0] == 2
    assert start_class(job.primitives, Pose2D(0.5, 0.5, 0.2), h, (1, 1), None)[0] == 0
    values.update(start_class="h1")
    job = Settings.from_values(values).job_settings()
    assert job.start_class == 1
    assert start_class(job.primitives, Pose2D(0.5, 0.5, math.pi), h, (1, 1), job.start_class)[0] == 1
