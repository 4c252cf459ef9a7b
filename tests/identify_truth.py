"""Known-truth logs for tests/test_identify*.py: rovtrack's plant driven by a multisine.

The log is simulated by rovtrack (the Python engine playing thruster forces on the true
vehicle, a first-order thruster lag, navigation sensors of the [sensors] presets) and written
as the documented CSV; the identification starts from BASE = the truth with every identified
coefficient x 0.5 (``with_uncertainty(-0.5)``) and W - B, z_g W - z_b B halved.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from rovtrack.identify.excitation import multisine
from rovtrack.identify.player import Ocean, playback
from rovtrack.identify.vehicle_file import vehicle_toml
from rovtrack.vehicle.loader import load_vehicle

LAG = 0.1  # s, the thrusters' first-order lag
#: The noise presets the equation-error estimate is tested with (docs/identify.md says why
#: the DVL's is not among them).
SENSORS = """[sensors.attitude]
preset = "ahrs"
[sensors.rate]
preset = "gyro"
[sensors.depth]
preset = "pressure"
"""
FRACTION = {"bluerov2-heavy": 0.3, "rexrov": 0.8}
#: The DVL preset (0.042 m/s at 5 Hz, 0.005 m/s bias), to add to :data:`SENSORS`.
DVL = '[sensors.velocity]\npreset = "dvl"\n'


def truth_log(name: str, duration: float, seed: int = 0, noise_seed: int = 1, dt=0.01,
              sensors: str = SENSORS):  # fmt: skip
    """(vehicle, SimResult) of a multisine run of preset ``name``."""
    v = load_vehicle(name)
    ex = multisine(v, duration, dt, seed=seed, fraction=FRACTION[name])
    ocean = Ocean(actuators=f"time_constant = {LAG}", sensors=sensors)
    r = playback(v, ex.thrust, "thrust", dt, eta0=[0, 0, 10, 0, 0, 0], ocean=ocean,
                 noise_seed=noise_seed)  # fmt: skip
    return v, r


def csv_text(r, every: int = 1) -> str:
    """The run as the documented CSV log (measured pose and velocity, commanded thrusts)."""
    eta = r.eta_meas if r.eta_meas is not None else r.eta
    nu = r.nu_meas if r.nu_meas is not None else r.nu
    m = r.u.shape[1]
    head = ["t", "x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r",
            *[f"thrust_{j + 1}" for j in range(m)]]  # fmt: skip
    rows = np.column_stack([r.t, eta, nu, r.u])[::every]
    return ",".join(head) + "\n" + "\n".join(",".join(repr(float(x)) for x in row)
                                              for row in rows) + "\n"  # fmt: skip


def base_of(v):
    """The truth with every coefficient x 0.5, W - B and z_g W - z_b B halved."""
    p = v.params.with_uncertainty(-0.5)
    W = p.W
    B = W - 0.5 * (p.W - p.B)
    r_b = list(p.r_b)
    r_b[2] = (p.r_g[2] * W - 0.5 * (p.r_g[2] * p.W - p.r_b[2] * p.B)) / B
    from rovtrack.vehicle.params import Vehicle6Params

    q = Vehicle6Params.create(p.m, p.inertia, p.r_g, r_b, W, B, p.added_mass,
                              p.linear_damping, p.quadratic_damping)  # fmt: skip
    return dataclasses.replace(v, name=f"{v.name}-half", params=q)


def base_file_text(v) -> str:
    b = base_of(v)
    return vehicle_toml(b, b.name, "known-truth BASE: the truth x 0.5", {})


def pwm_dive(duration: float):
    """A bluerov2-heavy multisine dive at 100 Hz whose thrusters get the T200 thrust of the PWM
    sent (16 V), rounded to 1 us as an ESC takes it. Returns (vehicle, SimResult, PWM)."""
    from rovtrack.identify.ardusub import t200_thrust

    v = load_vehicle("bluerov2-heavy")
    dt = 0.01
    ex = multisine(v, duration, dt, seed=2, fraction=0.3)
    grid = np.arange(1100.0, 1901.0)
    curve = t200_thrust(grid, 16.0)
    pwm = np.empty_like(ex.thrust)
    for j in range(pwm.shape[1]):  # the nearest whole PWM outside the dead band
        pwm[:, j] = grid[np.abs(curve[None, :] - ex.thrust[:, j, None]).argmin(axis=1)]
    r = playback(v, t200_thrust(pwm, 16.0), "thrust", dt, eta0=[0, 0, 10, 0, 0, 0])
    return v, r, pwm


def write_tlog(path, duration: float):
    """A MAVLink telemetry log (.tlog: 8-byte big-endian microseconds, then the packet) of
    :func:`pwm_dive` at 50 Hz. Returns (vehicle, SimResult at 100 Hz, PWM)."""
    import struct

    from pymavlink.dialects.v20 import ardupilotmega as mav

    v, r, pwm = pwm_dive(duration)
    link = mav.MAVLink(None, srcSystem=1, srcComponent=1)
    with open(path, "wb") as f:
        for k in range(0, r.t.size, 2):
            ms = round(r.t[k] * 1000)
            e, n = r.eta[k], r.nu[k]
            # NED velocity of the body velocity: the run's own pose rates are those of J(eta)
            R = _rotation(e)
            vned = R @ n[:3]
            msgs = [
                mav.MAVLink_attitude_message(ms, e[3], e[4], e[5], n[3], n[4], n[5]),
                mav.MAVLink_local_position_ned_message(ms, e[0], e[1], e[2], *vned),
                mav.MAVLink_servo_output_raw_message(ms * 1000, 0, *[int(p) for p in pwm[k]]),
            ]
            for m in msgs:
                f.write(struct.pack(">Q", ms * 1000) + m.pack(link))
    return v, r, pwm


#: DataFlash formats as ArduSub 4.x logs them (ArduPilot libraries/AP_Logger/LogStructure.h):
#: name -> (type id, format characters, columns).
DATAFLASH = {
    "ATT": (60, "QccccCCCCB", "TimeUS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw,ErrRP,ErrYaw,AEKF"),
    "IMU": (61, "QBffffffIIfBBHH", "TimeUS,I,GyrX,GyrY,GyrZ,AccX,AccY,AccZ,EG,EA,T,GH,AH,GHz,AHz"),
    "XKF1": (62, "QBccCfffffffccce", "TimeUS,C,Roll,Pitch,Yaw,VN,VE,VD,dPD,PN,PE,PD,GX,GY,GZ,OH"),
    "RCOU": (63, "Q" + "H" * 14, "TimeUS," + ",".join(f"C{j}" for j in range(1, 15))),
}


def write_bin(path, duration: float):
    """A DataFlash log (.bin) of :func:`pwm_dive`, written with ``struct`` in the format
    pymavlink's DFReader reads: each message ``0xA3 0x95``, its type byte, its payload packed
    little-endian by its FMT (type 128: ``BBnNZ`` Type, Length, Name, Format, Columns).
    As on a real vehicle: two IMUs (``I`` = 0, 1) and two EKF cores (``C`` = 0, 1), the
    second of each off by a bias (a reader must take one instance), logged at its own times
    (instance 0 at the even rows of the run, 1 at the odd ones, each at 50 Hz); ``ATT`` at
    the even rows in centidegrees, yaw 0-360°; ``RCOU`` at the odd rows (the grid a reader
    resamples on starts at the latest first message: the odd rows). Returns (vehicle,
    SimResult at 100 Hz, PWM)."""
    import struct

    from pymavlink.DFReader import FORMAT_TO_STRUCT

    v, r, pwm = pwm_dive(duration)

    def packer(fmt):
        return "<" + "".join(FORMAT_TO_STRUCT[c][0] for c in fmt)

    out = bytearray()
    for name, (kind, fmt, cols) in DATAFLASH.items():
        length = 3 + struct.calcsize(packer(fmt))
        fields = (kind, length, name.encode(), fmt.encode(), cols.encode())
        out += bytes([0xA3, 0x95, 128]) + struct.pack("<BB4s16s64s", *fields)

    def put(name, *values):
        kind, fmt, _ = DATAFLASH[name]
        out.extend(bytes([0xA3, 0x95, kind]) + struct.pack(packer(fmt), *values))

    deg = 180.0 / np.pi
    for k in range(r.t.size):  # row k at 10 k ms: even rows instance 0, odd rows instance 1
        us = 100_000_000 + 10_000 * k  # 100 s after boot
        e, n, i = r.eta[k], r.nu[k], k % 2
        roll, pitch = round(e[3] * deg * 100), round(e[4] * deg * 100)
        yaw = round((e[5] * deg % 360.0) * 100) % 36000
        off = 0.5 * i  # the second EKF core's and IMU's bias
        if i == 0:
            put("ATT", us, 0, roll, 0, pitch, 0, yaw, 0, 0, 0)
        vned = _rotation(e) @ n[:3]
        put("XKF1", us, i, roll, pitch, yaw, *(vned + off), 0.0, *(e[:3] + off), 0, 0, 0, 0)
        put("IMU", us, i, *(n[3:] + off / 10), 0.0, 0.0, -9.8, 0, 0, 25.0, 1, 1, 1000, 1000)
        if i == 1:  # the outputs logged between the attitude's samples
            put("RCOU", us, *[int(p) for p in pwm[k]], *[1500] * 6)
    with open(path, "wb") as f:
        f.write(out)
    return v, r, pwm


def _rotation(e):
    from rovtrack.kinematics import rotation_matrix_zyx

    return rotation_matrix_zyx(e[3], e[4], e[5])


def write_bag(path, duration: float):
    """A ROS 2 bag (rosbags' writer) of :func:`pwm_dive` at 50 Hz in ROS's frames (ENU world,
    FLU body, REP 103): ``/odom`` (nav_msgs/msg/Odometry), ``/thrusters``
    (std_msgs/msg/Float64MultiArray, N), ``/thruster_{j}`` (std_msgs/msg/Float64) and
    ``/wrench`` (geometry_msgs/msg/WrenchStamped, body). Returns (vehicle, SimResult, thrust)."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore
    from scipy.spatial.transform import Rotation

    from rovtrack.identify.ros2 import ENU_TO_NED, FLU_TO_FRD

    v, r, _ = pwm_dive(duration)
    store = get_typestore(Stores.LATEST)
    T = store.types
    from rovtrack.identify import ros2

    names = {"odometry": ros2.ODOMETRY, "array": ros2.ARRAY, "scalar": ros2.SCALAR,
             "wrench": ros2.WRENCH}  # fmt: skip
    Vec, Header, Time = (
        T["geometry_msgs/msg/Vector3"],
        T["std_msgs/msg/Header"],
        T["builtin_interfaces/msg/Time"],
    )
    layout = T["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
    m = r.u.shape[1]
    with Writer(path, version=9) as w:
        conns = {
            "odometry": w.add_connection("/odom", names["odometry"], typestore=store),
            "array": w.add_connection("/thrusters", names["array"], typestore=store),
            "wrench": w.add_connection("/wrench", names["wrench"], typestore=store),
        }
        scalar = [w.add_connection(f"/thruster_{j}", names["scalar"], typestore=store)
                  for j in range(m)]  # fmt: skip
        for k in range(0, r.t.size, 2):
            ns = 1_700_000_000_000_000_000 + round(r.t[k] * 1e9)
            header = Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="odom")
            e, n = r.eta[k], r.nu[k]
            R = ENU_TO_NED.T @ _rotation(e) @ FLU_TO_FRD  # body FLU -> world ENU
            x, y, z, qw = Rotation.from_matrix(R).as_quat()
            pos = ENU_TO_NED.T @ e[:3]
            lin, ang = FLU_TO_FRD @ n[:3], FLU_TO_FRD @ n[3:]
            pose = T["geometry_msgs/msg/PoseWithCovariance"](
                pose=T["geometry_msgs/msg/Pose"](
                    position=T["geometry_msgs/msg/Point"](x=pos[0], y=pos[1], z=pos[2]),
                    orientation=T["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=qw)),
                covariance=np.zeros(36))  # fmt: skip
            twist = T["geometry_msgs/msg/TwistWithCovariance"](
                twist=T["geometry_msgs/msg/Twist"](linear=Vec(*lin), angular=Vec(*ang)),
                covariance=np.zeros(36))  # fmt: skip
            odo = T[names["odometry"]](header=header, child_frame_id="base_link", pose=pose,
                                       twist=twist)  # fmt: skip
            tau = r.tau_T[k]
            f, t = FLU_TO_FRD @ tau[:3], FLU_TO_FRD @ tau[3:]
            wrench = T[names["wrench"]](header=header, wrench=T["geometry_msgs/msg/Wrench"](
                force=Vec(*f), torque=Vec(*t)))  # fmt: skip
            array = T[names["array"]](layout=layout, data=np.asarray(r.u[k], dtype=np.float64))
            for key, msg in (("odometry", odo), ("array", array), ("wrench", wrench)):
                w.write(conns[key], ns, store.serialize_cdr(msg, names[key]))
            for j in range(m):
                msg = T[names["scalar"]](data=float(r.u[k, j]))
                w.write(scalar[j], ns, store.serialize_cdr(msg, names["scalar"]))
    return v, r
