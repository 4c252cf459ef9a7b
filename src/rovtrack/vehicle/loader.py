"""Read vehicle files (``presets/*.toml`` or a user's own) into :class:`Vehicle`.

A vehicle file has ``dof = 4`` (the default) or ``dof = 6``, a ``[parameters]`` table whose
entries are ``{value, unit, source}`` and a ``[[thrusters]]`` array. 4 DoF: the parameters of
(2) (``presets/haima.toml``); 6 DoF: ``m``, ``inertia`` (3x3 about the CG), ``r_g``, ``r_b``,
``W`` and ``B`` or ``volume`` and ``rho`` (and ``g``, default 9.81 m/s^2), ``M_A`` (6x6 or its 6
diagonals), ``linear_damping`` and ``quadratic_damping`` (6 each) (``presets/rexrov.toml``).
Thrusters: ``position`` and ``direction`` (3-D, FRD), or on 4 DoF the planar ``x``, ``y``,
``alpha_deg``, ``vertical``. docs/vehicles.md describes the format.
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from ..errors import ScenarioError
from ..validation import Number, StrictModel, read_toml, validate
from .params import Thruster, Vehicle, Vehicle6Params, VehicleParams
from .units import unit_problem

#: Standard gravity used for W = m g and B = rho g V when a file gives no ``g``, m/s^2.
STANDARD_GRAVITY = 9.81
#: How far a thruster ``direction`` may be from unit length and still be taken (normalised).
DIRECTION_NORM_TOLERANCE = 1e-3

PRESET_PACKAGE = "rovtrack.vehicle.presets"


class ParameterEntry(StrictModel):
    value: Number
    unit: str
    source: str


class ArrayEntry(StrictModel):
    """A vector or matrix parameter: ``value`` is a list of numbers or of lists of numbers."""

    value: list[Number] | list[list[Number]]
    unit: str
    source: str


class ThrusterEntry(StrictModel):
    """One thruster: limits and either 3-D ``position``/``direction`` or the planar keys."""

    name: str
    lower: Number = Field(lt=0.0)
    upper: Number = Field(gt=0.0)
    position: list[Number] | None = None
    direction: list[Number] | None = None
    source: str = ""
    x: Number | None = None
    y: Number | None = None
    alpha_deg: Number | None = None
    vertical: bool | None = None

    @model_validator(mode="after")
    def _one_layout(self) -> ThrusterEntry:
        planar = [k for k in ("x", "y", "alpha_deg", "vertical") if getattr(self, k) is not None]
        spatial = self.position is not None or self.direction is not None
        if spatial and planar:
            raise ValueError(f"give position and direction, or {', '.join(planar)}, not both")
        if spatial:
            if self.position is None or self.direction is None:
                raise ValueError("expected both position and direction (3 numbers each)")
            if len(self.position) != 3 or len(self.direction) != 3:
                raise ValueError("expected position and direction of 3 numbers each (FRD)")
            norm = math.hypot(*self.direction)
            if not math.isfinite(norm) or abs(norm - 1.0) > DIRECTION_NORM_TOLERANCE:
                raise ValueError(
                    f"expected a unit vector for direction (norm within "
                    f"{DIRECTION_NORM_TOLERANCE} of 1), got {self.direction} of norm {norm:.6g}"
                )
        return self

    def thruster(self) -> Thruster:
        if self.position is not None:
            d = np.asarray(self.direction, dtype=float)
            d = d / np.linalg.norm(d)
            return Thruster(
                self.name,
                self.lower,
                self.upper,
                tuple(float(v) for v in self.position),
                tuple(float(v) for v in d),
            )
        return Thruster.planar(
            self.name,
            self.lower,
            self.upper,
            self.x or 0.0,
            self.y or 0.0,
            math.radians(self.alpha_deg or 0.0),
            bool(self.vertical),
        )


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


class Parameters6Table(StrictModel):
    """``[parameters]`` of a 6-DoF vehicle (docs/vehicles.md)."""

    m: ParameterEntry
    inertia: ArrayEntry
    r_g: ArrayEntry
    r_b: ArrayEntry
    M_A: ArrayEntry
    linear_damping: ArrayEntry
    quadratic_damping: ArrayEntry
    W: ParameterEntry | None = None
    B: ParameterEntry | None = None
    volume: ParameterEntry | None = None
    rho: ParameterEntry | None = None
    g: ParameterEntry | None = None

    @model_validator(mode="after")
    def _hydrostatics(self) -> Parameters6Table:
        displaced = [k for k in ("volume", "rho") if getattr(self, k) is not None]
        direct = [k for k in ("W", "B") if getattr(self, k) is not None]
        if displaced and direct:
            raise ValueError(
                f"give W and B, or volume and rho (W is then m g), not both: got "
                f"{', '.join(direct + displaced)}"
            )
        if not direct and len(displaced) != 2:
            raise ValueError("expected the buoyancy: B (N), or volume (m^3) and rho (kg/m^3)")
        if direct and self.B is None:
            raise ValueError("expected B (N) beside W, or volume and rho instead of W")
        return self


class VehicleFile(StrictModel):
    name: str
    description: str = ""
    dof: Literal[4] = 4
    parameters: ParametersTable
    thrusters: list[ThrusterEntry] = Field(min_length=1)


class Vehicle6File(StrictModel):
    name: str
    description: str = ""
    dof: Literal[6]
    parameters: Parameters6Table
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
        if getattr(p, name) > 0:
            raise ScenarioError(
                source,
                f"{pre}{name}",
                f"expected an added-mass derivative <= 0 (Fossen's sign: the added mass is "
                f"-{name}), got {getattr(p, name)}",
            )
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


def _numbers(entry: ArrayEntry, source: str, key: str) -> np.ndarray:
    """The entry's value as an array; a ragged matrix (rows of different lengths) is an error."""
    rows = entry.value
    if rows and isinstance(rows[0], list):
        lengths = {len(r) if isinstance(r, list) else -1 for r in rows}
        if len(lengths) != 1 or -1 in lengths:
            raise ScenarioError(source, key, "expected a matrix whose rows all have one length")
    elif any(isinstance(r, list) for r in rows):
        raise ScenarioError(source, key, "expected a list of numbers or a matrix, not both")
    return np.asarray(rows, dtype=float)


