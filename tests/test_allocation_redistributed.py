"""Redistributed pseudo-inverse allocation (optional ``[allocation] kind = "redistributed"``).

Properties held here (docs/allocation.md):

- never outside the limits; ``tau = B_T applied``; ``saturated`` exactly where at a limit;
- wherever ``pinv(B_T) tau_c`` is within the limits: paper mode's result, bit for bit;
- when one redistribution round suffices (the re-solved free thrusters are within their limits),
  the residual ``|B_T u - tau_c|`` is never larger than plain clipping's (that round is a least
  squares over the free thrusters, of which clipping's values are one candidate);
- not in general: after several rounds the residual can exceed clipping's (rare, a worked
  example below), so only the rate of that is checked on a seeded sample;
- both engines run it and agree bit for bit; the compiled kernel packs one table per allocator;
- an allocator that is not exactly a built-in class (a subclass, a duck type) runs on neither
  engine (both evaluate allocation by its law): a clear error, never a silent substitute;
- a 6-row ``B_T`` (6-DoF vehicles) allocates by the same rules.

The oracle of the products is numpy's (``pinv(B_T) tau``, ``B_T u``), compared to 1e-12 relative:
the laws sum each row left to right, numpy (BLAS) in its own order.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rovtrack.actuators.allocation import (
    ALLOCATORS,
    PseudoInverseClipAllocator,
    RedistributedPseudoInverseAllocator,
)
from rovtrack.actuators.configuration import ThrusterConfig
from rovtrack.errors import ScenarioError
from rovtrack.metrics import compute_metrics
from rovtrack.scenario import load_scenario
from rovtrack.sim import simulate
from rovtrack.sim.batch import run_batch
from rovtrack.sim.engines import run_loop, simulate_compiled
from rovtrack.sim.pack import UnsupportedComponent
from rovtrack.vehicle import load_preset

force = st.lists(st.floats(-3e4, 3e4, allow_nan=False), min_size=4, max_size=4).map(np.array)
SERIES = (
    "t", "eta", "nu", "eta_d", "eta_d_dot", "error", "u_cmd", "u", "saturated", "tau_c", "tau_T",
    "tau_d", "tau_L", "tau_hat_L",
)  # fmt: skip

SCENARIO = """
name = "redistributed-b"
duration = {duration}
dt = 0.01
[initial]
eta = [0.0, 1.0, 9.0, 0.0]
[trajectory]
kind = "paper-b"
[[disturbance]]
kind = "sinusoid"
amplitude = [5000.0, 5000.0, 5000.0, 5000.0]
omega = [0.2, 0.3, 0.1, 0.2]
[controller]
kind = "ndo-stdsmc"
[allocation]
kind = "{kind}"
"""


@pytest.fixture(scope="module")
def config(haima):
    return ThrusterConfig.from_vehicle(haima)


@pytest.fixture(scope="module")
def redistributed(config):
    return RedistributedPseudoInverseAllocator(config)


@pytest.fixture(scope="module")
def clip(config):
    return PseudoInverseClipAllocator(config)


def residual(alloc, tau):
    return float(np.linalg.norm(alloc.tau - tau))


def assert_product(got, matrix, x):
    """``got == matrix @ x`` to rounding (numpy sums in another order than the laws)."""
    want = matrix @ x
    scale = np.abs(matrix).max() * np.abs(x).max() + 1e-300
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * scale)


def test_table_names_both_kinds():
    assert ALLOCATORS == {
        "pinv-clip": PseudoInverseClipAllocator,
        "redistributed": RedistributedPseudoInverseAllocator,
    }


def test_reduced_pseudo_inverses(redistributed, config):
    full = redistributed.reduced[(1 << config.count) - 1]
    np.testing.assert_allclose(full, config.pseudo_inverse(), atol=1e-15)
    mask = 0b10110101
    free = (mask >> np.arange(8)) & 1 == 1
    np.testing.assert_allclose(
        redistributed.reduced[mask][free], np.linalg.pinv(config.matrix[:, free]), atol=1e-15
    )
    assert not redistributed.reduced[mask][~free].any()
    assert not redistributed.reduced.flags.writeable


@settings(deadline=None)
@given(force.map(lambda t: 10 * t))
def test_never_exceeds_a_limit(redistributed, config, tau):
    result = redistributed.allocate(tau)
    assert np.all(result.applied >= config.lower) and np.all(result.applied <= config.upper)
    at_limit = (result.applied == config.lower) | (result.applied == config.upper)
    np.testing.assert_array_equal(result.saturated, at_limit)
    assert_product(result.tau, config.matrix, result.applied)
    assert_product(result.commanded, np.linalg.pinv(config.matrix), tau)
    outside = (result.commanded < config.lower) | (result.commanded > config.upper)
    assert np.all(result.saturated[outside])  # a thruster over its limit stays at it


@settings(deadline=None)
@given(force)
def test_equals_pinv_clip_when_nothing_saturates(redistributed, clip, config, tau):
    u = np.linalg.pinv(config.matrix) @ tau
    scale = np.max(np.maximum(u / config.upper, u / config.lower))  # > 1: outside the limits
    if scale > 0.999:
        tau = tau * (0.999 / scale)
    a, b = redistributed.allocate(tau), clip.allocate(tau)
    for name in ("commanded", "applied", "tau", "saturated"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    np.testing.assert_allclose(a.tau, tau, atol=1e-8 * (1 + np.abs(tau).max()))
    assert not a.saturated.any()


def check_one_round(redistributed, clip, config, tau) -> bool:
    """Where one redistribution round lands within the limits, it is that round (computed here
    with numpy) and its residual is never larger than clipping's; False where it does not."""
    b = clip.allocate(tau)
    free = (b.commanded >= config.lower) & (b.commanded <= config.upper)
    if free.all() or not free.any():
        return False
    fixed = ~free
    u = b.applied.copy()
    # one round by numpy: the free thrusters re-solve what the fixed ones leave
    rest = tau - config.matrix[:, fixed] @ u[fixed]
    u[free] = np.linalg.pinv(config.matrix[:, free]) @ rest
    margin = 1e-9 * (config.upper - config.lower)
    if np.any(free & ((u < config.lower + margin) | (u > config.upper - margin))):
        return False  # more rounds follow (or may, to rounding): no such guarantee
    a = redistributed.allocate(tau)
    np.testing.assert_allclose(a.applied, u, rtol=1e-9, atol=1e-9 * np.abs(u).max())
    np.testing.assert_array_equal(a.applied[fixed], b.applied[fixed])  # held at their limits
    assert residual(a, tau) <= residual(b, tau) * (1 + 1e-12) + 1e-9
    return True


