"""Read vehicle files (``presets/*.toml`` or a user's own) into :class:`Vehicle`.

A vehicle file has a ``[parameters]`` table whose entries are ``{value, unit, source}`` and a
``[[thrusters]]`` array (see ``presets/haima.toml``).
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

from pydantic import Field

from ..errors import ScenarioError
from ..validation import Number, StrictModel, read_toml, validate
from .params import Thruster, Vehicle, VehicleParams

PRESET_PACKAGE = "rovtrack.vehicle.presets"


class ParameterEntry(StrictModel):
    value: Number
    unit: str
    source: str


class ThrusterEntry(StrictModel):
    name: str
    lower: Number = Field(lt=0.0)
    upper: Number = Field(gt=0.0)
    x: Number = 0.0
    y: Number = 0.0
    alpha_deg: Number = 0.0
    vertical: bool = False


class ParametersTable(StrictModel):
    m: ParameterEntry
    Iz: ParameterEntry
    Xud: ParameterEntry
    Yvd: ParameterEntry
    Zwd: ParameterEntry
    Nrd: ParameterEntry
    Xu: ParameterEntry
    Yv: ParameterEntry
    Zw: ParameterEntry
    Nr: ParameterEntry
    Xuu: ParameterEntry
    Yvv: ParameterEntry
    Zww: ParameterEntry
    Nrr: ParameterEntry
    W_minus_B: ParameterEntry


class VehicleFile(StrictModel):
    name: str
    description: str = ""
    parameters: ParametersTable
    thrusters: list[ThrusterEntry] = Field(min_length=1)


def preset_names() -> list[str]:
    """Names of the vehicle presets shipped with rovtrack."""
    files = resources.files(PRESET_PACKAGE).iterdir()
    return sorted(f.name[:-5] for f in files if f.name.endswith(".toml"))


def check_physical(p: VehicleParams, source: str, prefix: str = "") -> None:
    """Reject non-physical parameter sets: M must be positive definite, damping dissipative."""
    pre = f"{prefix}." if prefix else ""
    if p.m <= 0:
        raise ScenarioError(source, f"{pre}m", f"expected a mass > 0 kg, got {p.m}")
    if p.Iz <= 0:
        raise ScenarioError(source, f"{pre}Iz", f"expected an inertia > 0 kg m^2, got {p.Iz}")
    for name, rigid in (("Xud", p.m), ("Yvd", p.m), ("Zwd", p.m), ("Nrd", p.Iz)):
        if rigid - getattr(p, name) <= 0:
            raise ScenarioError(
                source, f"{pre}{name}", "expected a total inertia (rigid - added) > 0"
            )
    for name in ("Xu", "Yv", "Zw", "Nr", "Xuu", "Yvv", "Zww", "Nrr"):
        if getattr(p, name) > 0:
            raise ScenarioError(
                source,
                f"{pre}{name}",
                f"expected a damping derivative <= 0 (Fossen's sign), got {getattr(p, name)}",
            )


def load_vehicle_file(path: Path) -> Vehicle:
    """Load and check a vehicle file; errors name the file and the key path."""
    source = str(path)
    data = validate(VehicleFile, read_toml(path), source)
    values = {k: e.value for k, e in data.parameters}
    params = VehicleParams(**values)
    check_physical(params, source, "parameters")
    thrusters = tuple(
        Thruster(
            name=t.name,
            lower=t.lower,
            upper=t.upper,
            x=t.x,
            y=t.y,
            alpha=math.radians(t.alpha_deg),
            vertical=t.vertical,
        )
        for t in data.thrusters
    )
    provenance = {k: f"{e.value} {e.unit}: {e.source}" for k, e in data.parameters}
    return Vehicle(name=data.name, params=params, thrusters=thrusters, provenance=provenance)


def load_preset(name: str) -> Vehicle:
    """Load a shipped preset by name (e.g. ``"haima"``)."""
    if name not in preset_names():
        raise ScenarioError(
            "vehicle", "preset", f"unknown preset {name!r} (expected one of: {preset_names()})"
        )
    with resources.as_file(resources.files(PRESET_PACKAGE) / f"{name}.toml") as path:
        return load_vehicle_file(path)
