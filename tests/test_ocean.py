"""Currents, navigation sensors and thruster faults: each against an independent calculation,
and both engines the same with every effect on."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from oracle import Plant4, R_zyx
from rovtrack.actuators.configuration import ThrusterConfig
from rovtrack.errors import ScenarioError
from rovtrack.scenario import load_scenario
from rovtrack.sim import simulate
from rovtrack.sim.engines import simulate_compiled

OPEN = """
name = "ocean"
duration = {duration}
dt = {dt}
{top}
[vehicle]
preset = "{vehicle}"
{vehicle_extra}
[uncertainty]
delta = 0.0
[initial]
eta = {eta}
[trajectory]
kind = "waypoints"
t = [0.0]
eta = [[0.0, 0.0, 10.0, 0.0]]
[controller]
kind = "open-loop"
{command}
{extra}
"""


def scenario(
    write_scenario,
    extra="",
    *,
    vehicle="haima",
    duration=10.0,
    dt=0.01,
    u=None,
    tau=None,
    top="",
    vehicle_extra="",
):
    dof6 = vehicle != "haima"
    eta = [0.0, 0.0, 10.0, 0.0, 0.0, 0.0] if dof6 else [0.0, 0.0, 10.0, 0.0]
    if u is not None:
        command = f"u = {list(u)}"
    else:
        command = f"tau = {list(tau) if tau is not None else [0.0] * (6 if dof6 else 4)}"
    text = OPEN.format(
        duration=duration,
        dt=dt,
        vehicle=vehicle,
        eta=eta,
        command=command,
        extra=extra,
        top=top,
        vehicle_extra=vehicle_extra,
    )
    return load_scenario(write_scenario(text))


# -- currents -----------------------------------------------------------------------------------
def _oracle_4dof(p, current_ned, t_end, eta0):
    """Fossen's 4-DoF model in a constant irrotational current (tests/oracle.py), by solve_ivp."""
    plant = Plant4.from_params(p)

    def rhs(_, s):
        eta_dot, nu_dot = plant.derivative(s[:4], s[4:], np.zeros(4), current_ned, np.zeros(3))
        return np.r_[eta_dot, nu_dot]

    sol = solve_ivp(rhs, (0, t_end), np.r_[eta0, np.zeros(4)], rtol=1e-11, atol=1e-11)
    return sol.y[:, -1]


def test_a_drifting_4dof_vehicle_follows_fossens_equations(write_scenario):
    current = "[current]\nkind = 'constant'\nspeed = 0.5\ndirection_deg = 60.0"
    sc = scenario(write_scenario, current, duration=40.0)
    result = simulate_compiled(sc.build())
    v = 0.5 * np.array([np.cos(np.radians(60)), np.sin(np.radians(60)), 0.0])
    np.testing.assert_allclose(result.current, np.tile(v, (result.steps, 1)), atol=1e-15)
    # the state after the last step (t = 40 s) is the oracle's at 40 s; the log ends a step before
    loop = sc.build()
    loop.steps += 1
    last = simulate_compiled(loop)
    expected = _oracle_4dof(sc.vehicle.params, v, 40.0, [0.0, 0.0, 10.0, 0.0])
    np.testing.assert_allclose(last.eta[-1], expected[:4], atol=1e-6)
    np.testing.assert_allclose(last.nu[-1], expected[4:], atol=1e-7)
    assert abs(last.eta[-1, 3]) > 1e-3  # the Munk moment turned it: the coupling is exercised


@pytest.mark.parametrize("vehicle", ["haima", "rexrov"])
def test_a_vehicle_without_thrust_ends_up_moving_with_the_current(write_scenario, vehicle):
    current = "[current]\nkind = 'constant'\nspeed = 0.3\ndirection_deg = 90.0"
    # RexROV made neutrally buoyant: rising, its vertical relative flow would couple into sway
    neutral = "W = 18274.7547\nB = 18274.7547" if vehicle == "rexrov" else ""
    sc = scenario(
        write_scenario, current, vehicle=vehicle, duration=600.0, dt=0.05, vehicle_extra=neutral
    )
    result = simulate_compiled(sc.build())
    vx, vy = _ned_velocity(result.eta[-1], result.nu[-1])
    assert np.all(result.nu[0] == 0.0)  # starts at rest
    assert abs(vx) < 2e-3
    assert abs(vy - 0.3) < 2e-3  # moving east with the water: nu_r -> 0


