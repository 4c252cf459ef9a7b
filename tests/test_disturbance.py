"""Disturbance models (SPEC §3): the paper's cable formula, frames, sinusoids, sums."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from rovtrack.disturbance import CableTMS, Constant, Sinusoid, SumOfDisturbances

position = st.tuples(
    st.floats(-30, 30), st.floats(-30, 30), st.floats(0, 30), st.floats(-7, 7)
).map(np.array)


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
