"""The two engines (docs/engine.md): the Python driver ``simulate`` and the compiled driver
(``simulate_compiled``, batches) run the same laws in the same order, so they agree **bit for
bit** on every logged series, the saturation flags, ``meta``, divergence (step and message) and
every metric. The brief's bar is 1e-9 relative on every series; these tests hold equality.

The NDO-STDSMC loop is chaotic in its thrust commands (a 1e-13 change of eta0 grows to ~1e-4 in
``u`` over scenario A), so equality over full runs means the same floating-point operations in
the same order (no FMA contraction, no fastmath) in both drivers.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from rovtrack.control import STDSMC
from rovtrack.errors import RovtrackError, SimulationDiverged
from rovtrack.metrics import compute_metrics
from rovtrack.ocean.disturbance import CableTMS, Constant, Sinusoid, SumOfDisturbances
from rovtrack.reference import PaperA, Waypoints
from rovtrack.scenario import load_scenario
from rovtrack.sim import DivergenceLimits, simulate
from rovtrack.sim import batch as batch_module
from rovtrack.sim.engines import (
    BATCH_ENGINES,
    DEFAULT_ENGINE,
    ENGINES,
    EngineFallbackWarning,
    batch_metrics,
    batch_series,
    diverged_metrics,
    run_batch,
    run_loop,
    simulate_compiled,
    simulate_python,
)
from rovtrack.sim.pack import UnsupportedByCompiledEngine, UnsupportedComponent
from rovtrack.vehicle import load_preset, nonlinear_terms, rotation_inverse

CONTROLLERS = ("dsmc", "stdsmc", "ndo-stdsmc")
SERIES = (
    "t", "eta", "nu", "eta_d", "eta_d_dot", "error", "u_cmd", "u", "tau_c", "tau_T", "tau_d",
    "tau_L", "tau_hat_L",
)  # fmt: skip
RTOL = 1e-9


@pytest.fixture(scope="module")
def scenarios():
    return {name: load_scenario(name) for name in ("scenario-a", "scenario-b")}


def _loop(scenarios, name, controller, steps=None, **changes):
    loop = scenarios[name].build(controller)
    if steps is not None:
        loop.steps = steps
    for key, value in changes.items():
        setattr(loop, key, value)
    return loop


def _waypoints():
    times = np.array([0.0, 5.0, 12.0, 20.0, 27.0])
    poses = np.array(
        [
            [0.0, 1.0, 9.0, -3.0],  # from a yaw of 3: the short turn crosses pi
            [2.0, 1.5, 9.5, 0.6],
            [4.0, -1.0, 10.0, 2.9],
            [3.0, -3.0, 9.0, -2.9],
            [0.0, 0.0, 8.0, 0.0],
        ]
    )
    return Waypoints(times, poses)


def _mixed_disturbance():
    """Every disturbance kind in both frames, summed."""
    return SumOfDisturbances(
        [
            CableTMS(frame="body"),
            CableTMS(frame="inertial", moment_arm=0.05),
            Sinusoid([800.0, 600.0, 400.0, 300.0], [0.5, 0.7, 0.3, 0.9], [0.1, 0.0, 1.0, 2.0]),
            Sinusoid([500.0, 900.0, 0.0, 100.0], [0.4, 0.2, 0.1, 0.6], frame="inertial"),
            Constant([300.0, -200.0, 150.0, 50.0]),
            Constant([-400.0, 250.0, 0.0, -30.0], frame="inertial"),
        ]
    )


def _assert_same_result(python, compiled, rtol=RTOL):
    """Every series within ``rtol`` of its scale (the brief's bar) and, in fact, equal."""
    for name in SERIES:
        a, b = getattr(python, name), getattr(compiled, name)
        if a is None:
            assert b is None, name
            continue
        assert b.shape == a.shape, name
        scale = max(float(np.max(np.abs(a))), 1e-300)
        np.testing.assert_allclose(b, a, rtol=rtol, atol=rtol * scale, err_msg=name)
        np.testing.assert_array_equal(b, a, err_msg=name)
    np.testing.assert_array_equal(compiled.saturated, python.saturated)
    assert compiled.meta == python.meta


def _assert_same_metrics(expected, got, rel=0.0, path="M"):
    if isinstance(expected, dict):
        assert set(got) == set(expected), path
        for key in expected:
            _assert_same_metrics(expected[key], got[key], rel, f"{path}.{key}")
    elif isinstance(expected, list):
        assert len(got) == len(expected), path
        for i, (e, g) in enumerate(zip(expected, got, strict=True)):
            _assert_same_metrics(e, g, rel, f"{path}[{i}]")
    elif isinstance(expected, float):
        assert isinstance(got, float), path
        assert got == pytest.approx(expected, rel=rel, abs=0.0), path
    else:
        assert got == expected, path


def _both(loop):
    python = simulate(loop)
    _assert_same_result(python, simulate_compiled(loop))
    return python


# -- registration ------------------------------------------------------------------------------
def test_engines_are_registered_and_compiled_is_default():
    assert set(ENGINES) == set(BATCH_ENGINES) == {"compiled", "python"}
    assert ENGINES["python"] is simulate_python and ENGINES["compiled"] is simulate_compiled
    assert DEFAULT_ENGINE == "compiled"
    for name in batch_module.__all__:  # sim.batch is the batch face of sim.engines
        assert getattr(batch_module, name) is globals()[name]
    with pytest.raises(ValueError, match="unknown engine 'gpu'"):
        run_loop(None, "gpu")


# -- series equivalence ------------------------------------------------------------------------
@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("scenario", ["scenario-a", "scenario-b"])
def test_paper_scenarios_short(scenarios, scenario, controller):
    """Paper trajectories and disturbances (cable inertial; sinusoid body), 40 s."""
    _both(_loop(scenarios, scenario, controller, steps=4000))


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_waypoints_and_every_disturbance_kind_and_frame(scenarios, controller):
    """Waypoints (the yaw turns the short way across ±pi, held after the last knot) and every
    disturbance kind in both frames, summed, 30 s."""
    loop = _loop(
        scenarios,
        "scenario-b",
        controller,
        steps=3000,
        trajectory=_waypoints(),
        disturbance=_mixed_disturbance(),
        eta0=np.array([0.0, 1.0, 9.0, 3.0]),
    )
    result = _both(loop)
    raw = result.eta_d[:, 3] - result.eta[:, 3]
    assert np.abs(raw).max() > 6.0  # the vehicle turned past pi (raw difference about -2 pi) ...
    np.testing.assert_allclose(result.error[:, 3], (raw + math.pi) % (2 * math.pi) - math.pi)
    assert np.abs(result.error[500:, 3]).max() < 1.0  # ... tracking the wrapped error


@pytest.mark.parametrize(
    "disturbance",
    [
        CableTMS(frame="body"),
        Sinusoid([900.0, 900.0, 500.0, 400.0], [0.3, 0.2, 0.5, 0.4], frame="inertial"),
        Constant([400.0, -300.0, 200.0, 80.0], frame="inertial"),
        Constant([400.0, -300.0, 200.0, 80.0]),
        SumOfDisturbances(),
    ],
    ids=["cable-body", "sinusoid-inertial", "constant-inertial", "constant-body", "none"],
)
def test_each_disturbance_alone(scenarios, disturbance):
    """One disturbance, not wrapped in a sum (or none), with the paper-a trajectory, 20 s."""
    _both(_loop(scenarios, "scenario-a", "ndo-stdsmc", steps=2000, disturbance=disturbance))


def test_full_scenario_b_ndo_stdsmc(scenarios):
    _both(_loop(scenarios, "scenario-b", "ndo-stdsmc"))


def test_full_scenario_a_ndo_stdsmc(scenarios):
    """The chaotic case of the brief: 160 s of scenario A with NDO-STDSMC."""
    _both(_loop(scenarios, "scenario-a", "ndo-stdsmc"))


def test_redistributed_allocation_and_anti_windup(scenarios):
    """Both options at once, under a saturating constant force, 20 s."""
    from rovtrack.actuators.allocation import RedistributedPseudoInverseAllocator

    for kind in CONTROLLERS:
        loop = scenarios["scenario-b"].build(kind, anti_windup="conditional")
        loop.allocator = RedistributedPseudoInverseAllocator(loop.allocator.config)
        loop.disturbance = Constant([30000.0, -8000.0, 0.0, 0.0])
        loop.steps = 2000
        result = _both(loop)
        assert result.saturated.any()
        assert result.meta["allocation"] == "redistributed"


def test_run_loop_default_uses_compiled(scenarios):
    loop = _loop(scenarios, "scenario-b", "dsmc", steps=50)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a built-in controller: no fallback, no warning
        result = run_loop(loop)
    assert result.meta.pop("engine") == "compiled"
    _assert_same_result(simulate(loop), result)
    assert run_loop(loop, "python").meta["engine"] == "python"


def test_controller_state_and_non_default_gains(scenarios):
    """Per-axis gains, a non-zero initial velocity and another vehicle plant."""
    sc = scenarios["scenario-b"]
    loop = sc.build(
        "ndo-stdsmc",
        delta=np.linspace(-0.2, 0.2, 12),
        gains={"gamma1": [0.2, 0.3, 0.4, 0.5], "K": [10.0, 20.0, 30.0, 40.0]},
    )
    loop.steps = 2000
    loop.nu0 = np.array([0.1, -0.05, 0.02, 0.01])
    loop.eta0 = np.array([0.5, 0.0, 9.5, 3.0])
    _both(loop)


def test_paper_a_depth_offset_in_both_engines(scenarios):
    loop = scenarios["scenario-a"].build("stdsmc")
    loop.steps = 1500
    loop.trajectory = PaperA(depth_offset=5.0)
    loop.eta0 = loop.eta0 + np.array([0.0, 0.0, 5.0, 0.0])
    py = _both(loop)
    assert py.eta_d[0, 2] == pytest.approx(14.0)


# -- 6 DoF and the open-loop controller ---------------------------------------------------------
@pytest.fixture(scope="module")
def six_dof(scenarios):
    return scenarios["scenario-b"].with_vehicle(load_preset("haima-6dof"))


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_six_dof_plant_with_mixed_disturbances(six_dof, controller):
    loop = six_dof.build(controller)
    loop.steps = 1500
    loop.trajectory = _waypoints()
    loop.disturbance = SumOfDisturbances(
        [
            *_mixed_disturbance().parts,
            Constant([100.0, -50.0, 30.0, 40.0, -60.0, 20.0], frame="inertial"),
            Sinusoid([200.0] * 6, [0.3, 0.5, 0.7, 0.9, 1.1, 1.3]),
        ]
    )
    result = _both(loop)
    assert result.eta.shape == (1500, 6) and result.tau_L.shape == (1500, 4)
    assert np.abs(result.eta[:, 3:5]).max() > 1e-4  # roll and pitch move (passively)
    assert result.meta["dof"] == 6


@pytest.mark.parametrize(
    "values", [{"tau": [800.0, -300.0, 200.0, 100.0]}, {"u": [3000.0, -200.0, 0.0, 500.0] * 2}]
)
def test_open_loop_controller(scenarios, values):
    loop = scenarios["scenario-b"].build("open-loop", gains=values)
    loop.steps = 800
    result = _both(loop)
    assert result.tau_hat_L is None
    if "u" in values:
        lower, upper = result.meta["lower"], result.meta["upper"]
        applied = np.clip(values["u"], lower, upper)
        assert applied[4] == upper[4]  # the vertical thruster 5 is asked too much
        np.testing.assert_array_equal(result.u_cmd, np.broadcast_to(values["u"], (800, 8)))
        np.testing.assert_array_equal(result.u, np.broadcast_to(applied, (800, 8)))
        np.testing.assert_array_equal(result.saturated[:, 4], True)
        np.testing.assert_array_equal(result.tau_c, 0.0)
    else:
        np.testing.assert_array_equal(result.tau_c, np.broadcast_to(values["tau"], (800, 4)))


def test_open_loop_wrench_on_six_dof(six_dof):
    loop = six_dof.build("open-loop", gains={"tau": [500.0, 0.0, 100.0, 0.0, 0.0, 50.0]})
    loop.steps = 600
    result = _both(loop)
    np.testing.assert_allclose(result.tau_T, result.tau_c, atol=1e-9)  # attainable, exact


# -- divergence --------------------------------------------------------------------------------
def test_divergence_same_step_and_message(scenarios):
    loop = _loop(scenarios, "scenario-b", "stdsmc", steps=2000, limits=DivergenceLimits(speed=0.3))
    with pytest.raises(SimulationDiverged, match="speed") as py_exc:
        simulate(loop)
    with pytest.raises(SimulationDiverged) as c_exc:
        simulate_compiled(loop)
    assert str(c_exc.value) == str(py_exc.value)
    assert (c_exc.value.step, c_exc.value.time) == (py_exc.value.step, py_exc.value.time)
    assert 0 < py_exc.value.step < loop.steps
    got = run_batch([loop], "compiled")
    assert got == run_batch([loop], "python") == [diverged_metrics(py_exc.value)]
    assert got[0]["diverged"] is True


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
def test_non_finite_state_diverges(scenarios):
    loop = _loop(
        scenarios, "scenario-b", "dsmc", steps=50, disturbance=Constant([math.inf, 0, 0, 0])
    )
    with pytest.raises(SimulationDiverged, match="non-finite") as py_exc:
        simulate(loop)
    with pytest.raises(SimulationDiverged, match="non-finite") as c_exc:
        simulate_compiled(loop)
    assert str(c_exc.value) == str(py_exc.value)
    assert run_batch([loop], "compiled") == run_batch([loop], "python")


def test_non_finite_command_diverges_at_that_step(scenarios):
    """A finite gain so large that M0 rho3 overflows: the command is inf at step 0."""
    loop = scenarios["scenario-b"].build("dsmc", gains={"rho3": 1e308})
    loop.steps = 20
    with pytest.raises(SimulationDiverged, match="commanded force") as py_exc:
        simulate(loop)
    with pytest.raises(SimulationDiverged, match="commanded force") as c_exc:
        simulate_compiled(loop)
    assert str(c_exc.value) == str(py_exc.value)
    assert (c_exc.value.step, c_exc.value.time) == (py_exc.value.step, py_exc.value.time) == (0, 0)
    assert run_batch([loop], "compiled") == run_batch([loop], "python")


# -- components the engines cannot run ---------------------------------------------------------
class _Gust:
    def __call__(self, t, eta, nu):
        return np.array([100.0 * math.sin(t), 0.0, 0.0, 0.0])


def test_unknown_disturbance_is_a_clear_error_on_both_engines(scenarios):
    """Disturbances are evaluated inside every RK4 stage by their law: a Python callable runs
    on neither engine (no fallback), and the error says what to use instead."""
    loop = _loop(scenarios, "scenario-b", "dsmc", steps=20, disturbance=_Gust())
    for run in (simulate, simulate_compiled, run_loop, lambda lp: run_batch([lp], "python")):
        with pytest.raises(UnsupportedComponent, match="disturbance _Gust") as exc:
            run(loop)
        assert isinstance(exc.value, RovtrackError)
        assert "DISTURBANCES" in str(exc.value)


class PDController:
    """A user's computed-torque PD, by the protocol only."""

    kind = "pd-test"

    def __init__(self, model):
        self.model = model

    def reset(self, eta0, nu0):
        pass

    def command(self, t, eta, nu, eta_d, eta_d_dot):
        e = eta_d - eta
        e[3] = (e[3] + np.pi) % (2 * np.pi) - np.pi
        accel = 0.5 * (rotation_inverse(eta[3]) @ e) - 1.5 * nu
        return nonlinear_terms(self.model, nu) + self.model.mass * accel

    def update(self, nu, tau_applied, dt):
        pass

    def disturbance_estimate(self):
        return None


def test_user_controller_falls_back_with_a_warning(scenarios):
    loop = _loop(scenarios, "scenario-b", "dsmc", steps=300)
    loop.controller = PDController(loop.nominal)
    with pytest.raises(UnsupportedByCompiledEngine, match="--engine python") as exc:
        simulate_compiled(loop)
    assert "PDController" in str(exc.value) and isinstance(exc.value, RovtrackError)
    with pytest.raises(UnsupportedByCompiledEngine):
        run_loop(loop, "compiled")  # a named engine never falls back
    with pytest.raises(UnsupportedByCompiledEngine):
        run_batch([loop], "compiled")
    with pytest.warns(EngineFallbackWarning, match="'pd-test' is a Python object"):
        result = run_loop(loop)
    assert result.meta.pop("engine") == "python"
    reference = simulate(loop)
    for name in SERIES:
        a, b = getattr(reference, name), getattr(result, name)
        assert (a is None and b is None) or np.array_equal(a, b), name
    with pytest.warns(EngineFallbackWarning):
        metrics = run_batch([loop])
    assert metrics == [{**compute_metrics(reference), "diverged": False}]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        run_loop(loop, "python")  # named: no warning


class _MySTDSMC(STDSMC):
    """A subclass that changes the law: the engines must not run the built-in one instead."""

    def command(self, t, eta, nu, eta_d, eta_d_dot):
        return 0.5 * super().command(t, eta, nu, eta_d, eta_d_dot)


def test_a_subclass_of_a_built_in_controller_is_a_python_controller(scenarios):
    loop = _loop(scenarios, "scenario-b", "stdsmc", steps=500)
    plain = simulate(loop)
    base = loop.controller
    loop.controller = _MySTDSMC(base.model, base.gains, base.sample_time)
    with pytest.raises(UnsupportedByCompiledEngine):
        simulate_compiled(loop)
    with pytest.warns(EngineFallbackWarning):
        result = run_loop(loop)
    np.testing.assert_allclose(result.tau_c[0], 0.5 * plain.tau_c[0], rtol=1e-15)
    assert np.abs(result.eta - plain.eta).max() > 1e-3  # its own law ran


class _RaisedWaypoints(Waypoints):
    """A user's subclass of a built-in trajectory that changes its values."""

    def __call__(self, t):
        eta_d, rate = super().__call__(t)
        return eta_d - np.array([0.0, 0.0, 1.0, 0.0]), rate


def test_a_subclassed_trajectory_is_called_not_replaced_by_its_parents_law(scenarios):
    """Same knots, two classes, one batch: each run sees its own reference."""
    base = _waypoints()
    raised = _RaisedWaypoints(base.times, base.poses)
    loops = [
        _loop(scenarios, "scenario-b", "stdsmc", steps=300, trajectory=t) for t in (base, raised)
    ]
    plain, lifted = _both(loops[0]), _both(loops[1])
    np.testing.assert_array_equal(lifted.eta_d[:, 2], plain.eta_d[:, 2] - 1.0)
    metrics = batch_metrics(loops)
    assert metrics[0] != metrics[1]
    assert metrics == [{**compute_metrics(r), "diverged": False} for r in (plain, lifted)]


# -- metrics and batches -----------------------------------------------------------------------
def test_batch_metrics_equal_compute_metrics(scenarios):
    """Equal, not close: the engines and compute_metrics run the same accumulator law, in
    step order."""
    loops = [
        _loop(scenarios, "scenario-a", "dsmc", steps=3000),
        _loop(scenarios, "scenario-b", "stdsmc", steps=3000),
        _loop(scenarios, "scenario-b", "ndo-stdsmc", steps=3000, disturbance=_mixed_disturbance()),
        _loop(scenarios, "scenario-b", "ndo-stdsmc", steps=3000, trajectory=_waypoints()),
    ]
    got = run_batch(loops, "compiled", workers=2)
    assert run_batch(loops, "python") == got
    for loop, metrics in zip(loops, got, strict=True):
        expected = compute_metrics(simulate(loop))
        expected["diverged"] = False
        _assert_same_metrics(expected, metrics)
        assert metrics == expected
        assert (metrics["observer_rmse"] is None) == (loop.controller.kind != "ndo-stdsmc")


def test_compiled_results_carry_their_metrics(scenarios, six_dof):
    """The compiled engine's accumulated metrics are exactly compute_metrics of its result
    (what `rovtrack run` writes, without a second pass over the series); the Python engine
    and a derived result carry none."""
    loops = [
        _loop(scenarios, "scenario-b", "ndo-stdsmc", steps=2000),
        _loop(scenarios, "scenario-a", "dsmc", steps=2000, disturbance=_mixed_disturbance()),
    ]
    six = six_dof.build("ndo-stdsmc")
    six.steps = 1500
    for loop in [*loops, six]:
        result = simulate_compiled(loop)
        assert result.engine_metrics is not None
        assert result.engine_metrics == compute_metrics(result)
        derived = result.controlled()  # itself on 4 DoF; a new result (its x, y, z, psi) on 6
        assert (derived.engine_metrics is None) == (result.dof == 6)
        assert simulate(loop).engine_metrics is None


def test_other_thruster_count(scenarios):
    """Six thrusters and runs of odd lengths (1, 7, 1333 steps)."""
    from dataclasses import replace

    from rovtrack.actuators.allocation import PseudoInverseClipAllocator
    from rovtrack.actuators.configuration import ThrusterConfig

    sc = scenarios["scenario-b"]
    vehicle = replace(sc.vehicle, thrusters=sc.vehicle.thrusters[:6])
    loops = []
    for steps in (1, 7, 1333):
        loop = sc.build("stdsmc")
        loop.allocator = PseudoInverseClipAllocator(ThrusterConfig.from_vehicle(vehicle))
        loop.steps = steps
        loops.append(loop)
    assert _both(loops[-1]).u.shape == (1333, 6)
    for loop, metrics in zip(loops, batch_metrics(loops), strict=True):
        expected = compute_metrics(simulate(loop))
        expected["diverged"] = False
        assert metrics == expected


def _varied_loops(scenarios, count=12, steps=1500):
    rng = np.random.default_rng(4)
    loops = []
    for i in range(count):
        name = ("scenario-a", "scenario-b")[i % 2]
        kind = CONTROLLERS[i % 3]
        loop = scenarios[name].build(kind, delta=rng.uniform(-0.2, 0.2, 12))
        loop.steps = steps + 100 * i  # runs of different lengths
        loop.eta0 = loop.eta0 + rng.normal(0.0, 0.2, 4)
        if i % 4 == 3:
            loop.disturbance = _mixed_disturbance()
        if i == 5:
            loop.limits = DivergenceLimits(speed=0.2)  # one run diverges inside the batch
        loops.append(loop)
    return loops


def test_batch_runs_equal_the_same_runs_alone(scenarios):
    loops = _varied_loops(scenarios)
    together = batch_metrics(loops, workers=2)
    assert together[5]["diverged"] is True
    assert sum(m["diverged"] for m in together) == 1
    assert batch_metrics(loops, workers=1) == together
    assert run_batch(loops, "python") == together
    for loop, metrics in zip(loops, together, strict=True):
        assert batch_metrics([loop]) == [metrics]


def test_batch_mixes_vehicles(scenarios, six_dof):
    """4- and 6-DoF runs in one batch: each as alone."""
    loops = [
        _loop(scenarios, "scenario-b", "stdsmc", steps=900),
        six_dof.build("ndo-stdsmc"),
        _loop(scenarios, "scenario-a", "dsmc", steps=700),
    ]
    loops[1].steps = 800
    together = batch_metrics(loops, workers=2)
    assert list(together[1]["rmse"]) == ["x", "y", "z", "phi", "theta", "psi"]
    for loop, metrics in zip(loops, together, strict=True):
        assert metrics == {**compute_metrics(simulate(loop)), "diverged": False}


def test_batches_from_several_threads(scenarios):
    """Dask-style callers: concurrent batches (1 or 2 workers) give the same results."""
    from concurrent.futures import ThreadPoolExecutor

    loops = _varied_loops(scenarios, count=6, steps=400)
    expected = batch_metrics(loops, workers=1)
    with ThreadPoolExecutor(4) as pool:
        futures = [pool.submit(batch_metrics, loops, 1 + i % 2) for i in range(6)]
        assert all(f.result() == expected for f in futures)


def test_decimated_batch_series(scenarios):
    loops = _varied_loops(scenarios, count=4, steps=700)
    every = 7
    metrics, series = batch_series(loops, every=every, workers=2)
    assert metrics == batch_metrics(loops)
    for r, loop in enumerate(loops):
        alone = simulate(loop)
        rows = -(-loop.steps // every)
        for name in ("eta", "nu", "eta_d", "error", "tau_c", "tau_T", "tau_d", "tau_L", "u"):
            np.testing.assert_array_equal(series[name][r, :rows], getattr(alone, name)[::every])
        np.testing.assert_array_equal(series["t"][r, :rows], alone.t[::every])
        np.testing.assert_array_equal(series["eta"][r, rows:], 0.0)  # past the run's end
    with pytest.raises(ValueError, match="every"):
        batch_series(loops, every=0)


def test_non_finite_forces_and_metrics_are_divergences(write_scenario):
    """A plant mass of 1e308 gives a finite state but a non-finite lumped disturbance: both
    engines stop at step 0 with the same reason, and a run never returns NaN metrics."""
    from rovtrack.runs import run_scenario

    sc = load_scenario(
        write_scenario(
            """
            name = "huge-mass"
            duration = 1.0
            [vehicle]
            m = 1e308
            [trajectory]
            kind = "paper-b"
            """
        )
    )
    messages = set()
    for engine in ("python", "compiled"):
        with pytest.raises(SimulationDiverged) as info:
            run_scenario(sc, "stdsmc", engine)
        messages.add(str(info.value))
    assert len(messages) == 1 and "non-finite" in messages.pop()
    row = run_batch([sc.build("stdsmc")], engine="compiled")[0]
    assert row["diverged"] is True and "non-finite" in row["divergence"]["reason"]
