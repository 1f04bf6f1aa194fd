"""Random lifecycle transitions while goals arrive on both planner actions (a test and
benchmark driver, run from processes other than the node's).

:func:`lifecycle_storm` drives a node through random transition sequences, each a
random walk from ``active`` through ``deactivate`` (then ``activate``, or
``cleanup`` → ``configure`` → ``activate``, any number of times) back to
``active``, with a random dwell in each state. Meanwhile two goal-sender processes
(``python -m qlattice_planner.ros.storm``, one per action) each send a
ComputePathToPose or a ComputePathThroughPoses goal every ``1 / rate_hz`` seconds
without waiting for the previous one's answer: the goals' responses and results are
counted by callbacks, so a sender's loop does constant work per goal however many
are in flight (the earlier single-process driver polled every future each turn and
reached ~7 Hz per action on a loaded machine). When the last sequence is back in
``active`` the senders stop sending and wait until every goal has its answer: a
rejection (the node is not active) or, for an accepted goal, its result. Each sender
reports what it sent and got back (:class:`SenderReport`), including the rate it
achieved; a transition that would kill the node shows as goals without answer.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import sys
import threading
import time
from collections import Counter
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ..results import FixedCodeError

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
#: Goals awaiting their goal response beyond which a sender sends no new goal (flow
#: control: the rate is ``rate_hz`` as long as the node keeps up; beyond, DDS queues of
#: depth 1000 would drop requests, which is this driver's loss, not the node's). The
#: achieved rate is reported, so a throttled sender shows.
MAX_AWAITING = 200
#: Seconds a sender process may take to start and see its action server.
SENDER_START_TIMEOUT_S = 120.0
#: What a sender prints once its action server is matched (then it starts sending).
READY_LINE = "storm-sender ready"
#: The two actions, as a sender's ``--action`` names them.
ACTIONS = ("compute_path_to_pose", "compute_path_through_poses")


class StormError(FixedCodeError):
    """A goal sender of the storm did not start, or did not report (the driver's failure,
    not an answer of the node: code UNKNOWN, as every project exception has a code)."""


@dataclass(frozen=True)
class SenderReport:
    """What one goal-sender process sent on its action and what came back."""

    action: str
    rate_asked_hz: float
    goals_sent: int
    accepted: int
    rejected: int
    results: int                     #: accepted goals whose result arrived
    send_seconds: float              #: first goal sent -> sending stopped
    throttled: int = 0               #: send slots skipped: MAX_AWAITING goals awaited a response
    result_status: dict[int, int] = field(default_factory=dict)   #: GoalStatus -> count

    @property
    def rate_hz(self) -> float:
        """Goals sent per second of the sending window (the achieved rate)."""
        return self.goals_sent / self.send_seconds if self.send_seconds > 0 else 0.0

    @property
    def unanswered(self) -> int:
        """Goals without a goal response, plus accepted goals without a result."""
        return (self.goals_sent - self.accepted - self.rejected) + (self.accepted - self.results)

    def encode(self) -> str:
        """One JSON line (the sender process's report to the driver)."""
        return json.dumps(asdict(self))

    @classmethod
    def decode(cls, line: str) -> SenderReport:
        """The report :meth:`encode` wrote."""
        data = json.loads(line)
        data["result_status"] = {int(k): int(v) for k, v in data["result_status"].items()}
        return cls(**data)


@dataclass(frozen=True)
class StormReport:
    """What a storm did and what came back (counts)."""

    sequences: int
    transitions: int
    failed_transitions: tuple[str, ...]   #: "<transition> from <state>" of each that failed
    senders: tuple[SenderReport, ...]     #: one per action
    seconds: float

    @property
    def goals_sent(self) -> int:
        return sum(s.goals_sent for s in self.senders)

    @property
    def accepted(self) -> int:
        return sum(s.accepted for s in self.senders)

    @property
    def rejected(self) -> int:
        return sum(s.rejected for s in self.senders)

    @property
    def results(self) -> int:
        return sum(s.results for s in self.senders)

    @property
    def unanswered(self) -> int:
        return sum(s.unanswered for s in self.senders)

    @property
    def answered(self) -> int:
        """Goals with their final answer: rejected, or accepted with a result."""
        return self.rejected + self.results

    @property
    def result_status(self) -> dict[int, int]:
        total: Counter[int] = Counter()
        for s in self.senders:
            total.update(s.result_status)
        return dict(total)

    @property
    def all_answered(self) -> bool:
        return self.unanswered == 0 and self.answered == self.goals_sent


# ------------------------------------------------------------------ a sender process


class _Sender:
    """Goals on one action, counted by callbacks (no polling over the goals in flight)."""

    def __init__(self, client: Any, through_poses: bool, goal: Any) -> None:
        self.client = client
        self.action = client.action_client(through_poses)
        self.goal = goal
        self.sent = self.accepted = self.rejected = self.results = self.throttled = 0
        self.status: Counter[int] = Counter()

    def send(self) -> bool:
        if self.sent - self.accepted - self.rejected >= MAX_AWAITING:
            self.throttled += 1
            return False
        self.sent += 1
        self.action.send_goal_async(self.goal).add_done_callback(self._on_response)
        return True

    def _on_response(self, future: Any) -> None:
        handle = future.result()
        if handle is not None and handle.accepted:
            self.accepted += 1
            handle.get_result_async().add_done_callback(self._on_result)
        else:
            self.rejected += 1

    def _on_result(self, future: Any) -> None:
        self.results += 1
        self.status[int(future.result().status)] += 1

    def done(self) -> bool:
        return self.rejected + self.results == self.sent


def run_sender(namespace: str, node_name: str, through_poses: bool, goal: tuple[float, float],
               rate_hz: float, stop: threading.Event, answer_timeout_s: float,
               on_ready: Any = None) -> SenderReport:
    """Send goals to ``goal`` (a pose, or the one via point) at ``rate_hz`` until ``stop``
    is set, then wait up to ``answer_timeout_s`` for every answer; ``on_ready()`` is
    called once the action server is matched."""
    from .client import PlannerClient
    client = PlannerClient(namespace, node_name,
                           client_name=f"qlattice_planner_storm_{os.getpid()}")
    try:
        msg = (client.through_poses_goal([(*goal, 0.0)]) if through_poses
               else client.action_goal(*goal))
        sender = _Sender(client, through_poses, msg)
        if not client.wait_for_action(SENDER_START_TIMEOUT_S, through_poses):
            raise StormError(f"{ACTIONS[through_poses]}: action server not matched")
        if on_ready is not None:
            on_ready()
        period_s = 1.0 / rate_hz
        t0 = next_send = time.monotonic()
        while not stop.is_set():
            now = time.monotonic()
            if now >= next_send:
                sender.send()
                next_send += period_s
                if next_send < now - period_s:   # a slow turn: no catch-up burst
                    next_send = now
            client.executor.spin_once(timeout_sec=max(0.0, min(0.005, next_send - now)))
        send_s = time.monotonic() - t0
        client.spin_until(sender.done, answer_timeout_s)
        return SenderReport(ACTIONS[through_poses], rate_hz, sender.sent, sender.accepted,
                            sender.rejected, sender.results, send_s, sender.throttled,
                            dict(sender.status))
    finally:
        client.close()


def main(argv: list[str] | None = None) -> int:
    """A sender process: sends until a line (or EOF) on stdin, then prints its report."""
    ap = argparse.ArgumentParser(description="goal sender of lifecycle_storm")
    ap.add_argument("--namespace", default="")
    ap.add_argument("--node-name", default="qlattice_planner")
    ap.add_argument("--action", choices=ACTIONS, required=True)
    ap.add_argument("--goal", type=float, nargs=2, required=True, metavar=("X_M", "Y_M"))
    ap.add_argument("--rate-hz", type=float, default=50.0)
    ap.add_argument("--answer-timeout-s", type=float, default=60.0)
    args = ap.parse_args(argv)
    stop = threading.Event()

    def wait_stdin() -> None:
        sys.stdin.readline()
        stop.set()

    threading.Thread(target=wait_stdin, daemon=True).start()
    report = run_sender(args.namespace, args.node_name, args.action == ACTIONS[1],
                        (args.goal[0], args.goal[1]), args.rate_hz, stop, args.answer_timeout_s,
                        on_ready=lambda: print(READY_LINE, flush=True))
    print(report.encode(), flush=True)
    return 0


# ------------------------------------------------------------------ the driver


def _start_senders(client: Any, goal: tuple[float, float], via: tuple[float, float],
                   rate_hz: float, answer_timeout_s: float) -> list[subprocess.Popen[str]]:
    root = str(Path(__file__).resolve().parents[2])
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (root, os.environ.get("PYTHONPATH", "")) if p))
    procs = []
    for action, xy in zip(ACTIONS, (goal, via)):
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "qlattice_planner.ros.storm", "--namespace", client.namespace,
             "--node-name", client.node_name, "--action", action, "--goal", str(xy[0]),
             str(xy[1]), "--rate-hz", str(rate_hz), "--answer-timeout-s", str(answer_timeout_s)],
            env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True))
    for proc in procs:
        assert proc.stdout is not None
        line = proc.stdout.readline().strip()   # the sender's own wait is bounded
        if line != READY_LINE:
            _end(procs)
            raise StormError(f"a goal sender did not start (exit {proc.poll()}): {line[:200]}")
    return procs


