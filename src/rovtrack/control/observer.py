"""The nonlinear disturbance observer (7)-(10) with constant gain (SPEC §4.1).

With ``K`` constant, ``zeta = K M0 nu`` satisfies (8), so

    tau_hat_L = S + K M0 nu
    S_dot     = -K tau_hat_L + K (N0(nu) - tau_T)

where ``tau_T`` is the thrust actually applied (after allocation and saturation). The estimate
converges to the lumped disturbance ``tau_L = M0 nu_dot + N0(nu) - tau_T`` with
``d(tau_L - tau_hat_L)/dt = -K (tau_L - tau_hat_L) + d(tau_L)/dt`` (13): at rate K for a constant
disturbance.
"""

from __future__ import annotations

import numpy as np

from ..vehicle.dynamics import nonlinear_terms
from ..vehicle.model import VehicleModel


class NonlinearDisturbanceObserver:
    """NDO of (10), stepped by forward Euler (SPEC §5, step 4).

    Parameters
    ----------
    model : the nominal vehicle model (M0, N0).
    gain : diagonal of ``K`` (1/s), shape (4,) or a scalar; must be positive.
    """

    def __init__(self, model: VehicleModel, gain) -> None:
        self.model = model
        self.gain = np.broadcast_to(np.asarray(gain, dtype=float), (4,)).copy()
        if np.any(self.gain <= 0):
            raise ValueError("observer gain K must be positive")
        self.state = np.zeros(4)

    def reset(self, nu0: np.ndarray) -> None:
        """``tau_hat_L(0) = 0``, i.e. ``S(0) = -K M0 nu0``."""
        self.state = -self.gain * self.model.mass * np.asarray(nu0, dtype=float)

    def estimate(self, nu: np.ndarray) -> np.ndarray:
        """``tau_hat_L = S + K M0 nu`` (N, N, N, N m)."""
        return self.state + self.gain * self.model.mass * nu

    def step(self, nu: np.ndarray, tau_applied: np.ndarray, dt: float) -> None:
        """Advance ``S`` by one forward-Euler step of (10) with this step's ``nu`` and ``tau_T``."""
        tau_hat = self.estimate(nu)
        s_dot = -self.gain * tau_hat + self.gain * (nonlinear_terms(self.model, nu) - tau_applied)
        self.state = self.state + dt * s_dot
