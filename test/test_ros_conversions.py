"""Message conversions of the ROS node (no DDS): grids, poses, Path, markers, windows, parameters."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

pytestmark = pytest.mark.ros
pytest.importorskip("rclpy")
pytest.importorskip("nav_msgs.msg")

from geometry_msgs.msg import Pose, Quaternion  # noqa: E402
from nav_msgs.msg import OccupancyGrid  # noqa: E402

from qlattice_planner.maps.lattice_builder import LatticeGrid, map_to_occupied  # noqa: E402
from qlattice_planner.maps.model import MapData  # noqa: E402
from qlattice_planner.results import ErrorCode  # noqa: E402
from qlattice_planner.ros.conversions import (  # noqa: E402
    RequestError,
    lattice_markers,
    map_to_occupancy_grid,
    normalize_quaternion,
    occupancy_grid_to_map,
    occupied_to_map,
    pose_to_planar,
    poses_to_path,
    quaternion_from_yaw,
    time_to_ns,
    yaw_from_quaternion,
)
from qlattice_planner.scenario import config_dir  # noqa: E402

# ------------------------------------------------------------------ helpers


def grid_msg(width, height, resolution=0.5, origin=(0.0, 0.0), data=None, frame="map"):
    msg = OccupancyGrid()
    msg.header.frame_id = frame
    msg.info.width, msg.info.height = width, height
    msg.info.resolution = resolution
    msg.info.origin.position.x, msg.info.origin.position.y = origin
    msg.info.origin.orientation.w = 1.0
    msg.data = [0] * (width * height) if data is None else list(data)
    return msg


def pose(x, y, q=(0.0, 0.0, 0.0, 1.0)):
    p = Pose()
    p.position.x, p.position.y = x, y
    p.orientation = Quaternion(x=q[0], y=q[1], z=q[2], w=q[3])
    return p


def ns(stamp):
    return time_to_ns(stamp)


# ------------------------------------------------------------------ grid <-> lattice


def test_occupancy_grid_row_major_non_square_with_origin_offset():
    w, h = 5, 3
    data = [0] * (w * h)
    data[1 * w + 4] = 100     # map cell (mx=4, my=1)
    data[2 * w + 0] = -1      # unknown (0, 2)
    msg = grid_msg(w, h, 0.25, origin=(-1.5, 2.0), data=data, frame="map")
    m = occupancy_grid_to_map(msg)
    assert (m.width, m.height) == (5, 3)
    assert m.occupancy[1, 4] == 100 and m.occupancy[2, 0] == -1 and m.occupancy.sum() == 99
    assert m.origin_xy_m == (-1.5, 2.0) and m.resolution_m == 0.25 and m.frame_id == "map"
    back = map_to_occupancy_grid(m)
    assert list(back.data) == data
    assert (back.info.width, back.info.height, back.info.resolution) == (5, 3, 0.25)
    assert (back.info.origin.position.x, back.info.origin.position.y) == (-1.5, 2.0)

    grid = map_to_occupied(m, m.resolution_m)
    assert grid.occupied.shape == (3, 5)
    assert grid.occupied[1, 4] and grid.occupied[2, 0] and grid.occupied.sum() == 2
    # cell centres carry the origin offset; world_to_cell inverts them
    assert grid.cell_center(4, 1) == pytest.approx((-1.5 + 4.5 * 0.25, 2.0 + 1.5 * 0.25))
    for ix in range(5):
        for iy in range(3):
            assert grid.world_to_cell(*grid.cell_center(ix, iy)) == (ix, iy)
    assert grid.world_to_cell(-1.51, 2.1) is None
    assert grid.world_to_cell(-1.5 + 5 * 0.25 + 1e-9, 2.1) is None


def test_coarser_lattice_on_non_square_map():
    occ = np.zeros((6, 10), dtype=bool)
    occ[5, 9] = True
    m = occupied_to_map(occ, 0.1, origin_xy_m=(1.0, -2.0))
    grid = map_to_occupied(m, 0.2)
    assert grid.occupied.shape == (3, 5)
    assert grid.occupied[2, 4] and grid.occupied.sum() == 1
    assert grid.cell_center(0, 0) == pytest.approx((1.1, -1.9))


@pytest.mark.parametrize("mutate, needle", [
    (lambda m: setattr(m, "data", [0] * 7), "7 cells"),
    (lambda m: setattr(m.info, "resolution", 0.0), "resolution"),
    (lambda m: setattr(m.info, "resolution", -1.0), "resolution"),
    (lambda m: setattr(m.info, "resolution", float("nan")), "resolution"),
    (lambda m: setattr(m.info, "resolution", float("inf")), "resolution"),
    (lambda m: setattr(m.info, "width", 0) or setattr(m, "data", []), "empty"),
    (lambda m: setattr(m.info.origin.position, "x", float("nan")), "origin"),
    (lambda m: setattr(m.info.origin.position, "y", -1e308), "beyond the planner's range"),
    (lambda m: setattr(m.info.origin.position, "x", 1e6 - 1.0), "beyond the planner's range"),
    (lambda m: setattr(m.info.origin, "orientation", quaternion_from_yaw(0.5)), "rotated"),
])
def test_invalid_maps_are_rejected(mutate, needle):
    msg = grid_msg(4, 2)
    mutate(msg)
    with pytest.raises(RequestError) as err:
        occupancy_grid_to_map(msg)
    assert err.value.code == "INVALID_MAP"
    assert needle in err.value.message


@pytest.mark.parametrize("value", [101, 127, -2, -128])
def test_values_that_are_no_occupancy_are_rejected_not_read_as_occupied(value):
    msg = grid_msg(4, 2)
    data = [0] * 8
    data[5] = value
    msg.data = data
    with pytest.raises(RequestError) as err:
        occupancy_grid_to_map(msg)
    assert err.value.code == "INVALID_MAP"
    assert "1 values outside -1..100" in err.value.message
    assert f"first {value} at cell (1, 1)" in err.value.message


def test_occupancy_values_minus_1_to_100_are_accepted():
    msg = grid_msg(4, 2)
    msg.data = [-1, 0, 1, 50, 64, 65, 99, 100]
    assert occupancy_grid_to_map(msg).occupancy.tolist() == [[-1, 0, 1, 50], [64, 65, 99, 100]]


def test_zero_quaternion_origin_is_identity():
    msg = grid_msg(4, 2)
    msg.info.origin.orientation = Quaternion(x=0.0, y=0.0, z=0.0, w=0.0)
    assert occupancy_grid_to_map(msg).width == 4


# ------------------------------------------------------------------ poses


def test_quaternion_normalise_or_reject():
    q, note = normalize_quaternion(0.0, 0.0, 0.0, 1.0)
    assert q == (0.0, 0.0, 0.0, 1.0) and note == ""
    qz = quaternion_from_yaw(0.7)
    q, note = normalize_quaternion(0.0, 0.0, 3 * qz.z, 3 * qz.w)
    assert math.sqrt(sum(c * c for c in q)) == pytest.approx(1.0)
    assert yaw_from_quaternion(q) == pytest.approx(0.7)
    assert "normalised" in note
    with pytest.raises(ValueError, match="zero"):
        normalize_quaternion(0.0, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="non-finite"):
        normalize_quaternion(0.0, 0.0, float("nan"), 1.0)
    with pytest.raises(ValueError, match="non-finite"):
        normalize_quaternion(float("inf"), 0.0, 0.0, 1.0)


@pytest.mark.parametrize("yaw", [0.0, 0.3, math.pi / 2, -2.0, math.pi - 1e-9])
def test_yaw_round_trip(yaw):
    q = quaternion_from_yaw(yaw)
    assert yaw_from_quaternion((q.x, q.y, q.z, q.w)) == pytest.approx(yaw)


def test_pose_validation_codes_and_messages():
    ok = pose_to_planar(pose(1.0, 2.0, (0, 0, 0, 2.0)), "map", "goal")
    assert (ok.x, ok.y, ok.yaw) == (1.0, 2.0, 0.0) and "normalised" in ok.notes[0]
    for what in ("start", "goal"):
        with pytest.raises(RequestError) as err:
            pose_to_planar(pose(float("nan"), 0.0), "map", what)
        assert err.value.code == f"{what.upper()}_OUTSIDE_MAP" and "not finite" in err.value.message
        with pytest.raises(RequestError) as err:
            pose_to_planar(pose(0.0, float("inf")), "map", what)
        assert err.value.code == f"{what.upper()}_OUTSIDE_MAP"
        with pytest.raises(RequestError) as err:
            pose_to_planar(pose(0.0, 0.0, (0, 0, 0, 0)), "map", what)
        assert "zero" in err.value.message and "rejected" in err.value.message
        assert err.value.code == "INVALID_POSE"   # its position may well be on the map
        with pytest.raises(RequestError) as err:
            pose_to_planar(pose(0.0, 0.0, (0, 0, float("nan"), 1)), "map", what)
        assert "non-finite" in err.value.message and err.value.code == "INVALID_POSE"


@pytest.mark.parametrize("x, y", [(1e308, -1e308), (1e6 + 1.0, 0.0), (0.0, -2e6), (-1e300, 5.0)])
@pytest.mark.parametrize("what", ["start", "goal"])
def test_out_of_range_positions_are_refused_as_invalid_pose(x, y, what):
    """Finite but absurd coordinates (1e308 overflowed the cell arithmetic into an internal
    error) are refused at the conversion, naming the bound; the bound itself is accepted."""
    with pytest.raises(RequestError) as err:
        pose_to_planar(pose(x, y), "map", what)
    assert err.value.code == "INVALID_POSE"
    assert err.value.message.startswith(f"{what} pose rejected") and "1e+06 m" in err.value.message
    edge = pose_to_planar(pose(-1e6, 1e6), "map", what)
    assert (edge.x, edge.y) == (-1e6, 1e6)


# ------------------------------------------------------------------ planned poses -> Path


def test_poses_to_path_stamps_frames_and_orientation():
    poses = [[0.25, 0.25, 0.0], [0.25, 1.25, math.pi / 2], [0.25, 1.25, math.pi],
             [1.25, 1.25, 0.3]]
    t0 = 1_000_000_000 * 100 + 5
    path = poses_to_path(poses, "map", t0, speed_mps=0.5)
    assert path.header.frame_id == "map" and ns(path.header.stamp) == t0
    assert [(p.pose.position.x, p.pose.position.y) for p in path.poses] == \
        [(x, y) for x, y, _ in poses]
    yaws = [yaw_from_quaternion((p.pose.orientation.x, p.pose.orientation.y, p.pose.orientation.z,
                                 p.pose.orientation.w)) for p in path.poses]
    assert yaws == pytest.approx([0.0, math.pi / 2, math.pi, 0.3])
    assert all(p.header.frame_id == "map" for p in path.poses)
    stamps = [(ns(p.header.stamp) - t0) * 1e-9 for p in path.poses]
    # 1 m at 0.5 m/s, a turn in place (no time), 1 m more
    assert stamps == pytest.approx([0.0, 2.0, 2.0, 4.0], abs=1e-9)


def test_lattice_markers():
    occ = np.zeros((8, 4), dtype=bool)
    occ[3, 2] = True
    grid = LatticeGrid(occ, 0.5)
    path = poses_to_path([[0.25, 0.25, 0.0], [0.25, 1.25, 1.57], [0.75, 2.75, 1.2]], "map", 0)
    arr = lattice_markers(grid, "map", 0, goals=[(1, 5)], path=path, start=(0, 0),
                          window=(0, 0, 4, 8))
    by_ns = {m.ns: m for m in arr.markers}
    assert arr.markers[0].action == arr.markers[0].DELETEALL
    assert len(by_ns["lattice_points"].points) == 32
    assert [(p.x, p.y) for p in by_ns["obstacles"].points] == [(1.25, 1.75)]
    assert [(p.x, p.y) for p in by_ns["goals"].points] == [(0.75, 2.75)]
    assert len(by_ns["trajectory"].points) == 1 + len(path.poses)
    assert len(by_ns["window"].points) == 5
    assert all(m.header.frame_id == "map" for m in arr.markers)


# ------------------------------------------------------------------ parameters


def _values(**changes):
    from qlattice_planner.params import default
    from qlattice_planner.ros.node import PARAMETERS
    v = {k: default(k) for k in PARAMETERS}
    v.update(changes)
    return v


def test_planner_yaml_holds_every_parameter_default():
    from qlattice_planner.ros import NODE_NAME
    from qlattice_planner.ros.node import PARAMETERS
    data = yaml.safe_load((config_dir() / "planner.yaml").read_text())
    params = data[f"/**/{NODE_NAME}"]["ros__parameters"]
    assert set(params) - {"global_costmap"} == set(PARAMETERS)  # the costmap's: test_costmap_ros
    types = {"depth": int, "shots": int, "seed": int, "max_qubits": int, "backend": str,
             "lattice_resolution": float, "robot_radius": float, "planning_timeout": float,
             "allow_unknown": bool, "schedule": list, "primitives_file": str, "device": str,
             "gate_level_max_qubits": int, "max_memory_mb": int, "counting_qubits": int}
    for name, kind in types.items():
        assert type(params[name]) is kind, name  # ROS parameter types follow the YAML


def test_default_settings_plan_real_maps_and_reference_yaml_gives_the_paper(paper):
    from qlattice_planner.ros.node import Settings
    s = Settings.from_values(_values())
    assert s.primitives.has_headings and s.depth == 4 and s.lattice_resolution == 0.1
    assert s.config.backend == "auto" and s.config.policy.value == "bbht"
    assert s.config.device == "auto" and s.config.seed is None and s.goal_tolerance == 0.25
    data = yaml.safe_load((config_dir() / "reference.yaml").read_text())
    ref = Settings.from_values(_values(**data["/**/qlattice_planner"]["ros__parameters"]))
    assert ref.depth == paper.depth == 3 and ref.primitives == paper.primitives
    assert ref.primitives_path == config_dir() / "primitives" / "paper_velocity.yaml"
    assert ref.lattice_resolution == 0.0 and ref.goal_tolerance == 0.0


@pytest.mark.parametrize("changes, needle", [
    (dict(backend="nope"), "backend 'nope'"),
    (dict(depth=0), "depth"),
    (dict(shots=0), "shots"),
    (dict(iteration_policy="schedule", schedule=[]), "schedule"),
    (dict(iteration_policy="sometimes"), "iteration_policy"),
    (dict(primitives_file="/nonexistent/prims.yaml"), "cannot read"),
    (dict(start_class="medium"), "start_class 'medium'"),
    (dict(map_frame=""), "map_frame"),
    (dict(device="TPU"), "device"),
    (dict(counting_qubits=40), "counting_qubits"),
    (dict(gate_level_max_seconds=-1.0), "gate_level_max_seconds"),
])
def test_invalid_settings_are_rejected_with_a_reason(changes, needle):
    from qlattice_planner.ros.node import Settings
    with pytest.raises(ValueError) as err:
        Settings.from_values(_values(**changes))
    assert needle in str(err.value)
    assert "\n" not in str(err.value)


def test_gpu_device_without_a_gpu_is_rejected_in_one_line():
    from qlattice_planner.backends.aer import available_devices
    from qlattice_planner.ros.node import Settings
    if "GPU" in available_devices():
        pytest.skip("this machine has a GPU")
    with pytest.raises(ValueError) as err:
        Settings.from_values(_values(device="GPU"))
    assert "GPU" in str(err.value) and "\n" not in str(err.value)


def test_malformed_primitive_file_gives_the_scenario_error_line(tmp_path):
    from qlattice_planner.ros.node import Settings
    bad = tmp_path / "bad.yaml"
    bad.write_text("classes: [a]\nprimitives:\n  a:\n    - {dx: 1}\n")
    with pytest.raises(ValueError) as err:
        Settings.from_values(_values(primitives_file=str(bad)))
    assert str(err.value).startswith(str(bad)) and "dy" in str(err.value)
    good = tmp_path / "good.yaml"
    good.write_text("classes: [a, b]\nprimitives:\n  a:\n    - {dx: 1, dy: 0, to: b}\n")
    s = Settings.from_values(_values(primitives_file=str(good), start_class="b"))
    assert s.start_class == 1 and s.primitives.classes == ("a", "b")


def test_error_codes_cover_nav2_names():
    for code in ("NONE", "START_OUTSIDE_MAP", "GOAL_OUTSIDE_MAP", "START_OCCUPIED",
                 "GOAL_OCCUPIED", "NO_VALID_PATH", "TIMEOUT", "INVALID_MAP", "FRAME_MISMATCH",
                 "QUBIT_BUDGET", "CANCELED"):
        assert ErrorCode(code).value == code


def test_occupancy_grid_to_map_returns_map_data():
    # MapData is what occupancy_grid_to_map returns
    assert isinstance(occupancy_grid_to_map(grid_msg(2, 2)), MapData)


def test_float32_wire_resolution_builds_the_same_lattice_as_the_file():
    """OccupancyGrid's resolution is float32: 0.05 arrives as 0.05000000074505806. The node
    must build the lattice the command line builds from the file, or a robot radius of one
    map cell inflates by nothing (found with lse_arena: 8 cells of an inflated wall free)."""
    from qlattice_planner.maps.lattice_builder import map_to_occupied
    from qlattice_planner.maps.map_server import load_map_yaml
    data = load_map_yaml(Path(__file__).parent / "data" / "maps" / "lse_arena" / "lse_arena.yaml")
    msg = map_to_occupancy_grid(data)
    msg.info.resolution = float(np.float32(data.resolution_m))   # what DDS delivers
    assert msg.info.resolution != data.resolution_m
    received = occupancy_grid_to_map(msg)
    assert received.resolution_m == data.resolution_m == 0.05
    for lattice_res, radius in ((0.05, 0.05), (0.1, 0.05), (0.1, 0.1), (0.25, 0.15)):
        assert np.array_equal(map_to_occupied(received, lattice_res, 65, False, radius).occupied,
                              map_to_occupied(data, lattice_res, 65, False, radius).occupied)
