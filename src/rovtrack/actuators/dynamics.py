"""Thruster dynamics: dead band, thrust curve, first-order lag and rate limit (docs/spec.md §8).

An option (paper mode has none): :class:`ThrusterDynamics` and :class:`ThrustCurve` pack the
block after the allocation's limits (:func:`.configuration.dynamics_offset`), which the law
:func:`respond` reads each step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import law
from .._shapes import Sized
from .configuration import dynamics_offset

#: The thruster dynamics' block (:meth:`ThrusterDynamics.pack`; sizes per ``m``, fixed): a
#: flag, ``T``, ``R``, ``d`` per thruster, then the thrust curve (its own block, or a 0).
DYNAMICS = Sized(
    "D_",
    ("m",),
    ("flag", (0, 1)),
    ("time_constant", (1, 0)),
    ("rate_limit", (1, 0)),
    ("deadband", (1, 0)),
)
D_FLAG, D_TIME_CONSTANT, D_RATE_LIMIT, D_DEADBAND, D_CURVE = range(len(DYNAMICS.names) + 1)
_D_M, _D_1 = DYNAMICS.starts
#: A thrust curve's block of ``k`` points (:meth:`ThrustCurve.pack`): the point count, the
#: command resolution, the scale, the commands, the thrusts.
CURVE = Sized(
    "CURVE_",
    ("k",),
    ("count", (0, 1)),
    ("resolution", (0, 1)),
    ("scale", (0, 1)),
    ("command", (1, 0)),
    ("thrust", (1, 0)),
)
CURVE_COUNT, CURVE_RESOLUTION, CURVE_SCALE, CURVE_COMMAND, CURVE_THRUST = range(len(CURVE.names))
_C_K, _C_1 = CURVE.starts


@law(inline="ir")
def dynamics_start(i, m):
    """Where field ``i`` (``D_*``; ``D_CURVE``: the thrust curve) starts in the dynamics block."""
    return _D_M[i] * m + _D_1[i]


@law(inline="ir")
def curve_start(i, k):
    """Where field ``i`` (``CURVE_*``) starts in a ``k``-point thrust curve's block."""
    return _C_K[i] * k + _C_1[i]


@law(inline="llvm")
def curve_thrust(p, c, u):
    """The thrust a thruster delivers when asked for ``u`` N, through the thrust curve at
    ``p[c:]`` (``ThrusterDynamics.pack``): the command ``u`` maps to on the curve (its inverse;
    on a flat stretch, its first command), rounded to the command resolution and clipped to the
    curve's range, then the curve's thrust at that command times ``scale``."""
    k = int(p[c + CURVE_COUNT])
    resolution, scale = p[c + CURVE_RESOLUTION], p[c + CURVE_SCALE]
    cmd, thr = c + curve_start(CURVE_COMMAND, k), c + curve_start(CURVE_THRUST, k)
    if u <= p[thr]:
        command = p[cmd]
    elif u >= p[thr + k - 1]:
        command = p[cmd + k - 1]
    else:
        i = 0
        while p[thr + i + 1] < u:
            i += 1
        lo, hi = p[thr + i], p[thr + i + 1]
        command = p[cmd + i] + (u - lo) / (hi - lo) * (p[cmd + i + 1] - p[cmd + i])
    if resolution > 0.0:  # a float floor: math.floor is an int64 in numba, and wraps
        command = np.floor(command / resolution + 0.5) * resolution
        command = min(max(command, p[cmd]), p[cmd + k - 1])
    i = 0
    while i < k - 2 and p[cmd + i + 1] < command:
        i += 1
    x0, x1 = p[cmd + i], p[cmd + i + 1]
    f = (command - x0) / (x1 - x0)
    return scale * (p[thr + i] + f * (p[thr + i + 1] - p[thr + i]))


#: Below this ``dt / T`` the lag uses ``expm1`` and a series (``1 - exp(-x)`` has lost 10
#: of its 16 digits); above it, the closed form as it always was.
SMALL_STEP_RATIO = 1e-6


@law(inline="llvm")
def respond(p, m, n, dt, u, state, force, now):
    """Thruster dynamics over one step (``ThrusterDynamics``): the thrust each thruster delivers.

    ``u`` is what the allocation asks (within the limits); ``state`` the delivered thrust at the
    end of the last step (updated here to this step's end); ``force`` receives the thrust held
    over this step (its mean over the step, what the plant integrates), ``now`` its value at
    the step's start (the right limit: continuous with the last step under a lag or a rate
    limit, else it jumps at once; what the time series log).

    Per thruster: a dead band (``|u| < d`` gives 0), the thrust curve (when there is one:
    :func:`curve_thrust`), then a first-order lag of time constant ``T`` solved exactly for a
    command held over the step (``state`` follows ``u + (state - u) exp(-dt/T)``, ``force`` is
    its mean over the step), then a rate limit (the change of ``state`` at most ``R dt``;
    ``force`` the mean of the ramp, exact without a lag; with both, the lag's mean where the
    rate limit does not bind).
    """
    a = dynamics_offset(m, n)
    curve = a + dynamics_start(D_CURVE, m)
    for j in range(m):
        T = p[a + dynamics_start(D_TIME_CONSTANT, m) + j]
        R = p[a + dynamics_start(D_RATE_LIMIT, m) + j]
        d = p[a + dynamics_start(D_DEADBAND, m) + j]
        target = u[j]
        if d > 0.0 and abs(target) < d:
            target = 0.0
        if p[curve + CURVE_COUNT] > 0.0:
            target = curve_thrust(p, curve, target)
        start = state[j]
        now[j] = start if (T > 0.0 or R > 0.0) else target
        x = dt / T if T > 0.0 else 0.0
        if T > 0.0 and x > SMALL_STEP_RATIO:
            decay = math.exp(-x)
            end = target + (start - target) * decay
            mean = target + (start - target) * (T / dt) * (1.0 - decay)
        elif T > 0.0:  # a lag far slower than the step: the thruster barely moves
            # 1 - exp(-x) has lost its digits here (a T of 1e15 s gave 0: no lag at all), so
            # the end moves by the exact -expm1(-x) of the way, and the mean by the series of
            # its share 1 - (1 - e^-x) / x = x/2 - x^2/6 + x^3/24 - ...
            end = start + (target - start) * -math.expm1(-x)
            mean = start + (target - start) * (x * (0.5 - x * (1.0 / 6.0 - x / 24.0)))
        else:
            end = target
            mean = target
        if R > 0.0:
            step = R * dt
            change = end - start
            if change > step:
                end = start + step
                mean = start + 0.5 * step
            elif change < -step:
                end = start - step
                mean = start - 0.5 * step
            elif T == 0.0:  # the ramp reaches the target within the step, then holds
                mean = end - change * abs(change) / (2.0 * step)
        state[j] = end
        force[j] = mean


