"""The metrics of stored series run the one accumulator law; one score; one axis table (#16)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from rovtrack import axes
from rovtrack.metrics import mean_rmse, rms, saturated_fraction, total_variation
from rovtrack.report.figures import windowed_tv_rate
from rovtrack.sim.result import SimResult

SRC = Path(__file__).resolve().parents[1] / "src" / "rovtrack"


def test_rms_is_the_root_mean_square_per_column():
    x = np.random.default_rng(4).normal(3.0, 2.0, (500, 4))
    np.testing.assert_allclose(rms(x), np.sqrt((x**2).mean(axis=0)), rtol=1e-13)
    np.testing.assert_allclose(rms(np.full((7, 2), -2.0)), [2.0, 2.0])
    with pytest.raises(ValueError, match="<= 6"):
        rms(np.zeros((3, 7)))


def test_saturated_fraction_counts_the_samples_at_a_limit():
    sat = np.zeros((8, 3), dtype=bool)
    sat[:2, 0] = True
    sat[:, 2] = True
    assert saturated_fraction(sat).tolist() == [0.25, 0.0, 1.0]
    assert total_variation(np.array([[0.0], [2.0], [-1.0]])).tolist() == [5.0]


def test_the_score_is_the_mean_of_the_four_rmses():
    rmse = {"x": 0.1, "y": 0.2, "z": 0.4, "psi": 0.7, "phi": 100.0}
    assert mean_rmse(rmse) == pytest.approx(0.35, rel=1e-15)
    assert mean_rmse(rmse) == float(np.mean([0.1, 0.2, 0.4, 0.7]))  # bit for bit
    frame = pd.DataFrame({"rmse_x": [1.0, 2.0], "rmse_y": [3.0, 2.0], "rmse_z": [0.0, 2.0],
                          "rmse_psi": [0.0, np.nan]})  # fmt: skip
    got = mean_rmse({a: frame[f"rmse_{a}"] for a in axes.AXES})
    assert got.iloc[0] == 1.0 and np.isnan(got.iloc[1])  # no axis silently skipped


def _result(u: np.ndarray, dt: float) -> SimResult:
    steps, m = u.shape
    z4 = np.zeros((steps, 4))
    return SimResult(
        t=np.arange(steps) * dt, eta=z4, nu=z4, eta_d=z4, eta_d_dot=z4, error=z4, u_cmd=u, u=u,
        saturated=np.zeros((steps, m), bool), tau_c=z4, tau_T=z4, tau_d=z4, tau_L=z4,
        tau_hat_L=None, meta={"dt": dt},
    )  # fmt: skip


def test_the_chattering_rate_per_window_against_numpy():
    u = np.random.default_rng(2).normal(0.0, 100.0, (1000, 3)).cumsum(axis=0)
    r = _result(u, 0.01)
    starts, rate = windowed_tv_rate(r, 2.5)
    t = r.t[1:]
    du = np.abs(np.diff(u, axis=0)).mean(axis=1)
    window = np.minimum((t / 2.5 + 1e-9).astype(int), 3)  # step k -> k+1 in t[k+1]'s window
    want = np.array([du[window == w].sum() for w in range(4)]) / 2.5
    np.testing.assert_allclose(starts, [0.0, 2.5, 5.0, 7.5])
    np.testing.assert_allclose(rate, want, rtol=1e-12)


def test_the_axis_names_are_written_once():
    """No module but rovtrack.axes spells the axis tuple out (x, y, z, then psi or phi)."""
    spelled = re.compile(r"""["']x["'],\s*["']y["'],\s*["']z["'],\s*["'](psi|phi|ψ)["']""")
    found = [
        str(p.relative_to(SRC))
        for p in SRC.rglob("*.py")
        if p.name != "axes.py" and spelled.search(p.read_text(encoding="utf-8"))
    ]
    assert found == []
