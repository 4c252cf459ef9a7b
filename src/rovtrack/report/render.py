"""Drawing figure sets and saving them (PNG for the screen, PDF or SVG for papers).

A figure set is a list of :class:`FigureJob` (what to draw, its file stem, title and caption),
so callers can show progress; :func:`render` draws and saves them, in worker processes when
the machine has more than one core (see :func:`figure_workers`), else one by one here.

Saving costs more than drawing, so :func:`save_figure` does each step once: the constrained
layout is solved once (at the PNG's resolution) and then frozen for every format, the PNG is
written as a 256-colour palette image (40 % of the RGBA file's size, the same look), and
PDFs embed their fonts without the OpenType layout tables (GSUB, GPOS, GDEF), which a PDF
viewer never reads but which cost most of the font subsetting.
"""

from __future__ import annotations

import io
import os
import pickle
import tempfile
import types
import warnings
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ..store.provenance import rovtrack_version
from . import style
from .workers import (  # noqa: F401  (figure_workers, WORKERS_ENV: part of this module's API)
    VECTOR_FORMATS,
    WORKERS_ENV,
    FigureFallbackWarning,
    _pool_context,
    figure_workers,
)

#: OpenType layout tables left out of fonts embedded in PDF/PS files (text is laid out by
#: matplotlib before embedding; viewers draw glyphs by index and never read these tables).
_LAYOUT_TABLES: tuple[str, ...] = ("GSUB", "GPOS", "GDEF", "BASE", "JSTF", "MATH", "kern")


@dataclass
class FigureJob:
    """One figure to draw: ``draw()`` builds it; it is saved as ``<stem>.<format>``.

    ``draw`` should be picklable (a module-level function or a :func:`functools.partial` of
    one, with picklable arguments) so that a worker process can draw it; a job whose ``draw``
    is not is drawn in the calling process. ``weight`` is a rough relative cost (e.g. the
    number of axes): the heaviest jobs are handed out first, so no worker is left with one
    big figure at the end.
    """

    stem: str
    title: str
    caption: str
    draw: Callable[[], Figure]
    weight: float = 1.0


@dataclass
class FigureFile:
    """A saved figure: its stem, title, caption and the files written (PNG first)."""

    stem: str
    title: str
    caption: str
    paths: list[Path] = field(default_factory=list)

    @property
    def png(self) -> Path:
        """The PNG file."""
        return next(p for p in self.paths if p.suffix == ".png")


def _metadata(fmt: str) -> dict[str, str] | None:
    creator = f"rovtrack {rovtrack_version()} (matplotlib)"
    if fmt == "png":
        return {"Software": creator}
    if fmt == "pdf":
        return {"Creator": creator}
    if fmt == "svg":
        return {"Creator": creator}
    return None


def _freeze_layout(fig: Figure) -> None:
    """Solve the figure's layout once, as the first PNG save would, and keep it.

    ``savefig`` otherwise runs the layout engine (and a dry-run draw) again for every file.
    The layout is solved at :data:`style.PNG_DPI`, the resolution it was always solved at.
    """
    engine = fig.get_layout_engine()
    if engine is None or type(engine).__name__ == "PlaceHolderLayoutEngine":
        return
    dpi = fig.dpi
    fig.dpi = style.PNG_DPI
    try:
        engine.execute(fig)
    finally:
        fig.dpi = dpi
    fig.set_layout_engine(None)
    if fig.get_layout_engine() is not None:  # an rcParam asks for a default engine
        fig.set_layout_engine("none")


def _raw_size(fig: Figure, nbytes: int) -> tuple[int, int] | None:
    """Width and height of the RGBA buffer of ``fig`` at :data:`style.PNG_DPI`.

    The figure's size in pixels is a product of floats that the renderer truncates, so the
    integer size is taken from the buffer's length, within a pixel of the product.
    """
    w, h = (float(v) * style.PNG_DPI for v in fig.get_size_inches())
    for height in sorted({int(h), round(h)}):
        if height > 0 and nbytes % (4 * height) == 0:
            width = nbytes // (4 * height)
            if abs(width - w) <= 1.0:
                return width, height
    return None


