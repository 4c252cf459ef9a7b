"""The 6-DoF plant of docs/spec.md §8 as laws on packed arrays (Fossen 2021, ch. 3-4, 6).

``M nu_dot + C_RB(nu) nu + C_A(nu) nu + D(nu) nu + g(eta) = tau_T + tau_d``,
``eta_dot = J(eta) nu`` with ``J = diag(R_zyx, T_zyx)``.

Frames: ``eta = [x, y, z, phi, theta, psi]`` inertial NED (m, rad; ZYX Euler angles);
``nu = [u, v, w, p, q, r]`` body FRD about the origin CO (m/s, rad/s); generalized forces
``[X, Y, Z, K, M, N]`` body frame (N, N m).

Packed model (:func:`pack`, 128 floats): ``M_RB``, ``M_A`` and ``M^-1`` row-major (36 each),
linear and quadratic damping derivatives (6 each, negative), ``W``, ``B`` (N), ``r_g``, ``r_b``
(m). ``C_RB`` and ``C_A`` are kept apart (each from its own mass matrix) so that a current
enters ``C_A`` and ``D`` through the relative velocity (:func:`nonlinear_terms`, the one
assembly of the forces in still water and in a current).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import law
from .._shapes import Block
from ..kinds import PLANTS
from ..kinematics import euler_rates, rotate, rotation_zyx

TAG = PLANTS.tag("dof6")
DOF = 6
#: Where the controlled components (x, y, z, psi; u, v, w, r; X, Y, Z, N) sit in the state.
CONTROLLED = (0, 1, 2, 5)
#: The packed model: M_RB, M_A, M^-1 row-major, the damping derivatives, W, B, r_g, r_b.
MODEL = Block(
    "",
    ("m_rb", 36),
    ("m_a", 36),
    ("m_inv", 36),
    ("linear", DOF),
    ("quadratic", DOF),
    ("weight", 1),
    ("buoyancy", 1),
    ("r_g", 3),
    ("r_b", 3),
)
M_RB, M_A, M_INV, LINEAR, QUADRATIC, WEIGHT, BUOYANCY, R_G, R_B = MODEL.offsets
SIZE = MODEL.size
#: ``attitude`` scratch: R_zyx row-major (9), cos phi, sin phi, cos theta, sin theta.
ATTITUDE = Block("ATT_", ("r", 9), ("cphi", 1), ("sphi", 1), ("ctheta", 1), ("stheta", 1))
ATT_R, ATT_CPHI, ATT_SPHI, ATT_CTHETA, ATT_STHETA = ATTITUDE.offsets
ATT_SIZE = ATTITUDE.size


def pack(model) -> np.ndarray:
    """A :class:`~rovtrack.vehicle.model.VehicleModel6` as its 128-float block."""
    return MODEL.pack(
        m_rb=model.rigid_mass,
        m_a=model.added_mass,
        m_inv=model.inverse_mass,
        linear=model.linear_damping,
        quadratic=model.quadratic_damping,
        weight=model.weight,
        buoyancy=model.buoyancy,
        r_g=model.r_g,
        r_b=model.r_b,
    )


@law(inline="llvm")
def coriolis_times_nu(p, o, nu, out):
    """``out += C(nu) nu`` for the 6x6 mass matrix at ``p[o:o+36]`` (Fossen 2021 (3.46)).

    ``C = [[0, -S(a)], [-S(a), -S(b)]]`` with ``a = M11 nu1 + M12 nu2``,
    ``b = M21 nu1 + M22 nu2``, so ``C nu = [nu2 x a; nu1 x a + nu2 x b]``: skew-symmetric,
    ``nu . C(nu) nu = 0``.
    """
    a0 = 0.0
    a1 = 0.0
    a2 = 0.0
    b0 = 0.0
    b1 = 0.0
    b2 = 0.0
    for j in range(6):
        a0 += p[o + j] * nu[j]
        a1 += p[o + 6 + j] * nu[j]
        a2 += p[o + 12 + j] * nu[j]
        b0 += p[o + 18 + j] * nu[j]
        b1 += p[o + 24 + j] * nu[j]
        b2 += p[o + 30 + j] * nu[j]
    u, v, w, pr, q, r = nu[0], nu[1], nu[2], nu[3], nu[4], nu[5]
    out[0] += q * a2 - r * a1
    out[1] += r * a0 - pr * a2
    out[2] += pr * a1 - q * a0
    out[3] += (v * a2 - w * a1) + (q * b2 - r * b1)
    out[4] += (w * a0 - u * a2) + (r * b0 - pr * b2)
    out[5] += (u * a1 - v * a0) + (pr * b1 - q * b0)


@law(inline="llvm")
def restoring(p, att, out):
    """``out += g(eta)``, the restoring forces of a submerged body (Fossen 2021 (4.6))."""
    W, B = p[WEIGHT], p[BUOYANCY]
    xg, yg, zg = p[R_G], p[R_G + 1], p[R_G + 2]
    xb, yb, zb = p[R_B], p[R_B + 1], p[R_B + 2]
    cf, sf = att[ATT_CPHI], att[ATT_SPHI]
    ct, st = att[ATT_CTHETA], att[ATT_STHETA]
    net = W - B
    out[0] += net * st
    out[1] += -net * ct * sf
    out[2] += -net * ct * cf
    out[3] += -(yg * W - yb * B) * ct * cf + (zg * W - zb * B) * ct * sf
    out[4] += (zg * W - zb * B) * st + (xg * W - xb * B) * ct * cf
    out[5] += -(xg * W - xb * B) * ct * sf - (yg * W - yb * B) * st


@law(inline="ir")
def nonlinear_terms(p, att, nu, nu_r, out):
    """``C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta)`` into ``out`` (6,).

    ``nu`` over ground, ``nu_r = nu - nu_c`` relative to the water (Fossen 2021 §10.3); in
    still water both are ``nu``. The one assembly of the plant's forces.
    """
    for i in range(6):
        x = nu_r[i]
        out[i] = -(p[LINEAR + i] + p[QUADRATIC + i] * abs(x)) * x
    coriolis_times_nu(p, M_RB, nu, out)
    coriolis_times_nu(p, M_A, nu_r, out)
    restoring(p, att, out)


@law(inline="llvm")
def attitude(eta, att):
    """``R_zyx`` and the roll/pitch trigonometry at this pose, shared by a stage's laws."""
    cf, sf = math.cos(eta[3]), math.sin(eta[3])
    ct, st = math.cos(eta[4]), math.sin(eta[4])
    rotation_zyx(cf, sf, ct, st, math.cos(eta[5]), math.sin(eta[5]), att, ATT_R)
    att[ATT_CPHI] = cf
    att[ATT_SPHI] = sf
    att[ATT_CTHETA] = ct
    att[ATT_STHETA] = st


