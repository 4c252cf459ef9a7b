"""Thruster matrix and paper-mode allocation (SPEC §2.2)."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st

from rovtrack.thrusters import PseudoInverseClipAllocator, ThrusterConfig

force = st.lists(st.floats(-3e4, 3e4, allow_nan=False), min_size=4, max_size=4).map(np.array)


def config_of(haima):
    return ThrusterConfig.from_vehicle(haima)


def test_matrix_columns_follow_the_layout(haima):
    B = config_of(haima).matrix
    assert B.shape == (4, 8)
    a = np.deg2rad(-45.0)
    np.testing.assert_allclose(
        B[:, 0], [np.cos(a), np.sin(a), 0, 1.0 * np.sin(a) - 0.6 * np.cos(a)]
    )
    for j in range(4, 8):
        np.testing.assert_allclose(B[:, j], [0, 0, 1, 0])
    assert np.linalg.matrix_rank(B) == 4


def test_limits_are_the_papers(haima):
    c = config_of(haima)
    np.testing.assert_allclose(c.lower, [-2902.8] * 4 + [-1726.0] * 4)
    np.testing.assert_allclose(c.upper, [3481.4] * 4 + [1941.7] * 4)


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


def test_pure_heave_uses_only_vertical_thrusters_equally(haima):
    result = PseudoInverseClipAllocator(config_of(haima)).allocate(np.array([0, 0, 4000.0, 0]))
    np.testing.assert_allclose(result.applied[:4], 0, atol=1e-9)
    np.testing.assert_allclose(result.applied[4:], 1000.0)
