"""The planning loop: choose iterations, sample, check classically, retry.

Every measured sequence is checked against the lattice (not trusted from the
circuit). An attempt succeeds when at least one sampled sequence is a valid
goal-reaching trajectory; the cheapest such one (ties: most frequent) is the
result.

Policies:

- ``fixed`` / ``schedule`` / ``optimal``: ``shots`` measurements per attempt
  after a known number of iterations, up to ``max_attempts`` attempts
  (``optimal`` takes M from classical enumeration, and says so);
- ``bbht``: Boyer, Brassard, Hoyer and Tapp (1998), M unknown (:mod:`.bbht`);
  after its success, ``candidate_shots - 1`` more measurements at the same t
  add candidates (for the whole-map segments);
- ``counting``: quantum counting estimates M, then single measurements after
  T(M~) iterations (BBHT if they all fail);
- ``adaptive``: Grover adaptive search, BBHT on oracles that mark only
  trajectories cheaper than the best so far (cost plus the scenario's
  terminal cost of the end, when it has one).

Before anything runs, the backend's resource estimate is checked against
``max_memory_mb`` and, where the iterations are known in advance, the time
limit (:func:`~qlattice_planner.backends.budgeted_backend`, which is also
where ``auto`` may fall back to the emulator).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from functools import partial

import numpy as np

from ..backends import (
    Backend,
    BudgetError,
    Counts,
    QubitBudgetError,
    ResourceEstimate,
    budgeted_backend,
    check_budget,
    make_backend,
    typed_memory_failures,
)
from ..classical import enumerate_sequences, unpack_codes
from ..lattice import Trajectory
from ..params import IterationPolicy
from ..quantum.counting import CountingResult, default_counting_qubits
from ..results import Accounting, ErrorCode, Limit, PlanningError
from ..scenario import Scenario
from .bbht import BBHT_MISS_PROBABILITY, optimal_iterations, run_bbht
from .config import PlannerConfig
from .result import PlanResult, Sample

#: Costs closer than this are equal (float sums of primitive costs).
_COST_EPS = 1e-9


def check_counts(scenario: Scenario, counts: Counts) -> tuple[list[Sample], Trajectory | None, int]:
    """Classical check of every distinct measured sequence.

    Returns the samples (most frequent first), the best valid trajectory
    (cheapest by :meth:`Scenario.total_cost`, i.e. with the scenario's terminal
    cost, then most frequent) and the number of valid shots.
    """
    m, d = scenario.bits_per_step, scenario.depth
    samples, best, best_key, valid_shots = [], None, None, 0
    for idx, count in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])):
        codes = tuple(unpack_codes(idx, m, d))
        traj = scenario.follow(codes)
        ok = traj is not None and bool(
            scenario.goal_mask[scenario.lattice.index(traj.configurations[-1])])
        samples.append(Sample(codes, int(count), ok))
        if ok and traj is not None:
            valid_shots += count
            key = (scenario.total_cost(traj), -count)
            if best_key is None or key < best_key:
                best, best_key = traj, key
    return samples, best, valid_shots


def planned_iterations(config: PlannerConfig, space: int, num_solutions: int | None) -> int | None:
    """Iterations a policy simulates, when known before it runs (None for bbht/adaptive):
    a schedule may re-run to twice its largest t, counting applies G 2**c - 1 times."""
    policy = config.policy
    if policy is IterationPolicy.FIXED:
        return config.iterations
    if policy is IterationPolicy.SCHEDULE:
        return 2 * max(config.schedule)
    if policy is IterationPolicy.OPTIMAL:
        return optimal_iterations(num_solutions or 0, space)
    if policy is IterationPolicy.COUNTING:
        return (1 << (config.counting_qubits or default_counting_qubits(space))) - 1
    return None


class _StopError(PlanningError):
    """The request was canceled or its time limit passed between two attempts."""


class _Search:
    """One request's state while its policy runs: the attempts made and their tally."""

    def __init__(self, scenario: Scenario, config: PlannerConfig, backend: Backend,
                 deadline: float | None, timeout_s: float | None,
                 should_cancel: Callable[[], bool] | None, count_cx: bool = True) -> None:
        self.scenario, self.config, self.backend = scenario, config, backend
        self.count_cx = count_cx
        self.deadline, self.timeout_s, self.should_cancel = deadline, timeout_s, should_cancel
        self.rng = np.random.default_rng(config.seed)
        self.space = scenario.search_space
        self.code = ErrorCode.NO_VALID_PATH
        self.limit: Limit | None = None
        self.message = ""
        self.iterations: list[int] = []
        self.oracle_calls = self.shots = 0
        self.samples: list[Sample] = []
        self.valid_shots = 0
        self.trajectory: Trajectory | None = None
        self.circuit_qubits = backend.circuit_qubits
        self.simulated_qubits = backend.simulated_qubits
        self.cost_history: list[float] = []
        self.counting: CountingResult | None = None
        self.no_path = f"no valid trajectory within depth {scenario.depth}"
        #: Every backend that ran (the cost-bounded ones of adaptive too), with its
        #: simulated iterations before this request.
        self.runners: list[tuple[Backend, int]] = [(backend, backend.simulated_iterations)]

    def runner(self, backend: Backend) -> Backend:
        """Remember a backend this request runs besides its own (cost-bounded oracles)."""
        self.runners.append((backend, backend.simulated_iterations))
        return backend

    @property
    def simulated_iterations(self) -> int:
        """Grover iterations the simulators ran for this request."""
        return sum(b.simulated_iterations - before for b, before in self.runners)

    def check_stop(self) -> None:
        if self.should_cancel is not None and self.should_cancel():
            raise _StopError(ErrorCode.CANCELED, "request superseded or canceled")
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise _StopError(ErrorCode.TIMEOUT, f"planning exceeded {self.timeout_s:.3g} s",
                             Limit.TIME)

    def record(self, iterations: int, shots: int, runs: int = 1) -> None:
        """``runs`` circuit executions of ``shots`` measurements after ``iterations``."""
        self.iterations.extend([iterations] * runs)
        self.oracle_calls += iterations * shots * runs
        self.shots += shots * runs

    def attempt(self, iterations: int, shots: int, runner: Backend | None = None,
                cost_below: float | None = None) -> bool:
        """One circuit run of ``shots`` measurements; True when it measured a valid
        trajectory (cheaper than ``cost_below`` when given). The best so far is kept."""
        self.check_stop()
        seed = int(self.rng.integers(0, 2**31 - 1))
        counts = (runner or self.backend).sample(iterations, shots, seed)
        samples, best, valid = check_counts(self.scenario, counts)
        self.record(iterations, shots)
        self.samples, self.valid_shots = samples, valid
        if best is None or (cost_below is not None
                            and self.scenario.total_cost(best) >= cost_below - _COST_EPS):
            return False
        self.trajectory = best
        self.code = ErrorCode.NONE
        return True

    def bbht(self, attempt: Callable[[int, int], bool] | None = None) -> bool:
        return run_bbht(attempt or self.attempt, self.rng, self.space, self.config.bbht_lambda)

    def bbht_miss(self) -> str:
        return (f"{self.no_path}: BBHT found none in {self.oracle_calls} oracle calls; were "
                f"there one, the chance of missing it is below {BBHT_MISS_PROBABILITY:g}")

    def more_candidates(self, shots: int) -> None:
        """After BBHT's success at t iterations, ``shots`` more runs of the same circuit,
        one measurement each: more candidates to choose from. Accounted as BBHT's own
        attempts are (one shot, t oracle calls each); drawn with a generator of the
        request's seed."""
        t = self.iterations[-1]
        seed = int(np.random.default_rng(self.config.seed).integers(0, 2**31 - 1))
        more, _, _ = check_counts(self.scenario, self.backend.sample(t, shots, seed))
        self.samples = self.samples + more
        self.record(t, 1, runs=shots)

    def oracle_cx(self) -> int | None:
        """CX of the widest oracle a backend of this request built (None: none built, as
        on the ``ideal`` emulation). Counted from the built circuit transpiled as every
        count is (cx + u, level 1)."""
        oracles = [b.oracle for b, _ in self.runners if b.oracle is not None]
        if not oracles or not self.count_cx:
            return None
        from ..quantum.resources import oracle_cx  # Qiskit: only where a circuit was built
        return max(oracle_cx(o) for o in oracles)

    def result(self, num_solutions: int | None, classical: list[str],
               estimate: ResourceEstimate | None, t0: float) -> PlanResult:
        b = self.backend
        accounting = Accounting.of_run(
            b.fidelity, self.oracle_calls, backends=(b.name,),
            circuit_qubits=self.circuit_qubits, simulated_qubits=self.simulated_qubits,
            search_space=self.space, simulated_iterations=self.simulated_iterations,
            attempts=len(self.iterations), shots=self.shots,
            iterations_used=tuple(self.iterations),
            classical_inputs=tuple(classical + b.classical_inputs),
            simulation_time_s=time.perf_counter() - t0, oracle_cx=self.oracle_cx())
        return PlanResult(
            self.code, accounting, self.config.policy.value, num_solutions, limit=self.limit,
            backend_requested=b.requested or b.name, backend_reason=b.reason,
            simulation=b.description, estimate=estimate, valid_shots=self.valid_shots,
            samples=tuple(self.samples), trajectory=self.trajectory,
            planning_time_s=accounting.simulation_time_s, message=self.message,
            cost_history=tuple(self.cost_history), counting=self.counting, noise=b.noise,
            class_names=self.scenario.json_class_names)


