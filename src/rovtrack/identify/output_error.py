"""Output-error refinement: the parameters whose simulated velocities fit the measured ones.

Starting from the equation-error estimate, :func:`refine` minimizes the weighted velocity error
``sum_DoF sum_k ((nu_meas - nu_sim(theta)) / s_DoF)^2`` over the identifiable parameters with
``scipy.optimize.least_squares`` (Levenberg-Marquardt), the simulation being
:func:`.simulate.simulate_velocities`. The Jacobian is one batched run per iteration: the
candidate and one plant per parameter perturbed by a relative step (forward differences), all
integrated together. Measurement noise enters only the output here, so (unlike the equation
error's regressors) it does not bias the estimate (Ljung, *System Identification*, 2nd ed.
1999, §7.3; Jategaonkar, *Flight Vehicle System Identification*, 2nd ed. 2015, ch. 4).

The residuals are taken every ``every`` seconds (0.1 s), after ``settle`` seconds (the initial
velocity's transient); the weights ``s_DoF`` are the residual spreads of a first fit.
Covariance: the Gauss-Newton sandwich ``(J^T J)^-1 S (J^T J)^-1``, ``S`` the long-run
covariance of the scores ``J_k^T e_k`` by the Newey-West estimator with Bartlett weights
(Newey & West, Econometrica 1987, 55(3), 703) over ``L`` lags (:func:`bartlett_meat`), 95 % =
+-1.96 SE; the identifiability rules are those of :mod:`.estimate`, applied to it. ``L`` is
measured on the residuals (:func:`residual_lags`): twice the lag at which their
autocorrelation (the mean over the DoFs) first falls below 0.1 -- an input's error (the
attitude's, integrated into the velocities) makes the residuals correlate over seconds, and
a fixed short ``L`` then gives intervals that are too narrow. At the fresh samples of held
sensors (independent noise) the same rule usually gives ``L = 0``: single rows.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from .estimate import Z95, _worst
from .model import value_of, with_values
from .simulate import simulate_velocities

#: Relative perturbation of the forward-difference Jacobian.
STEP = 1e-4
#: The residuals' autocorrelation below which they are taken as uncorrelated.
DECORRELATED = 0.1


def bartlett_meat(g: np.ndarray, lags: int) -> np.ndarray:
    """Newey-West long-run covariance of the scores ``g`` (n, p) summed:
    ``G_0 + sum_{l=1..L} (1 - l / (L + 1)) (G_l + G_l^T)``, ``G_l = sum_k g_k g_{k-l}^T``
    (positive semi-definite by the Bartlett weights)."""
    meat = g.T @ g
    for lag in range(1, min(int(lags), g.shape[0] - 1) + 1):
        cross = g[lag:].T @ g[:-lag]
        meat += (1.0 - lag / (lags + 1.0)) * (cross + cross.T)
    return meat


def residual_lags(e: np.ndarray, longest: int) -> int:
    """Twice the first lag (rows) at which the mean over the columns of the autocorrelation of
    ``e`` (rows, DoFs) falls below :data:`DECORRELATED`, at most ``longest``."""
    x = e - e.mean(axis=0)
    power = np.maximum((x * x).sum(axis=0), 1e-300)
    for lag in range(1, min(longest, x.shape[0] - 1)):
        if np.mean((x[lag:] * x[:-lag]).sum(axis=0) / power) < DECORRELATED:
            return min(2 * (lag - 1), longest)
    return longest


class Problem:
    """The residual function over several logs, with the batch that gives its Jacobian."""

    def __init__(self, logs, base, free, dofs, stride, settle):
        self.logs, self.base, self.free, self.dofs = logs, base, list(free), list(dofs)
        self.stride, self.settle = stride, settle
        self.x0 = np.array([value_of(base, p.name) for p in self.free])
        self.scale = np.where(np.abs(self.x0) > 0, np.abs(self.x0), 1.0)
        self.weights = np.ones(len(self.dofs))
        self.runs = 0
        self._cache: dict[bytes, np.ndarray] = {}

    def params(self, z):
        x = self.x0 + z * self.scale
        return with_values(self.base, {p.name: v for p, v in zip(self.free, x, strict=True)})

    def rows(self, log) -> np.ndarray:
        """The residual rows: after ``settle``; the fresh samples of held velocity sensors, or
        every ``stride``-th row."""
        start = int(np.ceil(self.settle / log["dt"]))
        n = log["nu"].shape[0]
        if log.get("fresh") is not None:
            return np.flatnonzero(log["fresh"][start:]) + start
        return np.arange(start, n, self.stride)

    def _residuals(self, candidates) -> np.ndarray:
        """Residual vectors (K, rows) of K candidate parameter sets, one batch per log."""
        parts = []
        for log in self.logs:
            sim = simulate_velocities(candidates, log["eta"], log["tau"], log["nu"][0], log["dt"],
                                      log.get("gain", 0.0))  # fmt: skip
            rows = self.rows(log)
            err = log["nu"][None, rows][..., self.dofs] - sim[:, rows][..., self.dofs]
            parts.append((err * self.weights).reshape(len(candidates), -1))
        self.runs += 1
        out = np.concatenate(parts, axis=1)
        return np.where(np.isfinite(out), out, 1e6)

    def fun(self, z) -> np.ndarray:
        key = z.tobytes()
        if key not in self._cache:
            self._cache = {key: self._residuals([self.params(z)])[0]}
        return self._cache[key]

    def jac(self, z) -> np.ndarray:
        zs = [z] + [z + STEP * np.eye(z.size)[i] for i in range(z.size)]
        res = self._residuals([self.params(c) for c in zs])
        self._cache = {z.tobytes(): res[0]}
        return ((res[1:] - res[0]) / STEP).T


def _covariance(problem: Problem, z) -> tuple[np.ndarray, np.ndarray]:
    """Newey-West Gauss-Newton covariance of ``x`` (not of ``z``), per log's residuals; and
    ``(J^T J)^-1`` (the design's, whose correlations the identifiability rules check)."""
    J = problem.jac(z)
    e = problem.fun(z)
    n_dof = len(problem.dofs)
    bread = J.T @ J
    meat = np.zeros_like(bread)
    start = 0
    for log in problem.logs:
        rows = problem.rows(log).size
        size = rows * n_dof
        Jb = J[start : start + size].reshape(rows, n_dof, -1)
        eb = e[start : start + size].reshape(rows, n_dof)
        lags = residual_lags(eb, rows // 4)
        meat += bartlett_meat(np.einsum("kdp,kd->kp", Jb, eb), lags)
        start += size
    inv = np.linalg.pinv(bread)
    cov_z = inv @ meat @ inv.T
    outer = np.outer(problem.scale, problem.scale)
    return cov_z * outer, inv * outer


def refine(logs, origin, start, free, dofs, every: float = 0.1, settle: float = 5.0):
    """Output-error estimate of ``free`` from ``start`` (the equation-error parameters); a
    parameter the rules drop goes back to BASE's value (``origin``).

    ``logs``: dicts with ``eta``, ``nu`` (n, 6), ``tau`` (n, 6, held over each sample), ``dt``.
    Returns (values, cov, condition, reasons, problem) for the parameters left.
    """
    free = list(free)
    base = start
    reasons: dict[str, str] = {}
    weights = None
    while free:
        stride = max(1, round(every / logs[0]["dt"]))
        problem = Problem(logs, base, free, dofs, stride, settle)
        if weights is None:  # first: each DoF by its measured spread, then by its residual's
            spread = np.concatenate([log["nu"][problem.rows(log)][:, dofs] for log in logs])
            problem.weights = 1.0 / np.maximum(np.std(spread, axis=0), 1e-12)
            first = least_squares(problem.fun, np.zeros(len(free)), jac=problem.jac, method="lm")
            resid = first.fun.reshape(-1, len(dofs)) / problem.weights
            weights = 1.0 / np.maximum(np.std(resid, axis=0), 1e-12)
            base = problem.params(first.x)
            problem = Problem(logs, base, free, dofs, stride, settle)
        problem.weights = weights
        fit = least_squares(problem.fun, np.zeros(len(free)), jac=problem.jac, method="lm",
                            x_scale="jac")  # fmt: skip
        cov, design = _covariance(problem, fit.x)
        values = {p.name: v for p, v in zip(free, problem.x0 + fit.x * problem.scale, strict=True)}
        sv = np.linalg.svd(problem.jac(fit.x), compute_uv=False)
        condition = float((sv.max() / max(sv.min(), 1e-300)) ** 2)
        worst = _worst(free, values, cov, condition, design)
        if worst is None:
            return values, cov, condition, reasons, problem
        i, why = worst
        reasons[free[i].name] = f"output error: {why}"
        base = with_values(base, {p.name: values[p.name] for j, p in enumerate(free) if j != i})
        base = with_values(base, {free[i].name: value_of(origin, free[i].name)})
        free.pop(i)
    return {}, np.zeros((0, 0)), float("nan"), reasons, None


__all__ = ["Z95", "refine"]
