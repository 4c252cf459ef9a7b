"""Ocean currents: constant or first-order Gauss-Markov, inertial frame (an option).

A current is the water's velocity ``v_c = [v_N, v_E, v_D]`` in the inertial NED frame (m/s),
irrotational. The plant feels it through the relative velocity ``nu_r = nu - nu_c`` with
``nu_c = [R^T v_c; 0, 0, 0]`` (4 DoF: ``R = R(psi)`` and ``nu_c = [R^T v_c, 0]``), which enters
the added-mass Coriolis and the damping terms (Fossen 2021, §10.3; ``vehicle.dof4``/``dof6``).

Kinds (:data:`CURRENTS`, the ``[current] kind`` of a scenario):

* ``constant``: ``v_c`` fixed.
* ``gauss-markov``: each component is an Ornstein-Uhlenbeck process that *reverts to the mean*
  ``v_mean`` with time constant ``T`` (s) and stationary standard deviation ``sigma`` (m/s),
  sampled exactly at the steps:
  ``v_{k+1} = v_mean + (v_k - v_mean) a + sigma sqrt(1 - a^2) w_k``, ``a = exp(-dt/T)``,
  ``w_k ~ N(0, 1)``, starting from a stationary draw. Between two steps ``v_c`` is linear in
  time (so its rate ``(v_{k+1} - v_k)/dt`` is held over the step, and the RK4 stages see a
  continuous current). uuv_simulator's ``GaussMarkovProcess`` (``uuv_world_plugins``) differs:
  it updates ``x = (1 - dt mu) x + a U(-0.5, 0.5)`` on the current's speed and on its two angles,
  so each decays towards zero rather than towards its ``mean`` (which is only its start value),
  its uniform noise is not scaled with the step (the statistics depend on the update rate), and
  it is clipped to ``[min, max]``.

The draws use the run's random stream (``sim.step.start`` seeds it from the run's noise seed),
so both engines draw the same numbers.

Block (:func:`CurrentModel.pack`, :data:`BLOCK_SIZE` floats): kind tag, mean (3), sigma (3),
time constant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import law, standard_normal
from .._shapes import Block
from ..kinds import CURRENTS as CURRENT_KINDS
from ..kinematics import rotate_transpose, yaw_rotate_transpose

NONE_TAG = CURRENT_KINDS.tag("none")
CONSTANT_TAG = CURRENT_KINDS.tag("constant")
GAUSS_MARKOV_TAG = CURRENT_KINDS.tag("gauss-markov")
#: The block: kind tag, mean (NED, m/s), sigma (m/s), time constant (s).
BLOCK = Block("C_", ("kind", 1), ("mean", 3), ("sigma", 3), ("time", 1))
C_KIND, C_MEAN, C_SIGMA, C_TIME = BLOCK.offsets
BLOCK_SIZE = BLOCK.size


def current_vector(speed: float, direction_deg: float, vertical_deg: float = 0.0) -> np.ndarray:
    """``v_c`` (NED, m/s) of a current of ``speed`` flowing towards ``direction_deg`` (clockwise
    from north, so 90 is towards east), ``vertical_deg`` below the horizontal (down positive)."""
    d, g = math.radians(direction_deg), math.radians(vertical_deg)
    return np.array([math.cos(g) * math.cos(d), math.cos(g) * math.sin(d), math.sin(g)]) * speed


@dataclass(frozen=True)
class CurrentModel:
    """A current (see the module): ``kind``, ``mean`` ``v_c`` (NED, m/s), ``sigma`` (m/s, the
    stationary standard deviation of each component; gauss-markov only), ``time_constant`` (s)."""

    kind: str
    mean: tuple[float, float, float]
    sigma: tuple[float, float, float] = (0.0, 0.0, 0.0)
    time_constant: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in CURRENTS:
            known = ", ".join(CURRENTS)
            raise ValueError(f"unknown current kind {self.kind!r} (expected one of: {known})")
        if not all(math.isfinite(v) for v in (*self.mean, *self.sigma)):
            raise ValueError("current: mean and sigma must be finite")
        if any(s < 0 for s in self.sigma):
            raise ValueError("current: sigma must be >= 0")
        if self.kind == "gauss-markov" and not (
            math.isfinite(self.time_constant) and self.time_constant > 0
        ):
            raise ValueError("current: a gauss-markov current needs a time_constant > 0 s")

    def pack(self) -> np.ndarray:
        """The current's block (see the module)."""
        return BLOCK.pack(
            kind=CURRENTS[self.kind], mean=self.mean, sigma=self.sigma, time=self.time_constant
        )


