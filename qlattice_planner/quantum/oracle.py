"""The P/V/C oracle of lattice planning, generated from the lattice tables.

Registers (named in the circuit):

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

For Grover adaptive search (``cost_below``) the same builder walks states
that pair a configuration with a budget class of the cost spent so far
(:func:`cost_bounded_machine`); ``conf`` then holds both.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
from qiskit import QuantumCircuit, QuantumRegister
from qiskit.circuit.library import MCXGate

from ..scenario import Scenario
from .boolean import Cube, esop_cost, mcx_cost, synthesize

#: Feasible bit orders whose ESOP cost is compared for an in-place P update.
_ORDERS_COSTED = 8


@dataclass(frozen=True)
class Gate:
    """X on ``target`` when every control qubit equals its bit of ``ctrl_state``."""

    controls: tuple[int, ...]
    ctrl_state: int
    target: int


@dataclass
class OracleLayout:
    """Qubit indices of the oracle's registers."""

    prim: list[list[int]]
    conf_registers: list[list[int]] = field(default_factory=list)
    flags: list[int] = field(default_factory=list)
    phase: int = -1
    num_qubits: int = 0

    @property
    def prim_qubits(self) -> list[int]:
        return [q for reg in self.prim for q in reg]


@dataclass
class Oracle:
    """The oracle as a gate list plus its layout; ``circuit()`` gives Qiskit's form."""

    scenario: Scenario
    layout: OracleLayout
    compute: list[Gate]
    mark: list[Gate]
    register_names: list[tuple[str, list[int]]]

    @property
    def gates(self) -> list[Gate]:
        return self.compute + self.mark + self.compute[::-1]

    @property
    def num_qubits(self) -> int:
        return self.layout.num_qubits

    def circuit(self) -> QuantumCircuit:
        """The oracle on named registers, with X/CX/CCX/MCX gates only."""
        regs = [QuantumRegister(len(qubits), name) for name, qubits in self.register_names]
        qc = QuantumCircuit(*regs, name="oracle")
        order = [q for _, qubits in self.register_names for q in qubits]
        position = {q: i for i, q in enumerate(order)}
        bits = qc.qubits
        for g in self.gates:
            target = bits[position[g.target]]
            if not g.controls:
                qc.x(target)
                continue
            controls = [bits[position[c]] for c in g.controls]
            qc.append(MCXGate(len(controls), ctrl_state=g.ctrl_state), controls + [target])
        return qc

    @property
    def estimated_cx(self) -> int:
        """CX estimate of the gate list (before transpiling)."""
        return sum(mcx_cost(len(g.controls)) for g in self.gates)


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


def cost_bounded_machine(scenario: Scenario, cost_below: float) -> StateMachine:
    """States are (step, configuration, budget class); accept also needs total cost < bound.

    What matters of the cost c spent before step k is which completions still
    fit: with R_k the sorted sums of d-k single-step costs, the budget class
    q = #{r in R_k : c + r < bound}. It determines the class after a step of
    cost x (q' = #{r in R_k+1 : x + r <= R_k[q-1]}) and the final acceptance
    (x <= R_d-1[q-1]), so the register holds q instead of c. A step into
    q = 0 can never be accepted and counts as invalid (its flag is set), so
    only live classes are encoded. Only states reachable from the start exist.
    """
    tab = scenario.tables
    d = scenario.depth
    eps = 1e-9
    step_costs = np.unique(np.round(tab.cost[tab.valid], 9))
    sums = [step_costs]
    for _ in range(d - 1):
        sums.insert(0, np.unique(np.round(sums[0][:, None] + step_costs[None, :], 9)))

    def after(k: int, q: int, x: float) -> int:
        """Budget class before step k+1 after a step of cost x from class q."""
        limit = sums[k][q - 1] + eps
        return int(np.count_nonzero(np.round(x + sums[k + 1], 9) <= limit))

    n_codes = tab.valid.shape[0]
    ids: dict[tuple[int, int, int], int] = {}
    states: list[tuple[int, int, int]] = []

    def state_id(key: tuple[int, int, int]) -> int:
        if key not in ids:
            ids[key] = len(states)
            states.append(key)
        return ids[key]

    q0 = int(np.searchsorted(sums[0], cost_below - eps, side="left"))
    start = state_id((0, scenario.start_index, q0))
    columns = []  # (valid, next, accept) per state, in id order
    i = 0
    while i < len(states):
        k, conf, q = states[i]
        valid = tab.valid[:, conf].copy()
        nxt = np.full(n_codes, i, dtype=np.int64)
        accept = np.zeros(n_codes, dtype=bool)
        for j in np.flatnonzero(valid):
            x = float(np.round(tab.cost[j, conf], 9))
            target = int(tab.next[j, conf])
            if k == d - 1:
                accept[j] = q >= 1 and x <= sums[k][q - 1] + eps and scenario.goal_mask[target]
                continue
            q_next = after(k, q, x) if q >= 1 else 0
            if q_next == 0:
                valid[j] = False  # over budget whatever follows: flagged like a collision
                continue
            nxt[j] = state_id((k + 1, target, q_next))
        columns.append((valid, nxt, accept))
        i += 1
    valid = np.stack([c[0] for c in columns], axis=1)
    nxt = np.stack([c[1] for c in columns], axis=1)
    accept = np.stack([c[2] for c in columns], axis=1)
    # Dense budget-class index per step, then the register code of every state.
    classes_at: dict[int, list[int]] = {}
    for k, _, q in states:
        classes_at.setdefault(k, [])
        if q not in classes_at[k]:
            classes_at[k].append(q)
    rank = {(k, q): r for k, qs in classes_at.items() for r, q in enumerate(sorted(qs))}
    widest = max(len(qs) for qs in classes_at.values())
    class_bits = int(np.ceil(np.log2(widest))) if widest > 1 else 0
    confs = np.array([c for _, c, _ in states], dtype=np.int64)
    level = np.array([rank[(k, q)] for k, _, q in states], dtype=np.int64)
    cb = scenario.lattice.config_bits
    encoding = encode(scenario, confs) | (level << cb)
    return StateMachine(valid, nxt, accept, encoding, cb + class_bits, start)


