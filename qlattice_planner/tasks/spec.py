"""A task: a module-level function and its plain-data arguments, under a stable key."""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

R = TypeVar("R")


@dataclass(frozen=True)
class Task(Generic[R]):
    """One independent unit of a study.

    Attributes
    ----------
    key : str
        Unique within the study and stable across runs (it names the task in the
        checkpoint), e.g. ``"p2=0.001"`` or ``"100by100_10/pair-017/GridBased"``.
    fn : callable
        A module-level function (workers import it by name), pure in its arguments: the
        same arguments give the same result wherever and whenever it runs.
    args : tuple
        Plain, picklable data (numbers, strings, tuples, frozen dataclasses), a seed
        among them where the task draws random numbers.
    """

    key: str
    fn: Callable[..., R]
    args: tuple = ()

    def run(self) -> R:
        return self.fn(*self.args)


@dataclass(frozen=True)
class Codec(Generic[R]):
    """How a study's results go into the checkpoint and come back, exactly.

    ``decode(encode(r)) == r`` must hold (JSON keeps floats exactly), so a resumed
    run's output equals an uninterrupted one's.
    """

    encode: Callable[[R], Any]
    decode: Callable[[Any], R]


def task_seed(study_seed: int, key: str) -> int:
    """A task's own seed, from the study's seed and the task's key only (not from the
    order tasks run in or where): a 31-bit integer."""
    digest = hashlib.sha256(f"{int(study_seed)}\x1f{key}".encode()).digest()
    return int.from_bytes(digest[:4], "little") & 0x7FFFFFFF


__all__ = ["Codec", "Task", "task_seed"]
