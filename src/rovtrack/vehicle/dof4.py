"""The 4-DoF plant (2) as laws on packed arrays (docs/spec.md §2).

Frames: ``eta = [x, y, z, psi]`` inertial NED (m, rad); ``nu = [u, v, w, r]`` body FRD (m/s,
rad/s); forces body frame (N, N, N, N m).

A 4-DoF model packs into 16 floats (:func:`pack`): ``M`` diagonal, linear damping, quadratic
damping, restoring vector. The same block is the controllers' nominal model ``M0, N0`` and the
model ``tau_L`` is measured against, so :func:`nonlinear_terms` is the paper's ``N`` and ``N0``.
As the simulated plant it carries 4 more floats (:func:`pack_plant`): the added masses
``A = diag(-Xud, -Yvd, -Zwd, -Nrd)``, so that ``M_RB = M - A`` and ``M_A = A`` stay apart for a
current (:func:`relative_terms`, :func:`derivative_in_current`). Both plants' forces end in
one assembly, :func:`damping_and_restoring`.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import law
from .._shapes import Block
from ..kinds import PLANTS
from ..kinematics import yaw_rotate

TAG = PLANTS.tag("dof4")
DOF = 4
#: Where the controlled components (x, y, z, psi; u, v, w, r; X, Y, Z, N) sit in the state.
CONTROLLED = (0, 1, 2, 3)
#: The packed model: diag M, linear damping, quadratic damping, restoring g (4 each).
MODEL = Block("", ("mass", 4), ("linear", 4), ("quadratic", 4), ("restoring", 4))
MASS, LINEAR, QUADRATIC, RESTORING = MODEL.offsets
SIZE = MODEL.size
#: The plant's block adds the added masses (diag M_A, positive).
PLANT = Block("", ("nominal", SIZE), ("added", 4))
NOMINAL, ADDED = PLANT.offsets
PLANT_SIZE = PLANT.size
#: ``attitude`` scratch: cos psi, sin psi.
ATTITUDE = Block("ATT_", ("c", 1), ("s", 1))
ATT_C, ATT_S = ATTITUDE.offsets


def pack(model) -> np.ndarray:
    """A :class:`~rovtrack.vehicle.model.VehicleModel` as its 16-float block."""
    return MODEL.pack(
        mass=model.mass,
        linear=model.linear_damping,
        quadratic=model.quadratic_damping,
        restoring=model.restoring,
    )


def pack_plant(model) -> np.ndarray:
    """The simulated plant's 20-float block: :func:`pack` then the added masses (zeros when
    the model has none)."""
    added = model.added_mass if model.added_mass is not None else np.zeros(4)
    return PLANT.pack(nominal=pack(model), added=added)


@law(inline="ir")
def damping_and_restoring(p, nu_r, out):
    """``out += D(nu_r) nu_r + g``: ``out[i] = (out[i] - (D_lin + D_quad |nu_r|) nu_r) + g``.

    ``out`` holds the Coriolis forces; the one assembly of both plants' forces.
    """
    for i in range(4):
        x = nu_r[i]
        out[i] = (out[i] + -(p[LINEAR + i] + p[QUADRATIC + i] * abs(x)) * x) + p[RESTORING + i]


@law(inline="llvm")
def nonlinear_terms(p, nu, out):
    """``N(nu) = C(nu) nu + D(nu) nu + g`` into ``out`` (docs/spec.md §2; Table 1).

    ``C(nu) nu = [-m22 v r, m11 u r, 0, (m22 - m11) u v]``,
    ``D(nu) nu = -(D_lin + D_quad |nu|) nu``, ``g`` the restoring block. This is
    :func:`relative_terms` in still water (``nu_r = nu``: ``C_RB(nu) nu + C_A(nu) nu = C(nu) nu``
    with ``M = M_RB + M_A``), written with ``M`` whole: fewer operations, and the paper's
    nominal ``N0`` needs no added masses.
    """
    m11 = p[MASS]
    m22 = p[MASS + 1]
    u, v, r = nu[0], nu[1], nu[3]
    out[0] = -m22 * v * r
    out[1] = m11 * u * r
    out[2] = 0.0
    out[3] = (m22 - m11) * u * v
    damping_and_restoring(p, nu, out)


@law(inline="llvm")
def relative_terms(p, nu, nu_r, out):
    """``C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g`` into ``out`` (Fossen 2021 §10.3).

    ``nu`` over ground, ``nu_r = nu - nu_c`` relative to the water (body frame, m/s, rad/s);
    ``M_RB = diag(m, m, m, Iz)`` (``M - A``) and ``M_A = A`` (the plant block's ``ADDED``):
    ``C_RB(nu) nu = [-m v r, m u r, 0, 0]``,
    ``C_A(nu_r) nu_r = [-A22 v_r r, A11 u_r r, 0, (A22 - A11) u_r v_r]`` (``r_r = r``: the
    current is irrotational). Equal to :func:`nonlinear_terms` when ``nu_r = nu``.
    """
    a11, a22 = p[ADDED], p[ADDED + 1]
    rb11, rb22 = p[MASS] - a11, p[MASS + 1] - a22
    u, v, r = nu[0], nu[1], nu[3]
    ur, vr = nu_r[0], nu_r[1]
    out[0] = -rb22 * v * r - a22 * vr * r
    out[1] = rb11 * u * r + a11 * ur * r
    out[2] = 0.0
    out[3] = (a22 - a11) * ur * vr
    damping_and_restoring(p, nu_r, out)


@law(inline="ir")
def attitude(eta, att):
    """The trigonometry of ``J(psi)`` at this pose, shared by a stage's laws: cos, sin psi."""
    att[ATT_C] = math.cos(eta[3])
    att[ATT_S] = math.sin(eta[3])


@law(inline="ir")
def pose_rate(att, nu, eta_dot, s):
    """``eta_dot = J(psi) nu`` into row ``s`` of ``eta_dot`` (``att``: cos, sin psi)."""
    eta_dot[s, 0], eta_dot[s, 1] = yaw_rotate(att[ATT_C], att[ATT_S], nu[0], nu[1])
    eta_dot[s, 2] = nu[2]
    eta_dot[s, 3] = nu[3]


@law(inline="ir")
def derivative(p, eta, nu, att, thrust, tau_d, scratch, eta_dot, nu_dot, s):
    """(2): ``eta_dot = J(psi) nu``, ``nu_dot = M^-1 (tau_T + tau_d - N(nu))``.

    ``att`` from :func:`attitude` at ``eta``; ``scratch`` holds at least 4 floats. The
    derivatives go into row ``s`` of ``eta_dot`` and ``nu_dot`` (the RK4 stage's slopes).
    """
    pose_rate(att, nu, eta_dot, s)
    nonlinear_terms(p, nu, scratch)
    for i in range(4):
        nu_dot[s, i] = ((thrust[i] + tau_d[i]) - scratch[i]) / p[MASS + i]


@law(inline="llvm")
def derivative_in_current(
    p, eta, nu, nu_c, nu_c_dot, att, thrust, tau_d, scratch, eta_dot, nu_dot, s
):
    """(2) in a current (Fossen 2021 §10.3), ``nu_r = nu - nu_c``:

    ``M nu_dot = tau_T + tau_d - C_RB(nu) nu - C_A(nu_r) nu_r - D(nu_r) nu_r - g + M_A nu_c_dot``
    (:func:`relative_terms`); ``eta_dot = J(psi) nu`` (``nu`` is over ground). ``nu_c``,
    ``nu_c_dot`` from :func:`rovtrack.ocean.currents.body_current`; ``scratch`` holds at least
    8 floats (the second half keeps ``nu_r``).
    """
    pose_rate(att, nu, eta_dot, s)
    for i in range(4):
        scratch[4 + i] = nu[i] - nu_c[i]
    relative_terms(p, nu, scratch[4:8], scratch)
    for i in range(4):
        force = (thrust[i] + tau_d[i]) - scratch[i] + p[ADDED + i] * nu_c_dot[i]
        nu_dot[s, i] = force / p[MASS + i]


@law(inline="ir")
def kinetic_energy(p, nu):
    """``0.5 nu^T M nu`` (J)."""
    e = 0.0
    for i in range(4):
        e += p[MASS + i] * nu[i] * nu[i]
    return 0.5 * e
