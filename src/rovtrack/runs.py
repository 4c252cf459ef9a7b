"""Running scenarios and the paper reproduction: the library behind ``run`` and ``reproduce``."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .control.registry import PAPER_CONTROLLERS
from .metrics import compute_metrics
from .paper import PAPER_SCENARIOS
from .provenance import provenance
from .scenario import Scenario, load_scenario
from .sim.engines import run_loop
from .sim.result import SimResult
from .storage import write_json, write_text, write_timeseries


@dataclass
class Run:
    """One finished run: the scenario, the controller kind, the result and its metrics."""

    scenario: Scenario
    controller: str
    result: SimResult
    metrics: dict[str, Any]


def run_scenario(
    scenario: Scenario,
    controller: str | None = None,
    engine: str | None = None,
    delta=None,
) -> Run:
    """Simulate ``scenario`` with ``controller`` (default: the file's) and compute its metrics."""
    kind = controller or scenario.controller_kind
    loop = scenario.build(kind, delta=delta)
    result = run_loop(loop, engine)
    return Run(scenario, kind, result, compute_metrics(result))


def save_run(run: Run, out_dir: Path, timeseries_format: str = "parquet") -> Path:
    """Write metrics.json, timeseries.<fmt>, run.json and scenario.toml into ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_timeseries(out_dir / f"timeseries.{timeseries_format}", run.result)
    text = Path(run.scenario.source).read_text(encoding="utf-8")
    write_text(out_dir / "scenario.toml", text)
    write_json(
        out_dir / "run.json",
        {
            "scenario": run.scenario.name,
            "scenario_source": run.scenario.source,
            "controller": run.controller,
            "engine": run.result.meta.get("engine"),
            "meta": run.result.meta,
            "provenance": provenance(),
        },
    )
    write_json(out_dir / "metrics.json", run.metrics)  # last: its presence marks a complete run
    return out_dir


def reproduction_runs() -> list[tuple[str, str]]:
    """The (scenario label, controller) pairs of the paper's comparison, in table order."""
    return [(label, kind) for label in PAPER_SCENARIOS for kind in PAPER_CONTROLLERS]


def reproduce(
    out_dir: Path,
    engine: str | None = None,
    timeseries_format: str = "parquet",
    on_run_done: Callable[[str, str], None] | None = None,
    pairs: Iterable[tuple[str, str]] | None = None,
) -> dict[str, dict[str, dict[str, Any]]]:
    """Run both paper scenarios with all three controllers; write each run and ``metrics.json``.

    Layout: ``out_dir/metrics.json`` as ``{"A": {"dsmc": M, ...}, "B": {...}}`` and one run
    directory per pair at ``out_dir/runs/<A|B>/<controller>/``.
    """
    out_dir = Path(out_dir)
    scenarios = {label: load_scenario(name) for label, name in PAPER_SCENARIOS.items()}
    table: dict[str, dict[str, dict[str, Any]]] = {label: {} for label in PAPER_SCENARIOS}
    for label, kind in pairs or reproduction_runs():
        run = run_scenario(scenarios[label], kind, engine)
        save_run(run, out_dir / "runs" / label / kind, timeseries_format)
        table[label][kind] = run.metrics
        if on_run_done is not None:
            on_run_done(label, kind)
    write_json(out_dir / "metrics.json", table)
    return table