def _end(procs: list[subprocess.Popen[str]]) -> None:
    for proc in procs:
        if proc.poll() is None:
            proc.kill()
        proc.wait()


def _reports(procs: list[subprocess.Popen[str]], answer_timeout_s: float) -> list[SenderReport]:
    out = []
    try:
        for proc in procs:
            assert proc.stdin is not None
            proc.stdin.write("stop\n")
            proc.stdin.flush()
        for proc in procs:
            stdout, _ = proc.communicate(timeout=answer_timeout_s + 30.0)
            lines = [ln for ln in stdout.splitlines() if ln.startswith("{")]
            if proc.returncode != 0 or not lines:
                raise StormError(f"a goal sender ended {proc.returncode} without its report")
            out.append(SenderReport.decode(lines[-1]))
    finally:
        _end(procs)
    return out


def _transition(client: Any, name: str, timeout_s: float) -> bool:
    """Ask for one transition and spin until it is answered."""
    from lifecycle_msgs.msg import Transition
    ids = {"configure": Transition.TRANSITION_CONFIGURE,
           "activate": Transition.TRANSITION_ACTIVATE,
           "deactivate": Transition.TRANSITION_DEACTIVATE,
           "cleanup": Transition.TRANSITION_CLEANUP}
    future = client.change_state_async(ids[name], timeout_s)
    client.spin_until(future.done, timeout_s)
    return bool(future.done() and future.result().success)


