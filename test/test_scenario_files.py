"""Scenario file format: the shipped files, the file forms, and every malformed case."""

from __future__ import annotations

import copy
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers_lattice import PrimSpec, Spec, build_scenario, lattice_specs, naive_solutions, write_scenario
from hypothesis import given, settings
from hypothesis import strategies as st

from qlattice_planner.classical import enumerate_sequences
from qlattice_planner.cli import main
from qlattice_planner.lattice import Configuration
from qlattice_planner.scenario import (
    Goal,
    ScenarioError,
    default_scenario_path,
    load_primitive_file,
    load_scenario,
)

CONFIG = Path(__file__).resolve().parents[1] / "config"
PAPER = CONFIG / "scenarios" / "paper.yaml"

#: The example of the issue (the file-format contract), with classes.
EXAMPLE = {
    "lattice": {"width": 4, "height": 8, "classes": ["low", "high"]},
    "primitives": {
        "low": [{"dx": 0, "dy": 1, "to": "low"},
                {"dx": 1, "dy": 2, "to": "high", "cells": [[1, 1], [1, 2]], "cost": 2.5}],
        "high": [{"dx": 0, "dy": 2, "to": "low"}],
    },
    "start": [0, 0, "low"],
    "goals": [[1, 5]],
    "depth": 3,
    "obstacles": [[2, 3], [0, 4]],
}
EXAMPLE_SPEC = Spec(4, 8, ["low", "high"],
                    [[PrimSpec(0, 1, 0), PrimSpec(1, 2, 1, [(1, 1), (1, 2)], 2.5)],
                     [PrimSpec(0, 2, 0)]],
                    (0, 0, 0), [(1, 5, None)], 3, {(2, 3), (0, 4)})

#: The same without classes: a plain primitive list and [x, y] cells.
PLAIN = {
    "lattice": {"width": 3, "height": 3},
    "primitives": [{"dx": 1, "dy": 0}, {"dx": 0, "dy": 1}, {"dx": 1, "dy": 1, "cost": 1}],
    "start": [0, 0],
    "goals": [[2, 2]],
    "depth": 3,
    "obstacles": [[1, 1]],
}
PLAIN_SPEC = Spec(3, 3, None, [[PrimSpec(1, 0, 0), PrimSpec(0, 1, 0), PrimSpec(1, 1, 0, None, 1)]],
                  (0, 0, 0), [(2, 2, None)], 3, {(1, 1)})


def _write(tmp_path: Path, data, name: str = "scenario.yaml") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    return path


def _solution_set(scenario) -> set:
    return {tuple(s) for s in enumerate_sequences(scenario).solutions}


# ---------------------------------------------------------------- shipped and valid files

def test_paper_file():
    s = load_scenario(PAPER)
    assert (s.lattice.width, s.lattice.height, s.lattice.classes) == (4, 8, ("low", "high"))
    assert s.start == Configuration(0, 0, 0)
    assert s.goals == (Goal(1, 5, None),)
    assert s.depth == 3 and not s.occupied.any() and s.name == "paper"
    assert [len(p) for p in s.primitives.by_class] == [6, 6]
    assert s.primitives.speeds_mps == (0.5, 1.0)
    for p in s.primitives:  # defaults: Euclidean cost, straight swept cells ending at (dx, dy)
        assert p.cost == pytest.approx(math.hypot(p.dx, p.dy))
        assert p.cells[-1] == (p.dx, p.dy) and len(p.cells) == max(abs(p.dx), abs(p.dy))
    assert default_scenario_path().resolve() == PAPER.resolve()


def test_issue_example_inline(tmp_path):
    s = load_scenario(_write(tmp_path, EXAMPLE))
    assert s.lattice.classes == ("low", "high") and s.name == "scenario"
    assert s.primitives.primitive(0, 2).cells == ((1, 1), (1, 2))
    assert s.primitives.primitive(0, 2).cost == 2.5
    assert s.primitives.primitive(1, 1).cost == 2.0
    assert sorted(s.obstacles) == [(0, 4), (2, 3)]
    assert s.goals == (Goal(1, 5, None),)
    assert s.goal_mask.sum() == 2  # any class
    naive = naive_solutions(EXAMPLE_SPEC)
    assert naive  # e.g. (0,1) -> (1,2)->high -> (0,2)->low reaches (1,5)
    assert _solution_set(s) == set(naive)


