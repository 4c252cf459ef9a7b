"""Simulation engines behind one call: ``run_loop(loop, engine)``.

``"python"`` is the plain-Python reference loop (:func:`rovtrack.sim.loop.simulate`), the
executable specification. Other engines register here and must reproduce it.
"""

from __future__ import annotations

from collections.abc import Callable

from .loop import ClosedLoop, simulate
from .result import SimResult

#: engine name -> function running a closed loop to a full result.
ENGINES: dict[str, Callable[[ClosedLoop], SimResult]] = {"python": simulate}

#: The engine used when none is asked for.
DEFAULT_ENGINE = "python"


def run_loop(loop: ClosedLoop, engine: str | None = None) -> SimResult:
    """Simulate ``loop`` with ``engine`` (default :data:`DEFAULT_ENGINE`)."""
    name = engine or DEFAULT_ENGINE
    try:
        runner = ENGINES[name]
    except KeyError:
        raise ValueError(f"unknown engine {name!r} (expected one of: {', '.join(ENGINES)})") from None
    result = runner(loop)
    result.meta["engine"] = name
    return result
