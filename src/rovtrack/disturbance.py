"""External disturbances ``tau_d(t, eta, nu)``: body-frame force/moment (N, N, N, N m).

Disturbances are evaluated inside every RK4 stage (SPEC §5, step 6), because the cable force of
scenario A depends on the vehicle's position.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from .vehicle.dynamics import cos_sin

#: Order of the 7 polynomial coefficients of one cable force component:
#: ``f = c0 + cX X + cY Y + cZ Z + cXX X^2 + cYY Y^2 + cZZ Z^2``.
CABLE_TERMS: tuple[str, ...] = ("1", "X", "Y", "Z", "X^2", "Y^2", "Z^2")


@runtime_checkable
class Disturbance(Protocol):
    """A body-frame force/moment at time ``t`` (s) and state ``eta``, ``nu``."""

    def __call__(self, t: float, eta: np.ndarray, nu: np.ndarray) -> np.ndarray: ...


def inertial_to_body(psi: float, f: np.ndarray) -> np.ndarray:
    """Rotate the x-y components of an inertial force into the body frame: ``J(psi)^T f``.

    ``psi`` is the yaw (rad); ``f`` is ``[f_X, f_Y, f_Z, M_psi]`` (N, N, N, N m). The C library's
    cosine and sine are used (:func:`~rovtrack.vehicle.dynamics.cos_sin`), as in the compiled
    engine.
    """
    c, s = cos_sin(psi)
    return np.array([c * f[0] + s * f[1], -s * f[0] + c * f[1], f[2], f[3]])


class CableTMS:
    """Umbilical-cable force of an ROV with a TMS (paper §4.1, from its ref. [38]; SPEC §3.1).

    ``f_X``, ``f_Y``, ``f_Z`` are quadratic polynomials of the inertial position (X, Y, Z) (m) with
    coefficients in :data:`CABLE_TERMS` order; ``M_psi = moment_arm (f_X + f_Y + f_Z)``.
    SPEC choice: ``f_X``, ``f_Y`` act in the inertial frame and are rotated into the body frame
    (``frame="inertial"``); ``frame="body"`` applies them unrotated (the alternative reading).
    """

    kind = "cable-tms"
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
        if frame not in ("inertial", "body"):
            raise ValueError("frame must be 'inertial' or 'body'")
        self.moment_arm = float(moment_arm)
        self.frame = frame

    def force_inertial(self, eta: np.ndarray) -> np.ndarray:
        """``[f_X, f_Y, f_Z, M_psi]`` before any rotation (N, N, N, N m)."""
        X, Y, Z = eta[0], eta[1], eta[2]
        basis = np.array([1.0, X, Y, Z, X * X, Y * Y, Z * Z])
        # coefficients @ basis, summed term by term in CABLE_TERMS order (a fixed order that
        # the compiled engine repeats; a BLAS product may round differently).
        f = self.coefficients[:, 0] * basis[0]
        for j in range(1, len(CABLE_TERMS)):
            f = f + self.coefficients[:, j] * basis[j]
        return np.array([f[0], f[1], f[2], self.moment_arm * (f[0] + f[1] + f[2])])

    def __call__(self, t: float, eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
        f = self.force_inertial(eta)
        return inertial_to_body(eta[3], f) if self.frame == "inertial" else f


class Sinusoid:
    """``amplitude * sin(omega t + phase)`` per axis (paper §4.2 uses 5000 sin(...) N).

    Parameters
    ----------
    amplitude : N, N, N, N m, shape (4,).
    omega : angular frequency, rad/s, shape (4,).
    phase : rad, shape (4,).
    frame : ``"body"`` (default, as the paper) or ``"inertial"`` (x-y rotated into the body).
    """

    kind = "sinusoid"

    def __init__(self, amplitude, omega, phase=(0.0, 0.0, 0.0, 0.0), frame: str = "body") -> None:
        self.amplitude = np.asarray(amplitude, dtype=float)
        self.omega = np.asarray(omega, dtype=float)
        self.phase = np.asarray(phase, dtype=float)
        self.frame = frame

    def __call__(self, t: float, eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
        arg = self.omega * t + self.phase
        # the C library's sine per axis (as the compiled engine); numpy's vectorized sine may
        # differ in the last bit on some CPUs.
        f = self.amplitude * np.array([cos_sin(a)[1] for a in arg])
        return inertial_to_body(eta[3], f) if self.frame == "inertial" else f


class Constant:
    """A constant force/moment ``value`` (N, N, N, N m), body frame unless ``frame="inertial"``."""

    kind = "constant"

    def __init__(self, value, frame: str = "body") -> None:
        self.value = np.asarray(value, dtype=float)
        self.frame = frame

    def __call__(self, t: float, eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
        if self.frame == "inertial":
            return inertial_to_body(eta[3], self.value)
        return self.value.copy()


class SumOfDisturbances:
    """Several disturbances acting together; with none it is identically zero."""

    kind = "sum"

    def __init__(self, parts: Sequence[Disturbance] = ()) -> None:
        self.parts = tuple(parts)

    def __call__(self, t: float, eta: np.ndarray, nu: np.ndarray) -> np.ndarray:
        total = np.zeros(4)
        for part in self.parts:
            total = total + part(t, eta, nu)
        return total
