"""The parameter schema is the one source: every parameter declared once with the field it
sets, every default in config/planner.yaml, every settings object built from it.

Independent facts: the YAML file read here with ``yaml`` itself (not through the package),
the dataclasses' own field lists (``dataclasses.fields``), and values chosen here that
differ from every default.
"""

import dataclasses
from collections import Counter

import pytest
import yaml

from qlattice_planner.backends import BackendLimits
from qlattice_planner.cli import build_parser
from qlattice_planner.cli.config import parameter_values, planner_config
from qlattice_planner.mapplan import MapPlanOptions
from qlattice_planner.params import (
    PARAMETERS,
    BackendName,
    DeprecatedNameWarning,
    IterationPolicy,
    Kind,
    Param,
    Target,
    config_dir,
    parameter_table,
)
from qlattice_planner.params import schema as schema_module
from qlattice_planner.planning import PlannerConfig
from qlattice_planner.ros.parameters import NodeParameters, Settings

#: The settings class of each target.
CLASSES = {Target.LIMITS: BackendLimits, Target.PLANNER: PlannerConfig,
           Target.MAP_PLAN: MapPlanOptions, Target.NODE: NodeParameters}
#: The fields that are no parameter: a request's own, or objects built from parameters.
NOT_PARAMETERS = {
    Target.LIMITS: set(),
    Target.PLANNER: {f.name for f in dataclasses.fields(BackendLimits)},  # LIMITS' own
    Target.MAP_PLAN: {"primitives", "config", "timeout_s", "start_class", "moving_obstacles",
                      "footprint_m"},
    Target.NODE: set(),
}
#: Valid values different from the defaults, where the generic choice below cannot know.
SPECIAL = {"primitives_file": "primitives/nav2/5cm_resolution_1m_turning_radius_omni.json",
           "start_class": "h2", "noise_model": "depolarizing:0.001,0.01",
           "device": "CPU", "backend": "ideal", "iteration_policy": "fixed"}


def _yaml_parameters() -> dict:
    data = yaml.safe_load((config_dir() / "planner.yaml").read_text())
    values = data["/**/qlattice_planner"]["ros__parameters"]
    values.pop("global_costmap")  # the hosted costmap's block (COSTMAP_PARAMETERS), no planner's
    return values


def _other_value(p: Param):
    """A valid value of ``p`` that is not its default."""
    if p.name in SPECIAL:
        return SPECIAL[p.name]
    d = p.default
    if p.kind is Kind.BOOL:
        return not d
    if p.choices:
        return next(c for c in p.choices if c != d)
    if p.kind is Kind.STR:
        return "other_" + (d or "name")
    if p.kind is Kind.INT_LIST:
        return [3, 5]
    step = 1 if p.kind is Kind.INT else 0.5
    value = d + step if p.high is None or d + step <= p.high else d - step
    assert p.in_range(value)
    return value


def test_yaml_holds_every_parameter_and_nothing_else_in_the_same_order():
    assert list(_yaml_parameters()) == list(PARAMETERS)


def test_each_field_default_is_the_yaml_default():
    values = _yaml_parameters()
    for target, cls in CLASSES.items():
        by_field = {f.name: f for f in dataclasses.fields(cls)}
        for p in PARAMETERS.values():
            if p.target is not target or target is Target.NODE:  # NODE fields: no defaults
                continue
            f = by_field[p.field_name]
            assert f.default_factory() == p.to_field(values[p.name]), p.name


def test_every_target_field_has_exactly_one_parameter():
    sets = Counter((p.target, p.field_name) for p in PARAMETERS.values())
    assert [k for k, n in sets.items() if n > 1] == []
    for target, cls in CLASSES.items():
        declared = {field for (t, field) in sets if t is target}
        own = {f.name for f in dataclasses.fields(cls)} - NOT_PARAMETERS[target]
        assert declared == own, target


