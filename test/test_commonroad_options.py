"""The CommonRoad settings' one source of truth: config/commonroad.yaml declares exactly
the settings of commonroad/options.py, each default passes its own check, and the command
line and the planner take their defaults from the file (none written in argparse)."""

from __future__ import annotations

import pytest
import yaml

from qlattice_planner.cli import build_parser
from qlattice_planner.cli.main import timeout_option
from qlattice_planner.commonroad import options
from qlattice_planner.params.files import config_dir
from qlattice_planner.vehicle import VehicleType


def test_the_file_declares_exactly_the_settings():
    data = yaml.safe_load((config_dir() / options.OPTIONS_FILE).read_text())
    assert set(data[options.OPTIONS_KEY]) == set(options.PARAMETERS)
    for name, param in options.PARAMETERS.items():
        assert param.check(data[options.OPTIONS_KEY][name]) == options.default(name)


def test_defaults_are_the_files_values():
    raw = options.file_defaults()
    opts = options.RoadPlanOptions.defaults()
    assert opts.planner is options.RoadPlannerKind(raw["planner"])
    assert (opts.depth, opts.timeout_s, opts.horizon_steps) == \
        (raw["depth"], raw["timeout_s"], raw["horizon_steps"])
    assert opts.vehicle_type is VehicleType(raw["vehicle_type"])
    assert opts.seed == (None if raw["seed"] < 0 else raw["seed"])


def test_a_changed_file_changes_every_default(monkeypatch):
    """The file is the only place: other values there reach the options, the command
    line's help and the command's time bound."""
    changed = dict(options.file_defaults(), depth=2, timeout_s=7.5, planner="astar")
    monkeypatch.setattr(options, "file_defaults", lambda: changed)
    opts = options.RoadPlanOptions.defaults()
    assert (opts.depth, opts.timeout_s, opts.planner) == (2, 7.5, options.RoadPlannerKind.ASTAR)
    assert timeout_option(["commonroad", "x.xml"]) == 7.5
    assert timeout_option(["commonroad", "x.xml", "--timeout", "3"]) == 3.0
    help_text = _help()
    assert "(default 2)" in help_text and "(default 7.5)" in help_text


def _help() -> str:
    parser = build_parser(["commonroad"])
    sub = next(a for a in parser._actions if a.dest == "command")
    return sub.choices["commonroad"].format_help()


def test_no_default_is_written_in_the_parser():
    """Every setting's option defaults to None (not given), so the file's value is used."""
    parser = build_parser(["commonroad"])
    args = parser.parse_args(["commonroad", "x.xml"])
    for name in ("planner", "depth", "timeout_s", "seed"):
        assert getattr(args, name) is None
    given = parser.parse_args(["commonroad", "x.xml", "--depth", "4", "--planner", "astar"])
    assert (given.depth, given.planner) == (4, "astar")


@pytest.mark.parametrize("name, value", [("depth", 0), ("timeout_s", -1.0), ("planner", "dijkstra"),
                                         ("vehicle_type", 9)])
def test_a_bad_value_is_one_line_naming_the_setting(name, value):
    with pytest.raises(ValueError, match=name) as info:
        options.RoadPlanOptions.defaults().replaced(**{name: value})
    assert "\n" not in str(info.value)


def test_cli_refuses_a_bad_value_with_status_2(capsys):
    from qlattice_planner.cli import main
    assert main(["commonroad", "x.xml", "--depth", "0"]) == 2
    err = capsys.readouterr().err
    assert "depth" in err and len(err.strip().splitlines()) == 1
