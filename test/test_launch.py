"""The launch file: always compiled and checked for generate_launch_description; imported when
launch_ros is installed (it is not on PyPI, so usually only on a ROS 2 install)."""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path

import pytest

LAUNCH = Path(__file__).resolve().parents[1] / "launch" / "qlattice_planner.launch.py"


def test_launch_file_compiles_and_defines_generate_launch_description():
    source = LAUNCH.read_text()
    compile(source, str(LAUNCH), "exec")
    tree = ast.parse(source)
    funcs = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert "generate_launch_description" in funcs
    assert not funcs["generate_launch_description"].args.args
    # the node it starts and the parameter file it passes
    assert "qlattice_planner_node" in source and "planner.yaml" in source


def test_launch_file_imports_and_builds_a_description():
    pytest.importorskip("launch")
    pytest.importorskip("launch_ros")
    spec = importlib.util.spec_from_file_location("qlattice_planner_launch", LAUNCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    from ament_index_python.packages import PackageNotFoundError
    try:
        description = module.generate_launch_description()
    except PackageNotFoundError:
        pytest.skip("qlattice_planner is not installed in an ament index (colcon install)")
    from launch import LaunchDescription
    assert isinstance(description, LaunchDescription)