def _array(entry: ArrayEntry, shape: tuple[int, ...], source: str, key: str) -> np.ndarray:
    a = _numbers(entry, source, key)
    if a.shape != shape:
        want = " x ".join(map(str, shape))
        raise ScenarioError(source, key, f"expected {want} numbers, got shape {a.shape}")
    return a


def check_physical_6dof(p: Vehicle6Params, source: str, prefix: str = "") -> None:
    """Reject non-physical 6-DoF sets: m > 0, inertia and M positive definite, damping <= 0."""
    pre = f"{prefix}." if prefix else ""
    if p.m <= 0:
        raise ScenarioError(source, f"{pre}m", f"expected a mass > 0 kg, got {p.m}")
    inertia = p.array("inertia")
    if not np.allclose(inertia, inertia.T, rtol=1e-9, atol=1e-9):
        raise ScenarioError(source, f"{pre}inertia", "expected a symmetric inertia tensor")
    if np.linalg.eigvalsh(inertia).min() <= 0:
        raise ScenarioError(source, f"{pre}inertia", "expected a positive-definite inertia")
    added = p.array("added_mass")  # symmetrized by Vehicle6Params.create
    scale = max(float(np.abs(added).max()), 1.0)
    if np.linalg.eigvalsh(added).min() < -1e-9 * scale:
        raise ScenarioError(
            source, f"{pre}M_A", "expected M_A positive semi-definite (is its sign right?)"
        )
    from .model import VehicleModel6

    model = VehicleModel6.from_params(p)
    if np.linalg.eigvalsh(model.mass_matrix).min() <= 0:
        raise ScenarioError(
            source, f"{pre}M_A", "expected M_RB + M_A positive definite (is M_A's sign right?)"
        )
    for key in ("linear_damping", "quadratic_damping"):
        values = getattr(p, key)
        if any(v > 0 for v in values):
            raise ScenarioError(
                source, f"{pre}{key}", f"expected derivatives <= 0 (Fossen's sign), got {values}"
            )
    for key in ("W", "B"):
        if getattr(p, key) <= 0:
            raise ScenarioError(source, f"{pre}{key}", f"expected > 0 N, got {getattr(p, key)}")