@dataclass(frozen=True)
class ThrusterDynamics:
    """Per-thruster dynamics (an option; paper mode has none): what a thruster delivers.

    Attributes (one value per thruster, or one for all)
    ----------
    time_constant : first-order lag ``T``, s (0: instantaneous). uuv_simulator's RexROV
        thrusters use 0.05 s.
    rate_limit : largest change of the delivered thrust, N/s (0: none).
    deadband : commands below this magnitude deliver nothing, N (0: none).

    The allocation's saturated command drives the dynamics, the plant and the observer feel
    the delivered thrust's mean over each step (:func:`respond`); the time series log the asked
    ``u_j`` and the delivered ``u_del_j`` at the step's start.
    """

    time_constant: tuple[float, ...]
    rate_limit: tuple[float, ...]
    deadband: tuple[float, ...]
    #: The thrust curve (:class:`ThrustCurve`), or None: the thruster delivers what it is asked.
    curve: ThrustCurve | None = None

    @classmethod
    def create(
        cls, m: int, time_constant=0.0, rate_limit=0.0, deadband=0.0, curve=None
    ) -> ThrusterDynamics:
        def per_thruster(name, value):
            a = np.broadcast_to(np.asarray(value, dtype=float), (m,))
            if not (np.all(np.isfinite(a)) and np.all(a >= 0)):
                raise ValueError(f"{name}: expected finite numbers >= 0, got {value}")
            return tuple(float(v) for v in a)

        return cls(
            per_thruster("time_constant", time_constant),
            per_thruster("rate_limit", rate_limit),
            per_thruster("deadband", deadband),
            curve,
        )

    def pack(self) -> np.ndarray:
        """The dynamics block: a flag (1), T, R, d per thruster, then the curve
        (:meth:`ThrustCurve.pack`, or a 0 when there is none)."""
        curve = self.curve.pack() if self.curve is not None else np.zeros(1)
        head = DYNAMICS.pack(
            (len(self.time_constant),),
            flag=1.0,
            time_constant=self.time_constant,
            rate_limit=self.rate_limit,
            deadband=self.deadband,
        )
        return np.concatenate([head, curve])


@dataclass(frozen=True)
class ThrustCurve:
    """A thruster's static thrust curve: thrust (N) against its command (PWM µs, throttle, ...).

    The vehicle's software turns the allocated thrust into a command through this curve (its
    inverse), the command is sent at ``resolution`` (its quantum, e.g. 1 µs; 0: continuous),
    and the thruster delivers ``scale`` times the curve's thrust at that command (``scale``
    < 1: a thruster weaker than the curve the software uses, e.g. a battery below the curve's
    voltage). With ``scale = 1`` and no resolution it only adds the curve's dead zone and its
    ends, where the delivered thrust saturates.

    Attributes
    ----------
    command : strictly increasing command values (at least 2).
    thrust : the thrust at each command, N, non-decreasing.
    resolution : command quantum (>= 0).  scale : delivered / curve thrust (> 0).
    """

    command: tuple[float, ...]
    thrust: tuple[float, ...]
    resolution: float = 0.0
    scale: float = 1.0

    def __post_init__(self) -> None:
        c, t = np.asarray(self.command, float), np.asarray(self.thrust, float)
        if c.size < 2 or c.shape != t.shape:
            raise ValueError("thrust_curve: command and thrust need the same length, at least 2")
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(t))):
            raise ValueError("thrust_curve: expected finite numbers")
        if np.any(np.diff(c) <= 0):
            raise ValueError("thrust_curve: expected strictly increasing commands")
        if np.any(np.diff(t) < 0):
            raise ValueError("thrust_curve: expected thrusts that never decrease with the command")
        if t[-1] <= t[0]:
            raise ValueError("thrust_curve: expected the thrust to rise somewhere")
        if not (self.resolution >= 0 and math.isfinite(self.resolution)):
            raise ValueError(f"thrust_curve.resolution: expected >= 0, got {self.resolution}")
        if not (self.scale > 0 and math.isfinite(self.scale)):
            raise ValueError(f"thrust_curve.scale: expected > 0, got {self.scale}")

    def pack(self) -> np.ndarray:
        """The curve's block: point count, resolution, scale, commands, thrusts."""
        return CURVE.pack(
            (len(self.command),),
            count=len(self.command),
            resolution=self.resolution,
            scale=self.scale,
            command=self.command,
            thrust=self.thrust,
        )
