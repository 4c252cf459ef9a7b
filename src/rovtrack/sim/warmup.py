"""Compile the engine ahead of time: ``rovtrack compile`` (and ``make run``'s set-up).

Each kernel variant (:class:`~.layout.Markers`: the laws one launch needs) is compiled the
first time a run needs it and then loaded from numba's disk cache. :func:`compile_engine`
runs a few steps of representative scenarios so that the variants they need are in the cache
before a user's first real run; it compiles nothing the cache already has.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from typing import NamedTuple

#: Steps each warm-up run takes (the compiled code does not depend on the count).
STEPS = 5


class Variant(NamedTuple):
    """One warm-up: a built-in scenario, a controller, how it is run, and what it covers."""

    scenario: str
    controller: str
    engine: str  # "compiled" (one run), "batch" (two runs on two threads) or "python"
    what: str


#: What ``reproduce`` needs: the paper's scenarios on the 4- and 6-DoF plants.
PAPER: tuple[Variant, ...] = (
    Variant("scenario-b", "ndo-stdsmc", "compiled", "the paper's 4-DoF plant"),
    Variant("bluerov2-helix", "ndo-stdsmc", "compiled", "6-DoF plants"),
)
#: Everything else a command may launch: realistic oceans, baselines, redistributed
#: allocation, parallel batches and the Python engine.
EVERYTHING: tuple[Variant, ...] = (
    *PAPER,
    Variant("scenario-b-real", "ndo-stdsmc", "compiled", "a realistic ocean"),
    Variant("scenario-b", "pid", "compiled", "the PID baselines"),
    Variant("scenario-b", "ndo-stdsmc", "batch", "parallel batches (Monte Carlo, tuning)"),
    Variant("scenario-b-real", "ndo-stdsmc", "batch", "parallel batches in a realistic ocean"),
    Variant("scenario-b", "ndo-stdsmc", "python", "the Python engine"),
)


def _short(loop):
    """``loop`` cut to :data:`STEPS` steps."""
    return dataclasses.replace(loop, steps=STEPS)


def _warm(variant: Variant) -> None:
    from ..scenario import load_scenario
    from .engines import run_batch, run_loop

    loop = _short(load_scenario(variant.scenario).build(variant.controller))
    if variant.engine == "batch":
        run_batch([loop, _short(loop)], engine="compiled", workers=2)
    else:
        run_loop(loop, variant.engine)


def compile_engine(variants: tuple[Variant, ...] = PAPER) -> Iterator[Variant]:
    """Compile (or load from the cache) the kernels ``variants`` need; yield each when done."""
    for variant in variants:
        _warm(variant)
        yield variant
