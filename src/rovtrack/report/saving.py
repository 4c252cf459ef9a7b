"""Saving one figure: PNG for the screen, PDF or SVG for papers, each file written atomically.

Saving costs more than drawing, so :func:`save_figure` does each step once: the constrained
layout is solved once (at the PNG's resolution) and then frozen for every format, the PNG is
written as a 256-colour palette image (40 % of the RGBA file's size, the same look), and
PDFs embed their fonts without the OpenType layout tables (GSUB, GPOS, GDEF), which a PDF
viewer never reads but which cost most of the font subsetting.
"""

from __future__ import annotations

import io
import os
import tempfile
import types
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from functools import cache
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ..store.provenance import rovtrack_version
from . import style

#: OpenType layout tables left out of fonts embedded in PDF/PS files (text is laid out by
#: matplotlib before embedding; viewers draw glyphs by index and never read these tables).
_LAYOUT_TABLES: tuple[str, ...] = ("GSUB", "GPOS", "GDEF", "BASE", "JSTF", "MATH", "kern")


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
