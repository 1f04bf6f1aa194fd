"""The oracle's plan and register layout, known before any gate is synthesised.

The plan walks the states reachable from the start by valid prefixes
(R_0 = {start}, R_1, ..., R_{d-1}), gives a flag to the steps whose primitive
can be invalid there, and decides where each state lives and how the last
step is marked:

- **Before step 1** the state is a function of ``p0`` alone (the start is
  classical), so ``p0`` itself is its register: code c stands for
  next(start, c). No qubit holds it.
- **Before steps 2..d-1** (depth >= 4) the state lives in ``conf``: written
  out of place from (p0, p1), then updated in place step after step. Its code
  is the bit-field of the configuration (only the bits that vary) or, when
  that is narrower, the state's rank among the states reachable before that
  step (:class:`StateEncoding`). Each register (``conf``, or a ``conf{k+1}``
  of an out-of-place step) is as wide as the states *it* holds need: the bits
  that vary over them, or ceil(log2) of the most of them before one step; a
  bit that is constant there carries nothing, and would be a qubit no gate
  touches (or only an uncontrolled X).
- **The mark** reads the register of the state before the last step and
  ``p_{d-1}``. Where that state would need a register of its own (depth 3, or
  an update that cannot be made in place), the last two steps are *folded*:
  the mark reads the state before step d-2, ``p_{d-2}`` and ``p_{d-1}``.
  When from every state before the last step at most one code reaches the
  goal (:attr:`MarkKind.MATCH`), that code is XORed into ``p_{d-1}`` and the
  mark fires on "this state has a goal code" with every flag 0 and
  ``p_{d-1}`` = 0. Folded, "has a goal code" is a function of two registers
  with many cubes: it is computed once into a qubit ``acc`` and the mark is one
  multi-controlled X on (acc, flags, p_{d-1}); unfolded it is a function of the
  state register alone and its cubes go into the mark directly (one qubit
  fewer, about 10 % more CX on the reference lattice at depth 4..6; folded the
  other way round: the reference oracle at depth 3 has 13 qubits / 352 CX with
  ``acc``, 12 / 482 without). Otherwise (:attr:`MarkKind.LOOKAHEAD`) the mark
  is an ESOP of "valid and in a goal" over those registers.

**In-place P (steps 2..d-2).** The register ``(conf, p_k)`` is turned into
``(next, g)`` one changing bit at a time, each bit flipped by an ESOP of all
the other bits of the register; that is reversible when every intermediate
value is still distinct over the valid (state, code) samples. g is the code
itself unless two valid prefixes merge (same code, same next state from
different states): then the merged samples get other code values, distinct
per next state (:func:`_relabelled_codes`). ``p_k`` is not read after P_k and
the uncompute restores it. The bit order is searched by :mod:`.order`. When no
order turns up within its budgets, or more than 2^m samples land on one next
state, the next state is computed into a fresh register ``conf{k+1}`` (out of
place). :func:`oracle_layout` applies the same rules without synthesising
anything, so it gives the layout that :func:`.builder.build_oracle` builds on.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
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


class MarkKind(Enum):
    """How the last steps are turned into the phase flip."""

    #: depth 1: an ESOP over p0 onto the phase qubit.
    DIRECT = "direct"
    #: at most one goal code per state before the last step: acc, the code XORed into
    #: p_{d-1}, one multi-controlled X.
    MATCH = "match"
    #: an ESOP of "valid and in a goal" over the state register and the last codes.
    LOOKAHEAD = "lookahead"


class StateEncoding(Enum):
    """The code of a state in ``conf`` (depth >= 4)."""

    #: x | y << bx | class << (bx + by) (and the budget class), the bits that vary.
    BIT_FIELD = "bit-field"
    #: the state's rank among the states reachable before that step.
    NUMBERED = "numbered"


@dataclass(frozen=True)
class OracleLayout:
    """Qubit indices of the oracle's registers, known before any gate is synthesised.

    Attributes
    ----------
    prim : tuple of tuple of int
        ``prim[k]``: the m qubits of step k's code (bit i = qubit ``prim[k][i]``).
    conf_registers : tuple of tuple of int
        ``conf``, then one ``conf{k+1}`` per out-of-place middle step k (none below
        depth 4).
    state_qubits : tuple of tuple of int
        ``state_qubits[k]``: the register that holds the state before step k, for
        the steps up to the one the mark reads: empty for step 0 (the start is
        classical), ``p0`` for step 1, ``conf`` (or ``conf{k}``) after.
    flags : tuple of int
        Flag qubits, one per entry of ``flag_steps``.
    flag_steps : tuple of int
        Steps before the last one whose primitive can be invalid at a reachable
        state (a folded ``LOOKAHEAD`` checks step d-2 itself: no flag there).
    phase : int
        The phase-kickback qubit.
    updates : tuple of UpdateKind
        The P update of each middle step 2..d-2 (2..d-3 when folded).
    registers : tuple of (str, tuple of int)
        Named registers in allocation order (empty ones left out).
    num_qubits : int
    mark : MarkKind
    folded : bool
        The mark reads the state before step d-2 (see the module doc).
    encoding : StateEncoding or None
        How ``conf`` codes a state (None: no ``conf``).
    acc : int or None
        The ``acc`` qubit of a folded ``MATCH`` (None otherwise).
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
    mark: MarkKind = MarkKind.DIRECT
    folded: bool = False
    encoding: StateEncoding | None = None
    acc: int | None = None

    @property
    def prim_qubits(self) -> list[int]:
        return [q for reg in self.prim for q in reg]