#: Colours of a PNG's palette that are taken as they are, the most frequent first (the
#: background, the panes of a 3-D view, grid lines, each line's own colour, ...).
_EXACT_COLOURS = 64


def _palette_image(rgb: np.ndarray):
    """A 256-colour palette image of ``rgb`` (H, W, 3 uint8) that keeps its flat colours.

    The :data:`_EXACT_COLOURS` most frequent colours are kept exactly; the rest of the
    palette is an octree's choice for the anti-aliased edges; every pixel then takes the
    nearest palette colour (computed exactly: Pillow's own mapping rounds colours to 5 bits
    per channel, which turns a 3-D view's light-grey panes white). An image of at most 256
    colours is kept exactly.
    """
    from PIL import Image

    flat = (
        (rgb[..., 0].astype(np.uint32) << 16) | (rgb[..., 1].astype(np.uint32) << 8) | rgb[..., 2]
    ).ravel()
    sample, counts = np.unique(flat[::97], return_counts=True)
    background = sample[counts.argmax()]
    others = flat != background
    colours, where, counts = np.unique(flat[others], return_inverse=True, return_counts=True)
    if colours.size < 256:
        palette = np.concatenate(([background], colours))
    else:
        frequent = colours[np.argsort(counts, kind="stable")[::-1][: _EXACT_COLOURS - 1]]
        octree = Image.fromarray(rgb, mode="RGB").quantize(
            256 - _EXACT_COLOURS, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE
        )
        edges = np.asarray(octree.getpalette()[: 3 * (256 - _EXACT_COLOURS)], dtype=np.uint32)
        edges = (edges[0::3] << 16) | (edges[1::3] << 8) | edges[2::3]
        exact = np.concatenate(([background], frequent))
        palette = np.concatenate((exact, np.setdiff1d(edges, exact)))[:256]

    def channels(keys: np.ndarray) -> np.ndarray:
        return np.stack(((keys >> 16) & 255, (keys >> 8) & 255, keys & 255), axis=1).astype(
            np.int32
        )

    pal, wanted = channels(palette), channels(colours)
    nearest = np.empty(colours.size, dtype=np.uint8)
    for s in range(0, colours.size, 2048):
        d = ((wanted[s : s + 2048, None, :] - pal[None, :, :]) ** 2).sum(axis=2)
        nearest[s : s + 2048] = d.argmin(axis=1)
    index = np.zeros(flat.size, dtype=np.uint8)  # palette entry 0: the background
    index[others] = nearest[where.ravel()]
    image = Image.fromarray(index.reshape(rgb.shape[:2]), mode="P")
    image.putpalette(pal.astype(np.uint8).ravel().tolist())
    return image


def _png(fig: Figure, target: str, metadata: dict[str, str] | None) -> None:
    """Write ``fig`` as a PNG at :data:`style.PNG_DPI`: a 256-colour palette image
    (:func:`_palette_image`) when the figure is opaque, else matplotlib's RGBA PNG."""
    from PIL import PngImagePlugin

    buf = io.BytesIO()
    fig.savefig(buf, format="raw", dpi=style.PNG_DPI)
    data = buf.getbuffer()
    size = _raw_size(fig, data.nbytes)
    rgba = None if size is None else np.frombuffer(data, np.uint8).reshape(size[1], size[0], 4)
    if rgba is None or rgba[..., 3].min() < 255:  # not the size expected, or transparent
        fig.savefig(target, format="png", dpi=style.PNG_DPI, metadata=metadata)
        return
    image = _palette_image(np.ascontiguousarray(rgba[..., :3]))
    info = PngImagePlugin.PngInfo()
    for key, value in (metadata or {}).items():
        info.add_text(key, value)
    image.save(target, format="png", pnginfo=info, dpi=(style.PNG_DPI, style.PNG_DPI))


