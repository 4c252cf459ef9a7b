"""Controllers against the paper's own theory, and the protocol check over every controller."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rovtrack.angles import pose_error
from rovtrack.control import (
    CONTROLLERS,
    ControllerCheckError,
    SlidingModeGains,
    build_controller,
    check_controller,
)
from rovtrack.control.sliding import linear_reference, super_twisting_reference
from rovtrack.vehicle import rotation


@pytest.mark.parametrize("kind", sorted(CONTROLLERS))
def test_every_registered_controller_passes_the_protocol_check(kind, model):
    check_controller(build_controller(kind, model, 0.01))


def test_the_check_rejects_a_broken_controller(model):
    class WrongShape:
        kind = "broken"

        def reset(self, eta0, nu0):
            pass

        def command(self, t, eta, nu, eta_d, eta_d_dot):
            return np.zeros(3)

        def update(self, nu, tau_applied, dt):
            pass

        def disturbance_estimate(self):
            return None

    with pytest.raises(ControllerCheckError, match="shape"):
        check_controller(WrongShape())

    class Stateful(WrongShape):
        calls = 0

        def command(self, t, eta, nu, eta_d, eta_d_dot):
            Stateful.calls += 1  # state that reset() does not clear
            return np.full(4, float(Stateful.calls))

    with pytest.raises(ControllerCheckError, match="reset"):
        check_controller(Stateful())
    with pytest.raises(ControllerCheckError, match="lacks"):
        check_controller(object())


def outer_loop_only(reference_law, gains, eta_e0, t_end, dt=1e-4):
    """Integrate the outer loop with v_e = 0 (nu = v_c exactly) at a constant reference.

    Returns times and S_w(t) (4 columns).
    """
    eta_d = np.array([0.0, 0.0, 10.0, 0.0])
    eta = eta_d - eta_e0
    integral = np.zeros(4)
    times, surfaces = [], []
    for k in range(round(t_end / dt)):
        e = pose_error(eta_d, eta)
        s_w = e + gains.gamma1 * integral
        times.append(k * dt)
        surfaces.append(s_w)
        v_c = reference_law(eta[3], e, s_w, np.zeros(4), gains)
        eta = eta + dt * (rotation(eta[3]) @ v_c)
        integral = integral + dt * e
    return np.array(times), np.array(surfaces)


def test_outer_surface_reaches_zero_within_the_time_of_eq_30():
    gains = SlidingModeGains.for_kind("stdsmc")
    eta_e0 = np.array([2.0, -1.0, 0.5, 0.8])
    rho1, k = gains.rho1[0], gains.k[0]
    t_r = 2.0 / k * np.log((rho1 + k * np.sqrt(np.abs(eta_e0))) / rho1)  # (30), S_w(0) = eta_e(0)
    times, s_w = outer_loop_only(super_twisting_reference, gains, eta_e0, 1.05 * t_r.max())
    for axis in range(4):
        reached = np.abs(s_w[:, axis]) < 1e-6
        first = times[np.argmax(reached)]
        assert reached.any(), axis
        assert first <= t_r[axis] * 1.01, (axis, first, t_r[axis])
        assert first >= t_r[axis] * 0.9  # (30) is exact for this ODE, not just a bound
        assert np.all(np.abs(s_w[times > t_r[axis] * 1.01, axis]) < 1e-3)


def test_dsmc_outer_law_only_converges_asymptotically():
    """Remark 1: with S_w' = -rho1 S_w the surface is not zero at STDSMC's t_r."""
    gains = SlidingModeGains.for_kind("dsmc")
    eta_e0 = np.array([2.0, -1.0, 0.5, 0.8])
    t_r = 2.0 * np.log((0.1 + np.sqrt(np.abs(eta_e0))) / 0.1)
    times, s_w = outer_loop_only(linear_reference, gains, eta_e0, t_r.max(), dt=1e-3)
    final = s_w[-1]
    expected = eta_e0 * np.exp(-gains.rho1 * times[-1])
    np.testing.assert_allclose(final, expected, rtol=2e-3)
    assert np.all(np.abs(final) > 0.1 * np.abs(eta_e0))


def test_first_command_at_rest_on_the_reference_is_the_restoring_force(model):
    """v_c_dot = 0 at k = 0 and g0 enters through N0 (SPEC §4 choices)."""
    for kind in ("dsmc", "stdsmc", "ndo-stdsmc"):
        ctrl = build_controller(kind, model, 0.01)
        eta = np.array([1.0, 2.0, 5.0, 0.3])
        ctrl.reset(eta, np.zeros(4))
        tau = ctrl.command(0.0, eta, np.zeros(4), eta.copy(), np.zeros(4))
        np.testing.assert_allclose(tau, model.restoring, atol=1e-12)


def test_ndo_stdsmc_subtracts_the_estimate_from_the_stdsmc_law(model):
    gains = {"rho2": 0.036, "rho3": 0.0005}
    plain = build_controller("stdsmc", model, 0.01, **gains)
    ndo = build_controller("ndo-stdsmc", model, 0.01)
    eta0, nu0 = np.array([0, 1, 9, 0.0]), np.array([0.2, 0.0, 0.1, 0.0])
    plain.reset(eta0, nu0)
    ndo.reset(eta0, nu0)
    eta_d, rate = np.array([0.5, 1.0, 9.5, 0.1]), np.array([0.4, 0, 0, 0])
    tau_applied = np.array([1500.0, -300.0, 800.0, 100.0])
    for k in range(5):
        a = plain.command(k * 0.01, eta0, nu0, eta_d, rate)
        b = ndo.command(k * 0.01, eta0, nu0, eta_d, rate)
        np.testing.assert_allclose(b, a - ndo.disturbance_estimate(), rtol=1e-12, atol=1e-9)
        plain.update(nu0, tau_applied, 0.01)
        ndo.update(nu0, tau_applied, 0.01)
    assert plain.disturbance_estimate() is None
    assert np.abs(ndo.disturbance_estimate()).max() > 0


def test_yaw_error_is_wrapped():
    e = pose_error(np.array([0, 0, 0, math.pi - 0.1]), np.array([0, 0, 0, -math.pi + 0.1]))
    assert e[3] == pytest.approx(-0.2)
