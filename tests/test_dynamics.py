"""Physics of the 4-DoF model (2) tested against its properties, and the engines' RK4 against
an independent numpy RK4 of docs/spec.md §2 (``tests/oracle.py``)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from oracle import Plant4, R_zyx, yaw_matrix
from rovtrack.actuators.allocation import PseudoInverseClipAllocator
from rovtrack.actuators.configuration import ThrusterConfig
from rovtrack.control.openloop import OpenLoop
from rovtrack.kinematics import (
    kinematic_matrix,
    rotate,
    rotate_transpose,
    rotation_zyx,
    yaw_rotate,
    yaw_rotate_transpose,
)
from rovtrack.ocean.disturbance import CableTMS, Constant, Sinusoid, SumOfDisturbances
from rovtrack.reference import Waypoints
from rovtrack.sim import ClosedLoop
from rovtrack.sim.engines import run_loop
from rovtrack.vehicle import (
    HYDRODYNAMIC_COEFFICIENTS,
    VehicleModel,
    acceleration,
    build_model,
    coriolis_times_nu,
    damping_times_nu,
    kinetic_energy,
    load_preset,
    nonlinear_terms,
    rotation,
    rotation_inverse,
    state_derivative,
)

angles = st.floats(-20.0, 20.0, allow_nan=False)
velocity = st.lists(st.floats(-3.0, 3.0, allow_nan=False), min_size=4, max_size=4).map(np.array)
velocity6 = st.lists(st.floats(-3.0, 3.0, allow_nan=False), min_size=6, max_size=6).map(np.array)


# -- the oracle: docs/spec.md §2 (tests/oracle.py) and the cable of §3.1, written plainly ------
def spec_cable(eta):
    """docs/spec.md §3.1's cable force, inertial f_X, f_Y rotated into the body."""
    X, Y, Z, psi = eta
    fx = -942 - 3.0429 * X - 0.1314 * Y**2 - 0.225 * Z**2 - 28.4706 * Z
    fy = -8.2134 * Y
    fz = -450 - 0.0684 * X**2 + 4.7493 * X - 0.1125 * Y**2 - 0.693 * Z**2 - 33.2529 * Z
    c, s = np.cos(psi), np.sin(psi)
    return np.array([c * fx + s * fy, -s * fx + c * fy, fz, 0.1 * (fx + fy + fz)])


def open_loop_run(haima, params, tau, disturbance, eta0, nu0, dt, steps, engine="compiled"):
    """The engine's open-loop run of the plant ``params`` under the constant wrench ``tau``."""
    eta0 = np.asarray(eta0, dtype=float)
    loop = ClosedLoop(
        plant=VehicleModel.from_params(params),
        nominal=VehicleModel.from_params(haima.params),
        allocator=PseudoInverseClipAllocator(ThrusterConfig.from_vehicle(haima)),
        controller=OpenLoop(tau=tau),
        trajectory=Waypoints(np.array([0.0]), eta0[None, :]),
        disturbance=disturbance,
        eta0=eta0,
        nu0=np.asarray(nu0, dtype=float),
        dt=dt,
        steps=steps,
    )
    return run_loop(loop, engine)


# -- kinematics and the model's terms ------------------------------------------------------------
@given(angles)
def test_rotation_is_orthonormal_with_unit_determinant(psi):
    J = rotation(psi)
    np.testing.assert_allclose(J, yaw_matrix(psi), rtol=0, atol=1e-15)
    np.testing.assert_allclose(J @ J.T, np.eye(4), atol=1e-14)
    np.testing.assert_allclose(rotation_inverse(psi) @ J, np.eye(4), atol=1e-14)
    assert np.isclose(np.linalg.det(J), 1.0)