def test_primitives_in_separate_file_with_classes(tmp_path):
    prim_dir = tmp_path / "primitives"
    prim_dir.mkdir()
    (prim_dir / "set.yaml").write_text(yaml.safe_dump(
        {"classes": ["low", "high"], "speeds_mps": [0.5, 2.0],
         "primitives": EXAMPLE["primitives"]}))
    data = dict(EXAMPLE, primitives="primitives/set.yaml")
    s = load_scenario(_write(tmp_path, data))
    inline = load_scenario(_write(tmp_path, EXAMPLE, "inline.yaml"))
    scen_dir = tmp_path / "scenarios"
    scen_dir.mkdir()
    assert s.primitives.by_class == inline.primitives.by_class
    assert s.primitives.speeds_mps == (0.5, 2.0)
    # relative to the scenario file, not the working directory
    data["primitives"] = "../primitives/set.yaml"
    assert load_scenario(_write(scen_dir, data)).primitives.by_class == inline.primitives.by_class
    # an absolute path works too
    data["primitives"] = str(prim_dir / "set.yaml")
    assert load_scenario(_write(scen_dir, data)).primitives.by_class == inline.primitives.by_class
    # the file alone
    assert load_primitive_file(prim_dir / "set.yaml").classes == ("low", "high")


def test_no_classes_form(tmp_path):
    s = load_scenario(_write(tmp_path, PLAIN))
    assert s.lattice.num_classes == 1 and s.lattice.classes == ("default",)
    assert s.start == Configuration(0, 0, 0) and s.goals == (Goal(2, 2, None),)
    assert s.bits_per_step == 2 and s.search_space == 64
    naive = naive_solutions(PLAIN_SPEC)
    # by hand: (2,2) in 3 steps needs R, U and the diagonal; (1,1) is blocked, so only
    # R, diagonal, U and U, diagonal, R remain, each costing 1 + 1 + 1
    assert naive == {(1, 3, 2): 3.0, (2, 3, 1): 3.0}
    assert _solution_set(s) == set(naive)


def test_no_classes_primitives_in_own_file_as_plain_list(tmp_path):
    (tmp_path / "plain_prims.yaml").write_text(yaml.safe_dump(PLAIN["primitives"]))
    s = load_scenario(_write(tmp_path, dict(PLAIN, primitives="plain_prims.yaml")))
    assert _solution_set(s) == set(naive_solutions(PLAIN_SPEC))
    (tmp_path / "plain_prims2.yaml").write_text(yaml.safe_dump({"primitives": PLAIN["primitives"]}))
    s2 = load_scenario(_write(tmp_path, dict(PLAIN, primitives="plain_prims2.yaml")))
    assert s2.primitives.by_class == s.primitives.by_class


def test_goal_with_null_or_named_class(tmp_path):
    data = copy.deepcopy(EXAMPLE)
    data["goals"] = [[1, 5, None], [3, 7, "high"]]
    s = load_scenario(_write(tmp_path, data))
    assert s.goals == (Goal(1, 5, None), Goal(3, 7, 1))
    assert s.goal_mask.sum() == 3


@pytest.mark.parametrize("separate", [False, True])
@given(spec=lattice_specs(), null_goal=st.booleans())
@settings(max_examples=60, deadline=None)
def test_yaml_round_trip_equals_objects(separate, spec, null_goal):
    """A spec written as YAML loads to the same problem as the objects built directly."""
    with tempfile.TemporaryDirectory() as tmp:
        loaded = load_scenario(write_scenario(spec, Path(tmp), separate, null_goal))
    built = build_scenario(spec)
    assert loaded.lattice == built.lattice
    assert loaded.primitives.by_class == built.primitives.by_class
    assert loaded.start == built.start and loaded.goals == built.goals
    assert loaded.depth == built.depth
    assert np.array_equal(loaded.occupied, built.occupied)
    for name in ("valid", "next", "cost"):
        assert np.array_equal(getattr(loaded.tables, name), getattr(built.tables, name))


# ---------------------------------------------------------------- malformed files

def _mutated(**changes):
    data = copy.deepcopy(EXAMPLE)
    for key, value in changes.items():
        if value is _DELETE:
            del data[key]
        else:
            data[key] = value
    return data


_DELETE = object()


def _prims(low=None, high=None):
    p = copy.deepcopy(EXAMPLE["primitives"])
    if low is not None:
        p["low"] = low
    if high is not None:
        p["high"] = high
    return p


def _high(**entry):
    """The example with its one ``high`` primitive changed (``_DELETE`` removes a key)."""
    prim = {"dx": 0, "dy": 1, "to": "low"}
    prim.update(entry)
    return _mutated(primitives=_prims(high=[{k: v for k, v in prim.items() if v is not _DELETE}]))


