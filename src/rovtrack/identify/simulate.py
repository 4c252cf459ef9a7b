"""A batch of candidate plants driven by a log's wrench: the velocities each would have had.

For the output-error refinement (:mod:`.output_error`): every candidate is a packed 6-DoF model
block (:func:`rovtrack.vehicle.dof6.pack`), and each is integrated over the log with the
classical fourth-order Runge-Kutta method at the log's sample time, ``nu_dot`` from the
plant's own law :func:`rovtrack.vehicle.dof6.derivative` (the one both engines integrate),
the wrench held over each sample (as rovtrack's plant holds a step's thrust). The attitude
the restoring moments see is

- ``gain = 0``: the *logged* attitude (interpolated linearly for the half-step stages): only
  the velocities are simulated, so a vehicle's slow drift in position and heading does not
  enter. A slow error of the logged attitude then acts on the simulated velocities through
  ``z_g W - z_b B`` with nothing but the damping to hold it (``p ~ -(z_g W - z_b B) d_phi /
  K_p`` at low frequency: on ``rexrov`` 20 rad/s per rad of attitude error);
- ``gain > 0``: the attitude is *simulated too* (``Theta_dot = T(phi, theta) omega``, the
  same law, :func:`rovtrack.vehicle.dof6.derivative`'s ``eta_dot``) and pulled towards the
  logged one, ``+ gain (Theta_logged - Theta)``: above ``gain`` (1/s) the restoring moments
  are the model's own feedback, below it the attitude cannot drift away. This is the
  stabilized output error of Jategaonkar (*Flight Vehicle System Identification*, 2nd ed.
  2015, ch. 9: measured states fed back into the integration). On ``rexrov`` with the
  ``ahrs`` preset, the true parameters simulate the logged velocities at the gyro's noise
  floor with ``gain = 1`` (1.0-1.3 % NRMSE in roll and pitch) against 2.7-4.1 % with
  ``gain = 0`` (both from the fused attitude of :mod:`.attitude`); ``gain = 0.1`` lets the
  optimizer wander off as a free run does.

Why not the engine: the compiled engine's ``open-loop`` kind plays one constant wrench, not a
time series, and the Python engine runs one plant at a time. This loop calls the same laws,
batched over candidates on numba's threads (``prange``). It is compiled once (a few seconds)
and cached on disk next to the package like the laws: :func:`rovtrack._jit.guard_cache`
removes every cached file of the package, this one's too, when a law's source changes, so it
never runs stale laws (numba issue #1833).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..vehicle import dof6
from ..vehicle.model import VehicleModel6

_ATT = dof6.ATT_SIZE


@njit(parallel=True, error_model="numpy", cache=True)
def integrate(blocks, eta, tau, nu0, dt, gain, out):  # pragma: no cover - compiled
    """RK4 of every candidate block over the log (module docstring) into ``out`` (K, n, 6);
    ``gain`` > 0: the attitude simulated too, pulled towards the logged one at ``gain`` 1/s."""
    n = eta.shape[0]
    for c in prange(blocks.shape[0]):
        p = blocks[c]
        nu = nu0.copy()
        pose = eta[0].copy()
        att = np.zeros(_ATT)
        zero = np.zeros(6)
        scratch = np.zeros(12)
        eta_dot = np.zeros((4, 6))
        k = np.zeros((4, 6))
        stage = np.zeros(6)
        at = np.zeros(6)
        ref = np.zeros(6)
        for i in range(n):
            for j in range(6):
                out[c, i, j] = nu[j]
            if i == n - 1:
                break
            thrust = tau[i]
            for s in range(4):  # the stages at t_i, t_i + dt/2 (twice), t_i + dt
                h = 0.0 if s == 0 else (0.5 * dt if s < 3 else dt)
                for j in range(6):
                    if s == 0:
                        ref[j] = eta[i, j]
                    elif s < 3:
                        ref[j] = 0.5 * (eta[i, j] + eta[i + 1, j])
                    else:
                        ref[j] = eta[i + 1, j]
                    stage[j] = nu[j] if s == 0 else nu[j] + h * k[s - 1, j]
                    if gain > 0.0:
                        at[j] = pose[j] if s == 0 else pose[j] + h * eta_dot[s - 1, j]
                    else:
                        at[j] = ref[j]
                dof6.attitude(at, att)
                dof6.derivative(p, at, stage, att, thrust, zero, scratch, eta_dot, k, s)
                for j in range(3, 6):
                    eta_dot[s, j] += gain * (ref[j] - at[j])
            for j in range(6):
                nu[j] += dt / 6.0 * (k[0, j] + 2.0 * k[1, j] + 2.0 * k[2, j] + k[3, j])
                if gain > 0.0:
                    pose[j] += dt / 6.0 * (eta_dot[0, j] + 2.0 * eta_dot[1, j]
                                           + 2.0 * eta_dot[2, j] + eta_dot[3, j])  # fmt: skip


def block_of(params) -> np.ndarray:
    """The packed model block of a :class:`~rovtrack.vehicle.params.Vehicle6Params`."""
    return dof6.pack(VehicleModel6.from_params(params))


def simulate_velocities(candidates, eta, tau, nu0, dt, gain: float = 0.0) -> np.ndarray:
    """Velocities (K, n, 6) of the K candidate parameter sets over a log.

    ``eta`` (n, 6) the measured pose (only its attitude is used), ``tau`` (n, 6) the body
    wrench held over each sample, ``nu0`` (6,) the initial velocity, ``dt`` the sample time (s).
    ``gain`` (1/s): 0, the logged attitude drives the restoring moments; > 0, the attitude is
    simulated too, pulled towards the logged one (module docstring).
    A candidate that blows up gives non-finite velocities (not an error: the caller rejects it).
    """
    blocks = np.ascontiguousarray([block_of(p) for p in candidates])
    out = np.zeros((blocks.shape[0], eta.shape[0], 6))
    integrate(blocks, np.ascontiguousarray(eta, dtype=float),
              np.ascontiguousarray(tau, dtype=float), np.asarray(nu0, dtype=float).copy(),
              float(dt), float(gain), out)  # fmt: skip
    return out
