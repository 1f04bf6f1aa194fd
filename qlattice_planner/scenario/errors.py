"""The one error type of malformed scenario and primitive files."""

from __future__ import annotations

from ..results import ErrorCode


class ScenarioError(ValueError):
    """A scenario or primitive file is malformed; names the offending key.

    ``str(error)`` is a single line such as
    ``paper.yaml: depth: must be an integer >= 1, got 0``.
    """

    def __init__(self, key: str, message: str, source: str | None = None) -> None:
        self.key = key
        self.message = message
        self.source = source
        prefix = f"{source}: " if source else ""
        super().__init__(f"{prefix}{key}: {message}")

    def with_source(self, source: str) -> ScenarioError:
        return ScenarioError(self.key, self.message, source if self.source is None else self.source)


class StartOccupiedError(ScenarioError):
    """The start cell is occupied at step boundary 0 (by C_obs or a moving obstacle):
    the request's answer is ``ErrorCode.START_OCCUPIED``."""

    @property
    def code(self) -> ErrorCode:
        return ErrorCode.START_OCCUPIED

    def with_source(self, source: str) -> StartOccupiedError:
        return StartOccupiedError(self.key, self.message,
                                  source if self.source is None else self.source)