class _Builder:
    def __init__(self, scenario: Scenario, machine: StateMachine) -> None:
        self.sc = scenario
        self.mc = machine
        self.m = scenario.bits_per_step
        self.d = scenario.depth
        self.cb = machine.bits
        self.n_codes = scenario.primitives.num_codes
        self.next_qubit = 0
        self.registers: list[tuple[str, list[int]]] = []
        self.compute: list[Gate] = []
        self.mark: list[Gate] = []

    def alloc(self, name: str, size: int) -> list[int]:
        qubits = list(range(self.next_qubit, self.next_qubit + size))
        self.next_qubit += size
        if size:
            self.registers.append((name, qubits))
        return qubits

    def emit(self, cubes: list[Cube], variables: list[int], target: int,
             extra: tuple[tuple[int, int], ...] = (), into: list[Gate] | None = None) -> None:
        """Append one MCX per cube; ``variables[v]`` is the qubit of variable v."""
        out = self.compute if into is None else into
        for cube in cubes:
            lits = [(variables[v], val) for v, val in cube.literals] + list(extra)
            controls = tuple(q for q, _ in lits)
            state = sum(val << i for i, (_, val) in enumerate(lits))
            out.append(Gate(controls, state, target))

    def build(self) -> Oracle:
        sc, tab, m, d, cb = self.sc, self.mc, self.m, self.d, self.cb
        prim = [self.alloc(f"p{k}", m) for k in range(d)]
        codes = np.arange(self.n_codes)
        start = tab.start

        # Reachable configurations before each step (compact indices).
        reach = [np.array([start])]
        for _ in range(d - 1):
            s = reach[-1]
            ok = tab.valid[:, s]
            reach.append(np.unique(tab.next[:, s][ok]))

        # Flags: steps 0..d-2 whose primitive can be invalid somewhere reachable.
        need_flag = [bool((~tab.valid[:, reach[k]]).any()) for k in range(d - 1)]
        conf = self.alloc("conf", cb) if d >= 2 else []
        flag_q = self.alloc("flag", sum(need_flag))
        phase = self.alloc("phase", 1)[0]
        flag_of = {}
        it = iter(flag_q)
        for k in range(d - 1):
            if need_flag[k]:
                flag_of[k] = next(it)
        conf_regs = [conf] if d >= 2 else []

        if d == 1:
            self.emit(synthesize(tab.accept[:, start]), prim[0], phase, into=self.mark)
        else:
            # Step 0: the start is classical, so V and P depend on p0 alone.
            valid0 = tab.valid[:, start]
            if 0 in flag_of:
                self.emit(synthesize(~valid0), prim[0], flag_of[0])
            nxt0 = tab.encoding[tab.next[:, start]]
            for b in range(cb):
                self.emit(synthesize(((nxt0 >> b) & 1).astype(bool), valid0), prim[0], conf[b])
            # Middle steps 1..d-2: V then in-place P.
            for k in range(1, d - 1):
                states = reach[k]
                enc = tab.encoding[states]
                variables = conf + prim[k]
                inputs = (enc[None, :] | (codes[:, None] << cb)).ravel()
                invalid = (~tab.valid[:, states]).ravel()
                if k in flag_of:
                    self.emit(_synth_samples(inputs, invalid, cb + m), variables, flag_of[k])
                conf = self._update(conf, enc, tab.next[:, states], tab.valid[:, states],
                                    prim[k], k)
                if conf is not conf_regs[-1]:
                    conf_regs.append(conf)
            # Last step: C onto the phase qubit, guarded by every flag being 0.
            states = reach[d - 1]
            enc = tab.encoding[states]
            inputs = (enc[None, :] | (codes[:, None] << cb)).ravel()
            good = tab.accept[:, states].ravel()
            guard = tuple((flag_of[k], 0) for k in sorted(flag_of))
            self.emit(_synth_samples(inputs, good, cb + m), conf + prim[d - 1], phase,
                      extra=guard, into=self.mark)

        layout = OracleLayout(prim=prim, conf_registers=[r for r in conf_regs if r], flags=flag_q,
                              phase=phase, num_qubits=self.next_qubit)
        return Oracle(sc, layout, self.compute, self.mark, self.registers)

    def _update(self, conf: list[int], enc: np.ndarray, nxt: np.ndarray, valid: np.ndarray,
                prim: list[int], step: int) -> list[int]:
        """P: conf <- encoded next configuration, on the valid (state, code) pairs."""
        cb, m = self.cb, self.m
        codes = np.arange(self.n_codes)
        cur = np.broadcast_to(enc[None, :], valid.shape)[valid]
        code_of = np.broadcast_to(codes[:, None], valid.shape)[valid]
        target = self.mc.encoding[nxt[valid]]
        changing = [b for b in range(cb) if (((cur ^ target) >> b) & 1).any()]
        best = None
        tried = 0
        for order in itertools.permutations(changing):
            plan = _in_place_plan(cur, target, code_of, order, cb, m)
            if plan is None:
                continue
            cost = sum(esop_cost(c) for _, c in plan)
            if best is None or cost < best[0]:
                best = (cost, plan)
            tried += 1
            if tried >= _ORDERS_COSTED:
                break
        if best is not None:
            for b, cubes in best[1]:
                variables = [conf[v] for v in range(cb) if v != b] + prim
                self.emit(cubes, variables, conf[b])
            return conf
        # No in-place order exists: compute the next configuration out of place.
        new = self.alloc(f"conf{step + 1}", cb)
        inputs = cur | (code_of << cb)
        for b in range(cb):
            self.emit(_synth_samples(inputs, ((target >> b) & 1).astype(bool), cb + m),
                      conf + prim, new[b])
        return new


