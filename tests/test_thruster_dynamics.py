"""Thruster dynamics ([actuators]): lag, rate limit, dead band; off by default, both engines."""

from __future__ import annotations

import numpy as np
import pytest

from rovtrack.actuators.configuration import ThrusterConfig
from rovtrack.errors import ScenarioError
from rovtrack.scenario import load_scenario
from rovtrack.sim import simulate
from rovtrack.sim.engines import simulate_compiled

OPEN = """
name = "thrusters"
duration = {duration}
[uncertainty]
delta = 0.0
[initial]
eta = [0.0, 0.0, 10.0, 0.0]
[trajectory]
kind = "waypoints"
t = [0.0]
eta = [[0.0, 0.0, 10.0, 0.0]]
[controller]
kind = "open-loop"
u = {u}
{actuators}
"""


def open_loop(write_scenario, u, actuators, duration=3.0):
    text = OPEN.format(duration=duration, u=u, actuators=actuators)
    return load_scenario(write_scenario(text))


def test_a_lag_delivers_the_step_response(write_scenario):
    T, dt = 0.5, 0.01
    sc = open_loop(write_scenario, [1000.0] + [0.0] * 7, "[actuators]\ntime_constant = 0.5")
    result = simulate_compiled(sc.build())
    t = np.arange(result.steps) * dt
    # the delivered thrust at t_k is the step response 1000 (1 - exp(-t/T)), exactly
    np.testing.assert_allclose(result.u_delivered[:, 0], 1000.0 * (1.0 - np.exp(-t / T)),
                               rtol=1e-12, atol=1e-9)  # fmt: skip
    assert np.all(result.u[:, 0] == 1000.0)  # what is asked does not lag
    # the force over step k is B_T times its mean over [t_k, t_k + dt] (an exact impulse)
    mean = 1000.0 * (1.0 - (T / dt) * (np.exp(-t / T) - np.exp(-(t + dt) / T)))
    config = ThrusterConfig.from_vehicle(sc.vehicle)
    np.testing.assert_allclose(result.tau_T, np.outer(mean, config.matrix[:, 0]), atol=1e-9)


def test_a_rate_limit_is_never_exceeded(write_scenario):
    R, dt = 500.0, 0.01
    sc = open_loop(
        write_scenario,
        [3000.0, -2500.0, 0, 0, 1500.0, 0, 0, 0],
        f"[actuators]\nrate_limit = {R}",
        duration=4.0,
    )
    result = simulate(sc.build())
    delivered = result.u_delivered
    assert np.abs(np.diff(delivered, axis=0)).max() <= R * dt * (1 + 1e-12)
    k = np.arange(result.steps)
    np.testing.assert_allclose(delivered[:, 4], np.minimum(R * dt * k, 1500.0), atol=1e-9)
    assert delivered[0, 0] == 0.0 and delivered[1, 0] == pytest.approx(R * dt)
    # the force over the first step is the mean of the ramp: B_T times R dt / 2
    config = ThrusterConfig.from_vehicle(sc.vehicle)
    ramp_mean = np.zeros(8)
    ramp_mean[[0, 1, 4]] = [0.5 * R * dt, -0.5 * R * dt, 0.5 * R * dt]
    np.testing.assert_allclose(result.tau_T[0], config.matrix @ ramp_mean, atol=1e-9)


def test_a_dead_band_delivers_nothing_below_it(write_scenario):
    sc = open_loop(
        write_scenario, [50.0, -50.0, 200.0, -300.0, 0, 0, 0, 99.9], "[actuators]\ndeadband = 100.0"
    )
    result = simulate_compiled(sc.build())
    np.testing.assert_array_equal(result.u_delivered[0], [0, 0, 200, -300, 0, 0, 0, 0])


