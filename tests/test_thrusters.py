"""Thruster matrix and paper-mode allocation (docs/spec.md §2.2; 6-DoF B_T of docs/spec.md §8)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from rovtrack.actuators.allocation import (
    PseudoInverseClipAllocator,
    RedistributedPseudoInverseAllocator,
)
from rovtrack.actuators.configuration import ThrusterConfig
from rovtrack.vehicle import Thruster, load_preset

force = st.lists(st.floats(-3e4, 3e4, allow_nan=False), min_size=4, max_size=4).map(np.array)
force6 = st.lists(st.floats(-3e4, 3e4, allow_nan=False), min_size=6, max_size=6).map(np.array)


def config_of(haima):
    return ThrusterConfig.from_vehicle(haima)


def numpy_allocation(config, tau):
    """The oracle: ``clip(pinv(B_T) tau)`` and ``B_T u`` with numpy."""
    commanded = np.linalg.pinv(config.matrix) @ tau
    applied = np.clip(commanded, config.lower, config.upper)
    return commanded, applied, config.matrix @ applied


def assert_matches_numpy(config, tau, result):
    commanded, applied, applied_tau = numpy_allocation(config, tau)
    scale = 1.0 + np.abs(tau).max()
    np.testing.assert_allclose(result.commanded, commanded, rtol=1e-12, atol=1e-12 * scale)
    np.testing.assert_allclose(result.applied, applied, rtol=1e-12, atol=1e-12 * scale)
    np.testing.assert_allclose(result.tau, applied_tau, rtol=1e-12, atol=1e-11 * scale)


def test_matrix_columns_follow_the_layout(haima):
    B = config_of(haima).matrix
    assert B.shape == (4, 8)
    a = np.deg2rad(-45.0)
    np.testing.assert_allclose(
        B[:, 0], [np.cos(a), np.sin(a), 0, 1.0 * np.sin(a) - 0.6 * np.cos(a)]
    )
    for j in range(4, 8):
        np.testing.assert_array_equal(B[:, j], [0, 0, 1, 0])
    assert np.linalg.matrix_rank(B) == 4


def test_thruster_columns_in_4_and_6_dof():
    a = np.deg2rad(30.0)
    t = Thruster.planar("h", -100.0, 100.0, x=1.5, y=-0.4, alpha=a)
    np.testing.assert_allclose(
        t.column(4), [np.cos(a), np.sin(a), 0, 1.5 * np.sin(a) + 0.4 * np.cos(a)]
    )
    r, d = np.array([1.5, -0.4, 0.0]), np.array([np.cos(a), np.sin(a), 0.0])
    np.testing.assert_allclose(t.column(6), np.concatenate([d, np.cross(r, d)]))
    v = Thruster.planar("v", -100.0, 100.0, x=1.0, y=0.6, vertical=True)
    np.testing.assert_array_equal(v.column(4), [0, 0, 1, 0])
    np.testing.assert_allclose(v.column(6), [0, 0, 1, 0.6, -1.0, 0])  # r x d: roll and pitch


def test_limits_are_the_papers(haima):
    c = config_of(haima)
    np.testing.assert_allclose(c.lower, [-2902.8] * 4 + [-1726.0] * 4)
    np.testing.assert_allclose(c.upper, [3481.4] * 4 + [1941.7] * 4)


@settings(deadline=None)
@given(force)
def test_allocation_reproduces_any_feasible_force_exactly(haima, tau):
    alloc = PseudoInverseClipAllocator(config_of(haima))
    u = alloc.config.pseudo_inverse() @ tau
    limit = np.where(u > 0, alloc.config.upper, -alloc.config.lower)
    assume(np.abs(u).max() > 0)
    tau = tau * min(1.0, 0.999 * float(np.min(limit / np.maximum(np.abs(u), 1e-300))))
    result = alloc.allocate(tau)
    np.testing.assert_allclose(result.tau, tau, atol=1e-8 * (1 + np.abs(tau).max()))
    assert not result.saturated.any()
    np.testing.assert_array_equal(result.applied, result.commanded)
    assert_matches_numpy(alloc.config, tau, result)


@settings(deadline=None)
@given(force.map(lambda t: 10 * t))
def test_allocation_never_exceeds_a_limit(haima, tau):
    result = PseudoInverseClipAllocator(config_of(haima)).allocate(tau)
    c = config_of(haima)
    assert np.all(result.applied >= c.lower) and np.all(result.applied <= c.upper)
    at_limit = (result.applied == c.lower) | (result.applied == c.upper)
    np.testing.assert_array_equal(result.saturated, at_limit)
    np.testing.assert_allclose(
        result.tau, c.matrix @ result.applied, atol=1e-9 * (1 + np.abs(tau).max())
    )
    outside = (result.commanded < c.lower) | (result.commanded > c.upper)
    assert np.all(result.saturated[outside])
    assert_matches_numpy(c, tau, result)


def test_pure_heave_uses_only_vertical_thrusters_equally(haima):
    result = PseudoInverseClipAllocator(config_of(haima)).allocate(np.array([0, 0, 4000.0, 0]))
    np.testing.assert_allclose(result.applied[:4], 0, atol=1e-9)
    np.testing.assert_allclose(result.applied[4:], 1000.0)


@pytest.fixture(scope="module", params=["haima-6dof", "rexrov"])
def config6(request):
    return ThrusterConfig.from_vehicle(load_preset(request.param))


def test_6dof_matrix_is_force_and_moment_per_newton(config6):
    assert config6.matrix.shape == (6, 8) and config6.dof == 6
    for j, column in enumerate(config6.matrix.T):
        np.testing.assert_allclose(np.linalg.norm(column[:3]), 1.0, rtol=1e-6, err_msg=str(j))
    assert np.linalg.matrix_rank(config6.matrix) == 6


@settings(deadline=None, max_examples=50)
@given(force6)
def test_6dof_allocation_is_pinv_and_clip(config6, tau):
    result = PseudoInverseClipAllocator(config6).allocate(tau)
    assert result.commanded.shape == result.applied.shape == (8,) and result.tau.shape == (6,)
    assert_matches_numpy(config6, tau, result)
    at_limit = (result.applied == config6.lower) | (result.applied == config6.upper)
    np.testing.assert_array_equal(result.saturated, at_limit)


def test_6dof_feasible_wrench_is_reproduced(config6):
    u = 0.5 * (config6.lower + config6.upper) + 0.1 * config6.upper
    tau = config6.matrix @ u
    result = PseudoInverseClipAllocator(config6).allocate(tau)
    assert not result.saturated.any()
    np.testing.assert_allclose(result.tau, tau, atol=1e-9 * np.abs(tau).max())


@pytest.mark.parametrize("size", [3, 6])
def test_wrong_force_size_is_a_clear_error(haima, size):
    """The laws do not check bounds: the shell refuses a force of another DoF."""
    for cls in (PseudoInverseClipAllocator, RedistributedPseudoInverseAllocator):
        with pytest.raises(ValueError, match=rf"shape \({size},\).*\(4,\)"):
            cls(config_of(haima)).allocate(np.zeros(size))
