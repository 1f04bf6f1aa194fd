"""Scenario files: the planning problem every tool reads."""

from .errors import ScenarioError
from .loader import DEFAULT_CLASS, load_primitive_file, load_scenario, parse_scenario
from .model import Goal, Scenario
from .paths import config_dir, default_scenario_path

__all__ = ["DEFAULT_CLASS", "Goal", "Scenario", "ScenarioError", "config_dir",
           "default_scenario_path", "load_primitive_file", "load_scenario", "parse_scenario"]
