"""The planning loop: choose iterations, sample, check classically, retry.

Every measured sequence is checked against the lattice (not trusted from the
circuit). An attempt succeeds when at least one sampled sequence is a valid
goal-reaching trajectory; the cheapest such one (ties: most frequent) is the
result. Otherwise the next attempt runs, up to ``max_attempts`` (BBHT has its
own oracle-call bound instead).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from enum import Enum
from typing import Callable

import numpy as np

from ..backends import Backend, Counts, make_backend
from ..classical import enumerate_sequences, unpack_codes
from ..lattice import Trajectory
from ..scenario import Scenario
from .config import IterationPolicy, PlannerConfig


class PlanStatus(str, Enum):
    FOUND = "FOUND"
    NO_VALID_PATH = "NO_VALID_PATH"
    TIMEOUT = "TIMEOUT"
    CANCELED = "CANCELED"


@dataclass(frozen=True)
class Sample:
    """One distinct measured sequence of the final attempt."""

    codes: tuple[int, ...]
    count: int
    valid: bool


@dataclass
class PlanResult:
    """Outcome of :func:`plan`; ``to_dict`` gives the CLI's JSON object."""

    status: PlanStatus
    backend: str
    qubits: int
    search_space: int
    num_solutions: int | None
    policy: str
    iterations_used: list[int] = field(default_factory=list)
    oracle_calls: int = 0
    attempts: int = 0
    shots: int = 0
    valid_shots: int = 0
    samples: list[Sample] = field(default_factory=list)
    trajectory: Trajectory | None = None
    planning_time_s: float = 0.0
    message: str = ""

    def to_dict(self) -> dict:
        traj = None
        if self.trajectory is not None:
            traj = {"primitives": list(self.trajectory.codes),
                    "configurations": self.trajectory.as_lists(),
                    "cost": self.trajectory.cost}
        return {
            "status": self.status.value, "backend": self.backend, "qubits": self.qubits,
            "search_space": self.search_space, "num_solutions": self.num_solutions,
            "policy": self.policy, "iterations_used": self.iterations_used,
            "oracle_calls": self.oracle_calls, "attempts": self.attempts, "shots": self.shots,
            "valid_shots": self.valid_shots,
            "samples": [{"primitives": list(s.codes), "count": s.count, "valid": s.valid}
                        for s in self.samples],
            "trajectory": traj, "planning_time_s": self.planning_time_s, "message": self.message,
        }


def optimal_iterations(num_marked: int, space: int) -> int:
    """T = floor(pi / (4 asin(sqrt(M/N)))); 0 when nothing or everything is marked."""
    if num_marked <= 0 or num_marked >= space:
        return 0
    return int(math.floor(math.pi / (4.0 * math.asin(math.sqrt(num_marked / space)))))


def bbht_bound(space: int) -> int:
    """Total iterations (per shot) after which BBHT reports "no solution".

    BBHT's expected cost with lambda = 6/5 is at most 9/2 sqrt(N/M); twice the
    M = 1 figure makes a miss unlikely when a solution exists.
    """
    return int(math.ceil(9.0 * math.sqrt(space)))


def check_counts(scenario: Scenario, counts: Counts) -> tuple[list[Sample], Trajectory | None, int]:
    """Classical check of every distinct measured sequence.

    Returns the samples (most frequent first), the best valid trajectory
    (cheapest, then most frequent) and the number of valid shots.
    """
    m, d = scenario.bits_per_step, scenario.depth
    samples, best, best_key, valid_shots = [], None, None, 0
    for idx, count in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])):
        codes = tuple(unpack_codes(idx, m, d))
        traj = scenario.follow(codes)
        ok = traj is not None and bool(scenario.goal_mask[scenario.lattice.index(traj.configurations[-1])])
        samples.append(Sample(codes, int(count), ok))
        if ok:
            valid_shots += count
            key = (traj.cost, -count)
            if best_key is None or key < best_key:
                best, best_key = traj, key
    return samples, best, valid_shots


