"""The one error of the noise package."""

from __future__ import annotations

from ..results import ErrorCode, FixedCodeError


class NoiseSpecError(FixedCodeError, ValueError):
    """A noise model that cannot be parsed or refers to an unknown device (one line)."""

    CODE = ErrorCode.INVALID_PARAMETER
