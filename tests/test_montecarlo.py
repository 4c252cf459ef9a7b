"""Monte Carlo campaigns and gain sweeps: reproducibility, resume, Dask, errors (issue 5).

Short scenarios (1 s) and few runs, so the file runs in well under a minute on either engine.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from rovtrack.cli import app
from rovtrack.errors import ScenarioError
from rovtrack.montecarlo import (
    CampaignError,
    CampaignPlan,
    Case,
    run_campaign,
    sample_run,
)
from rovtrack.montecarlo.sampling import STREAMS
from rovtrack.montecarlo.summary import beats
from rovtrack.montecarlo.sweep import load_sweep
from rovtrack.montecarlo.table import flatten_metrics
from rovtrack.scenario import load_scenario
from rovtrack.vehicle.params import HYDRODYNAMIC_COEFFICIENTS

CONTROLLERS = ("dsmc", "stdsmc", "ndo-stdsmc")

SCENARIO = """
name = "short-b"
duration = 1.0
dt = 0.01
seed = 11

[uncertainty]
delta = 0.2
{uncertainty}

[initial]
eta = [0.0, 1.0, 9.0, 0.0]

[trajectory]
kind = "paper-b"

[[disturbance]]
kind = "sinusoid"
amplitude = [5000.0, 5000.0, 5000.0, 5000.0]
omega = [0.2, 0.3, 0.1, 0.2]

[[disturbance]]
kind = "constant"
value = [100.0, 0.0, 50.0, 0.0]
"""

RANDOMIZED = """
[uncertainty.disturbance]
amplitude_scale = [0.5, 1.5]
phase = [-0.5, 0.5]

