"""Scenario tables of the ocean a real ROV meets: ``[current]``, ``[sensors]``, ``[[fault]]``,
and their Monte Carlo randomization (``[uncertainty.current]``, ``[uncertainty.sensors]``,
``[uncertainty.fault]``, ``[uncertainty.actuators]``). Each is optional; without them a run is
paper mode (still water, the true state measured, healthy thrusters).

Units: SI; angles in keys ending ``_deg`` are degrees. The laws are in
:mod:`rovtrack.ocean.currents`, :mod:`rovtrack.ocean.sensors` and :mod:`rovtrack.ocean.faults`.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import AfterValidator, Field, model_validator

from ..kinds import CURRENTS, FAULTS, SENSOR_FILTERS
from ..validation import Number, StrictModel, short_repr

NonNegative = Annotated[Number, Field(ge=0.0)]
Positive = Annotated[Number, Field(gt=0.0)]


def _range(values: list[float]) -> list[float]:
    if len(values) != 2:
        raise ValueError(f"expected a list of 2 numbers [low, high], got {len(values)}")
    if not values[0] <= values[1]:
        raise ValueError(f"expected low <= high, got {values!r}")
    return values


#: ``[low, high]`` with ``low <= high`` (equal: a fixed value).
Interval = Annotated[list[Number], AfterValidator(_range)]


def _one_or_list(value: Any) -> float | list[float]:
    values = value if isinstance(value, list) else [value]
    if not 1 <= len(values) <= 3:
        raise ValueError(f"expected a number or a list of up to 3 numbers, got {short_repr(value)}")
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not abs(v) < 1e300:
            raise ValueError(f"expected finite numbers, got {short_repr(value)}")
    return [float(v) for v in values] if isinstance(value, list) else float(value)


#: One number for every component of a sensor's channel, or one per component.
PerComponent = Annotated[Any, AfterValidator(_one_or_list)]


#: The fastest current a scenario (or a Monte Carlo draw) may ask for, m/s: well beyond any
#: ocean current (the Gulf Stream peaks near 2.5 m/s), a guard against typos.
MAX_CURRENT_SPEED = 20.0


class CurrentSection(StrictModel):
    """``[current]``: the water's velocity, inertial NED (``rovtrack.ocean.currents``).

    ``kind = "constant"`` or ``"gauss-markov"`` (mean-reverting). ``speed`` (m/s) flows towards
    ``direction_deg`` (clockwise from north: 90 is towards east), ``vertical_deg`` below the
    horizontal. ``gauss-markov`` adds ``sigma`` (m/s, the stationary standard deviation of each
    NED component) and ``time_constant`` (s).
    """

    kind: Literal[CURRENTS.using("CurrentSection")]
    speed: NonNegative = 0.0
    direction_deg: Number = 0.0
    vertical_deg: Annotated[Number, Field(ge=-90.0, le=90.0)] = 0.0
    sigma: NonNegative = 0.0
    time_constant: Positive | None = None

    @model_validator(mode="after")
    def _kind_keys(self) -> CurrentSection:
        if self.speed > MAX_CURRENT_SPEED:
            raise ValueError(
                f"expected a current speed <= {MAX_CURRENT_SPEED:g} m/s, got {self.speed!r}"
            )
        if self.kind == "gauss-markov" and self.time_constant is None:
            raise ValueError('kind = "gauss-markov" needs time_constant (s)')
        if self.kind == "constant" and (self.sigma != 0.0 or self.time_constant is not None):
            raise ValueError('sigma and time_constant apply only to kind = "gauss-markov"')
        return self


#: Sensor grades: channel -> preset name -> values (sources in docs/ocean.md).
SENSOR_PRESETS: dict[str, dict[str, dict[str, float]]] = {
    "position": {
        "usbl": {"sigma": 0.16, "rate": 1.0, "delay": 0.5},
        "lbl": {"sigma": 0.05, "rate": 0.2, "delay": 1.0},
    },
    "depth": {"pressure": {"sigma": 0.05, "rate": 10.0, "delay": 0.0}},
    "attitude": {"ahrs": {"sigma": 0.0087, "rate": 20.0, "delay": 0.0}},
    "velocity": {"dvl": {"sigma": 0.042, "bias": 0.005, "rate": 5.0, "delay": 0.0}},
    "rate": {"gyro": {"sigma": 0.001, "rate": 100.0, "delay": 0.0}},
}


class SensorChannel(StrictModel):
    """``[sensors.CHANNEL]``: one channel's sensor (``rovtrack.ocean.sensors``).

    ``preset`` (a grade of :data:`SENSOR_PRESETS`) then overrides: ``sigma`` (noise standard
    deviation) and ``bias``, one number or one per component, in the channel's unit (m, rad,
    m/s, rad/s); ``rate`` (Hz; 0 = every step) and ``delay`` (s), whole numbers of steps.
    """

    preset: str | None = None
    sigma: PerComponent = None
    bias: PerComponent = None
    rate: NonNegative | None = None
    delay: NonNegative | None = None

    def resolved(self, channel: str) -> dict[str, Any]:
        """The preset's values with this table's overrides."""
        values: dict[str, Any] = {"sigma": 0.0, "bias": 0.0, "rate": 0.0, "delay": 0.0}
        if self.preset is not None:
            grades = SENSOR_PRESETS[channel]
            if self.preset not in grades:
                raise ValueError(
                    f"unknown {channel} preset {self.preset!r} (expected one of: "
                    f"{', '.join(grades)})"
                )
            values.update(grades[self.preset])
        for key in ("sigma", "bias", "rate", "delay"):
            if getattr(self, key) is not None:
                values[key] = getattr(self, key)
        sigma = values["sigma"] if isinstance(values["sigma"], list) else [values["sigma"]]
        if any(s < 0 for s in sigma):
            raise ValueError(f"expected sigma >= 0, got {short_repr(values['sigma'])}")
        return values


class SensorsSection(StrictModel):
    """``[sensors]``: navigation sensors per channel; a channel not given is measured exactly.

    Channels: ``position`` (x, y), ``depth`` (z), ``attitude`` (psi; 6 DoF phi, theta, psi),
    ``velocity`` (u, v, w over ground), ``rate`` (r; 6 DoF p, q, r). ``filter``: ``"none"``
    (the controller reads the held measurements) or ``"dead-reckoning"`` (the pose is dead
    reckoned from the measured velocities and corrected by each fix with ``filter_gain``).
    """

    filter: Literal[SENSOR_FILTERS.using("SensorsSection")] = "none"
    filter_gain: Annotated[Number, Field(gt=0.0, le=1.0)] = 0.2

    position: SensorChannel | None = None
    depth: SensorChannel | None = None
    attitude: SensorChannel | None = None
    velocity: SensorChannel | None = None
    rate: SensorChannel | None = None

    def channels(self) -> dict[str, SensorChannel]:
        names = ("position", "depth", "attitude", "velocity", "rate")
        return {n: getattr(self, n) for n in names if getattr(self, n) is not None}

    @model_validator(mode="after")
    def _presets(self) -> SensorsSection:
        for name, channel in self.channels().items():
            channel.resolved(name)
        return self


class FaultEntry(StrictModel):
    """``[[fault]]``: thruster ``thruster`` (1-based index, or its name) fails at ``time`` (s):
    ``kind = "dead"`` (delivers 0), ``"stuck"`` (delivers ``value`` N) or ``"efficiency"``
    (delivers ``value`` x what it would, 0 <= value <= 1)."""

    thruster: int | str
    kind: Literal[FAULTS.using("FaultEntry")]
    time: NonNegative = 0.0
    value: Number | None = None

    @model_validator(mode="after")
    def _value(self) -> FaultEntry:
        if isinstance(self.thruster, int) and self.thruster < 1:
            raise ValueError(f"expected a thruster number >= 1, got {self.thruster}")
        if self.kind == "dead" and self.value is not None:
            raise ValueError('value does not apply to kind = "dead"')
        if self.kind != "dead" and self.value is None:
            raise ValueError(f'kind = "{self.kind}" needs value')
        if self.kind == "efficiency" and not 0.0 <= self.value <= 1.0:
            raise ValueError(f"expected an efficiency value in [0, 1], got {self.value!r}")
        return self


# -- Monte Carlo ----------------------------------------------------------------------------------
class CurrentRandomization(StrictModel):
    """``[uncertainty.current]``: per-run current (Monte Carlo): ``speed`` (m/s) and
    ``direction_deg`` uniform on their intervals (a value not given stays the file's)."""

    speed: Interval | None = None
    direction_deg: Interval | None = None

    @model_validator(mode="after")
    def _non_negative(self) -> CurrentRandomization:
        if self.speed is not None and self.speed[0] < 0:
            raise ValueError(f"expected speeds >= 0, got {self.speed!r}")
        if self.speed is not None and self.speed[1] > MAX_CURRENT_SPEED:
            raise ValueError(
                f"expected speeds <= {MAX_CURRENT_SPEED:g} m/s (as [current] speed), "
                f"got {self.speed!r}"
            )
        return self


class SensorRandomization(StrictModel):
    """``[uncertainty.sensors]``: per-run sensors (Monte Carlo): every sensor's ``sigma`` times a
    ``noise_scale`` uniform on its interval. The noise itself is always drawn per run."""

    noise_scale: Interval | None = None

    @model_validator(mode="after")
    def _non_negative(self) -> SensorRandomization:
        if self.noise_scale is not None and self.noise_scale[0] < 0:
            raise ValueError(f"expected noise scales >= 0, got {self.noise_scale!r}")
        return self


class FaultRandomization(StrictModel):
    """``[uncertainty.fault]``: per-run fault times (Monte Carlo): each ``[[fault]]``'s ``time``
    uniform on ``time`` (s)."""

    time: Interval

    @model_validator(mode="after")
    def _non_negative(self) -> FaultRandomization:
        if self.time[0] < 0:
            raise ValueError(f"expected times >= 0, got {self.time!r}")
        return self


class ActuatorRandomization(StrictModel):
    """``[uncertainty.actuators]``: per-run thruster lag (Monte Carlo): one ``time_constant``
    (s) for all thrusters, uniform on its interval (needs ``[actuators]``)."""

    time_constant: Interval

    @model_validator(mode="after")
    def _non_negative(self) -> ActuatorRandomization:
        if self.time_constant[0] < 0:
            raise ValueError(f"expected time constants >= 0, got {self.time_constant!r}")
        return self


FaultAwareness = Literal["unaware", "aware"]


# -- Thruster dynamics ------------------------------------------------------------------------
def _per_thruster(value: Any) -> float | list[float]:
    values = value if isinstance(value, list) else [value]
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (0.0 <= v < 1e300):
            raise ValueError(f"expected a number >= 0 or a list of them, got {short_repr(value)}")
    return [float(v) for v in values] if isinstance(value, list) else float(value)


#: A value >= 0 for every thruster, or a list with one per thruster.
PerThruster = Annotated[Any, AfterValidator(_per_thruster)]


class ThrustCurveSection(StrictModel):
    """``[actuators.thrust_curve]``: thrust (N) against command (``rovtrack.actuators.dynamics.
    ThrustCurve``): ``command`` strictly increasing, ``thrust`` non-decreasing, the same length
    (at least 2); ``resolution`` the command quantum (0: continuous); ``scale`` the delivered
    thrust over the curve's (e.g. 0.86 for a battery below the curve's voltage)."""

    command: Annotated[list[Number], Field(min_length=2, max_length=1000)]
    thrust: Annotated[list[Number], Field(min_length=2, max_length=1000)]
    resolution: NonNegative = 0.0
    scale: Positive = 1.0

    @model_validator(mode="after")
    def _curve(self) -> ThrustCurveSection:
        from ..actuators.dynamics import ThrustCurve

        ThrustCurve(tuple(self.command), tuple(self.thrust), self.resolution, self.scale)
        return self


class ActuatorSection(StrictModel):
    """``[actuators]``: thruster dynamics (an option; without the table thrusters are
    instantaneous, paper mode). ``time_constant`` (s, first-order lag), ``rate_limit`` (N/s),
    ``deadband`` (N): one number for all thrusters or a list of one per thruster; 0 switches
    an effect off (``rovtrack.actuators.dynamics.ThrusterDynamics``); ``thrust_curve``: the
    thrusters' static curve from command units (:class:`ThrustCurveSection`)."""

    time_constant: PerThruster = 0.0
    rate_limit: PerThruster = 0.0
    deadband: PerThruster = 0.0
    thrust_curve: ThrustCurveSection | None = None
