"""Disturbance models (docs/spec.md §3): the paper's cable formula, frames, sinusoids, sums."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from oracle import R_zyx
from rovtrack.ocean.disturbance import CableTMS, Constant, Sinusoid, SumOfDisturbances

position = st.tuples(
    st.floats(-30, 30), st.floats(-30, 30), st.floats(0, 30), st.floats(-7, 7)
).map(np.array)


@settings(deadline=None)  # the first call loads the compiled laws
@given(position)
def test_cable_force_is_the_papers_formula_rotated_into_the_body(eta):
    X, Y, Z, psi = eta
    fx = -942 - 3.0429 * X - 0.1314 * Y**2 - 0.225 * Z**2 - 28.4706 * Z
    fy = -8.2134 * Y
    fz = -450 - 0.0684 * X**2 + 4.7493 * X - 0.1125 * Y**2 - 0.693 * Z**2 - 33.2529 * Z
    c, s = np.cos(psi), np.sin(psi)
    expected = [c * fx + s * fy, -s * fx + c * fy, fz, 0.1 * (fx + fy + fz)]
    np.testing.assert_allclose(CableTMS()(0.0, eta, np.zeros(4)), expected, rtol=1e-12, atol=1e-9)
    body = CableTMS(frame="body")(0.0, eta, np.zeros(4))
    np.testing.assert_allclose(body, [fx, fy, fz, 0.1 * (fx + fy + fz)], rtol=1e-12, atol=1e-9)


def test_inertial_force_seen_from_a_vehicle_heading_east():
    # Heading east (psi = pi/2): an inertial northward force pushes the vehicle to port (-y body).
    f = Constant([100.0, 0.0, 0.0, 0.0], frame="inertial")(
        0.0, np.array([0, 0, 0, np.pi / 2]), None
    )
    np.testing.assert_allclose(f, [0, -100, 0, 0], atol=1e-12)


def test_sinusoid_and_sum():
    sine = Sinusoid([5000, 5000, 5000, 5000], [0.2, 0.3, 0.1, 0.2])
    t = 7.3
    np.testing.assert_allclose(
        sine(t, np.zeros(4), np.zeros(4)),
        5000 * np.sin([0.2 * t, 0.3 * t, 0.1 * t, 0.2 * t]),
    )
    shifted = Sinusoid([1, 2, 3, 4], [1, 1, 1, 1], phase=[np.pi / 2] * 4)
    np.testing.assert_allclose(shifted(0.0, np.zeros(4), np.zeros(4)), [1, 2, 3, 4])
    total = SumOfDisturbances([sine, Constant([-500, 0, 200, 0])])
    np.testing.assert_allclose(
        total(t, np.zeros(4), np.zeros(4)), sine(t, np.zeros(4), np.zeros(4)) + [-500, 0, 200, 0]
    )
    np.testing.assert_array_equal(SumOfDisturbances()(0.0, np.zeros(4), np.zeros(4)), 0)


# -- 6 DoF (docs/spec.md §8): 6-vectors, inertial forces rotated by R_zyx^T -------------------
attitude = st.tuples(
    st.floats(-30, 30), st.floats(-30, 30), st.floats(0, 30), st.floats(-1.0, 1.0),
    st.floats(-1.2, 1.2), st.floats(-7, 7),
).map(np.array)  # fmt: skip


@settings(deadline=None)
@given(attitude)
def test_six_dof_inertial_forces_are_rotated_by_the_transposed_rotation(eta):
    R = R_zyx(*eta[3:])
    X, Y, Z = eta[:3]
    fx = -942 - 3.0429 * X - 0.1314 * Y**2 - 0.225 * Z**2 - 28.4706 * Z
    fy = -8.2134 * Y
    fz = -450 - 0.0684 * X**2 + 4.7493 * X - 0.1125 * Y**2 - 0.693 * Z**2 - 33.2529 * Z
    moment = np.array([0.0, 0.0, 0.1 * (fx + fy + fz)])
    got = CableTMS()(0.0, eta, np.zeros(6))
    assert got.shape == (6,)
    want = np.concatenate([R.T @ [fx, fy, fz], R.T @ moment])
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-9)
    body = CableTMS(frame="body")(0.0, eta, np.zeros(6))
    np.testing.assert_allclose(body, [fx, fy, fz, *moment], rtol=1e-12, atol=1e-9)
    wrench = np.array([100.0, -50.0, 30.0, 10.0, -20.0, 5.0])
    inertial = Constant(wrench, frame="inertial")(0.0, eta, np.zeros(6))
    want = np.concatenate([R.T @ wrench[:3], R.T @ wrench[3:]])
    np.testing.assert_allclose(inertial, want, rtol=1e-12, atol=1e-12)


def test_four_entries_on_six_dof_mean_no_roll_or_pitch_moment():
    eta6 = np.zeros(6)
    f = Constant([1.0, 2.0, 3.0, 4.0])(0.0, eta6, np.zeros(6))
    np.testing.assert_array_equal(f, [1.0, 2.0, 3.0, 0.0, 0.0, 4.0])
    sine = Sinusoid([1.0, 2.0, 3.0, 4.0], [1.0, 1.0, 1.0, 1.0], phase=[np.pi / 2] * 4)
    np.testing.assert_allclose(sine(0.0, eta6, np.zeros(6)), [1, 2, 3, 0, 0, 4], atol=1e-15)
    six = Sinusoid([1.0] * 6, [0.5, 1.0, 1.5, 2.0, 2.5, 3.0])
    np.testing.assert_allclose(
        six(2.0, eta6, np.zeros(6)), np.sin(2.0 * np.array([0.5, 1.0, 1.5, 2.0, 2.5, 3.0]))
    )
    total = SumOfDisturbances([Constant([1.0, 0, 0, 0]), Constant([0, 0, 0, 1.0, 2.0, 0])])
    np.testing.assert_array_equal(total(0.0, eta6, None), [1.0, 0, 0, 1.0, 2.0, 0])
    np.testing.assert_array_equal(SumOfDisturbances()(0.0, eta6, None), np.zeros(6))
    with pytest.raises(ValueError, match="numbers for a 4-DoF vehicle"):
        Constant([0.0] * 6)(0.0, np.zeros(4), None)  # 6 entries need a 6-DoF vehicle


def test_bad_parameters_are_refused():
    with pytest.raises(ValueError, match="frame"):
        CableTMS(frame="ned")
    with pytest.raises(ValueError, match="7 coefficients"):
        CableTMS(fx=(1.0, 2.0), fy=(1.0, 2.0), fz=(1.0, 2.0))
    with pytest.raises(ValueError, match="same number"):
        Sinusoid([1.0, 2.0, 3.0, 4.0], [1.0, 1.0, 1.0])
