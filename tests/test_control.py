"""Controllers against the paper's own theory, and the protocol check over every controller."""

from __future__ import annotations

import math

import numpy as np
import pytest

from oracle import Plant4, wrapped, yaw_matrix
from rovtrack.control import (
    CONTROLLERS,
    Controller,
    ControllerCheckError,
    SlidingModeGains,
    build_controller,
    check_controller,
)
from rovtrack.kinematics import wrap

#: The feedback controllers; "open-loop" ignores its inputs by design (tested below).
FEEDBACK = sorted(set(CONTROLLERS) - {"open-loop"})


def test_the_registry_holds_the_built_in_kinds():
    assert {"dsmc", "stdsmc", "ndo-stdsmc", "open-loop"} <= set(CONTROLLERS)
    assert FEEDBACK


@pytest.mark.parametrize("kind", FEEDBACK)
def test_every_registered_controller_passes_the_protocol_check(kind, model):
    check_controller(build_controller(kind, model, 0.01))


def test_open_loop_honours_the_protocol_but_ignores_its_inputs(model):
    ctrl = build_controller("open-loop", model, 0.01, tau=[100.0, -50.0, 20.0, 5.0])
    assert isinstance(ctrl, Controller) and ctrl.kind == "open-loop"
    ctrl.reset(np.zeros(4), np.zeros(4))
    tau = ctrl.command(0.0, np.ones(4), np.ones(4), np.zeros(4), np.zeros(4))
    np.testing.assert_array_equal(tau, [100.0, -50.0, 20.0, 5.0])
    assert tau.dtype == float and ctrl.disturbance_estimate() is None
    assert ctrl.direct_thrust is None
    ctrl.update(np.ones(4), tau, 0.01)
    np.testing.assert_array_equal(ctrl.command(1.0, -np.ones(4), 2 * np.ones(4), np.ones(4),
                                               np.ones(4)), tau)  # fmt: skip
    with pytest.raises(ControllerCheckError, match="ignores its inputs"):
        check_controller(ctrl)
    thrusts = build_controller("open-loop", model, 0.01, u=[10.0] * 8)
    np.testing.assert_array_equal(thrusts.direct_thrust, 10.0)
    np.testing.assert_array_equal(thrusts.command(0.0, *np.ones((4, 4))), 0.0)
    with pytest.raises(ValueError, match="exactly one"):
        build_controller("open-loop", model, 0.01)
    with pytest.raises(ValueError, match="exactly one"):
        build_controller("open-loop", model, 0.01, tau=[1.0] * 4, u=[1.0] * 8)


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


def outer_loop_only(model, kind, eta_e0, t_end, dt=1e-4):
    """Integrate the controller's outer loop with v_e = 0 (nu = v_c exactly) at a constant
    reference: its ``v_c`` and ``S_w``, its ``∫eta_e`` (forward Euler in ``update``).

    Returns times and S_w(t) (4 columns).
    """
    ctrl = build_controller(kind, model, 0.01)
    eta_d, rate = np.array([0.0, 0.0, 10.0, 0.0]), np.zeros(4)
    eta = eta_d - eta_e0
    nu = np.zeros(4)
    ctrl.reset(eta, nu)
    times, surfaces = [], []
    for k in range(round(t_end / dt)):
        tau = ctrl.command(k * dt, eta, nu, eta_d, rate)
        signals = ctrl.signals
        times.append(k * dt)
        surfaces.append(signals["S_w"])
        nu = signals["v_c"]
        eta = eta + dt * (yaw_matrix(eta[3]) @ nu)
        ctrl.update(nu, tau, dt)
    return np.array(times), np.array(surfaces)


def test_outer_surface_reaches_zero_within_the_time_of_eq_30(model):
    gains = SlidingModeGains.for_kind("stdsmc")
    eta_e0 = np.array([2.0, -1.0, 0.5, 0.8])
    rho1, k = gains.rho1[0], gains.k[0]
    t_r = 2.0 / k * np.log((rho1 + k * np.sqrt(np.abs(eta_e0))) / rho1)  # (30), S_w(0) = eta_e(0)
    times, s_w = outer_loop_only(model, "stdsmc", eta_e0, 1.05 * t_r.max())
    for axis in range(4):
        reached = np.abs(s_w[:, axis]) < 1e-6
        first = times[np.argmax(reached)]
        assert reached.any(), axis
        assert first <= t_r[axis] * 1.01, (axis, first, t_r[axis])
        assert first >= t_r[axis] * 0.9  # (30) is exact for this ODE, not just a bound
        assert np.all(np.abs(s_w[times > t_r[axis] * 1.01, axis]) < 1e-3)


def test_dsmc_outer_law_only_converges_asymptotically(model):
    """Remark 1: with S_w' = -rho1 S_w the surface is not zero at STDSMC's t_r."""
    gains = SlidingModeGains.for_kind("dsmc")
    eta_e0 = np.array([2.0, -1.0, 0.5, 0.8])
    t_r = 2.0 * np.log((0.1 + np.sqrt(np.abs(eta_e0))) / 0.1)
    times, s_w = outer_loop_only(model, "dsmc", eta_e0, t_r.max(), dt=1e-3)
    final = s_w[-1]
    expected = eta_e0 * np.exp(-gains.rho1 * times[-1])
    np.testing.assert_allclose(final, expected, rtol=2e-3)
    assert np.all(np.abs(final) > 0.1 * np.abs(eta_e0))


def test_first_command_at_rest_on_the_reference_is_the_restoring_force(model):
    """v_c_dot = 0 at k = 0 and g0 enters through N0 (docs/spec.md §4 choices)."""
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


