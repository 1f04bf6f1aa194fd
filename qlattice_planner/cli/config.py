"""The planner settings of the ``plan`` and ``sweep`` options."""

from __future__ import annotations

import argparse

from ..params import default
from ..planning import PlannerConfig
from .args import param_option
from .output import UsageError


def _noise_model(args: argparse.Namespace) -> str:
    """The ``--noise`` terms as one ``noise_model`` string (validated: one line on error)."""
    from ..noise import NoiseSpecError, parse_noise
    try:
        spec = parse_noise(args.noise or [default("noise_model")])
    except NoiseSpecError as exc:
        raise UsageError(f"--noise: {exc}") from None
    return "" if spec is None else spec.text


def planner_config(args: argparse.Namespace) -> PlannerConfig:
    """The PlannerConfig of ``plan`` and ``sweep`` options."""
    return PlannerConfig(backend=args.backend, auto_emulator=args.auto_emulator,
                         policy=args.policy, iterations=args.iterations,
                         schedule=tuple(args.schedule), shots=args.shots,
                         seed=None if args.seed is None or args.seed < 0 else args.seed,
                         max_attempts=args.max_attempts, max_qubits=args.max_qubits,
                         gate_level_max_qubits=args.gate_level_max_qubits,
                         gate_level_max_seconds=args.gate_level_max_seconds,
                         max_memory_mb=args.max_memory_mb, counting_qubits=args.counting_qubits,
                         device=args.device, noise_model=_noise_model(args))


def backend_options(p: argparse.ArgumentParser) -> None:
    """Options shared by plan and sweep; each declared once as a parameter
    (:mod:`qlattice_planner.params.schema`), defaults from config/planner.yaml."""
    param_option(p, "--backend", "backend",
                 help="auto: gate-level statevector up to --gate-level-max-qubits, else emulated")
    param_option(p, "--auto-emulator", "auto_emulator")
    param_option(p, "--shots", "shots")
    param_option(p, "--seed", "seed", help="-1: random")
    param_option(p, "--device", "device")
    param_option(p, "--max-qubits", "max_qubits",
                 help="refuse problems whose full gate-level circuit is wider")
    param_option(p, "--gate-level-max-qubits", "gate_level_max_qubits")
    param_option(p, "--gate-level-max-seconds", "gate_level_max_seconds",
                 help="auto: gate-level only when the run is estimated within this; 0: any")
    param_option(p, "--max-memory-mb", "max_memory_mb",
                 help="refuse runs estimated above this; 0: 75%% of the free memory")
    param_option(p, "--counting-qubits", "counting_qubits",
                 help="phase bits of --policy counting; 0: automatic")
    p.add_argument("--noise", action="append", default=[], metavar="TERM",
                   help="gate-level noise, repeatable: depolarizing:P1,P2, readout:P or "
                        "device:NAME (offline fake IBM device); default: noise_model of "
                        "config/planner.yaml (none)")