def _run_policy(search: _Search, num_solutions: int | None, candidate_shots: int) -> None:
    """Run the request's iteration policy; raises _StopError on cancel or timeout."""
    policy = search.config.policy
    if policy is IterationPolicy.OPTIMAL and num_solutions == 0:
        search.message = search.no_path + " (classical enumeration found none, nothing was run)"
    elif policy in (IterationPolicy.BBHT, IterationPolicy.ADAPTIVE):
        _bbht(search, candidate_shots)
    elif policy is IterationPolicy.COUNTING:
        _count_then_search(search)
    else:
        _known_iterations(search, num_solutions)


def _known_iterations(search: _Search, num_solutions: int | None) -> None:
    """fixed, schedule and optimal: ``shots`` per attempt, up to ``max_attempts``."""
    config, policy = search.config, search.config.policy
    for i in range(config.max_attempts):
        if policy is IterationPolicy.SCHEDULE:
            if i >= len(config.schedule):
                break
            t = config.schedule[i]
        elif policy is IterationPolicy.OPTIMAL:
            t = optimal_iterations(num_solutions or 0, search.space)
        else:
            t = config.iterations
        if search.attempt(t, config.shots):
            return
    search.message = (f"no valid sequence measured in {len(search.iterations)} attempts"
                      + ("" if num_solutions else
                         f"; none may exist within depth {search.scenario.depth}"))