[uncertainty.initial]
eta = [0.3, 0.3, 0.2, 0.05]
nu = [0.05, 0.0, 0.0, 0.0]
"""


def write_scenario(folder: Path, uncertainty: str = RANDOMIZED, name: str = "short.toml") -> Path:
    path = folder / name
    path.write_text(SCENARIO.format(uncertainty=uncertainty), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def scenario_path(tmp_path_factory) -> Path:
    return write_scenario(tmp_path_factory.mktemp("mc"))


@pytest.fixture(scope="module")
def plan(scenario_path) -> CampaignPlan:
    sc = load_scenario(scenario_path)
    return CampaignPlan("mc", sc, 5, 3, tuple(Case(k) for k in CONTROLLERS), chunk_size=4)


@pytest.fixture(scope="module")
def reference(plan, tmp_path_factory) -> pd.DataFrame:
    """The uninterrupted local campaign every other way of running must reproduce."""
    return run_campaign(plan, tmp_path_factory.mktemp("ref") / "out").results


def with_chunk_size(plan: CampaignPlan, size: int) -> CampaignPlan:
    from dataclasses import replace

    return replace(plan, chunk_size=size)


# -- sampling -------------------------------------------------------------------------------
def test_a_run_is_drawn_from_its_own_spawned_seed_sequence(scenario_path):
    sc = load_scenario(scenario_path)
    a = sample_run(sc, 42, 7)
    b = sample_run(sc, 42, 7)
    np.testing.assert_array_equal(a.delta, b.delta)
    # equals spawn(n)[i] for any n, then the coefficient stream
    child = np.random.SeedSequence(42).spawn(20)[7].spawn(len(STREAMS))[STREAMS["coefficients"]]
    expected = np.random.default_rng(child).uniform(-0.2, 0.2, len(HYDRODYNAMIC_COEFFICIENTS))
    np.testing.assert_array_equal(a.delta, expected)
    assert not np.array_equal(a.delta, sample_run(sc, 42, 8).delta)
    assert not np.array_equal(a.delta, sample_run(sc, 43, 7).delta)


def test_draws_respect_the_declared_ranges(scenario_path):
    sc = load_scenario(scenario_path)
    runs = [sample_run(sc, 1, i) for i in range(200)]
    deltas = np.array([r.delta for r in runs])
    assert deltas.min() >= -0.2 and deltas.max() <= 0.2
    assert deltas.std() > 0.08  # U(-0.2, 0.2) has std 0.115; not a constant
    # sinusoid: amplitude scaled and phase shifted; constant: scaled, phase untouched
    scales = np.array([r.disturbance_scale for r in runs])
    phases = np.array([r.disturbance_phase for r in runs])
    assert scales.min() >= 0.5 and scales.max() <= 1.5
    assert np.abs(phases[:, 0]).max() <= 0.5 and np.all(phases[:, 1] == 0.0)
    eta0 = np.array([r.eta0 for r in runs]) - np.array([0.0, 1.0, 9.0, 0.0])
    assert np.all(np.abs(eta0) <= [0.3, 0.3, 0.2, 0.05])
    assert np.all(np.array([r.nu0[1:] for r in runs]) == 0.0)


def test_randomizing_disturbances_leaves_the_coefficient_draws_unchanged(tmp_path):
    plain = load_scenario(write_scenario(tmp_path, "", "plain.toml"))
    randomized = load_scenario(write_scenario(tmp_path, RANDOMIZED, "rnd.toml"))
    np.testing.assert_array_equal(sample_run(plain, 5, 3).delta, sample_run(randomized, 5, 3).delta)
    assert np.all(sample_run(plain, 5, 3).disturbance_scale[0] == 1.0)


def test_normal_distribution_is_clipped_into_its_range(tmp_path):
    unc = 'distribution = "normal"\nstd = 0.3\nrange = [-0.1, 0.25]'
    sc = load_scenario(write_scenario(tmp_path, unc))
    d = np.array([sample_run(sc, 2, i).delta for i in range(100)])
    assert d.min() == -0.1 and d.max() == 0.25


# -- the campaign table ------------------------------------------------------------------
def test_the_table_has_one_row_per_run_and_controller(reference):
    assert len(reference) == 5 * 3
    assert not reference.duplicated(["index", "controller"]).any()
    assert set(reference["controller"]) == set(CONTROLLERS)
    for col in ("rmse_x", "rmse_psi", "tv_mean", "saturation_1", "saturation_8", "effort"):
        assert reference[col].notna().all(), col
    assert reference.loc[reference.controller == "ndo-stdsmc", "observer_rmse_x"].notna().all()
    assert reference.loc[reference.controller == "dsmc", "observer_rmse_x"].isna().all()
    assert (reference["seed"] == 3).all() and not reference["diverged"].any()
    # the same plant for every controller of a run
    assert (reference.groupby("index")["delta_Nrr"].nunique() == 1).all()


def test_chunk_size_and_worker_count_do_not_change_the_table(plan, reference, tmp_path):
    for size, workers in ((1, 1), (7, 2), (100, None)):
        out = tmp_path / f"c{size}"
        got = run_campaign(with_chunk_size(plan, size), out, workers=workers).results
        pd.testing.assert_frame_equal(got, reference, check_exact=True)


def test_interrupted_campaign_resumes_to_the_uninterrupted_table(plan, reference, tmp_path):
    out = tmp_path / "out"

    class Crash(Exception):
        pass

    def crash_after_two(chunk: int) -> None:
        if len(list((out / "chunks").glob("chunk-*.parquet"))) == 2:
            raise Crash

    with pytest.raises(Crash):
        run_campaign(plan, out, on_chunk_written=crash_after_two)
    assert len(list((out / "chunks").glob("*.parquet"))) == 2
    assert not (out / "results.parquet").exists()
    with pytest.raises(CampaignError, match="--resume"):
        run_campaign(plan, out)
    done = run_campaign(plan, out, resume=True)
    assert (done.chunks_reused, done.chunks_run) == (2, plan.n_chunks - 2)
    assert not done.results.duplicated(["index", "controller"]).any()
    pd.testing.assert_frame_equal(done.results, reference, check_exact=True)
    pd.testing.assert_frame_equal(
        pd.read_parquet(out / "results.parquet"), reference, check_exact=True
    )


def test_resume_refuses_a_campaign_with_other_parameters(plan, tmp_path):
    from dataclasses import replace

    out = tmp_path / "out"
    run_campaign(with_chunk_size(plan, 15), out)
    for other, key in (
        (replace(plan, chunk_size=15, seed=4), "seed"),
        (replace(plan, chunk_size=15, runs=6), "runs"),
        (replace(plan, chunk_size=15, cases=(Case("dsmc"),)), "cases"),
        (plan, "chunk_size"),
    ):
        with pytest.raises(CampaignError, match=key):
            run_campaign(other, out, resume=True)


def test_ctrl_c_keeps_finished_chunks_and_resume_completes(scenario_path, tmp_path):
    out = tmp_path / "killed"
    # 30 s runs on the Python engine (~1 s a run), so the campaign is still running when it is
    # interrupted; the resume below uses the compiled engine, which gives the same rows
    long = tmp_path / "long.toml"
    long.write_text(scenario_path.read_text().replace("duration = 1.0", "duration = 30.0"))
    scenario_path = long
    # compile everything the subprocess runs here first (numba's disk cache is shared): a
    # signal that arrives while numba compiles is lost
    short = tmp_path / "warm.toml"
    short.write_text(scenario_path.read_text().replace("duration = 30.0", "duration = 0.1"))
    warm = CampaignPlan("mc", load_scenario(short), 1, 3, (Case("dsmc"),), chunk_size=1)
    run_campaign(warm, tmp_path / "warm", engine="python")
    cmd = [sys.executable, "-m", "rovtrack.cli", "mc", str(scenario_path), "--runs", "60",
           "--seed", "3", "--out", str(out), "--chunk-size", "3", "--engine", "python"]  # fmt: skip
    # the child must start with SIGINT's default disposition: an earlier test (Dask) may leave
    # this process ignoring it, and an ignored SIGINT is inherited (Python then never raises
    # KeyboardInterrupt)
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 300  # a bound for a loaded machine, not a timing check
    while (
        len(list((out / "chunks").glob("*.parquet"))) < 2
        and proc.poll() is None
        and time.monotonic() < deadline
    ):
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 130, stderr.decode()
    assert b"--resume" in stderr
    kept = len(list((out / "chunks").glob("chunk-*.parquet")))
    assert 2 <= kept < 60
    assert not list((out / "chunks").glob(".*tmp"))  # no half-written chunk left behind
    sc = load_scenario(scenario_path)
    plan = CampaignPlan("mc", sc, 60, 3, tuple(Case(k) for k in CONTROLLERS), chunk_size=3)
    # resume only what is missing, and compare a prefix to a fresh computation
    done = run_campaign(plan, out, resume=True, engine="compiled")
    assert done.chunks_reused == kept and len(done.results) == 180
    assert not done.results.duplicated(["index", "controller"]).any()
    assert list(done.results["index"]) == [i for i in range(60) for _ in CONTROLLERS]
    fresh = run_campaign(
        CampaignPlan("mc", sc, 4, 3, tuple(Case(k) for k in CONTROLLERS), chunk_size=5),
        tmp_path / "fresh",
        engine="compiled",
    ).results
    pd.testing.assert_frame_equal(
        done.results.iloc[:12].reset_index(drop=True), fresh, check_exact=True
    )


def test_a_dask_local_cluster_gives_the_local_table(plan, reference, tmp_path):
    got = run_campaign(plan, tmp_path / "dask", scheduler="local", workers=2).results
    pd.testing.assert_frame_equal(got, reference, check_exact=True)


def test_a_running_scheduler_address_gives_the_local_table(plan, reference, tmp_path):
    from dask.distributed import LocalCluster

    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, protocol="tcp", host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:  # fmt: skip
        address = cluster.scheduler_address
        assert address.startswith("tcp://127.0.0.1:")
        got = run_campaign(plan, tmp_path / "tcp", scheduler=address).results
    pd.testing.assert_frame_equal(got, reference, check_exact=True)


# -- one row, alone ------------------------------------------------------------------------
def test_row_i_equals_rovtrack_run_with_mc_seed_and_index(scenario_path, reference, tmp_path):
    runner = CliRunner()
    for index, kind in ((3, "ndo-stdsmc"), (0, "dsmc")):
        out = tmp_path / f"run{index}"
        result = runner.invoke(
            app,
            ["run", str(scenario_path), "--controller", kind, "--mc-seed", "3",
             "--mc-index", str(index), "--out", str(out)],
        )  # fmt: skip
        assert result.exit_code == 0, result.output
        metrics = json.loads((out / "metrics.json").read_text())
        want = flatten_metrics({**metrics, "diverged": False}, 8)
        row = reference[(reference["index"] == index) & (reference["controller"] == kind)]
        assert len(row) == 1
        for key, value in want.items():
            if isinstance(value, float) and not np.isnan(value):
                assert row.iloc[0][key] == value, key  # one machine: bit for bit
        info = json.loads((out / "run.json").read_text())["meta"]["montecarlo"]
        assert info["index"] == index and info["delta_Xud"] == row.iloc[0]["delta_Xud"]


def test_mc_index_without_seed_uses_the_files_seed_or_fails(tmp_path):
    plain = write_scenario(tmp_path, "", "noseed.toml")
    plain.write_text(plain.read_text().replace("seed = 11\n", ""))
    result = CliRunner().invoke(app, ["run", str(plain), "--mc-index", "1", "--out", "x"])
    assert result.exit_code == 2 and "--mc-seed" in result.output


# -- the command line, summary and sweeps ---------------------------------------------------
def test_mc_command_writes_table_summary_and_figures(scenario_path, tmp_path):
    out = tmp_path / "cli"
    args = ["mc", str(scenario_path), "--runs", "4", "--out", str(out), "--chunk-size", "5"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    table = pd.read_parquet(out / "results.parquet")
    assert len(table) == 12 and (table["seed"] == 11).all()  # default seed: the file's
    text = (out / "summary.md").read_text()
    assert "| ndo-stdsmc | x |" in text and "beats" in text and "mean of axes" in text
    for png in ("rmse_boxplot.png", "saturation_chattering.png"):
        assert (out / png).read_bytes()[:4] == b"\x89PNG"
    manifest = json.loads((out / "campaign.json").read_text())
    assert manifest["parameters"]["runs"] == 4 and manifest["n_chunks"] == 3
    again = CliRunner().invoke(app, args)
    assert again.exit_code == 2 and "--resume" in again.output
    resumed = CliRunner().invoke(app, [*args[:-2], "--resume"])  # chunk size from the manifest
    assert resumed.exit_code == 0, resumed.output
    bad = CliRunner().invoke(app, [*args, "--resume", "--controllers", "dsmc,no-such-kind"])
    assert bad.exit_code == 2 and "no-such-kind" in bad.output


def test_beats_counts_strict_wins_and_divergence():
    rows = []
    for index, (a, b, a_div, b_div) in enumerate(
        [(0.1, 0.2, False, False), (0.3, 0.2, False, False), (0.1, 0.1, False, False),
         (np.nan, 0.2, True, False), (0.5, np.nan, False, True), (np.nan, np.nan, True, True)]
    ):  # fmt: skip
        for ctrl, v, d in (("ndo-stdsmc", a, a_div), ("stdsmc", b, b_div)):
            rows.append({"index": index, "controller": ctrl, "diverged": d,
                         **{f"rmse_{ax}": v for ax in ("x", "y", "z", "psi")}})  # fmt: skip
    b = beats(pd.DataFrame(rows), "ndo-stdsmc", "stdsmc")
    assert b["plants"] == 6
    assert b["x"] == pytest.approx(2 / 6) and b["mean of axes"] == pytest.approx(2 / 6)


def test_flatten_metrics_of_a_diverged_run():
    row = flatten_metrics(
        {"diverged": True, "divergence": {"step": 12, "time": 0.13, "reason": "boom"}}, 8
    )
    assert row["diverged"] and row["divergence_step"] == 12 and row["divergence_reason"] == "boom"
    assert np.isnan(row["rmse_x"]) and np.isnan(row["saturation_8"])


SWEEP = """
scenario = "{scenario}"
controller = "ndo-stdsmc"
[gains]
rho2 = [0.02, 0.036]
K = [10.0, [30.0, 30.0, 20.0, 30.0]]
{plants}
"""


def test_sweep_runs_the_grid_and_ranks_the_points(scenario_path, tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(
        SWEEP.format(scenario=scenario_path.name, plants="[plants]\nruns = 2\nseed = 1")
    )
    (tmp_path / scenario_path.name).write_text(scenario_path.read_text())
    out = tmp_path / "sw"
    result = CliRunner().invoke(app, ["sweep", str(path), "--out", str(out), "--chunk-size", "3"])
    assert result.exit_code == 0, result.output
    table = pd.read_parquet(out / "results.parquet")
    assert len(table) == 4 * 2 and table["case"].nunique() == 4
    assert sorted(set(table["gain_rho2"])) == [0.02, 0.036]
    assert set(table["gain_K_z"]) == {10.0, 20.0}
    assert "**Best:**" in (out / "summary.md").read_text()
    # the same plants at every grid point, drawn as `rovtrack mc` draws them
    sc = load_scenario(scenario_path)
    for i in (0, 1):
        got = table.loc[table["index"] == i, "delta_Xud"].unique()
        assert list(got) == [sample_run(sc, 1, i).delta[0]]


def test_sweep_without_plants_uses_the_scenarios_single_run(scenario_path, tmp_path):
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP.format(scenario=scenario_path, plants=""))
    sweep = load_sweep(path)
    assert (sweep.runs, sweep.seed, len(sweep.cases())) == (1, None, 4)
    table = run_campaign(sweep.plan(), tmp_path / "out").results
    assert (table["delta_Xud"] == 0.2).all() and (table["index"] == 0).all()


@pytest.mark.parametrize(
    ("body", "path", "message"),
    [
        ('controller = "ndo-stdsmc"\n[gains]\nrho9 = [1.0]', "gains.rho9", "not a gain of"),
        ('controller = "ndo-stdsmc"\n[gains]\nK = 3.0', "gains.K", "non-empty list"),
        ('controller = "ndo-stdsmc"\n[gains]\nK = [1.0, -2.0]', "gains.K[1]", ">= 0"),
        ('controller = "ndo-stdsmc"\n[gains]', "gains", "at least one gain"),
        ('controller = "no-such-kind"\n[gains]\nK = [1.0]', "controller", "unknown controller"),
        ('controller = "dsmc"\n[gains]\nK = [1.0]', "gains.K", "not a gain of dsmc"),
        ('controller = "dsmc"\nsize = 3\n[gains]\nrho1 = [1.0]', "size", "unknown key"),
        ('controller = "dsmc"\n[gains]\nrho1 = [1.0]\n[plants]\nruns = 0\nseed = 1',
         "plants.runs", "greater than or equal to 1"),
    ],
)  # fmt: skip
def test_bad_sweep_keys_name_their_path(scenario_path, tmp_path, body, path, message):
    file = tmp_path / "bad.toml"
    file.write_text(f'scenario = "{scenario_path}"\n{body}\n')
    with pytest.raises(ScenarioError) as info:
        load_sweep(file)
    assert info.value.path == path and message in info.value.expected
    result = CliRunner().invoke(app, ["sweep", str(file), "--out", str(tmp_path / "o")])
    assert result.exit_code == 2 and f"{file}: {path}: " in result.output


@pytest.mark.parametrize(
    ("uncertainty", "path", "message"),
    [
        ('distribution = "triangular"', "uncertainty.distribution", "'uniform' or 'normal'"),
        ("range = [0.2, -0.2]", "uncertainty.range", "low < high"),
        ("range = [0.2]", "uncertainty.range", "2 numbers"),
        ("range = [-1.5, 0.2]", "uncertainty", "> -1"),
        ("std = 0.1", "uncertainty", 'only to distribution = "normal"'),
        ('distribution = "normal"', "uncertainty", "needs std"),
        ('distribution = "normal"\nstd = -0.1', "uncertainty.std", "greater than 0"),
        ("spread = 0.1", "uncertainty.spread", "unknown key (expected one of: actuators, current,"),
        ("[uncertainty.disturbance]\nphase = [1.0]", "uncertainty.disturbance.phase", "2 numbers"),
        ("[uncertainty.disturbance]\namplitude_scale = [-1.0, 1.0]", "uncertainty.disturbance",
         ">= 0"),
        ("[uncertainty.disturbance]\nscale = [0.5, 1.0]", "uncertainty.disturbance.scale",
         "unknown key (expected one of: amplitude_scale, per_axis, phase)"),
        ("[uncertainty.initial]\neta = [0.1, 0.1]", "uncertainty.initial.eta", "4 numbers"),
        ("[uncertainty.initial]\nnu = [0.1, 0.1, 0.0, -0.1]", "uncertainty.initial", ">= 0"),
    ],
)  # fmt: skip
def test_bad_uncertainty_keys_name_their_path(tmp_path, uncertainty, path, message):
    file = write_scenario(tmp_path, uncertainty)
    with pytest.raises(ScenarioError) as info:
        load_scenario(file)
    assert info.value.path == path and message in info.value.expected, str(info.value)
    result = CliRunner().invoke(app, ["check", str(file)])
    assert result.exit_code == 2


def test_delta_still_means_the_single_run_perturbation(tmp_path):
    sc = load_scenario(write_scenario(tmp_path, 'distribution = "uniform"\nrange = [-0.1, 0.1]'))
    assert sc.spec.uncertainty.delta == 0.2
    assert sc.plant_vehicle().params.Xu == pytest.approx(1.2 * sc.vehicle.params.Xu)
    assert load_scenario("scenario-b").spec.uncertainty.delta_range() == (-0.2, 0.2)


def test_diverged_runs_are_rows_too_and_the_summary_copes(tmp_path):
    text = SCENARIO.format(uncertainty="").replace(
        "value = [100.0, 0.0, 50.0, 0.0]", "value = [1.0e8, 0.0, 0.0, 0.0]"
    )
    path = tmp_path / "diverging.toml"
    path.write_text(text)
    out = tmp_path / "out"
    result = CliRunner().invoke(
        app, ["mc", str(path), "--runs", "2", "--seed", "1", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    table = pd.read_parquet(out / "results.parquet")
    assert len(table) == 6 and table["diverged"].all()
    assert table["rmse_x"].isna().all() and (table["divergence_reason"] != "").all()
    assert "| ndo-stdsmc | 2 | 1 |" in (out / "summary.md").read_text()
