"""Desired trajectories ``eta_d(t)`` and their rates ``eta_d_dot(t)`` (inertial, docs/spec.md §3).

Every trajectory is a callable ``traj(t) -> (eta_d, eta_d_dot)`` with arrays of shape (4,):
``[x, y, z, psi]`` in m and rad, rates in m/s and rad/s (the paper's controlled axes; on a 6-DoF
vehicle the roll and pitch references are 0).

The built-in kinds are one law, :func:`reference`, on a packed block (knot times, knot poses
and, for paper-a, the legs' headings and the depth offset). A reference does not depend on the
state, so the engines sample it once per run at every ``t_k = k dt`` (:func:`sample_block`);
user-written trajectories are sampled by calling them.
"""

from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

import numpy as np

from ._jit import law
from .kinds import TRAJECTORIES

WAYPOINTS_TAG = TRAJECTORIES.tag("waypoints")
PAPER_A_TAG = TRAJECTORIES.tag("paper-a")
PAPER_B_TAG = TRAJECTORIES.tag("paper-b")


@runtime_checkable
class Trajectory(Protocol):
    """A desired pose and its time derivative at time ``t`` (s)."""

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]: ...


@law
def _segment(p, nk, t):
    """``searchsorted(times, t, side="right") - 1`` over the knot times ``p[:nk]``."""
    i = -1
    for j in range(nk):
        if p[j] <= t:
            i = j
        else:
            break
    return i


@law
def reference(tag, p, nk, t, eta_d, rate):
    """``eta_d(t)``, ``eta_d_dot(t)`` of the packed trajectory ``p`` into ``eta_d``, ``rate``.

    Waypoints: linear between knots (the segment's slope as the rate), the first pose held
    before the first knot and the last after the last, with zero rate. Paper-a and paper-b
    (docs/spec.md §3.1, §3.2) take x_d, y_d from their knots and compute z_d, psi_d here.
    """
    o = nk  # the poses follow the times
    i = _segment(p, nk, t)
    if i < 0 or i >= nk - 1:
        last = 0 if i < 0 else nk - 1
        for c in range(4):
            eta_d[c] = p[o + 4 * last + c]
            rate[c] = 0.0
    else:
        span = p[i + 1] - p[i]
        for c in range(4):
            slope = (p[o + 4 * (i + 1) + c] - p[o + 4 * i + c]) / span
            eta_d[c] = p[o + 4 * i + c] + slope * (t - p[i])
            rate[c] = slope
    if tag == PAPER_A_TAG:
        # z_d = 5 - 4 cos(k y_d) + 5 sin(k x_d) (+ offset), psi_d per leg (docs/spec.md §3.1)
        x, y = eta_d[0], eta_d[1]
        xd, yd = rate[0], rate[1]
        k = 0.1 * math.pi
        legs = o + 4 * nk
        depth_offset = p[legs + nk - 1]
        eta_d[2] = (5.0 - 4.0 * math.cos(k * y) + 5.0 * math.sin(k * x)) + depth_offset
        rate[2] = 4.0 * k * math.sin(k * y) * yd + 5.0 * k * math.cos(k * x) * xd
        j = min(max(i, 0), nk - 2)
        eta_d[3] = p[legs + j]
        rate[3] = 0.0
    elif tag == PAPER_B_TAG:
        # fixed depth, then fixed height over a sinusoidal seabed, then reversed (spec §3.2)
        k = 0.1 * math.pi
        eta_d[2] = 10.0
        rate[2] = 0.0
        if 50.0 <= t < 100.0:
            eta_d[2] = 10.0 + 2.0 * math.sin(k * eta_d[1])
            rate[2] = 2.0 * k * math.cos(k * eta_d[1]) * rate[1]
        eta_d[3] = math.pi if t >= 100.0 else 0.0
        rate[3] = 0.0
    elif tag != WAYPOINTS_TAG:
        raise ValueError("unknown trajectory tag")


