"""Simulation engines behind one call: ``run_loop(loop, engine)``; batches: ``run_batch``.

``"python"`` is :func:`rovtrack.sim.loop.simulate`: the step's stages driven from Python, so a
Python-object controller can sit between them. ``"compiled"`` (the default) runs the same
stages in numba's compiled loop (:mod:`rovtrack.sim.kernel`), one run or a batch over cores.
Both run the same laws in the same order; they agree bit for bit (``docs/engine.md``).

With no engine named, a loop whose controller is a Python object runs on the Python engine,
and a warning says so (once per controller kind); naming an engine never falls back.
"""

from __future__ import annotations

import threading
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..control.compiled import quiet_first_class_functions
from ..errors import RovtrackError, SimulationDiverged
from ..metrics import compute_metrics, finish, non_finite_metric
from ..ocean.disturbance import MEMO_SIZE
from .compiling import interruptible
from .layout import (
    FINAL_SIZE,
    I_CTRL_DOF,
    I_DOF,
    I_STEPS,
    I_THRUSTERS,
    OK,
    markers,
    series_width,
    workspace,
)
from .loop import ClosedLoop, controller_dof, result_from_series, simulate
from .pack import UnsupportedByCompiledEngine, pack
from .result import SimResult

#: numba's thread pool takes one parallel launch at a time (its workqueue layer is not
#: re-entrant): batches from several Python threads queue here. Serial calls need no lock.
_POOL_LOCK = threading.Lock()


class EngineFallbackWarning(UserWarning):
    """The default engine could not compile a loop and ran it on the Python engine."""


def _fallback(exc: UnsupportedByCompiledEngine) -> None:
    kind = getattr(exc.obj, "kind", type(exc.obj).__qualname__)
    warnings.warn(
        f"controller {kind!r} is a Python object: running on the Python engine, which calls "
        "it once per step from Python (tens of times slower than the compiled engine; name an "
        "engine to silence this)",
        EngineFallbackWarning,
        stacklevel=3,
    )


def _execute(packed, log_every: int, n_log: int, workers: int | None):
    """Run the kernel on a packed batch; return (series, acc, reason, step, final)."""
    from . import kernel  # imports numba's compiled code: only when a batch runs

    runs = packed.ints.shape[0]
    dof = int(packed.ints[:, I_DOF].max(initial=4))
    m = int(packed.ints[:, I_THRUSTERS].max(initial=1))
    c = int(packed.ints[:, I_CTRL_DOF].max(initial=4))
    series = np.zeros((runs, n_log, series_width(dof, m, c)))
    ws = workspace(packed, MEMO_SIZE)
    reason = np.zeros(runs, dtype=np.int64)
    step = np.zeros(runs, dtype=np.int64)
    final = np.zeros((runs, FINAL_SIZE))
    launch = markers(packed)
    with quiet_first_class_functions():
        return _launch(kernel, packed, ws, log_every, series, reason, step, final, launch, workers)


def _launch(kernel, packed, ws, log_every, series, reason, step, final, launch, workers):
    """:func:`_execute`'s kernel calls: a parallel batch, or one run after another."""
    runs = packed.ints.shape[0]
    threads = _threads(workers)
    if runs > 1 and threads > 1 and launch.plugins is not None:
        _threaded(kernel, packed, ws, log_every, series, reason, step, final, launch, threads)
    elif runs > 1 and threads > 1:
        import numba

        args = (packed, ws, log_every, series, reason, step, final, launch)

        def parallel() -> None:
            numba.set_num_threads(threads)  # per calling thread in numba
            kernel.run_batch(*args)

        with _POOL_LOCK:
            _compiling(kernel.run_batch, args, parallel)
    else:
        for r in range(runs):  # every run has the argument types of run 0: one check
            args = (packed, r, ws, log_every, series[r], final[r], launch)
            if r == 0:
                call = lambda a=args: kernel.run_one(*a)  # noqa: E731
                reason[r], step[r] = _compiling(kernel.run_one, args, call)
            else:
                reason[r], step[r] = kernel.run_one(*args)
    return series, ws.acc, reason, step, final


