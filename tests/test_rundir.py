"""Issue 9, item 3: a run directory is one whole run; ``--out`` problems are found first."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from rovtrack.cli import app
from rovtrack.scenario import builtin_path
from rovtrack.store import rundir
from rovtrack.store.rundir import OutputError, StagedDirectory

SHORT = (
    builtin_path("scenario-b")
    .read_text(encoding="utf-8")
    .replace("duration = 160.0", "duration = 1.0")
)


def scenario(tmp_path: Path, name: str, duration: float) -> Path:
    path = tmp_path / f"{name}.toml"
    text = SHORT.replace('name = "scenario-b"', f'name = "{name}"')
    path.write_text(text.replace("duration = 1.0", f"duration = {duration}"), encoding="utf-8")
    return path


def hidden(parent: Path) -> list[str]:
    return sorted(p.name for p in parent.iterdir() if p.name.startswith("."))


def assert_one_run(run: Path, steps: dict[str, int] | None = None) -> str:
    """``run`` holds the four files of exactly one run; returns that run's scenario name."""
    files = sorted(p.name for p in run.iterdir())
    assert files in (
        ["metrics.json", "run.json", "scenario.toml", "timeseries.parquet"],
        ["metrics.json", "run.json", "scenario.toml", "timeseries.csv"],
    ), files
    info = json.loads((run / "run.json").read_text())
    metrics = json.loads((run / "metrics.json").read_text())
    ts = run / files[3]
    rows = len(pd.read_parquet(ts) if ts.suffix == ".parquet" else pd.read_csv(ts))
    assert metrics["steps"] == rows  # the time series and the metrics of one run
    assert f'name = "{info["scenario"]}"' in (run / "scenario.toml").read_text()
    if steps is not None:  # and run.json of that same run
        assert rows == steps[info["scenario"]], (info["scenario"], rows)
    return info["scenario"]


def invoke(*args: str):
    return CliRunner().invoke(app, list(args))


def test_a_new_run_replaces_the_whole_directory(tmp_path):
    out = tmp_path / "results" / "run"
    r = invoke("run", str(scenario(tmp_path, "first", 0.5)), "--out", str(out), "--format", "csv")
    assert r.exit_code == 0, r.output
    (out / "figures").mkdir()  # what `rovtrack plot` adds: replaced too
    r = invoke("run", str(scenario(tmp_path, "second", 0.3)), "--out", str(out))
    assert r.exit_code == 0, r.output
    assert assert_one_run(out) == "second"
    assert not (out / "timeseries.csv").exists() and not (out / "figures").exists()
    assert hidden(out.parent) == []


@pytest.mark.parametrize("case", ["file", "under-a-file", "not-writable", "foreign-directory"])
def test_out_problems_are_found_before_the_simulation(tmp_path, monkeypatch, case):
    def never(*args, **kwargs):
        raise AssertionError("the simulation must not start")

    monkeypatch.setattr("rovtrack.runs.run_scenario", never)
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    out = {"file": blocker, "under-a-file": blocker / "x" / "y"}.get(case, tmp_path / "o")
    if case == "not-writable":
        monkeypatch.setattr(rundir.os, "access", lambda *a, **k: False)
    if case == "foreign-directory":
        out.mkdir()
        (out / "thesis.tex").write_text("precious")
    r = invoke("run", str(scenario(tmp_path, "s", 0.5)), "--out", str(out))
    assert r.exit_code == 2, r.output
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"rovtrack: error: {out}: "), lines
    assert blocker.read_text() == "x"
    if case == "foreign-directory":
        assert (out / "thesis.tex").read_text() == "precious"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_read_only_parent(tmp_path):
    parent = tmp_path / "ro"
    parent.mkdir()
    parent.chmod(0o555)
    r = invoke("run", str(scenario(tmp_path, "s", 0.5)), "--out", str(parent / "o"))
    assert r.exit_code == 2 and "not writable" in r.stderr