def _params_6dof(table: Parameters6Table, source: str) -> Vehicle6Params:
    g = table.g.value if table.g is not None else STANDARD_GRAVITY
    if g <= 0:
        raise ScenarioError(source, "parameters.g", f"expected g > 0 m/s^2, got {g}")
    W = table.W.value if table.W is not None else table.m.value * g
    if table.B is not None:
        B = table.B.value
    else:
        if table.volume.value <= 0 or table.rho.value <= 0:
            raise ScenarioError(source, "parameters.volume", "expected volume and rho > 0")
        B = table.rho.value * g * table.volume.value
    ma = _numbers(table.M_A, source, "parameters.M_A")
    if ma.shape not in ((6,), (6, 6)):
        raise ScenarioError(
            source, "parameters.M_A", f"expected 6 numbers or 6 x 6, got shape {ma.shape}"
        )
    # the model uses the symmetric part; a matrix far from symmetric is a typing error
    if ma.ndim == 2 and not np.allclose(
        ma, ma.T, rtol=0.0, atol=1e-4 * max(float(np.abs(ma).max()), 1.0)
    ):
        raise ScenarioError(
            source, "parameters.M_A", "expected a symmetric added-mass matrix (within 1e-4)"
        )
    return Vehicle6Params.create(
        m=table.m.value,
        inertia=_array(table.inertia, (3, 3), source, "parameters.inertia"),
        r_g=_array(table.r_g, (3,), source, "parameters.r_g"),
        r_b=_array(table.r_b, (3,), source, "parameters.r_b"),
        W=W,
        B=B,
        added_mass=ma,
        linear_damping=_array(table.linear_damping, (6,), source, "parameters.linear_damping"),
        quadratic_damping=_array(
            table.quadratic_damping, (6,), source, "parameters.quadratic_damping"
        ),
    )


def load_vehicle_file(path: Path) -> Vehicle:
    """Load and check a 4- or 6-DoF vehicle file; errors name the file and the key path."""
    source = str(path)
    raw = read_toml(path)
    dof = raw.get("dof", 4)
    if type(dof) is not int or dof not in (4, 6):  # 6.0 and true are not DoF counts
        kind = "" if type(dof) is int else f" (a {type(dof).__name__}; expected an integer)"
        raise ScenarioError(source, "dof", f"expected 4 or 6, got {dof!r}{kind}")
    six = dof == 6
    data = validate(Vehicle6File if six else VehicleFile, raw, source)
    for key, entry in data.parameters:
        problem = None if entry is None else unit_problem(key, entry.unit)
        if problem is not None:
            raise ScenarioError(source, f"parameters.{key}.unit", problem)
    if six:
        params = _params_6dof(data.parameters, source)
        check_physical_6dof(params, source, "parameters")
    else:
        params = VehicleParams(**{k: e.value for k, e in data.parameters})
        check_physical(params, source, "parameters")
    thrusters = tuple(t.thruster() for t in data.thrusters)
    provenance = {k: f"{e.value} {e.unit}: {e.source}" for k, e in data.parameters if e is not None}
    return Vehicle(name=data.name, params=params, thrusters=thrusters, provenance=provenance)


def load_preset(name: str) -> Vehicle:
    """Load a shipped preset by name (e.g. ``"haima"``)."""
    if name not in preset_names():
        raise ScenarioError(
            "vehicle", "preset", f"unknown preset {name!r} (expected one of: {preset_names()})"
        )
    with resources.as_file(resources.files(PRESET_PACKAGE) / f"{name}.toml") as path:
        return load_vehicle_file(path)


def load_vehicle(name_or_path: str | Path) -> Vehicle:
    """A shipped preset by name, or a vehicle file by path."""
    path = Path(name_or_path)
    if str(name_or_path) in preset_names() and not path.exists():
        return load_preset(str(name_or_path))
    if not path.exists():
        raise ScenarioError(
            str(name_or_path),
            "",
            f"no such vehicle file or preset (presets: {', '.join(preset_names())})",
        )
    return load_vehicle_file(path)
