"""The oracle's gates: each V, P and C operation as an ESOP of multi-controlled X.

The ESOPs are synthesised from the state machine's tables on the samples that
occur (:mod:`..boolean`), in the registers the layout allocated. Step 0 reads
p0 alone (the start is classical); a middle step reads (state, p_k); the last
step writes C onto ``phase``, guarded by every flag being 0. The oracle is the
compute gates, the mark, then the compute gates reversed.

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
from qiskit.circuit.library import MCXGate

from ...scenario import Scenario
from ..boolean import Cube, esop_cost, synthesize_samples
from .layout import OracleLayout, OraclePlan, StepUpdate, UpdateKind, allocate, plan_oracle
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


class _Builder:
    """Emits the gates of one oracle into the registers its plan allocates."""

    def __init__(self, scenario: Scenario, plan: OraclePlan) -> None:
        self.sc = scenario
        self.plan = plan
        self.mc = plan.machine
        self.m = scenario.bits_per_step
        self.d = scenario.depth
        self.cb = plan.machine.bits
        self.n_codes = scenario.primitives.num_codes
        self.layout = allocate(plan, self.d, self.m)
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

    def emit(self, cubes: list[Cube], variables: Sequence[int], target: int,
             extra: tuple[tuple[int, int], ...] = (), into: list[Gate] | None = None) -> None:
        """Append one MCX per cube; ``variables[v]`` is the qubit of variable v."""
        out = self.compute if into is None else into
        for cube in cubes:
            lits = [(variables[v], val) for v, val in cube.literals] + list(extra)
            controls = tuple(q for q, _ in lits)
            state = sum(val << i for i, (_, val) in enumerate(lits))
            out.append(Gate(controls, state, target))

    def build(self) -> Oracle:
        """V, P and C of every step (the package doc's order); no build times yet."""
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

    def _in_place(self, update: StepUpdate, register: tuple[int, ...]) -> None:
        """Emit the cheapest of the update's feasible bit orders (the first of equal cost).

        An in-place update has at least one order (:func:`.layout.plan_oracle`).
        """
        plans = (self._in_place_plan(update.word, update.target, order) for order in update.orders)
        best = min(plans, key=lambda plan: sum(esop_cost(c) for _, c in plan))
        for b, cubes in best:
            self.emit(cubes, register[:b] + register[b + 1:], register[b])

    def _in_place_plan(self, word: np.ndarray, target: np.ndarray,
                       order: tuple[int, ...]) -> list[tuple[int, list[Cube]]]:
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
    machine = oracle_machine(scenario, cost_below)
    t1 = time.perf_counter()
    plan = plan_oracle(scenario, machine, max_orders=_ORDERS_COSTED)
    t2 = time.perf_counter()
    oracle = _Builder(scenario, plan).build()
    return replace(oracle, build_time_s=dict(states=t1 - t0, plan=t2 - t1,
                                             synthesis=time.perf_counter() - t2))