def test_yaw_error_is_wrapped(model):
    assert wrap((math.pi - 0.1) - (-math.pi + 0.1)) == pytest.approx(-0.2)
    assert wrap(math.pi) == pytest.approx(-math.pi)  # [-pi, pi)
    for a in (-7.0, -math.pi, 0.3, math.pi, 12.5):
        assert wrap(a) == pytest.approx(wrapped(a), abs=1e-15)
    ctrl = build_controller("stdsmc", model, 0.01)
    eta = np.array([0.0, 0.0, 5.0, -math.pi + 0.1])
    ctrl.command(0.0, eta, np.zeros(4), np.array([0.0, 0.0, 5.0, math.pi - 0.1]), np.zeros(4))
    assert ctrl.signals["eta_e"][3] == pytest.approx(-0.2)


# -- the three laws against docs/spec.md §4 written out with numpy -----------------------------
class SpecController:
    """docs/spec.md §4 and §4.1 in numpy: DSMC, STDSMC, NDO-STDSMC without anti-windup."""

    def __init__(self, kind, model, gains, sample_time):
        self.kind, self.model, self.g, self.ts = kind, model, gains, sample_time

    def n0(self, nu):
        return Plant4.from_model(self.model).forces(nu)

    def reset(self, nu0):
        self.int_eta, self.int_ve, self.int_sign = np.zeros(4), np.zeros(4), np.zeros(4)
        self.v_c_prev = None
        self.S = -self.g.K * self.model.mass * nu0

    def command(self, eta, nu, eta_d, eta_d_dot):
        g, m = self.g, self.model.mass
        e = eta_d - eta
        e[3] = wrapped(e[3])
        s_w = e + g.gamma1 * self.int_eta
        if self.kind == "dsmc":
            rate = eta_d_dot + g.gamma1 * e + g.rho1 * s_w
        else:
            rate = eta_d_dot + g.gamma1 * e + g.rho1 * np.sqrt(np.abs(s_w)) * np.sign(s_w)
            rate = rate + g.k * s_w
        v_c = yaw_matrix(eta[3]).T @ rate
        v_c_dot = np.zeros(4) if self.v_c_prev is None else (v_c - self.v_c_prev) / self.ts
        v_e = v_c - nu
        s_n = v_e + g.gamma2 * self.int_ve
        if self.kind == "dsmc":
            reach = g.rho3 * np.sign(s_n)
        else:
            reach = g.rho2 * np.sqrt(np.abs(s_n)) * np.sign(s_n) + g.rho3 * self.int_sign
        tau = self.n0(nu) + m * (v_c_dot + g.gamma2 * v_e + reach)
        if self.kind == "ndo-stdsmc":
            tau = tau - (self.S + g.K * m * nu)
        self.e, self.v_c, self.v_e, self.s_n = e, v_c, v_e, s_n
        return tau

    def update(self, nu, tau_T, dt):
        if self.kind == "ndo-stdsmc":
            K = self.g.K
            estimate = self.S + K * self.model.mass * nu
            self.S = self.S + dt * (-K * estimate + K * (self.n0(nu) - tau_T))
        self.int_eta = self.int_eta + dt * self.e
        self.int_ve = self.int_ve + dt * self.v_e
        self.int_sign = self.int_sign + dt * np.sign(self.s_n)
        self.v_c_prev = self.v_c


@pytest.mark.parametrize("kind", ["dsmc", "stdsmc", "ndo-stdsmc"])
def test_laws_are_the_spec_equations(model, kind):
    """40 steps of random measurements and applied forces: the library's commands, integrals
    and estimate are those of docs/spec.md §4 computed with numpy (to rounding)."""
    gains = {"gamma1": [0.3, 0.4, 0.2, 0.5], "K": [30.0, 20.0, 10.0, 5.0]}
    gains = {k: v for k, v in gains.items() if k != "K" or kind == "ndo-stdsmc"}
    ctrl = build_controller(kind, model, 0.01, **gains)
    spec = SpecController(kind, model, ctrl.gains, 0.01)
    rng = np.random.default_rng(8)
    eta, nu = np.array([0.5, 1.0, 9.0, 3.0]), np.array([0.2, -0.1, 0.05, 0.02])
    ctrl.reset(eta, nu)
    spec.reset(nu)
    for k in range(40):
        eta_d = np.array([1.0, 0.5, 9.5, -3.0]) + 0.01 * k  # yaw error across ±pi
        eta_d_dot = np.array([0.3, -0.2, 0.1, 0.05])
        tau = ctrl.command(k * 0.01, eta, nu, eta_d, eta_d_dot)
        want = spec.command(eta.copy(), nu, eta_d, eta_d_dot)
        np.testing.assert_allclose(tau, want, rtol=1e-10, atol=1e-10 * np.abs(want).max())
        np.testing.assert_allclose(ctrl.signals["S_n"], spec.s_n, rtol=1e-10, atol=1e-12)
        if kind == "ndo-stdsmc":
            estimate = spec.S + spec.g.K * model.mass * nu
            np.testing.assert_allclose(ctrl.disturbance_estimate(), estimate, rtol=1e-10,
                                       atol=1e-10 * np.abs(estimate).max())  # fmt: skip
        else:
            assert ctrl.disturbance_estimate() is None
        tau_T = tau + rng.normal(0.0, 200.0, 4)
        ctrl.update(nu, tau_T, 0.01)
        spec.update(nu, tau_T, 0.01)
        for got, expected in ((ctrl.int_eta_e, spec.int_eta), (ctrl.int_v_e, spec.int_ve),
                              (ctrl.int_sign_s_n, spec.int_sign)):  # fmt: skip
            np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-13)
        eta = eta + 0.01 * (yaw_matrix(eta[3]) @ nu) + rng.normal(0.0, 0.01, 4)
        nu = nu + rng.normal(0.0, 0.02, 4)
