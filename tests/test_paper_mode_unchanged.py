"""Paper mode (every ocean effect off) gives rovtrack 0.1's numbers.

``tests/data/v0.1-paper-metrics.json`` holds the RMSE and chattering of the six runs of
``rovtrack reproduce`` as rovtrack 0.1 (commit cd34cb4) computed them, written by running, in a
checkout of that commit, ``compute_metrics(simulate(load_scenario(name).build(kind)))`` for both
scenarios and the three controllers. It is a regression fixture from the previous release,
computed on **another machine**, not a number this code produced here.

So the comparison has a tolerance (docs/engine.md, "What is reproducible, and where"): the laws
call libm's ``sin``, ``cos`` and ``exp``, whose last bit depends on the C library and on the
variant it picks for the CPU (glibc has FMA and non-FMA ones), and a 160 s RK4 run of a
closed loop with saturation and a sliding-mode switch carries a last-bit difference on. How
far, measured with ``tests/fixture_drift.py`` (2-core AMD EPYC, glibc 2.36, numba 0.68.1):

================================  ============  =========================  ==========
number                            this host vs  libm without FMA           tolerance
                                  the fixture   (``GLIBC_TUNABLES``) vs
                                                this host
================================  ============  =========================  ==========
RMSE, every run and axis          4.6e-13       3.2e-14 (bound 9.5e-8)     1e-6
chattering, DSMC and STDSMC       2.9e-11       1.2e-13                    1e-8
chattering, NDO-STDSMC            1.7e-5        2.7e-4                     1e-2
================================  ============  =========================  ==========

``NUMBA_CPU_NAME=generic`` alone changed no bit of these runs (the laws are compiled without
fastmath, so LLVM may not fuse or reorder; only libm's choice shows). The NDO-STDSMC loop is
chaotic in its thrust commands: without FMA in libm its ``u`` in scenario B differs by up to
1.3e-2 of its range, and the total variation (a sum of |Δu| over 16 000 steps) by 2.7e-4; 1e-2
leaves a margin of ~40 and is still far below any change of the laws (the three controllers'
chattering differ by factors of 1.5 to 3). The state is smooth: the RMSE moved by 3.2e-14, and
``rms(Δe) / rmse`` (the most any RMSE can move, by the triangle inequality) reached 9.5e-8
(scenario B, NDO-STDSMC, z); 1e-6 is ten times that. DSMC and STDSMC are not chaotic (their
``u`` differs by ~1e-12 of its range at the end), so their chattering keeps a tight 1e-8.

Equality bit for bit stays where one machine computes both sides: engine against engine,
batch against single, chunked against whole, resumed against uninterrupted (tests/test_engines.py
and the campaign and tuning tests).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rovtrack.metrics import compute_metrics
from rovtrack.scenario import load_scenario
from rovtrack.sim.engines import run_loop

REFERENCE = json.loads((Path(__file__).parent / "data" / "v0.1-paper-metrics.json").read_text())

#: Relative tolerances against the stored numbers (the table in this module's docstring).
RMSE_REL = 1e-6
CHATTERING_REL = {"dsmc": 1e-8, "stdsmc": 1e-8, "ndo-stdsmc": 1e-2}

pytestmark = pytest.mark.fixture


def _chattering_numbers(chattering: dict) -> dict[str, float]:
    """Every stored chattering figure (means, per thruster, per second) as ``name -> value``."""
    out = {}
    for key, value in chattering.items():
        if isinstance(value, list):
            out.update({f"{key}[{j}]": x for j, x in enumerate(value)})
        else:
            out[key] = value
    return out


@pytest.fixture(scope="module")
def metrics():
    """The six paper-mode runs, simulated once for the module."""
    out = {}
    for run in sorted(REFERENCE):
        name, kind = run.split("/")
        loop = load_scenario(name).build(kind)
        assert loop.current is None and loop.sensors is None and loop.faults is None
        out[run] = compute_metrics(run_loop(loop, "compiled"))
    return out


@pytest.mark.parametrize("run", sorted(REFERENCE))
def test_paper_mode_reproduces_v01(run, metrics):
    kind = run.split("/")[1]
    got, expected = metrics[run], REFERENCE[run]
    assert set(got["rmse"]) == set(expected["rmse"]) == {"x", "y", "z", "psi"}
    for axis, value in expected["rmse"].items():
        assert got["rmse"][axis] == pytest.approx(value, rel=RMSE_REL, abs=0), (run, axis)
    stored = _chattering_numbers(expected["chattering"])
    here = _chattering_numbers(got["chattering"])
    assert len(stored) == 18  # tv_mean, 8 per thruster, and their per-second forms
    for key, value in stored.items():
        assert here[key] == pytest.approx(value, rel=CHATTERING_REL[kind], abs=0), (run, key)


def test_the_tolerances_separate_the_controllers(metrics):
    """The tolerances are far tighter than the differences a change of the laws makes: each
    run's numbers are outside every other controller's tolerance band on the same scenario."""
    for scenario in ("scenario-a", "scenario-b"):
        kinds = [k for k in CHATTERING_REL if f"{scenario}/{k}" in REFERENCE]
        for a in kinds:
            for b in kinds:
                if a == b:
                    continue
                ra, rb = REFERENCE[f"{scenario}/{a}"], metrics[f"{scenario}/{b}"]
                tv_a, tv_b = ra["chattering"]["tv_mean"], rb["chattering"]["tv_mean"]
                assert abs(tv_b - tv_a) > CHATTERING_REL[a] * abs(tv_a), (scenario, a, b)
                assert any(
                    abs(rb["rmse"][ax] - v) > RMSE_REL * abs(v) for ax, v in ra["rmse"].items()
                ), (scenario, a, b)
