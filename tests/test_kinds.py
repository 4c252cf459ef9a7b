"""Every built-in kind is declared once (``rovtrack.kinds``) and everything else agrees with it.

The tag values are pinned independently (the packed arrays of stored runs and the reference
results hold them); the rest checks that the schema, the registry, the allocator table, the
law modules' constants and the report's names and colours are the tables' and nothing else.
"""

from __future__ import annotations

import typing

import pytest

from rovtrack import kinds
from rovtrack.actuators import allocation
from rovtrack.control import openloop, pid, registry, sliding
from rovtrack.errors import ScenarioError
from rovtrack.ocean import currents, disturbance, faults, sensors
from rovtrack.report import style
from rovtrack.scenario import components, schema
from rovtrack.scenario import ocean as ocean_schema
from rovtrack.vehicle import dof4, dof6

FAMILIES = list(kinds.FAMILIES.values())


@pytest.mark.parametrize("table", FAMILIES, ids=lambda t: t.family)
def test_every_tag_is_unique_and_the_table_order(table):
    tags = [table.tag(name) for name in table]
    assert tags == list(range(len(table)))
    assert all(table.by_tag(t).name == name for t, name in zip(tags, table, strict=True))


def test_the_tag_values_are_those_of_the_stored_runs():
    """Today's values (every packed array and reference result holds them)."""
    assert (sliding.DSMC_TAG, sliding.STDSMC_TAG, sliding.NDO_STDSMC_TAG) == (0, 1, 2)
    assert (openloop.OPEN_LOOP_TAG, pid.PID_TAG, pid.NDO_PID_TAG, pid.FL_PID_TAG) == (3, 4, 5, 6)
    assert (allocation.PINV_CLIP_TAG, allocation.REDISTRIBUTED_TAG) == (0, 1)
    assert (disturbance.CABLE_TAG, disturbance.SINUSOID_TAG, disturbance.CONSTANT_TAG) == (0, 1, 2)
    assert (currents.NONE_TAG, currents.CONSTANT_TAG, currents.GAUSS_MARKOV_TAG) == (0, 1, 2)
    assert (dof4.TAG, dof6.TAG) == (0, 1)


def test_a_kind_declared_twice_is_an_error_at_import():
    with pytest.raises(ValueError, match="controller kinds declared twice: pid"):
        kinds.KindTable("controller", (kinds.Kind("pid", "PID"), kinds.Kind("pid", "PID2")))
    with pytest.raises(ValueError, match="unknown engines"):
        kinds.KindTable("plant", (kinds.Kind("x", "X", engines=("gpu",)),))


@pytest.mark.parametrize("table", FAMILIES, ids=lambda t: t.family)
def test_an_unknown_kind_is_an_error_naming_the_known_ones(table):
    with pytest.raises(kinds.UnknownKind) as caught:
        table["no-such-kind"]
    message = str(caught.value)
    assert f"unknown {table.family} kind 'no-such-kind'" in message
    assert all(name in message for name in table)
    with pytest.raises(kinds.UnknownKind, match="unknown"):
        table.by_tag(len(table))


def _literal(model) -> set[str]:
    return set(typing.get_args(model.model_fields["kind"].annotation))


@pytest.mark.parametrize(
    ("table", "derived"),
    [
        (kinds.TRAJECTORIES, schema.TRAJECTORIES),
        (kinds.DISTURBANCES, schema.DISTURBANCES),
        (kinds.CONTROLLERS, schema.CONTROLLER_TABLES),
    ],
    ids=["trajectory", "disturbance", "controller"],
)
def test_every_schema_kind_has_a_spec_and_every_spec_is_reachable(table, derived):
    assert list(derived) == list(table.selectable())
    for name, model in derived.items():
        assert name in _literal(model), (name, model)  # the model accepts its kind...
        assert _literal(model) <= set(table)  # ...and no kind without a spec
    accepted = set().union(*(_literal(m) for m in derived.values()))
    assert accepted == set(table.selectable())


def test_the_allocation_and_current_keys_accept_exactly_their_kinds():
    assert _literal(schema.AllocationSection) == set(kinds.ALLOCATORS)
    assert _literal(ocean_schema.CurrentSection) == set(kinds.CURRENTS.selectable())
    assert set(currents.CURRENTS) == {"constant", "gauss-markov"}
    assert kinds.CURRENTS["none"].model is None  # still water: no file names it
    assert _literal(ocean_schema.FaultEntry) == set(kinds.FAULTS.selectable())
    assert faults.FAULT_KINDS == {"dead": 1, "stuck": 2, "efficiency": 3}  # 0: an empty slot
    filters = typing.get_args(ocean_schema.SensorsSection.model_fields["filter"].annotation)
    assert set(filters) == set(kinds.SENSOR_FILTERS) == set(sensors.FILTERS)
    assert sensors.FILTERS == {"none": 0, "dead-reckoning": 1}


