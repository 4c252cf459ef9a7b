"""Navigation sensors: what the controller and the observer see instead of the true state.

Each of the ``2 n`` components of ``[eta, nu]`` (n = 4 or 6) is measured by its channel's
sensor (:data:`CHANNELS`): a sample every ``period`` steps (the sensor's rate), the true value
at the sample time plus a constant ``bias`` plus Gaussian noise of standard deviation ``sigma``
(one draw per sample), available ``delay`` steps later and held until the next sample arrives
(zero-order hold). Until the first sample arrives (``k < delay``) the sample taken at step 0
is used: the vehicle starts from a known fix.

So, at step ``k``, component ``i`` reads ``y_i(k) = x_i(t_s) + b_i + sigma_i w_s`` with
``s = period_i floor((k - delay_i) / period_i)`` (``s = 0`` while ``k < delay_i``).

Between the sensors and the controller sits, by default, nothing: the laws see the held,
noisy, late measurements (``filter = "none"``). With ``filter = "dead-reckoning"`` the pose the
controller reads is a complementary dead-reckoning estimate ``eta_hat``, the usual ROV
navigation of a DVL aided by acoustic fixes:

* every step, ``eta_hat += dt J(eta_hat) nu_m`` with the measured velocities ``nu_m`` of the
  previous step (Euler; ``J`` as the plant's, with the estimate's own angles);
* when a component's sample taken at step ``s`` arrives (``delay`` steps later), its innovation
  against the estimate *at the sample time* (kept with the sample) corrects the estimate:
  ``eta_hat_i += g (y_i(s) - eta_hat_i(s))``, which handles the delay without replaying the
  past. ``g`` is ``filter_gain`` (0-1) for a channel with a sensor; 1 for an exact channel
  (no sensor), so such a component reads its true value.

The velocities the controller reads are always the held measurements.

Noise is drawn from the run's random stream (seeded from the run's noise seed by
``sim.step.start``), inside the compiled step, so both engines see the same noise. A sensor
with ``sigma = 0`` draws nothing.

Block (:meth:`SensorSuite.pack`): a flag, the filter flag, then per component (12 slots; a
4-DoF vehicle uses the first 8, ``[x, y, z, psi, u, v, w, r]``) sigma, bias, period (steps),
delay (steps), filter gain.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._jit import law, standard_normal
from .._shapes import Block
from ..kinds import SENSOR_FILTERS
from ..vehicle import dof4, dof6

#: Components a block has room for: ``[eta, nu]`` of a 6-DoF vehicle.
SLOTS = 2 * dof6.DOF
#: The block: the flag, the filter flag, then per slot sigma, bias, period (steps), delay
#: (steps), filter gain.
BLOCK = Block(
    "S_",
    ("on", 1),
    ("filter", 1),
    ("sigma", SLOTS),
    ("bias", SLOTS),
    ("period", SLOTS),
    ("delay", SLOTS),
    ("gain", SLOTS),
)
S_ON, S_FILTER, S_SIGMA, S_BIAS, S_PERIOD, S_DELAY, S_GAIN = BLOCK.offsets
BLOCK_SIZE = BLOCK.size
#: Floats of a row of a run's ring of samples (``measure``): the samples, then the estimates
#: when they were taken.
RING_WIDTH = 2 * SLOTS
#: Longest delay (s): beyond any acoustic link's (a USBL fix at 4 km depth is ~6 s late); it
#: bounds the samples a run keeps in flight (``ring_size``).
MAX_DELAY = 60.0
#: Longest sampling period (s).
MAX_PERIOD = 3600.0
#: ``[sensors] filter`` -> flag (its tag in :data:`rovtrack.kinds.SENSOR_FILTERS`; 0: none).
FILTERS: dict[str, int] = {k: SENSOR_FILTERS.tag(k) for k in SENSOR_FILTERS}
NO_FILTER = SENSOR_FILTERS.tag("none")

#: Channel -> the components of ``[eta, nu]`` it measures, on 4 and on 6 DoF.
CHANNELS: dict[str, tuple[tuple[int, ...], tuple[int, ...]]] = {
    "position": ((0, 1), (0, 1)),  # horizontal position x, y (e.g. USBL or LBL), m
    "depth": ((2,), (2,)),  # z (a pressure sensor), m
    "attitude": ((3,), (3, 4, 5)),  # psi; on 6 DoF phi, theta, psi (AHRS, compass), rad
    "velocity": ((4, 5, 6), (6, 7, 8)),  # u, v, w over ground (DVL bottom lock), m/s
    "rate": ((7,), (9, 10, 11)),  # r; on 6 DoF p, q, r (gyros), rad/s
}


class SensorError(ValueError):
    """A sensor's value that cannot be simulated: ``key`` (``channel.field``) and ``reason``."""

    def __init__(self, key: str, reason: str) -> None:
        self.key = key
        self.reason = reason
        super().__init__(f"{key}: {reason}")


