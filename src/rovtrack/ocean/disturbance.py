"""External disturbances ``tau_d(t, eta, nu)``: body-frame generalized forces (docs/spec.md §3).

Disturbances are evaluated inside every RK4 stage (docs/spec.md §5, step 6), because the cable
force of scenario A depends on the vehicle's position. Each kind is a law on a packed block
(:data:`BLOCK_SIZE` floats) producing a force in the vehicle's generalized axes: ``[X, Y, Z, N]``
on a 4-DoF vehicle, ``[X, Y, Z, K, M, N]`` on a 6-DoF one. Vectors given with 4 entries mean
``[X, Y, Z, N]`` on either (no roll or pitch moment); 6 entries need a 6-DoF vehicle.

``frame = "inertial"`` forces are rotated into the body frame: on 4 DoF by ``J(psi)^T`` (x-y
only, as docs/spec.md §3.1), on 6 DoF by ``R_zyx^T`` (forces and moments alike).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from .._jit import law, variable
from ..kinds import DISTURBANCES, plant_laws
from ..kinematics import rotate_transpose, yaw_rotate_transpose
from ..vehicle import dof4, dof6

#: Order of the 7 polynomial coefficients of one cable force component:
#: ``f = c0 + cX X + cY Y + cZ Z + cXX X^2 + cYY Y^2 + cZZ Z^2``.
CABLE_TERMS: tuple[str, ...] = ("1", "X", "Y", "Z", "X^2", "Y^2", "Z^2")
CABLE_TAG = DISTURBANCES.tag("cable-tms")
SINUSOID_TAG = DISTURBANCES.tag("sinusoid")
CONSTANT_TAG = DISTURBANCES.tag("constant")
BODY_FRAME, INERTIAL_FRAME = 0, 1
#: ``frame`` of a disturbance -> its packed flag; any other value is an error.
FRAMES: dict[str, int] = {"body": BODY_FRAME, "inertial": INERTIAL_FRAME}
#: Floats per packed disturbance: the largest kind's, the cable's 3 x 7 coefficients and its
#: moment arm.
BLOCK_SIZE = 3 * len(CABLE_TERMS) + 1
#: Floats of a sinusoid's memo: the time and the force (up to 6 axes).
MEMO_SIZE = 1 + 6


@runtime_checkable
class Disturbance(Protocol):
    """A body-frame generalized force at time ``t`` (s) and state ``eta``, ``nu``."""

    def __call__(self, t: float, eta: np.ndarray, nu: np.ndarray) -> np.ndarray: ...


# -- laws ---------------------------------------------------------------------------------------
@law(inline="llvm")
def _into_axes(n, f0, f1, f2, moment_z, out):
    """``[f0, f1, f2, moment_z]`` into ``n`` generalized axes (no roll or pitch moment)."""
    out[0] = f0
    out[1] = f1
    out[2] = f2
    if n == 4:
        out[3] = moment_z
    else:
        out[3] = 0.0
        out[4] = 0.0
        out[5] = moment_z


@law(inline="llvm")
def _polynomial(p, q, a, X, Y, Z, XX, YY, ZZ):
    """One cable force component: the 7 coefficients at ``p[q, a:]`` summed in term order."""
    v = p[q, a] * 1.0
    v = v + p[q, a + 1] * X
    v = v + p[q, a + 2] * Y
    v = v + p[q, a + 3] * Z
    v = v + p[q, a + 4] * XX
    v = v + p[q, a + 5] * YY
    return v + p[q, a + 6] * ZZ


@law(inline="ir")
def cable(p, q, n, eta, out):
    """TMS cable force (paper §4.1, its ref. [38]): polynomials of the position (X, Y, Z).

    Row ``q`` of ``p`` holds f_X, f_Y, f_Z's 7 coefficients each (:data:`CABLE_TERMS` order)
    and the moment arm; ``M_psi = arm (f_X + f_Y + f_Z)``. Before any rotation.
    """
    X, Y, Z = eta[0], eta[1], eta[2]
    XX, YY, ZZ = X * X, Y * Y, Z * Z
    fx = _polynomial(p, q, variable(0), X, Y, Z, XX, YY, ZZ)  # one compilation for the three
    fy = _polynomial(p, q, variable(7), X, Y, Z, XX, YY, ZZ)
    fz = _polynomial(p, q, variable(14), X, Y, Z, XX, YY, ZZ)
    _into_axes(n, fx, fy, fz, p[q, 21] * (fx + fy + fz), out)


@law(inline="ir")
def sinusoid(p, q, n, t, memo, out):
    """``amplitude * sin(omega t + phase)`` per axis; row ``q`` of ``p``: amplitude, omega,
    phase (n each).

    Row ``q`` of ``memo`` keeps the last ``[t, force]``: RK4 stages 2 and 3 share their time,
    and the same inputs give the same bits, so the sines are not evaluated twice.
    """
    if memo[q, 0] != t:
        memo[q, 0] = t
        for i in range(n):
            memo[q, 1 + i] = p[q, i] * math.sin(p[q, n + i] * t + p[q, 2 * n + i])
    for i in range(n):
        out[i] = memo[q, 1 + i]


@law(inline="ir")
def constant(p, q, n, out):
    """A constant generalized force, row ``q`` of ``p``."""
    for i in range(n):
        out[i] = p[q, i]


@law(inline="llvm")
def inertial_to_body(n, att, f):
    """Rotate an inertial-frame force ``f`` (n,) into the body frame, in place.

    4 DoF: ``J(psi)^T`` on x-y (``att`` of :func:`rovtrack.vehicle.dof4.attitude`); 6 DoF:
    ``R_zyx^T`` on forces and moments (``att`` of :func:`rovtrack.vehicle.dof6.attitude`).
    """
    if n == 4:
        f[0], f[1] = yaw_rotate_transpose(att[dof4.ATT_C], att[dof4.ATT_S], f[0], f[1])
    else:
        f[0], f[1], f[2] = rotate_transpose(att, dof6.ATT_R, f[0], f[1], f[2])
        f[3], f[4], f[5] = rotate_transpose(att, dof6.ATT_R, f[3], f[4], f[5])


# -- Python shells ------------------------------------------------------------------------------
def _axes(values, dof: int, name: str) -> np.ndarray:
    """A 4- or 6-vector in the ``dof`` generalized axes (4 entries on 6 DoF: K = M = 0)."""
    v = np.asarray(values, dtype=float)
    if v.shape == (dof,):
        return v
    if v.shape == (4,):  # X, Y, Z, N on the plant's controlled axes
        full = np.zeros(dof)
        full[list(plant_laws(dof).CONTROLLED)] = v
        return full
    wanted = " or ".join(sorted({"4", str(dof)}))
    raise ValueError(f"{name}: expected {wanted} numbers for a {dof}-DoF vehicle, got {v.shape}")


def _frame(frame: str) -> str:
    """``frame`` if it is one of :data:`FRAMES`, else ValueError (never a silent body frame)."""
    if frame not in FRAMES:
        raise ValueError(f"frame: expected one of {tuple(FRAMES)}, got {frame!r}")
    return frame


class _Shell:
    """Evaluate a packed disturbance law from Python (one kind; see subclasses)."""

    TAG = -1
    frame = "body"

    def pack(self, dof: int) -> np.ndarray:
        """This disturbance's :data:`BLOCK_SIZE`-float block for a ``dof``-DoF vehicle."""
        raise NotImplementedError

    def evaluate(self, p, n, t, eta, memo, out) -> None:
        """This kind's law on its packed row ``p[0]``, before any rotation."""
        raise NotImplementedError

    def __call__(self, t: float, eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
        eta = np.asarray(eta, dtype=float)
        if eta.shape not in ((4,), (6,)):
            raise ValueError(f"eta: expected 4 or 6 numbers, got shape {eta.shape}")
        plant = plant_laws(eta.size)
        n = plant.DOF
        att = np.empty(dof6.ATT_SIZE)
        plant.attitude(eta, att)
        out = np.empty(n)
        memo = np.full((1, MEMO_SIZE), np.nan)
        self.evaluate(self.pack(n)[None, :], n, float(t), eta, memo, out)
        if FRAMES[self.frame] == INERTIAL_FRAME:
            inertial_to_body(n, att, out)
        return out


class CableTMS(_Shell):
    """Umbilical-cable force of an ROV with a TMS (paper §4.1, from its ref. [38]; spec §3.1).

    ``f_X``, ``f_Y``, ``f_Z`` are quadratic polynomials of the inertial position (X, Y, Z) (m) with
    coefficients in :data:`CABLE_TERMS` order; ``M_psi = moment_arm (f_X + f_Y + f_Z)``.
    Choice: ``f_X``, ``f_Y`` act in the inertial frame and are rotated into the body frame
    (``frame="inertial"``); ``frame="body"`` applies them unrotated (the alternative reading).
    """

    kind = "cable-tms"
    TAG = CABLE_TAG
    #: The paper's coefficients (§4.1).
    PAPER_FX = (-942.0, -3.0429, 0.0, -28.4706, 0.0, -0.1314, -0.225)
    PAPER_FY = (0.0, 0.0, -8.2134, 0.0, 0.0, 0.0, 0.0)
    PAPER_FZ = (-450.0, 4.7493, 0.0, -33.2529, -0.0684, -0.1125, -0.693)
    PAPER_MOMENT_ARM = 0.1

    def __init__(
        self,
        fx: Sequence[float] = PAPER_FX,
        fy: Sequence[float] = PAPER_FY,
        fz: Sequence[float] = PAPER_FZ,
        moment_arm: float = PAPER_MOMENT_ARM,
        frame: str = "inertial",
    ) -> None:
        self.coefficients = np.array([fx, fy, fz], dtype=float)
        if self.coefficients.shape != (3, len(CABLE_TERMS)):
            raise ValueError(f"each cable force needs {len(CABLE_TERMS)} coefficients")
        self.moment_arm = float(moment_arm)
        self.frame = _frame(frame)

    def pack(self, dof: int) -> np.ndarray:
        return np.concatenate([self.coefficients.ravel(), [self.moment_arm]])

    def evaluate(self, p, n, t, eta, memo, out) -> None:
        cable(p, 0, n, eta, out)


class Sinusoid(_Shell):
    """``amplitude * sin(omega t + phase)`` per axis (paper §4.2 uses 5000 sin(...) N).

    Parameters
    ----------
    amplitude : N or N m per axis, 4 (``[X, Y, Z, N]``) or 6 entries.
    omega : angular frequency, rad/s, same length.
    phase : rad, same length.
    frame : ``"body"`` (default, as the paper) or ``"inertial"``.
    """

    kind = "sinusoid"
    TAG = SINUSOID_TAG

    def __init__(self, amplitude, omega, phase=None, frame: str = "body") -> None:
        self.amplitude = np.asarray(amplitude, dtype=float)
        self.omega = np.asarray(omega, dtype=float)
        self.phase = np.zeros_like(self.amplitude) if phase is None else np.asarray(phase, float)
        if not self.amplitude.shape == self.omega.shape == self.phase.shape:
            raise ValueError("amplitude, omega and phase need the same number of entries")
        self.frame = _frame(frame)

    def pack(self, dof: int) -> np.ndarray:
        parts = [
            _axes(v, dof, n)
            for v, n in (
                (self.amplitude, "amplitude"),
                (self.omega, "omega"),
                (self.phase, "phase"),
            )
        ]
        block = np.zeros(BLOCK_SIZE)
        block[: 3 * dof] = np.concatenate(parts)
        return block

    def evaluate(self, p, n, t, eta, memo, out) -> None:
        sinusoid(p, 0, n, t, memo, out)


class Constant(_Shell):
    """A constant generalized force ``value`` (4 or 6 entries), body frame unless inertial."""

    kind = "constant"
    TAG = CONSTANT_TAG

    def __init__(self, value, frame: str = "body") -> None:
        self.value = np.asarray(value, dtype=float)
        self.frame = _frame(frame)

    def pack(self, dof: int) -> np.ndarray:
        block = np.zeros(BLOCK_SIZE)
        block[:dof] = _axes(self.value, dof, "value")
        return block

    def evaluate(self, p, n, t, eta, memo, out) -> None:
        constant(p, 0, n, out)


class SumOfDisturbances:
    """Several disturbances acting together, summed in order; with none it is identically zero."""

    kind = "sum"

    def __init__(self, parts: Sequence[Disturbance] = ()) -> None:
        self.parts = tuple(parts)

    def __call__(self, t: float, eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
        total = np.zeros(len(eta))
        for part in self.parts:
            total = total + part(t, eta, nu)
        return total