def test_effects_off_change_nothing(write_scenario):
    base = load_scenario("scenario-b")
    loop = base.build("ndo-stdsmc")
    loop.steps = 2000
    text = base.source
    off = write_scenario(open(text).read() + "\n[actuators]\ntime_constant = 0.0\n")
    loop_off = load_scenario(off).build("ndo-stdsmc")
    loop_off.steps = 2000
    a, b = simulate_compiled(loop), simulate_compiled(loop_off)
    for attr in ("eta", "nu", "u", "tau_T", "tau_hat_L"):
        np.testing.assert_array_equal(getattr(a, attr), getattr(b, attr))
    assert a.u_delivered is None and b.u_delivered is not None
    np.testing.assert_array_equal(b.u_delivered, b.u)


def test_a_lagged_closed_loop_agrees_on_both_engines(write_scenario):
    text = open(load_scenario("scenario-b").source).read()
    text += "\n[actuators]\ntime_constant = 0.05\nrate_limit = 20000.0\ndeadband = 5.0\n"
    sc = load_scenario(write_scenario(text))
    loop = sc.build("ndo-stdsmc")
    loop.steps = 3000
    python, compiled = simulate(loop), simulate_compiled(sc.build("ndo-stdsmc"))
    for attr in ("eta", "nu", "u", "u_delivered", "tau_T", "tau_hat_L"):
        np.testing.assert_array_equal(getattr(python, attr), getattr(compiled, attr)[:3000])
    assert not np.array_equal(python.u, python.u_delivered)  # the lag does act


def test_bad_actuator_tables_are_one_line_errors(write_scenario):
    with pytest.raises(ScenarioError, match=r"actuators\.time_constant: expected one number or 8"):
        open_loop(write_scenario, [0.0] * 8, "[actuators]\ntime_constant = [0.1, 0.2]")
    with pytest.raises(ScenarioError, match=r"actuators\.rate_limit"):
        open_loop(write_scenario, [0.0] * 8, "[actuators]\nrate_limit = -1.0")
    with pytest.raises(ScenarioError, match=r"actuators\.lag"):
        open_loop(write_scenario, [0.0] * 8, "[actuators]\nlag = 1.0")


CURVE = """[actuators.thrust_curve]
command = [1100.0, 1300.0, 1475.0, 1525.0, 1700.0, 1900.0]
thrust = [-40.0, -12.0, 0.0, 0.0, 15.0, 51.0]
resolution = {resolution}
scale = {scale}
"""


def _curve_delivered(u, resolution, scale):
    """The curve's round trip written with numpy: inverse (first command of a flat stretch),
    rounding, clipping, forward."""
    cmd = np.array([1100.0, 1300.0, 1475.0, 1525.0, 1700.0, 1900.0])
    thr = np.array([-40.0, -12.0, 0.0, 0.0, 15.0, 51.0])
    # np.interp needs increasing x: below the dead zone drop its end, above it its start
    below = np.interp(u, np.delete(thr, 3), np.delete(cmd, 3))
    above = np.interp(u, np.delete(thr, 2), np.delete(cmd, 2))
    inverse = np.where(u > 0.0, above, below)
    if resolution:
        inverse = np.clip(np.floor(inverse / resolution + 0.5) * resolution, cmd[0], cmd[-1])
    return scale * np.interp(inverse, cmd, thr)


@pytest.mark.parametrize(("resolution", "scale"), [(0.0, 1.0), (0.0, 0.8), (25.0, 1.0)])
def test_a_thrust_curve_delivers_what_its_command_gives(write_scenario, resolution, scale):
    u = [30.0, -20.0, 7.5, -3.0, 60.0, -45.0, 0.0, 14.0]
    text = OPEN.format(
        duration=0.5, u=u, actuators=CURVE.format(resolution=resolution, scale=scale)
    )
    text = text.replace("[initial]", "[vehicle]\npreset = 'haima'\n[initial]")
    sc = load_scenario(write_scenario(text))
    # the open-loop thrusts are clipped to the vehicle's limits first, then through the curve
    r = simulate_compiled(sc.build())
    expected = _curve_delivered(r.u[0], resolution, scale)
    np.testing.assert_allclose(r.u_delivered[0], expected, rtol=1e-12, atol=1e-9)
    if resolution == 0.0 and scale == 1.0:  # within the curve's range it is a round trip
        inside = (r.u[0] > -40.0) & (r.u[0] < 51.0)
        np.testing.assert_allclose(r.u_delivered[0][inside], r.u[0][inside], atol=1e-9)
        assert r.u_delivered[0][4] == 51.0 and r.u_delivered[0][5] == -40.0  # the ends saturate
    np.testing.assert_array_equal(simulate(sc.build()).u_delivered, r.u_delivered)


