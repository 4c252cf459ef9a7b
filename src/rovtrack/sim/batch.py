"""Many runs in one call, metrics only: the interface Monte Carlo and sweeps build on.

``run_batch(loops)`` returns, for each closed loop, exactly what
``compute_metrics(simulate(loop))`` would, without keeping any time series. A run that diverges
does not stop the batch: its entry is :func:`diverged_metrics` (``"diverged": True`` and where).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from ..errors import SimulationDiverged
from ..metrics import compute_metrics
from .loop import ClosedLoop, simulate


def diverged_metrics(exc: SimulationDiverged) -> dict[str, Any]:
    """The metrics entry of a diverged run."""
    return {
        "diverged": True,
        "divergence": {"step": exc.step, "time": exc.time, "reason": exc.reason},
    }


def _python_batch(loops: Sequence[ClosedLoop], workers: int | None = None) -> list[dict[str, Any]]:
    results = []
    for loop in loops:
        try:
            metrics = compute_metrics(simulate(loop))
            metrics["diverged"] = False
        except SimulationDiverged as exc:
            metrics = diverged_metrics(exc)
        results.append(metrics)
    return results


def _compiled_batch(
    loops: Sequence[ClosedLoop], workers: int | None = None
) -> list[dict[str, Any]]:
    from .compiled import batch_metrics  # imports numba: only when asked for

    return batch_metrics(loops, workers)


#: engine name -> batch runner ``(loops, workers) -> list of metrics dicts``.
BATCH_ENGINES: dict[str, Callable[..., list[dict[str, Any]]]] = {
    "python": _python_batch,
    "compiled": _compiled_batch,
}


def run_batch(
    loops: Sequence[ClosedLoop], engine: str | None = None, workers: int | None = None
) -> list[dict[str, Any]]:
    """Metrics of every closed loop in ``loops``, in order.

    Parameters
    ----------
    loops : the runs; they may differ in plant, gains, controller, disturbance, initial state.
    engine : a key of :data:`BATCH_ENGINES`; default the compiled engine, or the Python loop
        for loops it cannot run (named engines never fall back).
    workers : threads to spread the runs over (compiled engine); default all cores.
    """
    from .engines import DEFAULT_ENGINE

    name = engine or DEFAULT_ENGINE
    try:
        runner = BATCH_ENGINES[name]
    except KeyError:
        raise ValueError(
            f"unknown batch engine {name!r} (expected one of: {', '.join(BATCH_ENGINES)})"
        ) from None
    if engine is None and name == "compiled":
        from .compiled import UnsupportedByCompiledEngine

        try:
            return runner(loops, workers)
        except UnsupportedByCompiledEngine:  # e.g. a user-defined controller: reference loop
            return _python_batch(loops, workers)
    return runner(loops, workers)
