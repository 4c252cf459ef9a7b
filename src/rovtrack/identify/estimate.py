"""Equation-error least squares, its intervals and the identifiability rules.

Each DoF's equation (:mod:`.model`) gives one row per sample; the rows of the DoFs identified
are stacked, each DoF weighted by the inverse of its residual standard deviation (two passes),
and solved together (the added masses couple the DoFs through ``C_A``). The off-diagonal added
masses follow the diagonals, so the solve is repeated from the new estimate (a Gauss-Newton
iteration on the equation error) until the estimate moves by less than 1e-6 of itself.

Measurement noise in the velocities (and more so in their derivatives) biases least squares
towards zero (errors in variables). The cure used here is the instrumental-variable estimate
(Soderstrom & Stoica, *System Identification*, 1989, ch. 8; Ljung, *System Identification*,
2nd ed. 1999, §7.6): the same equations, with the regressors of a *simulated* response to the
logged inputs as instruments (uncorrelated with the sensors' noise): ``(Z^T X)^-1 Z^T y``.

Intervals: the estimate's covariance is the heteroscedasticity-and-autocorrelation-consistent
sandwich (Newey & West, Econometrica 1987, 55(3), 703) in its batch-means form: the scores
summed over blocks of ``2 lags + 1`` samples (the residuals of smoothed signals are
correlated over the smoothing window, which the textbook ``s^2 (X^T X)^-1`` ignores); the
95 % interval is ``estimate +- 1.96 SE``.

Identifiability (a parameter the logs do not excite is reported as such and kept at BASE's
value, never guessed), checked on the scaled regressors, worst first, one at a time:

1. the scaled normal matrix is ill-conditioned (condition number > :data:`MAX_CONDITION`):
   the parameter with the largest relative standard error goes;
2. a correlation above :data:`MAX_CORRELATION` with another free parameter: of the pair, the
   one with the larger relative standard error goes, if its 95 % interval is wider than
   :data:`CORRELATED_WIDTH` of its estimate (a correlated pair whose intervals are both
   narrow is determined by the logs: e.g. two added masses whose difference the rotational
   equations' Munk moments fix precisely; dropping one would pull the other off by the
   difference);
3. an interval wider than the estimate (half-width > ``|estimate|``) goes;
4. a non-physical estimate (a negative added mass, a positive damping derivative) goes: the
   model does not explain the logs with it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..vehicle.params import Vehicle6Params
from .model import Parameter, model_forces, regressors, value_of, with_values

MAX_CONDITION = 1e8
MAX_CORRELATION = 0.95
#: A correlated parameter's 95 % half-width (share of its estimate) under which it is kept.
CORRELATED_WIDTH = 0.1
Z95 = 1.959963984540054


@dataclass
class Segment:
    """Prepared signals of one log (or a part of one): all (n, 6), uniform in time."""

    source: str
    t: np.ndarray
    eta: np.ndarray
    nu: np.ndarray
    nu_dot: np.ndarray
    tau: np.ndarray
    lags: int


@dataclass
class Estimate:
    """The outcome: per parameter name its estimate, standard error, interval, status."""

    params: list[Parameter]
    values: dict[str, float]
    stderr: dict[str, float]
    identifiable: dict[str, bool]
    reasons: dict[str, str]
    correlation: np.ndarray
    condition: float
    vehicle: Vehicle6Params
    residual_std: np.ndarray
    free: list[Parameter] = field(default_factory=list)
    method: str = "equation error"

    def interval(self, name: str) -> tuple[float, float]:
        half = Z95 * self.stderr[name]
        return self.values[name] - half, self.values[name] + half


def _stack(segments, columns, dofs, current, weights):
    """Rows (X, Z, y) of every segment: regressors, instruments, equation errors (weighted)."""
    blocks = []
    for seg, (X, Z) in zip(segments, columns, strict=True):
        w = weights[None, :, None]
        r = (seg.tau - model_forces(current, seg.eta, seg.nu, seg.nu_dot))[:, dofs]
        blocks.append((X[:, dofs, :] * w, Z[:, dofs, :] * w, r * weights[None, :], seg.lags))
    return blocks


def _scale(blocks) -> np.ndarray:
    scale = np.sqrt(sum(np.einsum("kdp,kdp->p", b[0], b[0]) for b in blocks))
    scale[scale == 0] = 1.0
    return scale


def _solve(blocks):
    """The step ``(Z^T X)^-1 Z^T y`` (least squares when ``Z = X``) and the column scale."""
    scale = _scale(blocks)
    A = sum(np.einsum("kdp,kdq->pq", b[1], b[0]) for b in blocks) / np.outer(scale, scale)
    c = sum(np.einsum("kdp,kd->p", b[1], b[2]) for b in blocks) / scale
    step = np.linalg.lstsq(A, c, rcond=None)[0]
    return step / scale, A, scale


def block_meat(g: np.ndarray, lags: int) -> np.ndarray:
    """The long-run covariance of the scores ``g`` (n, p) summed: the sum over non-overlapping
    blocks of ``2 lags + 1`` samples of each block's summed score's outer product (the batch-means
    form of the Newey-West estimator; scores farther apart than a block are uncorrelated)."""
    size = 2 * max(int(lags), 0) + 1
    n = g.shape[0] - g.shape[0] % size
    sums = g[:n].reshape(-1, size, g.shape[1]).sum(axis=1)
    tail = g[n:].sum(axis=0, keepdims=True)
    sums = np.vstack([sums, tail]) if g.shape[0] > n else sums
    return sums.T @ sums


def _covariance(blocks, step, A, scale):
    """The sandwich ``A^-1 S A^-T``, the scores ``Z_k^T e_k`` summed over DoFs per sample."""
    p = step.size
    meat = np.zeros((p, p))
    for X, Z, y, lags in blocks:
        e = y - X @ step  # (n, dofs)
        g = np.einsum("kdp,kd->kp", Z / scale, e)  # per-sample score
        meat += block_meat(g, lags)
    inv = np.linalg.pinv(A)
    cov = inv @ meat @ inv.T
    return cov / np.outer(scale, scale)


def _fit(segments, base, free, dofs, all_columns, iterations=20):
    """Weighted, iterated least squares on ``free``; returns values, cov, condition, std."""
    pick = [all_columns[1].index(p.name) for p in free]
    columns = [(X[:, :, pick], Z[:, :, pick]) for X, Z in all_columns[0]]
    values = {p.name: value_of(base, p.name) for p in free}
    weights = np.ones(len(dofs))
    for seg in segments[:1]:
        weights = 1.0 / np.maximum(np.std(seg.tau[:, dofs], axis=0), 1e-12)
    for _ in range(2):  # the weights from the residuals of the first pass
        for _ in range(iterations):
            current = with_values(base, values)
            blocks = _stack(segments, columns, dofs, current, weights)
            step, A, scale = _solve(blocks)
            for p, d in zip(free, step, strict=True):
                values[p.name] += d
            if np.all(np.abs(step) <= 1e-6 * (np.abs(list(values.values())) + 1e-9)):
                break
        current = with_values(base, values)
        res = np.concatenate(
            [(s.tau - model_forces(current, s.eta, s.nu, s.nu_dot))[:, dofs] for s in segments]
        )
        weights = 1.0 / np.maximum(np.std(res, axis=0), 1e-12)
    blocks = _stack(segments, columns, dofs, with_values(base, values), weights)
    step, A, scale = _solve(blocks)
    cov = _covariance(blocks, step, A, scale)
    sv = np.linalg.svd(A, compute_uv=False)
    condition = float(sv.max() / max(sv.min(), 1e-300))
    return values, cov, condition, 1.0 / weights


def _worst(free, values, cov, condition, design=None):
    """The parameter the rules of the module docstring drop next, and why; None if none.
    ``design``: the covariance whose correlations are checked (default ``cov``)."""
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    est = np.array([values[p.name] for p in free])
    rel = se / np.maximum(np.abs(est), 1e-300)
    if condition > MAX_CONDITION:
        i = int(np.argmax(rel))
        return i, f"condition number {condition:.3g} > {MAX_CONDITION:g}"
    design = cov if design is None else design
    sd = np.maximum(np.sqrt(np.maximum(np.diag(design), 0.0)), 1e-300)
    corr = design / np.outer(sd, sd)
    np.fill_diagonal(corr, 0.0)
    for flat in np.argsort(-np.abs(corr), axis=None):  # the most correlated pair first
        a, b = np.unravel_index(flat, corr.shape)
        if abs(corr[a, b]) <= MAX_CORRELATION:
            break
        i = a if rel[a] >= rel[b] else b
        if Z95 * rel[i] > CORRELATED_WIDTH:
            other = free[b if i == a else a].name
            return i, f"correlation {corr[a, b]:+.3f} with {other} (> {MAX_CORRELATION})"
    wide = Z95 * rel
    i = int(np.argmax(wide))
    if wide[i] > 1.0:
        return i, f"95 % interval half-width {wide[i]:.3g} x |estimate|: not excited"
    for i, p in enumerate(free):
        bad = (p.group == "added_mass" and est[i] < 0) or (
            p.group.endswith("damping") and est[i] > 0
        )
        if bad:
            return i, f"non-physical estimate {est[i]:.4g} (sign)"
    return None


def estimate(
    segments: list[Segment],
    base: Vehicle6Params,
    params: list[Parameter],
    dofs,
    instruments: list[Segment] | None = None,
):
    """Identify ``params`` from ``segments`` (DoF equations ``dofs``), starting from ``base``.

    ``instruments``: one simulated segment per segment (the same inputs on a model, no
    measurement noise): its regressors are the instruments of an instrumental-variable
    estimate (module docstring); None: least squares.
    """
    free = list(params)
    reasons: dict[str, str] = {}
    names = [p.name for p in params]
    columns = []
    for i, seg in enumerate(segments):
        X = regressors(params, seg.eta, seg.nu, seg.nu_dot)
        sim = instruments[i] if instruments is not None else None
        columns.append((X, X if sim is None else regressors(params, sim.eta, sim.nu, sim.nu_dot)))
    all_columns = (columns, names)
    while True:
        if not free:
            values, cov, condition, resid = {}, np.zeros((0, 0)), float("nan"), None
            break
        values, cov, condition, resid = _fit(segments, base, free, list(dofs), all_columns)
        worst = _worst(free, values, cov, condition)
        if worst is None:
            break
        i, why = worst
        reasons[free[i].name] = why
        free.pop(i)
    se = np.sqrt(np.maximum(np.diag(cov), 0.0)) if free else np.zeros(0)
    corr = cov / np.outer(se, se) if free else cov
    all_values = {p.name: value_of(base, p.name) for p in params}
    all_values.update(values)
    stderr = {p.name: float("nan") for p in params}
    stderr.update({p.name: float(s) for p, s in zip(free, se, strict=True)})
    ident = {p.name: p.name not in reasons for p in params}
    vehicle = with_values(base, values)
    residual = resid if resid is not None else np.full(len(dofs), np.nan)
    out = Estimate(free, all_values, stderr, ident, reasons, corr, condition, vehicle, residual)
    out.params = list(params)
    out.free = free  # type: ignore[attr-defined]
    return out