def test_the_registry_and_the_allocators_are_the_specs():
    assert list(registry.CONTROLLERS)[: len(kinds.CONTROLLERS)] == list(kinds.CONTROLLERS)
    for name, kind in kinds.CONTROLLERS.items():
        cls = kind.resolve("factory")
        assert (cls.kind, cls.TAG) == (name, kind.tag)
        assert registry.CONTROLLERS[name].kind == name
    assert registry.PAPER_CONTROLLERS == ("dsmc", "stdsmc", "ndo-stdsmc")
    for name, kind in kinds.ALLOCATORS.items():
        cls = allocation.ALLOCATORS[name]
        assert (cls.kind, cls.TAG) == (name, kind.tag)
    for name, kind in kinds.DISTURBANCES.items():
        cls = kind.resolve("factory")
        assert (cls.kind, cls.TAG) == (name, kind.tag)
    for kind in kinds.TRAJECTORIES.values():
        assert kind.resolve("factory").TAG == kind.tag
    assert kinds.PLANTS["dof4"].resolve("factory") is dof4
    assert kinds.PLANTS["dof6"].resolve("factory") is dof6


def test_the_report_names_and_colours_come_from_the_specs():
    for name, kind in kinds.CONTROLLERS.items():
        assert style.controller_name(name) == kind.display
        if kind.colour is not None:
            assert style.controller_color(name) == kind.colour
    assert style.CONTROLLER_COLORS == {
        "dsmc": "#D55E00",
        "stdsmc": "#0072B2",
        "ndo-stdsmc": "#009E73",
    }
    assert style.controller_name("user-kind") == "user-kind"


@pytest.mark.parametrize(
    ("section", "path", "family"),
    [
        ({"trajectory": {"kind": "spiral"}}, "trajectory.kind", "trajectory"),
        ({"disturbance": [{"kind": "wave"}]}, "disturbance[0].kind", "disturbance"),
        ({"controller": {"kind": "lqr"}}, "controller.kind", "controller"),
    ],
)
def test_an_unknown_kind_in_a_scenario_names_the_known_kinds(section, path, family):
    data = {"name": "x", "trajectory": {"kind": "paper-a"}, **section}
    with pytest.raises(ScenarioError) as caught:
        schema.parse_scenario(data, "x.toml")
    message = str(caught.value)
    assert path in message and f"unknown {family} kind" in message
    assert all(k in message for k in kinds.FAMILIES[family].selectable())


def test_the_models_are_the_components_modules():
    assert schema.SlidingModeController is components.SlidingModeController


def test_dof_dependent_operations_dispatch_on_the_plant():
    from rovtrack.axes import AXES as AXES_4DOF
    from rovtrack.axes import AXES_6DOF

    assert kinds.plant_laws(4) is dof4 and kinds.plant_laws(6) is dof6
    with pytest.raises(kinds.UnknownKind, match=r"no plant of 5 DoF \(plants: dof4, dof6\)"):
        kinds.plant_laws(5)
    for laws, axes in ((dof4, AXES_4DOF), (dof6, AXES_6DOF)):
        assert [axes[i] for i in laws.CONTROLLED] == ["x", "y", "z", "psi"]
    force = disturbance.Constant([1.0, 2.0, 3.0, 4.0], "body")
    assert force(0.0, [0.0] * 6, [0.0] * 6).tolist() == [1.0, 2.0, 3.0, 0.0, 0.0, 4.0]


@pytest.mark.parametrize("table", FAMILIES, ids=lambda t: t.family)
def test_every_model_and_factory_named_by_a_spec_exists(table):
    for kind in table.values():
        for what in ("model", "factory"):
            if getattr(kind, what) is not None:
                assert kind.resolve(what) is not None
        if kind.model is not None:  # the model's kind key (or filter) accepts this kind
            fields = kind.resolve("model").model_fields
            key = "filter" if table is kinds.SENSOR_FILTERS else "kind"
            assert kind.name in typing.get_args(fields[key].annotation)
