"""Double-loop sliding-mode controllers: DSMC, STDSMC and NDO-STDSMC (paper §3; SPEC §4).

Errors: ``eta_e = eta_d - eta`` (yaw wrapped), ``v_e = v_c - nu``.
Outer surface (18): ``S_w = eta_e + Gamma1 ∫eta_e dt``; inner surface (31):
``S_n = v_e + Gamma2 ∫v_e dt``. The outer loop produces the reference body velocity ``v_c``,
the inner loop the desired force ``tau_c``. ``v_c_dot`` is the backward difference of ``v_c``
(0 at the first step). All integrals are stepped by forward Euler after they are used.

Anti-windup (an option, not in the paper): ``anti_windup = "none"`` (paper mode, the default)
integrates always; ``"conditional"`` is conditional integration (clamping; Åström & Hägglund,
*Advanced PID Control*, 2006, §3.5; Hippe, *Windup in Control*, 2006): per DoF ``i``, the
integrals are frozen in a step where the applied force differs from the commanded one,
``|tau_applied_i - tau_c_i| > ANTI_WINDUP_RTOL max_j |tau_c_j|`` (a thruster saturated): the
inner ``∫v_e`` and ``∫sign S_n`` of that body axis, and the outer ``∫eta_e`` of the same axis
(z, psi) or, for the inertial x and y (mixed with body x, y by the yaw), of both when body x or
y is saturated. Freezing the outer integral too was chosen by measurement
(``docs/anti_windup.md``).
"""

from __future__ import annotations

import numpy as np

from ..angles import pose_error
from ..vehicle.dynamics import inertial_to_body, nonlinear_terms
from ..vehicle.model import VehicleModel
from .gains import SlidingModeGains
from .observer import NonlinearDisturbanceObserver

#: The anti-windup schemes: ``"none"`` (paper mode) and ``"conditional"`` (clamping).
ANTI_WINDUP = ("none", "conditional")
#: Relative tolerance of "the applied force differs from the commanded one": without saturation
#: ``B_T pinv(B_T) tau_c`` differs from ``tau_c`` by rounding only (~1e-15 of ``max |tau_c|``).
ANTI_WINDUP_RTOL = 1e-6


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
    anti_windup : ``"none"`` (paper mode) or ``"conditional"`` (see the module docstring).
    """

    kind = "double-loop"

    def __init__(
        self,
        model: VehicleModel,
        gains: SlidingModeGains,
        sample_time: float,
        observer: NonlinearDisturbanceObserver | None = None,
        anti_windup: str = "none",
    ) -> None:
        if sample_time <= 0:
            raise ValueError("sample_time must be positive")
        if anti_windup not in ANTI_WINDUP:
            raise ValueError(
                f"anti_windup must be one of {', '.join(map(repr, ANTI_WINDUP))}, "
                f"got {anti_windup!r}"
            )
        self.anti_windup = anti_windup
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
        self.signals = {
            "eta_e": eta_e, "S_w": s_w, "v_c": v_c, "v_e": v_e, "S_n": s_n, "tau_c": tau_c,
        }  # fmt: skip
        return tau_c

    def update(self, nu, tau_applied, dt) -> None:
        s = self.signals
        if self.observer is not None:
            self.observer.step(nu, tau_applied, dt)
        int_eta_e = self.int_eta_e + dt * s["eta_e"]
        int_v_e = self.int_v_e + dt * s["v_e"]
        int_sign_s_n = self.int_sign_s_n + dt * np.sign(s["S_n"])
        if self.anti_windup == "conditional":
            held = self.saturated_axes(tau_applied)
            held_outer = held.copy()
            held_outer[:2] = held[0] or held[1]  # inertial x, y mix body x, y
            int_eta_e = np.where(held_outer, self.int_eta_e, int_eta_e)
            int_v_e = np.where(held, self.int_v_e, int_v_e)
            int_sign_s_n = np.where(held, self.int_sign_s_n, int_sign_s_n)
        self.int_eta_e = int_eta_e
        self.int_v_e = int_v_e
        self.int_sign_s_n = int_sign_s_n
        self.previous_v_c = s["v_c"]

    def saturated_axes(self, tau_applied: np.ndarray) -> np.ndarray:
        """Per DoF, whether ``tau_applied`` differs from the last ``tau_c`` (conditional AW).

        Parameters
        ----------
        tau_applied : the force the thrusters produced this step, (4,).

        Returns
        -------
        (4,) bool: ``|tau_applied_i - tau_c_i| > ANTI_WINDUP_RTOL max_j |tau_c_j|``.
        """
        tau_c = self.signals["tau_c"]
        tolerance = ANTI_WINDUP_RTOL * np.max(np.abs(tau_c))
        return np.abs(tau_applied - tau_c) > tolerance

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

    def __init__(
        self,
        model: VehicleModel,
        gains: SlidingModeGains,
        sample_time: float,
        anti_windup: str = "none",
    ) -> None:
        observer = NonlinearDisturbanceObserver(model, gains.K)
        super().__init__(model, gains, sample_time, observer, anti_windup)
