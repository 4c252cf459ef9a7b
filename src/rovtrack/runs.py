"""Running scenarios and the paper reproduction: the library behind ``run`` and ``reproduce``."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .control.registry import PAPER_CONTROLLERS
from .errors import RovtrackError, SimulationDiverged
from .metrics import compute_metrics, non_finite_metric
from .paper import PAPER_SCENARIOS
from .scenario import Scenario, load_scenario
from .sim.engines import run_loop
from .sim.result import SimResult
from .store.fingerprint import scenario_files, vehicle_identity
from .store.kept_files import KEPT_DIR, kept_files
from .store.provenance import provenance
from .store.rundir import OutputError, StagedDirectory, check_output_dir
from .store.storage import _atomic, write_json, write_text, write_timeseries
from .vehicle.loader import load_vehicle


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
    # the compiled engine's accumulated metrics are compute_metrics(result); reusing them
    # spares compiling the series' accumulator at a cold start (~1 s)
    metrics = result.engine_metrics or compute_metrics(result)
    bad = non_finite_metric(metrics)
    if bad is not None:  # a run whose numbers are not numbers is a divergence: nothing written
        raise SimulationDiverged(loop.steps, loop.steps * loop.dt, f"metric {bad} is non-finite")
    return Run(scenario, kind, result, metrics)


def check_scenario(scenario: Scenario, controller: str | None = None):
    """Every check ``rovtrack run`` makes before it simulates, without simulating: the memory
    budget and the closed loop's construction (controller against vehicle, gains, observer,
    allocation). ``rovtrack check`` runs this, so a file it passes is one ``run`` accepts.

    Returns the run's :class:`~rovtrack.budget.RunBudget`.
    """
    from .budget import check_run_budget

    budget = check_run_budget(scenario)
    scenario.build(controller or scenario.controller_kind)
    return budget


def default_run_dir(scenario: Scenario, controller: str | None = None) -> Path:
    """``results/<scenario>/<controller>``: where ``rovtrack run`` writes without ``--out``.

    Both names pass through :func:`~rovtrack.store.names.path_component`, so that no scenario
    name (``../elsewhere``) or controller kind points outside ``results/``.
    """
    from .store.names import path_component

    kind = controller or scenario.controller_kind
    return Path("results") / path_component(scenario.name) / path_component(kind)


def prepare_run(scenario: Scenario, out_dir: Path) -> StagedDirectory:
    """Everything checked before a run of ``scenario`` into ``out_dir`` starts simulating.

    Raises :class:`~rovtrack.errors.ScenarioError` when the run cannot fit in memory
    (:func:`rovtrack.budget.check_run_budget`) and :class:`~rovtrack.store.rundir.OutputError` when
    ``out_dir`` cannot be a run directory. Returns the (not yet entered) staging directory to
    pass to :func:`save_run`; use it as ``with prepare_run(sc, out) as stage: ...``.
    """
    from .budget import check_run_budget

    budget = check_run_budget(scenario)
    check_output_dir(out_dir)
    return StagedDirectory(out_dir, needed_bytes=budget.file_bytes)


class RunWriteError(RovtrackError):
    """A finished run could not be written (exit status 1): the disk is full, a quota, I/O."""


def write_run_files(run: Run, directory: Path, timeseries_format: str = "parquet") -> None:
    """Write metrics.json, timeseries.<fmt>, run.json and scenario.toml into ``directory``, and
    every other file the scenario read into ``directory/files`` (:mod:`rovtrack.store.kept_files`).

    ``run.json`` also records the resolved vehicle (every parameter and thruster) and the path
    and SHA-256 of every file read, as a campaign's manifest does.
    """
    directory = Path(directory)
    write_timeseries(directory / f"timeseries.{timeseries_format}", run.result)
    kept = kept_files(run.scenario)
    write_text(directory / "scenario.toml", kept.scenario_text)
    for name, original in kept.copies.items():
        data = original.read_bytes()  # byte for byte: its SHA-256 is in run.json
        _atomic(directory / KEPT_DIR / name, lambda tmp, data=data: tmp.write_bytes(data))
    files = scenario_files(run.scenario)
    for role, entry in files.items():
        if role != "scenario":
            entry["kept"] = f"{KEPT_DIR}/{Path(entry['path']).name}"
    write_json(
        directory / "run.json",
        {
            "scenario": run.scenario.name,
            "scenario_source": run.scenario.source,
            "controller": run.controller,
            "engine": run.result.meta.get("engine"),
            "meta": run.result.meta,
            "vehicle": vehicle_identity(run.scenario),
            "files": files,
            "self_contained": kept.self_contained,
            "provenance": provenance(),
        },
    )
    write_json(directory / "metrics.json", run.metrics)


def save_run(
    run: Run,
    out_dir: Path,
    timeseries_format: str = "parquet",
    stage: StagedDirectory | None = None,
) -> Path:
    """Write the run directory ``out_dir`` as a whole (:mod:`rovtrack.store.rundir`).

    The files (:func:`write_run_files`) go to a hidden sibling that then replaces ``out_dir`` in
    one rename: ``out_dir`` holds one complete run, the previous one or the new one, never a mix.

    Parameters
    ----------
    stage : an entered :class:`~rovtrack.store.rundir.StagedDirectory` for ``out_dir`` (from
        :func:`prepare_run`, entered before simulating); default a new one.
    """
    try:
        if stage is not None:
            write_run_files(run, stage.path, timeseries_format)
            return stage.commit()
        with StagedDirectory(out_dir) as staged:
            write_run_files(run, staged.path, timeseries_format)
            return staged.commit()
    except OSError as exc:  # a full disk, a quota, an I/O error: the file and the reason
        where = Path(exc.filename).name if exc.filename else "its files"
        raise RunWriteError(
            f"{out_dir}: the run could not be written ({where}: {exc.strerror or exc}); "
            f"{out_dir} keeps what it held before"
        ) from None


def prepare_reproduction(out_dir: Path, pairs: Iterable[tuple[str, str]]) -> None:
    """Check (and create) ``out_dir`` and its run directories' places before any simulation."""
    out_dir = Path(out_dir)
    runs = out_dir / "runs"
    if out_dir.exists() and not out_dir.is_dir():
        raise OutputError(out_dir, "exists and is not a directory: choose another --out")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(out_dir, f"cannot be created: {exc.strerror or exc}") from None
    for label, kind in pairs:
        check_output_dir(runs / label / kind)


