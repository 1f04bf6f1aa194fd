"""Small CommonRoad scenarios built with commonroad-io for the tests (no scenario file is
copied from anywhere): a straight road of two lanes, traffic on it, a car crossing it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

LANE_WIDTH_M = 3.5


def _lanelets(length_m: float, lanes: int):
    from commonroad.scenario.lanelet import Lanelet
    out = []
    xs = np.linspace(0.0, length_m, 21)
    for k in range(lanes):
        right = np.stack([xs, np.full_like(xs, k * LANE_WIDTH_M)], axis=1)
        left = np.stack([xs, np.full_like(xs, (k + 1) * LANE_WIDTH_M)], axis=1)
        center = (left + right) / 2
        out.append(Lanelet(left, center, right, 100 + k,
                           adjacent_left=100 + k + 1 if k + 1 < lanes else None,
                           adjacent_left_same_direction=True if k + 1 < lanes else None,
                           adjacent_right=100 + k - 1 if k > 0 else None,
                           adjacent_right_same_direction=True if k > 0 else None))
    return out


def _car(obstacle_id: int, x0: float, y0: float, heading: float, speed: float, steps: int,
         dt: float = 0.1):
    from commonroad.geometry.shape import Rectangle
    from commonroad.prediction.prediction import TrajectoryPrediction
    from commonroad.scenario.obstacle import DynamicObstacle, ObstacleType
    from commonroad.scenario.state import InitialState, KSState
    from commonroad.scenario.trajectory import Trajectory
    shape = Rectangle(4.5, 1.8)
    d = np.array([np.cos(heading), np.sin(heading)])
    init = InitialState(position=np.array([x0, y0]), orientation=heading, velocity=speed,
                        time_step=0, yaw_rate=0.0, slip_angle=0.0, acceleration=0.0)
    states = [KSState(position=np.array([x0, y0]) + d * speed * dt * k, orientation=heading,
                      velocity=speed, steering_angle=0.0, time_step=k)
              for k in range(1, steps + 1)]
    return DynamicObstacle(obstacle_id, ObstacleType.CAR, shape, init,
                           TrajectoryPrediction(Trajectory(1, states), shape))


def road_scenario(name: str, start_x: float, start_speed: float, goal_x: tuple[float, float],
                  goal_lane: int = 0, goal_steps: tuple[int, int] = (0, 150),
                  goal_speed: tuple[float, float] | None = None, lanes: int = 2,
                  length_m: float = 300.0, cars=()):
    """(scenario, planning problem set): ego in lane 0 at ``start_x``, a goal rectangle over
    ``goal_x`` in ``goal_lane``, ``cars`` as (x0, y0, heading, speed) driving for 200 steps."""
    from commonroad.common.util import Interval
    from commonroad.geometry.shape import Rectangle
    from commonroad.planning.goal import GoalRegion
    from commonroad.planning.planning_problem import PlanningProblem, PlanningProblemSet
    from commonroad.scenario.lanelet import LaneletNetwork
    from commonroad.scenario.scenario import Scenario, ScenarioID
    from commonroad.scenario.state import CustomState, InitialState
    scenario = Scenario(0.1, ScenarioID(country_id="ZAM", map_name=name, map_id=1))
    scenario.add_objects(LaneletNetwork.create_from_lanelet_list(_lanelets(length_m, lanes)))
    for k, (x0, y0, heading, speed) in enumerate(cars):
        scenario.add_objects(_car(500 + k, x0, y0, heading, speed, 200))
    center = np.array([(goal_x[0] + goal_x[1]) / 2, (goal_lane + 0.5) * LANE_WIDTH_M])
    goal = dict(position=Rectangle(goal_x[1] - goal_x[0], LANE_WIDTH_M, center, 0.0),
                time_step=Interval(*goal_steps))
    if goal_speed is not None:
        goal["velocity"] = Interval(*goal_speed)
    init = InitialState(position=np.array([start_x, LANE_WIDTH_M / 2]), velocity=start_speed,
                        orientation=0.0, yaw_rate=0.0, slip_angle=0.0, time_step=0)
    problem = PlanningProblem(1, init, GoalRegion([CustomState(**goal)]))
    return scenario, PlanningProblemSet([problem])


def write_scenario(scenario, problems, path: Path) -> Path:
    from commonroad.common.file_writer import CommonRoadFileWriter, OverwriteExistingFile
    CommonRoadFileWriter(scenario, problems, "qlattice tests", "qlattice", "built by the tests",
                         set()).write_to_file(str(path), OverwriteExistingFile.ALWAYS)
    return path


def straight(tmp: Path) -> Path:
    """Free road: drive 20 m/s to a goal 120-150 m ahead."""
    return write_scenario(*road_scenario("Straight", 20.0, 20.0, (140.0, 170.0)),
                          tmp / "straight.xml")


def slower_car(tmp: Path) -> Path:
    """A car 30 m ahead at 12 m/s in the ego's lane; the goal is 160 m ahead in lane 1."""
    return write_scenario(*road_scenario("Slower", 10.0, 20.0, (170.0, 200.0), goal_lane=1,
                                         cars=[(40.0, LANE_WIDTH_M / 2, 0.0, 12.0)]),
                          tmp / "slower.xml")


