"""How many processes draw figures, and how they are started (:func:`.render.render`).

Kept apart from the drawing code, which loads matplotlib: a command can start the workers'
fork server (:func:`start_workers_early`) before it loads anything heavy itself.
"""

from __future__ import annotations

import os
import warnings

#: Vector formats offered beside PNG.
VECTOR_FORMATS: tuple[str, ...] = ("pdf", "svg")
#: Environment variable: how many processes draw figures (1: all in this process).
WORKERS_ENV = "ROVTRACK_FIGURE_WORKERS"


class FigureFallbackWarning(UserWarning):
    """Figures could not be drawn in worker processes and were drawn in this process."""


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0)) or 1
    except (AttributeError, OSError):  # not Linux
        return os.cpu_count() or 1


def figure_workers(jobs: int) -> int:
    """How many processes draw ``jobs`` figures: one per core (at most one per figure).

    :data:`WORKERS_ENV` (``ROVTRACK_FIGURE_WORKERS``) overrides the core count; ``1`` draws
    every figure in the calling process.
    """
    wanted = _cores()
    value = os.environ.get(WORKERS_ENV, "").strip()
    if value:
        try:
            wanted = int(value)
        except ValueError:
            wanted = 0
        if wanted < 1:
            warnings.warn(
                f"{WORKERS_ENV}={value!r} is not a number >= 1: drawing figures in one "
                "process per core",
                FigureFallbackWarning,
                stacklevel=2,
            )
            wanted = _cores()
    return max(1, min(wanted, jobs))


#: What the fork server imports (and warms) once for all its workers.
_PRELOAD = ["rovtrack.report._preload"]


def _pool_context():
    """A multiprocessing context safe beside numba's threads: ``forkserver`` (workers fork
    from a fresh server process that has imported matplotlib once), else ``spawn``.

    Never plain ``fork``: the calling process may hold numba's or BLAS's threads and locks.
    """
    import multiprocessing as mp

    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(["__main__", *_PRELOAD])
        return ctx
    return mp.get_context("spawn")


def start_workers_early() -> None:
    """Start the fork server of the figure workers now (when figures will be drawn in
    workers), so that its imports overlap what the caller does meanwhile (simulating, loading
    the runs).

    Optional: :func:`render` starts it anyway. Does nothing where workers are not used or the
    start method is not ``forkserver``.
    """
    if figure_workers(2) < 2:
        return
    try:
        ctx = _pool_context()
        if ctx.get_start_method() == "forkserver":
            from multiprocessing import forkserver

            forkserver.ensure_running()
    except (OSError, ValueError, ImportError):  # render() will fall back and say so
        pass


def _worker_init() -> None:
    # one drawing per core: keep numpy's BLAS (if it threads) from oversubscribing
    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(name, "1")
