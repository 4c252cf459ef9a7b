"""The nonlinear disturbance observer (10): convergence at rate K (13), boundedness (17)."""

from __future__ import annotations

import numpy as np
import pytest

from rovtrack.control import NonlinearDisturbanceObserver
from rovtrack.vehicle import acceleration, nonlinear_terms, rk4_step


def observe(model, disturbance, gain, t_end, dt=0.001):
    """Plant = nominal, constant thrust; return times, tau_L and the estimate."""
    thrust = np.array([800.0, -300.0, 500.0, 120.0])
    observer = NonlinearDisturbanceObserver(model, gain)
    eta, nu = np.array([0.0, 0.0, 10.0, 0.0]), np.array([0.3, 0.0, 0.0, 0.0])
    observer.reset(nu)
    times, truth, estimate = [], [], []
    for k in range(round(t_end / dt)):
        t = k * dt
        nu_dot = acceleration(model, nu, thrust + disturbance(t, eta, nu))
        tau_L = model.mass * nu_dot + nonlinear_terms(model, nu) - thrust
        times.append(t)
        truth.append(tau_L)
        estimate.append(observer.estimate(nu))
        observer.step(nu, thrust, dt)
        eta, nu = rk4_step(model, t, eta, nu, thrust, disturbance, dt)
    return np.array(times), np.array(truth), np.array(estimate)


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


def test_gain_must_be_positive(model):
    with pytest.raises(ValueError):
        NonlinearDisturbanceObserver(model, [30.0, 30.0, 0.0, 30.0])