def _threaded(kernel, packed, ws, log_every, series, reason, step, final, launch, threads):
    """A batch with compiled plugins: :func:`kernel.run_one` (compiled without the GIL) over
    ``threads`` Python threads, after the first run (which may compile) on its own. Each run
    writes only its own rows, so the threads share nothing."""
    from concurrent.futures import ThreadPoolExecutor

    def one(r: int) -> None:
        args = (packed, r, ws, log_every, series[r], final[r], launch)
        reason[r], step[r] = kernel.run_one(*args)

    first = (packed, 0, ws, log_every, series[0], final[0], launch)
    reason[0], step[0] = _compiling(kernel.run_one, first, lambda: kernel.run_one(*first))
    with ThreadPoolExecutor(max_workers=threads) as pool:
        list(pool.map(one, range(1, packed.ints.shape[0])))


def _compiling(dispatcher, args: tuple, call: Callable):
    """``call()``, which calls ``dispatcher(*args)``; when that would compile (no machine code
    for these argument types in this process yet), in a worker thread so that Ctrl-C is not
    held up by LLVM (:func:`.compiling.interruptible`)."""
    if tuple(dispatcher.typeof_pyval(a) for a in args) in dispatcher.overloads:
        return call()
    return interruptible(call)


def _threads(workers: int | None) -> int:
    """Threads for a batch: ``workers`` capped at numba's pool size (default: all of it)."""
    import numba

    limit = numba.config.NUMBA_NUM_THREADS
    return limit if workers is None else max(1, min(int(workers), limit))


def _divergence(loop: ClosedLoop, reason: int, step: int, final: np.ndarray):
    return loop.limits.error(
        reason, float(final[2 * loop.plant.dof]), loop.plant.dof, step, loop.dt
    )


def simulate_compiled(loop: ClosedLoop) -> SimResult:
    """Run ``loop`` with the compiled driver; the same result as :func:`simulate`.

    Raises
    ------
    SimulationDiverged
        As the Python driver, at the same step with the same message.
    UnsupportedByCompiledEngine
        If the controller is a Python object without a compiled law.
    """
    packed = pack([loop])
    series, acc, reason, step, final = _execute(packed, 1, loop.steps, 1)
    if reason[0] != OK:
        raise _divergence(loop, int(reason[0]), int(step[0]), final[0])
    result = result_from_series(loop, series[0], bool(getattr(loop.controller, "has_observer", 0)))
    metrics = _metrics_of_runs([loop], packed, acc, reason, step, final)[0]
    if not metrics.pop("diverged"):  # a non-finite metric: compute_metrics reports it
        result.engine_metrics = metrics
    return result


#: engine name -> function running a closed loop to a full result.
def simulate_python(loop: ClosedLoop) -> SimResult:
    """:func:`~.loop.simulate` in a worker thread, so that Ctrl-C is not held up while its
    stages compile (:func:`.compiling.interruptible`)."""
    return interruptible(simulate, loop)


ENGINES: dict[str, Callable[[ClosedLoop], SimResult]] = {
    "python": simulate_python,
    "compiled": simulate_compiled,
}
#: The engine used when none is asked for.
DEFAULT_ENGINE = "compiled"


def _engine(name: str, table: dict) -> Callable:
    try:
        return table[name]
    except KeyError:
        choices = ", ".join(table)
        raise ValueError(f"unknown engine {name!r} (expected one of: {choices})") from None


def run_loop(loop: ClosedLoop, engine: str | None = None) -> SimResult:
    """Simulate ``loop`` with ``engine`` (default: compiled, or Python for a Python controller).

    ``result.meta["engine"]`` says which engine ran.
    """
    name = engine or DEFAULT_ENGINE
    runner = _engine(name, ENGINES)
    try:
        result = runner(loop)
    except UnsupportedByCompiledEngine as exc:
        if engine is not None:
            raise
        _fallback(exc)
        name, result = "python", simulate_python(loop)
    result.meta["engine"] = name
    return result


# -- batches ------------------------------------------------------------------------------------
def diverged_metrics(exc: SimulationDiverged) -> dict[str, Any]:
    """The metrics entry of a diverged run."""
    return {
        "diverged": True,
        "divergence": {"step": exc.step, "time": exc.time, "reason": exc.reason},
    }


def _python_batch(loops: Sequence[ClosedLoop], workers: int | None = None) -> list[dict]:
    results = []
    for loop in loops:
        try:
            metrics = compute_metrics(simulate_python(loop))
            metrics["diverged"] = False
        except SimulationDiverged as exc:
            metrics = diverged_metrics(exc)
        results.append(metrics)
    return results


