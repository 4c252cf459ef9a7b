"""The 4-DoF ROV model (2) as pure functions, and the RK4 integrator.

Frames (SPEC §1): ``eta = [x, y, z, psi]`` in the inertial NED frame (m, m, m, rad);
``nu = [u, v, w, r]`` in the body FRD frame (m/s, m/s, m/s, rad/s); forces ``tau`` in the body
frame (N, N, N, N m).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .model import VehicleModel


def rotation(psi: float) -> np.ndarray:
    """``J(psi)`` of (1): body velocities to inertial rates; planar rotation in x-y."""
    c, s = np.cos(psi), np.sin(psi)
    return np.array(
        [[c, -s, 0.0, 0.0], [s, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
    )


def rotation_inverse(psi: float) -> np.ndarray:
    """``J(psi)^-1 = J(psi)^T`` (J is orthonormal): inertial rates to body velocities."""
    return rotation(psi).T


def cos_sin(angle: float) -> tuple[float, float]:
    """``(cos angle, sin angle)`` by the C library, as the compiled engine computes them.

    A non-finite angle gives NaNs (as numpy would) rather than :mod:`math`'s ``ValueError``, so
    a run whose state blows up still ends in :class:`~rovtrack.errors.SimulationDiverged`.
    """
    if not math.isfinite(angle):
        return math.nan, math.nan
    return math.cos(angle), math.sin(angle)


def body_to_inertial(psi: float, nu: np.ndarray) -> np.ndarray:
    """``J(psi) nu`` of (1), written out in a fixed operation order.

    Equal to ``rotation(psi) @ nu`` up to rounding; the explicit form is what the compiled
    engine repeats operation by operation (a BLAS product may sum in another order or use FMA).

    Parameters
    ----------
    psi : yaw, rad.
    nu : body velocity ``[u, v, w, r]`` (m/s, rad/s), body frame.

    Returns
    -------
    ``[x_dot, y_dot, z_dot, psi_dot]`` (m/s, rad/s), inertial frame.
    """
    c, s = cos_sin(psi)
    return np.array([c * nu[0] - s * nu[1], s * nu[0] + c * nu[1], nu[2], nu[3]])


def inertial_to_body(psi: float, v: np.ndarray) -> np.ndarray:
    """``J(psi)^-1 v = J(psi)^T v``, written out in a fixed operation order.

    Equal to ``rotation_inverse(psi) @ v`` up to rounding (see :func:`body_to_inertial`).

    Parameters
    ----------
    psi : yaw, rad.
    v : an inertial-frame 4-vector (rates m/s, rad/s, or forces N, N m).

    Returns
    -------
    The same vector in the body frame (x-y block rotated, z and psi unchanged).
    """
    c, s = cos_sin(psi)
    return np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2], v[3]])


def coriolis_times_nu(model: VehicleModel, nu: np.ndarray) -> np.ndarray:
    """``C(nu) nu`` of Table 1, multiplied out (SPEC §2).

    ``[-m22 v r, m11 u r, 0, (m22 - m11) u v]``.
    """
    m11, m22 = model.mass[0], model.mass[1]
    u, v, _, r = nu
    return np.array([-m22 * v * r, m11 * u * r, 0.0, (m22 - m11) * u * v])


def damping_times_nu(model: VehicleModel, nu: np.ndarray) -> np.ndarray:
    """``D(nu) nu = -(D_lin + D_quad |nu|) nu`` (Table 1); a positive-definite drag force."""
    return -(model.linear_damping + model.quadratic_damping * np.abs(nu)) * nu


def nonlinear_terms(model: VehicleModel, nu: np.ndarray) -> np.ndarray:
    """``N(nu) = C(nu) nu + D(nu) nu + g`` (SPEC §2).

    For the nominal model this is the paper's ``N0`` of (10).
    """
    return coriolis_times_nu(model, nu) + damping_times_nu(model, nu) + model.restoring


def acceleration(model: VehicleModel, nu: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """``nu_dot = M^-1 (tau - N(nu))`` from (2); ``tau`` is thrust plus disturbance, body frame."""
    return (tau - nonlinear_terms(model, nu)) / model.mass


def kinetic_energy(model: VehicleModel, nu: np.ndarray) -> float:
    """``0.5 nu^T M nu`` (J); non-increasing without thrust and disturbance when W = B."""
    return 0.5 * float(np.dot(nu, model.mass * nu))


#: External body-frame force/moment as a function of (t, eta, nu) -> (4,).
ForceField = Callable[[float, np.ndarray, np.ndarray], np.ndarray]


def state_derivative(
    model: VehicleModel,
    t: float,
    eta: np.ndarray,
    nu: np.ndarray,
    thrust: np.ndarray,
    disturbance: ForceField,
) -> tuple[np.ndarray, np.ndarray]:
    """Right-hand side of (2): ``(eta_dot, nu_dot)`` with ``tau_d`` evaluated at (t, eta, nu)."""
    eta_dot = body_to_inertial(eta[3], nu)
    nu_dot = acceleration(model, nu, thrust + disturbance(t, eta, nu))
    return eta_dot, nu_dot


def rk4_step(
    model: VehicleModel,
    t: float,
    eta: np.ndarray,
    nu: np.ndarray,
    thrust: np.ndarray,
    disturbance: ForceField,
    dt: float,
) -> tuple[np.ndarray, np.ndarray]:
    """One classic RK4 step of (2) over ``[t, t + dt]`` (SPEC §5, step 6).

    ``thrust`` is held constant over the step; the disturbance is evaluated at every stage's
    time and state.
    """
    k1e, k1n = state_derivative(model, t, eta, nu, thrust, disturbance)
    h = 0.5 * dt
    k2e, k2n = state_derivative(model, t + h, eta + h * k1e, nu + h * k1n, thrust, disturbance)
    k3e, k3n = state_derivative(model, t + h, eta + h * k2e, nu + h * k2n, thrust, disturbance)
    k4e, k4n = state_derivative(model, t + dt, eta + dt * k3e, nu + dt * k3n, thrust, disturbance)
    eta_next = eta + (dt / 6.0) * (k1e + 2.0 * k2e + 2.0 * k3e + k4e)
    nu_next = nu + (dt / 6.0) * (k1n + 2.0 * k2n + 2.0 * k3n + k4n)
    return eta_next, nu_next
