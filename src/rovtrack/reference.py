"""Desired trajectories ``eta_d(t)`` and their rates ``eta_d_dot(t)`` (inertial, docs/spec.md §3).

Every trajectory is a callable ``traj(t) -> (eta_d, eta_d_dot)`` with arrays of shape (4,),
``[x, y, z, psi]`` (the paper's controlled axes; roll and pitch references 0), or (6,),
``[x, y, z, phi, theta, psi]`` (a 6-DoF reference): m and rad, rates in m/s and rad/s.

The built-in kinds are one law, :func:`reference`, on a packed block (knot times, knot poses
and, for paper-a, the legs' headings and the depth offset). It writes the 6-DoF pose, its rate
and its acceleration. A reference does not depend on the state, so the engines sample it once
per run at every ``t_k = k dt`` into rows of :data:`ROW` (:func:`sample_block`); user-written
trajectories are sampled by calling them (their acceleration is taken as 0).
"""

from __future__ import annotations

import math
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np

from ._jit import law
from ._shapes import Block
from .kinds import TRAJECTORIES
from .trajectories import CIRCLE_TAG, HELIX_TAG, LAWNMOWER_TAG, pack, path_reference, turn_arc

WAYPOINTS_TAG = TRAJECTORIES.tag("waypoints")
PAPER_A_TAG = TRAJECTORIES.tag("paper-a")
PAPER_B_TAG = TRAJECTORIES.tag("paper-b")
#: Components of a 6-DoF pose (x, y, z, phi, theta, psi).
POSE = 6
#: A sampled reference row, what the controllers read at step k: ``eta_d``, ``eta_d_dot`` and
#: ``eta_d_ddot``, each over the 6-DoF pose (m, rad; per s; per s^2).
ROW = Block("R_", ("pose", POSE), ("rate", POSE), ("accel", POSE))
R_POSE, R_RATE, R_ACCEL = ROW.offsets
ROW_WIDTH = ROW.size
#: Where the paper's controlled components ``x, y, z, psi`` sit in a 6-DoF pose.
CONTROLLED = (0, 1, 2, 5)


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
def reference(tag, p, nk, t, eta_d, rate, accel, paths):
    """``eta_d(t)``, ``eta_d_dot(t)``, ``eta_d_ddot(t)`` (6-DoF poses) of the packed
    trajectory ``p`` into ``eta_d``, ``rate``, ``accel``.

    ``paths``: ``None`` or ``True``, a marker (docs/engine.md, "Compilation"): ``None``
    promises that ``tag`` is not a parametric path, so their laws are not compiled
    (:func:`paths_marker` gives it for a tag).

    Waypoints: linear between knots (the segment's slope as the rate, zero acceleration), the
    first pose held before the first knot and the last after the last, with zero rate. Paper-a
    and paper-b (docs/spec.md §3.1, §3.2) take x_d, y_d from their knots and compute z_d, psi_d
    here (the acceleration of z_d by the chain rule, within a leg). Circle, helix and
    lawnmower: the parametric paths of ``rovtrack.trajectories`` (docs/spec.md §3.3).
    """
    if paths is not None and (tag == CIRCLE_TAG or tag == HELIX_TAG or tag == LAWNMOWER_TAG):
        path_reference(tag, p, t, eta_d, rate, accel)
        return
    o = nk  # the poses follow the times
    i = _segment(p, nk, t)
    for c in range(POSE):
        accel[c] = 0.0
    if i < 0 or i >= nk - 1:
        last = 0 if i < 0 else nk - 1
        for c in range(POSE):
            eta_d[c] = p[o + POSE * last + c]
            rate[c] = 0.0
    else:
        span = p[i + 1] - p[i]
        for c in range(POSE):
            slope = (p[o + POSE * (i + 1) + c] - p[o + POSE * i + c]) / span
            eta_d[c] = p[o + POSE * i + c] + slope * (t - p[i])
            rate[c] = slope
    if tag == PAPER_A_TAG:
        # z_d = 5 - 4 cos(k y_d) + 5 sin(k x_d) (+ offset), psi_d per leg (docs/spec.md §3.1)
        x, y = eta_d[0], eta_d[1]
        xd, yd = rate[0], rate[1]
        k = 0.1 * math.pi
        legs = o + POSE * nk
        depth_offset = p[legs + nk - 1]
        eta_d[2] = (5.0 - 4.0 * math.cos(k * y) + 5.0 * math.sin(k * x)) + depth_offset
        rate[2] = 4.0 * k * math.sin(k * y) * yd + 5.0 * k * math.cos(k * x) * xd
        accel[2] = k * k * (4.0 * math.cos(k * y) * yd * yd - 5.0 * math.sin(k * x) * xd * xd)
        j = min(max(i, 0), nk - 2)
        eta_d[5] = p[legs + j]
        rate[5] = 0.0
    elif tag == PAPER_B_TAG:
        # fixed depth, then fixed height over a sinusoidal seabed, then reversed (spec §3.2)
        k = 0.1 * math.pi
        eta_d[2] = 10.0
        rate[2] = 0.0
        if 50.0 <= t < 100.0:
            eta_d[2] = 10.0 + 2.0 * math.sin(k * eta_d[1])
            rate[2] = 2.0 * k * math.cos(k * eta_d[1]) * rate[1]
            accel[2] = -2.0 * k * k * math.sin(k * eta_d[1]) * rate[1] * rate[1]
        eta_d[5] = math.pi if t >= 100.0 else 0.0
        rate[5] = 0.0
    elif tag != WAYPOINTS_TAG:
        raise ValueError("unknown trajectory tag")


