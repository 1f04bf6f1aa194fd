"""Locate the shipped ``config/`` folder in a checkout, a pip or a colcon install."""

from __future__ import annotations

import sys
from pathlib import Path

PACKAGE = "qlattice_planner"


def config_dir() -> Path:
    """The package's ``config`` folder (source tree first, then ``share/qlattice_planner``)."""
    here = Path(__file__).resolve()
    candidates = [here.parents[2] / "config"]
    candidates += [p / "share" / PACKAGE / "config" for p in here.parents]
    candidates.append(Path(sys.prefix) / "share" / PACKAGE / "config")
    for candidate in candidates:
        if (candidate / "scenarios" / "paper.yaml").is_file():
            return candidate
    raise FileNotFoundError("qlattice_planner config folder not found; searched: "
                            + ", ".join(str(c) for c in candidates))


def default_scenario_path() -> Path:
    """The embedded reference scenario of the paper."""
    return config_dir() / "scenarios" / "paper.yaml"