@law(inline="ir")
def pose_rate(att, nu, eta_dot, s):
    """``eta_dot = J(eta) nu = [R_zyx v; T_zyx omega]`` into row ``s`` of ``eta_dot``."""
    eta_dot[s, 0], eta_dot[s, 1], eta_dot[s, 2] = rotate(att, ATT_R, nu[0], nu[1], nu[2])
    euler_rates(att[ATT_CPHI], att[ATT_SPHI], att[ATT_CTHETA], att[ATT_STHETA], nu, eta_dot, s)


@law(inline="ir")
def accelerate(p, force, nu_dot, s):
    """``nu_dot[s] = M^-1 force`` (``M^-1`` row-major in the block)."""
    for i in range(6):
        a = 0.0
        for j in range(6):
            a += p[M_INV + 6 * i + j] * force[j]
        nu_dot[s, i] = a


@law(inline="llvm")
def derivative(p, eta, nu, att, thrust, tau_d, scratch, eta_dot, nu_dot, s):
    """``eta_dot = J(eta) nu``, ``nu_dot = M^-1 (tau_T + tau_d - C nu - D nu - g)``.

    ``att`` from :func:`attitude` at ``eta``; ``scratch`` holds at least 6 floats. The
    derivatives go into row ``s`` of ``eta_dot`` and ``nu_dot`` (the RK4 stage's slopes).
    """
    pose_rate(att, nu, eta_dot, s)
    nonlinear_terms(p, att, nu, nu, scratch)
    for i in range(6):
        scratch[i] = (thrust[i] + tau_d[i]) - scratch[i]
    accelerate(p, scratch, nu_dot, s)


@law(inline="llvm")
def derivative_in_current(
    p, eta, nu, nu_c, nu_c_dot, att, thrust, tau_d, scratch, eta_dot, nu_dot, s
):
    """:func:`derivative` in a current (Fossen 2021 §10.3), ``nu_r = nu - nu_c``:

    ``M nu_dot = tau_T + tau_d - C_RB(nu) nu - C_A(nu_r) nu_r - D(nu_r) nu_r - g(eta)
    + M_A nu_c_dot``; ``eta_dot = J(eta) nu`` (``nu`` is over ground). ``scratch`` holds at
    least 12 floats (the second half keeps ``nu_r``, then the force).
    """
    pose_rate(att, nu, eta_dot, s)
    for i in range(6):
        scratch[6 + i] = nu[i] - nu_c[i]
    nonlinear_terms(p, att, nu, scratch[6:12], scratch)
    for i in range(6):
        a = 0.0
        for j in range(6):
            a += p[M_A + 6 * i + j] * nu_c_dot[j]
        scratch[6 + i] = (thrust[i] + tau_d[i]) - scratch[i] + a
    accelerate(p, scratch[6:12], nu_dot, s)


@law(inline="ir")
def kinetic_energy(p, nu):
    """``0.5 nu^T (M_RB + M_A) nu`` (J)."""
    e = 0.0
    for i in range(6):
        for j in range(6):
            e += nu[i] * (p[M_RB + 6 * i + j] + p[M_A + 6 * i + j]) * nu[j]
    return 0.5 * e
