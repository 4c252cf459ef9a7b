"""The figure kinds of the paper (Figs. 4–11) and the chattering figure, one function each.

Every function takes logged runs (:class:`Trace`: a label, a colour and a
:class:`~rovtrack.sim.result.SimResult`) and returns a :class:`matplotlib.figure.Figure`; nothing
is shown or saved here (see :mod:`rovtrack.report.render`). Conventions: inertial frame NED
(x north, y east, z down), so plan views put east to the right and north up, and depth axes are
inverted (deeper is lower).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator

from ..axes import AXES, SYMBOLS
from ..sim.result import SimResult
from . import style
from .decimate import plot_series

#: Minimum spacing of marked trajectory transitions, s.
_MERGE_S = 1.0


@dataclass(frozen=True)
class Trace:
    """One run as drawn: its legend label, its colour and its logged result."""

    label: str
    result: SimResult
    color: str


def transitions(result: SimResult, threshold: float = 0.01) -> list[float]:
    """Times at which the reference jumps or turns a corner (the paper's "path changes").

    A step counts when the reference rate ``eta_d_dot`` changes by more than ``threshold`` per
    sample, or the reference itself moves by more than ``threshold`` beyond what its rate
    explains (e.g. the yaw steps of scenario A). Events closer than 1 s are merged.

    Parameters
    ----------
    result : SimResult
        A logged run.
    threshold : float
        Jump size per sample (m/s, rad/s, m or rad).

    Returns
    -------
    list of float
        Times, s.
    """
    if result.steps < 2:
        return []
    d_rate = np.abs(np.diff(result.eta_d_dot, axis=0)).max(axis=1)
    step = np.diff(result.eta_d, axis=0)
    step[:, 3] = (step[:, 3] + np.pi) % (2.0 * np.pi) - np.pi
    d_pos = np.abs(step - result.eta_d_dot[:-1] * result.dt).max(axis=1)
    idx = np.flatnonzero((d_rate > threshold) | (d_pos > threshold)) + 1
    times: list[float] = []
    for t in result.t[idx]:
        if not times or t - times[-1] > _MERGE_S:
            times.append(float(t))
    return times


def _mark_transitions(ax, times: Sequence[float]) -> None:
    for t in times:
        ax.axvline(t, color="#999999", lw=0.7, ls=":", zorder=0)


def _highlight(ax, window: tuple[float, float] | None) -> None:
    if window is not None:
        ax.axvspan(*window, color=style.HIGHLIGHT_COLOR, alpha=0.3, lw=0, zorder=0)


def _widths(n: int, widest: float = 2.2, thinnest: float = 1.0) -> list[float]:
    """Line widths decreasing over overlaid runs, so a run hidden under the next shows."""
    return [widest] if n == 1 else list(np.linspace(widest, thinnest, n))


def _time_axis(ax, traces: Sequence[Trace]) -> None:
    end = max(float(tr.result.t[-1]) + tr.result.dt for tr in traces)
    ax.set_xlim(0.0, end)


def trajectory_figure(traces: Sequence[Trace], title: str) -> Figure:
    """Figs. 4 / 8: 3-D view and plan view of the desired path and the vehicle paths.

    Parameters
    ----------
    traces : sequence of Trace
        The runs; the desired path is taken from the first (and from any other run whose
        reference differs, drawn dotted in its colour).
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    with style.context():
        fig = Figure(figsize=(13.0, 5.8), layout="constrained")
        ax3 = fig.add_subplot(1, 2, 1, projection="3d")
        ax2 = fig.add_subplot(1, 2, 2)
        ref = traces[0].result.eta_d
        refs = [(ref, style.REFERENCE_COLOR, "--", "desired path")]
        for tr in traces[1:]:
            other = tr.result.eta_d
            if other.shape != ref.shape or not np.allclose(other, ref):
                refs.append((other, tr.color, ":", f"desired path ({tr.label})"))
        handles = []
        for eta_d, color, ls, label in refs:
            ax3.plot(eta_d[:, 1], eta_d[:, 0], eta_d[:, 2], color=color, ls=ls, lw=1.6)
            ax2.plot(eta_d[:, 1], eta_d[:, 0], color=color, ls=ls, lw=1.6)
            handles.append(Line2D([], [], color=color, ls=ls, lw=1.6, label=label))
        for tr, lw in zip(traces, _widths(len(traces)), strict=True):
            eta = tr.result.eta
            ax3.plot(eta[:, 1], eta[:, 0], eta[:, 2], color=tr.color, lw=lw)
            ax2.plot(eta[:, 1], eta[:, 0], color=tr.color, lw=lw)
            ax2.plot(eta[0, 1], eta[0, 0], "o", color=tr.color, ms=5)
            handles.append(Line2D([], [], color=tr.color, lw=1.6, label=tr.label))
        ax2.plot(ref[0, 1], ref[0, 0], "s", color=style.REFERENCE_COLOR, ms=5, mfc="none")
        ax2.plot(ref[-1, 1], ref[-1, 0], "x", color=style.REFERENCE_COLOR, ms=7)
        handles += [
            Line2D([], [], marker="o", color="#555555", ls="none", label="vehicle start"),
            Line2D(
                [], [], marker="s", mfc="none", color="#000000", ls="none", label="reference start"
            ),
            Line2D([], [], marker="x", color="#000000", ls="none", label="reference end"),
        ]
        ax3.set_xlabel("y (east) [m]")
        ax3.set_ylabel("x (north) [m]")
        ax3.set_zlabel("z (depth, down) [m]")
        ax3.invert_zaxis()
        for axis in (ax3.xaxis, ax3.yaxis, ax3.zaxis):
            axis.set_major_locator(MaxNLocator(5))
        ax3.set_title("3-D view")
        ax3.view_init(elev=25, azim=-60)
        ax2.set_xlabel("y (east) [m]")
        ax2.set_ylabel("x (north) [m]")
        ax2.set_aspect("equal", adjustable="datalim")
        ax2.set_title("plan view (from above)")
        fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 7))
        fig.suptitle(title)
    return fig


