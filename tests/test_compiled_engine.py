"""The compiled engine reproduces the plain-Python loop (SPEC §5) on every logged series.

Tolerance: 1e-9 relative to each series' scale. The NDO-STDSMC loop is chaotic in its thrust
commands (a 1e-13 change of eta0 grows to ~1e-4 in ``u`` over scenario A), so these tests only
pass if the kernel performs the same floating-point operations in the same order as the Python
modules; a short run is also checked bit for bit (no FMA contraction, no fastmath).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rovtrack.disturbance import CableTMS, Constant, Sinusoid, SumOfDisturbances
from rovtrack.errors import RovtrackError, SimulationDiverged
from rovtrack.metrics import compute_metrics
from rovtrack.reference import Waypoints
from rovtrack.scenario import load_scenario
from rovtrack.sim import DivergenceLimits, simulate
from rovtrack.sim.batch import BATCH_ENGINES, run_batch
from rovtrack.sim.compiled import (
    UnsupportedByCompiledEngine,
    batch_metrics,
    batch_series,
    simulate_compiled,
)
from rovtrack.sim.engines import DEFAULT_ENGINE, ENGINES, run_loop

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
            [0.0, 1.0, 9.0, 0.0],
            [2.0, 1.5, 9.5, 0.6],
            [4.0, -1.0, 10.0, 2.9],  # yaw near pi: the wrapped error crosses -pi/pi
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
    for name in SERIES:
        a, b = getattr(python, name), getattr(compiled, name)
        if a is None:
            assert b is None, name
            continue
        assert b.shape == a.shape, name
        scale = max(float(np.max(np.abs(a))), 1e-300)
        np.testing.assert_allclose(b, a, rtol=rtol, atol=rtol * scale, err_msg=name)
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


# -- registration ------------------------------------------------------------------------------
def test_compiled_engine_is_registered_and_default():
    assert "compiled" in ENGINES and "python" in ENGINES
    assert "compiled" in BATCH_ENGINES and "python" in BATCH_ENGINES
    assert DEFAULT_ENGINE == "compiled"


# -- series equivalence ------------------------------------------------------------------------
@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("scenario", ["scenario-a", "scenario-b"])
def test_paper_scenarios_short(scenarios, scenario, controller):
    """Paper trajectories and disturbances (cable inertial; sinusoid body), 40 s."""
    loop = _loop(scenarios, scenario, controller, steps=4000)
    _assert_same_result(simulate(loop), simulate_compiled(loop))


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_waypoints_and_every_disturbance_kind_and_frame(scenarios, controller):
    """Waypoints (held after the last knot) and all disturbance kinds in both frames, 30 s."""
    loop = _loop(
        scenarios,
        "scenario-b",
        controller,
        steps=3000,
        trajectory=_waypoints(),
        disturbance=_mixed_disturbance(),
    )
    _assert_same_result(simulate(loop), simulate_compiled(loop))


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
    loop = _loop(scenarios, "scenario-a", "ndo-stdsmc", steps=2000, disturbance=disturbance)
    _assert_same_result(simulate(loop), simulate_compiled(loop))


def test_bitwise_identical_short_run(scenarios):
    """Same operations in the same order: the first steps agree to the last bit."""
    loop = _loop(scenarios, "scenario-a", "ndo-stdsmc", steps=300, disturbance=_mixed_disturbance())
    python, compiled = simulate(loop), simulate_compiled(loop)
    for name in SERIES:
        np.testing.assert_array_equal(getattr(compiled, name), getattr(python, name), name)


def test_full_scenario_b_ndo_stdsmc(scenarios):
    loop = _loop(scenarios, "scenario-b", "ndo-stdsmc")
    _assert_same_result(simulate(loop), simulate_compiled(loop))


def test_full_scenario_a_ndo_stdsmc(scenarios):
    """The chaotic case of the brief: 160 s of scenario A with NDO-STDSMC."""
    loop = _loop(scenarios, "scenario-a", "ndo-stdsmc")
    _assert_same_result(simulate(loop), simulate_compiled(loop))


def test_run_loop_default_uses_compiled(scenarios):
    loop = _loop(scenarios, "scenario-b", "dsmc", steps=50)
    result = run_loop(loop)
    assert result.meta.pop("engine") == "compiled"
    _assert_same_result(simulate(loop), result)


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
    _assert_same_result(simulate(loop), simulate_compiled(loop))


# -- divergence --------------------------------------------------------------------------------
def test_divergence_same_step_and_message(scenarios):
    loop = _loop(scenarios, "scenario-b", "stdsmc", steps=2000, limits=DivergenceLimits(speed=0.3))
    with pytest.raises(SimulationDiverged) as py_exc:
        simulate(loop)
    with pytest.raises(SimulationDiverged) as c_exc:
        simulate_compiled(loop)
    assert str(c_exc.value) == str(py_exc.value)
    assert (c_exc.value.step, c_exc.value.time) == (py_exc.value.step, py_exc.value.time)
    assert run_batch([loop], "compiled") == run_batch([loop], "python")


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
def test_non_finite_state_diverges(scenarios):
    loop = _loop(
        scenarios, "scenario-b", "dsmc", steps=50, disturbance=Constant([math.inf, 0, 0, 0])
    )
    with pytest.raises(SimulationDiverged, match="non-finite"):
        simulate_compiled(loop)
    assert run_batch([loop], "compiled") == run_batch([loop], "python")


# -- unsupported components --------------------------------------------------------------------
class _Gust:
    def __call__(self, t, eta, nu):
        return np.array([100.0 * math.sin(t), 0.0, 0.0, 0.0])


def test_unknown_component_is_a_clear_error(scenarios):
    loop = _loop(scenarios, "scenario-b", "dsmc", steps=20, disturbance=_Gust())
    with pytest.raises(UnsupportedByCompiledEngine, match="--engine python") as exc:
        simulate_compiled(loop)
    assert isinstance(exc.value, RovtrackError)
    assert "_Gust" in str(exc.value)
    with pytest.raises(UnsupportedByCompiledEngine):
        run_batch([loop], "compiled")
    assert run_loop(loop, "python").steps == 20  # the reference loop still runs it


# -- metrics and batches -----------------------------------------------------------------------
def test_batch_metrics_equal_compute_metrics(scenarios):
    """Equal, not close: the kernel sums in numpy's order (the effort in its pairwise tree)."""
    loops = [
        _loop(scenarios, "scenario-a", "dsmc", steps=3000),
        _loop(scenarios, "scenario-b", "stdsmc", steps=3000),
        _loop(scenarios, "scenario-b", "ndo-stdsmc", steps=3000, disturbance=_mixed_disturbance()),
        _loop(scenarios, "scenario-b", "ndo-stdsmc", steps=3000, trajectory=_waypoints()),
    ]
    got = run_batch(loops, "compiled", workers=2)
    for loop, metrics in zip(loops, got, strict=True):
        expected = compute_metrics(simulate(loop))
        expected["diverged"] = False
        _assert_same_metrics(expected, metrics)
        assert metrics == expected