@cache
def _lean_subset_module() -> types.ModuleType | None:
    """``fontTools.subset`` whose ``load_font`` leaves out :data:`_LAYOUT_TABLES`, or None.

    They are removed before fontTools reads them: its subsetter otherwise decompiles them
    (all of DejaVu Sans' kerning and substitutions) even when told to drop them.
    """
    try:
        from fontTools import subset
    except ImportError:  # pragma: no cover - matplotlib depends on fontTools
        return None

    def load_font(*args, **kwargs):
        font = subset.load_font(*args, **kwargs)
        for tag in _LAYOUT_TABLES:
            if tag in font:
                del font[tag]
        return font

    lean = types.ModuleType("fontTools.subset")

    def __getattr__(name):  # everything else is fontTools' own
        return getattr(subset, name)

    lean.__getattr__ = __getattr__
    lean.load_font = load_font
    return lean


#: At most this many font subsets are remembered (about 30 kB each).
_MAX_SUBSETS = 512
#: Font subsets made in this process: (font file, face, glyphs) -> (font bytes, glyph map).
_SUBSETS: dict[tuple[str, int, frozenset], tuple[bytes, dict]] = {}


def _remembered(get_glyphs_subset, pdf_ps):
    """``get_glyphs_subset`` that makes each distinct subset once per process.

    A figure set asks for the same subsets again and again (a single glyph of DejaVu Sans in
    most PDFs; the same tick-label digits): each took a full parse of the font (30 ms).
    """

    @contextmanager
    def replay(data: bytes, glyph_map: dict):
        from fontTools.ttLib import TTFont

        with TTFont(io.BytesIO(data)) as font:
            yield types.SimpleNamespace(font=font, glyph_index_map=glyph_map)

    def remembered(fontfile, glyphs):
        glyphs = frozenset(glyphs)
        key = (str(fontfile), int(getattr(fontfile, "face_index", 0) or 0), glyphs)
        if key not in _SUBSETS:
            if len(_SUBSETS) >= _MAX_SUBSETS:  # a long session: start again
                _SUBSETS.clear()
            with get_glyphs_subset(fontfile, glyphs) as made:
                data = pdf_ps.font_as_file(made.font).getvalue()
                _SUBSETS[key] = (data, dict(made.glyph_index_map))
        return replay(*_SUBSETS[key])

    return remembered


@contextmanager
def _lean_font_subsetting() -> Iterator[None]:
    """While saving a PDF/PS file, subset its fonts without the OpenType layout tables, and
    each distinct subset once per process (:func:`_remembered`).

    matplotlib subsets each embedded TrueType font with fontTools, which spent most of its
    time on GSUB/GPOS (DejaVu Sans has large ones): about 0.1 s per font, four to six fonts
    per figure. Nothing changes on the page. If matplotlib no longer subsets this way, nothing
    is changed and the files are written as before.
    """
    try:
        from fontTools import subset
        from matplotlib.backends import _backend_pdf_ps as pdf_ps
    except ImportError:  # pragma: no cover
        yield
        return
    lean = _lean_subset_module()
    original = getattr(pdf_ps, "get_glyphs_subset", None)
    if (
        lean is None
        or getattr(pdf_ps, "subset", None) is not subset
        or not callable(original)
        or not callable(getattr(pdf_ps, "font_as_file", None))
    ):
        yield
        return
    pdf_ps.subset = lean
    pdf_ps.get_glyphs_subset = _remembered(original, pdf_ps)
    try:
        yield
    finally:
        pdf_ps.subset = subset
        pdf_ps.get_glyphs_subset = original


def save_figure(fig: Figure, stem: Path, formats: Sequence[str] = ("png", "pdf")) -> list[Path]:
    """Save ``fig`` as ``stem.<fmt>`` for each format, each file written atomically.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure. Its layout is solved once and then kept (the figure has no layout engine
        afterwards).
    stem : Path
        Output path without suffix; its directory is created.
    formats : sequence of str
        ``"png"`` (at :data:`style.PNG_DPI`, palette colours), ``"pdf"``, ``"svg"``.

    Returns
    -------
    list of Path
        The files written, in ``formats`` order.
    """
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    written = []
    with style.context():
        _freeze_layout(fig)
    for fmt in formats:
        target = stem.with_name(f"{stem.name}.{fmt}")
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
        os.close(fd)
        try:
            with style.context():
                if fmt == "png":
                    _png(fig, tmp, _metadata(fmt))
                elif fmt in ("pdf", "ps", "eps"):
                    with _lean_font_subsetting():
                        fig.savefig(tmp, format=fmt, dpi=style.PNG_DPI, metadata=_metadata(fmt))
                else:
                    fig.savefig(tmp, format=fmt, dpi=style.PNG_DPI, metadata=_metadata(fmt))
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
            os.replace(tmp, target)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        written.append(target)
    return written


