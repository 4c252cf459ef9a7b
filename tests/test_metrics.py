"""Metrics (SPEC §6) on series whose values are known by hand."""

from __future__ import annotations

import numpy as np
import pytest

from rovtrack.metrics import (
    compute_metrics,
    control_effort,
    saturation_fraction,
    total_variation,
    tracking_mean,
    tracking_rmse,
)
from rovtrack.sim.result import SimResult


def test_total_variation_counts_every_change():
    u = np.array([[0.0, 1.0], [2.0, 1.0], [1.0, 1.0], [3.0, 1.0]])
    np.testing.assert_allclose(total_variation(u), [2 + 1 + 2, 0])


def test_rmse_mean_saturation_effort():
    e = np.array([[1.0, -1, 0, 2], [-1.0, -1, 0, 2], [1.0, -1, 0, -2], [-1.0, -1, 0, 2]])
    np.testing.assert_allclose(tracking_mean(e), [0, -1, 0, 1])
    np.testing.assert_allclose(tracking_rmse(e), [1, 1, 0, 2])
    sat = np.array([[True, False], [False, False], [True, False], [True, True]])
    np.testing.assert_allclose(saturation_fraction(sat), [0.75, 0.25])
    assert control_effort(np.array([[1.0, -2.0], [3.0, 0.0]]), 0.5) == pytest.approx(3.0)


def test_metrics_object_has_the_interface_keys():
    n = 5
    zeros = np.zeros((n, 4))
    result = SimResult(
        t=np.arange(n) * 0.1, eta=zeros, nu=zeros, eta_d=zeros, eta_d_dot=zeros,
        error=np.ones((n, 4)), u_cmd=np.zeros((n, 8)), u=np.tile(np.arange(8.0), (n, 1)),
        saturated=np.zeros((n, 8), bool), tau_c=zeros, tau_T=zeros, tau_d=zeros,
        tau_L=np.ones((n, 4)), tau_hat_L=None, meta={"dt": 0.1},
    )  # fmt: skip
    m = compute_metrics(result)
    assert set(m["rmse"]) == set(m["mean"]) == {"x", "y", "z", "psi"}
    assert len(m["chattering"]["tv_per_thruster"]) == 8 and m["chattering"]["tv_mean"] == 0
    assert len(m["saturation"]) == 8
    assert m["observer_rmse"] is None
    assert m["effort"] == pytest.approx(sum(range(8)) * n * 0.1)
    assert m["duration"] == pytest.approx(0.5)
