"""Scenario files: the planning problem every tool reads.

Owns the scenario and primitive file formats (YAML, and Nav2 Smac State Lattice JSON),
their one error type with its one-line messages, the :class:`Scenario` model built from
them, and the embedded reference scenario (:func:`default_scenario_path`; the shipped
``config/`` folder itself is :func:`qlattice_planner.params.config_dir`).

- :mod:`.loader`        scenario and primitive files
- :mod:`.nav2_lattice`  Nav2 lattice primitive files (headings as classes)
- :mod:`.values`        value checks shared by the readers
- :mod:`.moving`        the ``moving_obstacles`` and ``step_duration_s`` keys
- :mod:`.errors`        ScenarioError
- :mod:`.model`         Scenario and Goal
- :mod:`.paths`         the config folder and the embedded reference scenario

May import: results, params, lattice
"""

from .errors import ScenarioError, StartOccupiedError
from .loader import load_primitive_file, load_scenario, parse_scenario
from .model import Goal, Scenario
from .paths import config_dir, default_scenario_path
from .values import DEFAULT_CLASS

__all__ = ["DEFAULT_CLASS", "Goal", "Scenario", "ScenarioError", "StartOccupiedError",
           "config_dir", "default_scenario_path", "load_primitive_file", "load_scenario",
           "parse_scenario"]