def _in_place_plan(cur: np.ndarray, target: np.ndarray, code: np.ndarray, order, cb: int,
                   m: int):
    """ESOPs that turn ``cur`` into ``target`` one bit at a time, or None.

    Bit b is flipped by a function of the other conf bits and the code; that
    is reversible, and possible when no two inputs that agree on those bits
    need different flips.
    """
    cur = cur.copy()
    plan = []
    for b in order:
        flip = ((cur ^ target) >> b) & 1
        low = cur & ((1 << b) - 1)
        high = cur >> (b + 1)
        inputs = low | (high << b) | (code << (cb - 1))
        cubes = _synth_samples(inputs, flip.astype(bool), cb - 1 + m)
        if cubes is None:
            return None
        plan.append((b, cubes))
        cur = cur ^ (flip << b)
    return plan


def _synth_samples(inputs: np.ndarray, values: np.ndarray, n: int):
    """ESOP of a partial function given by samples; None if samples conflict."""
    key = (n, inputs.tobytes(), values.tobytes())
    if key not in _SYNTH_CACHE:
        if len(_SYNTH_CACHE) > 4096:
            _SYNTH_CACHE.clear()
        _SYNTH_CACHE[key] = _synth_samples_uncached(inputs, values, n)
    return _SYNTH_CACHE[key]


_SYNTH_CACHE: dict = {}


def _synth_samples_uncached(inputs: np.ndarray, values: np.ndarray, n: int):
    size = 1 << n
    care = np.zeros(size, dtype=bool)
    truth = np.zeros(size, dtype=bool)
    ones = np.zeros(size, dtype=bool)
    zeros = np.zeros(size, dtype=bool)
    ones[inputs[values]] = True
    zeros[inputs[~values]] = True
    if (ones & zeros).any():
        return None
    care[inputs] = True
    truth[ones] = True
    return synthesize(truth, care)


def build_oracle(scenario: Scenario, cost_below: float | None = None) -> Oracle:
    """Generate the oracle of a scenario from its lattice tables.

    With ``cost_below`` it marks only solutions cheaper than that (Grover
    adaptive search); the state register then also carries the cost level.
    """
    machine = (plain_machine(scenario) if cost_below is None
               else cost_bounded_machine(scenario, cost_below))
    return _Builder(scenario, machine).build()
