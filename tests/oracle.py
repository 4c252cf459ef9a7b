"""Independent numerical models for the tests (written here, sharing no code with rovtrack).

Everything is plain numpy matrices from the textbook formulas, not the packed laws:

- :func:`rk4_step`, the classic RK4.
- :func:`yaw_matrix`: ``J(psi)`` of the paper's (1).
- :class:`Plant4`: the 4-DoF model (2) of docs/spec.md §2, still water or in a current with
  Fossen's relative-velocity equations (Fossen 2021, §10.3).
- :class:`Plant6`: Fossen's 6-DoF model (docs/spec.md §8), still water or in a current, and
  :func:`run6`, its RK4 run with a current that is linear in time within each step.

Frames: ``eta`` inertial NED, ``nu`` body FRD; forces body frame; SI units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def rk4_step(f, t, eta, nu, dt):
    """One classic RK4 step of ``(eta_dot, nu_dot) = f(t, eta, nu)`` over ``[t, t + dt]``."""
    k1e, k1n = f(t, eta, nu)
    k2e, k2n = f(t + dt / 2, eta + dt / 2 * k1e, nu + dt / 2 * k1n)
    k3e, k3n = f(t + dt / 2, eta + dt / 2 * k2e, nu + dt / 2 * k2n)
    k4e, k4n = f(t + dt, eta + dt * k3e, nu + dt * k3n)
    return (
        eta + dt / 6 * (k1e + 2 * k2e + 2 * k3e + k4e),
        nu + dt / 6 * (k1n + 2 * k2n + 2 * k3n + k4n),
    )


def S(a):
    """The skew matrix, ``S(a) b = a x b``."""
    return np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


def wrapped(a):
    """An angle (rad) in ``[-pi, pi)``."""
    return (a + math.pi) % (2 * math.pi) - math.pi


# -- 4 DoF --------------------------------------------------------------------------------------
def yaw_matrix(psi):
    """(1): ``J(psi)``, body velocities ``[u, v, w, r]`` to inertial rates (4x4)."""
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def coriolis4(m, nu):
    """``C(nu)`` (4x4) of a diagonal mass ``m = [m11, m22, m33, m66]`` on ``[u, v, w, r]``:
    the surge-sway-yaw block of Fossen's skew form (the paper's Table 1 for ``M``)."""
    u, v = nu[0], nu[1]
    return np.array(
        [
            [0, 0, 0, -m[1] * v],
            [0, 0, 0, m[0] * u],
            [0, 0, 0, 0],
            [m[1] * v, -m[0] * u, 0, 0],
        ]
    )


@dataclass
class Plant4:
    """(2) with ``M = M_RB + M_A`` diagonal: ``M nu_dot + C_RB(nu) nu + C_A(nu_r) nu_r +
    D(nu_r) nu_r + g = tau + M_A nu_c_dot``, ``nu_r = nu - nu_c`` (still water: ``nu_c = 0``).

    ``mass`` diag M, ``added`` diag M_A (zeros: all of M is rigid), ``drag``/``drag2`` the
    positive linear and quadratic drag coefficients, ``g`` the restoring vector.
    """

    mass: np.ndarray
    added: np.ndarray
    drag: np.ndarray
    drag2: np.ndarray
    g: np.ndarray

    @classmethod
    def from_params(cls, p, heave_sign=1.0):
        """From the hydrodynamic derivatives of a VehicleParams (Table 1); paper-mode
        restoring ``[0, 0, W - B, 0]`` (``heave_sign=-1``: Fossen's sign)."""
        A = np.array([-p.Xud, -p.Yvd, -p.Zwd, -p.Nrd])
        return cls(
            mass=np.array([p.m, p.m, p.m, p.Iz]) + A,
            added=A,
            drag=-np.array([p.Xu, p.Yv, p.Zw, p.Nr]),
            drag2=-np.array([p.Xuu, p.Yvv, p.Zww, p.Nrr]),
            g=np.array([0.0, 0.0, heave_sign * p.W_minus_B, 0.0]),
        )

    @classmethod
    def from_model(cls, model):
        """From a VehicleModel's vectors (no added masses known: all of ``M`` is rigid)."""
        added = model.added_mass if model.added_mass is not None else np.zeros(4)
        return cls(
            mass=np.array(model.mass, float),
            added=np.array(added, float),
            drag=-np.array(model.linear_damping, float),
            drag2=-np.array(model.quadratic_damping, float),
            g=np.array(model.restoring, float),
        )

    def forces(self, nu, nu_c=None):
        """``C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g`` (still water: the paper's N)."""
        nu_r = nu if nu_c is None else nu - nu_c
        rigid = self.mass - self.added
        return (
            coriolis4(rigid, nu) @ nu
            + coriolis4(self.added, nu_r) @ nu_r
            + (self.drag + self.drag2 * np.abs(nu_r)) * nu_r
            + self.g
        )

    def derivative(self, eta, nu, tau, current=None, current_rate=None):
        """``(eta_dot, nu_dot)`` under the body force ``tau``; ``current``, ``current_rate``:
        the NED water velocity and its rate (3 each; None: still water)."""
        J = yaw_matrix(eta[3])
        if current is None:
            return J @ nu, (tau - self.forces(nu)) / self.mass
        Jt = J.T
        nu_c = np.r_[Jt[:2, :2] @ current[:2], current[2], 0.0]
        # d/dt (R^T v_c) = R^T v_c_dot - S(omega) R^T v_c, omega = [0, 0, r]
        rate = np.zeros(3) if current_rate is None else current_rate
        turn = -S([0.0, 0.0, nu[3]]) @ nu_c[:3]
        nu_c_dot = np.r_[Jt[:2, :2] @ rate[:2] + turn[:2], rate[2], 0.0]
        force = tau - self.forces(nu, nu_c) + self.added * nu_c_dot
        return J @ nu, force / self.mass

    def rk4(self, t, eta, nu, thrust, disturbance, dt):
        """Classic RK4 over [t, t + dt] in still water, ``thrust`` held, the disturbance
        ``disturbance(t, eta, nu)`` evaluated at every stage."""

        def f(time, e, n):
            return self.derivative(e, n, thrust + disturbance(time, e, n))

        return rk4_step(f, t, eta, nu, dt)


# -- 6 DoF --------------------------------------------------------------------------------------
def R_zyx(phi, theta, psi):
    """Body to NED (Fossen 2021 (2.18))."""
    cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array(
        [
            [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
            [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
            [-st, ct * sf, ct * cf],
        ]
    )


def J6(eta):
    """``J(eta) = diag(R_zyx, T_zyx)`` (Fossen 2021 (2.40), (2.41))."""
    phi, th = eta[3], eta[4]
    cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(th), math.sin(th)
    T = np.array([[1, sf * st / ct, cf * st / ct], [0, cf, -sf], [0, sf / ct, cf / ct]])
    return np.block([[R_zyx(*eta[3:]), np.zeros((3, 3))], [np.zeros((3, 3)), T]])


def coriolis6(M, nu):
    """Fossen's skew-symmetric parametrization of ``C(nu)`` from a 6x6 mass matrix (3.46)."""
    M = 0.5 * (M + M.T)
    a = M[:3, :3] @ nu[:3] + M[:3, 3:] @ nu[3:]
    b = M[3:, :3] @ nu[:3] + M[3:, 3:] @ nu[3:]
    return np.block([[np.zeros((3, 3)), -S(a)], [-S(a), -S(b)]])


@dataclass
class Plant6:
    """Fossen's 6-DoF model: ``M_RB nu_dot + C_RB(nu) nu + M_A nu_r_dot + C_A(nu_r) nu_r +
    D(nu_r) nu_r + g(eta) = tau``, ``nu_r = nu - nu_c`` (Fossen 2021 (10.xx), an irrotational
    current: ``nu_c = [R^T v_c; 0]``); still water: ``nu_c = 0``.

    ``M_RB``, ``M_A`` (6x6), ``Dl``, ``Dq`` positive drag coefficients (6,), ``W``, ``B`` (N),
    ``r_g``, ``r_b`` (m, from CO).
    """

    M_RB: np.ndarray
    M_A: np.ndarray
    Dl: np.ndarray
    Dq: np.ndarray
    W: float
    B: float
    r_g: np.ndarray
    r_b: np.ndarray

    def restoring(self, eta):
        """``g(eta)`` of a submerged body (4.6)."""
        phi, th = eta[3], eta[4]
        W, B, (xg, yg, zg), (xb, yb, zb) = self.W, self.B, self.r_g, self.r_b
        cth, sth, cphi, sphi = math.cos(th), math.sin(th), math.cos(phi), math.sin(phi)
        return np.array(
            [
                (W - B) * sth,
                -(W - B) * cth * sphi,
                -(W - B) * cth * cphi,
                -(yg * W - yb * B) * cth * cphi + (zg * W - zb * B) * cth * sphi,
                (zg * W - zb * B) * sth + (xg * W - xb * B) * cth * cphi,
                -(xg * W - xb * B) * cth * sphi - (yg * W - yb * B) * sth,
            ]
        )

    def derivative(self, eta, nu, tau, current=None, current_rate=None):
        """``(eta_dot, nu_dot)``; ``current``, ``current_rate``: NED water velocity and its
        rate (3 each; None: still water)."""
        nu_c, nu_c_dot = np.zeros(6), np.zeros(6)
        if current is not None:
            Rt = R_zyx(*eta[3:]).T
            nu_c[:3] = Rt @ current
            # d/dt (R^T v_c) = R^T v_c_dot - S(omega) R^T v_c
            nu_c_dot[:3] = Rt @ current_rate - S(nu[3:]) @ nu_c[:3]
        nu_r = nu - nu_c
        D = np.diag(self.Dl + self.Dq * np.abs(nu_r))
        rhs = (
            tau
            - coriolis6(self.M_RB, nu) @ nu
            - coriolis6(self.M_A, nu_r) @ nu_r
            - D @ nu_r
            - self.restoring(eta)
            + self.M_A @ nu_c_dot
        )
        # M_RB nu_dot + M_A (nu_dot - nu_c_dot) = ...: the M_A nu_c_dot moved to the right
        return J6(eta) @ nu, np.linalg.solve(self.M_RB + self.M_A, rhs)


def run6(plant, eta0, nu0, tau, dt, steps, current=None):
    """RK4 runs of :class:`Plant6`: ``eta``, ``nu`` at the start of each of ``steps`` steps.

    ``current``: None (still water) or the NED water velocity ``v_k`` at each step (at least
    ``steps`` rows; the value after the last is taken as the last); within step ``k`` the
    water moves linearly from ``v_k`` to ``v_{k+1}``.
    """
    eta, nu = np.array(eta0, float), np.array(nu0, float)
    out_eta, out_nu = [], []
    for k in range(steps):
        out_eta.append(eta.copy())
        out_nu.append(nu.copy())
        if current is None:

            def f(t, e, n):
                return plant.derivative(e, n, tau)

        else:
            now, following = current[k], current[min(k + 1, len(current) - 1)]
            rate = (following - now) / dt

            def f(t, e, n, now=now, rate=rate):
                return plant.derivative(e, n, tau, now + t * rate, rate)

        eta, nu = rk4_step(f, 0.0, eta, nu, dt)
    return np.array(out_eta), np.array(out_nu)


#: The minimum of :func:`toy_objective`: a tuning run must find it (tests/test_tuning*.py).
TOY_OPTIMUM = {"bandwidth": 0.4, "damping": 1.3}


def toy_objective(gains):
    """A bowl in log space with its minimum 0 at :data:`TOY_OPTIMUM`."""
    return sum(math.log(gains[k] / TOY_OPTIMUM[k]) ** 2 for k in TOY_OPTIMUM)