def _metrics_of_runs(loops, packed, acc, reason, step, final) -> list[dict[str, Any]]:
    """The kernel's per-run accumulators as metrics dicts (diverged runs: where and why)."""
    out = []
    for r, loop in enumerate(loops):
        if reason[r] != OK:
            out.append(diverged_metrics(_divergence(loop, int(reason[r]), int(step[r]), final[r])))
            continue
        metrics = finish(
            acc[r],
            loop.plant.dof,
            loop.allocator.config.count,
            loop.steps,
            loop.dt,
            bool(getattr(loop.controller, "has_observer", False)),
            controller_dof(loop.controller),
        )
        bad = non_finite_metric(metrics)
        if bad is not None:
            exc = SimulationDiverged(
                loop.steps, loop.steps * loop.dt, f"metric {bad} is non-finite"
            )
            out.append(diverged_metrics(exc))
            continue
        metrics["diverged"] = False
        out.append(metrics)
    return out


def batch_metrics(loops: Sequence[ClosedLoop], workers: int | None = None) -> list[dict]:
    """Metrics of every loop with the compiled driver, no time series kept.

    Each entry equals ``compute_metrics(simulate(loop))`` plus ``"diverged": False``, or
    :func:`diverged_metrics` for a run that diverged. ``workers``: threads (default all of
    numba's); with 1 the batch runs on the calling thread (safe from several threads at once).
    """
    loops = list(loops)
    if not loops:
        return []
    packed = pack(loops)
    _, acc, reason, step, final = _execute(packed, 0, 0, workers)
    return _metrics_of_runs(loops, packed, acc, reason, step, final)


def batch_series(
    loops: Sequence[ClosedLoop], every: int = 10, workers: int | None = None
) -> tuple[list[dict[str, Any]], dict[str, np.ndarray]]:
    """Metrics plus time series decimated to every ``every``-th step, for a batch.

    Returns
    -------
    metrics : as :func:`batch_metrics` (computed over every step, not the decimated ones).
    series : name -> array ``(runs, ceil(n_max / every), width)`` with rows
        ``k = 0, every, 2 every, ...`` (``layout.SERIES_NAMES``; widths of the batch's largest
        vehicle); ``t`` is ``(runs, rows)``. Rows past a run's end (or divergence) are zero.
    """
    from .layout import series_columns

    if every < 1:
        raise ValueError("every must be a positive number of steps")
    loops = list(loops)
    packed = pack(loops)
    n_log = -(-int(packed.ints[:, I_STEPS].max(initial=0)) // every)
    series, acc, reason, step, final = _execute(packed, every, n_log, workers)
    out = _metrics_of_runs(loops, packed, acc, reason, step, final)
    dof = int(packed.ints[:, I_DOF].max(initial=4))
    m = int(packed.ints[:, I_THRUSTERS].max(initial=1))
    c = int(packed.ints[:, I_CTRL_DOF].max(initial=4))
    columns = series_columns(dof, m, c)
    arrays = {name: series[:, :, cols].copy() for name, cols in columns.items()}
    arrays["t"] = (np.arange(n_log) * every)[None, :] * packed.sim[:, :1]
    return out, arrays


#: engine name -> batch runner ``(loops, workers) -> list of metrics dicts``.
BATCH_ENGINES: dict[str, Callable[..., list[dict[str, Any]]]] = {
    "python": _python_batch,
    "compiled": batch_metrics,
}


def run_batch(
    loops: Sequence[ClosedLoop], engine: str | None = None, workers: int | None = None
) -> list[dict[str, Any]]:
    """Metrics of every closed loop in ``loops``, in order.

    Parameters
    ----------
    loops : the runs; they may differ in vehicle, gains, controller, disturbance, initial state.
    engine : a key of :data:`BATCH_ENGINES`; default the compiled engine, or the Python engine
        (with a warning) for loops it cannot run. Named engines never fall back.
    workers : threads to spread the runs over (compiled engine); default all cores.
    """
    runner = _engine(engine or DEFAULT_ENGINE, BATCH_ENGINES)
    try:
        return runner(loops, workers)
    except UnsupportedByCompiledEngine as exc:
        if engine is not None:
            raise
        _fallback(exc)
        return _python_batch(loops, workers)


__all__ = [
    "BATCH_ENGINES",
    "DEFAULT_ENGINE",
    "ENGINES",
    "EngineFallbackWarning",
    "RovtrackError",
    "batch_metrics",
    "batch_series",
    "diverged_metrics",
    "run_batch",
    "run_loop",
    "simulate_compiled",
]