@dataclass(frozen=True, eq=False)
class StepCodes:
    """The register values that stand for the states before one step.

    ``values[i]`` stands for state ``states[i]``; a state may have several values
    (before step 1 every code that leads to it), a value never two states.
    """

    states: np.ndarray
    values: np.ndarray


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
    """Everything the layout depends on: reachable states, flags, codes, updates, mark.

    ``codes[k]`` are the register values of the states before step k for k = 0 up
    to the step the mark reads (step 0: the start, no register); ``conf_bits[i]`` is
    the width of the register that holds the states before step i + 2 (empty below
    depth 4): equal along in-place updates, a fresh width after an out-of-place one.
    """

    machine: StateMachine
    reach: tuple[np.ndarray, ...]
    flag_steps: tuple[int, ...]
    mark: MarkKind
    folded: bool
    encoding: StateEncoding | None
    conf_bits: tuple[int, ...]
    codes: tuple[StepCodes, ...]
    updates: tuple[StepUpdate, ...]

    def state_bits(self, k: int) -> int:
        """Width of the ``conf`` register that holds the states before step k >= 2."""
        return self.conf_bits[k - 2]


def _relabelled_codes(next_enc: np.ndarray, codes: np.ndarray, m: int) -> np.ndarray | None:
    """Code values g that make (next, g) distinct over the samples, or None if impossible.

    A sample keeps its code unless an earlier sample with the same next state
    has it; then it takes the smallest value in 0..2^m-1 not yet used for that
    next state. None when more than 2^m samples share a next state.

    The samples that keep their code are the first of each (next, code) pair (found at
    once by sorting); only the others, the clashes, are walked one by one, in order.
    """
    g: np.ndarray = codes.copy()
    if not codes.size:
        return g
    nxt = np.asarray(next_enc, dtype=np.int64)
    key = nxt * (int(codes.max()) + 1) + codes
    _, first = np.unique(key, return_index=True)
    clash = np.ones(codes.size, dtype=bool)
    clash[first] = False
    clashes = np.flatnonzero(clash)
    if not clashes.size:
        return g
    kept = ~clash
    used: dict[int, set[int]] = {}
    for n in np.unique(nxt[clashes]).tolist():
        used[n] = set(codes[kept & (nxt == n)].tolist())
    for i in clashes.tolist():
        taken = used[int(nxt[i])]
        free = next((v for v in range(1 << m) if v not in taken), None)
        if free is None:
            return None
        taken.add(free)
        g[i] = free
    return g


def code_table(codes: StepCodes, num_states: int) -> np.ndarray:
    """Register value per state id (-1 where the state does not occur); for steps >= 2,
    where every state has one value."""
    out = np.full(num_states, -1, dtype=np.int64)
    out[codes.states] = codes.values
    return out


