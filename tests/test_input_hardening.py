"""Issue 9, item 5: every bad input is exit status 2 and one line, never a traceback."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from rovtrack import budget
from rovtrack.cli import app
from rovtrack.errors import ScenarioError
from rovtrack.scenario import builtin_path, load_scenario
from rovtrack.scenario.schema import MAX_STEPS

B = builtin_path("scenario-b").read_text(encoding="utf-8")
SHORT_B = B.replace("duration = 160.0", "duration = 2.0")
VEHICLE = builtin_path("scenario-b").parents[2] / "vehicle" / "presets" / "haima.toml"


def one_line_error(result, *words: str) -> str:
    """The CLI failed with exit 2 and printed exactly one line (no traceback)."""
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    assert isinstance(result.exception, SystemExit), result.exception
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, lines
    assert lines[0].startswith("rovtrack: error: "), lines[0]
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


def write(tmp_path: Path, text: str | bytes, name: str = "s.toml") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


# (what, replace this, with that, words expected in the error line)
# fmt: off
CASES = [
    ("kind-array", 'kind = "paper-b"', 'kind = ["paper-b"]', "trajectory.kind", "a string"),
    ("kind-table", 'kind = "paper-b"', "kind = { a = 1 }", "trajectory.kind", "a string"),
    ("dist-kind-array", 'kind = "sinusoid"', "kind = [1]", "disturbance[0].kind", "a string"),
    ("ctrl-kind-table", 'kind = "ndo-stdsmc"', "kind = {}", "controller.kind", "a string"),
    ("duration-1e308", "duration = 2.0", "duration = 1e308", "at most", "steps"),
    ("dt-5e-324", "dt = 0.01 ", "dt = 5e-324", "at most", "steps"),
    ("steps-just-over", "duration = 2.0", f"duration = {(MAX_STEPS + 1) / 100}", "at most"),
    ("gain-400-digits", 'kind = "ndo-stdsmc"', 'kind = "ndo-stdsmc"\nrho2 = ' + "9" * 400,
     "controller.rho2", "400 characters"),
    ("gain-vector-400", 'kind = "ndo-stdsmc"', 'kind = "ndo-stdsmc"\nK = [1, 2, 3, ' + "9" * 400
     + "]", "controller.K"),
    ("param-400-digits", 'preset = "haima"', 'preset = "haima"\nm = ' + "9" * 400, "vehicle.m"),
    ("nested-500", "phase = [0.0, 0.0, 0.0, 0.0]", "phase = " + "[" * 500 + "]" * 500, "nested"),
    ("nested-40", "phase = [0.0, 0.0, 0.0, 0.0]", "phase = " + "[" * 40 + "]" * 40, "nested"),
    ("tables-40", 'preset = "haima"', 'preset = "haima"\n' + "[" + ".".join("t" * 40) + "]",
     "nested"),
    ("long-key", 'preset = "haima"', 'preset = "haima"\n' + "k" * 100_000 + " = 1",
     "unknown key", "characters"),
]
# fmt: on


@pytest.mark.parametrize(("old", "new", "words"), [(c[1], c[2], c[3:]) for c in CASES],
                         ids=[c[0] for c in CASES])  # fmt: skip
def test_bad_values_are_one_line(tmp_path, old, new, words):
    assert old in SHORT_B
    file = write(tmp_path, SHORT_B.replace(old, new, 1))
    with pytest.raises(ScenarioError):
        load_scenario(file)
    line = one_line_error(CliRunner().invoke(app, ["check", str(file)]), str(file), *words)
    assert len(line) < 400
    one_line_error(CliRunner().invoke(app, ["run", str(file), "--out", str(tmp_path / "o")]))
    assert not (tmp_path / "o").exists()


def test_non_utf8_scenario_and_vehicle_files(tmp_path):
    bad = write(tmp_path, b'name = "\xff\xfe"\n', "latin.toml")
    one_line_error(CliRunner().invoke(app, ["check", str(bad)]), "latin.toml", "UTF-8")
    vehicle = VEHICLE.read_bytes().replace(b'name = "', b'name = "\xe9', 1)
    write(tmp_path, vehicle, "rov.toml")
    file = write(tmp_path, SHORT_B.replace('preset = "haima"', 'file = "rov.toml"'))
    one_line_error(CliRunner().invoke(app, ["check", str(file)]), "rov.toml", "UTF-8")


@pytest.mark.parametrize("what", ["empty", "blank", "directory", "unreadable", "nul-name"])
def test_unusable_vehicle_file(tmp_path, monkeypatch, what):
    name = "rov.toml"
    if what == "empty":
        write(tmp_path, "", name)
    elif what == "blank":
        write(tmp_path, "\n  \n# a comment only\n", name)
    elif what == "directory":
        (tmp_path / name).mkdir()
    elif what == "unreadable":
        write(tmp_path, VEHICLE.read_text(), name)
        real_open = os.open

        def deny(path, *args, **kwargs):
            if str(path).endswith(name):
                raise PermissionError(13, "Permission denied", str(path))
            return real_open(path, *args, **kwargs)

        monkeypatch.setattr("os.open", deny)
    else:
        name = "a\\u0000b"  # TOML escape: a NUL in the file name
    file = write(tmp_path, SHORT_B.replace('preset = "haima"', f'file = "{name}"'))
    with pytest.raises(ScenarioError):
        load_scenario(file)
    one_line_error(CliRunner().invoke(app, ["check", str(file)]))


def test_scenario_argument_that_is_a_directory_or_empty(tmp_path):
    one_line_error(CliRunner().invoke(app, ["check", str(tmp_path)]), "directory")
    empty = write(tmp_path, "", "empty.toml")
    one_line_error(CliRunner().invoke(app, ["check", str(empty)]), "empty")


def test_scenario_argument_that_is_a_named_pipe_is_refused_at_once(tmp_path):
    """Opening a FIFO for reading waits for a writer: the file is refused before it is read."""
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    done = subprocess.run(
        [sys.executable, "-m", "rovtrack.cli", "check", str(fifo)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and "named pipe" in done.stderr, done.stderr
    with pytest.raises(ScenarioError, match="named pipe"):
        load_scenario(fifo)


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads any file")
def test_scenario_argument_unreadable(tmp_path):
    file = write(tmp_path, SHORT_B)
    file.chmod(0)
    one_line_error(CliRunner().invoke(app, ["check", str(file)]), "permission denied")


def _python_calls(fn) -> int:
    """How many Python-level function calls ``fn()`` makes: a measure of work that, unlike
    wall time, does not depend on the machine or its load."""
    calls = 0

    def count(frame, event, arg):
        nonlocal calls
        calls += event == "call"

    sys.setprofile(count)
    try:
        fn()
    finally:
        sys.setprofile(None)
    return calls


def test_an_overlong_name_is_refused_in_linear_time(tmp_path):
    """A name of 1 MB (it names output directories) is refused at once, exit 2, one short line,
    and the Python work does not grow with its length (its echo in the message is cut)."""

    def check(n: int):
        name = "n" * n
        file = write(tmp_path, SHORT_B.replace('name = "scenario-b"', f'name = "{name}"'))
        result = CliRunner().invoke(app, ["check", str(file)])
        assert result.exit_code == (0 if n <= 128 else 2), result.output[:300]
        line = (result.stdout if n <= 128 else result.stderr).strip()
        assert line.count("\n") == 0 and len(line) < 1000, line[:300]

    check(10)  # warm every cache first
    check(128)
    short = _python_calls(lambda: check(500_000))
    long = _python_calls(lambda: check(1_000_000))
    assert long < 1.2 * short + 1000, (short, long)


def test_check_reports_steps_and_memory(tmp_path):
    file = write(tmp_path, SHORT_B)
    result = CliRunner().invoke(app, ["check", str(file)])
    assert result.exit_code == 0, result.output
    assert "200 steps" in result.stdout and "time series" in result.stdout


def test_check_and_run_refuse_what_cannot_fit(tmp_path, monkeypatch):
    monkeypatch.setattr(budget, "available_memory", lambda: 2 * 2**30)
    file = write(tmp_path, SHORT_B.replace("duration = 2.0", "duration = 100000.0"))
    line = one_line_error(CliRunner().invoke(app, ["check", str(file)]), "10000000 steps")
    assert "GiB" in line and "reduce duration or increase dt" in line

    def never(*args, **kwargs):
        raise AssertionError("the simulation must not start")

    monkeypatch.setattr("rovtrack.runs.run_scenario", never)
    result = CliRunner().invoke(app, ["run", str(file), "--out", str(tmp_path / "o")])
    one_line_error(result, "reduce duration")
    assert not (tmp_path / "o").exists()


def test_budget_numbers():
    sc = load_scenario("scenario-b")
    b = budget.run_budget(sc)
    assert b.steps == 16000
    assert b.timeseries_bytes == 16000 * budget.timeseries_row_bytes(8)
    with pytest.raises(ScenarioError, match="reduce duration"):
        budget.check_run_budget(sc, available=1000)
    assert budget.check_run_budget(sc, available=2**40) == b


@pytest.mark.parametrize(
    "args",
    [
        ["run", "scenario-b", "--controller", "a-controller-with-a-long-name"],
        ["run", "scenario-b", "--engine", "an-engine-with-a-long-name"],
        ["run", "scenario-b", "--format", "a-format-with-a-long-name"],
    ],
)
def test_choice_errors_do_not_wrap_on_narrow_terminals(args):
    env = {**os.environ, "COLUMNS": "40", "TERM": "xterm"}
    proc = subprocess.run(
        [sys.executable, "-m", "rovtrack.cli", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "expected one of" in lines[0], lines


LONG = "n" * 5000  # longer than any file name the system accepts


@pytest.mark.parametrize(
    "args",
    [
        ["check", LONG],
        ["run", "SHORT", "--out", LONG],
        ["plot", LONG],
        ["mc", "SHORT", "--runs", "2", "--seed", "1", "--out", LONG],
    ],
    ids=["check", "run-out", "plot", "mc-out"],
)
def test_paths_the_system_rejects_are_one_line(tmp_path, args):
    short = write(tmp_path, SHORT_B)
    args = [str(short) if a == "SHORT" else a for a in args]
    proc = subprocess.run(
        [sys.executable, "-m", "rovtrack.cli", *args],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("rovtrack: error: "), lines
