"""The oracle's plan and register layout, known before any gate is synthesised.

The plan walks the states reachable from the start by valid prefixes, gives a
flag to every step 0..d-2 whose primitive can be invalid there, and decides
how P updates the state register at each middle step.

**In-place P (middle steps 1..d-2).** The register ``(conf, p_k)`` is turned
into ``(next, g)`` one changing bit at a time, each bit flipped by an ESOP of
all the other bits of the register; that is reversible when every
intermediate value is still distinct over the valid (state, code) samples.
g is the code itself unless two valid prefixes merge (same code, same next
state from different states): then the merged samples get other code values,
distinct per next state, so the update stays injective
(:func:`_relabelled_codes`). ``p_k`` is not read after P_k and the uncompute
restores it. The bit order is searched by :mod:`.order`. When no order turns
up within its budgets, or more than 2^m samples land on one next state, the
next state is computed into a fresh register ``conf{k+1}`` (out of place).
:func:`oracle_layout` applies the same rule without synthesising anything, so
it gives the layout that :func:`.builder.build_oracle` builds on.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from ...scenario import Scenario
from .machine import StateMachine, oracle_machine, reachable
from .order import feasible_orders


class UpdateKind(Enum):
    """How P of a middle step updates the state register."""

    #: conf <- next in place; the code register is only read.
    IN_PLACE = "in-place"
    #: (conf, p_k) <- (next, relabelled code) in place: some valid prefixes merge.
    IN_PLACE_CODE = "in-place+code"
    #: next computed into a fresh register conf{k+1}.
    OUT_OF_PLACE = "out-of-place"


@dataclass(frozen=True)
class OracleLayout:
    """Qubit indices of the oracle's registers, known before any gate is synthesised.

    Attributes
    ----------
    prim : tuple of tuple of int
        ``prim[k]``: the m qubits of step k's code (bit i = qubit ``prim[k][i]``).
    conf_registers : tuple of tuple of int
        ``conf``, then one ``conf{k+1}`` per out-of-place middle step k (none
        on a lattice of a single configuration).
    state_qubits : tuple of tuple of int
        ``state_qubits[k]``: the register that holds the state before step k
        (empty for step 0, whose state, the start, is classical).
    flags : tuple of int
        Flag qubits, one per entry of ``flag_steps``.
    flag_steps : tuple of int
        Steps (0..d-2) whose primitive can be invalid at a reachable state.
    phase : int
        The phase-kickback qubit.
    updates : tuple of UpdateKind
        The P update of each middle step 1..d-2.
    registers : tuple of (str, tuple of int)
        Named registers in allocation order (empty ones left out).
    num_qubits : int
    """

    prim: tuple[tuple[int, ...], ...]
    conf_registers: tuple[tuple[int, ...], ...]
    state_qubits: tuple[tuple[int, ...], ...]
    flags: tuple[int, ...]
    flag_steps: tuple[int, ...]
    phase: int
    updates: tuple[UpdateKind, ...]
    registers: tuple[tuple[str, tuple[int, ...]], ...]
    num_qubits: int

    @property
    def prim_qubits(self) -> list[int]:
        return [q for reg in self.prim for q in reg]


@dataclass(frozen=True, eq=False)
class StepUpdate:
    """P of one middle step: register values before/after per valid sample, and bit orders.

    ``word`` and ``target`` are values of the (conf, p_k) register, conf in the
    low bits; ``orders`` lists feasible in-place bit orders (empty when out of place).
    """

    kind: UpdateKind
    word: np.ndarray
    target: np.ndarray
    orders: tuple[tuple[int, ...], ...]


@dataclass(frozen=True, eq=False)
class OraclePlan:
    """Everything the layout depends on: reachable states, flags, updates."""

    machine: StateMachine
    reach: tuple[np.ndarray, ...]
    flag_steps: tuple[int, ...]
    updates: tuple[StepUpdate, ...]


def _relabelled_codes(next_enc: np.ndarray, codes: np.ndarray, m: int) -> np.ndarray | None:
    """Code values g that make (next, g) distinct over the samples, or None if impossible.

    A sample keeps its code unless an earlier sample with the same next state
    has it; then it takes the smallest value in 0..2^m-1 not yet used for that
    next state. None when more than 2^m samples share a next state.
    """
    g = codes.copy()
    used: dict[int, set[int]] = {}
    clashes = []
    for i, (n, c) in enumerate(zip(next_enc.tolist(), codes.tolist())):
        taken = used.setdefault(n, set())
        if c in taken:
            clashes.append(i)
        else:
            taken.add(c)
    for i in clashes:
        taken = used[int(next_enc[i])]
        free = next((v for v in range(1 << m) if v not in taken), None)
        if free is None:
            return None
        taken.add(free)
        g[i] = free
    return g


def _plan_update(machine: StateMachine, states: np.ndarray, m: int,
                 max_orders: int) -> StepUpdate:
    """Decide how P updates the register at a middle step (the rule of the module doc)."""
    cb = machine.bits
    n_codes = machine.valid.shape[0]
    valid = machine.valid[:, states]
    enc = machine.encoding[states]
    codes = np.broadcast_to(np.arange(n_codes, dtype=np.int64)[:, None], valid.shape)[valid]
    cur = np.broadcast_to(enc[None, :], valid.shape)[valid]
    nxt = machine.encoding[machine.next[:, states][valid]]
    word = cur | (codes << cb)
    g = _relabelled_codes(nxt, codes, m)
    if g is not None:
        target = nxt | (g << cb)
        orders = feasible_orders(word, target, max_orders)
        if orders:
            kind = UpdateKind.IN_PLACE if np.array_equal(g, codes) else UpdateKind.IN_PLACE_CODE
            return StepUpdate(kind, word, target, tuple(orders))
    return StepUpdate(UpdateKind.OUT_OF_PLACE, word, nxt | (codes << cb), ())


def plan_oracle(scenario: Scenario, machine: StateMachine, max_orders: int) -> OraclePlan:
    """Reachable states, flag steps and the P update of every middle step.

    An in-place update keeps up to ``max_orders`` feasible bit orders: the
    builder costs several, :func:`oracle_layout` needs only to know one exists.
    """
    d, m = scenario.depth, scenario.bits_per_step
    reach = reachable(machine, d)
    flag_steps = tuple(k for k in range(d - 1) if (~machine.valid[:, reach[k]]).any())
    updates = tuple(_plan_update(machine, reach[k], m, max_orders) for k in range(1, d - 1))
    return OraclePlan(machine, reach, flag_steps, updates)


def allocate(plan: OraclePlan, depth: int, m: int) -> OracleLayout:
    """Qubits in the order p0..p{d-1}, conf, flag, phase, then conf{k+1} per out-of-place step."""
    cb = plan.machine.bits
    registers: list[tuple[str, tuple[int, ...]]] = []
    top = 0

    def alloc(name: str, size: int) -> tuple[int, ...]:
        nonlocal top
        qubits = tuple(range(top, top + size))
        top += size
        if size:
            registers.append((name, qubits))
        return qubits

    prim = tuple(alloc(f"p{k}", m) for k in range(depth))
    conf = alloc("conf", cb) if depth >= 2 else ()
    flags = alloc("flag", len(plan.flag_steps))
    phase = alloc("phase", 1)[0]
    state: list[tuple[int, ...]] = [(), conf] if depth >= 2 else [()]
    for k, update in enumerate(plan.updates, start=1):
        out_of_place = update.kind is UpdateKind.OUT_OF_PLACE
        state.append(alloc(f"conf{k + 1}", cb) if out_of_place else state[-1])
    conf_regs = tuple(dict.fromkeys(r for r in state if r))
    return OracleLayout(prim=prim, conf_registers=conf_regs, state_qubits=tuple(state), flags=flags,
                        flag_steps=plan.flag_steps, phase=phase,
                        updates=tuple(u.kind for u in plan.updates),
                        registers=tuple(registers), num_qubits=top)


def oracle_layout(scenario: Scenario, cost_below: float | None = None) -> OracleLayout:
    """The register layout of :func:`.builder.build_oracle`'s oracle, without synthesising gates.

    It walks the reachable states, applies the flag rule and decides every
    middle step's update (the module doc's in-place rule, checked on the
    samples), so it costs a small part of a build; backends use it to report
    the gate-level width and to refuse over-wide problems early. The width is

        num_qubits = d*m                      (primitive registers p0..p{d-1})
                   + B * [d >= 2]             (conf: B = the configuration bits, plus
                                               budget class bits with ``cost_below``,
                                               that vary over the states it holds)
                   + B * #out-of-place steps  (conf{k+1} of middle steps 1..d-2)
                   + #flag steps              (steps 0..d-2 with an invalid code at
                                               a state reachable before them)
                   + 1                        (phase)

    and equals ``build_oracle(scenario, cost_below).num_qubits``.
    """
    plan = plan_oracle(scenario, oracle_machine(scenario, cost_below), max_orders=1)
    return allocate(plan, scenario.depth, scenario.bits_per_step)