def errors_figure(
    traces: Sequence[Trace],
    title: str,
    highlight: tuple[float, float] | None = None,
) -> Figure:
    """Figs. 5 / 9: tracking errors ``e = eta_d - eta`` in x, y, z, psi over time, overlaid.

    Parameters
    ----------
    traces : sequence of Trace
        The runs to overlay.
    title : str
        Figure title.
    highlight : (float, float), optional
        A time window to shade, s.

    Returns
    -------
    matplotlib.figure.Figure
    """
    with style.context():
        fig = Figure(figsize=(11.0, 8.5), layout="constrained")
        axes = fig.subplots(4, 1, sharex=True)
        marks = transitions(traces[0].result)
        for i, (ax, axis) in enumerate(zip(axes, AXES, strict=True)):
            _highlight(ax, highlight)
            _mark_transitions(ax, marks)
            ax.axhline(0.0, color="#000000", lw=0.6)
            for tr, lw in zip(traces, _widths(len(traces), 1.5, 0.9), strict=True):
                plot_series(
                    ax, tr.result.t, tr.result.error[:, i], color=tr.color, lw=lw, label=tr.label
                )
            ax.set_ylabel(style.ERROR_LABELS[axis])
        axes[-1].set_xlabel("time t [s]")
        _time_axis(axes[-1], traces)
        handles = [Line2D([], [], color=tr.color, lw=1.6, label=tr.label) for tr in traces]
        if marks:
            handles.append(Line2D([], [], color="#999999", ls=":", label="reference changes"))
        fig.legend(handles=handles, loc="outside lower center", ncol=len(handles))
        fig.suptitle(title)
    return fig


