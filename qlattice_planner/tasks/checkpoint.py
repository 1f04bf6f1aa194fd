"""The checkpoint of a study: append-only JSON lines, one per finished task, fsynced.

The first line names the study and its arguments; every further line is one task's
result under its key::

    {"checkpoint": 1, "study": "noise-sweep", "arguments": {...}}
    {"key": "p2=0.001", "result": {...}}

Rerunning with the same file and the same arguments skips the tasks already in it;
other arguments are refused with one line that names them (a checkpoint is never
mixed). A run killed while writing leaves at most a partial last line, which is
dropped on resume.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from ..results import ErrorCode, FixedCodeError

FORMAT_VERSION = 1


class CheckpointError(FixedCodeError, ValueError):
    """A checkpoint that does not belong to this study or these arguments (one line)."""

    CODE = ErrorCode.INVALID_PARAMETER


def _canonical(value: Any) -> Any:
    """Arguments as JSON would give them back (tuples are lists), to compare exactly."""
    return json.loads(json.dumps(value, sort_keys=True))


class Checkpoint:
    """One study's checkpoint file (see the module docstring).

    Parameters
    ----------
    path : Path
    study : str
        The study's name (``noise-sweep``, ``nav2-protocol``, ...).
    arguments : dict
        Everything the results depend on (JSON-able); a file written with other
        arguments is refused.
    """

    def __init__(self, path: Path, study: str, arguments: dict[str, Any]) -> None:
        self.path = Path(path)
        self.study = study
        self.arguments = _canonical(arguments)
        self.done: dict[str, Any] = {}
        self._load()

    def _load(self) -> None:
        if not self.path.exists() or self.path.stat().st_size == 0:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._write_line({"checkpoint": FORMAT_VERSION, "study": self.study,
                              "arguments": self.arguments}, truncate=True)
            return
        raw = self.path.read_bytes()
        lines = raw.split(b"\n")
        complete = lines[:-1] if not raw.endswith(b"\n") else lines
        if not raw.endswith(b"\n"):   # a run killed mid-write: drop the partial line
            with open(self.path, "r+b") as fh:
                fh.truncate(len(raw) - len(lines[-1]))
        header = self._header(complete[0] if complete else b"")
        self._check(header)
        for number, line in enumerate(complete[1:], start=2):
            if not line.strip():
                continue
            try:
                entry = json.loads(line)
                self.done[str(entry["key"])] = entry["result"]
            except (ValueError, KeyError, TypeError):
                raise CheckpointError(f"{self.path}: line {number} is not a task result") from None

    def _header(self, line: bytes) -> dict[str, Any]:
        try:
            header = json.loads(line)
            if not isinstance(header, dict) or "checkpoint" not in header:
                raise ValueError
        except ValueError:
            raise CheckpointError(f"{self.path} is not a qlattice_planner checkpoint") from None
        return header

    def _check(self, header: dict[str, Any]) -> None:
        if header.get("study") != self.study:
            raise CheckpointError(f"{self.path} is the checkpoint of {header.get('study')!r}, "
                                  f"not of {self.study!r}")
        theirs = header.get("arguments") or {}
        differ = sorted(k for k in set(theirs) | set(self.arguments)
                        if theirs.get(k) != self.arguments.get(k))
        if differ:
            shown = ", ".join(f"{k} {theirs.get(k)!r} there, {self.arguments.get(k)!r} now"
                              for k in differ[:4])
            raise CheckpointError(f"{self.path} was written with other arguments ({shown}); "
                                  "use another --checkpoint file or the same arguments")

    def _write_line(self, obj: dict[str, Any], truncate: bool = False) -> None:
        data = (json.dumps(obj, separators=(",", ":"), allow_nan=True) + "\n").encode()
        fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | (os.O_TRUNC if truncate else os.O_APPEND),
                     0o644)
        try:
            os.write(fd, data)
            os.fsync(fd)
        finally:
            os.close(fd)

    @staticmethod
    def stored_arguments(path: Path) -> dict[str, Any] | None:
        """The arguments in the header of the checkpoint at ``path`` (None: no such file,
        or no header yet), e.g. to adopt the seed a first run drew at random."""
        try:
            with open(path, "rb") as fh:
                header = json.loads(fh.readline())
        except (OSError, ValueError):
            return None
        return header.get("arguments") if isinstance(header, dict) else None

    @staticmethod
    def stored_results(path: Path) -> dict[str, Any]:
        """Every complete task line of the checkpoint at ``path``, by key, without
        checking its arguments (to report on what a run recorded)."""
        done: dict[str, Any] = {}
        try:
            lines = Path(path).read_bytes().split(b"\n")[1:]
        except OSError:
            return done
        for line in lines:
            try:
                entry = json.loads(line)
                done[str(entry["key"])] = entry["result"]
            except (ValueError, KeyError, TypeError):
                continue
        return done

    def record(self, key: str, encoded: Any) -> None:
        """Append one finished task (fsynced before returning)."""
        if key in self.done:
            return
        self._write_line({"key": key, "result": encoded})
        self.done[key] = encoded


__all__ = ["Checkpoint", "CheckpointError"]