def _plan_update(machine: StateMachine, here: StepCodes, after: StepCodes, bits: int, m: int,
                 max_orders: int, fresh_bits: int | None = None) -> StepUpdate:
    """Decide how P updates the register at a middle step (the rule of the module doc).

    ``bits`` is the width of the register that holds ``here``. With ``fresh_bits`` the
    update is already known to go out of place (:func:`_conf_plan`), into a register of
    that width; without, ``after`` is tried in place, in the same register.
    """
    n_codes = machine.valid.shape[0]
    states = here.states
    valid = machine.valid[:, states]
    codes = np.broadcast_to(np.arange(n_codes, dtype=np.int64)[:, None], valid.shape)[valid]
    cur = np.broadcast_to(here.values[None, :], valid.shape)[valid]
    nxt = code_table(after, machine.valid.shape[1])[machine.next[:, states][valid]]
    word = cur | (codes << bits)
    if fresh_bits is not None:
        return StepUpdate(UpdateKind.OUT_OF_PLACE, word, nxt | (codes << fresh_bits), ())
    g = _relabelled_codes(nxt, codes, m)
    if g is not None:
        target = nxt | (g << bits)
        orders = feasible_orders(word, target, max_orders)
        if orders:
            kind = UpdateKind.IN_PLACE if np.array_equal(g, codes) else UpdateKind.IN_PLACE_CODE
            return StepUpdate(kind, word, target, tuple(orders))
    return StepUpdate(UpdateKind.OUT_OF_PLACE, word, nxt | (codes << bits), ())


def _mark_kind(machine: StateMachine, reach: tuple[np.ndarray, ...], depth: int) -> MarkKind:
    if depth == 1:
        return MarkKind.DIRECT
    return _mark_from_accept(machine.accept[:, reach[depth - 1]])


def _mark_from_accept(accept_last: np.ndarray) -> MarkKind:
    """MATCH when every state before the last step has at most one goal code
    (``accept_last``: codes x those states), else LOOKAHEAD (depth >= 2)."""
    single = not accept_last.size or int(accept_last.sum(axis=0).max()) <= 1
    return MarkKind.MATCH if single else MarkKind.LOOKAHEAD


def _pack_varying(values: np.ndarray, held: np.ndarray, bits: int) -> tuple[np.ndarray, int]:
    """``values`` with only the bits that vary over ``held`` kept, packed; and their count."""
    # a bit varies when some value has it and some does not
    differ = (int(np.bitwise_or.reduce(held)) ^ int(np.bitwise_and.reduce(held))
              if held.size else 0)
    varying = [b for b in range(bits) if differ >> b & 1]
    packed = np.zeros_like(values)
    for i, b in enumerate(varying):
        packed |= ((values >> b) & 1) << i
    return packed, len(varying)


_NUMBER = True


def _conf_codes(machine: StateMachine, reach: tuple[np.ndarray, ...], steps: range,
                numbered: bool) -> tuple[int, list[StepCodes]]:
    """The codes of the states before ``steps`` in one register and its width: numbered
    (the rank before each step) or the bit-field bits that vary over them all."""
    if numbered:
        width = max(int(np.ceil(np.log2(len(reach[k])))) if len(reach[k]) > 1 else 0
                    for k in steps)
        return width, [StepCodes(reach[k], np.arange(len(reach[k]), dtype=np.int64))
                       for k in steps]
    held = np.unique(np.concatenate([machine.encoding[reach[k]] for k in steps]))
    bit_field = []
    width = 0
    for k in steps:
        packed, width = _pack_varying(machine.encoding[reach[k]], held, machine.bits)
        bit_field.append(StepCodes(reach[k], packed))
    return width, bit_field


def _conf_updates(machine: StateMachine, conf: list[StepCodes], widths: list[int], m: int,
                  max_orders: int, cuts: frozenset[int] = frozenset()) -> tuple[StepUpdate, ...]:
    """The P updates of the middle steps between consecutive ``conf`` codes (``widths``:
    of the register holding each); those of the steps in ``cuts`` go out of place."""
    return tuple(_plan_update(machine, conf[i], conf[i + 1], widths[i], m, max_orders,
                              widths[i + 1] if i + 2 in cuts else None)
                 for i in range(len(conf) - 1))


