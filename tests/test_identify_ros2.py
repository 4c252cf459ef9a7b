"""rovtrack identify reads ROS 2 bags (rosbags): odometry and thrusts or a wrench, ENU/FLU to
NED/FRD.

The bag is written by rosbags' own writer from a rovtrack run (tests/identify_truth.py) in
ROS's frames and must read back as the run; the frame conversion is checked against cases
worked out by hand (REP 103), independent of the reader's matrices.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from rovtrack.cli import app

sys.path.insert(0, str(Path(__file__).parent))

pytest.importorskip("rosbags")


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    from identify_truth import write_bag

    path = tmp_path_factory.mktemp("ros2") / "dive"
    _v, r = write_bag(path, 12.0)
    return path, r


@pytest.mark.parametrize("topics", [{"thrust": "/thrusters"}, {"thrust": "/thruster_{j}"},
                                    {"wrench": "/wrench"}])  # fmt: skip
def test_bag_reads_back_as_the_run(bag, topics):
    from rovtrack.identify.logs import read_log
    from rovtrack.identify.ros2 import Topics

    path, r = bag
    log = read_log(path, 8, 16.0, Topics(**topics))
    n = log.t.size
    assert n == r.t[::2].size - 1 or n == r.t[::2].size
    np.testing.assert_allclose(log.t, r.t[::2][:n], atol=1e-9)
    np.testing.assert_allclose(log.eta, r.eta[::2][:n], atol=1e-9)
    np.testing.assert_allclose(log.nu, r.nu[::2][:n], atol=1e-9)
    if "wrench" in topics:
        np.testing.assert_allclose(log.wrench, r.tau_T[::2][:n], atol=1e-9)
    else:
        np.testing.assert_allclose(log.thrust, r.u[::2][:n], atol=1e-12)


@pytest.mark.parametrize(
    ("enu_ypr", "ned_rpy"),
    [
        ((np.pi / 2, 0.0, 0.0), (0.0, 0.0, 0.0)),  # facing north (ENU yaw 90°): psi = 0
        ((0.0, 0.0, 0.0), (0.0, 0.0, np.pi / 2)),  # facing east: psi = 90°
        ((np.pi / 2, 0.0, 0.2), (0.2, 0.0, 0.0)),  # right side down: roll + in both
        ((np.pi / 2, 0.3, 0.0), (0.0, -0.3, 0.0)),  # FLU pitch + (about y left) is nose down
    ],
)
def test_enu_flu_to_ned_frd_by_hand(enu_ypr, ned_rpy):
    from scipy.spatial.transform import Rotation

    from rovtrack.identify.ros2 import body_frd, pose_ned

    q = Rotation.from_euler("ZYX", enu_ypr).as_quat()[None, :]
    eta = pose_ned(np.array([[1.0, 2.0, 3.0]]), q, "enu")
    np.testing.assert_allclose(eta[0, :3], [2.0, 1.0, -3.0], atol=1e-12)  # north, east, down
    np.testing.assert_allclose(eta[0, 3:], ned_rpy, atol=1e-12)
    # forward, left, up in FLU = forward, -right, -down in FRD
    np.testing.assert_allclose(body_frd(np.array([[1.0, 2.0, 3.0]]), "enu"), [[1.0, -2.0, -3.0]])


def test_missing_topic_is_one_line_exit_2_naming_bag_and_topic(bag, tmp_path):
    path, _ = bag
    out = tmp_path / "id"
    r = CliRunner().invoke(app, ["identify", str(path), "--vehicle", "bluerov2-heavy", "--out",
                                 str(out), "--thrust-topic", "/cmd_thrust"])  # fmt: skip
    assert r.exit_code == 2, r.output
    lines = [x for x in r.output.splitlines() if x.strip() and "identifying" not in x]
    assert len(lines) == 1 and str(path) in lines[0] and "/cmd_thrust" in lines[0], r.output
    assert "no such topic" in lines[0] and not out.exists()