def _bbht(search: _Search, candidate_shots: int) -> None:
    if not search.bbht():
        search.message = search.bbht_miss()
    elif search.config.policy is IterationPolicy.ADAPTIVE:
        _improve(search)
    elif candidate_shots > 1:
        search.more_candidates(candidate_shots - 1)


def _count_then_search(search: _Search) -> None:
    """Quantum counting for M~, then single measurements after T(M~) iterations."""
    search.check_stop()
    config, backend, space = search.config, search.backend, search.space
    c = config.counting_qubits or default_counting_qubits(space)
    run = backend.count(c, int(search.rng.integers(0, 2**31 - 1)))
    search.counting = run
    search.oracle_calls += run.oracle_calls
    search.shots += 1
    search.circuit_qubits = max(search.circuit_qubits, run.circuit_qubits)
    if backend.fidelity.value == "gate-level":
        search.simulated_qubits = max(search.simulated_qubits, run.circuit_qubits)
    if run.outcome == 0:
        search.message = (f"{search.no_path}: quantum counting estimated M = 0 "
                          f"({c} phase bits, {run.oracle_calls} oracle calls)")
        return
    t = optimal_iterations(max(1.0, run.estimate), space)
    for _ in range(config.max_attempts):
        if search.attempt(t, 1):
            search.message = (f"quantum counting estimated M ~ {run.estimate:.3g} "
                              f"(+- {run.precision:.2g}: {run.confidence:.0%} interval "
                              f"[{run.interval_low}, {run.interval_high}]); T = {t}")
            return
    if not search.bbht():
        search.message = search.bbht_miss()
        return
    search.message = (f"quantum counting estimated M ~ {run.estimate:.3g}, but "
                      f"{config.max_attempts} attempts at T = {t} failed; BBHT found one")