def _conf_plan(machine: StateMachine, reach: tuple[np.ndarray, ...], last: int, m: int,
               max_orders: int) -> tuple[StateEncoding | None, tuple[int, ...],
                                         list[StepCodes], tuple[StepUpdate, ...]]:
    """The codes of the states before steps 2..last, the width of the register that holds
    each, and the updates of steps 2..last-1.

    First one code over all of steps 2..last (numbered when that is narrower than the
    bit-field); then, where some update goes out of place, every run of steps between
    out-of-place updates is coded again over its own states alone, so that no register
    keeps a bit that is constant over what it holds. Within a run, dropping such bits
    and packing the rest renames the bits monotonically and leaves every sample distinct
    exactly where it was, so each in-place update stays in place (its order search sees
    the same problem, renamed); the updates between runs stay out of place.
    """
    if last < 2:
        return None, (), [], ()
    steps = range(2, last + 1)
    field_bits, field = _conf_codes(machine, reach, steps, numbered=False)
    numbered_bits, numbered = _conf_codes(machine, reach, steps, numbered=True)
    use_numbers = numbered_bits < field_bits and _NUMBER
    encoding = StateEncoding.NUMBERED if use_numbers else StateEncoding.BIT_FIELD
    width, conf = (numbered_bits, numbered) if use_numbers else (field_bits, field)
    updates = _conf_updates(machine, conf, [width] * len(conf), m, max_orders)
    cuts = [k for k, u in enumerate(updates, start=2) if u.kind is UpdateKind.OUT_OF_PLACE]
    if not cuts:
        return encoding, (width,) * len(conf), conf, updates
    conf, widths = [], []
    for lo, hi in zip([2] + [k + 1 for k in cuts], cuts + [last]):
        run_bits, run = _conf_codes(machine, reach, range(lo, hi + 1), use_numbers)
        conf += run
        widths += [run_bits] * len(run)
    return encoding, tuple(widths), conf, _conf_updates(machine, conf, widths, m, max_orders,
                                                        frozenset(cuts))


def _flag_steps(machine: StateMachine, reach: tuple[np.ndarray, ...], depth: int, folded: bool,
                mark: MarkKind) -> tuple[int, ...]:
    """Steps before the last whose primitive can be invalid at a reachable state (a folded
    LOOKAHEAD checks step d-2 in its mark: no flag there)."""
    last_flag = depth - 3 if folded and mark is MarkKind.LOOKAHEAD else depth - 2
    valid = machine.valid
    return tuple(k for k in range(last_flag + 1) if not valid[:, reach[k]].all())


def plan_oracle(scenario: Scenario, machine: StateMachine, max_orders: int) -> OraclePlan:
    """Reachable states, flag steps, the codes of every state register, the P update
    of every middle step and the mark (the module doc's rules).

    An in-place update keeps up to ``max_orders`` feasible bit orders: the
    builder costs several, :func:`oracle_layout` needs only to know one exists.
    """
    d, m = scenario.depth, scenario.bits_per_step
    reach = reachable(machine, d)
    mark = _mark_kind(machine, reach, d)
    folded = d == 3
    read = d - 2 if folded else max(0, d - 1)   # the step whose state the mark reads
    encoding, bits, conf, updates = _conf_plan(machine, reach, read, m, max_orders)
    if d >= 4 and updates[-1].kind is UpdateKind.OUT_OF_PLACE:
        folded, read = True, d - 2
        encoding, bits, conf, updates = _conf_plan(machine, reach, read, m, max_orders)
    flag_steps = _flag_steps(machine, reach, d, folded, mark)
    codes = [StepCodes(np.array([machine.start]), np.zeros(1, dtype=np.int64))]
    if read >= 1:
        first = np.flatnonzero(machine.valid[:, machine.start])
        codes.append(StepCodes(machine.next[first, machine.start], first.astype(np.int64)))
    codes += conf
    return OraclePlan(machine, reach, flag_steps, mark, folded, encoding, bits, tuple(codes),
                      updates)


def allocate(plan: OraclePlan, depth: int, m: int) -> OracleLayout:
    """Qubits in the order p0..p{d-1}, conf, flag, acc, phase, then conf{k+1} per
    out-of-place step."""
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
    conf = alloc("conf", plan.state_bits(2)) if len(plan.codes) >= 3 else ()
    flags = alloc("flag", len(plan.flag_steps))
    acc = alloc("acc", 1)[0] if plan.mark is MarkKind.MATCH and plan.folded else None
    phase = alloc("phase", 1)[0]
    state: list[tuple[int, ...]] = [()]
    if len(plan.codes) >= 2:
        state.append(prim[0])
    if len(plan.codes) >= 3:
        state.append(conf)
    for k, update in enumerate(plan.updates, start=2):
        out_of_place = update.kind is UpdateKind.OUT_OF_PLACE
        state.append(alloc(f"conf{k + 1}", plan.state_bits(k + 1)) if out_of_place
                     else state[-1])
    conf_regs = tuple(dict.fromkeys(r for r in state[2:] if r))
    return OracleLayout(prim=prim, conf_registers=conf_regs, state_qubits=tuple(state),
                        flags=flags, flag_steps=plan.flag_steps, phase=phase,
                        updates=tuple(u.kind for u in plan.updates),
                        registers=tuple(registers), num_qubits=top, mark=plan.mark,
                        folded=plan.folded, encoding=plan.encoding, acc=acc)


