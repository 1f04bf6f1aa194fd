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

from ..backends import Backend, Counts, QubitBudgetError, make_backend
from ..classical import enumerate_sequences, unpack_codes
from ..lattice import Trajectory
from ..scenario import Scenario
from .config import IterationPolicy, PlannerConfig


#: Costs closer than this are equal (float sums of primitive costs).
_COST_EPS = 1e-9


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
    cost_history: list[float] = field(default_factory=list)
    #: Class names for JSON output (see ``Scenario.json_class_names``).
    class_names: tuple = ()

    def to_dict(self) -> dict:
        traj = None
        if self.trajectory is not None:
            traj = {"primitives": list(self.trajectory.codes),
                    "configurations": self.trajectory.as_lists(self.class_names or None),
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
            "cost_history": self.cost_history,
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


class _StopError(Exception):
    def __init__(self, status: PlanStatus, message: str) -> None:
        self.status = status
        self.message = message


def plan(scenario: Scenario, config: PlannerConfig | None = None,
         backend: Backend | None = None, timeout_s: float | None = None,
         should_cancel: Callable[[], bool] | None = None) -> PlanResult:
    """Plan a trajectory by Grover search.

    Parameters
    ----------
    scenario : Scenario
    config : PlannerConfig, optional
        Default: ``PlannerConfig()`` (the defaults of config/planner.yaml).
    backend : Backend, optional
        A ready backend (e.g. wrapping a Qiskit BackendV2); default: built
        from ``config.backend``.
    timeout_s : float, optional
        Wall-clock budget; checked between attempts.
    should_cancel : callable, optional
        Polled between attempts; True aborts with status CANCELED.
    """
    t0 = time.perf_counter()
    config = config or PlannerConfig()
    deadline = None if timeout_s is None else t0 + timeout_s
    backend = backend or make_backend(config.backend, scenario, config)
    policy = config.policy
    space = scenario.search_space
    num_solutions = None
    if policy is IterationPolicy.OPTIMAL:
        num_solutions = enumerate_sequences(scenario).num_solutions
    result = PlanResult(PlanStatus.NO_VALID_PATH, backend.name, backend.qubits, space,
                        num_solutions, policy.value, class_names=scenario.json_class_names)
    rng = np.random.default_rng(config.seed)

    def attempt(iterations: int, runner: Backend = backend, cost_below: float | None = None) -> bool:
        """One circuit run; True when it measured a valid trajectory (cheaper than
        ``cost_below`` when given). The best trajectory so far is kept."""
        if should_cancel is not None and should_cancel():
            raise _StopError(PlanStatus.CANCELED, "request superseded or canceled")
        if deadline is not None and time.perf_counter() > deadline:
            raise _StopError(PlanStatus.TIMEOUT, f"planning exceeded {timeout_s:.3g} s")
        seed = int(rng.integers(0, 2**31 - 1))
        counts = runner.sample(iterations, config.shots, seed)
        samples, best, valid = check_counts(scenario, counts)
        result.attempts += 1
        result.iterations_used.append(iterations)
        result.oracle_calls += iterations * config.shots
        result.shots += config.shots
        result.samples, result.valid_shots = samples, valid
        if best is None or (cost_below is not None and best.cost >= cost_below - _COST_EPS):
            return False
        result.trajectory = best
        result.status = PlanStatus.FOUND
        return True

    def bbht(run) -> bool:
        return _run_bbht(run, rng, space, config.bbht_lambda)

    no_path = f"no valid trajectory within depth {scenario.depth}"
    try:
        if policy is IterationPolicy.OPTIMAL and num_solutions == 0:
            result.message = no_path
        elif policy in (IterationPolicy.BBHT, IterationPolicy.ADAPTIVE):
            if not bbht(attempt):
                result.message = f"{no_path} (BBHT bound of {bbht_bound(space)} iterations reached)"
            elif policy is IterationPolicy.ADAPTIVE:
                _improve(scenario, config, backend, result, bbht, attempt)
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
    except _StopError as stop:
        result.status, result.message = stop.status, stop.message
    result.planning_time_s = time.perf_counter() - t0
    return result


def _run_bbht(attempt, rng: np.random.Generator, space: int, lam: float) -> bool:
    """Boyer-Brassard-Hoyer-Tapp: t uniform in [0, m), m grows by lambda up to sqrt(N).

    Returns False once the total iterations pass :func:`bbht_bound`.
    """
    m_range = 1.0
    bound = bbht_bound(space)
    used = 0
    while used <= bound:
        t = int(rng.integers(0, max(1, int(math.ceil(m_range)))))
        if attempt(t):
            return True
        used += max(t, 1)
        m_range = min(lam * m_range, math.sqrt(space))
    return False


def _improve(scenario: Scenario, config: PlannerConfig, backend: Backend, result: PlanResult,
             bbht, attempt) -> None:
    """Grover adaptive search: mark only trajectories cheaper than the best so far,
    search again with BBHT, and stop when no cheaper one turns up within its bound."""
    result.cost_history = [result.trajectory.cost]
    while True:
        bound = result.trajectory.cost
        try:
            runner = backend.with_cost_bound(bound)
        except QubitBudgetError as exc:
            result.message = f"stopped improving: cost-bounded oracle {exc}"
            return
        if runner.qubits > config.max_qubits:
            result.message = (f"stopped improving: cost-bounded oracle needs {runner.qubits} "
                              f"qubits, more than max_qubits = {config.max_qubits}")
            return
        result.qubits = max(result.qubits, runner.qubits)
        if not bbht(lambda t, runner=runner, bound=bound: attempt(t, runner, bound)):
            result.message = (f"no trajectory cheaper than {bound:.6g} found within the BBHT "
                              f"bound: optimal with high probability")
            return
        result.cost_history.append(result.trajectory.cost)