def crossing(tmp: Path) -> Path:
    """Ego stands 8 m before a car that crosses the road at 1.5 m/s (in the ego's lane from
    about 1 s to 5 s); the goal is beyond the crossing: the only solutions wait for it."""
    cars = [(46.0, -3.0, np.pi / 2, 1.5)]
    return write_scenario(*road_scenario("Crossing", 38.0, 0.0, (70.0, 100.0), lanes=1,
                                         goal_steps=(0, 120), cars=cars), tmp / "crossing.xml")


def _curve_centerline(radius_m: float, straight_m: float) -> np.ndarray:
    """A straight of ``straight_m`` along +x, a left quarter circle of ``radius_m``, a
    straight of ``straight_m`` along +y (1 m spacing)."""
    a = np.stack([np.arange(0.0, straight_m, 1.0), np.zeros(int(straight_m))], axis=1)
    phi = np.linspace(-np.pi / 2, 0.0, int(radius_m * np.pi / 2) + 1)
    b = np.stack([straight_m + radius_m * np.cos(phi), radius_m + radius_m * np.sin(phi)],
                 axis=1)
    ys = np.arange(1.0, straight_m + 1.0, 1.0)
    c = np.stack([np.full_like(ys, straight_m + radius_m), radius_m + ys], axis=1)
    return np.vstack([a, b, c])


def curve(tmp: Path, radius_m: float = 9.0, start_speed: float = 6.0) -> Path:
    """One lane with a tight left quarter turn (a junction's radius) between two straights;
    ego at ``start_speed`` before it, the goal on the straight after it. Driven at the start
    speed, the road's curvature change alone asks nearly the KS steering-rate limit."""
    from commonroad.common.util import Interval
    from commonroad.geometry.shape import Rectangle
    from commonroad.planning.goal import GoalRegion
    from commonroad.planning.planning_problem import PlanningProblem, PlanningProblemSet
    from commonroad.scenario.lanelet import Lanelet, LaneletNetwork
    from commonroad.scenario.scenario import Scenario, ScenarioID
    from commonroad.scenario.state import CustomState, InitialState
    center = _curve_centerline(radius_m, 40.0)
    d = np.gradient(center, axis=0)
    normal = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.linalg.norm(d, axis=1)[:, None]
    half = LANE_WIDTH_M / 2
    lanelet = Lanelet(center + half * normal, center, center - half * normal, 100)
    scenario = Scenario(0.1, ScenarioID(country_id="ZAM", map_name="Curve", map_id=1))
    scenario.add_objects(LaneletNetwork.create_from_lanelet_list([lanelet]))
    goal_center = np.array([40.0 + radius_m, radius_m + 25.0])
    goal = CustomState(position=Rectangle(10.0, LANE_WIDTH_M, goal_center, np.pi / 2),
                       time_step=Interval(0, 150))
    init = InitialState(position=np.array([10.0, 0.0]), velocity=start_speed, orientation=0.0,
                        yaw_rate=0.0, slip_angle=0.0, time_step=0)
    problem = PlanningProblem(1, init, GoalRegion([goal]))
    return write_scenario(scenario, PlanningProblemSet([problem]), tmp / "curve.xml")


def overlapping_start(heading_rad: float = 0.3):
    """(scenario, planning problem set): two lanelets leave the same point, one along +x,
    one ``heading_rad`` to the left of it (a junction's overlapping lanelets); the ego
    stands 3 m along the first, on both, heading along +x; the goal lies at the far end of
    the second, so a route to it starts off the ego's heading."""
    from commonroad.common.util import Interval
    from commonroad.geometry.shape import Rectangle
    from commonroad.planning.goal import GoalRegion
    from commonroad.planning.planning_problem import PlanningProblem, PlanningProblemSet
    from commonroad.scenario.lanelet import Lanelet, LaneletNetwork
    from commonroad.scenario.scenario import Scenario, ScenarioID
    from commonroad.scenario.state import CustomState, InitialState
    half = LANE_WIDTH_M / 2
    out = []
    for k, theta in enumerate((0.0, heading_rad)):
        d = np.array([np.cos(theta), np.sin(theta)])
        n = np.array([-d[1], d[0]])
        center = np.outer(np.linspace(0.0, 100.0, 21), d)
        out.append(Lanelet(center + half * n, center, center - half * n, 200 + k))
    scenario = Scenario(0.1, ScenarioID(country_id="ZAM", map_name="Fork", map_id=1))
    scenario.add_objects(LaneletNetwork.create_from_lanelet_list(out))
    far = 90.0 * np.array([np.cos(heading_rad), np.sin(heading_rad)])
    goal = CustomState(position=Rectangle(10.0, LANE_WIDTH_M, far, heading_rad),
                       time_step=Interval(0, 150))
    init = InitialState(position=np.array([3.0, 0.0]), velocity=5.0, orientation=0.0,
                        yaw_rate=0.0, slip_angle=0.0, time_step=0)
    problem = PlanningProblem(1, init, GoalRegion([goal]))
    return scenario, PlanningProblemSet([problem])