def disturbance_figure(trace: Trace, title: str) -> Figure:
    """Figs. 6 / 11: the lumped disturbance ``tau_L`` and the NDO estimate, per axis.

    Left column: ``tau_L`` and ``tau_hat_L``; right column: the estimation error
    ``tau_hat_L - tau_L``.

    Parameters
    ----------
    trace : Trace
        A run with an observer (``result.tau_hat_L`` is not None).
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        If the run has no observer estimate.
    """
    r = trace.result
    if r.tau_hat_L is None:
        raise ValueError(f"{trace.label}: the run has no disturbance observer (no tau_hat_L)")
    from ..metrics import rms  # the accumulator law (loads numba): only here

    observer_rmse = rms(r.tau_hat_L - r.tau_L)
    with style.context():
        fig = Figure(figsize=(13.0, 8.5), layout="constrained")
        axes = fig.subplots(4, 2, sharex=True, width_ratios=(1.6, 1.0))
        for i, axis in enumerate(AXES):
            left, right = axes[i]
            plot_series(
                left, r.t, r.tau_L[:, i], color=style.TRUTH_COLOR, lw=3.2, label=r"true $\tau_L$"
            )
            plot_series(
                left,
                r.t,
                r.tau_hat_L[:, i],
                color=trace.color,
                lw=1.1,
                ls="--",
                label=r"NDO estimate $\hat\tau_L$",
            )
            left.set_ylabel(style.FORCE_LABELS[axis])
            err = r.tau_hat_L[:, i] - r.tau_L[:, i]
            plot_series(right, r.t, err, color=trace.color, lw=0.9)
            right.axhline(0.0, color="#000000", lw=0.6, zorder=0)
            unit = "N m" if axis == "psi" else "N"
            right.set_title(f"RMS {observer_rmse[i]:.3g} {unit}", fontsize=9, loc="right")
            # The first second holds the observer's start-up transient; scale to the rest.
            settled = err[r.t >= min(1.0, float(r.t[-1]) / 2)]
            if settled.size and np.ptp(settled) > 0:
                lo, hi = np.percentile(settled, [0.5, 99.5])
                pad = 0.15 * (hi - lo) or 1.0
                right.set_ylim(lo - pad, hi + pad)
        axes[0, 0].set_title("lumped disturbance and its estimate")
        axes[0, 1].set_title("estimation error $\\hat\\tau_L - \\tau_L$ (central 99 %)", loc="left")
        for ax in axes[-1]:
            ax.set_xlabel("time t [s]")
        _time_axis(axes[-1, 0], [trace])
        handles = [
            Line2D([], [], color=style.TRUTH_COLOR, lw=3.2, label=r"true $\tau_L$"),
            Line2D(
                [],
                [],
                color=trace.color,
                lw=1.4,
                ls="--",
                label=rf"NDO estimate $\hat\tau_L$ ({trace.label})",
            ),
        ]
        fig.legend(handles=handles, loc="outside lower center", ncol=2)
        fig.suptitle(title)
    return fig


def _true_spans(mask: np.ndarray) -> np.ndarray:
    """Start and end indices (end exclusive) of the runs of True in ``mask``."""
    padded = np.concatenate(([False], mask, [False])).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return edges.reshape(-1, 2)


def _shade_spans(ax, result: SimResult, mask: np.ndarray) -> None:
    """Shade the stretches where ``mask`` holds (a thruster at a limit), full height, as one
    collection (one patch per stretch would cost a draw call each)."""
    spans = _true_spans(mask)
    if not len(spans):
        return
    t = result.t
    t0 = t[spans[:, 0]]
    t1 = np.where(spans[:, 1] < result.steps, t[np.minimum(spans[:, 1], result.steps - 1)],
                  t[-1] + result.dt)  # fmt: skip
    verts = [((a, 0.0), (a, 1.0), (b, 1.0), (b, 0.0)) for a, b in zip(t0, t1, strict=True)]
    shading = PolyCollection(
        verts,
        transform=ax.get_xaxis_transform(),
        facecolors=style.SATURATION_COLOR,
        edgecolors="none",
        linewidths=0,
        alpha=0.22,
        zorder=0,
    )
    ax.add_collection(shading, autolim=False)