def _ned_velocity(eta, nu):
    """Horizontal NED velocity of body velocity ``nu`` at pose ``eta`` (Fossen 2021 (2.18))."""
    if eta.size == 4:
        v = R_zyx(0.0, 0.0, eta[3]) @ np.r_[nu[:2], 0.0]
    else:
        v = R_zyx(*eta[3:6]) @ nu[:3]
    return v[0], v[1]


def test_a_gauss_markov_current_has_its_mean_variance_and_correlation(write_scenario):
    T, sigma, dt = 5.0, 0.1, 0.1
    current = (
        "[current]\nkind = 'gauss-markov'\nspeed = 0.4\ndirection_deg = 0.0\n"
        f"sigma = {sigma}\ntime_constant = {T}"
    )
    sc = scenario(write_scenario, current, duration=5000.0, dt=dt, top="noise_seed = 11")
    c = simulate_compiled(sc.build()).current
    n_eff = c.shape[0] * dt / (2 * T)
    mean = np.array([0.4, 0.0, 0.0])
    assert np.all(np.abs(c.mean(axis=0) - mean) < 4 * sigma / np.sqrt(n_eff))
    assert np.all(np.abs(c.var(axis=0) / sigma**2 - 1.0) < 0.25)
    d = c - c.mean(axis=0)
    rho = (d[1:] * d[:-1]).sum(axis=0) / (d * d).sum(axis=0)
    np.testing.assert_allclose(rho, np.exp(-dt / T), atol=0.01)
    # the same seed draws the same current; another seed another one
    again = simulate_compiled(sc.build()).current
    assert np.array_equal(again, c)
    other = scenario(write_scenario, current, duration=5000.0, dt=dt, top="noise_seed = 12")
    assert not np.array_equal(simulate_compiled(other.build()).current, c)


def test_still_water_and_a_zero_current_agree(write_scenario):
    sc0 = scenario(write_scenario, tau=[800.0, 300.0, 0.0, 50.0], duration=20.0)
    sc1 = scenario(
        write_scenario,
        "[current]\nkind = 'constant'\nspeed = 0.0",
        tau=[800.0, 300.0, 0.0, 50.0],
        duration=20.0,
    )
    a, b = simulate_compiled(sc0.build()), simulate_compiled(sc1.build())
    # M_RB and M_A are split in the current's law; with no current it is the same model
    np.testing.assert_allclose(b.nu, a.nu, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.eta, a.eta, rtol=0, atol=1e-10)


# -- sensors ------------------------------------------------------------------------------------
def test_measurements_have_the_stated_noise_and_bias(write_scenario):
    sensors = (
        "[sensors.position]\nsigma = 0.2\nbias = [0.5, -0.1]\n"
        "[sensors.velocity]\nsigma = 0.01\nrate = 5.0\n"
    )
    sc = scenario(write_scenario, sensors, duration=200.0, top="noise_seed = 3")
    r = simulate_compiled(sc.build())
    err = r.eta_meas[:, :2] - r.eta[:, :2]
    np.testing.assert_allclose(err.mean(axis=0), [0.5, -0.1], atol=4 * 0.2 / np.sqrt(r.steps))
    np.testing.assert_allclose(err.std(axis=0), 0.2, rtol=0.03)
    np.testing.assert_array_equal(r.eta_meas[:, 2:], r.eta[:, 2:])  # depth, heading: exact
    # the DVL samples every 20 steps and holds: 20 equal values in a row, noise std 0.01
    nu_m = r.nu_meas[:, 0]
    blocks = nu_m.reshape(-1, 20)
    assert np.all(blocks == blocks[:, :1])
    samples = blocks[:, 0] - r.nu[::20, 0]
    assert samples.std() == pytest.approx(0.01, rel=0.1)


