"""Scenario files refuse what they used to accept or crash on (issue "Nothing lost, nothing
mixed, no traceback"): each case is one ``rovtrack: error:`` line with exit 2 from ``check``
and from ``run`` (one validation path), naming the key the file wrote."""

from __future__ import annotations

import shutil
import time
from importlib import resources

from typer.testing import CliRunner

from rovtrack.cli import app

PRESETS = resources.files("rovtrack.vehicle.presets")

BASE = """
name = "{name}"
duration = 1.0
dt = 0.01
{vehicle}
[trajectory]
kind = "paper-b"
{rest}
"""


def scenario(tmp_path, name="strict", vehicle="", rest="", file="s.toml"):
    path = tmp_path / file
    path.write_text(BASE.format(name=name, vehicle=vehicle, rest=rest), encoding="utf-8")
    return path


def refused_by_check_and_run(path, key: str, *words: str) -> None:
    for args in (("check", str(path)), ("run", str(path), "--out", str(path.parent / "out"))):
        done = CliRunner().invoke(app, list(args))
        lines = done.stderr.strip().splitlines()
        assert done.exit_code == 2, (args, done.stderr[-2000:])
        assert len(lines) == 1 and lines[0].startswith("rovtrack: error: "), (args, lines)
        assert f": {key}: " in lines[0], (key, lines[0][:300])
        for word in words:
            assert word in lines[0], (word, lines[0][:300])
        assert "(" not in key or "tuple" not in lines[0]
    assert not (path.parent / "out").exists()


def test_an_overlong_name_is_refused_at_once(tmp_path):
    path = scenario(tmp_path, name="a" * 1_000_000)
    started = time.monotonic()
    refused_by_check_and_run(path, "name", "at most 128 characters")
    assert time.monotonic() - started < 120  # it used to spin for minutes


def test_preset_and_file_together_are_refused(tmp_path):
    shutil.copy(PRESETS / "haima.toml", tmp_path / "rov.toml")
    path = scenario(tmp_path, vehicle='[vehicle]\npreset = "haima"\nfile = "rov.toml"')
    refused_by_check_and_run(path, "vehicle", "not both")


def test_restoring_on_a_6dof_vehicle_is_refused(tmp_path):
    path = scenario(tmp_path, vehicle='[vehicle]\npreset = "rexrov"\nrestoring = "fossen"')
    refused_by_check_and_run(path, "vehicle.restoring", "4-DoF model only")


def test_a_6dof_force_vector_of_the_wrong_length_says_what_6dof_takes(tmp_path):
    path = scenario(
        tmp_path,
        vehicle='[vehicle]\npreset = "rexrov"',
        rest='[[disturbance]]\nkind = "constant"\nvalue = [1.0, 2.0, 3.0, 4.0, 5.0]',
    )
    refused_by_check_and_run(path, "disturbance[0].value", "6-DoF vehicle", "or 6")


def test_a_6dof_override_is_refused_under_the_key_the_file_wrote(tmp_path):
    path = scenario(tmp_path, vehicle='[vehicle]\npreset = "rexrov"\nKp = 5.0')
    refused_by_check_and_run(path, "vehicle.Kp", "damping derivative <= 0", "5.0")


def test_an_empty_open_loop_tau_is_refused(tmp_path):
    path = scenario(tmp_path, rest='[controller]\nkind = "open-loop"\ntau = []')
    refused_by_check_and_run(path, "controller", "tau: expected at least one value")


def test_a_fault_after_the_run_is_refused(tmp_path):
    path = scenario(tmp_path, rest='[[fault]]\nthruster = 1\nkind = "dead"\ntime = 5.0')
    refused_by_check_and_run(path, "fault[0].time", "within the run")


def test_monte_carlo_draws_respect_the_scenarios_bounds(tmp_path):
    late = scenario(
        tmp_path,
        rest='[[fault]]\nthruster = 1\nkind = "dead"\ntime = 0.5\n'
        "[uncertainty.fault]\ntime = [0.1, 3.0]",
        file="late.toml",
    )
    refused_by_check_and_run(late, "uncertainty.fault.time", "within the run")
    fast = scenario(
        tmp_path,
        rest='[current]\nkind = "constant"\nspeed = 0.5\n'
        "[uncertainty.current]\nspeed = [0.0, 50.0]",
        file="fast.toml",
    )
    refused_by_check_and_run(fast, "uncertainty.current", "<= 20 m/s")


def test_redistributed_allocation_on_too_many_thrusters_is_refused_at_load(tmp_path):
    text = (PRESETS / "rexrov.toml").read_text(encoding="utf-8")
    head, *thrusters = text.split("[[thrusters]]")
    while len(thrusters) < 13:
        thrusters.append(thrusters[len(thrusters) % 8])
    (tmp_path / "rov13.toml").write_text(
        head + "".join("[[thrusters]]" + t for t in thrusters), encoding="utf-8"
    )
    path = scenario(
        tmp_path,
        vehicle='[vehicle]\nfile = "rov13.toml"',
        rest='[allocation]\nkind = "redistributed"',
    )
    refused_by_check_and_run(path, "allocation.kind", "at most 12 thrusters")


def test_a_pid_bandwidth_whose_gains_overflow_is_refused(tmp_path):
    path = scenario(tmp_path, rest='[controller]\nkind = "pid"\nbandwidth = 1e300')
    refused_by_check_and_run(path, "controller.bandwidth", "less than or equal to 1000")
