"""The P/V/C oracle of lattice planning, generated from the lattice tables.

Registers (named in the circuit), allocated in this order:

- ``p{k}``   m qubits per step k: the primitive code of step k
- ``conf``   the configuration, bit-field encoded (x | y << bx | c << bx+by);
             updated in place step after step (``conf{k}`` extra registers
             appear only where an in-place update is impossible)
- ``flag``   one qubit per step 0..d-2 whose primitive can be invalid: set
             when that step's primitive is invalid (V)
- ``phase``  the qubit in |-> that takes the phase kickback

Per step: V (flag ^= primitive invalid here), then P (configuration ->
next configuration). The last step needs no P: C marks "last primitive
valid and lands in a goal, and no flag set" directly onto ``phase``. Then
everything is uncomputed in reverse.

Every operation is an ESOP of multi-controlled X gates synthesised from the
validity/transition tables. Only inputs that occur matter: configurations
reachable from the start by valid prefixes. Any other input is a don't-care,
because a sequence that reaches it has a flag set already (so it is never
marked) and the uncompute restores every qubit whatever the gates computed.
This keeps the oracle small; a new C_obs means new tables and new gates,
never a new design.

**In-place P (middle steps 1..d-2).** The register ``(conf, p_k)`` is turned
into ``(next, g)`` one changing bit at a time, each bit flipped by an ESOP of
all the other bits of the register; that is reversible when every
intermediate value is still distinct over the valid (state, code) samples.
g is the code itself unless two valid prefixes merge (same code, same next
state from different states): then the merged samples get other code values,
distinct per next state, so the update stays injective. ``p_k`` is not read
after P_k and the uncompute restores it. The bit order is searched depth
first, lowest bit first, with a budget of :data:`_ORDER_CHECKS` distinctness
tests per step (dead bit sets are remembered); if that finds none, a second
search of the same budget puts first the bit that settles the most pairwise
collision constraints still open (:func:`_collision_constraints`). The first
:data:`_ORDERS_COSTED` feasible orders are synthesised and the cheapest is
kept. When no order turns up within the budgets, or more than 2^m samples
land on one next state, the next state is computed into a fresh register
``conf{k+1}`` (out of place). :func:`oracle_layout` applies the same rule
without synthesising anything, so both give the same layout.

For Grover adaptive search (``cost_below``) the same builder walks states
that pair a configuration with a budget class of the cost spent so far
(:func:`cost_bounded_machine`); ``conf`` then holds both.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from dataclasses import dataclass, field, replace
from enum import Enum

import numpy as np
from qiskit import QuantumCircuit, QuantumRegister
from qiskit.circuit.library import MCXGate

from ..scenario import Scenario
from .boolean import Cube, esop_cost, synthesize_samples

#: Feasible bit orders whose ESOP cost is compared for an in-place P update.
_ORDERS_COSTED = 8
#: Distinctness tests (one per candidate set of updated bits) the order search
#: of one in-place update may run before it gives up and goes out of place.
_ORDER_CHECKS = 2048
#: Widest sample set whose pairwise collision constraints the order search computes.
_MAX_CONSTRAINT_SAMPLES = 8192
#: ESOP covers kept across builds (a receding-horizon plan builds one oracle per goal
#: set and segment; windows in open space repeat the same step functions). The
#: key is the whole truth table, so a hit is the cover a fresh synthesis would give.
_COVER_CACHE_SIZE = 50_000
_COVER_CACHE: OrderedDict = OrderedDict()


@dataclass(frozen=True)
class Gate:
    """X on ``target`` when every control qubit equals its bit of ``ctrl_state``."""

    controls: tuple[int, ...]
    ctrl_state: int
    target: int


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


@dataclass
class Oracle:
    """The oracle as a gate list plus its layout; ``circuit()`` gives Qiskit's form.

    ``build_time_s`` splits the build: ``states`` (the state machine from the
    tables), ``plan`` (reachable states, flags, update orders: what
    :func:`oracle_layout` does) and ``synthesis`` (the ESOPs and gates).
    """

    scenario: Scenario
    layout: OracleLayout
    compute: list[Gate]
    mark: list[Gate]
    build_time_s: dict[str, float] = field(default_factory=dict)

    @property
    def register_names(self) -> list[tuple[str, list[int]]]:
        return [(name, list(qubits)) for name, qubits in self.layout.registers]

    @property
    def gates(self) -> list[Gate]:
        return self.compute + self.mark + self.compute[::-1]

    @property
    def num_qubits(self) -> int:
        return self.layout.num_qubits

    def circuit(self) -> QuantumCircuit:
        """The oracle on named registers, with X/CX/CCX/MCX gates only."""
        regs = [QuantumRegister(len(qubits), name) for name, qubits in self.layout.registers]
        qc = QuantumCircuit(*regs, name="oracle")
        order = [q for _, qubits in self.layout.registers for q in qubits]
        position = {q: i for i, q in enumerate(order)}
        bits = qc.qubits
        gates: dict[tuple[int, int], MCXGate] = {}  # one shared (immutable) gate per kind
        for g in self.gates:
            target = bits[position[g.target]]
            if not g.controls:
                qc.x(target)
                continue
            kind = (len(g.controls), g.ctrl_state)
            if kind not in gates:
                gates[kind] = MCXGate(kind[0], ctrl_state=kind[1])
            controls = [bits[position[c]] for c in g.controls]
            qc.append(gates[kind], controls + [target], copy=False)
        return qc


def encode(scenario: Scenario, compact: np.ndarray) -> np.ndarray:
    """Compact configuration indices -> bit-field codes of the conf register."""
    lat = scenario.lattice
    compact = np.asarray(compact, dtype=np.int64)
    x = compact % lat.width
    rest = compact // lat.width
    y = rest % lat.height
    c = rest // lat.height
    return x | (y << lat.x_bits) | (c << (lat.x_bits + lat.y_bits))


@dataclass(frozen=True)
class StateMachine:
    """What the oracle walks: states, their register codes and per-code tables.

    For plain planning a state is a configuration. For Grover adaptive search
    (a cost bound) it is a configuration with the cost spent so far.

    Attributes
    ----------
    valid, next : ndarray, shape (num_codes, num_states)
        V and P over state ids.
    accept : ndarray of bool, same shape
        The last step's C: the code is valid here and lands in an accepted state.
    encoding : ndarray of int64, shape (num_states,)
        Register value of each state.
    bits : int
        Width of the state register.
    start : int
        State id of the start.
    """

    valid: np.ndarray
    next: np.ndarray
    accept: np.ndarray
    encoding: np.ndarray
    bits: int
    start: int


def plain_machine(scenario: Scenario) -> StateMachine:
    """States are configurations; accept = valid and the next configuration is a goal."""
    tab = scenario.tables
    ids = np.arange(scenario.lattice.num_configurations)
    return StateMachine(tab.valid, tab.next, tab.valid & scenario.goal_mask[tab.next],
                        encode(scenario, ids), scenario.lattice.config_bits, scenario.start_index)


def _completion_costs(scenario: Scenario, terminal: np.ndarray) -> list[dict[int, np.ndarray]]:
    """``R[k][conf]``: sorted distinct totals of the valid completions from ``conf`` before
    step k: the costs of the remaining d-k steps plus the terminal cost of the goal
    configuration they end in (rounded to 1e-9). Only configurations reachable from
    the start by valid prefixes are listed; a missing or empty entry: no completion."""
    tab = scenario.tables
    d = scenario.depth
    reach = [np.array([scenario.start_index])]
    for _ in range(d):
        s = reach[-1]
        reach.append(np.unique(tab.next[:, s][tab.valid[:, s]]))
    completions: list[dict[int, np.ndarray]] = [dict() for _ in range(d + 1)]
    for conf in reach[d].tolist():
        if scenario.goal_mask[conf] and np.isfinite(terminal[conf]):
            completions[d][conf] = np.round(terminal[conf:conf + 1], 9)
    empty = np.zeros(0)
    for k in range(d - 1, -1, -1):
        after = completions[k + 1]
        for conf in reach[k].tolist():
            parts = [np.round(tab.cost[j, conf] + after.get(int(tab.next[j, conf]), empty), 9)
                     for j in np.flatnonzero(tab.valid[:, conf])]
            totals = np.unique(np.concatenate(parts)) if parts else empty
            if totals.size:
                completions[k][conf] = totals
    return completions


def cost_bounded_machine(scenario: Scenario, cost_below: float) -> StateMachine:
    """States are (step, configuration, budget class); accept also needs cost + terminal
    cost of the end < bound.

    What matters of the cost c spent before step k at configuration s is which
    completions still fit: with R_k(s) the sorted totals of the valid
    completions from s (the remaining steps' costs plus the scenario's
    terminal cost of the goal they end in, :func:`_completion_costs`), the
    budget class is q = #{r in R_k(s) : c + r < bound}. A step of cost x to s'
    leads to q' = #{r' in R_k+1(s') : x + r' <= R_k(s)[q-1]} (x + r' is itself
    in R_k(s)), and the last step is accepted when x + terminal(s') <=
    R_d-1(s)[q-1]; so the register holds q instead of c. A step into q' = 0 can
    never be accepted and counts as invalid (its flag is set), so only live
    classes exist. The class is encoded as its rank among the classes that
    occur with the same configuration at the same step, which is all the
    register must tell apart there. Only states reachable from the start exist.
    """
    tab = scenario.tables
    d = scenario.depth
    eps = 1e-9
    terminal = (np.zeros(scenario.lattice.num_configurations) if scenario.terminal_cost is None
                else scenario.terminal_cost)
    completions = _completion_costs(scenario, terminal)
    empty = np.zeros(0)
    n_codes = tab.valid.shape[0]
    ids: dict[tuple[int, int, int], int] = {}
    states: list[tuple[int, int, int]] = []

    def state_id(key: tuple[int, int, int]) -> int:
        if key not in ids:
            ids[key] = len(states)
            states.append(key)
        return ids[key]

    start_totals = completions[0].get(scenario.start_index, empty)
    q0 = int(np.searchsorted(start_totals, cost_below - eps, side="left"))
    state_id((0, scenario.start_index, q0))
    columns = []  # (valid, next, accept) per state, in id order
    i = 0
    while i < len(states):
        k, conf, q = states[i]
        valid = tab.valid[:, conf].copy()
        nxt = np.full(n_codes, i, dtype=np.int64)
        accept = np.zeros(n_codes, dtype=bool)
        limit = completions[k][conf][q - 1] + eps if q >= 1 else -np.inf
        for j in np.flatnonzero(valid):
            x = float(np.round(tab.cost[j, conf], 9))
            target = int(tab.next[j, conf])
            if k == d - 1:
                accept[j] = (bool(scenario.goal_mask[target])
                             and float(np.round(x + terminal[target], 9)) <= limit)
                continue
            later = completions[k + 1].get(target, empty)
            q_next = int(np.count_nonzero(np.round(x + later, 9) <= limit))
            if q_next == 0:
                valid[j] = False  # over budget whatever follows: flagged like a collision
                continue
            nxt[j] = state_id((k + 1, target, q_next))
        columns.append((valid, nxt, accept))
        i += 1
    valid = np.stack([c[0] for c in columns], axis=1)
    nxt = np.stack([c[1] for c in columns], axis=1)
    accept = np.stack([c[2] for c in columns], axis=1)
    # Rank of each class among those of the same (step, configuration).
    classes_at: dict[tuple[int, int], set[int]] = {}
    for k, conf, q in states:
        classes_at.setdefault((k, conf), set()).add(q)
    rank = {(k, conf, q): r for (k, conf), qs in classes_at.items()
            for r, q in enumerate(sorted(qs))}
    widest = max(len(qs) for qs in classes_at.values())
    class_bits = int(np.ceil(np.log2(widest))) if widest > 1 else 0
    confs = np.array([c for _, c, _ in states], dtype=np.int64)
    level = np.array([rank[key] for key in states], dtype=np.int64)
    cb = scenario.lattice.config_bits
    encoding = encode(scenario, confs) | (level << cb)
    return StateMachine(valid, nxt, accept, encoding, cb + class_bits, 0)


@dataclass(frozen=True, eq=False)
class _StepUpdate:
    """P of one middle step: register values before/after per valid sample, and bit orders.

    ``word`` and ``target`` are values of the (conf, p_k) register, conf in the
    low bits; ``orders`` lists feasible in-place bit orders (empty when out of place).
    """

    kind: UpdateKind
    word: np.ndarray
    target: np.ndarray
    orders: tuple[tuple[int, ...], ...]


@dataclass(frozen=True, eq=False)
class _Plan:
    """Everything the layout depends on: reachable states, flags, updates."""

    machine: StateMachine
    reach: tuple[np.ndarray, ...]
    flag_steps: tuple[int, ...]
    updates: tuple[_StepUpdate, ...]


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


class _OutOfChecksError(Exception):
    """The order search used up its budget of distinctness tests."""


def _feasible_orders(word: np.ndarray, target: np.ndarray, max_orders: int,
                     check_budget: int = _ORDER_CHECKS) -> list[tuple[int, ...]]:
    """In-place bit orders that turn every ``word`` into its ``target``.

    Flipping the bits of a set F to their target values leaves the samples
    distinct or not, whatever the order within F; an order is feasible when
    every prefix set does. First a depth-first search over the changing bits,
    lowest first, skipping sets known to have no feasible completion, with at
    most ``check_budget`` distinctness tests; if that finds nothing, the same
    search guided by the collision constraints (:func:`_collision_constraints`),
    with the same budget.
    """
    diff = word ^ target
    changing = int(np.bitwise_or.reduce(diff)) if diff.size else 0
    bits = [b for b in range(changing.bit_length()) if changing >> b & 1]
    size = word.size
    distinct: dict[int, bool] = {0: True}

    def lowest_first(mask: int) -> list[int]:
        return bits

    def collides(mask: int) -> bool:
        return np.unique(word ^ (diff & mask)).size != size

    found = _order_search(changing, bits, lowest_first, collides, distinct, max_orders,
                          check_budget)
    if found or size > _MAX_CONSTRAINT_SAMPLES:
        return found
    low, high = _collision_constraints(word, target, changing)

    def most_constraints_met(mask: int) -> list[int]:
        # Bits that settle the most constraints still open go first.
        open_high = high[(high & mask) == 0]
        score = {b: -int(np.count_nonzero(open_high >> b & 1)) for b in bits}
        return sorted(bits, key=lambda b: (score[b], b))

    def violates(mask: int) -> bool:
        return bool((((low & ~mask) == 0) & ((high & mask) == 0)).any())

    return _order_search(changing, bits, most_constraints_met, violates, {0: True}, max_orders,
                         check_budget)


def _order_search(full: int, bits: list[int], candidates, collides, known: dict[int, bool],
                  max_orders: int, check_budget: int) -> list[tuple[int, ...]]:
    """Depth-first search for chains of bit sets from 0 to ``full`` that never collide.

    ``candidates(mask)`` orders the bits to try next; ``collides(mask)`` tests a
    set (at most ``check_budget`` times; ``known`` remembers the answers).
    """
    dead: set[int] = set()
    found: list[tuple[int, ...]] = []
    checks = 0

    def ok(mask: int) -> bool:
        nonlocal checks
        hit = known.get(mask)
        if hit is None:
            if checks >= check_budget:
                raise _OutOfChecksError
            checks += 1
            hit = known[mask] = not collides(mask)
        return hit

    def search(mask: int, prefix: list[int]) -> bool:
        if mask == full:
            found.append(tuple(prefix))
            return len(found) >= max_orders
        before = len(found)
        for b in candidates(mask):
            nxt = mask | 1 << b
            if nxt == mask or nxt in dead or not ok(nxt):
                continue
            prefix.append(b)
            if search(nxt, prefix):
                return True
            prefix.pop()
        if len(found) == before:
            dead.add(mask)
        return False

    try:
        search(0, [])
    except _OutOfChecksError:
        pass
    return found


def _collision_constraints(word: np.ndarray, target: np.ndarray,
                           changing: int) -> tuple[np.ndarray, np.ndarray]:
    """The pairs of samples that can collide, as (low, high) bit masks.

    Samples i and j collide at a set F exactly when their words differ only
    inside F (``low`` = word_i ^ word_j within F) and their targets only
    outside F (``high`` = target_i ^ target_j disjoint from F). So an order is
    feasible iff for every pair with disjoint, changing-only differences some
    bit of ``high`` comes before the last bit of ``low``.
    """
    lows, highs = [np.zeros(0, dtype=np.int64)], [np.zeros(0, dtype=np.int64)]
    chunk = max(1, (1 << 20) // max(1, word.size))
    for i in range(0, word.size - 1, chunk):
        rows = slice(i, min(i + chunk, word.size - 1))
        low = word[rows, None] ^ word[None, :]
        high = target[rows, None] ^ target[None, :]
        upper = np.arange(word.size)[None, :] > np.arange(i, rows.stop)[:, None]
        keep = upper & ((low & high) == 0) & ((low & ~changing) == 0)
        lows.append(low[keep])
        highs.append(high[keep])
    pairs = np.unique(np.stack([np.concatenate(lows), np.concatenate(highs)], axis=1), axis=0)
    return pairs[:, 0], pairs[:, 1]


def _plan_update(machine: StateMachine, states: np.ndarray, m: int,
                 max_orders: int) -> _StepUpdate:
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
        orders = _feasible_orders(word, target, max_orders)
        if orders:
            kind = UpdateKind.IN_PLACE if np.array_equal(g, codes) else UpdateKind.IN_PLACE_CODE
            return _StepUpdate(kind, word, target, tuple(orders))
    return _StepUpdate(UpdateKind.OUT_OF_PLACE, word, nxt | (codes << cb), ())


def _reachable(machine: StateMachine, depth: int) -> tuple[np.ndarray, ...]:
    """State ids reachable before each step 0..d-1 by valid prefixes."""
    reach = [np.array([machine.start])]
    for _ in range(depth - 1):
        s = reach[-1]
        ok = machine.valid[:, s]
        reach.append(np.unique(machine.next[:, s][ok]))
    return tuple(reach)


def _plan(scenario: Scenario, machine: StateMachine, max_orders: int) -> _Plan:
    d, m = scenario.depth, scenario.bits_per_step
    reach = _reachable(machine, d)
    flag_steps = tuple(k for k in range(d - 1) if (~machine.valid[:, reach[k]]).any())
    updates = tuple(_plan_update(machine, reach[k], m, max_orders) for k in range(1, d - 1))
    return _Plan(machine, reach, flag_steps, updates)


def _allocate(plan: _Plan, depth: int, m: int) -> OracleLayout:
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
    state = [(), conf] if depth >= 2 else [()]
    for k, update in enumerate(plan.updates, start=1):
        out_of_place = update.kind is UpdateKind.OUT_OF_PLACE
        state.append(alloc(f"conf{k + 1}", cb) if out_of_place else state[-1])
    conf_regs = tuple(dict.fromkeys(r for r in state if r))
    return OracleLayout(prim=prim, conf_registers=conf_regs, state_qubits=tuple(state), flags=flags,
                        flag_steps=plan.flag_steps, phase=phase,
                        updates=tuple(u.kind for u in plan.updates),
                        registers=tuple(registers), num_qubits=top)


def _machine(scenario: Scenario, cost_below: float | None) -> StateMachine:
    machine = (plain_machine(scenario) if cost_below is None
               else cost_bounded_machine(scenario, cost_below))
    return _without_constant_bits(machine, scenario.depth)


def _without_constant_bits(machine: StateMachine, depth: int) -> StateMachine:
    """Keep only the state bits that vary over the states the register ever holds.

    The register holds the states reachable before steps 1..d-1. A bit that is
    the same in all of them is never written (no P changes it) nor read (an
    ESOP drops a variable that is constant on its care set), so it would be an
    idle qubit: it is left out and the encoding packs the varying bits.
    """
    if depth < 2:
        return machine
    reach = _reachable(machine, depth)
    held = machine.encoding[np.unique(np.concatenate(reach[1:]))]
    varying = [b for b in range(machine.bits)
               if held.size and ((held >> b) & 1).min() != ((held >> b) & 1).max()]
    if len(varying) == machine.bits:
        return machine
    packed = np.zeros_like(machine.encoding)
    for i, b in enumerate(varying):
        packed |= ((machine.encoding >> b) & 1) << i
    return replace(machine, encoding=packed, bits=len(varying))


def oracle_layout(scenario: Scenario, cost_below: float | None = None) -> OracleLayout:
    """The register layout of :func:`build_oracle`'s oracle, without synthesising gates.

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
    plan = _plan(scenario, _machine(scenario, cost_below), max_orders=1)
    return _allocate(plan, scenario.depth, scenario.bits_per_step)


class _Builder:
    def __init__(self, scenario: Scenario, plan: _Plan) -> None:
        self.sc = scenario
        self.plan = plan
        self.mc = plan.machine
        self.m = scenario.bits_per_step
        self.d = scenario.depth
        self.cb = plan.machine.bits
        self.n_codes = scenario.primitives.num_codes
        self.layout = _allocate(plan, self.d, self.m)
        self.compute: list[Gate] = []
        self.mark: list[Gate] = []

    def synth(self, inputs: np.ndarray, values: np.ndarray, state_bits: int,
              removed: int | None = None) -> list[Cube]:
        """ESOP over (state, code) register bits, remembered across builds (LRU).

        The variables are the ``state_bits`` state bits then the m code bits,
        less register bit ``removed``. They are tried code bits first (most
        significant first), then state bits from the least significant up: the
        code picks the primitive, and a bit of x or y changes with the carries
        from the bits below it.
        """
        inputs = np.ascontiguousarray(inputs, dtype=np.int64)
        values = np.ascontiguousarray(values, dtype=bool)
        m = self.m
        register = list(range(state_bits + m - 1, state_bits - 1, -1)) + list(range(state_bits))
        order = tuple(r if removed is None or r < removed else r - 1
                      for r in register if r != removed)
        key = (order, inputs.tobytes(), values.tobytes())
        hit = _COVER_CACHE.get(key)
        if hit is None:
            hit = _COVER_CACHE[key] = synthesize_samples(inputs, values, len(order), order)
            if len(_COVER_CACHE) > _COVER_CACHE_SIZE:
                _COVER_CACHE.popitem(last=False)
        else:
            _COVER_CACHE.move_to_end(key)
        return hit

    def emit(self, cubes: list[Cube], variables, target: int,
             extra: tuple[tuple[int, int], ...] = (), into: list[Gate] | None = None) -> None:
        """Append one MCX per cube; ``variables[v]`` is the qubit of variable v."""
        out = self.compute if into is None else into
        for cube in cubes:
            lits = [(variables[v], val) for v, val in cube.literals] + list(extra)
            controls = tuple(q for q, _ in lits)
            state = sum(val << i for i, (_, val) in enumerate(lits))
            out.append(Gate(controls, state, target))

    def build(self) -> Oracle:
        tab, d, cb, lay = self.mc, self.d, self.cb, self.layout
        prim = lay.prim
        codes = np.arange(self.n_codes, dtype=np.int64)
        start = tab.start
        flag_of = dict(zip(lay.flag_steps, lay.flags))
        reach = self.plan.reach

        if d == 1:
            self.emit(self.synth(codes, tab.accept[:, start], 0), prim[0], lay.phase,
                      into=self.mark)
            return Oracle(self.sc, lay, self.compute, self.mark)
        conf = lay.state_qubits[1]
        # Step 0: the start is classical, so V and P depend on p0 alone.
        valid0 = tab.valid[:, start]
        if 0 in flag_of:
            self.emit(self.synth(codes, ~valid0, 0), prim[0], flag_of[0])
        nxt0 = tab.encoding[tab.next[:, start]]
        for b in range(cb):
            self.emit(self.synth(codes[valid0], ((nxt0[valid0] >> b) & 1).astype(bool), 0),
                      prim[0], conf[b])
        # Middle steps 1..d-2: V then P.
        for k in range(1, d - 1):
            enc = tab.encoding[reach[k]]
            inputs = (enc[None, :] | (codes[:, None] << cb)).ravel()
            if k in flag_of:
                invalid = (~tab.valid[:, reach[k]]).ravel()
                self.emit(self.synth(inputs, invalid, cb), conf + prim[k], flag_of[k])
            update = self.plan.updates[k - 1]
            if update.kind is UpdateKind.OUT_OF_PLACE:
                new = lay.state_qubits[k + 1]
                for b in range(cb):
                    self.emit(self.synth(update.word, ((update.target >> b) & 1).astype(bool),
                                         cb), conf + prim[k], new[b])
                conf = new
            else:
                self._in_place(update, conf + prim[k])
        # Last step: C onto the phase qubit, guarded by every flag being 0.
        enc = tab.encoding[reach[d - 1]]
        inputs = (enc[None, :] | (codes[:, None] << cb)).ravel()
        good = tab.accept[:, reach[d - 1]].ravel()
        guard = tuple((flag_of[k], 0) for k in sorted(flag_of))
        self.emit(self.synth(inputs, good, cb), conf + prim[d - 1], lay.phase,
                  extra=guard, into=self.mark)
        return Oracle(self.sc, lay, self.compute, self.mark)

    def _in_place(self, update: _StepUpdate, register: tuple[int, ...]) -> None:
        """Emit the cheapest of the update's feasible bit orders."""
        best = None
        for order in update.orders:
            plan = self._in_place_plan(update.word, update.target, order)
            cost = sum(esop_cost(c) for _, c in plan)
            if best is None or cost < best[0]:
                best = (cost, plan)
        for b, cubes in best[1]:
            self.emit(cubes, register[:b] + register[b + 1:], register[b])

    def _in_place_plan(self, word: np.ndarray, target: np.ndarray, order):
        """ESOPs that turn ``word`` into ``target`` one bit at a time, in ``order``.

        Bit b is flipped by a function of the other bits of the register; the
        order is feasible (:func:`_feasible_orders`), so the samples never conflict.
        """
        cur = word.copy()
        plan = []
        for b in order:
            flip = ((cur ^ target) >> b) & 1
            low = cur & ((1 << b) - 1)
            high = cur >> (b + 1)
            plan.append((b, self.synth(low | (high << b), flip.astype(bool), self.cb, removed=b)))
            cur = cur ^ (flip << b)
        return plan


def build_oracle(scenario: Scenario, cost_below: float | None = None) -> Oracle:
    """Generate the oracle of a scenario from its lattice tables.

    With ``cost_below`` it marks only solutions cheaper than that (Grover
    adaptive search); the state register then also carries the cost level.
    Its layout is :func:`oracle_layout`'s.
    """
    t0 = time.perf_counter()
    machine = _machine(scenario, cost_below)
    t1 = time.perf_counter()
    plan = _plan(scenario, machine, max_orders=_ORDERS_COSTED)
    t2 = time.perf_counter()
    oracle = _Builder(scenario, plan).build()
    oracle.build_time_s.update(states=t1 - t0, plan=t2 - t1, synthesis=time.perf_counter() - t2)
    return oracle
