"""The study store gets the campaign's guarantees (issue: "Nothing lost, nothing mixed"): a
fingerprint of the vehicle and every file read, checked on --resume; a damaged, empty or
foreign study.db refused (exit 2, the path named) and never overwritten; one writer at a
time; bad options one line; the command line never a traceback."""

from __future__ import annotations

import os
import shutil
import sqlite3
import subprocess
import sys
import time
from importlib import resources

import pytest
from typer.testing import CliRunner

from oracle import toy_objective as toy
from rovtrack.cli import app
from rovtrack.scenario import load_scenario
from rovtrack.tuning.store import StudyLock, StudyStoreError
from rovtrack.tuning.study import TuningError, TuningPlan, run_tuning

PRESET = resources.files("rovtrack.vehicle.presets") / "haima.toml"
SCENARIO = """
name = "study-store"
duration = 0.5
dt = 0.01
seed = 3
[vehicle]
file = "rov.toml"
[initial]
eta = [0.0, 1.0, 9.0, 0.0]
[trajectory]
kind = "paper-b"
[controller]
kind = "pid"
"""


@pytest.fixture
def files(tmp_path):
    shutil.copy(PRESET, tmp_path / "rov.toml")
    (tmp_path / "s.toml").write_text(SCENARIO, encoding="utf-8")
    return tmp_path / "s.toml"


def plan_of(path, trials=3):
    return TuningPlan(load_scenario(path), "pid", trials, plants=2, seed=1, held_out=0)


def tune(plan, out, resume=False):
    return run_tuning(plan, out, resume=resume, objective_function=toy)


@pytest.fixture
def study(files, tmp_path):
    out = tmp_path / "study"
    tune(plan_of(files), out)
    return files, out


def test_resume_after_the_vehicle_file_changed_is_refused_naming_it(study):
    files, out = study
    rov = files.parent / "rov.toml"
    rov.write_text(rov.read_text().replace("value = 4500.0", "value = 9000.0"), encoding="utf-8")
    with pytest.raises(TuningError, match=r"cannot resume.*files\.vehicle.*vehicle\.parameters\.m"):
        tune(plan_of(files, trials=5), out, resume=True)


def test_a_comment_in_the_vehicle_file_counts_too(study):
    files, out = study
    rov = files.parent / "rov.toml"
    rov.write_text("# edited\n" + rov.read_text(), encoding="utf-8")
    with pytest.raises(TuningError, match=r"files\.vehicle"):
        tune(plan_of(files, trials=5), out, resume=True)


def test_an_unchanged_study_resumes(study):
    files, out = study
    done = tune(plan_of(files, trials=5), out, resume=True)
    assert done.trials == 5


