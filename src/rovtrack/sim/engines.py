"""Simulation engines behind one call: ``run_loop(loop, engine)``.

``"python"`` is the plain-Python reference loop (:func:`rovtrack.sim.loop.simulate`), the
executable specification. ``"compiled"`` (the default) is the numba kernel of
:mod:`rovtrack.sim.compiled`, which reproduces it operation by operation (``docs/engine.md``).
Other engines register here and must reproduce it.
"""

from __future__ import annotations

from collections.abc import Callable

from .loop import ClosedLoop, simulate
from .result import SimResult


def _compiled(loop: ClosedLoop) -> SimResult:
    from .compiled import simulate_compiled  # imports numba: only when asked for

    return simulate_compiled(loop)


#: engine name -> function running a closed loop to a full result.
ENGINES: dict[str, Callable[[ClosedLoop], SimResult]] = {"python": simulate, "compiled": _compiled}

#: The engine used when none is asked for.
DEFAULT_ENGINE = "compiled"


def run_loop(loop: ClosedLoop, engine: str | None = None) -> SimResult:
    """Simulate ``loop`` with ``engine``.

    With ``engine=None`` the default engine runs the loop, unless the loop holds a component it
    cannot run (e.g. a user-defined controller): then the Python reference loop does, and
    ``result.meta["engine"]`` says which engine ran. Naming an engine never falls back.
    """
    name = engine or DEFAULT_ENGINE
    try:
        runner = ENGINES[name]
    except KeyError:
        choices = ", ".join(ENGINES)
        raise ValueError(f"unknown engine {name!r} (expected one of: {choices})") from None
    if engine is None and name == "compiled":
        from .compiled import UnsupportedByCompiledEngine

        try:
            result = runner(loop)
        except UnsupportedByCompiledEngine:
            name, result = "python", simulate(loop)
    else:
        result = runner(loop)
    result.meta["engine"] = name
    return result
