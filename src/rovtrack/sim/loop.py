"""The plain-Python closed loop: the executable specification of one step (SPEC §5).

Per step ``k`` (``t_k = k dt``):

1. read ``eta_k, nu_k`` and ``eta_d(t_k), eta_d_dot(t_k)``;
2. the controller computes ``tau_c`` (NDO-STDSMC with its current ``tau_hat_L``);
3. allocate and saturate: ``u_k``, ``tau_T,k = B_T u_k``;
4. the observer steps by forward Euler with ``(nu_k, tau_T,k)``;
5. the controller's integrals step by forward Euler with this step's values;
6. the plant integrates ``[eta, nu]`` over ``[t_k, t_k + dt]`` by RK4, ``tau_T,k`` held,
   ``tau_d`` evaluated at every stage.

Steps 4 and 5 are the controller's ``update``. Everything is logged before step 6.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..angles import pose_error
from ..control.base import Controller
from ..disturbance import Disturbance
from ..errors import SimulationDiverged
from ..reference import Trajectory
from ..thrusters import Allocator
from ..vehicle.dynamics import acceleration, nonlinear_terms, rk4_step
from ..vehicle.model import VehicleModel
from .result import SimResult


@dataclass(frozen=True)
class DivergenceLimits:
    """Bounds beyond which a run is declared diverged (far outside any ROV's envelope).

    Attributes
    ----------
    speed : |u|, |v|, |w| limit, m/s.
    yaw_rate : |r| limit, rad/s.
    distance : |x|, |y|, |z| limit, m.
    """

    speed: float = 50.0
    yaw_rate: float = 50.0
    distance: float = 1.0e5

    def check(self, step: int, t: float, eta: np.ndarray, nu: np.ndarray) -> None:
        """Raise :class:`SimulationDiverged` if the state is non-finite or out of bounds."""
        if not (np.all(np.isfinite(eta)) and np.all(np.isfinite(nu))):
            raise SimulationDiverged(step, t, "the state became non-finite (NaN or inf)")
        if np.max(np.abs(nu[:3])) > self.speed:
            raise SimulationDiverged(
                step, t, f"speed {np.max(np.abs(nu[:3])):.3g} m/s exceeds {self.speed} m/s"
            )
        if abs(nu[3]) > self.yaw_rate:
            raise SimulationDiverged(
                step, t, f"yaw rate {abs(nu[3]):.3g} rad/s exceeds {self.yaw_rate} rad/s"
            )
        if np.max(np.abs(eta[:3])) > self.distance:
            raise SimulationDiverged(step, t, f"position left the {self.distance} m box")


@dataclass
class ClosedLoop:
    """Everything one run needs; built by :func:`rovtrack.scenario.build_closed_loop`.

    Attributes
    ----------
    plant : the simulated vehicle (perturbed coefficients, SPEC §2.3).
    nominal : the vehicle the controller and observer know (M0, N0).
    allocator, controller, trajectory, disturbance : the components.
    eta0, nu0 : initial pose (inertial, m and rad) and body velocity.
    dt : step, s.  steps : number of steps n (the run covers ``[0, n dt)``).
    meta : labels copied into the result.
    """

    plant: VehicleModel
    nominal: VehicleModel
    allocator: Allocator
    controller: Controller
    trajectory: Trajectory
    disturbance: Disturbance
    eta0: np.ndarray
    nu0: np.ndarray
    dt: float
    steps: int
    limits: DivergenceLimits = field(default_factory=DivergenceLimits)
    meta: dict[str, Any] = field(default_factory=dict)


def run_meta(loop: ClosedLoop) -> dict[str, Any]:
    """The ``meta`` of a run's :class:`SimResult` (shared by every engine)."""
    ctrl = loop.controller
    return {
        "dt": loop.dt,
        "steps": loop.steps,
        "lower": loop.allocator.config.lower.tolist(),
        "upper": loop.allocator.config.upper.tolist(),
        "thrusters": list(loop.allocator.config.names),
        "controller": getattr(ctrl, "kind", type(ctrl).__name__),
        "allocation": getattr(loop.allocator, "kind", type(loop.allocator).__name__),
        **loop.meta,
    }


def simulate(loop: ClosedLoop) -> SimResult:
    """Run the closed loop of SPEC §5 in plain Python and return every logged series.

    Raises
    ------
    SimulationDiverged
        As soon as the state leaves ``loop.limits`` (no NaN is ever logged).
    """
    n, dt = loop.steps, loop.dt
    m = loop.allocator.config.count
    log = {
        name: np.zeros((n, 4))
        for name in ("eta", "nu", "eta_d", "eta_d_dot", "error", "tau_c", "tau_T", "tau_d", "tau_L")
    }
    tau_hat = np.zeros((n, 4))
    has_estimate = False
    u_cmd, u, sat = np.zeros((n, m)), np.zeros((n, m)), np.zeros((n, m), dtype=bool)
    t_log = np.arange(n) * dt

    eta = np.array(loop.eta0, dtype=float)
    nu = np.array(loop.nu0, dtype=float)
    ctrl = loop.controller
    ctrl.reset(eta.copy(), nu.copy())
    for k in range(n):
        t = k * dt
        eta_d, eta_d_dot = loop.trajectory(t)  # 1
        tau_c = ctrl.command(t, eta.copy(), nu.copy(), eta_d, eta_d_dot)  # 2
        estimate = ctrl.disturbance_estimate()
        alloc = loop.allocator.allocate(tau_c)  # 3
        tau_d = loop.disturbance(t, eta, nu)
        nu_dot = acceleration(loop.plant, nu, alloc.tau + tau_d)
        tau_L = loop.nominal.mass * nu_dot + nonlinear_terms(loop.nominal, nu) - alloc.tau
        ctrl.update(nu.copy(), alloc.tau.copy(), dt)  # 4, 5

        log["eta"][k], log["nu"][k] = eta, nu
        log["eta_d"][k], log["eta_d_dot"][k] = eta_d, eta_d_dot
        log["error"][k] = pose_error(eta_d, eta)
        log["tau_c"][k], log["tau_T"][k] = tau_c, alloc.tau
        log["tau_d"][k], log["tau_L"][k] = tau_d, tau_L
        if estimate is not None:
            tau_hat[k] = estimate
            has_estimate = True
        u_cmd[k], u[k], sat[k] = alloc.commanded, alloc.applied, alloc.saturated

        eta, nu = rk4_step(loop.plant, t, eta, nu, alloc.tau, loop.disturbance, dt)  # 6
        loop.limits.check(k, t + dt, eta, nu)

    return SimResult(
        t=t_log,
        u_cmd=u_cmd,
        u=u,
        saturated=sat,
        tau_hat_L=tau_hat if has_estimate else None,
        meta=run_meta(loop),
        **log,
    )