def test_every_parameter_reaches_its_field():
    """Each parameter set alone to a non-default value arrives, in its field's form, in the
    field it declares, and nowhere else changes."""
    base = _yaml_parameters()
    reference = Settings.from_values(base)
    for p in PARAMETERS.values():
        value = _other_value(p)
        s = Settings.from_values({**base, p.name: value})
        owner = {Target.LIMITS: s.config.limits, Target.PLANNER: s.config,
                 Target.MAP_PLAN: s.options, Target.NODE: s}[p.target]
        assert getattr(owner, p.field_name) == p.to_field(value), p.name
        assert getattr(owner, p.field_name) != getattr(
            {Target.LIMITS: reference.config.limits, Target.PLANNER: reference.config,
             Target.MAP_PLAN: reference.options, Target.NODE: reference}[p.target],
            p.field_name), p.name


def test_a_parameter_added_to_the_schema_alone_reaches_its_field(monkeypatch):
    """The build has no per-parameter code: without the declaration of ``candidate_shots``
    the options keep the field's default; with it (schema and YAML only), its value."""
    base = {**_yaml_parameters(), "candidate_shots": 7}
    without = {n: p for n, p in PARAMETERS.items() if n != "candidate_shots"}
    monkeypatch.setattr(schema_module, "PARAMETERS", without)
    assert Settings.from_values(base).options.candidate_shots == 32
    monkeypatch.setattr(schema_module, "PARAMETERS", dict(PARAMETERS))
    assert Settings.from_values(base).options.candidate_shots == 7


def test_enums_at_the_boundary():
    with pytest.warns(DeprecatedNameWarning, match="aer-compiled"):
        s = Settings.from_values({**_yaml_parameters(), "backend": "aer-compiled"})
    assert s.config.backend is BackendName.EMULATED_ORACLE  # the deprecated name's new one
    assert s.config.auto_emulator is BackendName.IDEAL
    assert s.config.policy is IterationPolicy.BBHT
    assert PlannerConfig(backend="ideal").backend is BackendName.IDEAL


def test_a_bad_value_is_one_line_naming_the_parameter():
    with pytest.raises(ValueError, match=r"^shots must be an integer in 1\.\.10000000, got 0$"):
        PlannerConfig(shots=0)
    with pytest.raises(ValueError, match="^candidate_shots must be"):
        Settings.from_values({**_yaml_parameters(), "candidate_shots": 0})


def test_the_command_line_builds_the_same_settings():
    args = build_parser().parse_args(["plan"])
    assert planner_config(args) == Settings.from_values(_yaml_parameters()).config
    args = build_parser().parse_args(["plan", "--shots", "7", "--policy", "fixed", "--seed", "3"])
    values = parameter_values(args)
    assert (values["shots"], values["iteration_policy"], values["seed"]) == (7, "fixed", 3)
    config = planner_config(args)
    assert (config.shots, config.policy, config.seed) == (7, IterationPolicy.FIXED, 3)


def test_parameter_table_rows_are_the_schema():
    rows = parameter_table()
    assert [r.name for r in rows] == list(PARAMETERS)
    values = _yaml_parameters()
    for row in rows:
        cls_name, field_name = row.sets.split(".")
        cls = next(c for t, c in CLASSES.items() if t.value == cls_name)
        assert field_name in {f.name for f in dataclasses.fields(cls)}
        assert row.default == values[row.name] and row.description and row.requirement


def test_the_costmap_parameters_fill_one_typed_record():
    """Every ``global_costmap.*`` parameter sets the CostmapParameters field named by the
    last part of its name, from the defaults of config/planner.yaml; a bad value is one
    line naming the parameter."""
    from dataclasses import fields

    from qlattice_planner.params import COSTMAP_PARAMETERS, CostmapParameters, costmap_parameters
    defaults = {name: p.default for name, p in COSTMAP_PARAMETERS.items()}
    record = costmap_parameters(defaults)
    assert len(fields(CostmapParameters)) == len(COSTMAP_PARAMETERS)
    for name, p in COSTMAP_PARAMETERS.items():
        value = getattr(record, name.rsplit(".", 1)[-1])
        assert value == (tuple(p.default) if isinstance(p.default, list) else p.default), name
    bad = dict(defaults, **{"global_costmap.inflation_layer.inflation_radius": -1.0})
    with pytest.raises(ValueError, match="inflation_radius") as err:
        costmap_parameters(bad)
    assert "\n" not in str(err.value)
