"""The lifecycle services never take the node down.

rclpy's ``change_state`` service answers ``success: false`` for an unknown transition
*label*, but hands a transition *id* the current state does not have (``activate``
while active, what Nav2's lifecycle manager and ``ros2 lifecycle set`` send) straight
to rcl, whose ``RCLError: Transition is not registered`` leaves the service callback
and the executor's spin. :func:`guard_change_state` wraps the service callback: an id
that is not among the current state's transitions is answered ``success: false``
with a warning naming the available ones, and any RCLError of a transition is
answered the same way.
"""

from __future__ import annotations

from lifecycle_msgs.srv import ChangeState
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy


def available_transitions(node) -> dict[int, str]:
    """Transition id -> label of the node's current state."""
    return {t[0]: t[1] for t in node._state_machine.available_transitions}


def guard_change_state(node) -> None:
    """Wrap the node's ``~/change_state`` service callback (see the module docstring)."""
    service = getattr(node, "_service_change_state", None)
    if service is None:  # the communication interface is disabled
        return
    original = service.callback

    def change_state(request: ChangeState.Request, response: ChangeState.Response):
        state = node._state_machine.current_state[1]
        available = available_transitions(node)
        label = request.transition.label
        wanted = request.transition.id
        if not label and wanted not in available:
            node.get_logger().warning(
                f"change_state: transition id {wanted} is not available in state '{state}' "
                f"(available: {', '.join(f'{i} {n}' for i, n in available.items())}); "
                "answered success: false")
            response.success = False
            return response
        try:
            return original(request, response)
        except _rclpy.RCLError as exc:
            node.get_logger().warning(f"change_state {label or wanted} in state '{state}' "
                                      f"failed: {exc}; answered success: false")
            response.success = False
            return response

    service.callback = change_state
