"""Cost models of the backends: memory and time of a run, before it is spent.

Memory follows from the size of the simulated state (exact for a
statevector: 16 B per amplitude); time from gate count x state size with
per-operation constants measured on the 2-core development machine by
``benchmarks/bench_estimates.py`` (the table in ``docs/benchmarks.md`` compares
estimate and measurement). Estimates decide refusals, so they err on the
high side for memory and are plain central estimates for time.
"""

from __future__ import annotations

import os
from functools import lru_cache

MB = float(1 << 20)

#: Memory of the Python process with Qiskit and Aer loaded, before any state (MB).
BASE_PROCESS_MB = 250.0
#: Aer statevector: seconds per (instruction x amplitude), one thread, fusion off.
STATEVECTOR_S_PER_GATE_AMPLITUDE = 2.5e-9
#: Aer statevector: fixed cost of one simulator run (s).
AER_RUN_OVERHEAD_S = 0.01
#: Aer MPS relative to statevector on the same circuit (measured at 18 qubits, 12x).
MPS_SLOWDOWN = 12.0
#: Bit-level oracle run: seconds per (gate qubit x input).
BITSIM_S_PER_GATE_QUBIT_INPUT = 4e-10
#: Inputs per chunk of the bit-level run (see quantum.bitsim.run_oracle).
BITSIM_CHUNK = 1 << 18
#: Classical enumeration: bytes and seconds per (sequence x step).
ENUMERATION_BYTES_PER_SEQUENCE = 64.0
ENUMERATION_S_PER_SEQUENCE_STEP = 2e-8
#: Share of the available memory used when ``max_memory_mb`` is 0.
DEFAULT_MEMORY_SHARE = 0.75


def proc_field_mb(path: str, key: str) -> float | None:
    """The ``key:`` line of a Linux ``/proc`` memory file (``/proc/meminfo``,
    ``/proc/<pid>/status``; values in kB) in MB; None where the file or line is absent."""
    try:
        with open(path) as fh:
            for line in fh:
                if line.startswith(f"{key}:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


@lru_cache(maxsize=1)
def available_memory_mb() -> float:
    """Memory available to new allocations now (``MemAvailable``), in MB."""
    available_mb = proc_field_mb("/proc/meminfo", "MemAvailable")
    if available_mb is not None:
        return available_mb
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") / MB
    except (ValueError, OSError, AttributeError):
        return 4096.0


def memory_limit_mb(max_memory_mb: float) -> float:
    """The memory limit in force: the parameter, or a share of the available memory for 0."""
    return float(max_memory_mb) if max_memory_mb > 0 else DEFAULT_MEMORY_SHARE * available_memory_mb()


def statevector_mb(qubits: int, bytes_per_amplitude: int = 16) -> float:
    return bytes_per_amplitude * float(1 << qubits) / MB


def mps_worst_case_mb(qubits: int) -> float:
    """Matrix product state with every bond at its maximum 2**min(i, n - i):
    sum of chi_left x chi_right x 2 complex amplitudes, about 21 B x 2**n, plus
    the same again of SVD workspace."""
    total = 0
    for i in range(qubits):
        left = 1 << min(i, qubits - i)
        right = 1 << min(i + 1, qubits - i - 1)
        total += left * right * 2 * 16
    return 2.0 * total / MB


def bitsim_mb(circuit_qubits: int, inputs: int) -> float:
    """The bit-level run: a bool state per qubit per input of a chunk (three copies)
    and the marked table."""
    chunk = min(inputs, BITSIM_CHUNK)
    return (3.0 * circuit_qubits * chunk + 9.0 * inputs) / MB


def bitsim_s(gate_qubits: int, inputs: int) -> float:
    return BITSIM_S_PER_GATE_QUBIT_INPUT * gate_qubits * inputs + 1e-3


def enumeration_mb(space: int) -> float:
    return ENUMERATION_BYTES_PER_SEQUENCE * space / MB


def enumeration_s(space: int, depth: int) -> float:
    return ENUMERATION_S_PER_SEQUENCE_STEP * space * depth + 1e-4
