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


def _arguments(tree) -> dict:
    """DeclareLaunchArgument name -> its default_value node."""
    out = {}
    for call in ast.walk(tree):
        if isinstance(call, ast.Call) and getattr(call.func, "id", "") == "DeclareLaunchArgument":
            name = call.args[0].value
            out[name] = next(kw.value for kw in call.keywords if kw.arg == "default_value")
    return out


def test_launch_declares_what_a_nav2_bringup_passes_and_starts_a_lifecycle_node():
    tree = ast.parse(LAUNCH.read_text())
    assert {"namespace", "node_name", "use_sim_time", "autostart", "params_file", "log_level",
            "backend"} <= set(_arguments(tree))
    nodes = [call for call in ast.walk(tree) if isinstance(call, ast.Call)
             and getattr(call.func, "id", "") in ("Node", "LifecycleNode")]
    assert [n.func.id for n in nodes] == ["LifecycleNode"]
    keywords = {kw.arg for kw in nodes[0].keywords}
    assert {"name", "namespace", "parameters", "arguments"} <= keywords


def test_launch_defaults_are_the_parameter_file_s():
    """No launch argument hard-codes a node parameter's value: the defaults are read from
    config/planner.yaml (the one source of defaults)."""
    import yaml

    from qlattice_planner.params import PARAMETERS, config_dir, default
    tree = ast.parse(LAUNCH.read_text())
    helper = next(n for n in tree.body if isinstance(n, ast.FunctionDef)
                  and n.name == "planner_default")
    namespace: dict = {"yaml": yaml}
    exec(compile(ast.Module([helper], []), str(LAUNCH), "exec"), namespace)
    planner_yaml = str(config_dir() / "planner.yaml")
    assert namespace["planner_default"](planner_yaml, "backend") == default("backend")
    assert namespace["planner_default"](planner_yaml, "autostart") == \
        str(default("autostart")).lower()
    literals = [name for name, value in _arguments(tree).items()
                if name in PARAMETERS and isinstance(value, ast.Constant)]
    assert literals == [], literals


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
