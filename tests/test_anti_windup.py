"""The optional conditional-integration anti-windup of the sliding-mode controllers.

``anti_windup = "none"`` (the default) is paper mode; ``"conditional"`` freezes, per DoF, the
integrals of an axis whose applied force differs from the commanded one (control/sliding.py,
docs/anti_windup.md). Both engines must agree bit for bit with the option on.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from typer.testing import CliRunner

from rovtrack.cli import app
from rovtrack.control import build_controller
from rovtrack.control.gains import TABLE2
from rovtrack.control.registry import CONTROLLERS
from rovtrack.control.sliding import ANTI_WINDUP_RTOL
from rovtrack.errors import ScenarioError
from rovtrack.metrics import compute_metrics
from rovtrack.montecarlo.sampling import perturbed_scenario, sample_run
from rovtrack.ocean.disturbance import Constant
from rovtrack.scenario import load_scenario
from rovtrack.sim import simulate
from rovtrack.sim.engines import batch_metrics, simulate_compiled

KINDS = ("dsmc", "stdsmc", "ndo-stdsmc")

#: A small move to a held pose (no reference velocity steps, whose backward difference would
#: spike v_c_dot), no disturbance: no thruster ever saturates.
GENTLE = """
name = "gentle"
duration = 30.0
dt = 0.01
[uncertainty]
delta = 0.2
[initial]
eta = [0.0, 0.0, 5.0, 0.0]
[trajectory]
kind = "waypoints"
t = [0.0]
eta = [[0.05, -0.05, 5.05, 0.02]]
[controller]
kind = "stdsmc"
"""


def _series(result) -> dict[str, np.ndarray]:
    return {
        f.name: getattr(result, f.name)
        for f in dataclasses.fields(result)
        if isinstance(getattr(result, f.name), np.ndarray)
    }


def _assert_identical(a, b) -> None:
    sa, sb = _series(a), _series(b)
    assert sa.keys() == sb.keys()
    for name in sa:
        np.testing.assert_array_equal(sa[name], sb[name], err_msg=name)


@pytest.fixture(scope="module")
def scenario_b():
    return load_scenario("scenario-b")


@pytest.fixture(scope="module")
def scenario_a():
    return load_scenario("scenario-a")


def _saturating_loop(scenario, kind, anti_windup, steps=2000):
    """Scenario B with a constant 60 kN surge force: x saturates for the whole run."""
    loop = scenario.build(kind, anti_windup=anti_windup)
    loop.disturbance = Constant([60000.0, 0.0, 0.0, 0.0])
    loop.steps = steps
    return loop


# -- default and paper mode ---------------------------------------------------------------------
@pytest.mark.parametrize("kind", KINDS)
def test_default_is_none(model, scenario_b, kind):
    assert build_controller(kind, model, 0.01).anti_windup == "none"
    loop = scenario_b.build(kind)
    assert loop.controller.anti_windup == "none"
    assert "anti_windup" not in loop.meta  # paper-mode outputs unchanged
    assert CONTROLLERS[kind].gain_names == tuple(TABLE2[kind])  # gains unchanged


def test_default_integrates_always(scenario_b):
    """Paper mode: every integral is a plain forward-Euler sum, saturated or not."""
    loop = _saturating_loop(scenario_b, "stdsmc", None, steps=300)
    ctrl = loop.controller
    sums = np.zeros((3, 4))
    update = ctrl.update

    def recording_update(nu, tau_applied, dt):
        s = ctrl.signals
        sums[0] += dt * s["eta_e"]
        sums[1] += dt * s["v_e"]
        sums[2] += dt * np.sign(s["S_n"])
        update(nu, tau_applied, dt)

    ctrl.update = recording_update
    result = simulate(loop)
    assert result.saturated.any()
    np.testing.assert_allclose(ctrl.int_eta_e, sums[0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ctrl.int_v_e, sums[1], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ctrl.int_sign_s_n, sums[2], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("kind", KINDS)
def test_explicit_none_equals_default(scenario_b, kind):
    default = scenario_b.build(kind)
    default.steps = 1500
    explicit = scenario_b.build(kind, anti_windup="none")
    explicit.steps = 1500
    _assert_identical(simulate_compiled(default), simulate_compiled(explicit))


# -- no saturation: identical -------------------------------------------------------------------
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_without_saturation_conditional_equals_none(write_scenario, kind, engine):
    scenario = load_scenario(write_scenario(GENTLE))
    run = simulate if engine == "python" else simulate_compiled
    plain = run(scenario.build(kind, anti_windup="none"))
    assert not plain.saturated.any()
    protected = run(scenario.build(kind, anti_windup="conditional"))
    _assert_identical(plain, protected)


# -- under saturation the integrals stop -------------------------------------------------------
@pytest.mark.parametrize("kind", KINDS)
def test_saturated_axis_integrals_are_held(scenario_b, kind):
    loops = {aw: _saturating_loop(scenario_b, kind, aw) for aw in ("none", "conditional")}
    results = {aw: simulate(loop) for aw, loop in loops.items()}
    for result in results.values():
        assert result.saturated[500:].any(axis=1).all()  # saturated throughout
    plain, protected = loops["none"].controller, loops["conditional"].controller
    # the unprotected integrals grow with time; the protected ones stay near their start
    assert abs(plain.int_v_e[0]) > 20.0 * max(abs(protected.int_v_e[0]), 1e-3)
    assert abs(plain.int_eta_e[0]) > 20.0 * max(abs(protected.int_eta_e[0]), 1e-3)
    # (DSMC integrates ∫sign S_n too, unused by its law)
    assert abs(plain.int_sign_s_n[0]) > 15.0  # ~ the 20 s of the run
    assert abs(protected.int_sign_s_n[0]) < 1.0


def test_held_steps_change_no_inner_integral(scenario_b):
    """Step by step: on an axis where tau_T != tau_c, ∫v_e and ∫sign S_n do not move."""
    loop = _saturating_loop(scenario_b, "stdsmc", "conditional", steps=1500)
    ctrl = loop.controller
    held_steps = moved_while_held = 0
    update = ctrl.update

    def checking_update(nu, tau_applied, dt):
        nonlocal held_steps, moved_while_held
        held = ctrl.saturated_axes(tau_applied)
        before = np.concatenate([ctrl.int_v_e, ctrl.int_sign_s_n])
        update(nu, tau_applied, dt)
        after = np.concatenate([ctrl.int_v_e, ctrl.int_sign_s_n])
        mask = np.concatenate([held, held])
        held_steps += int(held.any())
        moved_while_held += int((before[mask] != after[mask]).any())

    ctrl.update = checking_update
    simulate(loop)
    assert held_steps > 1000
    assert moved_while_held == 0


@pytest.mark.parametrize("kind", KINDS)
def test_the_hold_threshold_is_anti_windup_rtol(model, kind):
    """An axis is held exactly when ``|tau_applied - tau_c| > ANTI_WINDUP_RTOL max |tau_c|``:
    just below the threshold its integrals advance, just above they do not."""
    eta, nu = np.array([0.0, 0.0, 5.0, 0.1]), np.array([0.1, 0.05, -0.02, 0.01])
    eta_d, eta_d_dot = np.array([0.5, -0.4, 5.3, 0.3]), np.array([0.2, 0.1, 0.0, 0.0])
    for axis in range(4):
        for factor, held in ((0.5, False), (2.0, True)):
            ctrl = build_controller(kind, model, 0.01, anti_windup="conditional")
            ctrl.reset(eta, nu)
            tau_c = ctrl.command(0.0, eta, nu, eta_d, eta_d_dot)
            applied = tau_c.copy()
            applied[axis] += factor * ANTI_WINDUP_RTOL * np.abs(tau_c).max()
            expected = np.zeros(4, bool)
            expected[axis] = held
            np.testing.assert_array_equal(ctrl.saturated_axes(applied), expected)
            signals = ctrl.signals
            ctrl.update(nu, applied, 0.01)
            inner = np.where(expected, 0.0, 0.01 * signals["v_e"])
            np.testing.assert_array_equal(ctrl.int_v_e, inner)
            np.testing.assert_array_equal(
                ctrl.int_sign_s_n, np.where(expected, 0.0, 0.01 * np.sign(signals["S_n"]))
            )
            # the outer x and y integrals are held together when body x or y is
            outer = expected.copy()
            if axis < 2 and held:
                outer[:2] = True
            np.testing.assert_array_equal(
                ctrl.int_eta_e, np.where(outer, 0.0, 0.01 * signals["eta_e"])
            )


# -- both engines, bit for bit ------------------------------------------------------------------
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("name", ["scenario-a", "scenario-b"])
def test_engines_agree_bitwise_short_runs(scenario_a, scenario_b, name, kind):
    scenario = scenario_a if name == "scenario-a" else scenario_b
    loop = scenario.build(kind, anti_windup="conditional")
    loop.steps = 2500
    python = simulate(loop)
    _assert_identical(python, simulate_compiled(loop))
    assert batch_metrics([loop])[0] == {**compute_metrics(python), "diverged": False}


@pytest.mark.parametrize("kind", KINDS)
def test_engines_agree_bitwise_saturated(scenario_b, kind):
    loop = _saturating_loop(scenario_b, kind, "conditional")
    _assert_identical(simulate(loop), simulate_compiled(loop))


def test_engines_agree_bitwise_full_scenario_b_stdsmc(scenario_b):
    """The plant of the brief's example (campaign seed 1, run 2), the whole 160 s."""
    params = sample_run(scenario_b, 1, 2)
    loop = perturbed_scenario(scenario_b, params).build(
        "stdsmc", delta=params.delta, anti_windup="conditional"
    )
    python = simulate(loop)
    _assert_identical(python, simulate_compiled(loop))
    assert python.saturated[:, :4].any()


