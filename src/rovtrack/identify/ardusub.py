"""ArduSub logs: MAVLink telemetry ``.tlog`` and DataFlash ``.bin``, read through pymavlink.

pymavlink is an optional dependency (``pip install 'rovtrack[ardusub]'``); without it, such a
log is a one-line error naming it.

What is read (ArduPilot's frames are already NED and FRD: no conversion):

- ``.tlog`` (MAVLink common messages): ``ATTITUDE`` (roll, pitch, yaw, rad; body rates
  rollspeed, pitchspeed, yawspeed, rad/s), ``LOCAL_POSITION_NED`` (x, y, z, m; vx, vy, vz,
  m/s, NED), ``SERVO_OUTPUT_RAW`` (servo1_raw ... PWM, us);
- ``.bin`` (DataFlash): ``ATT`` (Roll, Pitch, Yaw, degrees), ``IMU`` (GyrX, GyrY, GyrZ,
  rad/s), ``XKF1`` (PN, PE, PD, m; VN, VE, VD, m/s), ``RCOU`` (C1 ... PWM, us). A vehicle with
  several IMUs or EKF cores logs one ``IMU`` per instance ``I`` and one ``XKF1`` per core
  ``C``, each at its own times: only instance 0 and core 0 are read.

Every stream is resampled onto one uniform grid of ``rate`` Hz over the span all streams cover
(linear interpolation; the PWM held, as an ESC holds it). The body velocity is
``[R^T v_NED; p, q, r]``. Thruster ``j`` is servo output ``j`` (ArduSub's default motor
mapping; a vehicle with ``MOT_n_DIRECTION`` reversed needs its log's PWM mirrored). PWM becomes
thrust through :func:`t200_thrust` at the battery voltage ``voltage``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .logs import Log, LogError, check
from .signals import body_velocity

#: Blue Robotics, "T200 Public Performance Data 10-20 V" (September 2019): the largest forward
#: and reverse thrust (kgf) at 1900 us and 1100 us for each supply voltage (V) of the sheet.
T200_VOLTS = (10.0, 12.0, 14.0, 16.0, 18.0, 20.0)
T200_FORWARD_KGF = (2.93, 3.71, 4.53, 5.245, 6.02, 6.72)
T200_REVERSE_KGF = (2.31, 2.92, 3.52, 4.069, 4.59, 5.04)
#: The Basic ESC's dead band around the 1500 us neutral, us (Blue Robotics).
DEADBAND = (1475.0, 1525.0)
G0 = 9.80665


def t200_thrust(pwm, voltage: float) -> np.ndarray:
    """Thrust (N) of a T200 at ``pwm`` (us) from a ``voltage`` V supply.

    A model of Blue Robotics' published bollard data (the same as the project's
    examples/ocean/bluerov2-helix-t200.toml): zero within the ESC's dead band, then thrust
    quadratic in the PWM offset from the band's edge (the propeller law, thrust ~ n|n|, Fossen
    2021 §6.7) up to the sheet's maxima at 1900 / 1100 us, interpolated linearly in voltage
    (10-20 V; outside it an error).
    """
    if not T200_VOLTS[0] <= voltage <= T200_VOLTS[-1]:
        raise ValueError(f"voltage: expected 10 to 20 V (the T200 data), got {voltage}")
    fwd = np.interp(voltage, T200_VOLTS, T200_FORWARD_KGF) * G0
    rev = np.interp(voltage, T200_VOLTS, T200_REVERSE_KGF) * G0
    pwm = np.clip(np.asarray(pwm, dtype=float), 1100.0, 1900.0)
    lo, hi = DEADBAND
    up = np.clip((pwm - hi) / (1900.0 - hi), 0.0, 1.0)
    down = np.clip((lo - pwm) / (lo - 1100.0), 0.0, 1.0)
    return fwd * up**2 - rev * down**2


#: Per format: (attitude, rates, position/velocity, outputs) message types and fields, their
#: scale to SI, and the field naming a message's instance (only instance 0 is read) or None.
TLOG = {
    "attitude": ("ATTITUDE", ("roll", "pitch", "yaw"), 1.0, None),
    "rates": ("ATTITUDE", ("rollspeed", "pitchspeed", "yawspeed"), 1.0, None),
    "position": ("LOCAL_POSITION_NED", ("x", "y", "z"), 1.0, None),
    "velocity": ("LOCAL_POSITION_NED", ("vx", "vy", "vz"), 1.0, None),
    "pwm": ("SERVO_OUTPUT_RAW", tuple(f"servo{j}_raw" for j in range(1, 17)), 1.0, None),
}
BIN = {
    "attitude": ("ATT", ("Roll", "Pitch", "Yaw"), np.pi / 180.0, None),
    "rates": ("IMU", ("GyrX", "GyrY", "GyrZ"), 1.0, "I"),
    "position": ("XKF1", ("PN", "PE", "PD"), 1.0, "C"),
    "velocity": ("XKF1", ("VN", "VE", "VD"), 1.0, "C"),
    "pwm": ("RCOU", tuple(f"C{j}" for j in range(1, 15)), 1.0, None),
}
#: Times closer than this are the same instant (s): a grid time computed in floating point
#: holds the sample logged at it, not the one before.
SAME_TIME = 1e-7


def _time_of(msg, binary: bool) -> float | None:
    if binary:
        return getattr(msg, "TimeUS", None) and msg.TimeUS * 1e-6
    for name, scale in (("time_usec", 1e-6), ("time_boot_ms", 1e-3)):
        value = getattr(msg, name, None)
        if value is not None:
            return value * scale
    return None


def _streams(path: Path, table: dict, binary: bool) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    try:
        from pymavlink import mavutil
    except ImportError:
        raise LogError(str(path), "", "reading ArduSub logs needs pymavlink (pip install "
                       "'rovtrack[ardusub]')") from None  # fmt: skip
    types = sorted({entry[0] for entry in table.values()})
    rows: dict[str, list] = {k: [] for k in table}
    try:
        conn = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
        while True:
            msg = conn.recv_match(type=types, blocking=False)
            if msg is None:
                break
            t = _time_of(msg, binary)
            if t is None:
                continue
            for key, (kind, fields, scale, instance) in table.items():
                if msg.get_type() == kind and (instance is None
                                               or getattr(msg, instance, 0) == 0):  # fmt: skip
                    values = [getattr(msg, f, None) for f in fields]
                    if key == "pwm":
                        values = [v for v in values if v is not None]
                    rows[key].append([t, *[float(v) * scale for v in values]])
    except (OSError, ValueError, KeyError, IndexError) as exc:
        raise LogError(str(path), "", f"cannot be read by pymavlink ({exc})") from None
    out = {}
    for key, (kind, *_) in table.items():
        if len(rows[key]) < 2:
            raise LogError(str(path), kind, "missing: expected this message throughout the log")
        a = np.array(rows[key], dtype=float)
        out[key] = time_ordered(a[:, 0], a[:, 1:])
    return out


def time_ordered(t: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A stream ``(times, values (k, c))`` sorted by time (stable), one row per time stamp
    (the first of duplicates)."""
    order = np.argsort(t, kind="stable")
    t, values = t[order], values[order]
    keep = np.concatenate([[True], np.diff(t) > 0])
    return t[keep], values[keep]


