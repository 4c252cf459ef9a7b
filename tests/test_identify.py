"""rovtrack identify / excite: known-truth recovery, the files it writes, bad logs.

The known truth: a 120 s log simulated by rovtrack from ``bluerov2-heavy`` (a multisine per
DoF played as thruster forces, a 0.1 s thruster lag, the ``ahrs``, ``gyro`` and ``pressure``
noise presets), written as the documented CSV at 100 Hz, identified from BASE = the truth with
every coefficient x 0.5 (tests/identify_truth.py).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from rovtrack.cli import app
from rovtrack.identify.model import value_of
from rovtrack.vehicle.loader import load_vehicle

sys.path.insert(0, str(Path(__file__).parent))
from identify_truth import LAG, base_file_text, csv_text, truth_log

#: Parameters the multisine excites clearly on the BlueROV2 Heavy (each identifiable).
EXCITED = (
    "M_A[0]", "M_A[1]", "M_A[2]", "M_A[5]",
    "linear_damping[0]", "linear_damping[2]",
    "quadratic_damping[0]", "quadratic_damping[1]", "quadratic_damping[2]",
    "quadratic_damping[5]", "W_minus_B", "BG_z",
)  # fmt: skip


@pytest.fixture(scope="module")
def known(tmp_path_factory):
    """(truth vehicle, CSV log, BASE file, output dir, CLI result) of one identification."""
    tmp = tmp_path_factory.mktemp("identify")
    v, r = truth_log("bluerov2-heavy", 120.0)
    log = tmp / "dive.csv"
    log.write_text(csv_text(r), encoding="utf-8")
    base = tmp / "base.toml"
    base.write_text(base_file_text(v), encoding="utf-8")
    out = tmp / "id"
    args = ["identify", str(log), "--vehicle", str(base), "--out", str(out),
            "--input", "thrust", "--thruster-lag", str(LAG)]  # fmt: skip
    result = CliRunner().invoke(app, args)
    return v, log, base, out, result


def test_known_truth_excited_parameters_within_ten_percent(known):
    v, _, _, out, result = known
    assert result.exit_code == 0, result.output
    table = json.loads((out / "identify.json").read_text())["parameters"]
    for name in EXCITED:
        assert table[name]["identifiable"], (name, table[name]["reason"])
    for name, entry in table.items():
        lo, hi = entry["interval95"] or (None, None)
        if not entry["identifiable"] or (hi - lo) / 2 > 0.1 * abs(entry["estimate"]):
            continue  # weakly excited: a wide interval says so
        truth = value_of(v.params, name)
        assert abs(entry["estimate"] / truth - 1.0) < 0.10, (name, entry["estimate"], truth)


def test_known_truth_intervals_mostly_hold(known):
    """On this one log: at least 3 in 4 of the identified parameters' 95 % intervals hold the
    truth (17 of 17 when measured; the coverage over 50 logs: test_identify_coverage.py)."""
    v, _, _, out, _ = known
    table = json.loads((out / "identify.json").read_text())["parameters"]
    held = [
        e["interval95"][0] <= value_of(v.params, n) <= e["interval95"][1]
        for n, e in table.items()
        if e["identifiable"]
    ]
    assert len(held) >= 12 and sum(held) >= 0.75 * len(held), held


def test_parameters_zero_in_truth_are_not_invented(known):
    """Y_v, K_p, N_r are 0 in the truth: reported not identifiable (kept at BASE's 0) or
    estimated as (nearly) nothing."""
    _v, _, _, out, _ = known
    table = json.loads((out / "identify.json").read_text())["parameters"]
    for name in ("linear_damping[1]", "linear_damping[3]", "linear_damping[5]"):
        entry = table[name]
        assert not entry["identifiable"] or abs(entry["estimate"]) < 0.1, (name, entry)


def test_unidentifiable_parameters_keep_base_values(known):
    _, _, base, out, _ = known
    b = load_vehicle(base)
    table = json.loads((out / "identify.json").read_text())["parameters"]
    kept = [n for n, e in table.items() if not e["identifiable"]]
    for name in kept:
        assert table[name]["estimate"] == pytest.approx(value_of(b.params, name), rel=1e-12)
        assert table[name]["reason"]


def test_vehicle_toml_reads_back_with_sources(known):
    _, log, _, out, _ = known
    vehicle = load_vehicle(out / "vehicle.toml")
    table = json.loads((out / "identify.json").read_text())["parameters"]
    for name, entry in table.items():
        assert value_of(vehicle.params, name) == pytest.approx(entry["estimate"], rel=1e-9)
    text = (out / "vehicle.toml").read_text()
    assert str(log) in text and "95 % interval" in text
    assert "kept at" in text  # the parameters BASE gave say so


def test_held_out_fit_better_than_base_and_report_written(known):
    _, _, _, out, _ = known
    held = json.loads((out / "identify.json").read_text())["held_out_nrmse_percent"]
    for dof in ("surge", "sway", "heave", "roll", "pitch", "yaw"):
        assert held["identified"][dof] < 0.5 * held["base"][dof], (dof, held)
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 3 and "http" not in page


def _bad_log(tmp_path, rows: str) -> Path:
    head = "t,x,y,z,phi,theta,psi,tau_X,tau_Y,tau_Z,tau_K,tau_M,tau_N\n"
    p = tmp_path / "bad.csv"
    p.write_text(head + rows, encoding="utf-8")
    return p


def _rows(n=1200, dt=0.02, mutate=None):
    t = np.arange(n) * dt
    a = np.column_stack([t, np.sin(t), np.zeros((n, 5)), np.cos(t), np.zeros((n, 5))])
    if mutate:
        mutate(a)
    return "\n".join(",".join(repr(float(x)) for x in row) for row in a) + "\n"


@pytest.mark.parametrize(
    ("mutate", "words"),
    [
        (lambda a: a.__setitem__((50, 2), np.nan), "row 50"),
        (lambda a: a.__setitem__((80, 0), a[79, 0]), "repeated"),
        (lambda a: a.__setitem__((80, 0), a[70, 0]), "going back"),
        (lambda a: a.__setitem__((slice(500, None), 0), a[500:, 0] + 1.0), "gap"),
    ],
)
def test_bad_logs_are_one_line_exit_2_and_nothing_written(tmp_path, mutate, words):
    log = _bad_log(tmp_path, _rows(mutate=mutate))
    out = tmp_path / "id"
    r = CliRunner().invoke(app, ["identify", str(log), "--vehicle", "bluerov2-heavy",
                                 "--out", str(out)])  # fmt: skip
    assert r.exit_code == 2, r.output
    assert str(log) in r.output and words in r.output
    assert not out.exists()


def test_missing_columns_and_short_log(tmp_path):
    p = tmp_path / "short.csv"
    p.write_text("t,x,y\n0,0,0\n1,0,0\n", encoding="utf-8")
    r = CliRunner().invoke(app, ["identify", str(p), "--vehicle", "bluerov2-heavy",
                                 "--out", str(tmp_path / "o")])  # fmt: skip
    assert r.exit_code == 2 and "missing columns z, phi, theta, psi" in r.output
    short = _bad_log(tmp_path, _rows(n=100))
    r = CliRunner().invoke(app, ["identify", str(short), "--vehicle", "bluerov2-heavy",
                                 "--out", str(tmp_path / "o")])  # fmt: skip
    assert r.exit_code == 2 and "too short" in r.output


def test_excite_stays_within_limits_and_its_scenario_plays_the_same_wrench(tmp_path):
    from rovtrack.scenario import load_scenario

    out = tmp_path / "ex"
    r = CliRunner().invoke(app, ["excite", "rexrov", "--out", str(out), "--duration", "60",
                                 "--fraction", "0.5"])  # fmt: skip
    assert r.exit_code == 0, r.output
    v = load_vehicle("rexrov")
    data = np.loadtxt(out / "excitation.csv", delimiter=",", skiprows=1)
    thrust, wrench = data[:, 1:9], data[:, 9:15]
    lower = np.array([t.lower for t in v.thrusters])
    upper = np.array([t.upper for t in v.thrusters])
    assert np.all(thrust <= 0.5 * upper + 1e-9) and np.all(thrust >= 0.5 * lower - 1e-9)
    B = np.column_stack([t.column(6) for t in v.thrusters])
    np.testing.assert_allclose(thrust @ B.T, wrench, atol=1e-6 * np.abs(wrench).max())
    sc = load_scenario(out / "excite.toml")
    total = sum(d.build()(float(data[123, 0]), np.zeros(6), np.zeros(6)) for d in sc.disturbances)
    np.testing.assert_allclose(total, wrench[123], atol=1e-6 * np.abs(wrench).max())


def test_ardusub_tlog_reads_back_the_simulated_dive(tmp_path):
    """A telemetry log written with pymavlink from a rovtrack run (ATTITUDE, LOCAL_POSITION_NED
    in NED/FRD, SERVO_OUTPUT_RAW PWM through the T200 curve at 16 V) reads back as the run."""
    pytest.importorskip("pymavlink")
    from identify_truth import write_tlog
    from rovtrack.identify.ardusub import t200_thrust
    from rovtrack.identify.logs import read_log

    _v, r, pwm = write_tlog(tmp_path / "dive.tlog", 30.0)
    log = read_log(tmp_path / "dive.tlog", thrusters=8, voltage=16.0)
    rows = slice(0, log.t.size)
    np.testing.assert_allclose(log.eta[:, 3:], r.eta[::2][rows, 3:], atol=1e-6)
    np.testing.assert_allclose(log.eta[:, :3], r.eta[::2][rows, :3], atol=1e-5)
    np.testing.assert_allclose(log.nu, r.nu[::2][rows], atol=1e-5)
    np.testing.assert_allclose(log.thrust, t200_thrust(pwm[::2][rows], 16.0), atol=1e-9)
    assert t200_thrust(1900.0, 16.0) == pytest.approx(5.245 * 9.80665)
    assert t200_thrust(1500.0, 16.0) == 0.0 and t200_thrust(1100.0, 16.0) < 0


def test_ardusub_bin_reads_back_the_simulated_dive(tmp_path):
    """A DataFlash log written with struct from a rovtrack run (ATT in centidegrees, two IMUs,
    two EKF cores, RCOU between the attitude's samples: tests/identify_truth.py) reads back as
    the run resampled onto the reader's grid (linear interpolation of instance 0, the PWM
    held), to the log's quantization (0.01° attitude, float32 values)."""
    pytest.importorskip("pymavlink")
    from identify_truth import write_bin
    from rovtrack.identify.ardusub import t200_thrust
    from rovtrack.identify.logs import read_log
    from rovtrack.kinematics import rotation_matrix_zyx

    _v, r, pwm = write_bin(tmp_path / "dive.bin", 30.0)
    log = read_log(tmp_path / "dive.bin", thrusters=8, voltage=16.0)
    n = log.t.size
    t_odd = r.t[1::2][:n]  # the reader's grid: the odd rows (RCOU's times)

    def at_grid(x):  # instance 0 (the even rows) interpolated onto the grid
        return np.column_stack([np.interp(t_odd, r.t[::2], c) for c in x[::2].T])

    vned = np.array([rotation_matrix_zyx(*e[3:]) @ v[:3] for e, v in zip(r.eta, r.nu, strict=True)])
    eta = at_grid(r.eta)
    body = np.array(
        [rotation_matrix_zyx(*e[3:]).T @ v for e, v in zip(eta, at_grid(vned), strict=True)]
    )
    np.testing.assert_allclose(log.t, t_odd - t_odd[0], atol=1e-9)
    np.testing.assert_allclose(log.eta[:, 3:], eta[:, 3:], atol=1e-4)  # 0.005° rounding
    np.testing.assert_allclose(log.eta[:, :3], eta[:, :3], atol=1e-5)
    np.testing.assert_allclose(log.nu[:, :3], body, atol=5e-5)
    np.testing.assert_allclose(log.nu[:, 3:], at_grid(r.nu)[:, 3:], atol=1e-6)
    np.testing.assert_allclose(log.thrust, t200_thrust(pwm[1::2][:n], 16.0), atol=1e-9)
