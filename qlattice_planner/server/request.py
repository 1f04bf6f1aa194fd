"""One planning request as the node hands it to the dispatcher, built complete at once.

:class:`RequestHead` is what every request has from the moment it arrives (its id,
interface, planner, arrival time), also one that the node answers at once because
its check failed. :class:`PlanRequest` is a checked request: the head and the poses,
via-points and moving obstacles it plans with, built in one expression by the node.
The settings a request plans with are not in it: they are the dispatcher's
(:class:`PlannerSettings`, pushed by the node whenever a parameter changes), so a
change that reaches a running request re-plans it with the new values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

from ..mapplan import MapPlanOptions, PlannerKind, Pose2D
from ..maps.moving import MetricObstacle


class Interface(str, Enum):
    """Where a request came from (the status's ``interface``)."""

    TOPIC = "topic"                   #: a PoseStamped on the goal topic
    ACTION = "action"                 #: ComputePathToPose
    THROUGH_POSES = "through_poses"   #: ComputePathThroughPoses


@dataclass(frozen=True)
class MovingInputs:
    """The moving obstacles a request plans with (times in seconds from its plan start) and
    what became of the predictions received (for the status)."""

    obstacles: tuple[MetricObstacle, ...] = ()
    topic: str = ""
    received: int = 0       #: objects in the latest message
    dropped: int = 0        #: of them not planned with (stale, wrong frame)
    age_s: float | None = None
    horizon_s: float = 0.0  #: how far ahead (s from the plan start) the predictions reach
    notes: tuple[str, ...] = ()

    def summary(self) -> dict:
        return {"topic": self.topic, "received": self.received, "used": len(self.obstacles),
                "dropped": self.dropped, "age_s": self.age_s,
                "horizon_s": None if math.isinf(self.horizon_s) else self.horizon_s}


@dataclass(frozen=True)
class RequestHead:
    """Who asked, with which planner, and when (``received``: ``time.monotonic()``)."""

    request_id: int
    interface: Interface
    planner_id: str
    kind: PlannerKind
    received: float


@dataclass(frozen=True)
class PlanRequest:
    """A checked request: start and goal in metres (map frame), the goals before ``goal``
    (ComputePathThroughPoses) in order, and the moving obstacles it plans around."""

    head: RequestHead
    start: Pose2D
    goal: Pose2D
    via: tuple[Pose2D, ...] = ()
    moving: MovingInputs = MovingInputs()

    @property
    def request_id(self) -> int:
        return self.head.request_id


@dataclass(frozen=True)
class PlannerSettings:
    """The settings in force for one planner id: what a plan is made with.

    ``version`` changes with every change that can change a plan; ``timeout_s`` is
    ``planning_timeout`` (None: no limit), ``memory_limit_mb`` the planning
    processes' limit (0: none)."""

    version: int
    options: MapPlanOptions
    timeout_s: float | None
    memory_limit_mb: float = 0.0

    def deadline(self, received: float) -> float | None:
        """When a request received at ``received`` (monotonic) must be answered."""
        return None if self.timeout_s is None else received + self.timeout_s
