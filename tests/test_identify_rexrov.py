"""rovtrack identify recovers ``rexrov``, a stiff vehicle, from a log with AHRS noise.

A 120 s log simulated by rovtrack from ``rexrov`` (the multisine of ``rovtrack excite`` at 0.8
of the limits played as thruster forces, a 0.1 s thruster lag, the ``ahrs``, ``gyro`` and
``pressure`` presets: tests/identify_truth.py) at 100 Hz, identified from BASE = the truth with
every coefficient x 0.5. What makes it hard: the AHRS's 0.5° noise times ``z_g W - z_b B`` =
5561 N m/rad is 48 N m against a 248 N m roll excitation; the attitude smoother
(identify/attitude.py) and the stabilized output error (identify/simulate.py) answer it.
Measured (docs/identify.md): all 20 parameters identified, within 4.3 %, 19 of 20 intervals
hold the truth; with the logged attitude as it is (``attitude="measured"``, ``attitude_gain=0``)
3 are dropped and 9 of the other 17 are off by more than 10 %.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from rovtrack.identify.logs import Log, check
from rovtrack.identify.model import value_of
from rovtrack.identify.pipeline import Settings, identify

sys.path.insert(0, str(Path(__file__).parent))
from identify_truth import LAG, base_of, truth_log


@pytest.fixture(scope="module")
def rexrov():
    v, r = truth_log("rexrov", 120.0)
    log = check(Log("rexrov known truth", r.t, r.eta_meas, r.nu_meas, r.u, None))
    settings = Settings(inputs="thrust", thruster_lag=LAG)
    result, summary = identify([log], base_of(v), settings)
    return v, r, result, summary


def test_rexrov_every_parameter_within_ten_percent_and_its_interval(rexrov):
    v, _, result, _ = rexrov
    off, outside = [], []
    for p in result.params:
        assert result.identifiable[p.name], (p.name, result.reasons.get(p.name))
        truth = value_of(v.params, p.name)
        if abs(result.values[p.name] / truth - 1.0) >= 0.10:
            off.append((p.name, result.values[p.name], truth))
        lo, hi = result.interval(p.name)
        if not lo <= truth <= hi:
            outside.append(p.name)
    assert not off, off
    assert len(outside) <= 3, outside  # 95 % intervals: 1 of 20 outside when measured


def test_fused_attitude_is_closer_to_the_truth_than_the_ahrs(rexrov):
    """The smoother's roll and pitch against the simulated truth: < 1/10 of the AHRS's error."""
    from rovtrack.identify.attitude import fused_attitude
    from rovtrack.identify.signals import unhold

    _, r, _, _ = rexrov
    fused = fused_attitude(r.t, r.eta_meas[:, 3:], r.nu_meas[:, 3:])
    for i in (0, 1):
        ahrs = unhold(r.t, r.eta_meas[:, 3 + i])
        err_ahrs = np.std(ahrs - r.eta[:, 3 + i])
        err_fused = np.std(fused[:, i] - r.eta[:, 3 + i])
        assert err_fused < 0.1 * err_ahrs, (i, err_fused, err_ahrs)


def test_rexrov_held_out_fit_near_the_noise_floor(rexrov):
    """Held-out velocity NRMSE: below 3 % in every DoF (the gyro's noise alone gives about 1 %
    in roll and pitch), and below a tenth of BASE's."""
    _, _, _, summary = rexrov
    held = summary["held_out_nrmse_percent"]
    for dof, value in held["identified"].items():
        assert value < 3.0 and value < 0.1 * held["base"][dof], (dof, held)


def test_rts_smoother_is_the_least_squares_solution():
    """The smoother's estimate minimizes sum (y_j - x_j)^2 / r + sum (x_j+1 - x_j)^2 / q_j (the
    maximum-likelihood path of a random walk seen through white noise): solved here densely."""
    from rovtrack.identify.attitude import rts_random_walk

    rng = np.random.default_rng(4)
    m = 300
    q = rng.uniform(1e-6, 1e-4, m - 1)
    x = np.cumsum(np.concatenate([[0.3], rng.normal(0.0, np.sqrt(q))]))
    r = 1e-3
    y = x + rng.normal(0.0, np.sqrt(r), m)
    D = np.diff(np.eye(m), axis=0)  # (m-1, m): x_j+1 - x_j
    A = np.eye(m) / r + D.T @ (D / q[:, None])
    np.testing.assert_allclose(rts_random_walk(y, q, r), np.linalg.solve(A, y / r), atol=1e-10)
