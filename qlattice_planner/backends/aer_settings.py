"""Aer simulator settings per circuit size and machine load, chosen from a benchmark.

``benchmarks/bench_aer_settings.py`` times the reference-style Grover circuits
with fusion on/off and 1 or all threads, idle and under load, and its table in
``docs/benchmarks.md`` is where the rules below come from:

- **Fusion off.** These circuits are X/MCX permutations plus a few Hadamard
  layers; fusion turns the permutation gates into dense matrices, which costs
  more than it saves at every width measured (``FUSION_MIN_QUBITS``).
- **Threads.** Below ``PARALLEL_MIN_QUBITS`` one thread is faster (Aer's own
  threshold is 14). Above it, all cores are used unless the machine is already
  busy (as many other runnable processes as cores), where one thread avoids
  the oversubscription that made runs several times slower.
- **A study's workers** set ``QLATTICE_AER_THREADS`` (:mod:`qlattice_planner.tasks`): each
  worker process then uses at most that many threads, so workers x threads fit the cores.
"""

from __future__ import annotations

import os

from ..params.environment import AER_THREADS_ENV

#: Fusion is enabled only from this width on (it never paid off in the benchmark).
FUSION_MIN_QUBITS = 64
#: Narrower circuits run on one thread.
PARALLEL_MIN_QUBITS = 20


def thread_cap() -> int | None:
    """``QLATTICE_AER_THREADS`` as a positive integer, else None (no cap)."""
    try:
        value = int(os.environ.get(AER_THREADS_ENV, ""))
    except ValueError:
        return None
    return value if value >= 1 else None


def runnable_processes() -> int | None:
    """Processes running or ready to run right now (``/proc/loadavg``), this one included."""
    try:
        with open("/proc/loadavg") as fh:
            return int(fh.read().split()[3].split("/")[0])
    except (OSError, IndexError, ValueError):
        return None


def machine_busy(cores: int | None = None) -> bool:
    """True when other work already occupies the cores: more runnable processes than
    cores besides this one (instantaneous), else the 1-minute load average."""
    cores = cores or os.cpu_count() or 1
    running = runnable_processes()
    if running is not None:
        return running - 1 >= cores
    try:
        return os.getloadavg()[0] >= cores - 0.5
    except (OSError, AttributeError):
        return False


def aer_options(method: str, num_qubits: int, device: str = "CPU") -> dict:
    """AerSimulator options for a circuit of ``num_qubits`` on ``method``/``device``."""
    options: dict = {"method": method, "device": device}
    options["fusion_enable"] = num_qubits >= FUSION_MIN_QUBITS
    if device == "CPU":
        single = num_qubits < PARALLEL_MIN_QUBITS or machine_busy()
        cap = thread_cap()
        options["max_parallel_threads"] = 1 if single else (cap or 0)
    return options


def describe(options: dict) -> str:
    threads = options.get("max_parallel_threads", 0)
    count = "all threads" if threads == 0 else ("1 thread" if threads == 1 else f"{threads} threads")
    return (f"{options['method']} on {options['device']}, fusion "
            f"{'on' if options.get('fusion_enable', True) else 'off'}, {count}")
