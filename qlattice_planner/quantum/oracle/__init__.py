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

The modules, in the order a build runs them:

- :mod:`.machine`  the states the oracle walks (configurations, or with
                   ``cost_below`` configurations with a budget class) and
                   their register codes
- :mod:`.order`    the bit-order search of an in-place P update
- :mod:`.layout`   the plan (reachable states, flags, each middle step's
                   update: in place or into a fresh ``conf{k+1}``) and the
                   register allocation, :func:`oracle_layout`
- :mod:`.builder`  the ESOPs and gates, :class:`Oracle`, :func:`build_oracle`
"""

from typing import TYPE_CHECKING, Any

from .layout import OracleLayout, UpdateKind, oracle_layout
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
    "Oracle",
    "OracleLayout",
    "StateMachine",
    "UpdateKind",
    "build_oracle",
    "cost_bounded_machine",
    "encode",
    "oracle_layout",
    "plain_machine",
]
