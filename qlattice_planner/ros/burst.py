"""A burst of ComputePathToPose goals sent back to back from one client, and what came back.

The one burst runner of the suite (``test/test_ros_server.py``) and of the stack benchmark
(``benchmarks/ros_stack.py``): every goal is sent without waiting for the previous one's
response, then the client spins until every goal was answered (accepted or rejected) and
every accepted goal got its result, or a wait limit passed. The caller judges the outcome:
the test asserts on it, the benchmark prints it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from action_msgs.msg import GoalStatus

from .client import PlannerClient


@dataclass(frozen=True)
class Burst:
    """What a burst of ``sent`` goals got back.

    ``handles`` are the goal responses that arrived, in sending order; ``results`` the
    ``GetResult`` responses of the accepted goals, in sending order, ``None`` for one that had
    not arrived when the wait ended; ``drain_s`` the time from the first goal sent to the last
    result (or to the end of the wait).
    """

    sent: int
    handles: tuple[Any, ...]
    results: tuple[Any | None, ...]
    drain_s: float

    @property
    def answered(self) -> int:
        """Goals whose acceptance or rejection arrived."""
        return len(self.handles)

    @property
    def accepted(self) -> int:
        """Goals the server accepted."""
        return sum(bool(h.accepted) for h in self.handles)

    @property
    def finished(self) -> int:
        """Accepted goals whose result arrived."""
        return sum(r is not None for r in self.results)

    @property
    def complete(self) -> bool:
        """Every goal accepted and every result in."""
        return self.finished == self.accepted == self.sent

    @property
    def statuses(self) -> tuple[int | None, ...]:
        """The final GoalStatus of each accepted goal (``None``: no result yet)."""
        return tuple(None if r is None else int(r.status) for r in self.results)

    @property
    def newest_succeeded(self) -> bool:
        """Whether the goal sent last got its result and it SUCCEEDED (the newest planned)."""
        return bool(self.statuses) and self.statuses[-1] == GoalStatus.STATUS_SUCCEEDED


def send_burst(client: PlannerClient, x: float, y: float, goals: int,
               answer_wait_s: float, result_wait_s: float) -> Burst:
    """Send ``goals`` ComputePathToPose goals to (``x``, ``y``) back to back and collect the
    answers: ``answer_wait_s`` for the goal responses, then ``result_wait_s`` for the
    results of the accepted goals."""
    t0 = time.perf_counter()
    futures = [client.action_client().send_goal_async(client.action_goal(x, y))
               for _ in range(goals)]
    client.spin_until(lambda: all(f.done() for f in futures), answer_wait_s)
    handles = tuple(f.result() for f in futures if f.done())
    pending = [h.get_result_async() for h in handles if h.accepted]
    client.spin_until(lambda: all(r.done() for r in pending), result_wait_s)
    drain_s = time.perf_counter() - t0
    return Burst(sent=goals, handles=handles,
                 results=tuple(r.result() if r.done() else None for r in pending),
                 drain_s=drain_s)


__all__ = ["Burst", "send_burst"]