def thrusters_figure(
    traces: Sequence[Trace],
    title: str,
    highlight: tuple[float, float] | None = None,
    highlight_label: str | None = None,
) -> Figure:
    """Figs. 7 / 10: each thruster's applied thrust over time, one column per run.

    Thrust limits are drawn as dashed red lines and stretches where a thruster sits at a limit
    are shaded red. Rows share their y axis, so columns compare at a glance.

    Parameters
    ----------
    traces : sequence of Trace
        The runs, one column each.
    title : str
        Figure title.
    highlight : (float, float), optional
        A time window to shade yellow, s.
    highlight_label : str, optional
        Legend text for the highlighted window.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ..metrics import saturated_fraction  # the accumulator law (loads numba): only here

    widest = max(traces, key=lambda tr: tr.result.u.shape[1])
    m = widest.result.u.shape[1]
    names = list(widest.result.meta.get("thrusters") or [])
    names += [f"T{j + 1}" for j in range(len(names), m)]
    cols = len(traces)
    with style.context():
        fig = Figure(figsize=(max(4.6 * cols + 1.2, 9.0), 1.45 * m + 1.6), layout="constrained")
        axes = np.atleast_2d(fig.subplots(m, cols, sharex=True, sharey="row", squeeze=False))
        marks = transitions(traces[0].result)
        for c, tr in enumerate(traces):
            r = tr.result
            lower = np.asarray(r.meta.get("lower", np.full(m, np.nan)), dtype=float)
            upper = np.asarray(r.meta.get("upper", np.full(m, np.nan)), dtype=float)
            saturated = saturated_fraction(r.saturated)
            for j in range(m):
                ax = axes[j, c]
                if j >= r.u.shape[1]:  # a run with fewer thrusters than the widest
                    ax.set_axis_off()
                    continue
                _highlight(ax, highlight)
                _mark_transitions(ax, marks)
                _shade_spans(ax, r, r.saturated[:, j])
                plot_series(ax, r.t, r.u[:, j], color=tr.color, lw=0.8)
                for lim in (lower[j], upper[j]):
                    if np.isfinite(lim):
                        ax.axhline(lim, color=style.LIMIT_COLOR, lw=0.8, ls="--")
                if np.isfinite(lower[j]) and np.isfinite(upper[j]):
                    span = upper[j] - lower[j]
                    ax.set_ylim(lower[j] - 0.08 * span, upper[j] + 0.08 * span)
                if c == 0:
                    ax.set_ylabel(f"{names[j]}\n$u_{{{j + 1}}}$ [N]")
                sat = 100.0 * float(saturated[j])
                if sat > 0:
                    ax.text(
                        0.995,
                        0.97,
                        f"saturated {sat:.1f} %",
                        transform=ax.transAxes,
                        ha="right",
                        va="top",
                        fontsize=7.5,
                        color=style.LIMIT_COLOR,
                        bbox={
                            "boxstyle": "round,pad=0.15",
                            "fc": "white",
                            "ec": "none",
                            "alpha": 0.8,
                        },
                    )
            axes[0, c].set_title(tr.label, color=tr.color, fontweight="bold")
            axes[-1, c].set_xlabel("time t [s]")
        _time_axis(axes[-1, 0], traces)
        handles = [
            Line2D([], [], color=style.LIMIT_COLOR, ls="--", lw=0.9, label="thrust limits"),
            Patch(color=style.SATURATION_COLOR, alpha=0.22, label="at a limit (saturated)"),
        ]
        if marks:
            handles.append(Line2D([], [], color="#999999", ls=":", label="reference changes"))
        if highlight is not None:
            handles.append(
                Patch(
                    color=style.HIGHLIGHT_COLOR,
                    alpha=0.3,
                    label=highlight_label or f"{highlight[0]:g}–{highlight[1]:g} s",
                )
            )
        fig.legend(handles=handles, loc="outside lower center", ncol=len(handles))
        fig.suptitle(title)
    return fig


def windowed_tv_rate(result: SimResult, window: float) -> tuple[np.ndarray, np.ndarray]:
    """Chattering over time: mean-over-thrusters total variation per second, in windows.

    Parameters
    ----------
    result : SimResult
        A logged run.
    window : float
        Window length, s.

    Returns
    -------
    starts : ndarray
        Window start times, s.
    rate : ndarray
        ``(1/window) Σ_k |u[k+1] - u[k]|`` averaged over thrusters, N/s, per window.
    """
    from ..metrics import total_variation  # the accumulator law (loads numba): only here

    n_win = max(1, int(np.ceil((result.t[-1] + result.dt) / window - 1e-9)))
    # step k -> k+1 belongs to the window of t[k+1]; a window's steps end at rows ends[w]
    idx = np.minimum((result.t[1:] / window + 1e-9).astype(int), n_win - 1)
    ends = np.searchsorted(idx, np.arange(n_win), side="right")  # idx is non-decreasing
    sums = np.zeros(n_win)
    start = 0
    for w, end in enumerate(ends):
        if end > start:  # rows start .. end of u hold the steps start+1 .. end
            sums[w] = total_variation(result.u[start : end + 1]).mean()
        start = end
    return np.arange(n_win) * window, sums / window


def window_tv(result: SimResult, start: float, end: float) -> np.ndarray:
    """Total variation per thruster over the samples with ``start <= t <= end``, N."""
    from ..metrics import total_variation

    mask = (result.t >= start) & (result.t <= end)
    if mask.sum() < 2:
        return np.zeros(result.u.shape[1])
    return total_variation(result.u[mask])


def chattering_figure(
    traces: Sequence[Trace],
    title: str,
    window: float = 5.0,
    highlight: tuple[float, float] | None = None,
) -> Figure:
    """Chattering: total variation per thruster (bars) and its rate over time, per run.

    Left: ``TV_j = Σ_k |u_j[k+1] - u_j[k]|`` per thruster (docs/spec.md §6), grouped by thruster.
    Right: the mean over thrusters of the TV per second in ``window``-second windows
    (log scale), showing *when* each controller chatters.

    Parameters
    ----------
    traces : sequence of Trace
        The runs.
    title : str
        Figure title.
    window : float
        Window of the right panel, s.
    highlight : (float, float), optional
        A time window to shade in the right panel, s.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ..metrics import total_variation  # loads numba: only where the figure needs it

    with style.context():
        fig = Figure(figsize=(13.0, 4.8), layout="constrained")
        ax_bar, ax_time = fig.subplots(1, 2, width_ratios=(1.15, 1.0))
        m = max(tr.result.u.shape[1] for tr in traces)
        width = 0.8 / len(traces)
        for i, tr in enumerate(traces):
            tv = total_variation(tr.result.u) / 1000.0
            x = np.arange(tv.size)
            ax_bar.bar(
                x + (i - (len(traces) - 1) / 2) * width,
                tv,
                width,
                color=tr.color,
                label=f"{tr.label} (mean {tv.mean():.1f} kN)",
            )
        ax_bar.set_xticks(np.arange(m), [f"T{j + 1}" for j in range(m)])
        ax_bar.set_xlabel("thruster")
        ax_bar.set_ylabel("total variation $\\sum_k |u_j[k+1]-u_j[k]|$ [kN]")
        ax_bar.set_title("whole run, per thruster")
        ax_bar.grid(axis="x", visible=False)
        ax_bar.legend(loc="upper right")
        _highlight(ax_time, highlight)
        _mark_transitions(ax_time, transitions(traces[0].result))
        positive = []
        for tr in traces:
            starts, rate = windowed_tv_rate(tr.result, window)
            positive.append(rate[rate > 0])
            ax_time.stairs(
                rate,
                np.append(starts, starts[-1] + window),
                color=tr.color,
                lw=1.4,
                label=tr.label,
                baseline=None,
            )
        pos = np.concatenate(positive) if positive else np.array([])
        if pos.size:
            ax_time.set_yscale("log")
            ax_time.set_ylim(bottom=max(pos.min() * 0.5, pos.max() * 1e-5))
        ax_time.set_xlabel("time t [s]")
        ax_time.set_ylabel(f"TV rate, mean over thrusters [N/s]\n({window:g} s windows)")
        ax_time.set_title("when the thrust chatters")
        _time_axis(ax_time, traces)
        fig.suptitle(title)
    return fig