def test_reproduce_checks_out_before_simulating(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    for out in (blocker, blocker / "sub"):
        r = invoke("reproduce", "--out", str(out), "--no-report")
        assert r.exit_code == 2, r.output
        assert len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_a_failed_run_leaves_the_old_one_and_no_temporary(tmp_path, monkeypatch):
    out = tmp_path / "run"
    assert invoke("run", str(scenario(tmp_path, "old", 0.5)), "--out", str(out)).exit_code == 0

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr("rovtrack.runs.write_timeseries", broken)
    r = invoke("run", str(scenario(tmp_path, "new", 0.3)), "--out", str(out))
    assert r.exit_code == 1
    lines = r.stderr.strip().splitlines()  # a full disk: one line naming the directory
    assert len(lines) == 1 and lines[0].startswith("rovtrack: error: "), r.stderr
    assert str(out) in lines[0] and "No space left on device" in lines[0], lines
    assert assert_one_run(out) == "old"
    assert hidden(tmp_path) == []


def test_stale_temporaries_of_dead_processes_are_removed(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    pid = int(dead.stdout)
    stale = tmp_path / f".run.tmp-{pid}-0badcafe"
    stale.mkdir()
    (stale / "timeseries.parquet").write_bytes(b"half")
    old_aside = tmp_path / f".other.old-{pid}-12345678"
    old_aside.mkdir()
    with StagedDirectory(tmp_path / "live") as live:  # alive and locked: kept
        assert live.path.exists()
        r = invoke("run", str(scenario(tmp_path, "s", 0.3)), "--out", str(tmp_path / "run"))
        assert r.exit_code == 0, r.output
        assert not stale.exists() and not old_aside.exists()
        assert live.path.exists()
    assert hidden(tmp_path) == []


def test_concurrent_commits_never_mix(tmp_path):
    target = tmp_path / "run"
    errors: list[BaseException] = []

    def writer(tag: str) -> None:
        try:
            for _ in range(20):
                with StagedDirectory(target) as stage:
                    for name in rundir.RUN_FILES[:4]:
                        (stage.path / name).write_text(tag)
                    stage.commit()
        except BaseException as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=writer, args=(t,)) for t in "ab"]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    contents = {p.read_text() for p in target.iterdir()}
    assert len(contents) == 1
    assert hidden(tmp_path) == []


def test_staged_directory_without_commit_removes_itself(tmp_path):
    with pytest.raises(KeyboardInterrupt), StagedDirectory(tmp_path / "x") as stage:
        (stage.path / "metrics.json").write_text("{}")
        raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "f").write_text("x")
    with pytest.raises(OutputError, match="not a directory"), StagedDirectory(tmp_path / "f"):
        pass