def _truncate(db):
    data = db.read_bytes()
    db.write_bytes(data[:-1] if len(data) % 4096 else data[: len(data) // 2])


def _random(db):
    db.write_bytes(os.urandom(8192))


def _drop_table(db):
    with sqlite3.connect(db) as c:
        c.execute("DROP TABLE trial_values")


def _empty(db):
    db.write_bytes(b"")


def _foreign(db):
    db.unlink()
    with sqlite3.connect(db) as c:
        c.execute("CREATE TABLE notes (text TEXT)")


def _other_study(db):
    with sqlite3.connect(db) as c:
        c.execute("UPDATE studies SET study_name = 'someone-else'")


@pytest.mark.parametrize(
    "damage, words",
    [
        (_truncate, "damaged"),
        (_random, "not an SQLite database"),
        (_drop_table, "trial_values"),
        (_empty, "empty file"),
        (_foreign, "not an Optuna study"),
        (_other_study, "holds no rovtrack study"),
    ],
    ids=["truncated", "random-bytes", "dropped-table", "empty", "foreign", "other-study"],
)
def test_a_damaged_or_foreign_database_is_refused_and_left_alone(study, damage, words):
    files, out = study
    db = out / "study.db"
    damage(db)
    before = db.read_bytes()
    for resume in (True, False):
        with pytest.raises(StudyStoreError, match=words) as info:
            tune(plan_of(files, trials=5), out, resume=resume)
        assert str(db) in str(info.value)
    assert db.read_bytes() == before  # never overwritten
    result = CliRunner().invoke(
        app,
        [
            "tune",
            str(files),
            "--controller",
            "pid",
            "--trials",
            "5",
            "--plants",
            "2",
            "--held-out",
            "0",
            "--out",
            str(out),
            "--resume",
        ],
    )
    assert result.exit_code == 2, result.output
    lines = [ln for ln in result.stderr.splitlines() if ln.startswith("rovtrack:")]
    assert len(lines) == 1 and "Traceback" not in result.output and words in lines[0], lines


def test_a_second_writer_is_refused_at_once_naming_the_first(study):
    files, out = study
    holder = subprocess.Popen(
        [sys.executable, "-c",
         "import sys, time; from rovtrack.tuning.store import StudyLock\n"
         f"with StudyLock({str(out)!r}):\n    print('held', flush=True); time.sleep(60)"],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert holder.stdout.readline().strip() == "held"
        started = time.monotonic()
        with pytest.raises(StudyStoreError, match=rf"being written by process {holder.pid}"):
            tune(plan_of(files, trials=5), out, resume=True)
        assert time.monotonic() - started < 30
    finally:
        holder.kill()
        holder.wait()
    assert tune(plan_of(files, trials=5), out, resume=True).trials == 5  # the lock died with it


def test_the_lock_is_released_however_the_holder_ends(tmp_path):
    with StudyLock(tmp_path):
        pass
    with StudyLock(tmp_path):  # taken again at once
        pass


@pytest.mark.parametrize(
    "args, words",
    [
        (["--seed", "-1"], "--seed"),
        (["--plants", "2000000000"], "--plants"),
    ],
    ids=["negative-seed", "huge-plants"],
)
def test_bad_options_are_one_line_and_leave_nothing(files, tmp_path, args, words):
    out = tmp_path / "never"
    result = CliRunner().invoke(
        app,
        [
            "tune",
            str(files),
            "--controller",
            "pid",
            "--trials",
            "2",
            "--held-out",
            "0",
            "--out",
            str(out),
            *args,
        ],
    )
    assert result.exit_code == 2, result.output
    lines = [ln for ln in result.stderr.splitlines() if ln.strip() and "━" not in ln]
    assert len(lines) == 1 and lines[0].startswith("rovtrack: error: ") and words in lines[0]
    assert not out.exists()


def test_an_out_that_is_a_file_is_a_one_line_error(files, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(TuningError, match="not a directory"):
        tune(plan_of(files), blocker)
    result = CliRunner().invoke(
        app,
        [
            "tune",
            str(files),
            "--controller",
            "pid",
            "--trials",
            "2",
            "--plants",
            "2",
            "--held-out",
            "0",
            "--out",
            str(blocker),
        ],
    )
    assert result.exit_code == 2, result.output
    assert blocker.read_text() == "x"


def test_a_study_that_cannot_be_written_is_one_line_and_keeps_its_trials(study, monkeypatch):
    """A full disk while a trial is told: a StudyStoreError naming study.db (the CLI's one line,
    exit 2), not SQLAlchemy's traceback; the trials told before it are kept."""
    import optuna
    import sqlalchemy.exc

    files, out = study

    def full(self, *args, **kwargs):
        raise sqlalchemy.exc.OperationalError(
            "INSERT INTO trial_values", {}, sqlite3.OperationalError("database or disk is full")
        )

    monkeypatch.setattr(optuna.study.Study, "tell", full)
    with pytest.raises(StudyStoreError, match=r"study\.db: the study could not be written") as e:
        tune(plan_of(files, trials=5), out, resume=True)
    assert "disk is full" in str(e.value)
    monkeypatch.undo()
    with sqlite3.connect(f"file:{out / 'study.db'}?mode=ro", uri=True) as c:
        (complete,) = c.execute("SELECT COUNT(*) FROM trials WHERE state = 'COMPLETE'").fetchone()
    assert complete == 3  # the study's first three trials