def _improve(search: _Search) -> None:
    """Grover adaptive search: mark only trajectories cheaper than the best so far,
    search again with BBHT, and stop when no cheaper one turns up within its bound.

    "Cheaper" compares cost + the scenario's terminal cost of the end
    (:meth:`Scenario.total_cost`); ``cost_history`` lists those totals."""
    scenario, config = search.scenario, search.config
    assert search.trajectory is not None
    search.cost_history = [scenario.total_cost(search.trajectory)]
    while True:
        bound = search.cost_history[-1]
        try:
            runner = search.runner(search.backend.with_cost_bound(bound))
            if runner.circuit_qubits > config.max_qubits:
                raise QubitBudgetError(runner.circuit_qubits, config.max_qubits,
                                       "cost-bounded oracle")
            check_budget(runner, config.limits, None, None)
        except BudgetError as exc:
            search.message = f"stopped improving: {exc}"
            return
        search.circuit_qubits = max(search.circuit_qubits, runner.circuit_qubits)
        search.simulated_qubits = max(search.simulated_qubits, runner.simulated_qubits)
        if not search.bbht(partial(search.attempt, runner=runner, cost_below=bound)):
            search.message = (f"no trajectory cheaper than {bound:.6g} found within the BBHT "
                              f"bound: optimal with high probability")
            return
        assert search.trajectory is not None
        search.cost_history.append(scenario.total_cost(search.trajectory))


def plan(scenario: Scenario, config: PlannerConfig | None = None,
         backend: Backend | None = None, timeout_s: float | None = None,
         should_cancel: Callable[[], bool] | None = None,
         candidate_shots: int = 1, count_cx: bool = True) -> PlanResult:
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
        Wall-clock budget; runs whose estimated time exceeds it are refused
        before they start, and it is checked between attempts.
    should_cancel : callable, optional
        Polled between attempts; True aborts with status CANCELED.
    candidate_shots : int
        With ``bbht``: measurements at the iteration count where BBHT succeeded,
        its own one included (more candidates for the caller to choose from,
        all in ``samples``).
    count_cx : bool
        Count the built oracle's CX (a transpile to cx + u: 15-50 ms per oracle, 1.4 s the
        first time in a process); False: ``oracle_cx`` is None, "not counted" (the map
        planner's segments, where a count per segment made gate-level plans 7x slower).

    Raises
    ------
    BudgetError
        The circuit is wider than ``max_qubits``, or the estimate exceeds
        ``max_memory_mb`` or the time limit (nothing was run).
    """
    t0 = time.perf_counter()
    config = config or PlannerConfig()
    deadline = None if timeout_s is None else t0 + timeout_s
    backend = backend or make_backend(config.backend, scenario, config.limits)
    if backend.circuit_qubits > config.max_qubits:
        raise QubitBudgetError(backend.circuit_qubits, config.max_qubits)
    policy, space = config.policy, scenario.search_space
    num_solutions = None
    classical: list[str] = []
    if policy is IterationPolicy.OPTIMAL:
        num_solutions = enumerate_sequences(scenario).num_solutions
        classical.append(f"M = {num_solutions} from classical enumeration of all {space} "
                         f"sequences, which sets T = {optimal_iterations(num_solutions, space)}")
    counting = (config.counting_qubits or default_counting_qubits(space)
                if policy is IterationPolicy.COUNTING else None)
    backend, estimate = budgeted_backend(backend, config.limits,
                                         planned_iterations(config, space, num_solutions),
                                         timeout_s, counting)
    search = _Search(scenario, config, backend, deadline, timeout_s, should_cancel, count_cx)
    try:
        with typed_memory_failures():
            _run_policy(search, num_solutions, candidate_shots)
    except _StopError as stop:
        search.code, search.message, search.limit = stop.code, stop.message, stop.limit
    return search.result(num_solutions, classical, estimate, t0)