def _sequences(client: Any, sequences: int, rng: random.Random, timeout_s: float,
               on_sequence: Any = None) -> tuple[int, list[str]]:
    transitions, failed = 0, []
    for done in range(1, sequences + 1):
        state = "active"
        while True:
            name = rng.choice(NEXT_TRANSITIONS[state])
            transitions += 1
            if _transition(client, name, timeout_s):
                state = TARGET_STATE[name]
            else:
                failed.append(f"{name} from {state}")
            client.spin_for(rng.uniform(0.0, MAX_DWELL_S))
            if state == "active":
                break
        if on_sequence is not None:
            on_sequence(done, transitions)
    return transitions, failed


def _drain_statuses(client: Any, quiet_s: float = 0.5, limit_s: float = 10.0) -> None:
    """Spin ``client`` until no plan status came for ``quiet_s`` (at most ``limit_s``): the
    node publishes a goal's status after its action result, so the last storm goals' statuses
    arrive after the senders' reports and would otherwise be taken for the next request's."""
    end = time.monotonic() + limit_s
    while time.monotonic() < end:
        seen = len(client.statuses)
        client.spin_for(quiet_s)
        if len(client.statuses) == seen:
            return


def lifecycle_storm(client: Any, sequences: int, goal: tuple[float, float],
                    via: list[tuple[float, float, float]], rate_hz: float = 50.0,
                    seed: int = 0, transition_timeout_s: float = 120.0,
                    answer_timeout_s: float = 60.0, on_sequence: Any = None) -> StormReport:
    """Run ``sequences`` random transition sequences (see the module docstring) on an
    active node through ``client`` (a :class:`~.client.PlannerClient`); goals to ``goal``
    and through the first point of ``via`` at ``rate_hz`` on each action, each action's
    from a sender process of its own. ``on_sequence(done, transitions)`` is called after
    each sequence (a long run's progress)."""
    rng = random.Random(seed)
    t0 = time.monotonic()
    procs = _start_senders(client, goal, (via[0][0], via[0][1]), rate_hz, answer_timeout_s)
    try:
        transitions, failed = _sequences(client, sequences, rng, transition_timeout_s,
                                         on_sequence)
    except BaseException:
        _end(procs)
        raise
    senders = _reports(procs, answer_timeout_s)
    _drain_statuses(client)
    return StormReport(sequences, transitions, tuple(failed), tuple(senders),
                       time.monotonic() - t0)


__all__ = ["SenderReport", "StormError", "StormReport", "lifecycle_storm", "run_sender"]


if __name__ == "__main__":
    raise SystemExit(main())
