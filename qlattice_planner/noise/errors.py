"""The one error of the noise package."""


class NoiseSpecError(ValueError):
    """A noise model that cannot be parsed or refers to an unknown device (one line)."""