def common_grid(source: str, streams: dict, rate: float) -> np.ndarray:
    """A uniform grid of ``rate`` Hz over the span every stream ``(times, values)`` covers."""
    start = max(s[0][0] for s in streams.values())
    end = min(s[0][-1] for s in streams.values())
    if end - start <= 0:
        raise LogError(source, "", "its messages do not overlap in time")
    return start + np.arange(int(np.floor((end - start) * rate)) + 1) / rate


def resample_on(t: np.ndarray, stream, hold: bool = False) -> np.ndarray:
    """A stream ``(times, values (k, c))`` on the grid ``t``: interpolated linearly, or (``hold``)
    the last sample at or before each grid time."""
    ts, values = stream
    if not hold:
        return np.column_stack([np.interp(t, ts, v) for v in values.T])
    idx = np.clip(np.searchsorted(ts, t + SAME_TIME, side="right") - 1, 0, ts.size - 1)
    return values[idx]


def read_ardusub(path: str | Path, voltage: float, thrusters: int, rate: float = 50.0) -> Log:
    """An ArduSub ``.tlog`` or ``.bin`` as a :class:`~.logs.Log` (module docstring).

    ``thrusters``: how many servo outputs drive thrusters (the vehicle's count, in its order).
    """
    path = Path(path)
    binary = path.suffix.lower() == ".bin"
    streams = _streams(path, BIN if binary else TLOG, binary)
    t = common_grid(str(path), streams, rate)

    def resample(key: str, hold: bool = False) -> np.ndarray:
        return resample_on(t, streams[key], hold)

    attitude = resample("attitude")
    yaw = np.unwrap(streams["attitude"][1][:, 2])  # continuous, from (-pi, pi] (ATT: 0-360°)
    yaw -= 2.0 * np.pi * np.round(yaw[0] / (2.0 * np.pi))
    attitude[:, 2] = np.interp(t, streams["attitude"][0], yaw)
    eta = np.column_stack([resample("position"), attitude])
    nu = body_velocity(eta, np.column_stack([resample("velocity"), np.zeros((t.size, 3))]))
    nu[:, 3:] = resample("rates")
    pwm = resample("pwm", hold=True)
    if pwm.shape[1] < thrusters:
        raise LogError(str(path), "pwm", f"expected {thrusters} servo outputs, got {pwm.shape[1]}")
    try:
        thrust = t200_thrust(pwm[:, :thrusters], voltage)
    except ValueError as exc:
        raise LogError(str(path), "--voltage", str(exc)) from None
    return check(Log(str(path), t - t[0], eta, nu, thrust, None))
