"""The shipped ``config/`` folder (a checkout, a pip or a colcon install) and its defaults.

``config/planner.yaml`` is the one place every parameter's default is written; the
node, the command line, :class:`~qlattice_planner.planning.PlannerConfig`, the launch
file and the demo take theirs from it.
"""

from __future__ import annotations

import sys
from functools import lru_cache
from pathlib import Path
from typing import Any

import yaml

PACKAGE = "qlattice_planner"
NODE_KEY = "qlattice_planner"
#: The key of planner.yaml: the node in any namespace (an rcl wildcard).
NODE_PATTERN = f"/**/{NODE_KEY}"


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


@lru_cache(maxsize=1)
def planner_defaults() -> dict[str, Any]:
    """Every node parameter with its default, from ``config/planner.yaml``."""
    path = config_dir() / "planner.yaml"
    data = yaml.safe_load(path.read_text())
    try:
        return dict(data[NODE_PATTERN]["ros__parameters"])
    except (KeyError, TypeError):
        raise ValueError(f"{path}: expected {NODE_PATTERN}: ros__parameters") from None


def default(name: str) -> Any:
    """One default; a copy for lists, so callers cannot change the shared value. A dotted name
    (``global_costmap.resolution``) is looked up in the nested blocks, as ROS nests it."""
    value: Any = planner_defaults()
    for key in name.split(".") if name not in value else [name]:
        value = value[key]
    return list(value) if isinstance(value, list) else value
