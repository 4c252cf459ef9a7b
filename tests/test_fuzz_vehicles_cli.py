"""Fuzz targets beyond scenario files: mutated vehicle files, and the command line's options.

- Hypothesis mutates the shipped vehicle files (keys deleted, values replaced by hostile ones,
  vectors lengthened or cut, matrices nested, unknown keys) and checks that
  ``load_vehicle_file`` either gives a vehicle whose mass matrix is positive definite and whose
  thrust configuration is finite, or raises :class:`ScenarioError` in one line; and that
  ``rovtrack vehicle FILE`` exits 0 or 2 with one line.
- It draws command lines (a command, a positional argument that names nothing, options with
  hostile values) and checks that every one ends with exit 0 or 2 and, when it fails, exactly one
  ``rovtrack: error:`` line: never a traceback, whatever the option and its value.
"""

from __future__ import annotations

import json
import sys
import tempfile
from importlib import resources
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from fuzz_toml import NUMBERS, VALUES, nested, paths, to_toml
from rovtrack.cli import app
from rovtrack.errors import ScenarioError
from rovtrack.vehicle import build_model
from rovtrack.vehicle.loader import load_vehicle_file

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

PRESETS = resources.files("rovtrack.vehicle.presets")
PARSED = {
    entry.name: tomllib.loads(entry.read_text(encoding="utf-8"))
    for entry in PRESETS.iterdir()
    if entry.name.endswith(".toml")
}
WORKDIR = Path(tempfile.mkdtemp(prefix="rovtrack-fuzz-vehicles-"))


@st.composite
def mutated_vehicle(draw) -> str:
    """The text of a mutated shipped vehicle file."""
    data = json.loads(json.dumps(PARSED[draw(st.sampled_from(sorted(PARSED)))]))
    for _ in range(draw(st.integers(1, 3))):
        where = paths(data)
        path = draw(st.sampled_from(where))
        parent = data
        for part in path[:-1]:
            parent = parent[part]
        last = path[-1]
        action = draw(st.sampled_from(["delete", "replace", "replace", "lengthen", "shorten",
                                        "nest", "unknown", "deep"]))  # fmt: skip
        if action == "delete":
            del parent[last]
        elif action == "replace":
            parent[last] = draw(VALUES)
        elif action in ("lengthen", "shorten") and isinstance(parent[last], list):
            values = parent[last]
            parent[last] = (
                values + draw(st.lists(NUMBERS, min_size=1, max_size=3))
                if action == "lengthen"
                else values[: draw(st.integers(0, max(len(values) - 1, 0)))]
            )
        elif action == "nest":
            parent[last] = [parent[last]]
        elif action == "deep":
            parent[last] = nested(draw(st.sampled_from([3, 33])))
        elif action == "unknown" and isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=10))] = draw(VALUES)
    return to_toml(data)


def _one_error_line(result) -> None:
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    assert "Traceback" not in result.output
    if result.exit_code != 0:
        lines = [line for line in result.stderr.splitlines() if line.strip()]
        assert len(lines) == 1 and lines[0].startswith("rovtrack: "), lines


@settings(
    max_examples=300,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    derandomize=True,
)
@given(mutated_vehicle())
def test_mutated_vehicle_files_load_cleanly_or_fail_cleanly(text):
    path = WORKDIR / "vehicle.toml"
    path.write_text(text, encoding="utf-8")
    try:
        vehicle = load_vehicle_file(path)
    except ScenarioError as exc:
        assert str(exc) and "\n" not in str(exc), str(exc)
    else:  # what loads is a plant the laws can integrate
        model = build_model(vehicle.params)
        assert np.linalg.eigvalsh(np.atleast_2d(model.mass_matrix)).min() > 0
        for thruster in vehicle.thrusters:
            assert np.isfinite(thruster.direction).all()
            assert abs(np.linalg.norm(thruster.direction) - 1.0) < 1e-9
    result = CliRunner().invoke(app, ["vehicle", str(path)])
    assert result.exit_code in (0, 2), (result.exit_code, result.output)
    _one_error_line(result)


#: Commands that take a scenario or a run directory first; the positional given names nothing,
#: so that no drawn command line runs a simulation.
COMMANDS = {
    "run": ("--out", "--controller", "--engine", "--format", "--mc-seed", "--mc-index"),
    "check": (),
    "vehicle": ("--json",),
    "mc": ("--runs", "--seed", "--out", "--controllers", "--chunk-size", "--engine",
           "--workers", "--scheduler", "--resume"),
    "tune": ("--controller", "--trials", "--plants", "--seed", "--held-out", "--batch",
             "--sampler", "--out", "--resume", "--workers", "--scheduler"),
    "benchmark": ("--trials", "--plants", "--held-out", "--seed", "--out", "--resume"),
    "plot": ("--out", "--vector"),
    "compare": ("--out", "--label", "--vector"),
    "report": (),
}  # fmt: skip
HOSTILE = st.sampled_from(
    ["abc", "-1", "0", "1", "1e400", "", "nan", "inf", "-0", "99999999999999999999",
     "tcp://", "local", "dsmc,nope", "é∂ß", "\x7f", "x" * 300, "--", "-x"]
)  # fmt: skip
NOTHING = st.sampled_from(["/no/such/scenario.toml", "no-such-builtin", "", "x" * 5000, "./", "-"])


@st.composite
def command_line(draw) -> list[str]:
    command = draw(st.sampled_from(sorted(COMMANDS)))
    args = [command, draw(NOTHING)]
    for option in draw(st.lists(st.sampled_from(COMMANDS[command] or ("--bogus",)), max_size=4)):
        args.append(option)
        if option not in ("--resume", "--json") and draw(st.booleans() | st.just(True)):
            args.append(draw(HOSTILE))
    return args


@settings(max_examples=150, deadline=None, derandomize=True)
@given(command_line())
def test_any_command_line_ends_in_exit_0_or_2_with_one_line(args):
    result = CliRunner().invoke(app, args)
    assert result.exit_code in (0, 2), (args, result.exit_code, result.output[-500:])
    _one_error_line(result)