@dataclass(frozen=True)
class Sensor:
    """One channel's sensor: ``sigma`` and ``bias`` (one value, or one per component; units of
    the channel: m, rad, m/s, rad/s), ``rate`` (Hz; 0: every step), ``delay`` (s)."""

    sigma: tuple[float, ...] = (0.0,)
    bias: tuple[float, ...] = (0.0,)
    rate: float = 0.0
    delay: float = 0.0


@dataclass(frozen=True)
class SensorSuite:
    """The sensors of a run: channel name (:data:`CHANNELS`) -> :class:`Sensor`; channels not
    named are perfect (every step, no noise, no delay). ``filter`` (:data:`FILTERS`) and its
    ``filter_gain`` (0-1, the fraction of a fix's innovation taken)."""

    sensors: dict
    filter: str = "none"
    filter_gain: float = 0.2

    def __post_init__(self) -> None:
        if self.filter not in FILTERS:
            raise ValueError(SENSOR_FILTERS.unknown(self.filter))
        if not 0.0 < self.filter_gain <= 1.0:
            raise ValueError(f"filter_gain: expected a number in (0, 1], got {self.filter_gain}")

    def pack(self, dof: int, dt: float) -> np.ndarray:
        """The block for a ``dof`` vehicle simulated with step ``dt`` (s).

        Raises ValueError when a rate's period or a delay is not a whole number of steps (to
        1e-9), or a value has the wrong number of components.
        """
        sigma, bias, delay = np.zeros(SLOTS), np.zeros(SLOTS), np.zeros(SLOTS)
        period, gain = np.ones(SLOTS), np.ones(SLOTS)
        for name, sensor in self.sensors.items():
            if name not in CHANNELS:
                raise ValueError(f"unknown sensor channel {name!r} (expected one of {CHANNELS})")
            comps = CHANNELS[name][0 if dof == 4 else 1]
            sigmas = _per_component(f"{name}.sigma", sensor.sigma, len(comps))
            biases = _per_component(f"{name}.bias", sensor.bias, len(comps))
            if not 0.0 <= sensor.delay <= MAX_DELAY:
                got = f"{sensor.delay:g}"
                raise SensorError(f"{name}.delay", f"expected 0 to {MAX_DELAY:g} s, got {got}")
            if sensor.rate != 0 and not 1.0 / sensor.rate <= MAX_PERIOD:
                slowest = f"{1 / MAX_PERIOD:.3g} Hz (1 per hour)"
                raise SensorError(f"{name}.rate", f"expected 0 or at least {slowest}")
            steps = 1 if sensor.rate == 0 else steps_of(f"{name}.rate", 1.0 / sensor.rate, dt)
            late = steps_of(f"{name}.delay", sensor.delay, dt, allow_zero=True)
            for c, i in enumerate(comps):
                sigma[i] = sigmas[c]
                bias[i] = biases[c]
                period[i] = steps
                delay[i] = late
                gain[i] = self.filter_gain
        return BLOCK.pack(
            on=1.0,
            filter=FILTERS[self.filter],
            sigma=sigma,
            bias=bias,
            period=period,
            delay=delay,
            gain=gain,
        )