_PATH_TAGS = (CIRCLE_TAG, HELIX_TAG, LAWNMOWER_TAG)


def paths_marker(tag: int) -> bool | None:
    """The ``paths`` marker of :func:`reference` for trajectory kind ``tag``."""
    return True if tag in _PATH_TAGS else None


@law
def sample_block(tag, p, nk, steps, dt, out, paths):
    """Sample :func:`reference` at ``t_k = k dt`` into rows of :data:`ROW` (``paths``: its
    marker)."""
    for k in range(steps):
        row = out[k]
        reference(
            tag,
            p,
            nk,
            k * dt,
            row[R_POSE : R_POSE + POSE],
            row[R_RATE : R_RATE + POSE],
            row[R_ACCEL : R_ACCEL + POSE],
            paths,
        )


def sample(trajectory, steps: int, dt: float) -> np.ndarray:
    """``(steps, ROW_WIDTH)`` rows of :data:`ROW` at ``t_k = k dt``, for any trajectory.

    A user's trajectory returning 4-vectors fills the controlled components ``x, y, z, psi``
    (roll and pitch 0); its acceleration is taken as 0.
    """
    out = np.zeros((steps, ROW_WIDTH))
    if vars(type(trajectory)).get("TAG", -1) >= 0:  # a built-in kind, matched by exact type
        tag = trajectory.TAG
        sample_block(tag, trajectory.block, trajectory.knots, steps, dt, out, paths_marker(tag))
        return out
    for k in range(steps):
        eta_d, rate = (np.asarray(a, dtype=float) for a in trajectory(k * dt))
        if eta_d.shape != rate.shape or eta_d.shape not in ((4,), (POSE,)):
            raise ValueError(
                f"trajectory {trajectory!r} returned a pose of shape {eta_d.shape} and a rate "
                f"of shape {rate.shape}; expected (4,) [x, y, z, psi] or (6,) "
                "[x, y, z, phi, theta, psi] each"
            )
        columns = pose_columns(eta_d.size)
        out[k, R_POSE + columns] = eta_d
        out[k, R_RATE + columns] = rate
    return out


#: Where the ``c`` components of a ``c``-DoF vector sit in a 6-DoF pose: 4, the controlled
#: ``x, y, z, psi``; 6, all of them.
_POSE_COLUMNS = {4: np.array(CONTROLLED), POSE: np.arange(POSE)}


def pose_columns(c: int) -> np.ndarray:
    """The columns of a 6-DoF pose that a ``c``-DoF vector (4 or 6) fills."""
    return _POSE_COLUMNS[c]


class _Packed:
    """A built-in trajectory: a tag, its packed block and its number of knots.

    ``dof``: 4 when it references only ``x, y, z, psi`` (called, it returns 4-vectors), 6 when
    it also references roll and pitch (6-vectors).
    """

    TAG = -1
    block: np.ndarray
    knots: int
    dof = 4

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        eta_d, rate = self.at(t)[:2]
        if self.dof == 4:
            return eta_d[list(CONTROLLED)], rate[list(CONTROLLED)]
        return eta_d, rate

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The 6-DoF ``eta_d``, ``eta_d_dot`` and ``eta_d_ddot`` at ``t`` (s)."""
        eta_d, rate, accel = np.empty(POSE), np.empty(POSE), np.empty(POSE)
        tag = self.TAG
        reference(tag, self.block, self.knots, float(t), eta_d, rate, accel, paths_marker(tag))
        return eta_d, rate, accel


def _six(poses: np.ndarray) -> np.ndarray:
    """Poses of 4 (``x, y, z, psi``) or 6 components as 6-DoF poses (roll, pitch 0)."""
    if poses.shape[1] == POSE:
        return poses
    six = np.zeros((poses.shape[0], POSE))
    six[:, list(CONTROLLED)] = poses
    return six


def _block(times, poses, *extra) -> np.ndarray:
    block = np.concatenate([times, _six(np.asarray(poses, dtype=float)).ravel(), *extra])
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
    poses : poses ``[x, y, z, psi]`` (m, rad), shape (m, 4), or ``[x, y, z, phi, theta, psi]``,
        shape (m, 6) (a 6-DoF reference).
    """

    kind = "waypoints"
    TAG = WAYPOINTS_TAG

    def __init__(self, times: np.ndarray, poses: np.ndarray) -> None:
        times = np.asarray(times, dtype=float)
        poses = np.asarray(poses, dtype=float)
        if times.ndim != 1 or times.size < 1:
            raise ValueError("waypoint times must be a non-empty 1-D sequence")
        if poses.shape not in ((times.size, 4), (times.size, POSE)):
            raise ValueError(
                f"expected {times.size} poses of 4 or 6 numbers, got shape {poses.shape}"
            )
        if np.any(np.diff(times) <= 0):
            raise ValueError("waypoint times must be strictly increasing")
        self.times = times
        self.poses = poses
        self.dof = poses.shape[1]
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


