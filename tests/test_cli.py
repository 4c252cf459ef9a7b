"""The CLI contracts: files, JSON keys, column names."""

from __future__ import annotations

import json

import pandas as pd
from typer.testing import CliRunner

from rovtrack.cli import app

SHORT = """
name = "cli-short"
duration = 3.0
dt = 0.01
[initial]
eta = [0.0, 9.0, 9.0, 0.0]
[trajectory]
kind = "paper-a"
[[disturbance]]
kind = "cable-tms"
[controller]
kind = "stdsmc"
"""

AXES = {"x", "y", "z", "psi"}


def test_run_writes_metrics_and_one_row_per_step(write_scenario, tmp_path):
    file = write_scenario(SHORT)
    out = tmp_path / "run"
    result = CliRunner().invoke(
        app,
        ["run", str(file), "--controller", "ndo-stdsmc", "--out", str(out), "--engine", "python"],
    )
    assert result.exit_code == 0, result.output
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics["rmse"]) == AXES and set(metrics["mean"]) == AXES
    assert len(metrics["chattering"]["tv_per_thruster"]) == 8
    assert "tv_mean" in metrics["chattering"]
    assert len(metrics["saturation"]) == 8
    assert set(metrics["observer_rmse"]) == AXES
    assert metrics["effort"] > 0
    frame = pd.read_parquet(out / "timeseries.parquet")
    assert len(frame) == 300
    for column in ("t", "eta_x", "nu_r", "eta_d_z", "e_psi", "u_1", "u_cmd_8", "sat_3",
                   "tau_c_x", "tau_T_y", "tau_d_z", "tau_L_psi", "tau_hat_L_x"):  # fmt: skip
        assert column in frame.columns
    info = json.loads((out / "run.json").read_text())
    assert info["controller"] == "ndo-stdsmc" and info["scenario"] == "cli-short"
    assert (out / "scenario.toml").read_text() == file.read_text()


def test_run_csv_and_no_observer_columns_without_observer(write_scenario, tmp_path):
    out = tmp_path / "run"
    result = CliRunner().invoke(
        app, ["run", str(write_scenario(SHORT)), "--out", str(out), "--format", "csv"]
    )
    assert result.exit_code == 0, result.output
    frame = pd.read_csv(out / "timeseries.csv")
    assert len(frame) == 300 and "tau_hat_L_x" not in frame.columns
    assert json.loads((out / "metrics.json").read_text())["observer_rmse"] is None


def test_diverged_run_exits_3_and_writes_nothing(write_scenario, tmp_path):
    text = SHORT.replace('kind = "cable-tms"', 'kind = "constant"\nvalue = [1e9, 0, 0, 0]')
    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["run", str(write_scenario(text)), "--out", str(out)])
    assert result.exit_code == 3
    assert "diverged" in result.stderr
    assert not (out / "metrics.json").exists()


def test_check_and_scenarios_commands():
    runner = CliRunner()
    listing = runner.invoke(app, ["scenarios"])
    assert "scenario-a" in listing.output and "scenario-b" in listing.output
    assert runner.invoke(app, ["check", "scenario-a"]).exit_code == 0


def test_cli_start_up_does_not_import_the_heavy_libraries():
    import subprocess
    import sys

    code = (
        "import sys, rovtrack.cli\n"
        "heavy = [m for m in ('matplotlib', 'dask', 'distributed', 'numba', 'pandas') "
        "if m in sys.modules]\n"
        "print(','.join(heavy))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_time_series_files_hold_exactly_the_logged_values(write_scenario, tmp_path):
    import subprocess
    import sys

    from rovtrack.scenario import load_scenario
    from rovtrack.sim.engines import run_loop
    from rovtrack.store.storage import write_timeseries

    result = run_loop(load_scenario(write_scenario(SHORT)).build("ndo-stdsmc"))
    expected = result.to_frame()
    for suffix in ("parquet", "csv"):
        path = write_timeseries(tmp_path / f"ts.{suffix}", result)
        frame = pd.read_parquet(path) if suffix == "parquet" else pd.read_csv(path)
        assert list(frame.columns) == list(expected.columns)
        for name in expected.columns:
            assert frame[name].to_numpy().tolist() == expected[name].to_numpy().tolist(), name
    code = (
        "import sys, pathlib\n"
        "from rovtrack.scenario import load_scenario\n"
        "from rovtrack.sim.engines import run_loop\n"
        "from rovtrack.store.storage import write_timeseries\n"
        f"r = run_loop(load_scenario({str(write_scenario(SHORT))!r}).build(), 'python')\n"
        f"write_timeseries(pathlib.Path({str(tmp_path / 'x.parquet')!r}), r)\n"
        "print('pandas' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"  # the run path stays free of pandas' import cost


def _rovtrack(*args: str):
    import subprocess
    import sys

    return subprocess.run(
        [sys.executable, "-m", "rovtrack.cli", *args], capture_output=True, text=True
    )


def test_usage_errors_are_one_line_with_status_2():
    """click's usage errors (a bad value, a missing option, an unknown option or command) are
    one ``rovtrack: error:`` line naming the option, in a real process and at any width."""
    cases = {
        ("mc", "scenario-b", "--runs", "abc"): "'--runs'",
        ("tune", "scenario-b"): "'--controller'",
        ("reproduce", "--realistic-runs", "0"): "'--realistic-runs'",
        ("run", "scenario-b", "--no-such-option"): "--no-such-option",
        ("no-such-command",): "no-such-command",
        ("run",): "scenario",
    }
    for args, named in cases.items():
        done = _rovtrack(*args)
        lines = done.stderr.splitlines()
        assert done.returncode == 2, (args, done.stderr)
        assert len(lines) == 1 and lines[0].startswith("rovtrack: error: "), (args, lines)
        assert named in lines[0] and "--help" in lines[0], (args, lines)
        assert done.stdout == "", args


def test_usage_errors_are_one_line_in_the_test_runner_too():
    result = CliRunner().invoke(app, ["mc", "scenario-b", "--runs", "abc"])
    assert result.exit_code == 2
    assert result.output.strip().count("\n") == 0 and "rovtrack: error:" in result.output


def test_help_and_version_still_exit_0():
    for args in (("--help",), ("run", "--help"), ("--version",)):
        done = _rovtrack(*args)
        assert done.returncode == 0 and done.stderr == "", args
        assert done.stdout.strip(), args


def test_run_line_shows_roll_and_pitch_on_a_6dof_vehicle():
    """On a 6-DoF vehicle the summary also gives the roll and pitch RMSE (the pitch the paper's
    controllers leave to hydrostatics was only in metrics.json); 4-DoF lines are unchanged."""
    from rovtrack.commands.run import rmse_summary

    four = {"x": 0.1, "y": 0.2, "z": 0.3, "psi": 0.4}
    assert rmse_summary(four) == "RMSE x 0.10000 m, y 0.20000 m, z 0.30000 m, psi 0.40000 rad"
    six = {**four, "phi": 0.05, "theta": 0.3}
    assert rmse_summary(six).endswith("psi 0.40000 rad (phi 0.05000 rad, theta 0.30000 rad)")