def _per_component(name: str, values, count: int) -> np.ndarray:
    a = np.asarray(values, dtype=float).ravel()
    if a.size == 1:
        a = np.full(count, a[0])
    if a.size != count:
        raise SensorError(name, f"expected 1 or {count} numbers (one per component), got {a.size}")
    return a


def steps_of(name: str, seconds: float, dt: float, allow_zero: bool = False) -> int:
    """``seconds`` as a whole number of steps of ``dt``; ValueError if it is not one."""
    steps = round(seconds / dt)
    if abs(steps * dt - seconds) > 1e-9 * max(1.0, seconds) or (steps < 1 and not allow_zero):
        what = "period" if name.endswith(".rate") else "delay"
        raise SensorError(
            name,
            f"expected a {what} that is a whole number of steps of dt = {dt:g} s"
            + ("" if allow_zero else " (at least one)")
            + f", got {seconds:g} s",
        )
    return int(steps)


def no_sensors() -> np.ndarray:
    """The block of a perfect state measurement (paper mode)."""
    return np.zeros(BLOCK_SIZE)


def ring_size(block: np.ndarray) -> int:
    """Samples a component must keep in flight: ``delay // period + 2`` at most."""
    if block[S_ON] == 0.0:
        return 1
    period = block[S_PERIOD : S_PERIOD + SLOTS]
    delay = block[S_DELAY : S_DELAY + SLOTS]
    return int(np.max(delay // period)) + 2


@law(inline="llvm")
def measure(s, k, n, dt, eta, nu, ring, eta_m, nu_m, att, rate):
    """The measurements of step ``k`` into ``eta_m``, ``nu_m`` (n each; see the module).

    ``ring`` (Q, :data:`RING_WIDTH`) keeps each component's last samples (sample ``j`` in row
    ``j % Q``, its first :data:`SLOTS` columns) and, for the filter, the estimate when each was
    taken (the next :data:`SLOTS`). With the filter, ``eta_m`` holds the estimate from the last
    step on entry (``k > 0``) and ``nu_m`` the velocities measured then; ``att``
    (``dof6.ATT_SIZE`` floats) and ``rate`` (1 x n) are scratch.
    """
    q = ring.shape[0]
    filtered = s[S_FILTER] != NO_FILTER
    if filtered and k > 0:
        dead_reckon(n, dt, eta_m, nu_m, att, rate)
    for slot in range(2 * n):  # component `slot` of [eta, nu]
        period = int(s[S_PERIOD + slot])
        delay = int(s[S_DELAY + slot])
        if k % period == 0:
            truth = eta[slot] if slot < n else nu[slot - n]
            value = truth + s[S_BIAS + slot]
            sigma = s[S_SIGMA + slot]
            if sigma > 0.0:
                value = value + sigma * standard_normal()
            ring[(k // period) % q, slot] = value
            if filtered and slot < n:
                ring[(k // period) % q, SLOTS + slot] = eta_m[slot] if k > 0 else value
        j = (k - delay) // period if k >= delay else 0
        held = ring[j % q, slot]
        if slot >= n:
            nu_m[slot - n] = held
        elif not filtered or k == 0:
            eta_m[slot] = held
        elif k >= delay and (k - delay) % period == 0:  # a fix arrives: correct the estimate
            eta_m[slot] += s[S_GAIN + slot] * (held - ring[j % q, SLOTS + slot])


@law(inline="llvm")
def dead_reckon(n, dt, eta_hat, nu_m, att, rate):
    """``eta_hat += dt J(eta_hat) nu_m``, with the plant's own kinematics (``pose_rate`` of
    :mod:`rovtrack.vehicle.dof4` / ``dof6``); ``att`` (13) and ``rate`` (1, >= n) are scratch."""
    if n == 4:
        dof4.attitude(eta_hat, att)
        dof4.pose_rate(att, nu_m, rate, 0)
    else:
        dof6.attitude(eta_hat, att)
        dof6.pose_rate(att, nu_m, rate, 0)
    for i in range(n):
        eta_hat[i] += dt * rate[0, i]
