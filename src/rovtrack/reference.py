"""Desired trajectories ``eta_d(t)`` and their rates ``eta_d_dot(t)`` (inertial frame, SPEC §3).

Every trajectory is a callable ``traj(t) -> (eta_d, eta_d_dot)`` with arrays of shape (4,):
``[x, y, z, psi]`` in m and rad, rates in m/s and rad/s.
"""

from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Trajectory(Protocol):
    """A desired pose and its time derivative at time ``t`` (s)."""

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]: ...


def _segment(knots: np.ndarray, t: float) -> int:
    """Index i with ``knots[i] <= t < knots[i+1]``; -1 before the first, len-1 from the last on."""
    return int(np.searchsorted(knots, t, side="right")) - 1


class Waypoints:
    """Linear interpolation between timed poses.

    On ``[t_i, t_i+1)`` the pose moves linearly and ``eta_d_dot`` is that segment's slope. Before
    the first time the first pose is held, after the last time the last pose is held, both with
    zero velocity.

    Parameters
    ----------
    times : strictly increasing times, s, shape (m,).
    poses : poses ``[x, y, z, psi]`` (m, rad), shape (m, 4).
    """

    kind = "waypoints"

    def __init__(self, times: np.ndarray, poses: np.ndarray) -> None:
        times = np.asarray(times, dtype=float)
        poses = np.asarray(poses, dtype=float)
        if times.ndim != 1 or times.size < 1:
            raise ValueError("waypoint times must be a non-empty 1-D sequence")
        if poses.shape != (times.size, 4):
            raise ValueError(f"expected {times.size} poses of 4 numbers, got shape {poses.shape}")
        if np.any(np.diff(times) <= 0):
            raise ValueError("waypoint times must be strictly increasing")
        self.times = times
        self.poses = poses

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        i = _segment(self.times, t)
        if i < 0:
            return self.poses[0].copy(), np.zeros(4)
        if i >= self.times.size - 1:
            return self.poses[-1].copy(), np.zeros(4)
        slope = (self.poses[i + 1] - self.poses[i]) / (self.times[i + 1] - self.times[i])
        return self.poses[i] + slope * (t - self.times[i]), slope


class PaperA:
    """Scenario A's seabed-scan trajectory (paper §4.1; SPEC §3.1).

    ``x_d``, ``y_d`` are the paper's 0.5 m/s legs, ``psi_d`` its heading steps
    (0, -pi/2, -pi, -pi/2, 0). The printed depth formula is garbled; the SPEC's choice is
    ``z_d = 5 - 4 cos(0.1 pi y_d) + 5 sin(0.1 pi x_d)`` (z_d(0) = 9 m), with ``z_d_dot`` by the
    chain rule.

    That choice takes the reference above the sea surface (z_d < 0, down to -4 m at t = 70 s)
    on the leg y_d = 0 between about 61 s and 79 s. ``depth_offset`` (m, default 0 = SPEC) adds a
    constant to z_d; 5 m keeps the whole path at least 1 m deep (start then at z = 14 m).
    """

    kind = "paper-a"
    _TIMES = np.array([0.0, 40.0, 60.0, 100.0, 120.0, 160.0])
    _XY = np.array(
        [[0.0, 10.0], [20.0, 10.0], [20.0, 0.0], [0.0, 0.0], [0.0, -10.0], [20.0, -10.0]]
    )
    _PSI = np.array([0.0, -math.pi / 2, -math.pi, -math.pi / 2, 0.0])

    def __init__(self, depth_offset: float = 0.0) -> None:
        poses = np.zeros((self._TIMES.size, 4))
        poses[:, :2] = self._XY
        self._planar = Waypoints(self._TIMES, poses)
        self.depth_offset = float(depth_offset)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        eta_d, rate = self._planar(t)
        x, y = eta_d[0], eta_d[1]
        xd, yd = rate[0], rate[1]
        k = 0.1 * math.pi
        eta_d[2] = (5.0 - 4.0 * math.cos(k * y) + 5.0 * math.sin(k * x)) + self.depth_offset
        rate[2] = 4.0 * k * math.sin(k * y) * yd + 5.0 * k * math.cos(k * x) * xd
        i = min(max(_segment(self._TIMES, t), 0), self._PSI.size - 1)
        eta_d[3] = self._PSI[i]
        rate[3] = 0.0
        return eta_d, rate


class PaperB:
    """Scenario B's trajectory, this project's design (SPEC §3.2; the paper's is unavailable).

    Fixed depth and yaw on 0-50 s, fixed height over a sinusoidal seabed sideways on 50-100 s,
    reversed heading at fixed depth on 100-160 s. ``k = 0.1 pi``.
    """

    kind = "paper-b"
    _TIMES = np.array([0.0, 50.0, 100.0, 160.0])
    _XY = np.array([[0.0, 0.0], [20.0, 0.0], [20.0, 20.0], [0.0, 20.0]])

    def __init__(self) -> None:
        poses = np.zeros((self._TIMES.size, 4))
        poses[:, :2] = self._XY
        self._planar = Waypoints(self._TIMES, poses)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        eta_d, rate = self._planar(t)
        k = 0.1 * math.pi
        eta_d[2], rate[2] = 10.0, 0.0
        if 50.0 <= t < 100.0:
            eta_d[2] = 10.0 + 2.0 * math.sin(k * eta_d[1])
            rate[2] = 2.0 * k * math.cos(k * eta_d[1]) * rate[1]
        eta_d[3] = math.pi if t >= 100.0 else 0.0
        rate[3] = 0.0
        return eta_d, rate
