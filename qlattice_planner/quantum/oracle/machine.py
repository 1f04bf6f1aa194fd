"""The state machine the oracle walks, built from a scenario's lattice tables.

For plain planning a state is a configuration (:func:`plain_machine`). For
Grover adaptive search (``cost_below``) the same builder walks states that
pair a configuration with a budget class of the cost spent so far
(:func:`cost_bounded_machine`); ``conf`` then holds both.

Which register holds a state, and in which code, is the layout's decision
(:mod:`.layout`); the machine gives every state its bit-field code.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from ...scenario import Scenario


def encode(scenario: Scenario, compact: np.ndarray) -> np.ndarray:
    """Compact configuration indices -> bit-field codes of the conf register."""
    lat = scenario.lattice
    compact = np.asarray(compact, dtype=np.int64)
    x = compact % lat.width
    rest = compact // lat.width
    y = rest % lat.height
    c = rest // lat.height
    codes: np.ndarray = x | (y << lat.x_bits) | (c << (lat.x_bits + lat.y_bits))
    return codes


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
    """States are configurations; accept = valid and the next configuration is a goal.

    With moving obstacles V depends on the step (:meth:`Scenario.step_tables`), so the
    states are (step, configuration) instead (:func:`timed_machine`)."""
    if scenario.time_tables.time_dependent:
        return timed_machine(scenario)
    tab = scenario.static_tables
    return StateMachine(tab.valid, tab.next, tab.valid & scenario.goal_mask[tab.next],
                        _all_codes(scenario), scenario.lattice.config_bits, scenario.start_index)


#: Bit-field codes of every configuration, per lattice shape (the last few shapes).
_CODES: OrderedDict[tuple[int, int, int, int, int], np.ndarray] = OrderedDict()
_CODES_KEPT = 16


def _all_codes(scenario: Scenario) -> np.ndarray:
    """:func:`encode` of every configuration index, kept per lattice shape (it depends on
    the width, height and number of classes alone; read-only)."""
    lat = scenario.lattice
    key = (lat.width, lat.height, lat.num_classes, lat.x_bits, lat.y_bits)
    codes = _CODES.get(key)
    if codes is None:
        codes = encode(scenario, np.arange(lat.num_configurations))
        codes.setflags(write=False)
        _CODES[key] = codes
        if len(_CODES) > _CODES_KEPT:
            _CODES.popitem(last=False)
    else:
        _CODES.move_to_end(key)
    return codes


def timed_machine(scenario: Scenario) -> StateMachine:
    """States are (step k, configuration) reachable from the start by valid prefixes; a
    state of step k has V_k (validity during step k, :meth:`Scenario.step_tables`) and the
    static P, and accept (the last step only) = V_{d-1} and the next configuration is a goal.

    The register value of a state is its configuration's bit-field code, so time costs no
    qubits: which V applies is known from the step the register is read at, as the
    cost-bounded machine's step is (two states of different steps may share a code).
    """
    steps = scenario.time_tables
    nxt_conf = scenario.static_tables.next
    d = scenario.depth
    levels = [np.array([scenario.start_index], dtype=np.int64)]
    for k in range(d - 1):
        s = levels[-1]
        levels.append(np.unique(nxt_conf[:, s][steps.valid[k][:, s]]))
    offsets = np.cumsum([0] + [len(s) for s in levels])
    valid_cols, next_cols, accept_cols = [], [], []
    for k, s in enumerate(levels):
        ok = steps.valid[k][:, s]
        ids = np.broadcast_to(offsets[k] + np.arange(len(s)), ok.shape)
        if k < d - 1:
            # valid entries go to their next configuration's state at step k + 1
            pos = np.searchsorted(levels[k + 1], nxt_conf[:, s]).clip(0, len(levels[k + 1]) - 1)
            target = np.where(ok, offsets[k + 1] + pos, ids)
            accept = np.zeros_like(ok)
        else:
            target = ids.copy()
            accept = ok & scenario.goal_mask[nxt_conf[:, s]]
        valid_cols.append(ok)
        next_cols.append(target)
        accept_cols.append(accept)
    confs = np.concatenate(levels)
    return StateMachine(np.concatenate(valid_cols, axis=1),
                        np.concatenate(next_cols, axis=1).astype(np.int64),
                        np.concatenate(accept_cols, axis=1),
                        encode(scenario, confs), scenario.lattice.config_bits, 0)


def _completion_costs(scenario: Scenario, terminal: np.ndarray) -> list[dict[int, np.ndarray]]:
    """``R[k][conf]``: sorted distinct totals of the valid completions from ``conf`` before
    step k: the costs of the remaining d-k steps plus the terminal cost of the goal
    configuration they end in (rounded to 1e-9). Only configurations reachable from
    the start by valid prefixes are listed; a missing or empty entry: no completion."""
    tab = scenario.static_tables
    steps = scenario.time_tables  # V_k of level k (the static V at every level when nothing moves)
    d = scenario.depth
    reach = [np.array([scenario.start_index])]
    for k in range(d):
        s = reach[-1]
        reach.append(np.unique(tab.next[:, s][steps.valid[k][:, s]]))
    completions: list[dict[int, np.ndarray]] = [dict() for _ in range(d + 1)]
    for conf in reach[d].tolist():
        if scenario.goal_mask[conf] and np.isfinite(terminal[conf]):
            completions[d][conf] = np.round(terminal[conf:conf + 1], 9)
    empty = np.zeros(0)
    for k in range(d - 1, -1, -1):
        after = completions[k + 1]
        for conf in reach[k].tolist():
            parts = [np.round(tab.cost[j, conf] + after.get(int(tab.next[j, conf]), empty), 9)
                     for j in np.flatnonzero(steps.valid[k][:, conf])]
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
    tab = scenario.static_tables
    steps = scenario.time_tables  # V_k: the state carries its step k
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
        valid = steps.valid[k][:, conf].copy()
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


def reachable(machine: StateMachine, depth: int) -> tuple[np.ndarray, ...]:
    """State ids reachable before each step 0..d-1 by valid prefixes."""
    reach = [np.array([machine.start])]
    for _ in range(depth - 1):
        s = reach[-1]
        ok = machine.valid[:, s]
        reach.append(np.unique(machine.next[:, s][ok]))
    return tuple(reach)


def oracle_machine(scenario: Scenario, cost_below: float | None) -> StateMachine:
    """The machine an oracle walks: plain, or cost-bounded below ``cost_below``."""
    return (plain_machine(scenario) if cost_below is None
            else cost_bounded_machine(scenario, cost_below))