class _Stop(Exception):
    def __init__(self, status: PlanStatus, message: str) -> None:
        self.status = status
        self.message = message


def plan(scenario: Scenario, config: PlannerConfig = PlannerConfig(),
         backend: Backend | None = None, timeout_s: float | None = None,
         should_cancel: Callable[[], bool] | None = None) -> PlanResult:
    """Plan a trajectory by Grover search.

    Parameters
    ----------
    scenario : Scenario
    config : PlannerConfig
    backend : Backend, optional
        A ready backend (e.g. wrapping a Qiskit BackendV2); default: built
        from ``config.backend``.
    timeout_s : float, optional
        Wall-clock budget; checked between attempts.
    should_cancel : callable, optional
        Polled between attempts; True aborts with status CANCELED.
    """
    t0 = time.perf_counter()
    deadline = None if timeout_s is None else t0 + timeout_s
    backend = backend or make_backend(config.backend, scenario, config)
    policy = config.policy
    space = scenario.search_space
    num_solutions = None
    if policy is IterationPolicy.OPTIMAL:
        num_solutions = enumerate_sequences(scenario).num_solutions
    result = PlanResult(PlanStatus.NO_VALID_PATH, backend.name, backend.qubits, space,
                        num_solutions, policy.value)
    rng = np.random.default_rng(config.seed)

    def attempt(iterations: int) -> bool:
        if should_cancel is not None and should_cancel():
            raise _Stop(PlanStatus.CANCELED, "request superseded or canceled")
        if deadline is not None and time.perf_counter() > deadline:
            raise _Stop(PlanStatus.TIMEOUT, f"planning exceeded {timeout_s:.3g} s")
        seed = int(rng.integers(0, 2**31 - 1))
        counts = backend.sample(iterations, config.shots, seed)
        samples, best, valid = check_counts(scenario, counts)
        result.attempts += 1
        result.iterations_used.append(iterations)
        result.oracle_calls += iterations * config.shots
        result.shots += config.shots
        result.samples, result.valid_shots = samples, valid
        if best is not None:
            result.trajectory = best
            result.status = PlanStatus.FOUND
            return True
        return False

    try:
        if policy is IterationPolicy.OPTIMAL and num_solutions == 0:
            result.message = f"no valid trajectory within depth {scenario.depth}"
        elif policy is IterationPolicy.BBHT:
            _run_bbht(attempt, rng, space, config.bbht_lambda, result, scenario.depth)
        else:
            for i in range(config.max_attempts):
                if policy is IterationPolicy.SCHEDULE:
                    if i >= len(config.schedule):
                        break
                    t = config.schedule[i]
                elif policy is IterationPolicy.OPTIMAL:
                    t = optimal_iterations(num_solutions, space)
                else:
                    t = config.iterations
                if attempt(t):
                    break
            if result.status is not PlanStatus.FOUND:
                result.message = (f"no valid sequence measured in {result.attempts} attempts"
                                  + ("" if num_solutions else
                                     f"; none may exist within depth {scenario.depth}"))
    except _Stop as stop:
        result.status, result.message = stop.status, stop.message
    result.planning_time_s = time.perf_counter() - t0
    return result


def _run_bbht(attempt, rng: np.random.Generator, space: int, lam: float,
              result: PlanResult, depth: int) -> None:
    """Boyer-Brassard-Hoyer-Tapp: t uniform in [0, m), m grows by lambda up to sqrt(N)."""
    m_range = 1.0
    bound = bbht_bound(space)
    used = 0
    while used <= bound:
        t = int(rng.integers(0, max(1, int(math.ceil(m_range)))))
        if attempt(t):
            return
        used += max(t, 1)
        m_range = min(lam * m_range, math.sqrt(space))
    result.message = (f"no valid trajectory within depth {depth} "
                      f"(BBHT bound of {bound} iterations reached)")
