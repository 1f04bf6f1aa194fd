"""The one error type of malformed scenario and primitive files."""

from __future__ import annotations

from ..results import ErrorCode, PlanningError


class ScenarioError(PlanningError, ValueError):
    """A scenario or primitive file is malformed; names the offending key.

    ``str(error)`` (and ``message``) is a single line such as
    ``paper.yaml: depth: must be an integer >= 1, got 0``; ``detail`` is the part
    after the key. The code is ``INVALID_PARAMETER`` (:class:`StartOccupiedError`:
    ``START_OCCUPIED``).
    """

    CODE = ErrorCode.INVALID_PARAMETER

    def __init__(self, key: str, detail: str, source: str | None = None) -> None:
        self.key = key
        self.detail = detail
        self.source = source
        prefix = f"{source}: " if source else ""
        super().__init__(self.CODE, f"{prefix}{key}: {detail}")

    def with_source(self, source: str) -> ScenarioError:
        """The same error, named as coming from ``source`` (unless it already names one)."""
        return type(self)(self.key, self.detail, source if self.source is None else self.source)


class StartOccupiedError(ScenarioError):
    """The start cell is occupied at step boundary 0 (by C_obs or a moving obstacle):
    the request's answer is ``ErrorCode.START_OCCUPIED``."""

    CODE = ErrorCode.START_OCCUPIED