def test_kill_9_while_replacing_never_leaves_a_mix(tmp_path):
    """SIGKILL a `rovtrack run` replacing another at random times: one run, never a mix."""
    out = tmp_path / "run"
    cli = [sys.executable, "-m", "rovtrack.cli", "run"]
    subprocess.run([*cli, str(scenario(tmp_path, "old", 0.5)), "--out", str(out)], check=True,
                   capture_output=True)  # fmt: skip
    new = scenario(tmp_path, "new", 2.0)
    rng = random.Random(9)
    for delay in [rng.uniform(0.2, 2.5) for _ in range(5)]:
        proc = subprocess.Popen([*cli, str(new), "--out", str(out), "--engine", "python"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
        time.sleep(delay)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        assert assert_one_run(out, {"old": 50, "new": 200}) in ("old", "new")
    subprocess.run([*cli, str(new), "--out", str(out)], check=True, capture_output=True)
    assert assert_one_run(out) == "new"
    assert hidden(tmp_path) == []


# -- rovtrack plot on damaged run directories --------------------------------------------------
@pytest.fixture(scope="module")
def good_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("good")
    out = root / "run"
    r = invoke("run", str(scenario(root, "s", 0.5)), "--out", str(out))
    assert r.exit_code == 0, r.output
    return out


def _damage(run: Path, how: str) -> None:
    if how == "no-run-json":
        (run / "run.json").unlink()
    elif how == "truncated-run-json":
        (run / "run.json").write_text('{"scenario": "s", "meta": {')
    elif how == "run-json-list":
        (run / "run.json").write_text("[1, 2]")
    elif how == "binary-run-json":
        (run / "run.json").write_bytes(b"\xff\xfe\x00")
    elif how == "no-metrics":
        (run / "metrics.json").unlink()
    elif how == "truncated-metrics":
        (run / "metrics.json").write_text('{"rmse": ')
    elif how == "no-timeseries":
        (run / "timeseries.parquet").unlink()
    elif how == "truncated-timeseries":
        data = (run / "timeseries.parquet").read_bytes()
        (run / "timeseries.parquet").write_bytes(data[: len(data) // 2])
    elif how == "garbage-timeseries":
        (run / "timeseries.parquet").write_bytes(os.urandom(5000))
    elif how == "foreign-timeseries":
        pd.DataFrame({"a": [1.0]}).to_parquet(run / "timeseries.parquet")
    elif how == "mixed":
        metrics = json.loads((run / "metrics.json").read_text())
        metrics["steps"] = 12345
        (run / "metrics.json").write_text(json.dumps(metrics))
    elif how == "empty-dir":
        for p in run.iterdir():
            p.unlink()


DAMAGE = ["no-run-json", "truncated-run-json", "run-json-list", "binary-run-json", "no-metrics",
          "truncated-metrics", "no-timeseries", "truncated-timeseries", "garbage-timeseries",
          "foreign-timeseries", "mixed", "empty-dir"]  # fmt: skip


@pytest.mark.parametrize("how", DAMAGE)
def test_plot_on_a_damaged_run_is_one_line(good_run, tmp_path, how):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(good_run, run)
    _damage(run, how)
    r = invoke("plot", str(run), "--out", str(tmp_path / "fig"))
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output and isinstance(r.exception, SystemExit)
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith(f"rovtrack: error: {run}"), lines


def test_plot_on_a_file_is_one_line(tmp_path):
    f = tmp_path / "f"
    f.write_text("x")
    r = invoke("plot", str(f))
    assert r.exit_code == 2 and len(r.stderr.strip().splitlines()) == 1


def test_no_scenario_name_points_outside_the_results_directory(tmp_path, monkeypatch):
    """``name = "../ESCAPED"`` (and separators, dots, control characters) cannot steer the
    default output directory out of ``results/``; ordinary names are kept as they are."""
    from rovtrack.store.names import path_component

    assert path_component("scenario-b") == "scenario-b"
    assert path_component("ndo-stdsmc") == "ndo-stdsmc"
    for name in ("../ESCAPED", "..", "/abs/path", "a\\..\\b", ".hidden", "a\nb", "", "  "):
        safe = path_component(name)
        assert safe and "/" not in safe and "\\" not in safe and not safe.startswith(".")
        assert safe.isprintable()
    text = builtin_path("scenario-a").read_text(encoding="utf-8")
    lines = {line.split("=")[0].strip(): line for line in text.splitlines() if "=" in line}
    text = text.replace(lines["name"], 'name = "../ESCAPED"')
    (tmp_path / "evil.toml").write_text(
        text.replace(lines["duration"], "duration = 1.0"), encoding="utf-8"
    )
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    result = CliRunner().invoke(app, ["run", str(tmp_path / "evil.toml")])
    assert result.exit_code == 0, result.output
    written = [p for p in work.rglob("metrics.json")]
    assert len(written) == 1 and written[0].resolve().is_relative_to((work / "results").resolve())
    assert not (tmp_path / "ESCAPED").exists() and not (work / "ESCAPED").exists()


VEHICLE_SCENARIO = """
name = "on-my-vehicle"
duration = 0.5
dt = 0.01
# the vehicle comes from a file beside this one
{vehicle}
[initial]
eta = [0.0, 1.0, 9.0, 0.0]
[trajectory]
kind = "paper-b"
[controller]
kind = "stdsmc"
"""


@pytest.mark.parametrize(
    "vehicle",
    ['[vehicle]\nfile = "rov.toml"  # my ROV', "vehicle = { file = 'rov.toml' }"],
    ids=["table", "inline"],
)
def test_a_run_directory_runs_again_from_itself(tmp_path, vehicle):
    """A run on a vehicle file keeps that file (byte for byte) in DIR/files, its scenario.toml
    points at the copy, run.json holds the resolved vehicle and every file's SHA-256; with the
    original files gone and DIR moved, ``rovtrack run DIR/scenario.toml`` gives the same run."""
    import hashlib
    import shutil

    from rovtrack.validation import tomllib  # tomli on Python 3.10

    preset = builtin_path("scenario-b").parents[2] / "vehicle" / "presets" / "haima.toml"
    src = tmp_path / "src"
    src.mkdir()
    shutil.copy(preset, src / "rov.toml")
    (src / "s.toml").write_text(VEHICLE_SCENARIO.format(vehicle=vehicle), encoding="utf-8")
    first = tmp_path / "first"
    assert invoke("run", str(src / "s.toml"), "--out", str(first)).exit_code == 0
    kept = first / "files" / "rov.toml"
    assert kept.read_bytes() == preset.read_bytes()
    copy = tomllib.loads((first / "scenario.toml").read_text(encoding="utf-8"))
    assert copy["vehicle"] == {"file": "files/rov.toml"}
    assert "# the vehicle comes from a file" in (first / "scenario.toml").read_text()
    run = json.loads((first / "run.json").read_text())
    assert run["self_contained"] is True
    assert run["files"]["vehicle"]["sha256"] == hashlib.sha256(preset.read_bytes()).hexdigest()
    assert run["files"]["vehicle"]["kept"] == "files/rov.toml"
    assert run["vehicle"]["parameters"]["m"] > 0 and len(run["vehicle"]["thrusters"]) > 0
    shutil.rmtree(src)
    moved = tmp_path / "elsewhere" / "moved"
    moved.parent.mkdir()
    shutil.move(first, moved)
    again = tmp_path / "again"
    assert invoke("run", str(moved / "scenario.toml"), "--out", str(again)).exit_code == 0
    assert json.loads((again / "metrics.json").read_text()) == json.loads(
        (moved / "metrics.json").read_text()
    )
