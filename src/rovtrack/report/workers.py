"""How many processes draw figures, and how they are started (:func:`.render.render`).

Kept apart from the drawing code, which loads matplotlib: a command can start the workers'
fork server (:func:`start_workers_early`) before it loads anything heavy itself.
"""

from __future__ import annotations

import os
import time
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


#: The kernel's load figures (Linux).
_LOADAVG = "/proc/loadavg"
#: How long a sample of the machine's load is reused, s.
_LOAD_SAMPLE_S = 30.0
_load_sample: tuple[float, float] | None = None  # (monotonic time, busy cores)


def busy_cores() -> float:
    """How many cores other processes keep busy: the smaller of the tasks runnable now (less
    this one) and the 1-minute load average, from ``/proc/loadavg`` (0 where there is none).

    Sampled at most every 30 s, so that one command decides once.
    """
    global _load_sample
    now = time.monotonic()
    if _load_sample is not None and now - _load_sample[0] < _LOAD_SAMPLE_S:
        return _load_sample[1]
    try:
        with open(_LOADAVG, encoding="ascii") as fh:
            fields = fh.read().split()
        busy = max(0.0, min(float(fields[3].split("/")[0]) - 1.0, float(fields[0])))
    except (OSError, ValueError, IndexError):
        busy = 0.0
    _load_sample = (now, busy)
    return busy


def figure_workers(jobs: int) -> int:
    """How many processes draw ``jobs`` figures (the caller's included): one per core that
    other processes leave free (:func:`busy_cores`; a core counts as taken when it is more
    than half busy), at least one, at most one per figure.

    A second process pays for itself only on an idle core: on a machine busy with other work
    it costs the start of a worker (a second matplotlib) and gains no time, as ``make -l``
    knows. :data:`WORKERS_ENV` (``ROVTRACK_FIGURE_WORKERS``) sets the number whatever the
    load; ``1`` draws every figure in the calling process.
    """
    value = os.environ.get(WORKERS_ENV, "").strip()
    if value:
        try:
            wanted = int(value)
        except ValueError:
            wanted = 0
        if wanted >= 1:
            return max(1, min(wanted, jobs))
        warnings.warn(
            f"{WORKERS_ENV}={value!r} is not a number >= 1: drawing figures in one "
            "process per free core",
            FigureFallbackWarning,
            stacklevel=2,
        )
    free = _cores() - int(busy_cores() + 0.5)
    return max(1, min(free, jobs))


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
