"""Physics of the 4-DoF model (2) tested against its properties."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rovtrack.vehicle import (
    HYDRODYNAMIC_COEFFICIENTS,
    VehicleModel,
    acceleration,
    coriolis_times_nu,
    damping_times_nu,
    kinetic_energy,
    nonlinear_terms,
    rk4_step,
    rotation,
    rotation_inverse,
)

angles = st.floats(-20.0, 20.0, allow_nan=False)
velocity = st.lists(st.floats(-3.0, 3.0, allow_nan=False), min_size=4, max_size=4).map(np.array)


def no_force(t, eta, nu):
    return np.zeros(4)


@given(angles)
def test_rotation_is_orthonormal_with_unit_determinant(psi):
    J = rotation(psi)
    np.testing.assert_allclose(J @ J.T, np.eye(4), atol=1e-14)
    np.testing.assert_allclose(rotation_inverse(psi) @ J, np.eye(4), atol=1e-14)
    assert np.isclose(np.linalg.det(J), 1.0)


def test_surge_moves_along_the_heading():
    psi = np.deg2rad(30.0)
    eta_dot = rotation(psi) @ np.array([2.0, 0.0, 0.5, 0.1])
    np.testing.assert_allclose(eta_dot, [2 * np.cos(psi), 2 * np.sin(psi), 0.5, 0.1])


@given(velocity)
def test_coriolis_does_no_work(model, nu):
    scale = model.mass.max() * np.abs(nu).max() ** 3
    assert abs(nu @ coriolis_times_nu(model, nu)) <= 1e-12 * scale + 1e-15


@given(velocity)
def test_damping_dissipates(model, nu):
    assert nu @ damping_times_nu(model, nu) >= 0.0


def test_nonlinear_terms_include_restoring_force(model):
    np.testing.assert_allclose(nonlinear_terms(model, np.zeros(4)), [0, 0, -400.0, 0])


@settings(max_examples=20, deadline=None)
@given(velocity, angles)
def test_kinetic_energy_never_increases_without_thrust_when_neutral(haima, nu0, psi):
    neutral = VehicleModel.from_params(haima.params.replace(W_minus_B=0.0))
    eta, nu = np.array([0.0, 0.0, 10.0, psi]), nu0.astype(float)
    energy = [kinetic_energy(neutral, nu)]
    for k in range(300):
        eta, nu = rk4_step(neutral, k * 0.01, eta, nu, np.zeros(4), no_force, 0.01)
        energy.append(kinetic_energy(neutral, nu))
    steps = np.diff(energy)
    assert np.all(steps <= 1e-12 * max(energy[0], 1e-12))
    if energy[0] > 1.0:
        assert energy[-1] < energy[0]


def test_rk4_converges_with_fourth_order(model):
    def force(t, eta, nu):
        return np.array([800 * np.sin(t), 300 * np.cos(2 * t), 500.0, 200 * np.sin(0.5 * t)])

    eta0, nu0 = np.array([0.0, 0.0, 5.0, 0.3]), np.array([0.5, -0.2, 0.1, 0.05])
    thrust = np.array([1000.0, -500.0, 200.0, 300.0])

    def integrate(dt, t_end=2.0):
        eta, nu = eta0.copy(), nu0.copy()
        for k in range(round(t_end / dt)):
            eta, nu = rk4_step(model, k * dt, eta, nu, thrust, force, dt)
        return np.concatenate([eta, nu])

    reference = integrate(0.005)
    errors = [np.abs(integrate(dt) - reference).max() for dt in (0.2, 0.1, 0.05)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 3.6), orders


def test_acceleration_solves_the_equation_of_motion(model):
    nu = np.array([0.4, -0.3, 0.2, 0.1])
    tau = np.array([1200.0, -800.0, 300.0, 150.0])
    nu_dot = acceleration(model, nu, tau)
    np.testing.assert_allclose(model.mass * nu_dot + nonlinear_terms(model, nu), tau)


def test_uncertainty_scales_only_the_twelve_hydrodynamic_coefficients(haima):
    p = haima.params
    q = p.with_uncertainty(0.2)
    for name in HYDRODYNAMIC_COEFFICIENTS:
        assert np.isclose(getattr(q, name), 1.2 * getattr(p, name))
    assert (q.m, q.Iz, q.W_minus_B) == (p.m, p.Iz, p.W_minus_B)
    deltas = np.linspace(-0.2, 0.2, 12)
    r = p.with_uncertainty(deltas)
    for name, d in zip(HYDRODYNAMIC_COEFFICIENTS, deltas, strict=True):
        assert np.isclose(getattr(r, name), (1 + d) * getattr(p, name))


def test_mass_matrix_is_rigid_minus_added(haima, model):
    p = haima.params
    np.testing.assert_allclose(model.mass, [p.m - p.Xud, p.m - p.Yvd, p.m - p.Zwd, p.Iz - p.Nrd])
    assert np.all(model.mass > 0)
