"""A Stepper's arrays moved onto huge pages (``sim/stepper._on_huge_pages``, for large batches)
are the same arrays and step the same runs: the closed loop replayed through them is
``run_loop``'s bit for bit (docs/gym.md, "Speed").
"""

from __future__ import annotations

import mmap

import numpy as np
import pytest

from rovtrack.scenario import load_scenario
from rovtrack.sim import stepper as stepper_module
from rovtrack.sim.engines import run_loop
from rovtrack.sim.layout import OK, series_columns
from rovtrack.sim.stepper import Stepper

STEPS = 120


@pytest.fixture(scope="module")
def loops():
    sc = load_scenario("scenario-b")
    out = []
    for delta in (0.2, -0.1):
        loop = sc.build("ndo-stdsmc", delta=delta)
        loop.steps = STEPS
        out.append(loop)
    return out


def test_moved_arrays_keep_shapes_types_and_values(loops):
    packed, ws = stepper_module._fresh(loops)
    moved_packed, moved_ws = stepper_module._on_huge_pages(packed, ws)
    assert moved_packed is packed and moved_ws is ws  # a small batch stays where it is
    stepper_module.HUGE_FROM, saved = 0, stepper_module.HUGE_FROM
    try:
        moved_packed, moved_ws = stepper_module._on_huge_pages(packed, ws)
    finally:
        stepper_module.HUGE_FROM = saved
    for before, after in zip((*packed, *ws), (*moved_packed, *moved_ws), strict=True):
        if not isinstance(before, np.ndarray):
            assert after is before
            continue
        assert after is not before and not np.shares_memory(after, before)
        assert after.dtype == before.dtype and after.shape == before.shape
        assert after.flags.c_contiguous and after.flags.writeable
        assert after.ctypes.data % 64 == 0
        np.testing.assert_array_equal(after, before)


def test_a_stepper_on_huge_pages_replays_the_closed_loop(loops, monkeypatch):
    closed = [run_loop(loop) for loop in loops]
    monkeypatch.setattr(stepper_module, "HUGE_FROM", 0)
    stepper = Stepper(loops, workers=2)
    assert isinstance(_owner(stepper.ws.x), mmap.mmap)  # moved into the advised block
    stepper.reset()
    buf = stepper.series_buffer(STEPS)
    for k in range(STEPS):
        stepper.advance("wrench", np.stack([r.tau_c[k] for r in closed]), 1, buf, 1)
    assert stepper.k.tolist() == [STEPS, STEPS] and stepper.reason.tolist() == [OK, OK]
    cols = series_columns(4, 8)
    for name in ("eta", "nu", "tau_T", "u"):
        for r, result in enumerate(closed):
            np.testing.assert_array_equal(buf[r, :, cols[name]], getattr(result, name))


def _owner(a):
    """The object that owns ``a``'s memory (the end of its chain of bases)."""
    while isinstance(a, np.ndarray) and a.base is not None:
        a = a.base
    return a.obj if isinstance(a, memoryview) else a