def _plain(**changes):
    data = copy.deepcopy(PLAIN)
    data.update(changes)
    return data


#: (id, file contents, key the one-line message must name)
ERROR_CASES = [
    ("yaml-unclosed-flow", "lattice: {width: 4, height: 8\nstart: [0, 0]\n", "yaml"),
    ("yaml-bad-indent", "lattice:\n  width: 4\n height: 8\n", "yaml"),
    ("yaml-tab", "lattice:\n\twidth: 4\n", "yaml"),
    ("empty-file", "", "scenario"),
    ("not-a-mapping", "- 1\n- 2\n", "scenario"),
    ("missing-lattice", _mutated(lattice=_DELETE), "lattice"),
    ("missing-primitives", _mutated(primitives=_DELETE), "primitives"),
    ("missing-start", _mutated(start=_DELETE), "start"),
    ("missing-goals", _mutated(goals=_DELETE), "goals"),
    ("missing-depth", _mutated(depth=_DELETE), "depth"),
    ("unknown-top-level-key", _mutated(colour="red"), "colour"),
    ("lattice-not-mapping", _mutated(lattice=[4, 8]), "lattice"),
    ("lattice-width-missing", _mutated(lattice={"height": 8}), "lattice.width"),
    ("lattice-width-not-int", _mutated(lattice={"width": "4", "height": 8}), "lattice.width"),
    ("lattice-height-float", _mutated(lattice={"width": 4, "height": 8.5}), "lattice.height"),
    ("lattice-zero-size", _mutated(lattice={"width": 0, "height": 8}), "lattice"),
    ("classes-empty", _mutated(lattice={"width": 4, "height": 8, "classes": []}),
     "lattice.classes"),
    ("classes-duplicate", _mutated(lattice={"width": 4, "height": 8, "classes": ["low", "low"]}),
     "lattice.classes"),
    ("primitives-unknown-class", _mutated(primitives=dict(_prims(), medium=[])),
     "primitives.medium"),
    ("primitive-to-unknown-class", _high(to="fast"), "primitives.high[0].to"),
    ("primitive-to-missing", _mutated(primitives=_prims(low=[{"dx": 0, "dy": 1}])),
     "primitives.low[0].to"),
    ("primitive-dx-missing", _high(dx=_DELETE), "primitives.high[0].dx"),
    ("primitive-dy-float", _high(dy=1.5), "primitives.high[0].dy"),
    ("primitive-unknown-key", _high(dz=1), "primitives.high[0]"),
    ("primitive-cells-shape", _high(cells=[[0]]), "primitives.high[0].cells[0]"),
    ("primitive-cell-not-int", _high(cells=[[0, "a"]]), "primitives.high[0].cells[0]"),
    ("primitive-cells-not-list", _high(cells=3), "primitives.high[0].cells"),
    ("primitive-cost-negative", _high(cost=-1), "primitives.high[0].cost"),
    ("primitive-cost-string", _high(cost="cheap"), "primitives.high[0].cost"),
    ("primitive-entry-not-mapping", _mutated(primitives=_prims(high=[[0, 1]])),
     "primitives.high[0]"),
    ("primitive-duplicates-null", _high(dy=0, to="high"), "primitives.high[0]"),
    ("primitives-none-at-all", _mutated(primitives={"low": [], "high": []}), "primitives"),
    ("primitives-list-with-classes", _mutated(primitives=[{"dx": 0, "dy": 1, "to": "low"}]),
     "primitives"),
    ("primitives-class-not-list", _mutated(primitives=_prims(low={"dx": 0, "dy": 1, "to": "low"})),
     "primitives.low"),
    ("start-unknown-class", _mutated(start=[0, 0, "medium"]), "start"),
    ("start-null-class", _mutated(start=[0, 0, None]), "start"),
    ("start-without-class", _mutated(start=[0, 0]), "start"),
    ("start-x-out-of-range", _mutated(start=[4, 0, "low"]), "start"),
    ("start-y-negative", _mutated(start=[0, -1, "low"]), "start"),
    ("start-y-out-of-range", _mutated(start=[0, 8, "low"]), "start"),
    ("start-too-short", _mutated(start=[0]), "start"),
    ("start-too-long", _mutated(start=[0, 0, "low", 1]), "start"),
    ("start-not-list", _mutated(start="origin"), "start"),
    ("start-x-not-int", _mutated(start=["a", 0, "low"]), "start"),
    ("start-on-obstacle", _mutated(start=[2, 3, "low"]), "start"),
    ("goal-unknown-class", _mutated(goals=[[1, 5, "medium"]]), "goals[0]"),
    ("goal-out-of-range", _mutated(goals=[[1, 5], [9, 9]]), "goals[1]"),
    ("goal-negative", _mutated(goals=[[-1, 5]]), "goals[0]"),
    ("goal-on-obstacle", _mutated(goals=[[0, 4]]), "goals[0]"),
    ("goals-empty", _mutated(goals=[]), "goals"),
    ("goals-not-list", _mutated(goals="anywhere"), "goals"),
    ("goals-flat", _mutated(goals=[1, 5]), "goals[0]"),
    ("goal-wrong-shape", _mutated(goals=[[1]]), "goals[0]"),
    ("obstacle-out-of-range", _mutated(obstacles=[[2, 3], [4, 0]]), "obstacles[1]"),
    ("obstacle-negative", _mutated(obstacles=[[0, -2]]), "obstacles[0]"),
    ("obstacle-wrong-shape", _mutated(obstacles=[[2, 3, 1]]), "obstacles[0]"),
    ("obstacles-not-list", _mutated(obstacles=5), "obstacles"),
    ("depth-zero", _mutated(depth=0), "depth"),
    ("depth-negative", _mutated(depth=-2), "depth"),
    ("depth-string", _mutated(depth="three"), "depth"),
    ("depth-float", _mutated(depth=2.5), "depth"),
    ("depth-bool", _mutated(depth=True), "depth"),
    ("depth-null", _mutated(depth=None), "depth"),
    ("name-not-string", _mutated(name=3), "name"),
    ("speeds-wrong-length", _mutated(speeds_mps=[1.0]), "speeds_mps"),
    ("primitives-file-missing", _mutated(primitives="nowhere/primitives.yaml"), "primitives"),
    ("primitives-path-is-dir", _mutated(primitives="."), "primitives"),
    ("plain-primitives-mapping", _plain(primitives={"default": [{"dx": 1, "dy": 0}]}),
     "primitives"),
    ("plain-primitive-to", _plain(primitives=[{"dx": 1, "dy": 0, "to": "low"}]),
     "primitives[0].to"),
    ("plain-start-with-class", _plain(start=[0, 0, "low"]), "start"),
    ("plain-goal-with-class", _plain(goals=[[2, 2, "low"]]), "goals[0]"),
    ("plain-goal-out-of-range", _plain(goals=[[3, 2]]), "goals[0]"),
]