def test_measurements_arrive_late_and_are_held(write_scenario):
    sensors = "[sensors.position]\nrate = 2.0\ndelay = 0.3\n"
    sc = scenario(write_scenario, sensors, tau=[2000.0, 500.0, 0.0, 0.0], duration=20.0)
    r = simulate(sc.build())
    period, delay = 50, 30
    k = np.arange(r.steps)
    sample = np.where(k >= delay, period * ((k - delay) // period), 0)
    np.testing.assert_array_equal(r.eta_meas[:, :2], r.eta[sample, :2])
    assert np.abs(r.eta_meas[:, 0] - r.eta[:, 0]).max() > 0.1  # it moved: the lag is visible


def test_the_controller_sees_the_measurements(write_scenario):
    extra = "[sensors.depth]\nbias = 0.5\n"
    text = OPEN.format(
        vehicle_extra="",
        duration=60.0,
        dt=0.01,
        vehicle="haima",
        eta=[0.0, 0.0, 10.0, 0.0],
        top="",
        command="",
        extra=extra,
    ).replace('kind = "open-loop"\n', 'kind = "ndo-stdsmc"\n')
    r = simulate_compiled(load_scenario(write_scenario(text)).build())
    # the controller holds the *measured* depth at 10 m, so the vehicle sits 0.5 m shallower
    assert r.eta[-1, 2] == pytest.approx(9.5, abs=0.02)
    assert r.eta_meas[-1, 2] == pytest.approx(10.0, abs=0.02)


def test_dead_reckoning_filters_a_noisy_slow_fix(write_scenario):
    base = "[sensors.position]\npreset = 'usbl'\n[sensors.velocity]\npreset = 'dvl'\n"
    raw = scenario(
        write_scenario, base, u=[1500.0] * 4 + [0.0] * 4, duration=120.0, top="noise_seed = 5"
    )
    dr = scenario(
        write_scenario,
        base + "[sensors]\nfilter = 'dead-reckoning'\n",
        u=[1500.0] * 4 + [0.0] * 4,
        duration=120.0,
        top="noise_seed = 5",
    )
    a, b = simulate_compiled(raw.build()), simulate_compiled(dr.build())
    err_raw = np.abs(a.eta_meas[:, 0] - a.eta[:, 0])[2000:].mean()
    err_dr = np.abs(b.eta_meas[:, 0] - b.eta[:, 0])[2000:].mean()
    assert err_dr < 0.5 * err_raw


def test_a_delay_that_is_not_whole_steps_is_refused(write_scenario):
    whole = r"sensors\.position\.delay: expected a delay that is a whole number of steps"
    with pytest.raises(ScenarioError, match=whole):
        scenario(write_scenario, "[sensors.position]\ndelay = 0.005\n")
    with pytest.raises(ScenarioError, match=r"sensors\.position\.delay: expected 0 to 60 s"):
        scenario(write_scenario, "[sensors.position]\ndelay = 100.0\n")
    with pytest.raises(ScenarioError, match=r"sensors\.velocity\.sigma: expected 1 or 3 numbers"):
        scenario(write_scenario, "[sensors.velocity]\nsigma = [0.1, 0.2]\n")
    with pytest.raises(ScenarioError, match=r"unknown position preset"):
        scenario(write_scenario, "[sensors.position]\npreset = 'gps'\n")


# -- faults -------------------------------------------------------------------------------------
@pytest.mark.parametrize("aware", ["unaware", "aware"])
def test_a_dead_thruster_delivers_nothing(write_scenario, aware):
    extra = (
        f"[[fault]]\nthruster = 2\nkind = 'dead'\ntime = 1.0\n[allocation]\nfaults = '{aware}'\n"
    )
    sc = scenario(write_scenario, extra, tau=[1500.0, 400.0, 0.0, 300.0], duration=3.0)
    r = simulate(sc.build())
    B = ThrusterConfig.from_vehicle(sc.vehicle).matrix
    assert np.all(r.u_delivered[100:, 1] == 0.0)
    np.testing.assert_array_equal(r.u_delivered[:100], r.u[:100])
    np.testing.assert_allclose(r.tau_T, r.u_delivered @ B.T, atol=1e-9)
    if aware == "aware":  # re-allocated over the healthy thrusters: the force asked is delivered
        assert np.all(r.u[100:, 1] == 0.0)
        np.testing.assert_allclose(r.tau_T[100:], r.tau_c[100:], atol=1e-6)
    else:
        assert np.all(r.u[100:, 1] != 0.0)
        assert np.abs(r.tau_T[100:] - r.tau_c[100:]).max() > 100.0


def test_stuck_and_weak_thrusters(write_scenario):
    extra = (
        "[[fault]]\nthruster = 1\nkind = 'stuck'\nvalue = -500.0\ntime = 0.5\n"
        "[[fault]]\nthruster = 'T3 rear-right'\nkind = 'efficiency'\nvalue = 0.25\ntime = 1.0\n"
    )
    sc = scenario(write_scenario, extra, tau=[1000.0, 0.0, 0.0, 0.0], duration=2.0)
    r = simulate_compiled(sc.build())
    assert np.all(r.u_delivered[50:, 0] == -500.0)
    np.testing.assert_allclose(r.u_delivered[100:, 2], 0.25 * r.u[100:, 2], rtol=1e-15)


def test_a_fault_on_a_missing_thruster_is_refused(write_scenario):
    with pytest.raises(ScenarioError, match=r"fault\[0\]\.thruster: expected a thruster number"):
        scenario(write_scenario, "[[fault]]\nthruster = 9\nkind = 'dead'\n")
    with pytest.raises(ScenarioError, match=r"fault\[0\]\.value: expected a stuck thrust"):
        scenario(write_scenario, "[[fault]]\nthruster = 1\nkind = 'stuck'\nvalue = 1e6\n")


# -- everything at once -------------------------------------------------------------------------
ALL = """
[actuators]
time_constant = 0.05
[current]
kind = "gauss-markov"
speed = 0.3
direction_deg = 30.0
sigma = 0.05
time_constant = 60.0
[sensors]
filter = "dead-reckoning"
[sensors.position]
preset = "usbl"
[sensors.depth]
preset = "pressure"
[sensors.attitude]
preset = "ahrs"
[sensors.velocity]
preset = "dvl"
[sensors.rate]
preset = "gyro"
[[fault]]
thruster = 5
kind = "efficiency"
value = 0.5
time = 4.0
[allocation]
kind = "{allocation}"
faults = "aware"
"""


@pytest.mark.parametrize("vehicle", ["haima", "rexrov"])
@pytest.mark.parametrize("allocation", ["pinv-clip", "redistributed"])
def test_every_effect_gives_the_same_run_in_both_engines(write_scenario, vehicle, allocation):
    text = OPEN.format(
        vehicle_extra="",
        duration=8.0,
        dt=0.01,
        vehicle=vehicle,
        top="noise_seed = 9",
        command="",
        eta=[0.0, 0.0, 10.0, 0.0, 0.0, 0.0] if vehicle == "rexrov" else [0.0, 0.0, 10.0, 0.0],
        extra=ALL.format(allocation=allocation),
    ).replace('kind = "open-loop"\n', 'kind = "ndo-stdsmc"\n')
    loop = load_scenario(write_scenario(text)).build()
    a, b = simulate(loop), simulate_compiled(loop)
    for name in ("eta", "nu", "eta_meas", "nu_meas", "current", "u", "u_delivered", "tau_T"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert np.abs(a.eta_meas - a.eta).max() > 0  # the effects are on