# --------------------------------------------------------------------------------------------
# drawing a figure set, in worker processes when there are cores for them


def _draw_and_save(draw: Callable[[], Figure], stem: Path, formats: tuple[str, ...]) -> list[Path]:
    """Build one figure and save it (in a worker process, or in this one).

    The figure is left to the garbage collector: ``Figure.clear`` would rebuild every axes'
    ticks first (5 % of the drawing time) only to throw them away.
    """
    return save_figure(draw(), stem, formats)


class _Probe(pickle.Pickler):
    """Pickles a job's callable without its arrays: a cheap test that a worker can take it."""

    def persistent_id(self, obj):
        return id(obj) if isinstance(obj, np.ndarray) else None


def _picklable(job: FigureJob) -> bool:
    try:
        _Probe(io.BytesIO(), protocol=pickle.HIGHEST_PROTOCOL).dump(job.draw)
    except Exception:
        return False
    return True


#: Arrays at least this large go to the workers through :class:`_ArrayStore` files.
_SHARED_MIN_BYTES = 64 * 1024


class _ArrayStore:
    """Hands the jobs' large arrays to the workers once, as ``.npy`` files they memory-map.

    Every figure of a scenario overlays the same runs; pickled with each job, their time
    series went through the pipes once per figure (185 MB for a reproduction). Written once
    into ``directory`` (the page cache), each worker maps them without a copy.
    """

    def __init__(self, directory: Path):
        self.directory = Path(directory)
        self.names: dict[int, str] = {}
        self.keep: list[np.ndarray] = []  # ids stay unique while the arrays live

    def _persistent_id(self, obj):
        if type(obj) is not np.ndarray or obj.dtype.hasobject or obj.nbytes < _SHARED_MIN_BYTES:
            return None
        name = self.names.get(id(obj))
        if name is None:
            name = f"{len(self.names)}.npy"
            np.save(self.directory / name, obj, allow_pickle=False)
            self.names[id(obj)] = name
            self.keep.append(obj)
        return ("rovtrack-array", str(self.directory / name))

    def dumps(self, obj) -> bytes:
        buf = io.BytesIO()
        pickler = pickle.Pickler(buf, protocol=pickle.HIGHEST_PROTOCOL)
        pickler.persistent_id = self._persistent_id
        pickler.dump(obj)
        return buf.getvalue()


class _ArrayLoader(pickle.Unpickler):
    def persistent_load(self, pid):
        kind, path = pid
        if kind != "rovtrack-array":
            raise pickle.UnpicklingError(f"unknown persistent id {kind!r}")
        return np.load(path, mmap_mode="r", allow_pickle=False)


def _draw_stored(payload: bytes, stem: Path, formats: tuple[str, ...]) -> list[Path]:
    """:func:`_draw_and_save` of a job pickled by :class:`_ArrayStore` (in a worker)."""
    return _draw_and_save(_ArrayLoader(io.BytesIO(payload)).load(), stem, formats)


