"""The PID baselines: protocol, the stated gain rule, integral action, both engines."""

from __future__ import annotations

import numpy as np
import pytest

from oracle import Plant4, wrapped, yaw_matrix
from rovtrack.control import CONTROLLERS, check_controller
from rovtrack.control.pid import DEFAULT_BANDWIDTH, PID, default_gains
from rovtrack.errors import ScenarioError
from rovtrack.scenario import load_scenario
from rovtrack.sim import simulate
from rovtrack.sim.engines import simulate_compiled

KINDS = ("pid", "ndo-pid", "fl-pid")

HOLD = """
name = "hold"
duration = {duration}
[vehicle]
preset = "{preset}"
[uncertainty]
delta = {delta}
[initial]
eta = {eta}
[trajectory]
kind = "waypoints"
t = [0.0]
eta = [[1.0, -1.0, 8.0, 0.5]]
[[disturbance]]
kind = "constant"
value = [800.0, -600.0, 400.0, 300.0]
[controller]
kind = "{kind}"
{extra}
"""


def hold(write_scenario, kind, duration=200.0, preset="haima", delta=0.2, extra=""):
    eta = [0.0, 0.0, 7.0, 0.0] if preset == "haima" else [0.0, 0.0, 7.0, 0.0, 0.0, 0.0]
    text = HOLD.format(duration=duration, preset=preset, delta=delta, eta=eta, kind=kind,
                       extra=extra)  # fmt: skip
    return load_scenario(write_scenario(text))


@pytest.mark.parametrize("kind", KINDS)
def test_the_baselines_honour_the_protocol(kind, model):
    check_controller(CONTROLLERS[kind](model, 0.01))


def test_default_gains_follow_the_stated_rule(model):
    w = DEFAULT_BANDWIDTH
    gains = PID(model).gains
    np.testing.assert_allclose(gains["kp"], model.mass * w**2)
    np.testing.assert_allclose(gains["kd"], 2.0 * model.mass * w)
    np.testing.assert_allclose(gains["ki"], model.mass * w**3 / 10.0)
    fl = default_gains("fl-pid", model, bandwidth=2.0, damping=0.7)
    np.testing.assert_allclose(fl["kp"], 4.0)
    np.testing.assert_allclose(fl["kd"], 2.8)
    assert PID(model, kp=7.0).gains["kp"].tolist() == [7.0] * 4  # a given gain replaces the rule


@pytest.mark.parametrize("kind", KINDS)
def test_integral_action_removes_a_constant_disturbance(write_scenario, kind):
    """A constant force and a 20 % model error: the steady-state pose error goes to zero."""
    result = simulate_compiled(hold(write_scenario, kind).build())
    final = np.abs(result.error[-500:]).max(axis=0)
    assert final.max() < 2e-3, final
    assert np.abs(result.error[0]).max() > 0.5  # it did have an error to remove
    if kind == "ndo-pid":  # the observer takes over the constant force
        np.testing.assert_allclose(result.tau_hat_L[-1], result.tau_L[-1], rtol=1e-3, atol=1.0)


def test_without_integral_a_pd_keeps_an_offset(write_scenario):
    """The same hold as a PD (ki = 0): the constant force leaves a steady offset."""
    result = simulate_compiled(hold(write_scenario, "pid", extra="ki = 0.0").build())
    assert np.abs(result.error[-1, :3]).max() > 0.05


def spec_pid(kind, model, gains, integral, eta, nu, eta_d, eta_d_dot):
    """The module docstring's laws in numpy (tests/oracle.py's N0 and J(psi))."""
    plant = Plant4.from_model(model)
    J = yaw_matrix(eta[3])
    e = eta_d - eta
    e[3] = wrapped(e[3])
    pid = gains["kp"] * e + gains["ki"] * integral + gains["kd"] * (eta_d_dot - J @ nu)
    if kind == "fl-pid":
        return plant.forces(nu) + model.mass * (J.T @ pid), e
    return J.T @ pid + plant.forces(J.T @ eta_d_dot), e  # the feed-forward N0(J^T eta_d_dot)


@pytest.mark.parametrize("kind", ["pid", "fl-pid"])
def test_pid_laws_equal_the_docstrings_equations(kind, model):
    """Commands and integrals over a few steps at headings where J(psi) mixes x and y, with
    a moving reference (the feed-forward ``N0(J^T eta_d_dot)`` is exercised)."""
    rng = np.random.default_rng(7)
    ctrl = CONTROLLERS[kind](model, 0.01, anti_windup="none")
    eta = np.array([1.0, -2.0, 8.0, 2.5])
    nu = np.array([0.4, -0.3, 0.1, 0.05])
    ctrl.reset(eta, nu)
    integral, dt = np.zeros(4), 0.01
    for k in range(5):
        eta_d = eta + rng.normal(0.0, 0.5, 4)
        eta_d_dot = np.array([0.8, -0.6, 0.2, 0.1]) * (1 + k)
        tau = ctrl.command(k * dt, eta.copy(), nu.copy(), eta_d, eta_d_dot)
        want, e = spec_pid(kind, model, ctrl.gains, integral, eta, nu, eta_d, eta_d_dot)
        np.testing.assert_allclose(tau, want, rtol=1e-12, atol=1e-9)
        ctrl.update(nu, tau, dt)
        integral = integral + dt * e
        np.testing.assert_allclose(ctrl.integral, integral, rtol=1e-12, atol=1e-15)
        eta = eta + dt * (yaw_matrix(eta[3]) @ nu) + rng.normal(0.0, 0.2, 4)
        nu = nu + rng.normal(0.0, 0.1, 4)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("preset", ["haima", "rexrov"])
def test_both_engines_agree_bit_for_bit(write_scenario, kind, preset):
    sc = hold(write_scenario, kind, duration=20.0, preset=preset)
    python, compiled = simulate(sc.build()), simulate_compiled(sc.build())
    for attr in ("eta", "nu", "u", "tau_c", "tau_T", "tau_L"):
        np.testing.assert_array_equal(getattr(python, attr), getattr(compiled, attr))
    assert (python.tau_hat_L is None) == (kind != "ndo-pid")


def test_anti_windup_holds_the_integral_when_saturated(write_scenario):
    """A 50 m step saturates the thrusters: with anti-windup the integral stays small."""
    text = HOLD.replace("eta = [[1.0, -1.0, 8.0, 0.5]]", "eta = [[50.0, 0.0, 8.0, 0.0]]")
    results = {}
    for option in ("conditional", "none"):
        path = write_scenario(text.format(duration=20.0, preset="haima", delta=0.0,
                                          eta=[0.0, 0.0, 8.0, 0.0], kind="pid",
                                          extra=f'anti_windup = "{option}"'),
                              name=f"{option}.toml")  # fmt: skip
        loop = load_scenario(path).build()
        simulate(loop)
        results[option] = loop.controller.integral
    assert abs(results["none"][0]) > 10 * abs(results["conditional"][0])


def test_bad_pid_tables_are_one_line_errors(write_scenario):
    with pytest.raises(ScenarioError, match="only ndo-pid has it"):
        hold(write_scenario, "pid", extra="K = 10.0")
    with pytest.raises(ScenarioError, match=r"controller\.rho2"):
        hold(write_scenario, "pid", extra="rho2 = 1.0")
    with pytest.raises(ScenarioError, match=r"controller\.bandwidth"):
        hold(write_scenario, "fl-pid", extra="bandwidth = -1.0")