def test_a_thrust_curve_that_falls_is_refused(write_scenario):
    bad = CURVE.format(resolution=0.0, scale=1.0).replace("15.0, 51.0", "15.0, 10.0")
    with pytest.raises(ScenarioError, match=r"actuators\.thrust_curve.*never decrease"):
        load_scenario(write_scenario(OPEN.format(duration=1.0, u=[0.0] * 8, actuators=bad)))


def _respond_once(dynamics, u, start, dt=0.01):
    """One step of the ``respond`` law for 1 thruster on 1 DoF (allocation block of zeros)."""
    from rovtrack.actuators.configuration import dynamics_offset
    from rovtrack.actuators.dynamics import respond

    p = np.concatenate([np.zeros(dynamics_offset(1, 1)), dynamics.pack()])
    state, force, now = np.array([start]), np.zeros(1), np.zeros(1)
    respond(p, 1, 1, dt, np.array([u]), state, force, now)
    return state[0], force[0]


@pytest.mark.parametrize("time_constant", [1e13, 1e15, 1e300])
def test_a_huge_time_constant_barely_moves_the_thruster(time_constant):
    """A lag of 1e13-1e15 s is a thruster that barely moves, not one without lag: the mean
    thrust over the step is u (dt / 2T) to first order (``1 - exp(-x)`` gave 0 there, which
    made the mean jump to u)."""
    from rovtrack.actuators.dynamics import ThrusterDynamics

    dt, u = 0.01, 100.0
    end, mean = _respond_once(ThrusterDynamics.create(1, time_constant=time_constant), u, 0.0, dt)
    x = dt / time_constant
    assert end == pytest.approx(-u * np.expm1(-x), rel=1e-12)  # u (1 - e^-x): it barely moves
    assert mean == pytest.approx(u * x / 2, rel=1e-9)  # the mean of that ramp, to first order
    assert 0.0 <= mean < 1e-9 * u


def test_an_ordinary_lag_is_unchanged_by_the_small_step_branch():
    from rovtrack.actuators.dynamics import ThrusterDynamics

    dt, u, T = 0.01, 100.0, 0.05
    end, mean = _respond_once(ThrusterDynamics.create(1, time_constant=T), u, 0.0, dt)
    decay = np.exp(-dt / T)
    assert end == u + (0.0 - u) * decay  # the law's own formula, to the bit
    assert mean == u + (0.0 - u) * (T / dt) * (1.0 - decay)


@pytest.mark.parametrize("resolution", [1e-17, 1e-30])
def test_a_fine_command_resolution_never_reverses_the_thrust(resolution):
    """A command quantum so fine that command / resolution exceeds 2^63 (an int64 in numba's
    math.floor, which wrapped to a negative command) delivers the curve's thrust, same sign."""
    from rovtrack.actuators.configuration import dynamics_offset
    from rovtrack.actuators.dynamics import ThrustCurve, ThrusterDynamics, curve_thrust

    curve = ThrustCurve((1100.0, 1500.0, 1900.0), (-40.0, 0.0, 40.0), resolution, 1.0)
    dynamics = ThrusterDynamics.create(1, curve=curve)
    p = np.concatenate([np.zeros(dynamics_offset(1, 1)), dynamics.pack()])
    start = dynamics_offset(1, 1) + len(dynamics.pack()) - len(curve.pack())
    for asked in (20.0, -20.0, 39.0):
        delivered = curve_thrust(p, start, asked)
        assert np.sign(delivered) == np.sign(asked) and delivered == pytest.approx(asked)
