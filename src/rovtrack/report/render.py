"""Drawing figure sets (PNG for the screen, PDF or SVG for papers).

A figure set is a list of :class:`FigureJob` (what to draw, its file stem, title and caption),
so callers can show progress; :func:`render` draws and saves them, in worker processes when
the machine has more than one core (see :func:`figure_workers`), else one by one here. Each
figure is saved by :func:`.saving.save_figure` (re-exported here).
"""

from __future__ import annotations

import io
import pickle
import tempfile
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .saving import (  # noqa: F401  (save_figure and the PNG writer: part of this module's API)
    _lean_subset_module,
    _palette_image,
    save_figure,
)
from .workers import (  # noqa: F401  (figure_workers, WORKERS_ENV: part of this module's API)
    VECTOR_FORMATS,
    WORKERS_ENV,
    FigureFallbackWarning,
    _pool_context,
    figure_workers,
)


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