@settings(deadline=None)
@given(force.map(lambda t: 5 * t))
def test_one_round_never_worse_than_clipping(redistributed, clip, config, tau):
    check_one_round(redistributed, clip, config, tau)


def test_one_round_on_a_seeded_sample(redistributed, clip, config):
    """The same property on a seeded sample, where one-round cases are common (not vacuous)."""
    rng = np.random.default_rng(11)
    checked = sum(
        check_one_round(redistributed, clip, config, rng.normal(size=4) * 10 ** rng.uniform(3, 4.7))
        for _ in range(1000)
    )
    assert checked > 150  # measured: 301 of 1000


def test_several_rounds_can_be_worse_than_clipping(redistributed, clip):
    """A known limitation of redistribution (not a constrained optimum): a worked example."""
    tau = np.array([4550.26, -4827.77, 1441.13, -12249.38])
    assert residual(redistributed.allocate(tau), tau) > residual(clip.allocate(tau), tau) + 1000.0


def test_residual_statistics_on_random_forces(redistributed, clip, config):
    """Seeded sample: smaller residual in most inexact cases, larger in a tiny fraction."""
    rng = np.random.default_rng(7)
    worse = better = 0
    ratios = []  # residual / clipping's residual where clipping misses by more than 1 N
    for _ in range(4000):
        tau = rng.normal(size=4) * 10 ** rng.uniform(3.0, 4.7)
        ra, rb = residual(redistributed.allocate(tau), tau), residual(clip.allocate(tau), tau)
        worse += ra > rb * (1 + 1e-12) + 1e-9
        better += ra < rb - 1e-9
        if rb > 1.0:
            ratios.append(ra / rb)
    assert worse <= 8 and better > 1200  # measured: 3 and 1599 of 2449 inexact
    assert np.mean(ratios) < 0.95  # measured 0.886 (median 0.988: most gains are small)
    # attainable forces (B_T u with u within the limits): reproduced far more often
    hits_ours = hits_theirs = 0
    for _ in range(2000):
        tau = config.matrix @ rng.uniform(config.lower, config.upper)
        tol = 1e-6 * (1 + np.abs(tau).max())
        ok_ours = residual(redistributed.allocate(tau), tau) < tol
        ok_theirs = residual(clip.allocate(tau), tau) < tol
        assert ok_ours or not ok_theirs  # whatever clipping reproduces, this does too
        hits_ours += ok_ours
        hits_theirs += ok_theirs
    assert hits_ours >= 1990 and hits_theirs < 1900


def test_six_dof_allocation():
    config6 = ThrusterConfig.from_vehicle(load_preset("haima-6dof"))
    alloc6, clip6 = (
        RedistributedPseudoInverseAllocator(config6),
        PseudoInverseClipAllocator(config6),
    )
    assert alloc6.reduced.shape == (256, 8, 6)
    rng = np.random.default_rng(5)
    improved = 0
    for _ in range(300):
        tau = rng.normal(size=6) * 10 ** rng.uniform(2.5, 4.3)
        a, b = alloc6.allocate(tau), clip6.allocate(tau)
        assert np.all(a.applied >= config6.lower) and np.all(a.applied <= config6.upper)
        assert_product(a.tau, config6.matrix, a.applied)
        np.testing.assert_array_equal(a.commanded, b.commanded)
        if not b.saturated.any():
            np.testing.assert_array_equal(a.applied, b.applied)
        improved += residual(a, tau) < residual(b, tau) - 1e-9
    assert improved > 10


