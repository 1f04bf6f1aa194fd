"""package.xml names every ROS package and Python library the installed code imports
(read from the package's and the launch file's imports with ``ast``), so rosdep installs
what ``ros2 run`` / ``ros2 launch`` need on a real Jazzy system."""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: Python import -> rosdep key (None: no key; installed with pip, said in package.xml).
PYTHON_KEYS = {"numpy": "python3-numpy", "scipy": "python3-scipy", "yaml": "python3-yaml",
               "PIL": "python3-pil", "matplotlib": "python3-matplotlib", "tqdm": "python3-tqdm",
               "qiskit": None, "qiskit_aer": None, "qiskit_ibm_runtime": None,
               "qdk": None,          # optional (the [ft] extra), imported lazily
               "distributed": None,  # optional (the [distributed] extra), imported lazily
               # optional (the [commonroad] extra), imported lazily
               "commonroad": None, "commonroad_dc": None, "commonroad_route_planner": None,
               "vehiclemodels": None, "shapely": None}
ROS_PACKAGES = ("rclpy", "launch", "launch_ros", "ament_index_python")


def _imports() -> set[str]:
    files = list((ROOT / "qlattice_planner").rglob("*.py")) + list((ROOT / "launch").glob("*.py"))
    found = set()
    for path in files:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split(".")[0])
    return found - set(sys.stdlib_module_names) - {"qlattice_planner"}


def test_every_import_has_its_exec_depend():
    depends = {e.text for e in ET.parse(ROOT / "package.xml").getroot().iter("exec_depend")}
    text = (ROOT / "package.xml").read_text()
    missing = []
    for name in sorted(_imports()):
        if name.endswith(("_msgs", "_interfaces")) or name in ROS_PACKAGES:
            if name not in depends:
                missing.append(name)
        elif name in PYTHON_KEYS:
            key = PYTHON_KEYS[name]
            if key is not None and key not in depends:
                missing.append(key)
            if key is None and name.replace("_", "-") not in text:
                missing.append(f"{name} (mentioned for pip)")
        else:
            missing.append(f"{name} (unknown: add it to PYTHON_KEYS)")
    assert missing == []