def reproduction_runs() -> list[tuple[str, str]]:
    """The (scenario label, controller) pairs of the paper's comparison, in table order."""
    return [(label, kind) for label in PAPER_SCENARIOS for kind in PAPER_CONTROLLERS]


def reproduce(
    out_dir: Path,
    engine: str | None = None,
    timeseries_format: str = "parquet",
    on_run_done: Callable[[str, str], None] | None = None,
    pairs: Iterable[tuple[str, str]] | None = None,
    vehicle: str | None = None,
    scenario_names: dict[str, str] | None = None,
) -> dict[str, dict[str, dict[str, Any]]]:
    """Run both paper scenarios with all three controllers; write each run and ``metrics.json``.

    Layout: ``out_dir/metrics.json`` as ``{"A": {"dsmc": M, ...}, "B": {...}}`` and one run
    directory per pair at ``out_dir/runs/<A|B>/<controller>/``. ``vehicle`` (a preset name or
    a vehicle file) replaces the scenarios' ``haima``, e.g. ``"haima-6dof"`` for the paper's
    comparison on the 6-DoF plant. ``scenario_names`` replaces the scenario of a label, e.g.
    ``realism.REALISTIC_SCENARIOS`` for the comparison in a realistic ocean.
    """
    out_dir = Path(out_dir)
    pairs = list(pairs or reproduction_runs())
    replacement = load_vehicle(vehicle) if vehicle is not None else None
    prepare_reproduction(out_dir, pairs)
    names = {**PAPER_SCENARIOS, **(scenario_names or {})}
    scenarios = {label: load_scenario(names[label]) for label in PAPER_SCENARIOS}
    if replacement is not None:
        scenarios = {label: sc.with_vehicle(replacement) for label, sc in scenarios.items()}
    table: dict[str, dict[str, dict[str, Any]]] = {label: {} for label in PAPER_SCENARIOS}
    for label, kind in pairs:
        run = run_scenario(scenarios[label], kind, engine)
        save_run(run, out_dir / "runs" / label / kind, timeseries_format)
        table[label][kind] = run.metrics
        if on_run_done is not None:
            on_run_done(label, kind)
    write_json(out_dir / "metrics.json", table)
    return table
