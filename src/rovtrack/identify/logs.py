"""Logs to identify from: a rovtrack run directory or a documented CSV file (docs/identify.md).

A :class:`Log` holds, on the log's own time stamps: the pose ``eta`` (NED, m; ZYX Euler angles,
rad), optionally the body velocity ``nu`` (FRD, m/s, rad/s), and the input: thruster forces
``thrust`` (N, one column per thruster of the vehicle, in its order) and/or a body wrench
``wrench`` (FRD, N and N m). Every reader checks what it reads; a bad log is a
:class:`LogError` naming the file and the problem (exit status 2), never a partial result.

CSV columns (a header row; any other column is ignored):
``t`` (s); ``x, y, z`` (m, NED) and ``phi, theta, psi`` (rad); optionally ``u, v, w`` (m/s)
and ``p, q, r`` (rad/s), body FRD; the input ``thrust_1 ... thrust_m`` (N) or
``tau_X, tau_Y, tau_Z, tau_K, tau_M, tau_N`` (N, N m, body FRD).

A run directory (``rovtrack run``): the measured ``eta_meas_*``, ``nu_meas_*`` when the run
had ``[sensors]`` (what a vehicle's navigation gives), else the true ``eta_*``, ``nu_*``; the
applied thrusts ``u_j`` and the wrench ``tau_T + tau_d``.

Inputs are held over each sample: the wrench or thrust of row ``k`` acts over
``[t_k, t_k+1)`` (a command's zero-order hold; rovtrack logs ``tau_T`` as the mean over the
step that starts at ``t_k``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..axes import AXES_6DOF, VELOCITY_AXES_6DOF
from ..errors import ScenarioError

POSE = AXES_6DOF
VELOCITY = VELOCITY_AXES_6DOF
WRENCH = ("tau_X", "tau_Y", "tau_Z", "tau_K", "tau_M", "tau_N")
#: A time step more than this many times the median step is a gap.
GAP_FACTOR = 5.0
#: The shortest log accepted, s.
MIN_DURATION = 10.0


class LogError(ScenarioError):
    """A log that cannot be identified from: names the file, the column or row, the problem."""


@dataclass
class Log:
    """One log (see the module docstring); arrays (n, ...) on the time stamps ``t`` (s)."""

    source: str
    t: np.ndarray
    eta: np.ndarray
    nu: np.ndarray | None
    thrust: np.ndarray | None
    wrench: np.ndarray | None

    @property
    def dt(self) -> float:
        return float(np.median(np.diff(self.t)))

    def part(self, rows: slice) -> Log:
        """The rows ``rows`` of this log."""

        def cut(a):
            return None if a is None else a[rows]

        return Log(self.source, self.t[rows], self.eta[rows], cut(self.nu), cut(self.thrust),
                   cut(self.wrench))  # fmt: skip


def check(log: Log) -> Log:
    """Reject non-finite values, non-monotone or repeated times, gaps and short logs."""
    src = log.source
    named = {"t": log.t[:, None], "pose": log.eta}
    for key, a in (("velocity", log.nu), ("thrust", log.thrust), ("wrench", log.wrench)):
        if a is not None:
            named[key] = a
    for key, a in named.items():
        bad = ~np.isfinite(a)
        if bad.any():
            row = int(np.argwhere(bad)[0][0])
            raise LogError(src, f"row {row}", f"{key} is NaN or infinite (t = {log.t[row]!r})")
    step = np.diff(log.t)
    if step.size == 0:
        raise LogError(src, "", "expected at least two rows")
    if np.any(step <= 0):
        row = int(np.argmax(step <= 0)) + 1
        what = "repeated" if step[row - 1] == 0 else "going back"
        raise LogError(src, f"row {row}", f"time {what} (t = {log.t[row]!r} after "
                       f"{log.t[row - 1]!r}): expected strictly increasing times")  # fmt: skip
    median = float(np.median(step))
    if np.any(step > GAP_FACTOR * median):
        row = int(np.argmax(step > GAP_FACTOR * median)) + 1
        raise LogError(src, f"row {row}", f"a gap of {step[row - 1]:.3g} s at t = "
                       f"{log.t[row - 1]:.6g} s (the median step is {median:.3g} s)")  # fmt: skip
    if np.ptp(step) > 1e-6 * median + 1e-9:
        raise LogError(src, "t", f"expected a uniform sampling (steps from {step.min():.6g} "
                       f"to {step.max():.6g} s); resample the log first")  # fmt: skip
    if log.t[-1] - log.t[0] < MIN_DURATION:
        raise LogError(src, "", f"too short: {log.t[-1] - log.t[0]:.3g} s (expected at least "
                       f"{MIN_DURATION:g} s)")  # fmt: skip
    if log.thrust is None and log.wrench is None:
        raise LogError(src, "", "no input: expected thrust_1..thrust_m or tau_X..tau_N columns")
    return log


def read_csv(path: Path) -> Log:
    """A CSV log (module docstring)."""
    import pandas as pd

    src = str(path)
    try:
        frame = pd.read_csv(path)
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise LogError(src, "", f"cannot be read as CSV ({str(exc).splitlines()[0]})") from None
    cols = set(frame.columns)
    missing = [c for c in ("t", *POSE) if c not in cols]
    if missing:
        raise LogError(src, "", f"missing columns {', '.join(missing)} (expected t, "
                       f"{', '.join(POSE)}; docs/identify.md)")  # fmt: skip

    def numbers(names):
        try:
            return frame[list(names)].to_numpy(dtype=float)
        except ValueError:
            raise LogError(src, ", ".join(names), "expected numbers") from None

    thrusters = sorted(
        (c for c in cols if c.startswith("thrust_") and c[7:].isdigit()), key=lambda c: int(c[7:])
    )
    if thrusters and [int(c[7:]) for c in thrusters] != list(range(1, len(thrusters) + 1)):
        raise LogError(src, "thrust_*", "expected thrust_1 ... thrust_m with no number missing")
    partial = [c for c in (*VELOCITY, *WRENCH) if c in cols]
    for group in (VELOCITY, WRENCH):
        got = [c for c in group if c in partial]
        if got and len(got) != len(group):
            raise LogError(src, "", f"expected all of {', '.join(group)} or none, got "
                           f"{', '.join(got)}")  # fmt: skip
    return check(
        Log(
            src,
            numbers(["t"])[:, 0],
            numbers(POSE),
            numbers(VELOCITY) if "u" in cols else None,
            numbers(thrusters) if thrusters else None,
            numbers(WRENCH) if "tau_X" in cols else None,
        )
    )


def read_run_dir(path: Path) -> Log:
    """A rovtrack run directory (module docstring); 6-DoF runs only."""
    from ..store.storage import read_run

    src = str(path)
    try:
        result, _ = read_run(path)
    except Exception as exc:  # RunDirectoryError and what pandas raises on a foreign file
        raise LogError(src, "", str(exc)) from None
    if result.eta.shape[1] != 6:
        raise LogError(src, "", "a 4-DoF run: identification needs a 6-DoF vehicle's log")
    eta = result.eta_meas if result.eta_meas is not None else result.eta
    nu = result.nu_meas if result.nu_meas is not None else result.nu
    wrench = result.tau_T + result.tau_d
    return check(Log(src, result.t, eta, nu, result.u, wrench))


def read_log(path: str | Path, thrusters: int = 8, voltage: float = 16.0, topics=None) -> Log:
    """A run directory, a ``.csv`` file, an ArduSub ``.tlog`` / ``.bin`` (:mod:`.ardusub`:
    ``thrusters`` servo outputs, T200 thrust at ``voltage`` V) or a ROS 2 bag directory
    (:mod:`.ros2`: ``topics``, a :class:`~.ros2.Topics`; default ``/odom`` and no input)."""
    path = Path(path)
    if not path.exists():
        raise LogError(str(path), "", "no such file or directory")
    if path.is_dir():
        from .ros2 import Topics, is_bag, read_bag

        if is_bag(path):
            return read_bag(path, topics or Topics(), thrusters)
        return read_run_dir(path)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        return read_csv(path)
    if suffix in (".tlog", ".bin"):
        from .ardusub import read_ardusub

        return read_ardusub(path, voltage, thrusters)
    raise LogError(str(path), "", "unknown log format (expected a run directory, a .csv, an "
                   "ArduSub .tlog or .bin, a ROS 2 bag directory)")  # fmt: skip
