"""Shared fixtures: the embedded reference scenario."""

import pytest

from qlattice_planner.scenario import default_scenario_path, load_scenario


@pytest.fixture(scope="session")
def paper():
    """The reference scenario of the paper (4x8, {low, high}, depth 3)."""
    return load_scenario(default_scenario_path())