class _Path(_Packed):
    """A parametric path (``rovtrack.trajectories``; docs/spec.md §3.3): a :data:`PATH` block.

    Every kind takes ``start`` (x, y, z of the start point, m) and ``speed`` (cruise speed along
    the horizontal path, m/s, > 0), and the keywords of :data:`COMMON`: ``course`` (direction
    of travel at the start, rad), ``turn`` (``"right"``: heading increasing, clockwise seen
    from above; ``"left"``), ``heading`` (``"path"``: along the horizontal tangent; or a fixed
    heading, rad), ``ramp`` (s, > 0: the smooth speed ramp from rest), ``phi``, ``theta`` (roll
    and pitch references, rad; either given, the reference is 6-DoF).
    """

    COMMON: ClassVar[dict] = {"course": 0.0, "turn": "right", "heading": "path", "ramp": 10.0}
    knots = 0

    def _pack(self, start, speed, options, length, **kind) -> None:
        unknown = set(options) - {*self.COMMON, "phi", "theta"}
        if unknown:
            raise TypeError(f"unknown options {sorted(unknown)}")
        o = {**self.COMMON, "phi": None, "theta": None, **options}
        if o["turn"] not in ("right", "left"):
            raise ValueError(f"turn must be 'right' or 'left', not {o['turn']!r}")
        if not (speed > 0 and o["ramp"] > 0):
            raise ValueError(f"expected speed > 0 and ramp > 0, got {speed!r}, {o['ramp']!r}")
        if length < speed * o["ramp"]:
            raise ValueError(
                f"the path ({length:g} m) is shorter than its two speed ramps "
                f"({speed * o['ramp']:g} m)"
            )
        fixed = not (isinstance(o["heading"], str) and o["heading"] == "path")
        self.dof = 4 if o["phi"] is None and o["theta"] is None else POSE
        self.block = pack(
            start=start,
            course=o["course"],
            turn=1.0 if o["turn"] == "right" else -1.0,
            speed=speed,
            ramp=o["ramp"],
            length=length,
            fixed=1.0 if fixed else 0.0,
            heading=float(o["heading"]) if fixed else 0.0,
            phi=o["phi"] or 0.0,
            theta=o["theta"] or 0.0,
            **kind,
        )


class Circle(_Path):
    """A horizontal circle of ``radius`` (m > 0) at the start depth, endless."""

    kind = "circle"
    TAG = CIRCLE_TAG

    def __init__(self, start, radius, speed, **options) -> None:
        if not radius > 0:
            raise ValueError(f"expected radius > 0, got {radius!r}")
        self._pack(start, speed, options, math.inf, radius=radius)


class Helix(_Path):
    """A helix of ``radius`` (m > 0) descending ``pitch`` (m, < 0 climbs) per turn from the
    start depth; endless, or ending at rest at ``depth_end`` (m)."""

    kind = "helix"
    TAG = HELIX_TAG

    def __init__(self, start, radius, speed, pitch, depth_end=None, **options) -> None:
        if not radius > 0:
            raise ValueError(f"expected radius > 0, got {radius!r}")
        climb = pitch / (2.0 * math.pi * radius)
        length = math.inf
        if depth_end is not None:
            length = (depth_end - start[2]) / climb if climb != 0 else -1.0
            if not length > 0:
                raise ValueError(
                    f"depth_end {depth_end!r} m is not reached from {start[2]!r} m with a "
                    f"pitch of {pitch!r} m per turn"
                )
        self._pack(start, speed, options, length, radius=radius, climb=climb)


class Lawnmower(_Path):
    """``legs`` straight legs of ``leg`` (m), ``spacing`` (m) apart, joined by turns that
    alternate side (the first to ``turn``) and blend their curvature in over ``blend`` (0 to
    0.5) of their arc; at the start depth, ending at rest at the end of the last leg."""

    kind = "lawnmower"
    TAG = LAWNMOWER_TAG

    def __init__(self, start, leg, spacing, legs, speed, blend=0.25, **options) -> None:
        if not (leg > 0 and spacing > 0 and int(legs) == legs and legs >= 1):
            raise ValueError(
                f"expected leg, spacing > 0 and legs >= 1, got {leg}, {spacing}, {legs}"
            )
        if not 0 < blend <= 0.5:
            raise ValueError(f"expected 0 < blend <= 0.5, got {blend!r}")
        arc = turn_arc(spacing, blend)
        length = legs * leg + (legs - 1) * arc
        kind = {"leg": leg, "spacing": spacing, "legs": legs, "blend": blend, "arc": arc}
        self._pack(start, speed, options, length, **kind)
