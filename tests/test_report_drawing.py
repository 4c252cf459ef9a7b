"""Drawing figures fast without losing what a reader sees: min/max decimation per output column,
palette PNGs, fonts embedded without layout tables, figures drawn in worker processes.

Synthetic runs (no simulation) keep this quick; the figures are those of ``rovtrack plot``.
"""

from __future__ import annotations

import io
import warnings
from functools import partial
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from PIL import Image
from typer.testing import CliRunner

from rovtrack.report import decimate, figures, render, style, workers
from rovtrack.report.decimate import MinMaxLine, column_of, extrema_indices, plot_series
from rovtrack.report.figures import Trace
from rovtrack.report.plans import run_figure_jobs
from rovtrack.sim.result import SimResult

rng = np.random.default_rng(20260)


def _result(steps: int = 4000, observer: bool = True, m: int = 8) -> SimResult:
    """A run-shaped result: smooth signals, chattering, a spike and stretches at a limit."""
    t = np.arange(steps) * 0.01
    wave = np.sin(2 * np.pi * t[:, None] / 40.0 + np.arange(4))
    eta_d = np.column_stack((t, 0.5 * t, 2 + 0 * t, 0 * t))
    eta = eta_d - 0.05 * wave
    u = 3000.0 * np.sin(2 * np.pi * t[:, None] / 30.0 + np.arange(m))
    u = np.clip(u + rng.normal(0, 50, (steps, m)), -2500.0, 2500.0)
    u[steps // 3, 1] = -2400.0  # a one-sample spike
    sat = np.abs(u) >= 2500.0
    zeros = np.zeros((steps, 4))
    tau_l = 1000.0 * wave
    return SimResult(
        t=t,
        eta=eta,
        nu=zeros,
        eta_d=eta_d,
        eta_d_dot=np.column_stack((1 + 0 * t, 0.5 + 0 * t, 0 * t, 0 * t)),
        error=eta_d - eta,
        u_cmd=u,
        u=u,
        saturated=sat,
        tau_c=zeros,
        tau_T=zeros,
        tau_d=zeros,
        tau_L=tau_l,
        tau_hat_L=tau_l + rng.normal(0, 5, (steps, 4)) if observer else None,
        meta={"dt": 0.01, "lower": [-2500.0] * m, "upper": [2500.0] * m},
    )


def _jobs(observer: bool = True):
    trace = Trace("NDO-STDSMC", _result(observer=observer), style.controller_color("ndo-stdsmc"))
    return run_figure_jobs([trace], "synthetic")


def _pixels(path: Path) -> np.ndarray:
    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"), dtype=np.int16)


# ---------------------------------------------------------------------------- decimation


def _per_column(columns: np.ndarray, y: np.ndarray, keep: np.ndarray | None = None):
    """{column: (first, last, min, max)} of the samples (or of ``keep`` of them)."""
    if keep is not None:
        columns, y = columns[keep], y[keep]
    out = {}
    for c in np.unique(columns):
        v = y[columns == c]
        out[int(c)] = (v[0], v[-1], v.min(), v.max())
    return out


def test_a_spike_survives_decimation_at_any_width():
    t = np.arange(16_000) * 0.01
    y = np.sin(t / 7.0)
    for k, value in ((7_777, 5.0), (123, -4.0), (15_999, 3.0)):
        spiky = y.copy()
        spiky[k] = value
        for width in (7, 150, 600, 1_999, 4_000):
            columns = column_of(t / t[-1] * width, 1.0)
            keep = extrema_indices(columns, spiky)
            assert k in keep, (k, width)
            assert keep.size <= 4 * (width + 1)


def test_decimated_series_keeps_each_columns_first_last_min_and_max():
    y = np.cumsum(rng.normal(size=20_000))  # a random walk: extremes everywhere
    x = np.sort(rng.uniform(0.0, 100.0, size=y.size))
    for width in (50, 640, 2_500):
        columns = column_of(x / 100.0 * width, 1.0)
        keep = extrema_indices(columns, y)
        assert np.all(np.diff(keep) > 0)  # time order, no repeats
        assert keep.size <= 4 * np.unique(columns).size
        assert _per_column(columns, y, keep) == _per_column(columns, y)


def _ink_extent(img: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per pixel column, the top and bottom row at least half inked (-1 where blank)."""
    ink = (img < 128).any(axis=2)
    rows = np.arange(ink.shape[0])[:, None]
    top = np.where(ink.any(axis=0), np.where(ink, rows, ink.shape[0]).min(axis=0), -1)
    bottom = np.where(ink.any(axis=0), np.where(ink, rows, -1).max(axis=0), -1)
    return top, bottom


def _line_png(line_type, x, y) -> tuple[np.ndarray, Line2D]:
    fig = Figure(figsize=(4.0, 2.0), dpi=100)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_axis_off()
    line = line_type(x, y, color="black", lw=1.0)
    ax.add_line(line)
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(-60, 60)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    buf.seek(0)
    return np.asarray(Image.open(buf).convert("RGB"), dtype=np.int16), line


def test_a_decimated_line_draws_what_every_sample_draws():
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    x = np.arange(30_000) * 0.01
    y = 20 * np.sin(x / 9.0) + rng.normal(0, 3, x.size)  # a chattering envelope
    y[11_111] = 55.0  # a one-sample spike
    y[20_000:21_000] = 40.0  # a stretch at a limit
    full, _ = _line_png(Line2D, x, y)
    fast, line = _line_png(MinMaxLine, x, y)
    (top_a, bottom_a), (top_b, bottom_b) = _ink_extent(full), _ink_extent(fast)
    # the spike's and the plateau's rows are inked in the same pixel columns
    to_pixel = line.get_transform().transform
    spike = int(to_pixel((x[11_111], 0.0))[0])
    plateau = slice(int(to_pixel((x[20_000], 0.0))[0]) + 1, int(to_pixel((x[20_999], 0.0))[0]))
    assert top_a[spike] == top_b[spike] == top_a.min() == top_b.min()
    assert np.array_equal(top_a[plateau], top_b[plateau])
    # the envelope: the same rows in (nearly) every column; a handful of columns differ where
    # a steep segment's stroke spills into the next one
    same = (np.abs(top_a - top_b) <= 2) & (np.abs(bottom_a - bottom_b) <= 2)
    assert same.mean() >= 0.98
    assert (np.abs(full - fast).max(axis=2) > 64).mean() < 0.005
    # far fewer points were drawn (400 pixel columns), and the data are still every sample
    renderer = FigureCanvasAgg(line.figure).get_renderer()
    drawn = line.draw_indices(renderer)
    assert drawn is not None and drawn.size <= 4 * 2 * 401 < x.size / 4
    assert line.get_xdata().size == x.size


def test_vector_files_are_decimated_at_VECTOR_DPI(monkeypatch):
    drawn = []
    original = MinMaxLine.draw_indices

    def record(self, renderer):
        idx = original(self, renderer)
        drawn.append((type(renderer).__name__, None if idx is None else idx.size))
        return idx

    monkeypatch.setattr(MinMaxLine, "draw_indices", record)
    x = np.arange(200_000) * 0.001
    fig = Figure(figsize=(3.0, 2.0))
    ax = fig.add_axes((0, 0, 1, 1))
    plot_series(ax, x, np.sin(x) + rng.normal(0, 0.1, x.size))
    ax.set_xlim(x[0], x[-1])
    fig.savefig(io.BytesIO(), format="png", dpi=150)
    fig.savefig(io.BytesIO(), format="pdf")
    fig.savefig(io.BytesIO(), format="svg")
    (agg, png), (_, pdf), (_, svg) = drawn
    assert agg == "RendererAgg" and png <= 4 * (3 * 150 * decimate.RASTER_COLUMNS_PER_PIXEL + 1)
    columns = 3 * decimate.VECTOR_DPI
    assert 2 * columns <= pdf <= 4 * (columns + 1) and svg == pdf  # finer than the PNG
    assert pdf > png


def test_series_that_cannot_be_decimated_are_drawn_whole():
    fig = Figure()
    ax = fig.add_subplot()
    backwards = plot_series(ax, np.arange(100.0)[::-1], np.arange(100.0))
    gap = plot_series(ax, np.arange(100.0), np.where(np.arange(100) == 50, np.nan, 1.0))
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    x = np.arange(20_000.0)
    markers = plot_series(ax, x, np.sin(x), marker="o")
    steps = plot_series(ax, x, np.sin(x), drawstyle="steps-post")
    plain = plot_series(ax, x, np.sin(x))
    renderer = FigureCanvasAgg(fig).get_renderer()
    assert backwards.draw_indices(renderer) is None and gap.draw_indices(renderer) is None
    assert markers.draw_indices(renderer) is None and steps.draw_indices(renderer) is None
    assert plain.draw_indices(renderer) is not None


# ---------------------------------------------------------------------------- saving


@pytest.mark.parametrize("stem", ["thrusters", "paths"])
def test_png_is_a_palette_image_that_looks_like_matplotlibs(tmp_path, stem):
    job = next(j for j in _jobs() if j.stem == stem)
    fig = job.draw()
    (png,) = render.save_figure(fig, tmp_path / stem, ("png",))
    reference = tmp_path / "reference.png"
    fig.savefig(reference, dpi=style.PNG_DPI)  # layout already fixed: the same picture
    with Image.open(png) as im:
        assert im.mode == "P" and im.info["dpi"] == pytest.approx((style.PNG_DPI,) * 2, rel=1e-3)
        assert im.text["Software"].startswith("rovtrack")
    ours, theirs = _pixels(png), _pixels(reference)
    assert ours.shape == theirs.shape
    # the flat colours (background, the 3-D view's grey panes, grid, lines) are exact
    rgb = theirs.astype(np.int64)
    keys = (rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2]
    values, counts = np.unique(keys, return_counts=True)
    flat = np.isin(keys, values[np.argsort(counts)[::-1][:32]])
    assert flat.mean() > 0.9
    assert np.array_equal(ours[flat], theirs[flat])
    # the anti-aliased edges within a few levels
    diff = np.abs(ours - theirs).max(axis=2)
    assert diff.max() <= 64 and (diff > 16).mean() < 0.001
    assert png.stat().st_size < 0.6 * reference.stat().st_size


def test_a_palette_image_of_few_colours_is_exact():
    rgb = np.full((40, 60, 3), 255, dtype=np.uint8)
    rgb[10:20, 5:50] = (0, 114, 178)
    rgb[25:30, :, :] = np.arange(60, dtype=np.uint8)[:, None] * 2  # 60 greys
    image = render._palette_image(rgb)
    assert image.mode == "P"
    assert np.array_equal(np.asarray(image.convert("RGB")), rgb)


def test_pdf_fonts_are_embedded_without_layout_tables(tmp_path):
    from matplotlib.backends import _backend_pdf_ps

    seen = []
    original = _backend_pdf_ps.font_as_file

    def capture(font):
        seen.append(sorted(font.keys()))
        return original(font)

    job = next(j for j in _jobs() if j.stem == "errors")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(_backend_pdf_ps, "font_as_file", capture)
        (pdf,) = render.save_figure(job.draw(), tmp_path / "errors", ("pdf",))
    assert pdf.read_bytes()[:5] == b"%PDF-" and seen
    for tables in seen:
        assert "glyf" in tables and "cmap" in tables
        assert not {"GSUB", "GPOS", "GDEF"} & set(tables)
    # matplotlib's own use of fontTools is left as it was outside our saves
    assert _backend_pdf_ps.subset.load_font is not render._lean_subset_module().load_font


# ---------------------------------------------------------------------------- rendering


def test_workers_draw_the_files_a_serial_run_draws(tmp_path):
    jobs = _jobs()
    seen = []
    serial = render.render(jobs, tmp_path / "serial", workers=1)
    parallel = render.render(jobs, tmp_path / "parallel", on_figure=seen.append, workers=2)
    assert [f.stem for f in parallel] == [j.stem for j in jobs] == [f.stem for f in serial]
    assert sorted(f.stem for f in seen) == sorted(j.stem for j in jobs)
    for a, b in zip(serial, parallel, strict=True):
        assert (
            [p.name for p in a.paths]
            == [p.name for p in b.paths]
            == [
                f"{a.stem}.png",
                f"{a.stem}.pdf",
            ]
        )
        assert np.array_equal(_pixels(a.png), _pixels(b.png)), a.stem
        assert b.paths[1].read_bytes()[:5] == b"%PDF-"


def test_jobs_a_worker_cannot_take_are_drawn_here(tmp_path):
    jobs = _jobs()[:2]
    trace = Trace("mine", _result(), "black")
    jobs.append(render.FigureJob("local", "t", "c", lambda: figures.errors_figure([trace], "")))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no fallback warning: the others went to workers
        files = render.render(jobs, tmp_path, workers=2)
    assert [f.stem for f in files] == [jobs[0].stem, jobs[1].stem, "local"]
    assert all(p.stat().st_size > 1000 for f in files for p in f.paths)


def test_without_worker_processes_figures_are_drawn_here(tmp_path, monkeypatch):
    def no_processes():
        raise OSError("no semaphores here")

    monkeypatch.setattr(render, "_pool_context", no_processes)
    with pytest.warns(render.FigureFallbackWarning, match="no semaphores here"):
        files = render.render(_jobs(observer=False), tmp_path, vector="svg", workers=2)
    assert [f.stem for f in files] == ["paths", "errors", "thrusters", "chattering"]
    assert all(p.stat().st_size > 1000 for f in files for p in f.paths)


def test_an_error_drawing_in_a_worker_reaches_the_caller(tmp_path):
    no_observer = Trace("DSMC", _result(observer=False), "black")
    bad = partial(figures.disturbance_figure, no_observer, "t")
    # the heaviest job goes to the worker process; this process draws the lighter one
    jobs = _jobs()[:1] + [render.FigureJob("bad", "t", "c", bad, weight=100.0)]
    with pytest.raises(ValueError, match="no disturbance observer") as raised:
        render.render(jobs, tmp_path, workers=2)
    assert type(raised.value.__cause__).__name__ == "_RemoteTraceback"  # from the worker
    assert (tmp_path / "paths.png").exists()  # drawn here meanwhile


def test_figure_workers_follow_the_free_cores_and_the_environment(monkeypatch):
    monkeypatch.delenv(render.WORKERS_ENV, raising=False)
    monkeypatch.setattr(workers, "_cores", lambda: 4)
    monkeypatch.setattr(workers, "busy_cores", lambda: 0.0)  # an idle machine
    assert render.figure_workers(1) == 1 and render.figure_workers(100) == 4
    monkeypatch.setattr(workers, "busy_cores", lambda: 2.7)  # others keep 3 cores busy
    assert render.figure_workers(100) == 1
    monkeypatch.setattr(workers, "busy_cores", lambda: 9.0)
    assert render.figure_workers(100) == 1  # always one: this process
    monkeypatch.setenv(render.WORKERS_ENV, "1")
    assert render.figure_workers(12) == 1
    monkeypatch.setenv(render.WORKERS_ENV, "3")  # whatever the load
    assert render.figure_workers(12) == 3 and render.figure_workers(2) == 2
    monkeypatch.setenv(render.WORKERS_ENV, "many")
    monkeypatch.setattr(workers, "busy_cores", lambda: 0.0)
    with pytest.warns(render.FigureFallbackWarning):
        assert render.figure_workers(100) == 4


def test_busy_cores_reads_the_run_queue_and_the_load(monkeypatch, tmp_path):
    loadavg = tmp_path / "loadavg"
    monkeypatch.setattr(workers, "_LOADAVG", str(loadavg))
    for text, busy in (
        ("0.10 0.20 0.30 1/200 999", 0.0),  # only this process runs
        ("3.20 2.00 2.00 3/200 999", 2.0),  # two others run now
        ("0.50 1.00 1.00 4/200 999", 0.5),  # three just started: the load says half a core
    ):
        loadavg.write_text(text)
        monkeypatch.setattr(workers, "_load_sample", None)
        assert workers.busy_cores() == pytest.approx(busy)
    loadavg.write_text("9.0 9.0 9.0 9/200 999")
    assert workers.busy_cores() == pytest.approx(0.5)  # one sample serves for a while
    monkeypatch.setattr(workers, "_load_sample", None)
    monkeypatch.setattr(workers, "_LOADAVG", str(tmp_path / "missing"))
    assert workers.busy_cores() == 0.0


def test_plot_says_what_it_draws(tmp_path):
    import re

    from rovtrack.cli import app
    from rovtrack.runs import run_scenario, save_run
    from rovtrack.scenario import builtin_path, load_scenario

    text = builtin_path("scenario-b").read_text(encoding="utf-8")
    short = tmp_path / "short.toml"
    short.write_text(re.sub(r"(?m)^duration\s*=.*$", "duration = 2.0", text), encoding="utf-8")
    sc = load_scenario(str(short))
    run_dir = tmp_path / "run"
    save_run(run_scenario(sc, "ndo-stdsmc", "python"), run_dir)
    res = CliRunner().invoke(app, ["plot", str(run_dir), "--out", str(tmp_path / "figs")])
    assert res.exit_code == 0, res.output
    assert "drawing 5 figures" in res.output  # on stderr, before the wait
    assert len(list((tmp_path / "figs").glob("*.png"))) == 5
