"""Every answer a planning request can get, from the ROS-free core up to the action.

The names are the node's status codes (Nav2 ``ComputePathToPose`` names first);
each member carries the ``ComputePathToPose`` error code the action answers with.
Codes the action lacks map to the closest Nav2 code, and the node keeps the
precise name at the front of the action's ``error_msg``.
"""

from __future__ import annotations

from enum import Enum


class ErrorCode(str, Enum):
    """A request's outcome; ``nav2_code`` is its ``ComputePathToPose`` result code."""

    nav2_code: int

    def __new__(cls, name: str, nav2_code: int) -> ErrorCode:
        member = str.__new__(cls, name)
        member._value_ = name
        member.nav2_code = nav2_code
        return member

    NONE = ("NONE", 0)                            #: a path was found
    UNKNOWN = ("UNKNOWN", 200)                    #: an internal error (the message says which)
    INVALID_PLANNER = ("INVALID_PLANNER", 201)    #: the goal names another planner_id
    TF_ERROR = ("TF_ERROR", 202)
    START_OUTSIDE_MAP = ("START_OUTSIDE_MAP", 203)
    GOAL_OUTSIDE_MAP = ("GOAL_OUTSIDE_MAP", 204)
    START_OCCUPIED = ("START_OCCUPIED", 205)
    GOAL_OCCUPIED = ("GOAL_OCCUPIED", 206)
    TIMEOUT = ("TIMEOUT", 207)                    #: the time limit, or an estimate over it
    NO_VALID_PATH = ("NO_VALID_PATH", 208)
    INVALID_MAP = ("INVALID_MAP", 200)            #: no map yet, or the map was rejected
    FRAME_MISMATCH = ("FRAME_MISMATCH", 202)      #: a pose not in the map frame (no tf2 here)
    QUBIT_BUDGET = ("QUBIT_BUDGET", 200)          #: the circuit or its memory over a limit
    CANCELED = ("CANCELED", 200)                  #: canceled, superseded or shut down
    INVALID_PARAMETER = ("INVALID_PARAMETER", 200)
    INVALID_POSE = ("INVALID_POSE", 200)          #: a pose no lattice can use (zero quaternion)
    NO_VIAPOINTS_GIVEN = ("NO_VIAPOINTS_GIVEN", 200)  #: ComputePathThroughPoses without goals

    def __str__(self) -> str:
        return str(self.value)


class Limit(str, Enum):
    """Which limit ended a request (a detail of its :class:`ErrorCode`)."""

    TIME = "time"                      #: the request's time limit passed while planning
    ESTIMATED_TIME = "estimated_time"  #: a run's time estimate exceeded the time left
    SEGMENTS = "segments"              #: ``max_segments`` were used up before the goal
    QUBITS = "qubits"                  #: a circuit is wider than ``max_qubits``
    MEMORY = "memory"                  #: the estimated or actual memory over ``max_memory_mb``

    def __str__(self) -> str:
        return self.value


def status_name(code: ErrorCode, limit: Limit | None = None) -> str:
    """The ``status`` word of the command line's JSON and text for an outcome.

    ``FOUND`` for a path (code NONE), ``MAX_SEGMENTS`` for NO_VALID_PATH at the
    segment limit, otherwise the code's name: the words the output has always used.
    """
    if code is ErrorCode.NONE:
        return "FOUND"
    if code is ErrorCode.NO_VALID_PATH and limit is Limit.SEGMENTS:
        return "MAX_SEGMENTS"
    return str(code.value)