@law
def sample_block(tag, p, nk, steps, dt, out):
    """Sample :func:`reference` at ``t_k = k dt``: ``out[k, :4] = eta_d``, ``out[k, 4:] = rate``."""
    for k in range(steps):
        reference(tag, p, nk, k * dt, out[k, :4], out[k, 4:])


def sample(trajectory, steps: int, dt: float) -> np.ndarray:
    """``(steps, 8)`` array of ``[eta_d, eta_d_dot]`` at ``t_k = k dt``, for any trajectory."""
    out = np.empty((steps, 8))
    if vars(type(trajectory)).get("TAG", -1) >= 0:  # a built-in kind, matched by exact type
        sample_block(trajectory.TAG, trajectory.block, trajectory.knots, steps, dt, out)
        return out
    for k in range(steps):
        eta_d, rate = trajectory(k * dt)
        out[k, :4] = eta_d
        out[k, 4:] = rate
    return out


class _Packed:
    """A built-in trajectory: a tag, its packed block and its number of knots."""

    TAG = -1
    block: np.ndarray
    knots: int

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        eta_d, rate = np.empty(4), np.empty(4)
        reference(self.TAG, self.block, self.knots, float(t), eta_d, rate)
        return eta_d, rate


def _block(times, poses, *extra) -> np.ndarray:
    block = np.concatenate([times, np.asarray(poses).ravel(), *extra])
    block.setflags(write=False)
    return block


class Waypoints(_Packed):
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
    TAG = WAYPOINTS_TAG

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
        self.block = _block(times, poses)
        self.knots = times.size


class PaperA(_Packed):
    """Scenario A's seabed-scan trajectory (paper §4.1; docs/spec.md §3.1).

    ``x_d``, ``y_d`` are the paper's 0.5 m/s legs, ``psi_d`` its heading steps
    (0, -pi/2, -pi, -pi/2, 0). The printed depth formula is garbled; docs/spec.md's choice is
    ``z_d = 5 - 4 cos(0.1 pi y_d) + 5 sin(0.1 pi x_d)`` (z_d(0) = 9 m), with ``z_d_dot`` by the
    chain rule.

    That choice takes the reference above the sea surface (z_d < 0, down to -4 m at t = 70 s)
    on the leg y_d = 0 between about 61 s and 79 s. ``depth_offset`` (m, default 0 = spec) adds a
    constant to z_d; 5 m keeps the whole path at least 1 m deep (start then at z = 14 m).
    """

    kind = "paper-a"
    TAG = PAPER_A_TAG
    _TIMES = np.array([0.0, 40.0, 60.0, 100.0, 120.0, 160.0])
    _XY = np.array(
        [[0.0, 10.0], [20.0, 10.0], [20.0, 0.0], [0.0, 0.0], [0.0, -10.0], [20.0, -10.0]]
    )
    _PSI = np.array([0.0, -math.pi / 2, -math.pi, -math.pi / 2, 0.0])

    def __init__(self, depth_offset: float = 0.0) -> None:
        self.depth_offset = float(depth_offset)
        self.block = _block(self._TIMES, self._poses(), self._PSI, [self.depth_offset])
        self.knots = self._TIMES.size

    @classmethod
    def _poses(cls) -> np.ndarray:
        poses = np.zeros((cls._TIMES.size, 4))
        poses[:, :2] = cls._XY
        return poses


class PaperB(_Packed):
    """Scenario B's trajectory, this project's design (docs/spec.md §3.2; the paper's is lost).

    Fixed depth and yaw on 0-50 s, fixed height over a sinusoidal seabed sideways on 50-100 s,
    reversed heading at fixed depth on 100-160 s. ``k = 0.1 pi``.
    """

    kind = "paper-b"
    TAG = PAPER_B_TAG
    _TIMES = np.array([0.0, 50.0, 100.0, 160.0])
    _XY = np.array([[0.0, 0.0], [20.0, 0.0], [20.0, 20.0], [0.0, 20.0]])

    def __init__(self) -> None:
        poses = np.zeros((self._TIMES.size, 4))
        poses[:, :2] = self._XY
        self.block = _block(self._TIMES, poses)
        self.knots = self._TIMES.size
