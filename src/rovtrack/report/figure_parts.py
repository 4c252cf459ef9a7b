"""What the figure modules share: :class:`Trace` (a run as drawn), the trajectory's transition
marks, highlighted windows and the time axis (:mod:`.figures`, :mod:`.thrust_figures`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..sim.result import SimResult
from . import style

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
