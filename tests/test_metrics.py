"""Metrics (docs/spec.md §6) on series whose values are known by hand, and against numpy."""

from __future__ import annotations

import numpy as np
import pytest

from rovtrack.metrics import compute_metrics, rms, total_variation
from rovtrack.sim.result import SimResult


def result_of(error, u, saturated=None, dt=0.1, tau_L=None, tau_hat_L=None):
    """A logged run with the given error (n, dof) and thrusts (n, m); other series zero."""
    error, u = np.asarray(error, dtype=float), np.asarray(u, dtype=float)
    n, dof = error.shape
    zeros = np.zeros((n, dof))
    return SimResult(
        t=np.arange(n) * dt, eta=zeros, nu=zeros, eta_d=zeros, eta_d_dot=zeros, error=error,
        u_cmd=u, u=u, saturated=np.zeros(u.shape, bool) if saturated is None else saturated,
        tau_c=zeros, tau_T=zeros, tau_d=zeros,
        tau_L=np.zeros((n, 4)) if tau_L is None else tau_L, tau_hat_L=tau_hat_L,
        meta={"dt": dt},
    )  # fmt: skip


def test_total_variation_counts_every_change():
    u = np.array([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0], [3.0, 1.0]])
    np.testing.assert_allclose(total_variation(u), [2 + 1 + 2, 0])
    assert total_variation(u[:1]).tolist() == [0.0, 0.0]  # one sample: no change


def test_total_variation_equals_numpy():
    u = np.random.default_rng(1).normal(0.0, 1000.0, (5000, 8))
    want = np.abs(np.diff(u, axis=0)).sum(axis=0)
    np.testing.assert_allclose(total_variation(u), want, rtol=1e-12)


def test_rmse_mean_saturation_effort():
    e = np.array([[1.0, -1, 0, 2], [-1.0, -1, 0, 2], [1.0, -1, 0, -2], [-1.0, -1, 0, 2]])
    np.testing.assert_allclose(rms(e), [1, 1, 0, 2])  # the law over a stored series
    sat = np.array([[True, False], [False, False], [True, False], [True, True]])
    u = np.array([[1.0, -2.0], [3.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    m = compute_metrics(result_of(e, u, sat, dt=0.5))
    assert m["mean"] == {"x": 0.0, "y": -1.0, "z": 0.0, "psi": 1.0}
    assert m["rmse"] == {"x": 1.0, "y": 1.0, "z": 0.0, "psi": 2.0}
    assert m["max_abs_error"] == {"x": 1.0, "y": 1.0, "z": 0.0, "psi": 2.0}
    assert m["saturation"] == [0.75, 0.25]
    assert m["effort"] == pytest.approx(3.0)  # 0.5 * (1 + 2 + 3)
    assert m["chattering"]["tv_per_thruster"] == [5.0, 2.0]  # |3-1| + |0-3|, |0+2|
    assert m["chattering"]["tv_mean"] == 3.5
    assert m["chattering"]["tv_per_second_mean"] == pytest.approx(3.5 / 2.0)
    assert m["steps"] == 4 and m["duration"] == 2.0


def test_random_series_against_numpy():
    """Step-order sums against numpy's (pairwise) ones: equal to rounding (effort rel 1e-12)."""
    rng = np.random.default_rng(2)
    n, m, dt = 20001, 8, 0.01
    e = rng.normal(0.0, 0.3, (n, 4)) + [0.1, -0.2, 0.0, 0.05]
    u = rng.normal(0.0, 1500.0, (n, m))
    sat = rng.random((n, m)) < 0.1
    tau_L, tau_hat = rng.normal(0.0, 100.0, (n, 4)), rng.normal(0.0, 100.0, (n, 4))
    got = compute_metrics(result_of(e, u, sat, dt, tau_L, tau_hat))
    axes = ("x", "y", "z", "psi")
    for i, a in enumerate(axes):
        assert got["mean"][a] == pytest.approx(e[:, i].mean(), rel=1e-9, abs=1e-15)
        assert got["rmse"][a] == pytest.approx(np.sqrt(np.mean(e[:, i] ** 2)), rel=1e-12)
        assert got["max_abs_error"][a] == np.abs(e[:, i]).max()
        observer = np.sqrt(np.mean((tau_hat[:, i] - tau_L[:, i]) ** 2))
        assert got["observer_rmse"][a] == pytest.approx(observer, rel=1e-12)
    assert got["effort"] == pytest.approx(dt * np.abs(u).sum(), rel=1e-12)
    np.testing.assert_allclose(got["saturation"], sat.mean(axis=0), rtol=1e-15)
    tv = np.abs(np.diff(u, axis=0)).sum(axis=0)
    np.testing.assert_allclose(got["chattering"]["tv_per_thruster"], tv, rtol=1e-12)
    np.testing.assert_allclose(
        got["chattering"]["tv_per_second_per_thruster"], tv / (n * dt), rtol=1e-12
    )


def test_metrics_object_has_the_interface_keys():
    n = 5
    error = np.ones((n, 4))
    u = np.tile(np.arange(8.0), (n, 1))
    m = compute_metrics(result_of(error, u, tau_L=np.ones((n, 4))))
    assert set(m) == {
        "rmse", "mean", "max_abs_error", "chattering", "saturation", "observer_rmse", "effort",
        "steps", "duration",
    }  # fmt: skip
    assert set(m["rmse"]) == set(m["mean"]) == {"x", "y", "z", "psi"}
    assert len(m["chattering"]["tv_per_thruster"]) == 8 and m["chattering"]["tv_mean"] == 0
    assert len(m["saturation"]) == 8
    assert m["observer_rmse"] is None
    assert m["effort"] == pytest.approx(sum(range(8)) * n * 0.1)
    assert m["duration"] == pytest.approx(0.5)


def test_six_dof_runs_have_six_axes_and_a_four_axis_observer():
    n = 3
    error = np.arange(18.0).reshape(n, 6)
    m = compute_metrics(result_of(error, np.zeros((n, 8)), tau_hat_L=np.ones((n, 4))))
    assert list(m["rmse"]) == ["x", "y", "z", "phi", "theta", "psi"]
    assert m["mean"]["theta"] == pytest.approx(10.0)  # (4 + 10 + 16) / 3
    assert list(m["observer_rmse"]) == ["x", "y", "z", "psi"]
    assert m["observer_rmse"]["z"] == pytest.approx(1.0)