def test_other_thruster_count(scenarios):
    """Six thrusters (the generic path of the streamed effort sum) and runs of odd lengths."""
    from dataclasses import replace

    from rovtrack.thrusters import PseudoInverseClipAllocator, ThrusterConfig

    sc = scenarios["scenario-b"]
    vehicle = replace(sc.vehicle, thrusters=sc.vehicle.thrusters[:6])
    loops = []
    for steps in (1, 7, 1333):
        loop = sc.build("stdsmc")
        loop.allocator = PseudoInverseClipAllocator(ThrusterConfig.from_vehicle(vehicle))
        loop.steps = steps
        loops.append(loop)
    _assert_same_result(simulate(loops[-1]), simulate_compiled(loops[-1]))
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
    for loop, metrics in zip(loops, together, strict=True):
        assert batch_metrics([loop]) == [metrics]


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
        alone = simulate_compiled(loop)
        rows = -(-loop.steps // every)
        for name in ("eta", "nu", "error", "tau_c", "tau_L", "u"):
            np.testing.assert_array_equal(series[name][r, :rows], getattr(alone, name)[::every])
        np.testing.assert_array_equal(series["t"][r, :rows], alone.t[::every])


def test_paper_a_depth_offset_in_both_engines(scenarios):
    from rovtrack.reference import PaperA

    loop = scenarios["scenario-a"].build("stdsmc")
    loop.steps = 1500
    loop.trajectory = PaperA(depth_offset=5.0)
    loop.eta0 = loop.eta0 + np.array([0.0, 0.0, 5.0, 0.0])
    py, cc = simulate(loop), run_loop(loop, "compiled")
    np.testing.assert_array_equal(py.eta_d, cc.eta_d)
    np.testing.assert_array_equal(py.u, cc.u)
    assert py.eta_d[0, 2] == pytest.approx(14.0)
