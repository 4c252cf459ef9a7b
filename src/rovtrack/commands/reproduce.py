"""``rovtrack reproduce``: the paper's comparison (Tables 3-4, Figures 4-11), and its twins on
the 6-DoF plant and in a realistic ocean."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import typer
from rich.progress import Progress
from rich.table import Table

from ..axes import AXES
from ..console import check_choice, err, errors, out, progress_bar
from ..paper import DIFFERENCES, PAPER_RMSE, PAPER_SCENARIOS
from .options import TIMESERIES_FORMATS, EngineOpt, FormatOpt, engine_names

OutOpt = Annotated[
    Path | None,
    typer.Option("--out", help="Output directory. Default: results/paper.", show_default=False),
]
ReportOpt = Annotated[
    bool, typer.Option("--report/--no-report", help="Draw DIR/figures and DIR/report.html.")
]
VehicleOpt = Annotated[
    str | None,
    typer.Option(
        "--vehicle",
        help="Run the comparison on this vehicle only (a preset such as haima-6dof, the "
        "6-DoF plant, or a vehicle file) instead of haima; default DIR: results/paper-NAME.",
    ),
]
SixDofOpt = Annotated[
    bool,
    typer.Option(
        "--6dof/--no-6dof",
        help="Also run the comparison on the 6-DoF plant (haima-6dof) into DIR/6dof and show "
        "it in the report (ignored with --vehicle).",
    ),
]
RealisticOpt = Annotated[
    bool,
    typer.Option(
        "--realistic",
        help="Also run the comparison in a realistic ocean (scenario-a-real, scenario-b-real: "
        "thruster lag, 0.3 m/s current, USBL/DVL navigation) into DIR/realistic, with a "
        "paired Monte Carlo study of paper mode against realism (DIR/realistic/realism.json); "
        "both go into the report.",
    ),
]
RealisticRunsOpt = Annotated[
    int,
    typer.Option(
        "--realistic-runs",
        min=1,
        max=100_000,
        help="Monte Carlo plants per scenario and controller of the --realistic study.",
    ),
]
RealisticSeedOpt = Annotated[
    int,
    typer.Option(
        "--realistic-seed", min=0, max=2**63 - 1, help="Campaign seed of the --realistic study."
    ),
]


@dataclass(frozen=True)
class Comparison:
    """One comparison of the three controllers on scenarios A and B, in its own directory."""

    directory: Path
    #: A vehicle preset or file; None: the scenarios' own (haima).
    vehicle: str | None
    #: What the progress line says while it runs.
    what: str
    #: The scenario of each paper label; None: the paper's (scenario-a, scenario-b).
    scenario_names: dict[str, str] | None = None


def default_out_dir(vehicle: str | None) -> Path:
    """``results/paper``, or ``results/paper-NAME`` for a run on vehicle ``NAME``."""
    return Path("results") / ("paper" if vehicle is None else f"paper-{Path(vehicle).stem}")


def comparisons(
    out_dir: Path, vehicle: str | None, six_dof: bool, realistic: bool
) -> list[Comparison]:
    """The comparisons one ``reproduce`` makes: the paper's, on the 6-DoF plant (DIR/6dof,
    unless ``--vehicle`` names one), in a realistic ocean (DIR/realistic)."""
    from ..realism import REALISTIC_SCENARIOS
    from ..report.build import REALISTIC_DIR, SIX_DOF_DIR, SIX_DOF_VEHICLE

    plans = [Comparison(out_dir, vehicle, "reproducing the paper")]
    if vehicle is None and six_dof:
        plans.append(
            Comparison(out_dir / SIX_DOF_DIR, SIX_DOF_VEHICLE, f"the same on {SIX_DOF_VEHICLE}")
        )
    if realistic:
        plans.append(
            Comparison(
                out_dir / REALISTIC_DIR, vehicle, "in a realistic ocean", REALISTIC_SCENARIOS
            )
        )
    return plans


def _simulate(plans, pairs, engine, timeseries_format, progress: Progress) -> list[dict]:
    """Run every comparison of ``plans``; the metrics of each, in order."""
    from ..runs import reproduce as reproduce_runs

    tables = []
    for plan in plans:
        task = progress.add_task(plan.what, total=len(pairs))

        def done(label: str, kind: str, task=task) -> None:
            progress.update(task, advance=1, description=f"scenario {label} / {kind} done")

        tables.append(
            reproduce_runs(
                plan.directory,
                engine,
                timeseries_format,
                on_run_done=done,
                vehicle=plan.vehicle,
                scenario_names=plan.scenario_names,
            )
        )
    return tables


def _realism(out_dir: Path, runs: int, seed: int, engine, vehicle, progress: Progress):
    """The paired Monte Carlo study of paper mode against realism (``--realistic``)."""
    from ..realism import EFFECTS, realism_study
    from ..report.build import REALISTIC_DIR

    task = progress.add_task(
        "Monte Carlo: paper mode vs realism", total=len(PAPER_SCENARIOS) * (2 + len(EFFECTS))
    )
    return realism_study(
        out_dir / REALISTIC_DIR,
        runs,
        seed,
        engine,
        on_batch_done=lambda what: progress.update(task, advance=1, description=what),
        vehicle=vehicle,
    )


def comparison_table(label: str, ours: dict) -> Table:
    """Table 3 (scenario A) or 4 (B): the paper's RMSE beside ours, per axis and controller."""
    table = Table(
        title=f"Table {3 if label == 'A' else 4} — scenario {label}: RMSE, paper vs rovtrack",
        title_justify="left",
    )
    table.add_column("axis")
    for kind in ours:
        table.add_column(f"{kind}\npaper", justify="right")
        table.add_column(f"{kind}\nrovtrack", justify="right")
    for axis in AXES:
        row = [axis]
        for kind, metrics in ours.items():
            row += [f"{PAPER_RMSE[label][kind][axis]:.5f}", f"{metrics['rmse'][axis]:.5f}"]
        table.add_row(*row)
    return table


