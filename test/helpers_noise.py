"""The small two-class scenario file that test_noise.py and test_noise_tasks.py sweep.

A 4x8 lattice, classes low/high, depth 2, one goal at (1, 2), no obstacles; each test file
passes its own primitive lists (their solution counts differ, each file checks its own).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml


def write_small_scenario(root: Path, primitives: dict[str, list[dict[str, Any]]]) -> Path:
    """Write ``prims.yaml`` (the given primitives, speeds 0.5 and 1.0 m/s) and
    ``small.yaml`` (the scenario naming it) into ``root``; return the scenario's path."""
    (root / "prims.yaml").write_text(yaml.safe_dump(
        {"classes": ["low", "high"], "speeds_mps": {"low": 0.5, "high": 1.0},
         "primitives": primitives}))
    (root / "small.yaml").write_text(yaml.safe_dump(
        {"name": "small", "lattice": {"width": 4, "height": 8, "classes": ["low", "high"]},
         "primitives": "prims.yaml", "start": [0, 0, "low"], "goals": [[1, 2]], "depth": 2,
         "obstacles": []}))
    return root / "small.yaml"