# -- scenario files and errors -----------------------------------------------------------------
def test_scenario_file_option(write_scenario):
    text = GENTLE.replace('kind = "stdsmc"', 'kind = "stdsmc"\nanti_windup = "conditional"')
    scenario = load_scenario(write_scenario(text))
    assert scenario.controller_gains("stdsmc") == {}  # not a gain
    loop = scenario.build()
    assert loop.controller.anti_windup == "conditional"
    assert loop.meta["anti_windup"] == "conditional"
    assert scenario.build("ndo-stdsmc").controller.anti_windup == "none"  # the file's kind only
    assert scenario.build(anti_windup="none").controller.anti_windup == "none"


@pytest.mark.parametrize("value", ['"clamp"', "1", "true", '"None"'])
def test_bad_value_is_a_one_line_error(write_scenario, tmp_path, value):
    text = GENTLE.replace('kind = "stdsmc"', f'kind = "stdsmc"\nanti_windup = {value}')
    file = write_scenario(text, name="bad.toml")
    with pytest.raises(ScenarioError) as info:
        load_scenario(file)
    assert info.value.path == "controller.anti_windup"
    result = CliRunner().invoke(app, ["run", str(file), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2, result.output
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, lines
    assert ": controller.anti_windup:" in lines[0]
    assert not (tmp_path / "out").exists()


def test_bad_value_in_code(model, write_scenario):
    with pytest.raises(ValueError, match="anti_windup"):
        build_controller("stdsmc", model, 0.01, anti_windup="clamp")
    scenario = load_scenario(write_scenario(GENTLE))
    with pytest.raises(ScenarioError, match="anti_windup"):
        scenario.build(anti_windup="clamp")
