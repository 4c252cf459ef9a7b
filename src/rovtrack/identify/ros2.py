"""ROS 2 bags: odometry and thruster commands or a body wrench, read through ``rosbags``.

``rosbags`` (pure Python; https://ternaris.gitlab.io/rosbags/) is an optional dependency
(``pip install 'rovtrack[ros2]'``); without it, a bag is a one-line error naming it. A bag is a
rosbag2 directory (its ``metadata.yaml`` and its ``.db3`` or ``.mcap`` storage).

What is read (:class:`Topics` names the topics):

- ``nav_msgs/msg/Odometry``: ``pose.pose`` (position; orientation quaternion) and
  ``twist.twist`` (linear and angular velocity in the child frame, the body's: REP 105);
- the input: ``std_msgs/msg/Float64MultiArray`` (``data``: one thrust per thruster, N, in the
  vehicle's order), or one ``std_msgs/msg/Float64`` topic per thruster (a topic name with
  ``{j}``, ``j`` = 0 ... m-1), or ``geometry_msgs/msg/WrenchStamped`` (force, N; torque, N m;
  in the body frame).

Frames. ROS's convention (REP 103) is ENU for the world (x east, y north, z up) and FLU for
the body (x forward, y left, z up); rovtrack's is NED and FRD (Fossen 2021 §2.1). With
``frames = "enu"`` (the default) every quantity is converted:

- position ``p_NED = (y, x, -z)_ENU``;
- body vectors (velocities, rates, force, torque) ``(x, -y, -z)_FLU``;
- attitude ``R_NED<-FRD = A R_ENU<-FLU B`` with ``A = [[0,1,0],[1,0,0],[0,0,-1]]`` (ENU to
  NED) and ``B = diag(1, -1, -1)`` (FRD to FLU), then ZYX Euler angles (so a heading of
  ``yaw_ENU`` becomes ``psi = pi/2 - yaw_ENU``);
- thrusts are scalars along each thruster's axis: not converted.

``frames = "ned"``: the bag is already NED/FRD (e.g. the ``*_ned`` frames of marine
simulators): nothing is converted.

Times are the bag's record times of the messages (one clock for every stream; a
``Float64`` has no header). The streams are resampled onto one uniform grid of ``rate`` Hz
over the span they all cover, as the ArduSub reader does (:func:`.ardusub.resample_on`): the
pose and velocity interpolated linearly, the commands held.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .ardusub import common_grid, resample_on, time_ordered
from .logs import Log, LogError, check

#: ENU (x east, y north, z up) to NED coordinates.
ENU_TO_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
#: FLU (x forward, y left, z up) to FRD coordinates (its own inverse).
FLU_TO_FRD = np.diag([1.0, -1.0, -1.0])
ODOMETRY = "nav_msgs/msg/Odometry"
ARRAY = "std_msgs/msg/Float64MultiArray"
SCALAR = "std_msgs/msg/Float64"
WRENCH = "geometry_msgs/msg/WrenchStamped"


@dataclass(frozen=True)
class Topics:
    """The topics of a bag to identify from (module docstring). ``thrust``: a
    ``Float64MultiArray`` topic, or a name with ``{j}`` for one ``Float64`` topic per thruster;
    ``wrench``: a ``WrenchStamped`` topic (one of the two); ``frames``: ``"enu"`` or ``"ned"``."""

    odometry: str = "/odom"
    thrust: str | None = None
    wrench: str | None = None
    frames: str = "enu"


def is_bag(path: Path) -> bool:
    """Whether ``path`` is a rosbag2 directory."""
    return path.is_dir() and (path / "metadata.yaml").is_file()


def pose_ned(position: np.ndarray, quaternion: np.ndarray, frames: str) -> np.ndarray:
    """``eta`` (n, 6: NED m, ZYX Euler rad, yaw continuous) of positions (n, 3) and quaternions
    (n, 4: x, y, z, w, ROS's order) in ``frames`` (module docstring)."""
    from scipy.spatial.transform import Rotation

    R = Rotation.from_quat(quaternion).as_matrix()
    if frames == "enu":
        position = position @ ENU_TO_NED.T
        R = ENU_TO_NED @ R @ FLU_TO_FRD
    euler = Rotation.from_matrix(R).as_euler("ZYX")[:, ::-1]
    euler[:, 2] = np.unwrap(euler[:, 2])
    return np.column_stack([position, euler])


def body_frd(vectors: np.ndarray, frames: str) -> np.ndarray:
    """Body vectors (n, 3) in FRD (from FLU when ``frames`` is ``"enu"``)."""
    return vectors @ FLU_TO_FRD if frames == "enu" else vectors


def _messages(path: Path, topics: Topics, thrusters: int) -> dict[str, list]:
    """topic -> [(record time ns, message), ...] of every topic :class:`Topics` names."""
    try:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise LogError(str(path), "", "reading ROS 2 bags needs rosbags (pip install "
                       "'rovtrack[ros2]')") from None  # fmt: skip
    wanted = [(topics.odometry, ODOMETRY)]
    if topics.wrench is not None:
        wanted.append((topics.wrench, WRENCH))
    elif topics.thrust is not None and "{j}" in topics.thrust:
        wanted += [(topics.thrust.format(j=j), SCALAR) for j in range(thrusters)]
    elif topics.thrust is not None:
        wanted.append((topics.thrust, ARRAY))
    else:
        raise LogError(str(path), "", "no input topic: give --thrust-topic or --wrench-topic")
    out: dict[str, list] = {name: [] for name, _ in wanted}
    try:
        with AnyReader([path], default_typestore=get_typestore(Stores.LATEST)) as reader:
            found = {c.topic: c for c in reader.connections}
            for name, kind in wanted:
                if name not in found:
                    have = ", ".join(sorted(found)) or "none"
                    raise LogError(str(path), name, f"no such topic in the bag (its topics: "
                                   f"{have})")  # fmt: skip
                if found[name].msgtype != kind:
                    raise LogError(str(path), name, f"expected {kind}, got {found[name].msgtype}")
            conns = [found[name] for name in out]
            for conn, stamp, raw in reader.messages(connections=conns):
                out[conn.topic].append((stamp, reader.deserialize(raw, conn.msgtype)))
    except LogError:
        raise
    except Exception as exc:  # rosbags' reader and deserializer errors
        raise LogError(str(path), "", f"cannot be read by rosbags ({exc})") from None
    for name, rows in out.items():
        if len(rows) < 2:
            raise LogError(str(path), name, "expected messages throughout the bag")
    return out


def _stream(rows, values, origin: int) -> tuple[np.ndarray, np.ndarray]:
    """(times s after ``origin`` ns, values (k, c)) sorted, one row per time (the difference
    taken in integer nanoseconds: an epoch's seconds in a float lose the microseconds)."""
    t = np.array([(r[0] - origin) * 1e-9 for r in rows])
    return time_ordered(t, np.array([values(r[1]) for r in rows], dtype=float))


def read_bag(path: str | Path, topics: Topics, thrusters: int, rate: float = 50.0) -> Log:
    """A ROS 2 bag as a :class:`~.logs.Log` (module docstring); ``thrusters``: the vehicle's
    thruster count (the length a thrust command must have)."""
    path = Path(path)
    if topics.frames not in ("enu", "ned"):
        raise LogError(str(path), "--ros-frames", f"expected enu or ned, got {topics.frames!r}")
    msgs = _messages(path, topics, thrusters)
    origin = min(rows[0][0] for rows in msgs.values())

    def odometry(m):
        p, q = m.pose.pose.position, m.pose.pose.orientation
        lin, ang = m.twist.twist.linear, m.twist.twist.angular
        return [p.x, p.y, p.z, q.x, q.y, q.z, q.w, lin.x, lin.y, lin.z, ang.x, ang.y, ang.z]

    times, odo = _stream(msgs[topics.odometry], odometry, origin)
    for k in range(1, odo.shape[0]):  # q and -q are one attitude: keep them continuous
        if odo[k, 3:7] @ odo[k - 1, 3:7] < 0.0:
            odo[k, 3:7] *= -1.0
    streams = {"odometry": (times, odo)}
    if topics.wrench is not None:
        streams["wrench"] = _stream(msgs[topics.wrench], lambda m: [
            m.wrench.force.x, m.wrench.force.y, m.wrench.force.z,
            m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z], origin)  # fmt: skip
    elif "{j}" in topics.thrust:
        for j in range(thrusters):
            streams[f"thrust {j}"] = _stream(msgs[topics.thrust.format(j=j)], lambda m: [m.data],
                                             origin)  # fmt: skip
    else:
        sizes = {len(m.data) for _, m in msgs[topics.thrust]}
        if sizes != {thrusters}:
            raise LogError(str(path), topics.thrust, f"expected {thrusters} thrusts per message "
                           f"(the vehicle's), got {sorted(sizes)}")  # fmt: skip
        streams["thrust"] = _stream(msgs[topics.thrust], lambda m: list(m.data), origin)
    t = common_grid(str(path), streams, rate)
    odo = resample_on(t, streams["odometry"])
    q = odo[:, 3:7] / np.linalg.norm(odo[:, 3:7], axis=1, keepdims=True)
    eta = pose_ned(odo[:, :3], q, topics.frames)
    nu = np.column_stack([body_frd(odo[:, 7:10], topics.frames),
                          body_frd(odo[:, 10:13], topics.frames)])  # fmt: skip
    thrust = wrench = None
    if topics.wrench is not None:
        w = resample_on(t, streams["wrench"], hold=True)
        wrench = np.column_stack([body_frd(w[:, :3], topics.frames),
                                  body_frd(w[:, 3:], topics.frames)])  # fmt: skip
    elif "{j}" in topics.thrust:
        thrust = np.column_stack(
            [resample_on(t, streams[f"thrust {j}"], hold=True) for j in range(thrusters)]
        )
    else:
        thrust = resample_on(t, streams["thrust"], hold=True)
    return check(Log(str(path), t - t[0], eta, nu, thrust, wrench))