@pytest.mark.parametrize("contents, key", [c[1:] for c in ERROR_CASES],
                         ids=[c[0] for c in ERROR_CASES])
def test_malformed_scenario(tmp_path, capsys, contents, key):
    path = _write(tmp_path, contents)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.key == key
    assert "\n" not in str(info.value)
    # the command line: one line naming the key, exit status 2, no traceback
    assert main(["solutions", str(path), "--json"]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.endswith("\n") and err.count("\n") == 1, err
    assert err.startswith("qlattice-plan: error: ")
    assert f": {key}: " in err, err
    assert "Traceback" not in err


def _write_primitive_file(tmp_path: Path, content) -> Path:
    (tmp_path / "prims.yaml").write_text(content if isinstance(content, str)
                                         else yaml.safe_dump(content))
    return _write(tmp_path, dict(EXAMPLE, primitives="prims.yaml"))


@pytest.mark.parametrize("content, key", [
    ({"classes": ["low", "high"], "primitives": {"low": [{"dx": 0, "dy": 1, "to": "fast"}]}},
     "primitives.low[0].to"),
    ({"classes": ["slow", "fast"], "primitives": {"slow": [{"dx": 0, "dy": 1, "to": "slow"}]}},
     "classes"),
    ({"classes": ["low", "high"]}, "primitives"),
    ("primitives: [unclosed\n", "yaml"),
    ("42\n", "primitives file"),
], ids=["unknown-to", "classes-differ", "no-primitives-key", "bad-yaml", "not-a-mapping"])
def test_malformed_primitive_file(tmp_path, capsys, content, key):
    path = _write_primitive_file(tmp_path, content)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.key == key
    assert main(["astar", str(path)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and f": {key}: " in err and "prims.yaml" in err


def test_primitive_file_with_classes_needs_lattice_classes(tmp_path):
    (tmp_path / "p.yaml").write_text(yaml.safe_dump({"classes": ["low", "high"],
                                                     "primitives": EXAMPLE["primitives"]}))
    path = _write(tmp_path, _plain(primitives="p.yaml"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.key == "lattice.classes"


def test_missing_scenario_file(tmp_path, capsys):
    assert main(["solutions", str(tmp_path / "absent.yaml")]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and ": file: " in err and "absent.yaml" in err
