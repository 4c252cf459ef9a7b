"""Vehicle files are as strict as scenario files: every case below is one ``ScenarioError``
naming the file and the key path (exit 2 on the command line), never a traceback and never a
silent acceptance."""

from __future__ import annotations

import re
from importlib import resources

import pytest
from typer.testing import CliRunner

from rovtrack.cli import app
from rovtrack.errors import ScenarioError
from rovtrack.vehicle.loader import load_vehicle_file

PRESETS = resources.files("rovtrack.vehicle.presets")


def preset_text(name: str) -> str:
    return (PRESETS / f"{name}.toml").read_text(encoding="utf-8")


def replace_entry(text: str, key: str, new: str) -> str:
    """``text`` with the (possibly multi-line) inline table of ``key`` replaced by ``new``."""
    start = re.search(rf"(?m)^{re.escape(key)}\s*=\s*", text)
    assert start, key
    depth, i = 0, start.end()
    for i in range(start.end(), len(text)):
        depth += {"{": 1, "}": -1}.get(text[i], 0)
        if depth == 0 and text[i] == "}":
            break
    return text[: start.start()] + f"{key} = {new}" + text[i + 1 :]


def with_direction(direction: str) -> str:
    """rexrov.toml with its first thruster's ``direction`` replaced."""
    pattern = r"(?m)^direction = \[[^\]]*\]"
    return re.sub(pattern, f"direction = {direction}", preset_text("rexrov"), count=1)


def refused(tmp_path, text: str, key: str, *words: str) -> str:
    path = tmp_path / "rov.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ScenarioError) as info:
        load_vehicle_file(path)
    message = str(info.value)
    assert f": {key}:" in message or message.split(": ")[1] == key, message
    for word in words:
        assert word in message, message
    result = CliRunner().invoke(app, ["vehicle", str(path)])
    assert result.exit_code == 2, result.output
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    return message


def test_every_preset_passes():
    for entry in PRESETS.iterdir():
        if entry.name.endswith(".toml"):
            load_vehicle_file(entry)


def test_dof_must_be_the_integer_4_or_6(tmp_path):
    text = preset_text("rexrov").replace("dof = 6", "dof = 6.0")
    refused(tmp_path, text, "dof", "expected 4 or 6, got 6.0", "expected an integer")


def test_a_ragged_inertia_matrix(tmp_path):
    text = replace_entry(
        preset_text("rexrov"),
        "inertia",
        '{ value = [[1.0, 0.0, 0.0], [0.0, 1.0], [0.0, 0.0, 1.0]], unit = "kg m^2", source = "x" }',
    )
    refused(tmp_path, text, "parameters.inertia", "rows all have one length")


def test_a_singular_or_negative_added_mass(tmp_path):
    negative = "[" + ", ".join(["-2000.0"] * 6) + "]"
    text = replace_entry(
        preset_text("rexrov"), "M_A", f'{{ value = {negative}, unit = "kg, kg m^2", source = "x" }}'
    )
    refused(tmp_path, text, "parameters.M_A", "positive semi-definite")


def test_a_far_from_symmetric_added_mass(tmp_path):
    rows = [[100.0 if i == j else 0.0 for j in range(6)] for i in range(6)]
    rows[0][1] = 50.0
    text = replace_entry(
        preset_text("rexrov"), "M_A", f'{{ value = {rows}, unit = "kg, kg m^2", source = "x" }}'
    )
    refused(tmp_path, text, "parameters.M_A", "symmetric")


def test_a_positive_added_mass_derivative_on_4_dof(tmp_path):
    text = re.sub(r"(?m)^Xud = \{ value = -1884\.0", "Xud = { value = 1884.0", preset_text("haima"))
    refused(tmp_path, text, "parameters.Xud", "added-mass derivative <= 0")


@pytest.mark.parametrize(
    "direction, words",
    [
        ("[1e308, 1e308, 0.0]", ("unit vector", "norm 1.41421e+308")),
        ("[2.0, 0.0, 0.0]", ("unit vector", "norm 2")),
        ("[0.0, 0.0, 0.0]", ("unit vector", "norm 0")),
    ],
    ids=["overflowing", "not-unit", "zero"],
)
def test_a_thruster_direction_must_be_a_unit_vector(tmp_path, direction, words):
    refused(tmp_path, with_direction(direction), "thrusters[0]", *words)


def test_a_direction_within_the_tolerance_is_taken_normalised(tmp_path):
    text = re.sub(
        r"(?m)^direction = \[[^\]]*\]",
        "direction = [0.7071, 0.7071, 0.0]",
        preset_text("rexrov"),
        count=1,
    )
    path = tmp_path / "rov.toml"
    path.write_text(text, encoding="utf-8")
    d = load_vehicle_file(path).thrusters[0].direction
    assert abs(sum(v * v for v in d) - 1.0) < 1e-12


@pytest.mark.parametrize(
    "key, unit",
    [("m", "lb"), ("Iz", "lb ft^2"), ("Xu", "lbf s/ft")],
)
def test_units_are_checked_against_the_si_unit_expected(tmp_path, key, unit):
    text = re.sub(
        rf'(?m)^({key}\s*=\s*\{{[^}}]*unit = )"[^"]*"', rf'\1"{unit}"', preset_text("haima")
    )
    refused(tmp_path, text, f"parameters.{key}.unit", "expected the unit", repr(unit))


def test_a_mixed_unit_description_must_name_si_units_only(tmp_path):
    text = preset_text("rexrov").replace(
        'unit = "N s/m (forces), N m s (moments)"', 'unit = "lbf s/ft"'
    )
    refused(tmp_path, text, "parameters.linear_damping.unit", "SI units", "lbf")


def test_unit_spellings_of_the_same_unit_are_accepted(tmp_path):
    text = preset_text("haima").replace('unit = "kg m^2"', 'unit = "kg·m²"')
    path = tmp_path / "rov.toml"
    path.write_text(text, encoding="utf-8")
    load_vehicle_file(path)


def test_weight_together_with_volume_and_rho_is_refused(tmp_path):
    text = preset_text("rexrov").replace(
        "[parameters]\n", '[parameters]\nW = { value = 18000.0, unit = "N", source = "x" }\n', 1
    )
    refused(tmp_path, text, "parameters", "not both", "W", "volume")


def test_a_misspelled_key_is_named_as_unknown_with_a_suggestion(tmp_path):
    text = re.sub(r"(?m)^Iz(\s*=)", r"Izz\1", preset_text("haima"))
    message = refused(tmp_path, text, "parameters.Izz", "unknown key", "did you mean 'Iz'?")
    assert "missing" not in message