def render(
    jobs: Sequence[FigureJob],
    out_dir: Path,
    vector: str = "pdf",
    on_figure: Callable[[FigureFile], None] | None = None,
    workers: int | None = None,
) -> list[FigureFile]:
    """Draw and save every job into ``out_dir``.

    Figures are drawn by ``workers`` processes (default :func:`figure_workers`): this one
    and ``workers - 1`` worker processes. Each builds and saves whole figures, so the files
    are those a serial run writes. With one worker, or if worker processes cannot be
    started, every figure is drawn here, one after the other (the latter with a
    :class:`FigureFallbackWarning`).

    Parameters
    ----------
    jobs : sequence of FigureJob
        The figures.
    out_dir : Path
        Directory of the files.
    vector : {"pdf", "svg"}
        The vector format written beside each PNG.
    on_figure : callable, optional
        Called with each saved :class:`FigureFile` (for progress display), in this process,
        in the order the figures are finished.
    workers : int, optional
        Number of drawing processes, this one included; default one per core
        (``ROVTRACK_FIGURE_WORKERS``).

    Returns
    -------
    list of FigureFile
        In ``jobs`` order.
    """
    if vector not in VECTOR_FORMATS:
        raise ValueError(f"vector format must be one of {VECTOR_FORMATS}, got {vector!r}")
    jobs = list(jobs)
    formats = ("png", vector)
    out_dir = Path(out_dir)
    n = figure_workers(len(jobs)) if workers is None else max(1, min(workers, len(jobs)))
    done: dict[int, FigureFile] = {}

    def finish(i: int, paths: list[Path]) -> None:
        job = jobs[i]
        done[i] = FigureFile(job.stem, job.title, job.caption, paths)
        if on_figure is not None:
            on_figure(done[i])

    if n > 1:
        _render_parallel(jobs, out_dir, formats, n, finish)
    for i, job in enumerate(jobs):  # serial, or what the workers could not take
        if i not in done:
            finish(i, _draw_and_save(job.draw, out_dir / job.stem, formats))
    return [done[i] for i in range(len(jobs))]


def _render_parallel(jobs, out_dir: Path, formats, n: int, finish) -> None:
    """Draw the jobs in this process and ``n - 1`` worker processes, calling ``finish`` for
    each figure saved.

    The workers take the heaviest jobs first, one at a time; between two of its own figures
    this process hands the next heavy job to a worker that is free, and itself draws the
    lightest one left, so no core waits while figures remain. Jobs left undone (not
    picklable, or the workers could not start) are for the caller to draw. An exception
    raised while drawing a figure is raised here, as in a serial run.
    """
    from collections import deque
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    order = sorted(
        (i for i, job in enumerate(jobs) if _picklable(job)), key=lambda i: -jobs[i].weight
    )
    helpers = min(n - 1, len(order) - 1)
    if helpers < 1:
        return
    try:
        pool = ProcessPoolExecutor(max_workers=helpers, mp_context=_pool_context())
    except (OSError, ValueError, ImportError, NotImplementedError) as exc:
        _fallback(exc)
        return
    shared = None
    queue = deque(order)
    pending: dict = {}

    def collect(block: bool) -> bool:
        """Finish what the workers have done; False if they can no longer work."""
        if not pending:
            return True
        finished, _ = wait(pending, timeout=None if block else 0, return_when=FIRST_COMPLETED)
        for future in finished:
            i = pending.pop(future)
            try:
                paths = future.result()
            except BrokenProcessPool as exc:  # a worker died (killed, out of memory)
                _fallback(exc)
                queue.extend(pending.pop(f) for f in list(pending))
                return False
            finish(i, paths)
        return True

    try:
        try:
            shared = tempfile.TemporaryDirectory(prefix="rovtrack-figures-")
            store = _ArrayStore(Path(shared.name))
        except OSError as exc:
            _fallback(exc)
            return
        working = True
        while queue or pending:
            while working and queue and len(pending) < helpers:
                i = queue.popleft()
                try:
                    payload = store.dumps(jobs[i].draw)
                    future = pool.submit(_draw_stored, payload, out_dir / jobs[i].stem, formats)
                except (OSError, BrokenProcessPool, RuntimeError) as exc:  # workers gone
                    _fallback(exc)
                    queue.appendleft(i)
                    working = False
                    break
                pending[future] = i
            working = collect(block=False) and working
            if queue:  # this process draws the lightest figure left
                i = queue.pop()
                finish(i, _draw_and_save(jobs[i].draw, out_dir / jobs[i].stem, formats))
            elif pending:
                working = collect(block=True) and working
            if not working:
                return  # the caller draws what is left
    finally:
        for future in pending:
            future.cancel()
        pool.shutdown(wait=True, cancel_futures=True)
        if shared is not None:
            shared.cleanup()


def _fallback(exc: BaseException) -> None:
    warnings.warn(
        f"could not draw figures in worker processes ({type(exc).__name__}: {exc}); "
        "drawing them in this process",
        FigureFallbackWarning,
        stacklevel=4,
    )
