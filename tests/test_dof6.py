"""The 6-DoF plant against Fossen's equations written plainly here, and its invariants.

The oracle below rebuilds uuv_simulator's RexROV from the raw numbers of its files
(``tests/data/uuv_rexrov_ros.toml``, ROS body axes) with the axis conversion of docs/spec.md §8,
and integrates Fossen's model with numpy matrices: it shares no code with rovtrack.

The tests that use those stored numbers are marked ``fixture``. The numbers are inputs (uuv's
source values), so nothing about them depends on the machine that wrote them; what this
machine computes from them is compared with tolerances (1e-12 relative for the matrices, 1e-9
for RK4 runs against the numpy oracle: numpy's matrix products and libm differ from the laws'
loops in the last bits) that hold under every code generation .ci/run tries.
"""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest
from typer.testing import CliRunner

from oracle import Plant6, S, coriolis6, run6
from rovtrack.actuators.configuration import ThrusterConfig
from rovtrack.cli import app
from rovtrack.errors import ScenarioError, SimulationDiverged
from rovtrack.kinematics import euler_rate_matrix, rotation_matrix_zyx
from rovtrack.scenario import load_scenario
from rovtrack.sim import simulate
from rovtrack.sim.engines import simulate_compiled
from rovtrack.vehicle import (
    VehicleModel6,
    coriolis_times_nu,
    kinetic_energy,
    load_preset,
    nonlinear_terms,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

DATA = tomllib.loads(
    (__import__("pathlib").Path(__file__).parent / "data" / "uuv_rexrov_ros.toml").read_text()
)
T6 = np.diag([1.0, -1.0, -1.0, 1.0, -1.0, -1.0])
T3 = np.diag([1.0, -1.0, -1.0])
G = 9.81


# -- the oracle: Fossen 2021 written plainly (tests/oracle.py), RexROV from uuv's numbers ----
def oracle_rexrov():
    """RexROV in FRD axes as an :class:`oracle.Plant6`, from uuv's raw numbers."""
    m = DATA["mass"]
    inertia = T3 @ np.array(DATA["inertia"]) @ T3
    r_g = T3 @ np.array(DATA["cog"])
    M_RB = np.block([[m * np.eye(3), -m * S(r_g)], [m * S(r_g), inertia - m * S(r_g) @ S(r_g)]])
    A = T6 @ np.array(DATA["added_mass"]) @ T6
    return Plant6(
        M_RB=M_RB,
        M_A=0.5 * (A + A.T),
        Dl=-np.array(DATA["linear_damping"]),
        Dq=-np.array(DATA["quadratic_damping"]),
        W=m * G,
        B=DATA["fluid_density"] * G * DATA["volume"],
        r_g=r_g,
        r_b=T3 @ np.array(DATA["cob"]),
    )


OPEN_LOOP = """
name = "open-loop"
duration = {duration}
dt = 0.01
{top}
[vehicle]
preset = "{preset}"
{vehicle}
[uncertainty]
delta = 0.0
[initial]
eta = {eta}
nu = {nu}
[trajectory]
kind = "waypoints"
t = [0.0]
eta = [[0.0, 0.0, 10.0, 0.0]]
{extra}
[controller]
kind = "open-loop"
{command}
"""


def open_loop(
    write_scenario,
    preset="rexrov",
    duration=5.0,
    eta=None,
    nu=None,
    command="tau = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]",
    vehicle="",
    extra="",
    top="",
):
    text = OPEN_LOOP.format(
        top=top,
        duration=duration,
        preset=preset,
        vehicle=vehicle,
        extra=extra,
        command=command,
        eta=eta or [0.0, 0.0, 10.0, 0.0, 0.0, 0.0],
        nu=nu or [0.0] * 6,
    )
    return load_scenario(write_scenario(text))


# -- tests ---------------------------------------------------------------------------------------
@pytest.mark.fixture
def test_rexrov_preset_is_uuv_simulators_vehicle():
    vehicle = load_preset("rexrov")
    model = VehicleModel6.from_params(vehicle.params)
    p = oracle_rexrov()
    np.testing.assert_allclose(model.rigid_mass, p.M_RB, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(model.added_mass, p.M_A, rtol=1e-12, atol=1e-9)
    assert model.weight == pytest.approx(p.W, rel=1e-12)
    assert model.buoyancy == pytest.approx(p.B, rel=1e-12)
    np.testing.assert_allclose(model.r_b, p.r_b, atol=1e-12)


@pytest.mark.fixture
def test_rexrov_thruster_matrix_is_uuv_tam_after_axis_conversion():
    config = ThrusterConfig.from_vehicle(load_preset("rexrov"))
    tam = np.array(DATA["tam"])
    np.testing.assert_allclose(config.matrix, T6 @ tam, atol=1e-12)
    # exact: the preset's limit is the decimal number of uuv's file, parsed (correctly rounded
    # on any machine), not a computed one
    assert np.all(config.upper == DATA["max_thrust"]) and np.all(
        config.lower == -DATA["max_thrust"]
    )


@pytest.mark.fixture
@pytest.mark.parametrize("run", [simulate, simulate_compiled], ids=["python", "compiled"])
def test_open_loop_rexrov_equals_fossen_written_plainly(write_scenario, run):
    """A wrench applied open loop from a non-trivial state: every step as the oracle's."""
    tau = [800.0, -500.0, 300.0, 150.0, -200.0, 250.0]
    eta0 = [1.0, -2.0, 12.0, 0.1, -0.05, 0.4]
    nu0 = [0.3, -0.2, 0.1, 0.02, -0.03, 0.05]
    sc = open_loop(write_scenario, eta=eta0, nu=nu0, command=f"tau = {tau}")
    result = run(sc.build())
    # the allocation meets the wrench exactly (B_T has rank 6, no thruster saturates)
    assert not result.saturated.any()
    np.testing.assert_allclose(result.tau_T, np.tile(tau, (result.steps, 1)), atol=1e-9)
    eta, nu = run6(oracle_rexrov(), eta0, nu0, result.tau_T[0], 0.01, result.steps)
    np.testing.assert_allclose(result.eta, eta, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(result.nu, nu, rtol=1e-9, atol=1e-9)


@pytest.mark.fixture
def test_free_decay_from_a_tilt_equals_the_oracle(write_scenario):
    eta0 = [0.0, 0.0, 10.0, 0.3, -0.2, 1.0]
    sc = open_loop(write_scenario, duration=20.0, eta=eta0)
    result = simulate_compiled(sc.build())
    eta, nu = run6(oracle_rexrov(), eta0, [0.0] * 6, np.zeros(6), 0.01, result.steps)
    np.testing.assert_allclose(result.eta, eta, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(result.nu, nu, rtol=1e-9, atol=1e-9)
    # metacentric restoring: roll and pitch decay (damped) towards zero
    assert abs(result.eta[-1, 3]) < 0.1 * 0.3 and abs(result.eta[-1, 4]) < 0.1 * 0.2


CURRENTS = {
    "constant": "[current]\nkind = 'constant'\nspeed = 0.6\ndirection_deg = 50.0",
    "gauss-markov": "[current]\nkind = 'gauss-markov'\nspeed = 0.5\ndirection_deg = -30.0\n"
    "sigma = 0.3\ntime_constant = 0.5",
}


@pytest.mark.fixture
@pytest.mark.parametrize("current", sorted(CURRENTS))
@pytest.mark.parametrize("run", [simulate, simulate_compiled], ids=["python", "compiled"])
def test_rexrov_in_a_current_equals_fossens_relative_equations(write_scenario, run, current):
    """Fossen's relative-velocity model (tests/oracle.py) in the current the run logged: the
    added mass and the damping act on ``nu_r = nu - nu_c``, ``M_RB`` on ``nu`` over ground."""
    tau = [900.0, 400.0, -300.0, 100.0, -150.0, 300.0]
    eta0 = [0.0, 0.0, 10.0, 0.1, -0.05, 0.4]
    nu0 = [0.4, -0.2, 0.1, 0.02, -0.03, 0.05]
    sc = open_loop(write_scenario, duration=8.0, eta=eta0, nu=nu0, command=f"tau = {tau}",
                   extra=CURRENTS[current], top="noise_seed = 5")  # fmt: skip
    result = run(sc.build())
    water = result.current
    if current == "gauss-markov":  # the water does move from step to step
        assert np.ptp(water, axis=0).min() > 0.1
    eta, nu = run6(oracle_rexrov(), eta0, nu0, result.tau_T[0], 0.01, result.steps, water)
    np.testing.assert_allclose(result.eta, eta, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(result.nu, nu, rtol=1e-9, atol=1e-9)
    # the current matters: still water's run is far from this one
    still, _ = run6(oracle_rexrov(), eta0, nu0, result.tau_T[0], 0.01, result.steps)
    assert np.abs(still - eta).max() > 0.5


@pytest.mark.fixture
def test_coriolis_is_skew_symmetric():
    model = VehicleModel6.from_params(load_preset("rexrov").params)
    rng = np.random.default_rng(3)
    for _ in range(20):
        nu = rng.normal(size=6) * [1, 1, 1, 0.3, 0.3, 0.3]
        c = coriolis_times_nu(model, nu)
        assert abs(nu @ c) <= 1e-9 * np.abs(c).max() * np.abs(nu).max()
        # and equals Fossen's matrix form C(nu) nu
        p = oracle_rexrov()
        np.testing.assert_allclose(
            c, (coriolis6(p.M_RB, nu) + coriolis6(p.M_A, nu)) @ nu, rtol=1e-10, atol=1e-9
        )


def test_restoring_forces_equal_fossens():
    model = VehicleModel6.from_params(load_preset("haima-6dof").params)
    eta = np.array([0.0, 0.0, 5.0, 0.2, -0.3, 0.7])
    p = Plant6(None, None, None, None, model.weight, model.buoyancy, model.r_g, model.r_b)
    nonlinear = nonlinear_terms(model, np.zeros(6), eta)
    np.testing.assert_allclose(nonlinear, p.restoring(eta), rtol=1e-12, atol=1e-9)


def test_energy_never_increases_when_neutral_without_thrust(write_scenario):
    """W = B and r_g = r_b: no restoring work, so damping only dissipates kinetic energy."""
    vehicle = load_preset("rexrov")
    sc = open_loop(
        write_scenario,
        duration=30.0,
        nu=[0.8, -0.5, 0.3, 0.2, -0.2, 0.3],
        vehicle=f"B = {vehicle.params.W}",
    )
    params = sc.vehicle.params
    assert params.W == params.B
    # r_g = r_b is the neutral case: put the CB at the CG through the loop's plant
    import dataclasses

    loop = sc.build()
    loop.plant = dataclasses.replace(loop.plant, r_b=loop.plant.r_g)
    result = simulate_compiled(loop)
    energy = np.array([kinetic_energy(loop.plant, nu) for nu in result.nu])
    assert energy[-1] < 0.5 * energy[0]
    assert np.all(np.diff(energy) <= 1e-9 * energy[0])


def test_rotation_is_orthonormal():
    rng = np.random.default_rng(0)
    for phi, theta, psi in rng.uniform(-3, 3, size=(20, 3)):
        R = rotation_matrix_zyx(phi, theta, psi)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
        assert np.linalg.det(R) == pytest.approx(1.0)


def test_euler_rate_singularity_is_a_clear_error(write_scenario):
    with pytest.raises(ValueError, match="singular"):
        euler_rate_matrix(0.0, math.pi / 2)
    # a pitch moment far above the metacentric restoring tips the vehicle over: clean stop
    sc = open_loop(
        write_scenario,
        duration=60.0,
        extra="""
[[disturbance]]
kind = "constant"
value = [0.0, 0.0, 0.0, 0.0, 60000.0, 0.0]
""",
    )
    with pytest.raises(SimulationDiverged, match=r"pitch .* singular"):
        simulate_compiled(sc.build())


def test_small_angle_roll_period_matches_the_formula(write_scenario):
    """haima-6dof, roll undamped and neutrally buoyant (no heave or sway drift to couple in):
    T = 2 pi sqrt((I_xx + A_44) / (rho g V GM_T))."""
    weight = load_preset("haima-6dof").params.W
    sc = open_loop(
        write_scenario,
        preset="haima-6dof",
        duration=30.0,
        eta=[0.0, 0.0, 10.0, 0.02, 0.0, 0.0],
        vehicle=f"Kp = 0.0\nKpp = 0.0\nB = {weight}",
    )
    p = sc.vehicle.params
    inertia = np.array(p.inertia)[0, 0] + np.array(p.added_mass)[3, 3]
    gm = (p.r_g[2] * p.W - p.r_b[2] * p.B) / p.B
    expected = 2 * math.pi * math.sqrt(inertia / (p.B * gm))
    phi = simulate_compiled(sc.build()).eta[:, 3]
    crossings = np.nonzero(np.diff(np.sign(phi)) != 0)[0]
    measured = 2 * np.mean(np.diff(crossings)) * 0.01
    assert measured == pytest.approx(expected, rel=0.01)
    assert np.abs(phi).max() == pytest.approx(0.02, rel=1e-3)  # undamped: no decay


def test_state_vectors_must_match_the_vehicle(write_scenario):
    with pytest.raises(ScenarioError, match=r"initial\.eta: expected 6 numbers"):
        open_loop(write_scenario, eta=[0.0, 0.0, 10.0, 0.0])
    with pytest.raises(ScenarioError, match=r"initial\.nu: expected 4 numbers"):
        open_loop(
            write_scenario,
            preset="haima",
            eta=[0.0, 0.0, 10.0, 0.0],
            nu=[0.0] * 6,
            command="tau = [0.0, 0.0, 0.0, 0.0]",
        )
    with pytest.raises(ScenarioError, match=r"controller\.tau: expected 6 values"):
        open_loop(write_scenario, command="tau = [0.0, 0.0, 0.0, 0.0]").build()
    with pytest.raises(ScenarioError, match=r"controller\.u: expected 8 values"):
        open_loop(write_scenario, command="u = [0.0, 0.0]").build()


def test_open_loop_thrusts_are_clipped_and_applied(write_scenario):
    sc = open_loop(
        write_scenario,
        preset="haima",
        eta=[0.0, 0.0, 10.0, 0.0],
        nu=[0.0] * 4,
        command="u = [5000.0, -5000.0, 100.0, 0.0, 0.0, 0.0, 0.0, 3000.0]",
    )
    result = simulate(sc.build())
    config = ThrusterConfig.from_vehicle(sc.vehicle)
    expected = np.clip([5000.0, -5000.0, 100.0, 0, 0, 0, 0, 3000.0], config.lower, config.upper)
    np.testing.assert_array_equal(result.u[0], expected)
    np.testing.assert_allclose(result.tau_T[0], config.matrix @ expected, rtol=1e-12)
    assert result.saturated[0].tolist() == [True, True, False, False, False, False, False, True]


@pytest.mark.parametrize("name", ["rexrov-lawnmower", "bluerov2-helix"])
def test_builtin_6dof_scenarios_track_and_engines_agree(name):
    sc = load_scenario(name)
    loop = sc.build()
    loop.steps = 1500
    python, compiled = simulate(loop), simulate_compiled(sc.build())
    n = python.steps
    for attr in ("eta", "nu", "u", "tau_T", "tau_L", "tau_hat_L"):
        np.testing.assert_array_equal(getattr(python, attr), getattr(compiled, attr)[:n])
    # after the initial offset is taken up the vehicle stays on the path (the 1 m / 0.3 m start
    # offsets are gone within 15 s) and roll and pitch stay small
    assert np.abs(compiled.error[1500:, [0, 1, 2]]).max() < 0.3
    assert np.abs(compiled.eta[:, 3:5]).max() < 0.6


@pytest.mark.fixture
def test_vehicle_command_shows_the_numbers():
    runner = CliRunner()
    result = runner.invoke(app, ["vehicle", "rexrov", "--json"])
    assert result.exit_code == 0, result.output
    info = json.loads(result.output)
    assert info["dof"] == 6 and len(info["thrusters"]) == 8 and info["rank_B_T"] == 6
    assert info["W_minus_B"] == pytest.approx(oracle_rexrov().W - oracle_rexrov().B)
    assert info["GM_T"] == pytest.approx(0.3)
    text = runner.invoke(app, ["vehicle", "haima-6dof"])
    assert text.exit_code == 0 and "roll natural period" in text.output
    bad = runner.invoke(app, ["vehicle", "no-such-vehicle"])
    assert bad.exit_code == 2 and "presets:" in bad.output


def test_version_option():
    from rovtrack import __version__

    result = CliRunner().invoke(app, ["--version"])
    assert result.exit_code == 0 and result.output.strip() == f"rovtrack {__version__}"


def test_a_6dof_run_writes_the_6dof_columns(tmp_path):
    import pyarrow.parquet as pq

    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["run", "rexrov-lawnmower", "--out", str(out)])
    assert result.exit_code == 0, result.output
    columns = pq.read_schema(out / "timeseries.parquet").names
    for name in ("eta_x", "eta_y", "eta_z", "eta_phi", "eta_theta", "eta_psi"):
        assert name in columns
    for name in ("nu_u", "nu_v", "nu_w", "nu_p", "nu_q", "nu_r"):
        assert name in columns
    assert [c for c in columns if c.startswith("tau_T_")] == [
        f"tau_T_{a}" for a in ("x", "y", "z", "phi", "theta", "psi")
    ]
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics["rmse"]) == {"x", "y", "z", "phi", "theta", "psi"}
    assert json.loads((out / "run.json").read_text())["meta"]["dof"] == 6


def test_a_vehicle_file_of_another_dof_is_a_one_line_error(tmp_path):
    from rovtrack.vehicle import load_vehicle_file

    text = (
        __import__("pathlib").Path(load_preset.__code__.co_filename).parent
        / "presets"
        / "rexrov.toml"
    ).read_text()
    bad = tmp_path / "five.toml"
    bad.write_text(text.replace("dof = 6", "dof = 5"))
    with pytest.raises(ScenarioError, match=r"dof: expected 4 or 6, got 5"):
        load_vehicle_file(bad)
    missing = tmp_path / "no-b.toml"
    missing.write_text(
        "\n".join(line for line in text.splitlines() if not line.startswith(("volume", "rho")))
    )
    with pytest.raises(ScenarioError, match=r"parameters: expected the buoyancy"):
        load_vehicle_file(missing)