#: ``[current] kind`` -> law tag (the kinds a scenario may name; :data:`rovtrack.kinds.CURRENTS`).
CURRENTS: dict[str, int] = {k: CURRENT_KINDS.tag(k) for k in CURRENT_KINDS.selectable()}


def no_current() -> np.ndarray:
    """The block of still water."""
    return np.zeros(BLOCK_SIZE)


@law(inline="llvm")
def initial(c, out):
    """The current at ``t = 0`` into ``out`` (3): the mean, plus a stationary draw if random."""
    tag = c[C_KIND]
    for i in range(3):
        out[i] = c[C_MEAN + i]
    if tag == GAUSS_MARKOV_TAG:
        for i in range(3):
            out[i] = out[i] + c[C_SIGMA + i] * standard_normal()
    elif tag != CONSTANT_TAG and tag != NONE_TAG:
        raise ValueError("unknown current tag")


@law(inline="llvm")
def advance(c, dt, now, following):
    """One step: ``now`` takes the value of ``following`` (``v_k``), ``following`` becomes
    ``v_{k+1}`` (see the module). An unknown tag is an error, as in :func:`initial`."""
    tag = c[C_KIND]
    for i in range(3):
        now[i] = following[i]
    if tag == GAUSS_MARKOV_TAG:
        a = math.exp(-dt / c[C_TIME])
        b = math.sqrt(1.0 - a * a)
        for i in range(3):
            mean = c[C_MEAN + i]
            w = standard_normal()
            following[i] = mean + (now[i] - mean) * a + c[C_SIGMA + i] * b * w
    elif tag != CONSTANT_TAG and tag != NONE_TAG:
        raise ValueError("unknown current tag")


@law(inline="llvm")
def body_current(n, att6, att4_c, att4_s, nu, now, following, elapsed, dt, nu_c, nu_c_dot):
    """``nu_c`` and its rate ``nu_c_dot`` (body, n each) ``elapsed`` s into a step of ``dt`` s.

    ``v_c = v_k + (elapsed/dt) (v_{k+1} - v_k)``, ``v_c_dot = (v_{k+1} - v_k)/dt`` (NED);
    ``nu_c = [R^T v_c; 0]`` and ``d/dt (R^T v_c) = R^T v_c_dot - omega x (R^T v_c)`` with
    ``omega`` the body angular rate. ``att6`` is the 6-DoF ``R_zyx`` (row-major) when ``n == 6``;
    on 4 DoF ``R = R(psi)`` from ``att4_c, att4_s`` = cos, sin psi.
    """
    frac = elapsed / dt
    vx = now[0] + frac * (following[0] - now[0])
    vy = now[1] + frac * (following[1] - now[1])
    vz = now[2] + frac * (following[2] - now[2])
    ax = (following[0] - now[0]) / dt
    ay = (following[1] - now[1]) / dt
    az = (following[2] - now[2]) / dt
    for i in range(n):
        nu_c[i] = 0.0
        nu_c_dot[i] = 0.0
    if n == 6:
        nu_c[0], nu_c[1], nu_c[2] = rotate_transpose(att6, 0, vx, vy, vz)
        nu_c_dot[0], nu_c_dot[1], nu_c_dot[2] = rotate_transpose(att6, 0, ax, ay, az)
        p, q, r = nu[3], nu[4], nu[5]
        c0, c1, c2 = nu_c[0], nu_c[1], nu_c[2]
        nu_c_dot[0] -= q * c2 - r * c1
        nu_c_dot[1] -= r * c0 - p * c2
        nu_c_dot[2] -= p * c1 - q * c0
    else:
        nu_c[0], nu_c[1] = yaw_rotate_transpose(att4_c, att4_s, vx, vy)
        nu_c[2] = vz
        r = nu[3]
        bx, by = yaw_rotate_transpose(att4_c, att4_s, ax, ay)
        nu_c_dot[0] = bx + r * nu_c[1]
        nu_c_dot[1] = by - r * nu_c[0]
        nu_c_dot[2] = az