@settings(deadline=None)  # the first call compiles the laws
@given(angles, angles, st.floats(-1.5, 1.5))
def test_the_rotation_laws_are_the_matrices(psi, phi, theta):
    c, s = np.cos(psi), np.sin(psi)
    J = yaw_matrix(psi)[:2, :2]
    x = np.array([0.7, -1.3])
    np.testing.assert_allclose(yaw_rotate(c, s, *x), J @ x, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(yaw_rotate_transpose(c, s, *x), J.T @ x, rtol=1e-14, atol=1e-15)
    R = np.empty(12)
    trig = [f(a) for a in (phi, theta, psi) for f in (np.cos, np.sin)]
    rotation_zyx(*trig, R, 3)
    v = np.array([0.4, -2.0, 1.1])
    want = R_zyx(phi, theta, psi)
    np.testing.assert_allclose(rotate(R, 3, *v), want @ v, rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(rotate_transpose(R, 3, *v), want.T @ v, rtol=1e-13, atol=1e-14)


def test_surge_moves_along_the_heading():
    psi = np.deg2rad(30.0)
    eta_dot = rotation(psi) @ np.array([2.0, 0.0, 0.5, 0.1])
    np.testing.assert_allclose(eta_dot, [2 * np.cos(psi), 2 * np.sin(psi), 0.5, 0.1])


@settings(deadline=None)
@given(velocity)
def test_coriolis_does_no_work(model, nu):
    scale = model.mass.max() * np.abs(nu).max() ** 3
    assert abs(nu @ coriolis_times_nu(model, nu)) <= 1e-12 * scale + 1e-15


@settings(deadline=None)
@given(velocity)
def test_damping_dissipates(model, nu):
    assert nu @ damping_times_nu(model, nu) >= 0.0


@settings(deadline=None)
@given(velocity, angles)
def test_state_derivative_is_the_spec_equations(haima, model, nu, psi):
    eta = np.array([1.0, -2.0, 7.0, psi])
    tau = np.array([1200.0, -800.0, 300.0, 150.0])
    eta_dot, nu_dot = state_derivative(model, eta, nu, tau)
    want_eta_dot, want_nu_dot = Plant4.from_params(haima.params).derivative(eta, nu, tau)
    np.testing.assert_allclose(eta_dot, want_eta_dot, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(nu_dot, want_nu_dot, rtol=1e-12, atol=1e-12)


def test_nonlinear_terms_include_restoring_force(model):
    np.testing.assert_allclose(nonlinear_terms(model, np.zeros(4)), [0, 0, -400.0, 0])


def test_acceleration_solves_the_equation_of_motion(model):
    nu = np.array([0.4, -0.3, 0.2, 0.1])
    tau = np.array([1200.0, -800.0, 300.0, 150.0])
    nu_dot = acceleration(model, nu, tau)
    np.testing.assert_allclose(model.mass * nu_dot + nonlinear_terms(model, nu), tau)


# -- the engines' integration ----------------------------------------------------------------------
@settings(max_examples=20, deadline=None)
@given(velocity, angles)
def test_kinetic_energy_never_increases_without_thrust_when_neutral(haima, nu0, psi):
    params = haima.params.replace(W_minus_B=0.0)
    neutral = VehicleModel.from_params(params)
    result = open_loop_run(
        haima, params, np.zeros(4), SumOfDisturbances(), [0.0, 0.0, 10.0, psi], nu0, 0.01, 301
    )
    np.testing.assert_array_equal(result.tau_T, 0.0)  # no thrust at all
    energy = np.array([kinetic_energy(neutral, nu) for nu in result.nu])
    assert energy[0] == pytest.approx(0.5 * np.sum(neutral.mass * nu0**2), rel=1e-12, abs=1e-300)
    steps = np.diff(energy)
    assert np.all(steps <= 1e-12 * max(energy[0], 1e-12))
    if energy[0] > 1.0:
        assert energy[-1] < energy[0]


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_engine_integrates_as_an_independent_rk4(haima, engine):
    """The perturbed plant under a held thrust, a position-dependent inertial cable force and
    body sinusoids: the engine's states are a plain numpy RK4's (to rounding)."""
    params = haima.params.with_uncertainty(0.2)
    amplitude = np.array([800.0, 300.0, 400.0, 200.0])
    omega = np.array([1.0, 2.0, 0.7, 0.5])
    phase = np.array([0.0, 0.5, 1.0, 0.0])
    constant = np.array([150.0, -50.0, 500.0, 20.0])
    disturbance = SumOfDisturbances(
        [CableTMS(), Sinusoid(amplitude, omega, phase), Constant(constant)]
    )

    def oracle_disturbance(t, eta, nu):
        return spec_cable(eta) + amplitude * np.sin(omega * t + phase) + constant

    tau = np.array([1000.0, -500.0, 200.0, 300.0])
    eta0, nu0 = np.array([1.0, 9.0, 9.0, 0.3]), np.array([0.5, -0.2, 0.1, 0.05])
    dt, steps = 0.01, 400
    result = open_loop_run(haima, params, tau, disturbance, eta0, nu0, dt, steps, engine)
    thrust = result.tau_T[0]
    np.testing.assert_array_equal(result.tau_T, np.broadcast_to(thrust, result.tau_T.shape))
    np.testing.assert_allclose(thrust, tau, rtol=1e-12, atol=1e-9)
    eta, nu = eta0.copy(), nu0.copy()
    oracle = Plant4.from_params(params)
    want_eta, want_nu, want_d = [eta], [nu], [oracle_disturbance(0.0, eta, nu)]
    for k in range(steps - 1):
        eta, nu = oracle.rk4(k * dt, eta, nu, thrust, oracle_disturbance, dt)
        want_eta.append(eta)
        want_nu.append(nu)
        want_d.append(oracle_disturbance((k + 1) * dt, eta, nu))
    want_eta, want_nu, want_d = np.array(want_eta), np.array(want_nu), np.array(want_d)
    assert np.abs(want_eta[-1] - eta0).max() > 1.0  # the vehicle went somewhere
    for got, want in ((result.eta, want_eta), (result.nu, want_nu), (result.tau_d, want_d)):
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10 * np.abs(want).max())


def test_engine_rk4_converges_with_fourth_order(haima):
    disturbance = SumOfDisturbances(
        [
            Sinusoid([800.0, 300.0, 0.0, 200.0], [1.0, 2.0, 0.0, 0.5], [0.0, np.pi / 2, 0.0, 0.0]),
            Constant([0.0, 0.0, 500.0, 0.0]),
        ]
    )
    eta0, nu0 = np.array([0.0, 0.0, 5.0, 0.3]), np.array([0.5, -0.2, 0.1, 0.05])
    thrust = np.array([1000.0, -500.0, 200.0, 300.0])

    def integrate(dt, t_end=2.0):
        steps = round(t_end / dt)
        r = open_loop_run(haima, haima.params, thrust, disturbance, eta0, nu0, dt, steps + 1)
        assert r.t[-1] == pytest.approx(t_end)
        return np.concatenate([r.eta[-1], r.nu[-1]])

    reference = integrate(0.005)
    errors = [np.abs(integrate(dt) - reference).max() for dt in (0.2, 0.1, 0.05)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 3.6), orders


# -- parameters --------------------------------------------------------------------------------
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


# -- the 6-DoF plant (docs/spec.md §8) ----------------------------------------------------------
@pytest.fixture(scope="module")
def model6():
    return build_model(load_preset("haima-6dof").params)


@settings(deadline=None)
@given(velocity6)
def test_6dof_coriolis_does_no_work_and_damping_dissipates(model6, nu):
    scale = np.abs(model6.mass_matrix).max() * np.abs(nu).max() ** 3
    assert abs(nu @ coriolis_times_nu(model6, nu)) <= 1e-12 * scale + 1e-15
    assert nu @ damping_times_nu(model6, nu) >= 0.0


def test_6dof_state_derivative_solves_the_equation_of_motion(model6):
    eta = np.array([1.0, -2.0, 7.0, 0.1, -0.2, 2.5])
    nu = np.array([0.4, -0.3, 0.2, 0.05, -0.04, 0.1])
    tau = np.array([1200.0, -800.0, 300.0, 40.0, -60.0, 150.0])
    eta_dot, nu_dot = state_derivative(model6, eta, nu, tau)
    np.testing.assert_allclose(eta_dot, kinematic_matrix(eta) @ nu, rtol=1e-12, atol=1e-14)
    residual = model6.mass_matrix @ nu_dot + nonlinear_terms(model6, nu, eta) - tau
    np.testing.assert_allclose(residual, 0.0, atol=1e-9 * np.abs(tau).max())
    # at rest and level the restoring force is Fossen's: heave -(W - B), no moments
    g0 = nonlinear_terms(model6, np.zeros(6))
    np.testing.assert_allclose(g0, [0, 0, -(model6.weight - model6.buoyancy), 0, 0, 0], atol=1e-9)
    energy = 0.5 * nu @ model6.mass_matrix @ nu
    assert kinetic_energy(model6, nu) == pytest.approx(energy, rel=1e-12)
