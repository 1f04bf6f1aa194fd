"""Shared fixtures (the embedded reference scenario) and the markers' skips.

A test marked ``ros`` or ``aer`` is skipped, with the reason, where that extra is not
installed, so the suite also runs on a core-only install.
"""

import importlib.util

import pytest

from qlattice_planner.scenario import default_scenario_path, load_scenario

#: Marker -> (module it needs, what installs it).
NEEDS = {"ros": ("rclpy", "the ros extra (ROS 2 Jazzy wheels)"),
         "aer": ("qiskit_aer", "the aer extra (qiskit-aer)")}


def pytest_collection_modifyitems(config, items):
    missing = {mark: f"{module} is not installed: {what}"
               for mark, (module, what) in NEEDS.items()
               if importlib.util.find_spec(module) is None}
    for item in items:
        for mark, reason in missing.items():
            if mark in item.keywords:
                item.add_marker(pytest.mark.skip(reason=reason))


@pytest.fixture(scope="session")
def paper():
    """The reference scenario of the paper (4x8, {low, high}, depth 3)."""
    return load_scenario(default_scenario_path())