def oracle_layout(scenario: Scenario, cost_below: float | None = None) -> OracleLayout:
    """The register layout of :func:`.builder.build_oracle`'s oracle, without synthesising gates.

    It walks the reachable states, applies the flag rule, chooses the mark and
    the code of ``conf`` and decides every middle step's update (the module
    doc's rules, checked on the samples), so it costs a small part of a build;
    backends use it to report the gate-level width and to refuse over-wide
    problems early. The width is

        num_qubits = d*m                      (primitive registers p0..p{d-1})
                   + B_conf * [d >= 4]        (conf: B = the varying bit-field bits of
                                               the states it holds, or ceil(log2) of
                                               the most states before one step when
                                               that is fewer over all of conf's
                                               steps; with ``cost_below`` the budget
                                               class too)
                   + sum of B_conf{k+1}       (conf{k+1} of out-of-place middle steps,
                                               each B over the states it holds, in
                                               the same encoding)
                   + #flag steps              (steps before the last with an invalid
                                               code at a state reachable before them;
                                               not step d-2 of a folded LOOKAHEAD)
                   + [MATCH and folded]       (acc)
                   + 1                        (phase)

    and equals ``build_oracle(scenario, cost_below).num_qubits``.
    """
    plan = plan_oracle(scenario, oracle_machine(scenario, cost_below), max_orders=1)
    return allocate(plan, scenario.depth, scenario.bits_per_step)


def layout_plan(scenario: Scenario) -> OraclePlan:
    """The plan :func:`oracle_layout` allocates (plain oracle, one bit order per update):
    keep it to get the layouts of other goal sets cheaply (:func:`goal_set_layout`)."""
    return plan_oracle(scenario, oracle_machine(scenario, None), max_orders=1)


def goal_set_layout(plan: OraclePlan, scenario: Scenario) -> OracleLayout:
    """``oracle_layout(scenario)`` from the plan of a scenario that differs only in its goals.

    The goals enter the plain oracle's plan only through the last step's accept table:
    the reachable states, the state codes, the in-place updates (the costly bit-order
    search) and whether the mark is folded follow from V and P and the start alone. So
    only the mark's kind and, with it, the flags and ``acc`` are decided again; the result
    equals :func:`oracle_layout` of ``scenario`` exactly. ``scenario`` must share
    ``plan``'s lattice tables, start, depth and moving obstacles, and have no cost bound.

    Without moving obstacles a state is a configuration, so the accept table is needed
    only at the states before the last step: ``valid & goal[next]`` there, read from the
    scenario's tables without building its machine (the machine's accept is that table
    over every configuration, see :func:`.machine.plain_machine`).
    """
    d = scenario.depth
    if scenario.time_tables.time_dependent:
        machine = oracle_machine(scenario, None)
        if machine.valid.shape != plan.machine.valid.shape or \
                machine.start != plan.machine.start:
            raise ValueError("goal_set_layout: the scenario's tables or start differ from "
                             "the plan's")
        mark = _mark_kind(machine, plan.reach, d)
    else:
        tab = scenario.static_tables
        if tab.valid.shape != plan.machine.valid.shape or \
                scenario.start_index != plan.machine.start:
            raise ValueError("goal_set_layout: the scenario's tables or start differ from "
                             "the plan's")
        machine = plan.machine
        if d == 1:
            mark = MarkKind.DIRECT
        else:
            last = plan.reach[d - 1]
            mark = _mark_from_accept(tab.valid[:, last] & scenario.goal_mask[tab.next[:, last]])
    flags = _flag_steps(machine, plan.reach, d, plan.folded, mark)
    return allocate(replace(plan, mark=mark, flag_steps=flags), d, scenario.bits_per_step)
