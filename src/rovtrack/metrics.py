"""Metrics of a run (SPEC §6), as pure functions of the logged series.

All sums run over the ``n`` logged samples ``k = 0 … n-1``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .sim.result import AXES, SimResult


def _per_axis(values: np.ndarray) -> dict[str, float]:
    return {a: float(v) for a, v in zip(AXES, values, strict=True)}


def tracking_mean(error: np.ndarray) -> np.ndarray:
    """``(1/n) Σ e_k`` per axis (Tables 3-4, MEAN)."""
    return error.mean(axis=0)


def tracking_rmse(error: np.ndarray) -> np.ndarray:
    """``sqrt((1/n) Σ e_k^2)`` per axis (Tables 3-4, RMSE)."""
    return np.sqrt(np.mean(error**2, axis=0))


def total_variation(u: np.ndarray) -> np.ndarray:
    """Chattering: ``TV_j = Σ_k |u_j[k+1] - u_j[k]|`` per thruster, N."""
    return np.abs(np.diff(u, axis=0)).sum(axis=0)


def saturation_fraction(saturated: np.ndarray) -> np.ndarray:
    """Fraction of samples each thruster sits at a limit."""
    return saturated.mean(axis=0)


def control_effort(u: np.ndarray, dt: float) -> float:
    """``Σ_j ∫|u_j| dt`` (N s), the integral as the rectangle sum ``Σ_k |u_j[k]| dt``."""
    return float(np.abs(u).sum() * dt)


def compute_metrics(result: SimResult) -> dict[str, Any]:
    """The metrics object ``M`` of ``metrics.json``.

    Keys: ``rmse``, ``mean`` (per axis x, y, z, psi; m and rad); ``chattering`` (``tv_mean``,
    ``tv_per_thruster``, ``tv_per_second_mean``, ``tv_per_second_per_thruster``; N and N/s);
    ``saturation`` (fraction per thruster); ``observer_rmse`` (per axis, N and N m; None without
    an observer); ``effort`` (N s); ``max_abs_error`` (per axis); ``steps``, ``duration`` (s).
    """
    duration = result.steps * result.dt
    tv = total_variation(result.u)
    observer = None
    if result.tau_hat_L is not None:
        observer = _per_axis(tracking_rmse(result.tau_hat_L - result.tau_L))
    return {
        "rmse": _per_axis(tracking_rmse(result.error)),
        "mean": _per_axis(tracking_mean(result.error)),
        "max_abs_error": _per_axis(np.abs(result.error).max(axis=0)),
        "chattering": {
            "tv_mean": float(tv.mean()),
            "tv_per_thruster": tv.tolist(),
            "tv_per_second_mean": float(tv.mean() / duration),
            "tv_per_second_per_thruster": (tv / duration).tolist(),
        },
        "saturation": saturation_fraction(result.saturated).tolist(),
        "observer_rmse": observer,
        "effort": control_effort(result.u, result.dt),
        "steps": result.steps,
        "duration": duration,
    }