def test_too_many_thrusters_is_a_clear_error(config):
    wide = ThrusterConfig(
        np.tile(config.matrix, 2), np.tile(config.lower, 2), np.tile(config.upper, 2), ("t",) * 16
    )
    with pytest.raises(ValueError, match="at most 12 thrusters"):
        RedistributedPseudoInverseAllocator(wide)


# -- scenarios and engines ----------------------------------------------------------------------
@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("alloc") / "redistributed.toml"
    path.write_text(SCENARIO.format(duration=20.0, kind="redistributed"), encoding="utf-8")
    return path


def test_scenario_key_selects_the_allocator(scenario_file, write_scenario):
    scenario = load_scenario(scenario_file)
    assert type(scenario.allocator) is RedistributedPseudoInverseAllocator
    assert scenario.build().allocator is scenario.allocator
    default = load_scenario("scenario-b")
    assert type(default.allocator) is PseudoInverseClipAllocator
    spec = default.spec.model_copy(update={"allocation": scenario.spec.allocation})
    assert type(default.replace(spec=spec).allocator) is RedistributedPseudoInverseAllocator
    assert default.replace(source="elsewhere").allocator is default.allocator  # shared
    explicit = write_scenario(SCENARIO.format(duration=1.0, kind="pinv-clip"))
    assert type(load_scenario(explicit).allocator) is PseudoInverseClipAllocator


def test_bad_kind_names_allocation_kind(write_scenario):
    with pytest.raises(ScenarioError) as info:
        load_scenario(write_scenario(SCENARIO.format(duration=1.0, kind="qp")))
    assert info.value.path == "allocation.kind"
    assert "redistributed" in info.value.expected
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("controller", ["dsmc", "stdsmc", "ndo-stdsmc"])
def test_engines_agree_bit_for_bit(scenario_file, controller):
    scenario = load_scenario(scenario_file)
    python = simulate(scenario.build(controller))
    compiled = simulate_compiled(scenario.build(controller))
    for name in SERIES:
        a, b = getattr(python, name), getattr(compiled, name)
        if a is None:
            assert b is None
        else:
            np.testing.assert_array_equal(a, b, err_msg=name)
    assert python.meta == compiled.meta
    # the run saturates and the redistribution changes the thrusts
    assert python.saturated.any()
    clipped = np.clip(python.u_cmd, python.meta["lower"], python.meta["upper"])
    assert np.abs(python.u - clipped).max() > 1.0


def test_batch_mixes_allocators(scenario_file):
    """Runs with either allocator (and two redistributed tables) in one batch: as alone."""
    scenario = load_scenario(scenario_file)
    other = load_scenario(scenario_file)  # a second allocator object: a second table
    paper = load_scenario("scenario-b")
    loops = [
        scenario.build("ndo-stdsmc"),
        paper.build("ndo-stdsmc"),
        other.build("stdsmc", delta=0.1),
        scenario.build("dsmc", delta=-0.1),
    ]
    for loop in loops:
        loop.steps = 1000
    got = run_batch(loops, "compiled", workers=2)
    for loop, metrics in zip(loops, got, strict=True):
        assert metrics == {**compute_metrics(simulate(loop)), "diverged": False}


class _Mine(RedistributedPseudoInverseAllocator):
    """A subclass may override what the laws do: it is not the built-in kind."""

    def allocate(self, tau_c):
        return super().allocate(0.5 * np.asarray(tau_c))


class _Duck:
    """An allocator by the protocol (``config``, ``allocate``) without a law."""

    def __init__(self, config):
        self.config = config

    def allocate(self, tau_c):
        return PseudoInverseClipAllocator(self.config).allocate(tau_c)


@pytest.mark.parametrize("cls", [_Mine, _Duck])
def test_unknown_allocator_is_a_clear_error_on_every_engine(scenario_file, cls):
    """Both engines evaluate allocation by its law (inside the step): a Python allocator runs
    on neither, and is never silently replaced by a built-in law."""
    scenario = load_scenario(scenario_file)
    loop = scenario.build()
    loop.allocator = cls(scenario.allocator.config)
    loop.steps = 50
    for run in (simulate, simulate_compiled, run_loop, lambda lp: run_batch([lp])):
        with pytest.raises(UnsupportedComponent, match=f"allocator {cls.__name__} ") as info:
            run(loop)
        assert "ALLOCATORS" in str(info.value)
