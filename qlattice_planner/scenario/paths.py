"""Locate the shipped ``config/`` folder in a checkout, a pip or a colcon install."""

from __future__ import annotations

from pathlib import Path

from ..params.files import config_dir

__all__ = ["config_dir", "default_scenario_path"]


def default_scenario_path() -> Path:
    """The embedded reference scenario of the paper."""
    return config_dir() / "scenarios" / "paper.yaml"
