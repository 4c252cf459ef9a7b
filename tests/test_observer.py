"""The nonlinear disturbance observer (10): convergence at rate K (13), boundedness (17).

The plant is integrated by a plain numpy RK4 of docs/spec.md §2 (``tests/oracle.py``; the
observer is the library's); the NDO-STDSMC carries the same observer inside its state.
"""

from __future__ import annotations

import numpy as np
import pytest

from oracle import Plant4
from rovtrack.control import NonlinearDisturbanceObserver, build_controller
from rovtrack.vehicle import acceleration, nonlinear_terms


def observe(model, disturbance, gain, t_end, dt=0.001):
    """Plant = nominal, constant thrust; return times, tau_L and the estimate."""
    thrust = np.array([800.0, -300.0, 500.0, 120.0])
    observer = NonlinearDisturbanceObserver(model, gain)
    eta, nu = np.array([0.0, 0.0, 10.0, 0.0]), np.array([0.3, 0.0, 0.0, 0.0])
    observer.reset(nu)
    plant = Plant4.from_model(model)
    times, truth, estimate = [], [], []
    for k in range(round(t_end / dt)):
        t = k * dt
        nu_dot = acceleration(model, nu, thrust + disturbance(t, eta, nu))
        tau_L = model.mass * nu_dot + nonlinear_terms(model, nu) - thrust
        times.append(t)
        truth.append(tau_L)
        estimate.append(observer.estimate(nu))
        observer.step(nu, thrust, dt)
        eta, nu = plant.rk4(t, eta, nu, thrust, disturbance, dt)
    return np.array(times), np.array(truth), np.array(estimate)


def test_the_oracles_plant_is_the_librarys(model):
    nu = np.array([0.4, -0.3, 0.2, 0.1])
    tau = np.array([1200.0, -800.0, 300.0, 150.0])
    _, nu_dot = Plant4.from_model(model).derivative(np.zeros(4), nu, tau)
    np.testing.assert_allclose(nu_dot, acceleration(model, nu, tau), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("gain", [30.0, 10.0])
def test_estimate_converges_to_a_constant_disturbance_at_rate_k(model, gain):
    d = np.array([2000.0, -1500.0, 1000.0, 500.0])
    times, truth, estimate = observe(model, lambda t, eta, nu: d, gain, 5.0 / gain)
    np.testing.assert_allclose(truth, np.broadcast_to(d, truth.shape), rtol=1e-9)
    error = np.abs(truth - estimate)
    np.testing.assert_allclose(error[0], np.abs(d))  # tau_hat_L(0) = 0
    # error(t) = error(0) exp(-K t): fit the rate over the first 3 time constants
    window = times < 3.0 / gain
    rate = -np.polyfit(times[window], np.log(error[window] / error[0]), 1)[0]
    assert rate == pytest.approx(gain, rel=0.03)
    assert np.all(error[-1] < 0.01 * np.abs(d))


def test_error_stays_bounded_by_the_disturbance_rate_over_k(model):
    """(17): the error is ultimately bounded; for a sinusoid it lags by ~ A omega / K."""
    amplitude, omega, gain = 5000.0, 0.3, 30.0

    def disturbance(t, eta, nu):
        return amplitude * np.sin(omega * t) * np.ones(4)

    times, truth, estimate = observe(model, disturbance, gain, 20.0, dt=0.005)
    late = times > 1.0
    error = np.abs(truth - estimate)[late]
    assert error.max() <= 1.1 * amplitude * omega / gain
    assert error.max() >= 0.5 * amplitude * omega / gain  # it is a lag, not zero


def test_one_forward_euler_step_of_eq_10(model):
    """S += dt (-K tau_hat_L + K (N0(nu) - tau_T)), written out."""
    gain = np.array([30.0, 20.0, 10.0, 5.0])
    observer = NonlinearDisturbanceObserver(model, gain)
    nu0 = np.array([0.2, -0.1, 0.05, 0.02])
    observer.reset(nu0)
    np.testing.assert_allclose(observer.estimate(nu0), 0.0, atol=1e-12)
    nu, tau_T, dt = np.array([0.25, -0.05, 0.0, 0.03]), np.array([900.0, -200.0, 50, 30.0]), 0.01
    S = -gain * model.mass * nu0
    tau_hat = S + gain * model.mass * nu
    np.testing.assert_allclose(observer.estimate(nu), tau_hat, rtol=1e-12)
    observer.step(nu, tau_T, dt)
    S = S + dt * (-gain * tau_hat + gain * (nonlinear_terms(model, nu) - tau_T))
    np.testing.assert_allclose(observer.estimate(nu), S + gain * model.mass * nu, rtol=1e-12)


def test_the_ndo_stdsmc_runs_the_same_observer(model):
    """The controller's estimate is the standalone observer's, step by step (same K, inputs)."""
    ctrl = build_controller("ndo-stdsmc", model, 0.01, K=[30.0, 20.0, 10.0, 40.0])
    observer = NonlinearDisturbanceObserver(model, [30.0, 20.0, 10.0, 40.0])
    eta, nu = np.array([0.0, 1.0, 9.0, 0.1]), np.array([0.3, -0.1, 0.05, 0.01])
    ctrl.reset(eta, nu)
    observer.reset(nu)
    rng = np.random.default_rng(3)
    for k in range(20):
        tau_c = ctrl.command(k * 0.01, eta, nu, eta + 0.1, np.zeros(4))
        np.testing.assert_array_equal(ctrl.disturbance_estimate(), observer.estimate(nu))
        tau_T = tau_c + rng.normal(0.0, 100.0, 4)
        ctrl.update(nu, tau_T, 0.01)
        observer.step(nu, tau_T, 0.01)
        nu = nu + rng.normal(0.0, 0.01, 4)
    assert np.abs(observer.estimate(nu)).max() > 10.0


def test_gain_must_be_positive(model):
    with pytest.raises(ValueError):
        NonlinearDisturbanceObserver(model, [30.0, 30.0, 0.0, 30.0])
    with pytest.raises(ValueError, match="positive"):
        build_controller("ndo-stdsmc", model, 0.01, K=[30.0, 30.0, 0.0, 30.0])
