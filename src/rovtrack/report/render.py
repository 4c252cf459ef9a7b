"""Drawing figure sets and saving them (PNG for the screen, PDF or SVG for papers).

A figure set is a list of :class:`FigureJob` (what to draw, its file stem, title and caption),
so callers can show progress; :func:`render` draws and saves them one by one.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from matplotlib.figure import Figure

from ..provenance import rovtrack_version
from . import style

#: Vector formats offered beside PNG.
VECTOR_FORMATS: tuple[str, ...] = ("pdf", "svg")


@dataclass
class FigureJob:
    """One figure to draw: ``draw()`` builds it; it is saved as ``<stem>.<format>``."""

    stem: str
    title: str
    caption: str
    draw: Callable[[], Figure]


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


def save_figure(fig: Figure, stem: Path, formats: Sequence[str] = ("png", "pdf")) -> list[Path]:
    """Save ``fig`` as ``stem.<fmt>`` for each format, each file written atomically.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    stem : Path
        Output path without suffix; its directory is created.
    formats : sequence of str
        ``"png"`` (at :data:`style.PNG_DPI`), ``"pdf"``, ``"svg"``.

    Returns
    -------
    list of Path
        The files written, in ``formats`` order.
    """
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    written = []
    for fmt in formats:
        target = stem.with_name(f"{stem.name}.{fmt}")
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
        os.close(fd)
        try:
            with style.context():
                fig.savefig(tmp, format=fmt, dpi=style.PNG_DPI, metadata=_metadata(fmt))
                if fig.get_layout_engine() is not None:
                    # The layout is solved by the first save; keep it for the other formats.
                    fig.set_layout_engine("none")
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
            os.replace(tmp, target)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        written.append(target)
    return written


def render(
    jobs: Sequence[FigureJob],
    out_dir: Path,
    vector: str = "pdf",
    on_figure: Callable[[FigureFile], None] | None = None,
) -> list[FigureFile]:
    """Draw and save every job into ``out_dir``.

    Parameters
    ----------
    jobs : sequence of FigureJob
        The figures.
    out_dir : Path
        Directory of the files.
    vector : {"pdf", "svg"}
        The vector format written beside each PNG.
    on_figure : callable, optional
        Called with each saved :class:`FigureFile` (for progress display).

    Returns
    -------
    list of FigureFile
    """
    if vector not in VECTOR_FORMATS:
        raise ValueError(f"vector format must be one of {VECTOR_FORMATS}, got {vector!r}")
    done = []
    for job in jobs:
        fig = job.draw()
        try:
            paths = save_figure(fig, Path(out_dir) / job.stem, ("png", vector))
        finally:
            fig.clear()
        saved = FigureFile(job.stem, job.title, job.caption, paths)
        done.append(saved)
        if on_figure is not None:
            on_figure(saved)
    return done
