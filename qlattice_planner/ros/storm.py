"""Random lifecycle transitions while goals arrive on both planner actions (a test and
benchmark driver, run from a process other than the node's).

:func:`lifecycle_storm` drives a node through random transition sequences, each a
random walk from ``active`` through ``deactivate`` (then ``activate``, or
``cleanup`` → ``configure`` → ``activate``, any number of times) back to
``active``, with a random dwell in each state, while it sends a
ComputePathToPose and a ComputePathThroughPoses goal at ``rate_hz`` each. It then
waits until every goal has its answer: a rejection (the node is not active) or,
for an accepted goal, its result. A transition that would kill the node shows as
goals without answer and a dead process.
"""

from __future__ import annotations

import random
import time
from collections import Counter
from dataclasses import dataclass

from .client import PlannerClient

#: Where each state may go on the way back to ``active`` (shutdown is never drawn).
NEXT_TRANSITIONS: dict[str, tuple[str, ...]] = {
    "active": ("deactivate",),
    "inactive": ("activate", "cleanup"),
    "unconfigured": ("configure",),
}
#: The state each transition ends in when it succeeds.
TARGET_STATE = {"deactivate": "inactive", "activate": "active", "cleanup": "unconfigured",
                "configure": "inactive"}
#: Longest random dwell in a state before the next transition (s).
MAX_DWELL_S = 0.3
#: Goals awaiting their goal response beyond which no new pair is sent (flow control: the
#: rate is ``rate_hz`` as long as the node and this client keep up; beyond, DDS queues of
#: depth 1000 would drop requests, which is this driver's loss, not the node's).
MAX_AWAITING = 200


@dataclass(frozen=True)
class StormReport:
    """What a storm did and what came back (counts)."""

    sequences: int
    transitions: int
    rate_hz: float                        #: goal pairs sent per second, achieved
    failed_transitions: tuple[str, ...]   #: "<transition> from <state>" of each that failed
    goals_sent: int
    accepted: int
    rejected: int
    results: int                          #: accepted goals whose result arrived
    unanswered: int                       #: goals without a goal response or a result
    result_status: dict[int, int]         #: action_msgs GoalStatus -> count
    seconds: float

    @property
    def all_answered(self) -> bool:
        return self.unanswered == 0 and self.accepted + self.rejected == self.goals_sent


class _Goals:
    """The goals in flight on both actions and their answers."""

    def __init__(self, client: PlannerClient, goal: tuple[float, float],
                 via: list[tuple[float, float, float]]) -> None:
        self.client = client
        self.to_pose = client.action_client()
        self.through = client.action_client(through_poses=True)
        self.to_pose_goal = client.action_goal(*goal)
        self.through_goal = client.through_poses_goal(via)
        self.sent: list = []       # goal response futures
        self.results: list = []    # result futures of accepted goals
        self._asked: set[int] = set()

    def send(self) -> None:
        if len(self.sent) - len(self._asked) >= MAX_AWAITING:
            return
        self.sent.append(self.to_pose.send_goal_async(self.to_pose_goal))
        self.sent.append(self.through.send_goal_async(self.through_goal))

    def collect(self) -> None:
        """Ask for the result of every newly accepted goal."""
        for i, future in enumerate(self.sent):
            if i not in self._asked and future.done():
                self._asked.add(i)
                handle = future.result()
                if handle is not None and handle.accepted:
                    self.results.append(handle.get_result_async())

    def done(self) -> bool:
        self.collect()
        return all(f.done() for f in self.sent) and all(f.done() for f in self.results)


def _transition(client: PlannerClient, goals: _Goals, name: str, period_s: float,
                timeout_s: float) -> bool:
    """Ask for one transition and keep sending goals until it is answered."""
    from lifecycle_msgs.msg import Transition
    ids = {"configure": Transition.TRANSITION_CONFIGURE,
           "activate": Transition.TRANSITION_ACTIVATE,
           "deactivate": Transition.TRANSITION_DEACTIVATE,
           "cleanup": Transition.TRANSITION_CLEANUP}
    future = client.change_state_async(ids[name], timeout_s)
    _flow(client, goals, future.done, period_s, timeout_s)
    return bool(future.done() and future.result().success)


def _flow(client: PlannerClient, goals: _Goals, until, period_s: float,
          timeout_s: float) -> None:
    """Send a goal pair every ``period_s`` and spin until ``until()`` or the timeout."""
    end = time.monotonic() + timeout_s
    next_send = time.monotonic()
    while not until() and time.monotonic() < end:
        now = time.monotonic()
        if now >= next_send:
            goals.send()
            next_send += period_s
            if next_send < now:   # a slow spin: no catch-up burst
                next_send = now + period_s
        client.executor.spin_once(timeout_sec=max(0.0, min(0.005, next_send - now)))
        goals.collect()


def lifecycle_storm(client: PlannerClient, sequences: int, goal: tuple[float, float],
                    via: list[tuple[float, float, float]], rate_hz: float = 50.0,
                    seed: int = 0, transition_timeout_s: float = 120.0,
                    answer_timeout_s: float = 60.0) -> StormReport:
    """Run ``sequences`` random transition sequences (see the module docstring) on an
    active node; goals to ``goal`` and through ``via`` at ``rate_hz`` on each action."""
    rng = random.Random(seed)
    goals = _Goals(client, goal, via)
    period_s = 1.0 / rate_hz
    t0 = time.monotonic()
    transitions, failed = 0, []
    for _ in range(sequences):
        state = "active"
        while True:
            name = rng.choice(NEXT_TRANSITIONS[state])
            transitions += 1
            if _transition(client, goals, name, period_s, transition_timeout_s):
                state = TARGET_STATE[name]
            else:
                failed.append(f"{name} from {state}")
            dwell_end = time.monotonic() + rng.uniform(0.0, MAX_DWELL_S)
            _flow(client, goals, lambda e=dwell_end: time.monotonic() >= e, period_s,
                  MAX_DWELL_S)
            if state == "active":
                break
    client.spin_until(goals.done, answer_timeout_s)
    goals.collect()
    accepted = sum(1 for f in goals.sent if f.done() and f.result() is not None
                   and f.result().accepted)
    rejected = sum(1 for f in goals.sent if f.done() and f.result() is not None
                   and not f.result().accepted)
    results = [f for f in goals.results if f.done()]
    unanswered = sum(not f.done() for f in goals.sent) + sum(not f.done() for f in goals.results)
    seconds = time.monotonic() - t0
    return StormReport(sequences, transitions, len(goals.sent) / 2 / seconds, tuple(failed),
                       len(goals.sent), accepted,
                       rejected, len(results), unanswered,
                       dict(Counter(f.result().status for f in results)), seconds)
