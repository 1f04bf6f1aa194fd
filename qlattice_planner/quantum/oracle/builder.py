"""The oracle's gates: each V, P and C operation as an ESOP of multi-controlled X.

The ESOPs are synthesised from the state machine's tables on the samples that
occur (:mod:`..boolean`), in the registers the layout allocated. Step 0 reads
p0 alone (the start is classical), step 1 reads (p0, p1), a later step
(state, p_k); the mark reads the state before the last step (or before step
d-2, folded) and the last code, guarded by every flag being 0 (:mod:`.layout`).
The oracle is the compute gates, the mark, then the compute gates reversed;
its circuit uses relative-phase Toffolis in compute and uncompute
(:meth:`Oracle.circuit`).

Of an in-place P update the first :data:`_ORDERS_COSTED` feasible orders are
synthesised and the cheapest is kept. Covers are remembered across builds
(:data:`_COVER_CACHE`), keyed by the whole truth table.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from qiskit import QuantumCircuit, QuantumRegister
from qiskit.circuit.library import MCXGate, RC3XGate, RCCXGate

from ...scenario import Scenario
from ..boolean import Cube, esop_cost, synthesize_samples
from .layout import (
    MarkKind,
    OracleLayout,
    OraclePlan,
    StepUpdate,
    UpdateKind,
    allocate,
    code_table,
    plan_oracle,
)
from .machine import oracle_machine

#: Feasible bit orders whose ESOP cost is compared for an in-place P update.
_ORDERS_COSTED = 8
#: ESOP covers kept across builds (a receding-horizon plan builds one oracle per goal
#: set and segment; windows in open space repeat the same step functions). The
#: key is the whole truth table, so a hit is the cover a fresh synthesis would give.
_COVER_CACHE_SIZE = 50_000
_COVER_CACHE: OrderedDict[tuple[tuple[int, ...], bytes, bytes], list[Cube]] = OrderedDict()


@dataclass(frozen=True)
class Gate:
    """X on ``target`` when every control qubit equals its bit of ``ctrl_state``."""

    controls: tuple[int, ...]
    ctrl_state: int
    target: int


@dataclass(frozen=True)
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

    def circuit(self, relative_phase: bool = True) -> QuantumCircuit:
        """The oracle on named registers: compute, mark, then the inverse of compute.

        With ``relative_phase`` (the default: the circuit every count, export and noisy
        run uses) the compute gates with two or three controls are the relative-phase
        Toffolis ``rccx`` / ``rcccx`` (3 and 6 CX instead of 6 and 14), with X on the
        controls that must be 0, and the uncompute is their exact inverse. That is
        exact: compute' = D compute for a diagonal D on the qubits compute writes, the
        mark (X on the phase qubit controlled by those qubits) commutes with D, so
        compute'^-1 mark compute' = compute^-1 mark compute. Without it every gate is
        an X, CX, CCX or MCX.
        """
        regs = [QuantumRegister(len(qubits), name) for name, qubits in self.layout.registers]
        qc = QuantumCircuit(*regs, name="oracle")
        order = [q for _, qubits in self.layout.registers for q in qubits]
        position = {q: i for i, q in enumerate(order)}
        compute = qc.copy_empty_like(name="compute")
        for g in self.compute:
            append_gate(compute, [position[c] for c in g.controls], g.ctrl_state,
                        position[g.target], relative_phase)
        qc.compose(compute, inplace=True)
        for g in self.mark:
            append_gate(qc, [position[c] for c in g.controls], g.ctrl_state,
                        position[g.target], False)
        qc.compose(compute.inverse(), inplace=True)
        return qc


#: One shared (immutable) gate per kind: Qiskit copies nothing on append.
_MCX_GATES: dict[tuple[int, int], MCXGate] = {}
_RELATIVE = {2: RCCXGate(), 3: RC3XGate()}


def append_gate(qc: QuantumCircuit, controls: Sequence[int], ctrl_state: int, target: int,
                relative_phase: bool) -> None:
    """X on ``target`` when each control equals its bit of ``ctrl_state``; with
    ``relative_phase`` two or three controls give ``rccx`` / ``rcccx`` between X
    gates on the controls that must be 0 (exact only where the phase cancels, see
    :meth:`Oracle.circuit`)."""
    bits = qc.qubits
    if not controls:
        qc.x(bits[target])
        return
    k = len(controls)
    if relative_phase and k in _RELATIVE:
        zeros = [bits[c] for i, c in enumerate(controls) if not (ctrl_state >> i) & 1]
        if zeros:
            qc.x(zeros)
        qc.append(_RELATIVE[k], [bits[c] for c in controls] + [bits[target]], copy=False)
        if zeros:
            qc.x(zeros)
        return
    if (k, ctrl_state) not in _MCX_GATES:
        _MCX_GATES[(k, ctrl_state)] = MCXGate(k, ctrl_state=ctrl_state)
    qc.append(_MCX_GATES[(k, ctrl_state)], [bits[c] for c in controls] + [bits[target]],
              copy=False)


class _Builder:
    """Emits the gates of one oracle into the registers its plan allocates."""

    def __init__(self, scenario: Scenario, plan: OraclePlan) -> None:
        self.sc = scenario
        self.plan = plan
        self.mc = plan.machine
        self.m = scenario.bits_per_step
        self.d = scenario.depth
        self.n_codes = scenario.primitives.num_codes
        self.layout = allocate(plan, self.d, self.m)
        self.compute: list[Gate] = []
        self.mark: list[Gate] = []

    def synth(self, inputs: np.ndarray, values: np.ndarray, order: tuple[int, ...]) -> list[Cube]:
        """ESOP of a partial function given by samples, remembered across builds (LRU).

        ``order`` lists the variables in the order the synthesis tries them: the
        callers put code bits first (most significant first), then state bits from
        the least significant up: the code picks the primitive, and a bit of x or y
        changes with the carries from the bits below it.
        """
        inputs = np.ascontiguousarray(inputs, dtype=np.int64)
        values = np.ascontiguousarray(values, dtype=bool)
        key = (order, inputs.tobytes(), values.tobytes())
        hit = _COVER_CACHE.get(key)
        if hit is None:
            hit = _COVER_CACHE[key] = synthesize_samples(inputs, values, len(order), order)
            if len(_COVER_CACHE) > _COVER_CACHE_SIZE:
                _COVER_CACHE.popitem(last=False)
        else:
            _COVER_CACHE.move_to_end(key)
        return hit

    def emit(self, cubes: list[Cube], variables: Sequence[int], target: int,
             extra: tuple[tuple[int, int], ...] = (), into: list[Gate] | None = None) -> None:
        """Append one MCX per cube; ``variables[v]`` is the qubit of variable v."""
        out = self.compute if into is None else into
        for cube in cubes:
            lits = [(variables[v], val) for v, val in cube.literals] + list(extra)
            controls = tuple(q for q, _ in lits)
            state = sum(val << i for i, (_, val) in enumerate(lits))
            out.append(Gate(controls, state, target))

    def samples(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """Every (state, code) pair before step k: the (state register, p_k) value, the
        state and the code of each, and the width of the state register."""
        codes = self.plan.codes[k]
        nb = len(self.layout.state_qubits[k])
        n = self.n_codes
        values = np.repeat(codes.values, n)
        states = np.repeat(codes.states, n)
        code = np.tile(np.arange(n, dtype=np.int64), len(codes.values))
        return values | (code << nb), states, code, nb

    @staticmethod
    def order(*widths: int) -> tuple[int, ...]:
        """Variable order over registers of the given widths (state register first):
        the later registers' bits first, most significant first, then the state bits
        from the least significant up."""
        total = sum(widths)
        return tuple(range(total - 1, widths[0] - 1, -1)) + tuple(range(widths[0]))


    def build(self) -> Oracle:
        """V and P step by step up to the state the mark reads, then the mark
        (the layout module's rules); no build times yet."""
        lay, m, mc = self.layout, self.m, self.mc
        if self.d == 1:
            cubes = self.synth(np.arange(self.n_codes), mc.accept[:, mc.start], self.order(0, m))
            self.emit(cubes, lay.prim[0], lay.phase, into=self.mark)
            return Oracle(self.sc, lay, self.compute, self.mark)
        flag_of = dict(zip(lay.flag_steps, lay.flags))
        read = len(self.plan.codes) - 1   # the step whose state the mark reads
        for k in range(read + 1):
            if k in flag_of:
                self._flag(k, flag_of[k])
            if k == 1 and read >= 2:
                self._first_update()
            elif 2 <= k < read:
                self._update(k)
        if lay.mark is MarkKind.MATCH:
            self._match(read, folded=lay.folded)
        else:
            self._lookahead(read, folded=lay.folded)
        return Oracle(self.sc, lay, self.compute, self.mark)

    def _flag(self, k: int, flag: int) -> None:
        """V of step k: the flag gets "this step's primitive is invalid here"."""
        inputs, states, code, nb = self.samples(k)
        invalid = ~self.mc.valid[code, states]
        self.emit(self.synth(inputs, invalid, self.order(nb, self.m)),
                  self.layout.state_qubits[k] + self.layout.prim[k], flag)

    def _first_update(self) -> None:
        """P of step 1, out of place: conf gets the code of the state before step 2."""
        inputs, states, code, nb = self.samples(1)
        ok = self.mc.valid[code, states]
        after = code_table(self.plan.codes[2], self.mc.valid.shape[1])
        target = after[self.mc.next[code[ok], states[ok]]]
        variables = self.layout.state_qubits[1] + self.layout.prim[1]
        conf = self.layout.state_qubits[2]
        for b in range(len(conf)):
            self.emit(self.synth(inputs[ok], (target >> b) & 1, self.order(nb, self.m)),
                      variables, conf[b])

    def _update(self, k: int) -> None:
        """P of middle step k >= 2: in place, or into a fresh conf{k+1}."""
        update = self.plan.updates[k - 2]
        register = self.layout.state_qubits[k] + self.layout.prim[k]
        bits = self.plan.state_bits(k)
        if update.kind is UpdateKind.OUT_OF_PLACE:
            new = self.layout.state_qubits[k + 1]
            for b in range(len(new)):
                self.emit(self.synth(update.word, (update.target >> b) & 1,
                                     self.order(bits, self.m)), register, new[b])
        else:
            self._in_place(update, register, bits)

    def _match(self, j: int, folded: bool) -> None:
        """The goal code of the state before the last step is XORed into p_{d-1}; the
        mark is X on the phase qubit when that state has a goal code, every flag is 0
        and p_{d-1} = 0 (only the goal code gives 0). Read from the state before step
        j = d-1 (the has-goal cubes guard the mark directly), or folded from the state
        before step j = d-2 and p_j (has-goal computed into acc; step j valid: its flag
        vetoes the rest)."""
        lay, mc, m = self.layout, self.mc, self.m
        codes = self.plan.codes[j]
        if folded:
            inputs, states, code, nb = self.samples(j)
            ok = mc.valid[code, states]
            inputs, after = inputs[ok], mc.next[code[ok], states[ok]]
            variables = lay.state_qubits[j] + lay.prim[j]
            order = self.order(nb, m)
        else:
            inputs, after = codes.values, codes.states
            variables = lay.state_qubits[j]
            order = self.order(len(variables))
        goal = mc.accept[:, after]
        has_goal = np.asarray(goal.any(axis=0), dtype=bool)
        goal_code = np.argmax(goal, axis=0)
        last = lay.prim[self.d - 1]
        for b in range(m):
            self.emit(self.synth(inputs[has_goal], (goal_code[has_goal] >> b) & 1, order),
                      variables, last[b])
        guard = tuple((f, 0) for f in lay.flags) + tuple((q, 0) for q in last)
        if lay.acc is None:   # the has-goal cubes go into the mark itself
            self.emit(self.synth(inputs, has_goal, order), variables, lay.phase, extra=guard,
                      into=self.mark)
            return
        self.emit(self.synth(inputs, has_goal, order), variables, lay.acc)
        self.mark.append(Gate((lay.acc, *lay.flags, *last), 1, lay.phase))

    def _lookahead(self, j: int, folded: bool) -> None:
        """The mark: an ESOP of "valid and in a goal" guarded by every flag being 0,
        over (state before d-1, p_{d-1}), or folded over (state before d-2, p_{d-2},
        p_{d-1})."""
        lay, mc, m, n = self.layout, self.mc, self.m, self.n_codes
        inputs, states, code, nb = self.samples(j)
        last = lay.prim[self.d - 1]
        guard = tuple((f, 0) for f in lay.flags)
        if not folded:
            good = mc.accept[code, states]
            self.emit(self.synth(inputs, good, self.order(nb, m)), lay.state_qubits[j] + last,
                      lay.phase, extra=guard, into=self.mark)
            return
        ok = mc.valid[code, states]
        after = np.where(ok, mc.next[code, states], states)
        good = mc.accept[:, after] & ok[None, :]           # [last code, sample]
        words = (inputs[None, :] | (np.arange(n, dtype=np.int64)[:, None] << (nb + m))).ravel()
        self.emit(self.synth(words, good.ravel(), self.order(nb, m, m)),
                  lay.state_qubits[j] + lay.prim[j] + last, lay.phase, extra=guard,
                  into=self.mark)

    def _in_place(self, update: StepUpdate, register: tuple[int, ...], bits: int) -> None:
        """Emit the cheapest of the update's feasible bit orders (the first of equal cost);
        ``bits``: the width of the state part of ``register``.

        An in-place update has at least one order (:func:`.layout.plan_oracle`).
        """
        plans = (self._in_place_plan(update.word, update.target, order, bits)
                 for order in update.orders)
        best = min(plans, key=lambda plan: sum(esop_cost(c) for _, c in plan))
        for b, cubes in best:
            self.emit(cubes, register[:b] + register[b + 1:], register[b])

    def _in_place_plan(self, word: np.ndarray, target: np.ndarray, order: tuple[int, ...],
                       bits: int) -> list[tuple[int, list[Cube]]]:
        """ESOPs that turn ``word`` into ``target`` one bit at a time, in ``order``.

        Bit b is flipped by a function of the other bits of the register; the
        order is feasible (:func:`.order.feasible_orders`), so the samples never conflict.
        """
        cur = word.copy()
        plan: list[tuple[int, list[Cube]]] = []
        for b in order:
            flip = ((cur ^ target) >> b) & 1
            low = cur & ((1 << b) - 1)
            high = cur >> (b + 1)
            variables = self.order(bits, self.m)
            order_without = tuple(r if r < b else r - 1 for r in variables if r != b)
            plan.append((b, self.synth(low | (high << b), flip.astype(bool), order_without)))
            cur = cur ^ (flip << b)
        return plan


def build_oracle(scenario: Scenario, cost_below: float | None = None) -> Oracle:
    """Generate the oracle of a scenario from its lattice tables.

    With ``cost_below`` it marks only solutions cheaper than that (Grover
    adaptive search); the state register then also carries the cost level.
    Its layout is :func:`oracle_layout`'s.

    Examples
    --------
    The reference scenario's oracle: 13 qubits (9 primitive, 2 flag, 1 acc, 1 phase).

    >>> from qlattice_planner.scenario import default_scenario_path, load_scenario
    >>> build_oracle(load_scenario(default_scenario_path())).num_qubits
    13
    """
    t0 = time.perf_counter()
    machine = oracle_machine(scenario, cost_below)
    t1 = time.perf_counter()
    plan = plan_oracle(scenario, machine, max_orders=_ORDERS_COSTED)
    t2 = time.perf_counter()
    oracle = _Builder(scenario, plan).build()
    return replace(oracle, build_time_s=dict(states=t1 - t0, plan=t2 - t1,
                                             synthesis=time.perf_counter() - t2))

