"""Double-loop sliding-mode controllers: DSMC, STDSMC and NDO-STDSMC (paper §3; SPEC §4).

Errors: ``eta_e = eta_d - eta`` (yaw wrapped), ``v_e = v_c - nu``.
Outer surface (18): ``S_w = eta_e + Gamma1 ∫eta_e dt``; inner surface (31):
``S_n = v_e + Gamma2 ∫v_e dt``. The outer loop produces the reference body velocity ``v_c``,
the inner loop the desired force ``tau_c``. ``v_c_dot`` is the backward difference of ``v_c``
(0 at the first step). All integrals are stepped by forward Euler after they are used.
"""

from __future__ import annotations

import numpy as np

from ..angles import pose_error
from ..vehicle.dynamics import inertial_to_body, nonlinear_terms
from ..vehicle.model import VehicleModel
from .gains import SlidingModeGains
from .observer import NonlinearDisturbanceObserver


def signed_sqrt(s: np.ndarray) -> np.ndarray:
    """``|s|^(1/2) sign(s)`` elementwise (sign(0) = 0)."""
    return np.sqrt(np.abs(s)) * np.sign(s)


def super_twisting_reference(
    psi: float,
    eta_e: np.ndarray,
    s_w: np.ndarray,
    eta_d_dot: np.ndarray,
    gains: SlidingModeGains,
) -> np.ndarray:
    """``v_c`` of (21): ``J^-1 (eta_d_dot + Gamma1 eta_e + rho1 |S_w|^½ sign S_w + k S_w)``.

    SPEC choice: the printed ``K1`` is ``Gamma1``, so that (22) follows from (20).
    """
    rate = eta_d_dot + gains.gamma1 * eta_e + gains.rho1 * signed_sqrt(s_w) + gains.k * s_w
    return inertial_to_body(psi, rate)


def linear_reference(
    psi: float,
    eta_e: np.ndarray,
    s_w: np.ndarray,
    eta_d_dot: np.ndarray,
    gains: SlidingModeGains,
) -> np.ndarray:
    """DSMC's ``v_c`` (reaching law of its ref. [11], Remark 1).

    ``v_c = J^-1 (eta_d_dot + Gamma1 eta_e + rho1 S_w)``.
    """
    return inertial_to_body(psi, eta_d_dot + gains.gamma1 * eta_e + gains.rho1 * s_w)


class DoubleLoopSlidingMode:
    """Shared machinery of the three controllers: surfaces, integrals, ``v_c_dot``.

    Subclasses define :meth:`reference_velocity` (outer loop) and :meth:`inner_reaching`
    (the switching part of the inner loop, a (4,) acceleration in body axes).

    Parameters
    ----------
    model : the nominal vehicle model ``M0, N0`` (the controller never sees the plant).
    gains : the controller's gains.
    sample_time : ``Ts`` (s) used for the backward difference of ``v_c``.
    observer : a disturbance observer whose estimate is subtracted from ``tau_c``, or None.
    """

    kind = "double-loop"

    def __init__(
        self,
        model: VehicleModel,
        gains: SlidingModeGains,
        sample_time: float,
        observer: NonlinearDisturbanceObserver | None = None,
    ) -> None:
        if sample_time <= 0:
            raise ValueError("sample_time must be positive")
        self.model = model
        self.gains = gains
        self.sample_time = float(sample_time)
        self.observer = observer
        self.reset(np.zeros(4), np.zeros(4))

    # -- protocol ------------------------------------------------------------------------------
    def reset(self, eta0: np.ndarray, nu0: np.ndarray) -> None:
        self.int_eta_e = np.zeros(4)
        self.int_v_e = np.zeros(4)
        self.int_sign_s_n = np.zeros(4)
        self.previous_v_c: np.ndarray | None = None
        self.signals: dict[str, np.ndarray] = {}
        self._estimate: np.ndarray | None = None
        if self.observer is not None:
            self.observer.reset(nu0)

    def command(self, t, eta, nu, eta_d, eta_d_dot) -> np.ndarray:
        g = self.gains
        eta_e = pose_error(eta_d, eta)
        s_w = eta_e + g.gamma1 * self.int_eta_e
        v_c = self.reference_velocity(eta[3], eta_e, s_w, eta_d_dot)
        if self.previous_v_c is None:
            v_c_dot = np.zeros(4)
        else:
            v_c_dot = (v_c - self.previous_v_c) / self.sample_time
        v_e = v_c - nu
        s_n = v_e + g.gamma2 * self.int_v_e
        tau_c = nonlinear_terms(self.model, nu) + self.model.mass * (
            v_c_dot + g.gamma2 * v_e + self.inner_reaching(s_n)
        )
        if self.observer is not None:
            self._estimate = self.observer.estimate(nu)
            tau_c = tau_c - self._estimate
        self.signals = {"eta_e": eta_e, "S_w": s_w, "v_c": v_c, "v_e": v_e, "S_n": s_n}
        return tau_c

    def update(self, nu, tau_applied, dt) -> None:
        s = self.signals
        if self.observer is not None:
            self.observer.step(nu, tau_applied, dt)
        self.int_eta_e = self.int_eta_e + dt * s["eta_e"]
        self.int_v_e = self.int_v_e + dt * s["v_e"]
        self.int_sign_s_n = self.int_sign_s_n + dt * np.sign(s["S_n"])
        self.previous_v_c = s["v_c"]

    def disturbance_estimate(self) -> np.ndarray | None:
        return None if self._estimate is None else self._estimate.copy()

    # -- laws ----------------------------------------------------------------------------------
    def reference_velocity(self, psi, eta_e, s_w, eta_d_dot) -> np.ndarray:
        raise NotImplementedError

    def inner_reaching(self, s_n: np.ndarray) -> np.ndarray:
        raise NotImplementedError


class DSMC(DoubleLoopSlidingMode):
    """Double-loop SMC of the paper's ref. [11] (Remark 1; SPEC §4).

    ``tau_c = N0 + M0 (v_c_dot + Gamma2 v_e + rho3 sign S_n)``.
    """

    kind = "dsmc"

    def reference_velocity(self, psi, eta_e, s_w, eta_d_dot):
        return linear_reference(psi, eta_e, s_w, eta_d_dot, self.gains)

    def inner_reaching(self, s_n):
        return self.gains.rho3 * np.sign(s_n)


class STDSMC(DoubleLoopSlidingMode):
    """Super-twisting double-loop SMC: outer law (21), inner law (33) without the observer.

    ``tau_c = N0 + M0 (v_c_dot + Gamma2 v_e + rho2 |S_n|^½ sign S_n + rho3 ∫sign S_n dt)``.
    SPEC choices: ``g0`` enters through ``N0``; the printed ``Gamma2 v_e_dot`` of (32) is
    ``Gamma2 v_e``.
    """

    kind = "stdsmc"

    def reference_velocity(self, psi, eta_e, s_w, eta_d_dot):
        return super_twisting_reference(psi, eta_e, s_w, eta_d_dot, self.gains)

    def inner_reaching(self, s_n):
        return self.gains.rho2 * signed_sqrt(s_n) + self.gains.rho3 * self.int_sign_s_n


class NDOSTDSMC(STDSMC):
    """NDO-STDSMC: STDSMC's laws minus the NDO's estimate ``tau_hat_L`` (33), observer (10)."""

    kind = "ndo-stdsmc"

    def __init__(self, model: VehicleModel, gains: SlidingModeGains, sample_time: float) -> None:
        super().__init__(model, gains, sample_time, NonlinearDisturbanceObserver(model, gains.K))
