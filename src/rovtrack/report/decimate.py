"""Long time series drawn at the resolution of the file: each output column keeps its extremes.

A run logs every step (16,000 samples for 160 s at dt = 0.01 s), far more than a figure has
columns: an axes 4 in wide is 600 pixels at 150 dpi. :class:`MinMaxLine` draws, for each
column of the output, the column's first, lowest, highest and last sample, in time order
(the "M4" reduction). Within a column the drawn line then spans exactly the samples' range,
and the segments between columns are the original ones, so a one-sample spike, a stretch at
a thrust limit or a chattering envelope look as they would with every sample drawn.

The column width is decided when the figure is drawn, from the axes' size in that output:

- raster output (PNG): half a pixel (:data:`RASTER_COLUMNS_PER_PIXEL`), so that a stroke's
  width, which spills into the next pixel, follows the samples too;
- vector output (PDF, SVG): 1/:data:`VECTOR_DPI` inch, finer than print needs.

A series is drawn whole when that would not drop at least a tenth of its samples, when its
times are not in order or a value is not finite, or when it has markers or a step style
(where every sample shows). The line's data (``get_xdata`` /
``get_ydata``) stay every sample.
"""

from __future__ import annotations

import numpy as np
from matplotlib.lines import Line2D

#: Columns per pixel of a series drawn in a raster file (PNG).
RASTER_COLUMNS_PER_PIXEL = 2
#: Columns per inch of a series drawn in a vector file (PDF/SVG).
VECTOR_DPI = 600


def extrema_indices(columns: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The samples to draw: the first, last, lowest and highest of each column, in order.

    Parameters
    ----------
    columns : (n,) array of int
        Each sample's output column, non-decreasing (the samples are in time order).
    y : (n,) array of float
        The values, finite.

    Returns
    -------
    ndarray of int
        Sorted, unique sample indices: at most 4 per column (the earliest of equal extremes).
    """
    columns = np.asarray(columns)
    y = np.asarray(y)
    n = y.size
    if n <= 4:
        return np.arange(n)
    first = np.flatnonzero(np.concatenate(([True], columns[1:] != columns[:-1])))
    last = np.concatenate((first[1:] - 1, [n - 1]))
    group = np.repeat(np.arange(first.size), np.diff(np.concatenate((first, [n]))))
    index = np.arange(n)
    lowest = np.minimum.reduceat(
        np.where(y == np.minimum.reduceat(y, first)[group], index, n), first
    )
    highest = np.minimum.reduceat(
        np.where(y == np.maximum.reduceat(y, first)[group], index, n), first
    )
    keep = np.zeros(n, dtype=bool)
    keep[first] = keep[last] = keep[lowest] = keep[highest] = True
    return np.flatnonzero(keep)


def column_of(x_display: np.ndarray, pixels_per_unit: float) -> np.ndarray:
    """Output column of each display coordinate (``pixels_per_unit`` columns per unit)."""
    return np.floor(np.asarray(x_display) * pixels_per_unit).astype(np.int64)


class MinMaxLine(Line2D):
    """A :class:`~matplotlib.lines.Line2D` of a time series drawn through its extremes per
    output column (see the module docstring). ``x`` must be non-decreasing; otherwise, or if
    a value is not finite, every sample is drawn."""

    def columns_per_unit(self, renderer) -> float:
        """Output columns per display unit: :data:`RASTER_COLUMNS_PER_PIXEL` for a raster
        renderer (whose unit is a pixel), else :data:`VECTOR_DPI` per inch."""
        from matplotlib.backends.backend_agg import RendererAgg

        if isinstance(renderer, RendererAgg):
            return float(RASTER_COLUMNS_PER_PIXEL)
        return VECTOR_DPI / float(self.figure.dpi)

    def draw_indices(self, renderer) -> np.ndarray | None:
        """The samples drawn by ``renderer``, or None for all of them."""
        try:
            x = np.asarray(self.get_xdata(orig=True), dtype=float)
            y = np.asarray(self.get_ydata(orig=True), dtype=float)
        except (TypeError, ValueError):  # units (dates, categories): draw as given
            return None
        if x.ndim != 1 or x.shape != y.shape or x.size <= 8:
            return None
        if self.get_drawstyle() != "default" or str(self.get_marker()) not in ("None", "", " "):
            return None  # steps or markers: every sample is seen
        if not (np.isfinite(x).all() and np.isfinite(y).all() and (np.diff(x) >= 0).all()):
            return None
        xy = self.get_transform().transform(np.column_stack((x, y)))
        idx = extrema_indices(column_of(xy[:, 0], self.columns_per_unit(renderer)), y)
        return None if idx.size >= 0.9 * x.size else idx

    def draw(self, renderer):
        idx = self.draw_indices(renderer) if self.get_visible() else None
        if idx is None:
            return super().draw(renderer)
        x, y = self.get_xdata(orig=True), self.get_ydata(orig=True)
        self.set_data(np.asarray(x)[idx], np.asarray(y)[idx])
        try:
            return super().draw(renderer)
        finally:
            self.set_data(x, y)
            self.stale = False


def plot_series(ax, x, y, **kwargs) -> MinMaxLine:
    """Add a :class:`MinMaxLine` of ``y`` over time ``x`` to ``ax`` (like ``ax.plot``)."""
    line = MinMaxLine(x, y, **kwargs)
    ax.add_line(line)
    ax.autoscale_view()
    return line
