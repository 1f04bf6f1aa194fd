"""What a plan costs on a quantum computer: gate counts, and a fault-tolerant estimate.

For one scenario: the oracle's width and transpiled gates
(:func:`~qlattice_planner.quantum.resources.oracle_resources`), then, from the
resource estimator (:mod:`qlattice_planner.quantum.fault_tolerant`), the
physical cost of one oracle call, of one Grover iteration (oracle and
diffuser) and of the expected search: the expected oracle calls of BBHT (M
unknown, the planner's default) times one iteration. M for that expectation
is counted classically from the lattice tables (:func:`count_solutions`, a
dynamic program over the states, no enumeration of the N sequences), and the
result says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..planning.bbht import bbht_expected_calls, known_m_expected_calls
from ..quantum import fault_tolerant as ft
from ..quantum.grover import grover_iteration
from ..quantum.oracle import Oracle, build_oracle
from ..quantum.oracle.machine import oracle_machine
from ..quantum.resources import OracleResources, oracle_resources
from ..results import json_key, json_meta
from ..scenario import Scenario


def count_solutions(scenario: Scenario, cost_below: float | None = None) -> int:
    """M, the valid goal-reaching code sequences (cheaper than ``cost_below``), by
    counting valid prefixes per state step by step: states x codes x depth work."""
    machine = oracle_machine(scenario, cost_below)
    n_states = machine.valid.shape[1]
    ways = np.zeros(n_states, dtype=object)     # exact integers, whatever N
    ways[machine.start] = 1
    for _ in range(scenario.depth - 1):
        nxt = np.zeros(n_states, dtype=object)
        codes, states = np.nonzero(machine.valid)
        np.add.at(nxt, machine.next[codes, states], ways[states])
        ways = nxt
    return int(sum(int(w) * int(n) for w, n in zip(ways, machine.accept.sum(axis=0)) if w))


@dataclass(frozen=True)
class ExpectedCalls:
    """Expected oracle calls of a Grover search with M solutions among N.

    ``bbht``: BBHT with M unknown (exact expectation, planning.bbht);
    ``known_m``: T(M) iterations per attempt until one is valid; ``random``: N / M
    classical guesses. None where M = 0 (there is nothing to find).
    """

    search_space: int
    num_solutions: int
    bbht: float | None
    known_m: float | None
    random: float | None = field(metadata=json_key("random_sampling"))
    basis: str

    @staticmethod
    def of(num_solutions: int, space: int, basis: str) -> ExpectedCalls:
        if num_solutions <= 0:
            return ExpectedCalls(space, num_solutions, None, None, None, basis)
        return ExpectedCalls(space, num_solutions, bbht_expected_calls(num_solutions, space),
                             known_m_expected_calls(num_solutions, space),
                             space / num_solutions, basis)


@dataclass(frozen=True)
class FaultTolerantCost:
    """The estimator's figures for one call, one iteration and the expected search."""

    assumptions: ft.Assumptions
    oracle_call: ft.FaultTolerantEstimate
    iteration: ft.FaultTolerantEstimate
    search: ft.FaultTolerantEstimate | None
    search_calls: int | None = field(metadata=json_key("search_oracle_calls"))


@dataclass(frozen=True)
class PlanCost:
    """What a plan of one scenario costs: the gate-level circuit, the expected calls
    and, when the estimator is installed, the fault-tolerant estimate."""

    resources: OracleResources = field(metadata=json_meta(flatten=True))
    calls: ExpectedCalls = field(metadata=json_key("expected_oracle_calls"))
    fault_tolerant: FaultTolerantCost | None
    fault_tolerant_note: str


def fault_tolerant_cost(oracle: Oracle, calls: ExpectedCalls,
                        assumptions: ft.Assumptions) -> FaultTolerantCost:
    """One oracle call, one Grover iteration, and BBHT's expected calls of iterations
    (rounded up) run one after the other. Raises EstimatorUnavailableError without the
    estimator."""
    call = ft.estimate_circuit(oracle.circuit(), assumptions, "one oracle call")
    iteration = ft.estimate_circuit(grover_iteration(oracle), assumptions,
                                    "one Grover iteration (oracle and diffuser)")
    search = None
    k = None
    if calls.bbht is not None:
        k = max(1, math.ceil(calls.bbht))
        search = ft.estimate_repeated(iteration.counts, k, assumptions,
                                      f"expected BBHT search: {k} Grover iterations")
    return FaultTolerantCost(assumptions, call, iteration, search, k)


def plan_cost(scenario: Scenario, assumptions: ft.Assumptions | None = None,
              oracle: Oracle | None = None, fault_tolerant: bool = True) -> PlanCost:
    """The gate counts, the expected calls and (if installed and asked for) the
    fault-tolerant estimate of planning ``scenario``."""
    oracle = oracle or build_oracle(scenario)
    m = count_solutions(scenario)
    calls = ExpectedCalls.of(m, scenario.search_space,
                             f"M = {m} counted classically from the lattice tables (valid "
                             "prefixes per state), to size the search only")
    cost = None
    if not fault_tolerant:
        note = "not estimated (asked not to)"
    elif not ft.available():
        note = ("not estimated: the resource estimator is not installed (pip install "
                "'qlattice_planner[ft]')")
    else:
        cost = fault_tolerant_cost(oracle, calls, assumptions or ft.Assumptions())
        note = f"Microsoft's resource estimator ({ft.estimator_version()}), offline"
    return PlanCost(oracle_resources(scenario, oracle), calls, cost, note)
