"""The options every study shares: ``--workers``, ``--cluster``, ``--checkpoint``.

A study's points are tasks (:mod:`qlattice_planner.tasks`): ``--workers 1`` runs them in
this process; more run on a local Dask cluster of that many worker processes (default:
the cores), ``--cluster ADDRESS`` on an existing scheduler. ``--checkpoint FILE`` records
each finished task and resumes from it; its header must match the study's arguments.
"""

from __future__ import annotations

import argparse
import secrets
from pathlib import Path
from typing import Any

from ..tasks import Checkpoint, EngineOptions, TaskEngine
from .args import positive_int


def add_task_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("workers and checkpoints (the same output for any worker count)")
    g.add_argument("--workers", type=positive_int, default=None,
                   help="worker processes of a local Dask cluster (default: the cores; 1: in "
                        "this process, no engine started)")
    g.add_argument("--cluster", default=None, metavar="ADDRESS",
                   help="run on an existing Dask scheduler, e.g. tcp://host:8786")
    g.add_argument("--checkpoint", type=Path, default=None, metavar="FILE",
                   help="append each finished task here (JSON lines, fsynced); rerun with the "
                        "same file and arguments to resume")


def study_seed(args: argparse.Namespace, name: str = "seed") -> int:
    """The study's seed: ``--seed``, else the one a checkpoint being resumed drew, else a
    fresh random one (reported, so the run can be repeated)."""
    value = getattr(args, name)
    if value is not None and value >= 0:
        return int(value)
    if args.checkpoint is not None:
        stored = Checkpoint.stored_arguments(args.checkpoint) or {}
        if isinstance(stored.get(name), int):
            return int(stored[name])
    return secrets.randbits(31)


def task_engine(args: argparse.Namespace, study: str, arguments: dict[str, Any],
                label: str) -> TaskEngine:
    """The engine of the options, with the checkpoint of ``study`` opened and checked
    against ``arguments`` (CheckpointError, one line, when it was written with others)."""
    if args.cluster is not None and args.workers is not None:
        raise ValueError("--cluster and --workers exclude each other: the cluster has its "
                         "own workers")
    checkpoint = (Checkpoint(args.checkpoint, study, arguments)
                  if args.checkpoint is not None else None)
    return TaskEngine(EngineOptions(workers=args.workers, cluster=args.cluster, label=label),
                      checkpoint)


__all__ = ["add_task_args", "study_seed", "task_engine"]
