"""Toy study tasks for test_tasks.py: pure functions of (inputs, seed), importable by the
workers of a local Dask cluster (pytest puts test/ on sys.path, and spawned workers get it)."""

from __future__ import annotations

import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from qlattice_planner.tasks import Codec


@dataclass(frozen=True)
class Draw:
    """One task's result: its inputs and a few random numbers drawn from its seed."""

    key: str
    seed: int
    mean: float
    values: tuple[float, ...]


CODEC = Codec(encode=asdict,
              decode=lambda d: Draw(d["key"], d["seed"], d["mean"], tuple(d["values"])))


def draw(key: str, seed: int, n: int, log: str = "", sleep_s: float = 0.0) -> Draw:
    """n normal numbers from ``seed``; appends ``key`` to ``log`` when done (to count
    completed executions) after ``sleep_s``."""
    time.sleep(sleep_s)
    values = tuple(float(v) for v in np.random.default_rng(seed).normal(size=n))
    if log:
        with open(log, "a") as fh:
            fh.write(key + "\n")
    return Draw(key, seed, float(np.mean(values)), values)


def die_once(key: str, seed: int, marker: str) -> Draw:
    """Kills its own worker process the first time it runs (marker file absent)."""
    path = Path(marker)
    if not path.exists():
        path.write_text(str(os.getpid()))
        os._exit(1)
    return draw(key, seed, 3)
