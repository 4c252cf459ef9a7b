"""Load a scenario file and build the closed loop it describes."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..control.registry import build_controller
from ..disturbance import CableTMS, Constant, Sinusoid, SumOfDisturbances
from ..errors import ScenarioError
from ..reference import PaperA, PaperB, Waypoints
from ..sim.loop import ClosedLoop
from ..thrusters import ALLOCATORS, Allocator, ThrusterConfig
from ..validation import read_toml
from ..vehicle.loader import check_physical, load_preset, load_vehicle_file
from ..vehicle.model import VehicleModel
from ..vehicle.params import Vehicle
from .schema import (
    CableDisturbance,
    ConstantDisturbance,
    PaperATrajectory,
    ScenarioFile,
    SinusoidDisturbance,
    WaypointsTrajectory,
    parse_controller,
    parse_scenario,
)

BUILTIN_PACKAGE = "rovtrack.scenario.builtin"


def builtin_scenarios() -> list[str]:
    """Names of the scenario files shipped with rovtrack (``scenario-a``, ``scenario-b``)."""
    files = resources.files(BUILTIN_PACKAGE).iterdir()
    return sorted(f.name[:-5] for f in files if f.name.endswith(".toml"))


def builtin_path(name: str) -> Path:
    """Filesystem path of a built-in scenario file."""
    return Path(str(resources.files(BUILTIN_PACKAGE) / f"{name}.toml"))


def resolve_scenario_path(name_or_path: str | Path) -> Path:
    """A path as given, or a built-in name (``scenario-a``) when no such file exists."""
    path = Path(name_or_path)
    if path.exists():
        return path
    stem = path.name[:-5] if path.name.endswith(".toml") else path.name
    if stem in builtin_scenarios() and path.parent == Path("."):
        return builtin_path(stem)
    return path


def _trajectory(spec):
    if isinstance(spec, WaypointsTrajectory):
        return Waypoints(np.array(spec.t), np.array(spec.eta))
    if isinstance(spec, PaperATrajectory):
        return PaperA(spec.depth_offset)
    return PaperB()


def _disturbance(spec):
    if isinstance(spec, SinusoidDisturbance):
        return Sinusoid(spec.amplitude, spec.omega, spec.phase, spec.frame)
    if isinstance(spec, ConstantDisturbance):
        return Constant(spec.value, spec.frame)
    if isinstance(spec, CableDisturbance):
        return CableTMS(spec.fx, spec.fy, spec.fz, spec.moment_arm, spec.frame)
    raise TypeError(f"no builder for disturbance {spec!r}")


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: the file's content plus the nominal vehicle it names.

    Use :meth:`build` to get a :class:`~rovtrack.sim.ClosedLoop` for one controller.
    """

    source: str
    spec: ScenarioFile
    trajectory: Any
    disturbances: tuple[Any, ...]
    controller: Any
    vehicle: Vehicle
    raw: dict[str, Any]

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def dt(self) -> float:
        return self.spec.dt

    @property
    def steps(self) -> int:
        return round(self.spec.duration / self.spec.dt)

    @property
    def controller_kind(self) -> str:
        return self.controller.kind if hasattr(self.controller, "kind") else self.controller["kind"]

    def controller_gains(self, kind: str) -> dict[str, Any]:
        """Gains the file sets for ``kind`` (none when the file names another controller)."""
        if kind != self.controller_kind:
            return {}
        if hasattr(self.controller, "gains"):
            return self.controller.gains()
        return {k: v for k, v in self.controller.items() if k != "kind"}

    def controller_options(self, kind: str) -> dict[str, Any]:
        """Non-gain options (``anti_windup``) the file sets for ``kind`` (none for another)."""
        if kind != self.controller_kind or not hasattr(self.controller, "options"):
            return {}
        return self.controller.options()

    @cached_property
    def nominal_model(self) -> VehicleModel:
        """The model the controllers and the observer know (M0, N0)."""
        return VehicleModel.from_params(self.vehicle.params)

    @cached_property
    def allocator(self) -> Allocator:
        """The ``[allocation] kind`` allocator of this vehicle (stateless, shared by every run)."""
        return ALLOCATORS[self.spec.allocation.kind](ThrusterConfig.from_vehicle(self.vehicle))

    def plant_vehicle(self, delta: float | np.ndarray | None = None) -> Vehicle:
        """The simulated vehicle: nominal coefficients × (1 + delta) (SPEC §2.3)."""
        d = self.spec.uncertainty.delta if delta is None else delta
        return self.vehicle.with_params(self.vehicle.params.with_uncertainty(d))

    def build(
        self,
        controller: str | None = None,
        delta: float | np.ndarray | None = None,
        gains: dict[str, Any] | None = None,
        anti_windup: str | None = None,
    ) -> ClosedLoop:
        """The closed loop of this scenario.

        Parameters
        ----------
        controller : controller kind; default the file's ``[controller] kind``.
        delta : model uncertainty to use instead of the file's (scalar or 12 values).
        gains : gain overrides on top of the file's (which apply only to the file's own kind).
        anti_windup : ``"none"`` or ``"conditional"`` instead of the file's ``[controller]
            anti_windup`` (which, like its gains, applies only to the file's own kind).
        """
        kind = controller or self.controller_kind
        all_gains = {**self.controller_gains(kind), **(gains or {})}
        options = self.controller_options(kind)
        if anti_windup is not None:
            options["anti_windup"] = anti_windup
        nominal = self.nominal_model
        try:
            ctrl = build_controller(kind, nominal, self.dt, **all_gains, **options)
        except (KeyError, ValueError) as exc:
            raise ScenarioError(self.source, "controller", str(exc).strip("'\"")) from None
        meta = {"scenario": self.name, "source": self.source}
        if options.get("anti_windup", "none") != "none":  # paper mode: meta unchanged
            meta["anti_windup"] = options["anti_windup"]
        return ClosedLoop(
            plant=VehicleModel.from_params(self.plant_vehicle(delta).params),
            nominal=nominal,
            allocator=self.allocator,
            controller=ctrl,
            trajectory=_trajectory(self.trajectory),
            disturbance=SumOfDisturbances([_disturbance(d) for d in self.disturbances]),
            eta0=np.array(self.spec.initial.eta),
            nu0=np.array(self.spec.initial.nu),
            dt=self.dt,
            steps=self.steps,
            meta=meta,
        )

    def with_controller(self, kind: str) -> Scenario:
        """A copy whose ``[controller]`` is ``kind`` with Table 2 gains."""
        return self.replace(controller=parse_controller({"kind": kind}, self.source))

    def replace(self, **changes: Any) -> Scenario:
        """A copy with fields replaced; the derived vehicle objects are reused if the vehicle is."""
        copy = dataclasses.replace(self, **changes)
        if copy.vehicle is self.vehicle:
            shared = ["nominal_model"]
            if copy.spec.allocation.kind == self.spec.allocation.kind:
                shared.append("allocator")
            for name in shared:
                copy.__dict__[name] = getattr(self, name)  # computed once, on the original
        return copy


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Read and validate a scenario file (or built-in name); raise :class:`ScenarioError`."""
    path = resolve_scenario_path(name_or_path)
    source = str(path)
    if not path.exists():
        raise ScenarioError(
            source, "", f"file not found (built-in scenarios: {', '.join(builtin_scenarios())})"
        )
    raw = read_toml(path)
    top, trajectory, disturbances, controller = parse_scenario(raw, source)
    vehicle = _vehicle(top, path)
    return Scenario(source, top, trajectory, tuple(disturbances), controller, vehicle, raw)


def _vehicle(top: ScenarioFile, scenario_path: Path) -> Vehicle:
    section = top.vehicle
    if section.file is not None:
        vehicle_path = Path(section.file)
        if not vehicle_path.is_absolute():
            vehicle_path = scenario_path.parent / vehicle_path
        vehicle = load_vehicle_file(vehicle_path)
    else:
        try:
            vehicle = load_preset(section.preset)
        except ScenarioError as exc:
            raise ScenarioError(str(scenario_path), "vehicle.preset", exc.expected) from None
    overrides = section.overrides()
    if overrides:
        vehicle = vehicle.with_params(vehicle.params.replace(**overrides))
        check_physical(vehicle.params, str(scenario_path), "vehicle")
    return vehicle
