"""Issue 9, item 6: mutated built-in scenario files give a clean ScenarioError or a valid scenario.

Hypothesis mutates the parsed built-in files (delete keys, change types, huge / tiny / non-finite
numbers, wrong lengths, nested arrays, unicode, unknown keys) and their text (truncation, stray
bytes), and checks that ``load_scenario`` either succeeds (and the scenario's run budget and
closed loop can be computed) or raises :class:`ScenarioError`, and that ``rovtrack check`` exits
0 or 2 with one line. The whole file takes well under 30 s.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from fuzz_toml import NUMBERS, SCALARS, VALUES, nested, paths, to_toml
from rovtrack.budget import check_run_budget
from rovtrack.cli import app
from rovtrack.errors import ScenarioError, SimulationDiverged
from rovtrack.metrics import compute_metrics, non_finite_metric
from rovtrack.scenario import builtin_path, builtin_scenarios, load_scenario
from rovtrack.sim.engines import run_loop

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

BUILTINS = {name: builtin_path(name).read_text(encoding="utf-8") for name in builtin_scenarios()}
PARSED = {name: tomllib.loads(text) for name, text in BUILTINS.items()}
WORKDIR = Path(tempfile.mkdtemp(prefix="rovtrack-fuzz-"))


@st.composite
def mutated(draw) -> str:
    """The text of a mutated built-in scenario file."""
    name = draw(st.sampled_from(sorted(PARSED)))
    data = json.loads(json.dumps(PARSED[name]))  # deep copy
    for _ in range(draw(st.integers(1, 4))):
        where = paths(data)
        path = draw(st.sampled_from(where)) if where else ()
        parent: Any = data
        for part in path[:-1]:
            parent = parent[part]
        last = path[-1] if path else None
        action = draw(
            st.sampled_from(
                ["delete", "replace", "replace", "lengthen", "shorten", "nest", "unknown",
                 "extra-table", "deep"]
            )
        )  # fmt: skip
        if last is None:
            continue
        if action == "delete":
            del parent[last]
        elif action == "replace":
            parent[last] = draw(VALUES)
        elif action in ("lengthen", "shorten") and isinstance(parent[last], list):
            if action == "lengthen":
                parent[last] = parent[last] + draw(st.lists(NUMBERS, min_size=1, max_size=3))
            else:
                parent[last] = parent[last][: draw(st.integers(0, max(len(parent[last]) - 1, 0)))]
        elif action == "nest":
            parent[last] = [parent[last]]
        elif action == "deep":
            parent[last] = nested(draw(st.sampled_from([3, 33, 200])))
        elif action == "unknown" and isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=10))] = draw(VALUES)
        elif action == "extra-table":
            data.setdefault("disturbance", [])
            if isinstance(data["disturbance"], list):
                data["disturbance"].append({"kind": draw(SCALARS), "value": draw(VALUES)})
    text = to_toml(data)
    if draw(st.sampled_from([False] * 19 + [True])):  # text-level damage: truncation
        text = text[: int(len(text) * draw(st.floats(0.3, 1.0)))]
    return text


#: Steps simulated of every mutated file that loads (the first 2 s of most scenarios).
SIMULATED_STEPS = 200


def outcome(path: Path) -> str:
    """Load a file as ``rovtrack run`` would, then simulate its first steps; ``ok``, ``error``
    or ``diverged``. A success must have finite metrics; a failure must be one line."""
    try:
        sc = load_scenario(path)
        check_run_budget(sc)
        loop = sc.build()
    except ScenarioError as exc:
        assert str(exc) and "\n" not in str(exc), str(exc)
        return "error"
    loop.steps = min(loop.steps, SIMULATED_STEPS)
    try:
        metrics = compute_metrics(run_loop(loop, "compiled"))
    except SimulationDiverged as exc:
        assert "\n" not in str(exc), str(exc)
        return "diverged"
    assert non_finite_metric(metrics) is None, metrics
    return "ok"


def assert_cli_clean(path: Path) -> None:
    result = CliRunner().invoke(app, ["check", str(path)])
    assert result.exit_code in (0, 2), (result.exit_code, result.output, result.exception)
    if result.exit_code == 2:
        lines = [line for line in result.stderr.splitlines() if line.strip()]
        assert len(lines) == 1 and lines[0].startswith("rovtrack: error: "), lines
    else:
        assert result.stdout.count("\n") == 1, result.stdout


@settings(
    max_examples=500,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    derandomize=True,
)
@given(mutated())
def test_mutated_scenarios_load_cleanly_or_fail_cleanly(text):
    path = WORKDIR / "mutated.toml"
    path.write_text(text, encoding="utf-8")
    outcome(path)
    assert_cli_clean(path)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    st.sampled_from(sorted(BUILTINS)),
    st.binary(min_size=1, max_size=6),
    st.floats(0.0, 1.0),
)
def test_stray_bytes_anywhere_fail_cleanly(name, junk, where):
    raw = BUILTINS[name].encode("utf-8")
    at = int(where * len(raw))
    path = WORKDIR / "bytes.toml"
    path.write_bytes(raw[:at] + junk + raw[at:])
    outcome(path)
    assert_cli_clean(path)


@pytest.mark.parametrize("name", sorted(BUILTINS))
def test_the_serializer_round_trips_the_builtins(name):
    path = WORKDIR / f"{name}.toml"
    path.write_text(to_toml(PARSED[name]), encoding="utf-8")
    assert tomllib.loads(path.read_text(encoding="utf-8")) == PARSED[name]
    assert outcome(path) == "ok"