def rmse_comparison_figure(
    ours: Mapping[str, Mapping[str, float]],
    paper: Mapping[str, Mapping[str, float]],
    title: str,
) -> Figure:
    """Tables 3 / 4 as bars: the paper's RMSE beside rovtrack's, per axis and controller.

    Parameters
    ----------
    ours, paper : mapping
        ``controller kind -> axis -> RMSE``.
    title : str
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    kinds = [k for k in ours if k in paper] or list(ours)
    with style.context():
        fig = Figure(figsize=(13.0, 3.8), layout="constrained")
        axes = fig.subplots(1, len(AXES))
        x = np.arange(len(kinds))
        for ax, axis in zip(axes, AXES, strict=True):
            colors = [style.controller_color(k) for k in kinds]
            p = [paper.get(k, {}).get(axis, np.nan) for k in kinds]
            o = [ours[k][axis] for k in kinds]
            ax.bar(x - 0.2, p, 0.38, color="white", edgecolor=colors, hatch="///", lw=1.2)
            ax.bar(x + 0.2, o, 0.38, color=colors)
            ax.set_xticks(x, [style.controller_name(k) for k in kinds], fontsize=8)
            ax.set_title("RMSE " + SYMBOLS[axis])
            ax.set_ylabel("[rad]" if axis == "psi" else "[m]")
            ax.grid(axis="x", visible=False)
        fig.legend(
            handles=[
                Patch(facecolor="white", edgecolor="#444444", hatch="///", label="paper"),
                Patch(color="#444444", label="rovtrack"),
            ],
            loc="outside lower center",
            ncol=2,
        )
        fig.suptitle(title)
    return fig


def navigation_figure(result: SimResult, title: str) -> Figure:
    """What the controller saw beside the truth (a run with ``[sensors]``; docs/ocean.md).

    Left: the desired, the true and the seen horizontal path (plan view, north up). Right:
    the navigation's error ``|seen - true|`` over time, horizontally and in depth (m).
    """
    with style.context():
        fig = Figure(figsize=(11.0, 4.2), layout="constrained")
        fig.suptitle(title)
        path, err = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.2, 1.0]})
        path.plot(result.eta_d[:, 1], result.eta_d[:, 0], "--", color=style.REFERENCE_COLOR,
                  label="desired")  # fmt: skip
        path.plot(result.eta[:, 1], result.eta[:, 0], color="black", lw=1.2, label="true")
        path.plot(result.eta_meas[:, 1], result.eta_meas[:, 0], color="0.55", lw=0.8,
                  label="seen by the controller")  # fmt: skip
        path.set_xlabel("y (east), m")
        path.set_ylabel("x (north), m")
        path.set_aspect("equal", adjustable="datalim")
        path.legend(frameon=False)
        horizontal = np.hypot(*(result.eta_meas[:, :2] - result.eta[:, :2]).T)
        plot_series(err, result.t, horizontal, color="0.3", lw=0.8, label="horizontal position")
        plot_series(err, result.t, np.abs(result.eta_meas[:, 2] - result.eta[:, 2]),
                    color="black", lw=0.8, label="depth")  # fmt: skip
        err.set_xlabel("t, s")
        err.set_ylabel("navigation error |seen − true|, m")
        err.legend(frameon=False)
    return fig
