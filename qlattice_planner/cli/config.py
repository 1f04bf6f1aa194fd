"""The planner settings of the ``plan`` and ``sweep`` options."""

from __future__ import annotations

import argparse
from typing import Any

from ..params import PARAMETERS, Target, default, fields_of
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


def parameter_values(args: argparse.Namespace) -> dict[str, Any]:
    """Every parameter's value for this command line: an option made from a parameter
    (:func:`~.args.param_option`, ``dest`` = the parameter's name) where the command has
    one and it was given a value, the flags that turn a parameter off, ``--noise``;
    else the parameter's default from config/planner.yaml."""
    values = {name: param.default for name, param in PARAMETERS.items()}
    values.update({name: getattr(args, name) for name in PARAMETERS
                   if getattr(args, name, None) is not None})
    if hasattr(args, "noise"):
        values["noise_model"] = _noise_model(args)
    for flag, name in (("no_smooth", "smooth_path"), ("no_lattice_fallback", "lattice_fallback")):
        if getattr(args, flag, False):
            values[name] = False
    return values


def planner_config(args: argparse.Namespace) -> PlannerConfig:
    """The PlannerConfig of ``plan`` and ``sweep`` options (:func:`parameter_values`)."""
    values = parameter_values(args)
    return PlannerConfig(**fields_of(Target.LIMITS, values), **fields_of(Target.PLANNER, values))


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
