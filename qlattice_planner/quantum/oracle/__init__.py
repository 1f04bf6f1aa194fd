"""The P/V/C oracle of lattice planning, generated from the lattice tables.

Registers (named in the circuit), allocated in this order:

- ``p{k}``   m qubits per step k: the primitive code of step k. ``p0`` is also
             the register of the state before step 1 (the start is classical, so
             that state is a function of p0 alone)
- ``conf``   depth >= 4: the state before steps 2..d-1, written out of place from
             (p0, p1), then updated in place (``conf{k+1}`` extra registers appear
             only where an in-place update is impossible); bit-field coded, or
             numbered per step where that is narrower
- ``flag``   one qubit per step before the last whose primitive can be invalid at
             a reachable state: set when that step's primitive is invalid (V)
- ``acc``    with a folded ``MATCH``: "the state before the last step has a goal code"
- ``phase``  the qubit in |-> that takes the phase kickback

Per step: V (flag ^= primitive invalid here), then P (state -> next state).
The mark reads the register of the state before the last step (or, folded,
the one before step d-2 and its code) and the last code: with ``MATCH`` (at
most one goal code per state) ``acc`` and that goal code, XORed into
``p_{d-1}``, are computed, and the phase flips when the state has a goal code
(``acc``, folded; else those cubes themselves), every flag is 0 and
``p_{d-1}`` = 0; with ``LOOKAHEAD`` an ESOP of
"valid and in a goal" guarded by the flags does. Then everything is uncomputed
in reverse (:mod:`.layout` has the rules).

Every operation is an ESOP of multi-controlled X gates synthesised from the
validity/transition tables. Only inputs that occur matter: states reachable
from the start by valid prefixes. Any other input is a don't-care, because a
sequence that reaches it has a flag set already (so it is never marked) and
the uncompute restores every qubit whatever the gates computed. This keeps
the oracle small; a new C_obs means new tables and new gates, never a new
design. In the circuit (:meth:`Oracle.circuit`) the compute gates with two or
three controls are relative-phase Toffolis: exact, since everything between
compute and uncompute is diagonal.

The modules, in the order a build runs them:

- :mod:`.machine`  the states the oracle walks (configurations, or with
                   ``cost_below`` configurations with a budget class) and
                   their bit-field codes
- :mod:`.order`    the bit-order search of an in-place P update
- :mod:`.layout`   the plan (reachable states, flags, the codes of every state
                   register, each middle step's update: in place or into a fresh
                   ``conf{k+1}``, the mark) and the register allocation,
                   :func:`oracle_layout`
- :mod:`.builder`  the ESOPs and gates, :class:`Oracle`, :func:`build_oracle`
"""

from typing import TYPE_CHECKING, Any

from .layout import (
    MarkKind,
    OracleLayout,
    OraclePlan,
    StateEncoding,
    UpdateKind,
    goal_set_layout,
    layout_plan,
    oracle_layout,
)
from .machine import StateMachine, cost_bounded_machine, encode, plain_machine

if TYPE_CHECKING:
    from .builder import Gate, Oracle, build_oracle


def __getattr__(name: str) -> Any:
    """The builder (and Qiskit with it) is imported when first asked for: the layout,
    the machine and the emulators need no circuit."""
    if name in ("Gate", "Oracle", "build_oracle"):
        from . import builder
        return getattr(builder, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = [
    "Gate",
    "MarkKind",
    "Oracle",
    "OracleLayout",
    "OraclePlan",
    "StateEncoding",
    "StateMachine",
    "UpdateKind",
    "build_oracle",
    "cost_bounded_machine",
    "encode",
    "goal_set_layout",
    "layout_plan",
    "oracle_layout",
    "plain_machine",
]
