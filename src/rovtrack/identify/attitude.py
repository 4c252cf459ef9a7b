"""The attitude from the AHRS and the gyros together: an error-state fixed-interval smoother.

The output error feeds the logged attitude into the restoring moments ``g(eta)``. On a stiff
vehicle the AHRS's noise then dominates: ``rexrov``'s ``z_g W - z_b B`` = 5561 N m/rad times
the ``ahrs`` preset's 0.5° (0.0087 rad) is 48 N m of noise against a 248 N m roll excitation
(docs/identify.md). The gyros measure the body rates with far less noise (the ``gyro`` preset:
0.001 rad/s), so integrated over some seconds they carry the attitude's changes, and the AHRS
only its level. :func:`fused_attitude` combines both:

1. ``G(t)``: the gyros' body rates integrated on SO(3) from the first AHRS attitude,
   ``G[k+1] = G[k] Exp(dt (w[k] + w[k+1]) / 2)`` (``dR/dt = R S(w)``, Fossen 2021 §2.2).
2. The error ``E = R_AHRS G^T`` (a rotation in NED) at each AHRS sample, as a rotation vector
   ``e``. Without gyro error ``E`` is constant (the AHRS's noise about it); a constant gyro
   bias ``b`` (body) makes it drift as ``e(t) = c - (int_0^t G dt) b`` (to first order), so
   ``c`` and ``b`` are fitted by linear least squares and ``b`` is taken off the rates
   (step 1 again).
3. Each component of ``e`` is smoothed as a random walk (the gyro's integrated noise) seen
   through white noise (the AHRS's): the linear Kalman filter and the Rauch-Tung-Striebel
   fixed-interval smoother (Rauch, Tung & Striebel, "Maximum likelihood estimates of linear
   dynamic systems", AIAA J. 1965, 3(8), 1445; Simon, *Optimal State Estimation*, 2006,
   §9.4.2): each sample's estimate uses the whole log, past and future, so it has no lag.
4. The attitude ``R = Exp(e_smooth) G`` (``e_smooth`` interpolated between AHRS samples), as
   ZYX Euler angles. This is the error-state (multiplicative) form of attitude estimation
   (Solà, "Quaternion kinematics for the error-state Kalman filter", arXiv:1711.02508,
   2017): the correction is a small rotation, so roll, pitch and yaw are fused together (a
   filter per Euler angle is not enough: at a yaw rate ``r`` the errors of roll and pitch turn
   into each other at ``r``, and the measured attitude's noise enters ``T(phi, theta)``).

The noise levels are measured on the log, not assumed (spreads are robust: 1.4826 x the
median absolute deviation): the AHRS's from the spread of ``e``'s differences between
consecutive samples (``sqrt(2) sigma_a``); the gyro's, per sample, from its rate's second
difference (``sqrt(6) sigma_g`` for white noise on a smooth signal), which gives the random
walk's variance ``sigma_g^2 dt P / 2`` per row for a gyro sampled every ``P`` s. An AHRS that
is already a navigation filter's smooth output (ArduPilot's EKF) comes out of step 2 with a
small ``sigma_a``, and the result follows it.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from . import signals

#: Floor of the noise variances (rad²): a noiseless log stays well posed.
FLOOR = 1e-18
#: Fewest AHRS samples to smooth (fewer: the attitude is returned as logged).
MIN_SAMPLES = 10


def robust_std(x: np.ndarray) -> float:
    """1.4826 x the median absolute deviation from the median (the Gaussian's sigma)."""
    x = np.asarray(x, dtype=float)
    return float(1.4826 * np.median(np.abs(x - np.median(x)))) if x.size else 0.0


def integrate_rates(start: Rotation, rates: np.ndarray, dt: float) -> Rotation:
    """``G`` (n rotations, body to NED) of body rates ``rates`` (n, 3, rad/s) from ``start``
    (step 1 of the module docstring), the product taken as a prefix scan (log2 n steps)."""
    steps = Rotation.from_rotvec(0.5 * dt * (rates[:-1] + rates[1:]))
    prefix = Rotation.concatenate([start, steps])
    shift = 1
    while shift < len(prefix):  # inclusive scan: each row the product of all rows before it
        head = prefix[:shift]
        prefix = Rotation.concatenate([head, prefix[:-shift] * prefix[shift:]])
        shift *= 2
    return prefix


def rts_random_walk(y: np.ndarray, q: np.ndarray, r: float) -> np.ndarray:
    """Smoothed states (m,) of ``x[j+1] = x[j] + w_j`` (variance ``q[j]``) measured as
    ``y[j] = x[j] + v`` (variance ``r``), no prior on ``x[0]`` (the filter starts from the
    first measurement alone): Kalman filter forwards, RTS backwards."""
    m = y.size
    xf, pf, pp = np.empty(m), np.empty(m), np.empty(m)
    x, p = y[0], r
    xf[0], pf[0], pp[0] = x, p, np.inf
    for j in range(1, m):
        p += q[j - 1]
        pp[j] = p
        gain = p / (p + r)
        x += gain * (y[j] - x)
        p -= gain * p
        xf[j], pf[j] = x, p
    out = np.empty(m)
    out[-1] = xf[-1]
    for j in range(m - 2, -1, -1):
        out[j] = xf[j] + pf[j] / pp[j + 1] * (out[j + 1] - xf[j])
    return out


def _errors(ahrs: Rotation, gyro: Rotation, rows: np.ndarray) -> np.ndarray:
    """``e`` (m, 3): rotation vectors of ``R_AHRS G^T`` at the AHRS sample rows."""
    return (ahrs * gyro[rows].inv()).as_rotvec()


def gyro_bias(e: np.ndarray, gyro: Rotation, rows: np.ndarray, dt: float) -> np.ndarray:
    """The constant body-frame gyro bias ``b`` (3,) of ``e(t) = c - (int G dt) b`` (step 2)."""
    integral = np.cumsum(gyro.as_matrix(), axis=0) * dt
    A = np.zeros((3 * rows.size, 6))
    for i in range(3):
        A[i::3, i] = 1.0
        A[i::3, 3:] = -integral[rows, i, :]
    solution = np.linalg.lstsq(A, e.reshape(-1), rcond=None)[0]
    return solution[3:]


def fused_attitude(t: np.ndarray, attitude: np.ndarray, rates: np.ndarray) -> np.ndarray:
    """The attitude (n, 3: roll, pitch, yaw; ZYX Euler, rad) from the AHRS's ``attitude``
    (n, 3, held or not) and the gyros' body ``rates`` (n, 3, rad/s, FRD, held or not), by the
    smoother of the module docstring; yaw continuous, on the measured yaw's branch."""
    dt = float(np.median(np.diff(t)))
    # the AHRS's samples: the rows where any angle changes (every row if not held)
    rows = np.flatnonzero(np.concatenate([[True], np.any(np.diff(attitude, axis=0) != 0, 1)]))
    if rows.size < MIN_SAMPLES:  # a still attitude: nothing to smooth
        return np.column_stack([signals.unhold(t, c) for c in attitude.T])
    gyro_rates = np.column_stack([signals.unhold(t, c) for c in rates.T])
    period, sigma_g = dt, 0.0
    for c in rates.T:
        f = signals.fresh_rows(c)
        idx = np.arange(c.size) if f is None else np.flatnonzero(f)
        if f is not None:
            period = max(period, float(np.median(np.diff(t[idx]))))
        sigma_g = max(sigma_g, robust_std(np.diff(c[idx], 2)) / np.sqrt(6.0))
    ahrs = Rotation.from_euler("ZYX", attitude[rows][:, ::-1])
    gyro = integrate_rates(ahrs[0], gyro_rates, dt)
    bias = gyro_bias(_errors(ahrs, gyro, rows), gyro, rows, dt)
    gyro = integrate_rates(ahrs[0], gyro_rates - bias, dt)
    e = _errors(ahrs, gyro, rows)
    q = np.diff(rows) * (sigma_g**2 * dt * period / 2.0) + FLOOR
    smooth = np.empty_like(e)
    for i in range(3):
        r = robust_std(np.diff(e[:, i])) ** 2 / 2.0 + FLOOR
        smooth[:, i] = rts_random_walk(e[:, i], q, r)
    between = np.column_stack([np.interp(np.arange(t.size), rows, s) for s in smooth.T])
    euler = (Rotation.from_rotvec(between) * gyro).as_euler("ZYX")[:, ::-1]
    measured_yaw = signals.unhold(t, attitude[:, 2])
    yaw = np.unwrap(euler[:, 2])
    euler[:, 2] = yaw + 2.0 * np.pi * np.round(np.median(measured_yaw - yaw) / (2.0 * np.pi))
    return euler