def _print_results(plans, tables, study, out_dir: Path) -> None:
    for plan, table in zip(plans, tables, strict=True):
        if plan.scenario_names is not None:
            out.print("In a realistic ocean (scenario-a-real, scenario-b-real):", highlight=False)
        elif plan.vehicle is not None:
            out.print(
                f"On the vehicle {plan.vehicle} (the paper's controllers, 4-DoF laws, roll and "
                "pitch passive: docs/spec.md §8):",
                highlight=False,
            )
        for label in PAPER_SCENARIOS:
            out.print(comparison_table(label, table[label]))
    if study is not None:
        from ..report.realism import verdict_lines

        for line in verdict_lines(study):
            out.print(line, highlight=False)
    out.print("Why the numbers differ from the paper's (docs/spec.md):")
    for line in DIFFERENCES:
        out.print(f"  - {line}", highlight=False)
    out.print(f"metrics: {out_dir / 'metrics.json'}")


def reproduce(
    out_dir: OutOpt = None,
    engine: EngineOpt = None,
    timeseries_format: FormatOpt = "parquet",
    report: ReportOpt = True,
    vehicle: VehicleOpt = None,
    six_dof: SixDofOpt = True,
    realistic: RealisticOpt = False,
    realistic_runs: RealisticRunsOpt = 32,
    realistic_seed: RealisticSeedOpt = 2026,
) -> None:
    """Reproduce the paper's comparison (its Tables 3-4, Figures 4-11).

    Runs scenarios A and B with DSMC, STDSMC and NDO-STDSMC. Prints Tables 3 and 4 beside ours
    and writes DIR/metrics.json as {"A": {"dsmc": M, "stdsmc": M, "ndo-stdsmc": M}, "B": {...}}
    plus every run's files, then the paper's figures in DIR/figures/ and the self-contained
    DIR/report.html.
    """
    from ..runs import prepare_reproduction, reproduction_runs

    check_choice(engine, engine_names(), "--engine")
    check_choice(timeseries_format, TIMESERIES_FORMATS, "--format")
    out_dir = default_out_dir(vehicle) if out_dir is None else out_dir
    pairs = reproduction_runs()
    plans = comparisons(out_dir, vehicle, six_dof, realistic)
    with errors():
        for plan in plans:
            prepare_reproduction(plan.directory, pairs)  # --out checked before any simulation
    if report:  # the figure workers' start-up overlaps the simulations (one core each)
        from ..report.workers import start_workers_early

        start_workers_early()
    with errors(), progress_bar() as progress:
        tables = _simulate(plans, pairs, engine, timeseries_format, progress)
        study = None
        if realistic:
            study = _realism(out_dir, realistic_runs, realistic_seed, engine, vehicle, progress)
    _print_results(plans, tables, study, out_dir)
    if report:
        from ..report.commands import reproduction_figures

        with errors():
            page = reproduction_figures(out_dir, err)
        out.print(f"figures: {out_dir / 'figures'}\nreport: {page}", highlight=False)
