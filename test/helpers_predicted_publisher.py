"""Publishes Autoware ``PredictedObjects`` of cars moving at constant velocity, as its own process.

    python test/helpers_predicted_publisher.py TOPIC SPEC_JSON

``SPEC_JSON``: ``{"t0_ns": ..., "rate_hz": 10, "horizon_s": 8, "time_step_s": 0.5,
"frame_id": "map", "stamp_ahead_s": 0, "cars": [{"x": .., "y": .., "vx": .., "vy": .., "length": ..,
"width": ..}]}``:
each car's centre is at (x, y) at the absolute time t0_ns (ROS time, ns) and moves at (vx, vy)
m/s, so at time T it is at (x + vx (T - t0), y + vy (T - t0)), heading along its velocity. Every
message is stamped with the publishing time (plus ``stamp_ahead_s``) and carries one predicted
path per car (confidence 1) of poses every time_step_s from that stamp over horizon_s, plus a
second, less confident path standing still (the node must take the most confident one), with
a BOUNDING_BOX shape. Prints ``ready`` after the first message and stops on SIGINT/SIGTERM.
Not a perception stack: the node test's peer in another process.
"""

from __future__ import annotations

import json
import math
import sys

import rclpy
from autoware_perception_msgs.msg import PredictedObject, PredictedObjects, PredictedPath, Shape
from geometry_msgs.msg import Pose
from rclpy.executors import ExternalShutdownException


def _pose(x: float, y: float, yaw: float) -> Pose:
    p = Pose()
    p.position.x, p.position.y = float(x), float(y)
    p.orientation.z, p.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    return p


def message(spec: dict, now_ns: int) -> PredictedObjects:
    msg = PredictedObjects()
    msg.header.frame_id = spec.get("frame_id", "map")
    stamp_ns = now_ns + int(float(spec.get("stamp_ahead_s", 0.0)) * 1e9)  # a clock fault
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    dt = float(spec["time_step_s"])
    n = int(round(float(spec["horizon_s"]) / dt)) + 1
    for i, car in enumerate(spec["cars"]):
        obj = PredictedObject()
        obj.object_id.uuid = [i + 1] * 16
        obj.existence_probability = 1.0
        yaw = math.atan2(car["vy"], car["vx"])
        since = (now_ns - int(spec["t0_ns"])) * 1e-9
        x0, y0 = car["x"] + car["vx"] * since, car["y"] + car["vy"] * since
        obj.kinematics.initial_pose_with_covariance.pose = _pose(x0, y0, yaw)
        moving = PredictedPath(confidence=0.9)
        moving.time_step.sec, moving.time_step.nanosec = int(dt), int(round((dt % 1) * 1e9))
        moving.path = [_pose(x0 + car["vx"] * j * dt, y0 + car["vy"] * j * dt, yaw)
                       for j in range(n)]
        still = PredictedPath(confidence=0.1, time_step=moving.time_step, path=[_pose(x0, y0, yaw)])
        obj.kinematics.predicted_paths = [still, moving]
        obj.shape.type = Shape.BOUNDING_BOX
        obj.shape.dimensions.x, obj.shape.dimensions.y = float(car["length"]), float(car["width"])
        obj.shape.dimensions.z = 1.5
        msg.objects.append(obj)
    return msg


def main() -> int:
    topic, spec = sys.argv[1], json.loads(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node("predicted_objects_publisher")
    pub = node.create_publisher(PredictedObjects, topic, 10)
    first = [True]

    def tick() -> None:
        pub.publish(message(spec, node.get_clock().now().nanoseconds))
        if first[0]:
            print("ready", flush=True)
            first[0] = False

    node.create_timer(1.0 / float(spec.get("rate_hz", 10)), tick)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
