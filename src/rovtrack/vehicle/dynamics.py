"""The plant's dynamics for Python callers: the laws of :mod:`.dof4` and :mod:`.dof6` on
whole arrays (the engines call the same laws on their packed blocks).

4 DoF (docs/spec.md §2): ``eta = [x, y, z, psi]``, ``nu = [u, v, w, r]``, forces
``[X, Y, Z, N]``. 6 DoF (docs/spec.md §8): ``eta = [x, y, z, phi, theta, psi]``,
``nu = [u, v, w, p, q, r]``, forces ``[X, Y, Z, K, M, N]``. Body frame FRD, SI units.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .._shapes import vector
from ..kinematics import rotation, rotation_inverse
from . import dof4, dof6
from .model import VehicleModel, VehicleModel6

__all__ = [
    "acceleration",
    "coriolis_times_nu",
    "damping_times_nu",
    "kinetic_energy",
    "nonlinear_terms",
    "rotation",
    "rotation_inverse",
    "state_derivative",
]


def _attitude(model, eta) -> np.ndarray:
    att = np.zeros(dof6.ATT_SIZE)
    eta = np.zeros(model.dof) if eta is None else vector(eta, model.dof, "eta")
    model.law.attitude(eta, att)
    return att


def nonlinear_terms(model, nu: np.ndarray, eta: np.ndarray | None = None) -> np.ndarray:
    """``N(nu) = C(nu) nu + D(nu) nu + g`` (for the nominal 4-DoF model: the paper's ``N0``).

    On a 6-DoF model ``g`` depends on the attitude: ``eta`` (default zero roll and pitch).
    """
    nu = vector(nu, model.dof, "nu")
    out = np.empty(model.dof)
    if model.dof == 4:
        dof4.nonlinear_terms(model.pack(), nu, out)
    else:
        dof6.nonlinear_terms(model.pack(), _attitude(model, eta), nu, nu, out)
    return out


def _without(model, **zeros):
    return dataclasses.replace(model, **{k: np.zeros_like(getattr(model, k)) for k in zeros})


def coriolis_times_nu(model, nu: np.ndarray) -> np.ndarray:
    """``C(nu) nu`` alone (4 DoF: Table 1 multiplied out; 6 DoF: ``C_RB + C_A``)."""
    if isinstance(model, VehicleModel6):
        bare = dataclasses.replace(
            _without(model, linear_damping=0, quadratic_damping=0), weight=0.0, buoyancy=0.0
        )
    else:
        bare = _without(model, linear_damping=0, quadratic_damping=0, restoring=0)
    return nonlinear_terms(bare, nu)


def damping_times_nu(model, nu: np.ndarray) -> np.ndarray:
    """``D(nu) nu = -(D_lin + D_quad |nu|) nu``: a dissipative drag (``nu . D nu >= 0``)."""
    if isinstance(model, VehicleModel6):
        bare = dataclasses.replace(
            model,
            rigid_mass=np.zeros((6, 6)),
            added_mass=np.zeros((6, 6)),
            weight=0.0,
            buoyancy=0.0,
        )
    else:
        bare = _without(model, mass=0, restoring=0)
    return nonlinear_terms(bare, nu)


def state_derivative(model, eta, nu, tau) -> tuple[np.ndarray, np.ndarray]:
    """``(eta_dot, nu_dot)`` of the plant under the total generalized force ``tau``."""
    n = model.dof
    eta = vector(eta, n, "eta")
    nu = vector(nu, n, "nu")
    eta_dot, nu_dot = np.empty((1, n)), np.empty((1, n))
    model.law.derivative(
        model.pack(),
        eta,
        nu,
        _attitude(model, eta),
        vector(tau, n, "tau"),
        np.zeros(n),
        np.empty(6),
        eta_dot,
        nu_dot,
        0,
    )
    return eta_dot[0], nu_dot[0]


def acceleration(model, nu: np.ndarray, tau: np.ndarray, eta=None) -> np.ndarray:
    """``nu_dot = M^-1 (tau - N(nu))``; ``tau`` is thrust plus disturbance, body frame."""
    eta = np.zeros(model.dof) if eta is None else eta
    return state_derivative(model, eta, nu, tau)[1]


def kinetic_energy(model: VehicleModel | VehicleModel6, nu: np.ndarray) -> float:
    """``0.5 nu^T M nu`` (J); non-increasing without thrust and disturbance when W = B and
    ``r_g = r_b``."""
    return float(model.law.kinetic_energy(model.pack(), vector(nu, model.dof, "nu")))
