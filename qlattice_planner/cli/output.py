"""What every command shares: the one-line usage error, JSON output, the accounting lines."""

from __future__ import annotations

import json
from typing import Any

from ..results import Accounting, ErrorCode, FixedCodeError

#: Exit status of a bad command line or input (one line on stderr).
EXIT_USAGE = 2


class UsageError(FixedCodeError):
    """Bad command-line value; printed as one line, exit status 2."""

    CODE = ErrorCode.INVALID_PARAMETER


def print_json(obj: Any) -> None:
    print(json.dumps(obj, separators=(", ", ": ")))


def simulated_text(accounting: Accounting) -> str:
    """What the backends held: ``simulated N qubits``, or for emulations (which hold no
    qubit state) which emulator held a probability table instead."""
    if accounting.simulated_qubits:
        return f"simulated {accounting.simulated_qubits} qubits"
    emulators = accounting.backend or "emulated"
    return f"no qubit state simulated ({emulators}: exact Grover statistics, a probability table)"


def print_accounting(accounting: Accounting, backend_reason: str, noise: dict | None) -> None:
    """What ran: backend and why, widths, fidelity, classical inputs, the noise model."""
    why = "" if backend_reason == "requested" else f" ({backend_reason})"
    print(f"backend {accounting.backend}{why}")
    print(f"  circuit {accounting.circuit_qubits} qubits (full gate-level width), "
          f"{simulated_text(accounting)}, {accounting.fidelity}")
    for item in accounting.classical_inputs:
        print(f"  classical input: {item}")
    if noise:
        _print_noise(noise)


def _print_noise(noise: dict) -> None:
    """The noise dict is the backend's own JSON object (``Backend.noise``)."""
    print(f"  noise {noise['model']}: {noise['simulation']}")
    transpiled = noise.get("transpiled") or {}
    if transpiled:
        last = transpiled[max(transpiled, key=int)]
        print(f"  transpiled up to t={last['iterations']}: depth {last['depth']}, "
              f"{last['two_qubit_gates']} two-qubit gates, {last['one_qubit_gates']} "
              f"one-qubit gates, error-budget fidelity {last['fidelity']:.3g}")
