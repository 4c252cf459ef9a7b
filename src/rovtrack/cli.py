"""The ``rovtrack`` command line: a thin layer over :mod:`rovtrack.runs` and friends.

Exit statuses: 0 success; 2 bad input (scenario file, option); 3 the simulation diverged;
1 any other error.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from .axes import AXES
from .console import (
    EXIT_BAD_INPUT,
    check_choice,
    err,
    errors,
    out,
    report_compilation,
    show_warnings_as_notes,
)
from .paper import DIFFERENCES, PAPER_RMSE, PAPER_SCENARIOS

app = typer.Typer(
    name="rovtrack",
    help="Trajectory-tracking control of work-class ROVs: DSMC, STDSMC and NDO-STDSMC "
    "(Zhang et al., JMSE 2022, 10(5), 601) on 4- and 6-DoF vehicles with saturated thrusters.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # click's plain help: wraps at any width without cutting text (rich's boxed tables cut
    # long option help with an ellipsis at 80 columns), and prints [controller] as written
    rich_markup_mode=None,
)


def _version(value: bool) -> None:
    if value:
        from . import __version__

        out.print(f"rovtrack {__version__}", highlight=False)
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version, is_eager=True, help="Print the version."),
    ] = False,
) -> None:
    """Trajectory-tracking control of work-class ROVs (see the commands below)."""


def _engines() -> list[str]:
    from .sim.engines import ENGINES

    return list(ENGINES)


ScenarioArg = Annotated[
    str,
    typer.Argument(
        help="Scenario TOML file, or the name of a built-in one (scenario-a, scenario-b, ...; "
        "rovtrack scenarios lists them).",
        show_default=False,
    ),
]
EngineOpt = Annotated[
    str | None,
    typer.Option(
        "--engine",
        help="compiled (default): numba's compiled loop; python: the same compiled laws driven "
        "from a Python loop, which also runs a Python-object controller (~17x slower).",
    ),
]
FormatOpt = Annotated[
    str, typer.Option("--format", help="Time-series file format: parquet or csv.")
]


@app.command()
def run(
    scenario: ScenarioArg,
    out_dir: Annotated[
        Path | None,
        typer.Option("--out", help="Output directory. Default: results/<scenario>/<controller>."),
    ] = None,
    controller: Annotated[
        str | None,
        typer.Option(
            "--controller",
            help="Controller kind: dsmc, stdsmc, ndo-stdsmc, pid, ndo-pid, fl-pid or open-loop; "
            "default: the kind of the file's [controller] table. The file's gains apply only "
            "when it names the same kind.",
        ),
    ] = None,
    engine: EngineOpt = None,
    timeseries_format: FormatOpt = "parquet",
    mc_seed: Annotated[
        int | None,
        typer.Option("--mc-seed", help="Monte Carlo campaign seed (default: the file's `seed`)."),
    ] = None,
    mc_index: Annotated[
        int | None,
        typer.Option(
            "--mc-index",
            help="Run number I of the campaign `rovtrack mc --seed S`: same plant, disturbances "
            "and initial state as its row I (docs/montecarlo.md).",
        ),
    ] = None,
) -> None:
    """Simulate one scenario; write its metrics and time series.

    Writes DIR/metrics.json, DIR/timeseries.parquet (or .csv; one row per step), DIR/run.json
    and DIR/scenario.toml.
    """
    from .control.registry import CONTROLLERS
    from .runs import default_run_dir, prepare_run, run_scenario, save_run
    from .scenario import load_scenario

    check_choice(controller, list(CONTROLLERS), "--controller")
    check_choice(engine, _engines(), "--engine")
    check_choice(timeseries_format, ["parquet", "csv"], "--format")
    with errors("interrupted (Ctrl-C); nothing was written"):
        sc = load_scenario(scenario)
        target = out_dir or default_run_dir(sc, controller)
        with prepare_run(sc, target) as stage:  # memory and --out checked before simulating
            if mc_seed is None and mc_index is None:
                done = run_scenario(sc, controller, engine)
            else:
                from .montecarlo.commands import monte_carlo_run

                done = monte_carlo_run(sc, controller, engine, mc_seed, mc_index)
            save_run(done, target, timeseries_format, stage)
    rmse = done.metrics["rmse"]
    out.print(
        f"{sc.name} / {done.controller}: RMSE x {rmse['x']:.5f} m, y {rmse['y']:.5f} m, "
        f"z {rmse['z']:.5f} m, psi {rmse['psi']:.5f} rad -> {target}"
    )


def _comparison_table(label: str, ours: dict) -> Table:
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


@app.command()
def reproduce(
    out_dir: Annotated[
        Path | None,
        typer.Option("--out", help="Output directory. Default: results/paper.", show_default=False),
    ] = None,
    engine: EngineOpt = None,
    timeseries_format: FormatOpt = "parquet",
    report: Annotated[
        bool,
        typer.Option("--report/--no-report", help="Draw DIR/figures and DIR/report.html."),
    ] = True,
    vehicle: Annotated[
        str | None,
        typer.Option(
            "--vehicle",
            help="Run the comparison on this vehicle only (a preset such as haima-6dof, the "
            "6-DoF plant, or a vehicle file) instead of haima; default DIR: results/paper-NAME.",
        ),
    ] = None,
    six_dof: Annotated[
        bool,
        typer.Option(
            "--6dof/--no-6dof",
            help="Also run the comparison on the 6-DoF plant (haima-6dof) into DIR/6dof and show "
            "it in the report (ignored with --vehicle).",
        ),
    ] = True,
    realistic: Annotated[
        bool,
        typer.Option(
            "--realistic",
            help="Also run the comparison in a realistic ocean (scenario-a-real, scenario-b-real: "
            "thruster lag, 0.3 m/s current, USBL/DVL navigation) into DIR/realistic, with a "
            "paired Monte Carlo study of paper mode against realism (DIR/realistic/realism.json); "
            "both go into the report.",
        ),
    ] = False,
    realistic_runs: Annotated[
        int,
        typer.Option(
            "--realistic-runs",
            min=1,
            max=100_000,
            help="Monte Carlo plants per scenario and controller of the --realistic study.",
        ),
    ] = 32,
    realistic_seed: Annotated[
        int,
        typer.Option(
            "--realistic-seed", min=0, max=2**63 - 1, help="Campaign seed of the --realistic study."
        ),
    ] = 2026,
) -> None:
    """Reproduce the paper's comparison (its Tables 3-4, Figures 4-11).

    Runs scenarios A and B with DSMC, STDSMC and NDO-STDSMC. Prints Tables 3 and 4 beside ours
    and writes DIR/metrics.json as {"A": {"dsmc": M, "stdsmc": M, "ndo-stdsmc": M}, "B": {...}}
    plus every run's files, then the paper's figures in DIR/figures/ and the self-contained
    DIR/report.html.
    """
    from .realism import EFFECTS, REALISTIC_SCENARIOS, realism_study
    from .report.build import REALISTIC_DIR, SIX_DOF_DIR, SIX_DOF_VEHICLE
    from .runs import prepare_reproduction, reproduction_runs
    from .runs import reproduce as reproduce_runs

    check_choice(engine, _engines(), "--engine")
    check_choice(timeseries_format, ["parquet", "csv"], "--format")
    if out_dir is None:
        name = Path(vehicle).stem if vehicle is not None else None
        out_dir = Path("results") / ("paper" if name is None else f"paper-{name}")
    pairs = reproduction_runs()
    # the comparison on the 6-DoF plant, beside the paper's (DIR/6dof)
    plans = [(out_dir, vehicle, "reproducing the paper", None)]
    if vehicle is None and six_dof:
        plans.append(
            (out_dir / SIX_DOF_DIR, SIX_DOF_VEHICLE, f"the same on {SIX_DOF_VEHICLE}", None)
        )
    if realistic:
        plans.append(
            (out_dir / REALISTIC_DIR, vehicle, "in a realistic ocean", REALISTIC_SCENARIOS)
        )
    with errors():
        for directory, *_ in plans:
            prepare_reproduction(directory, pairs)  # --out checked before any simulation
    if report:  # the figure workers' start-up overlaps the simulations (one core each)
        from .report.workers import start_workers_early

        start_workers_early()
    tables = []
    with (
        errors(),
        Progress(
            TextColumn("[progress.description]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            console=err,
            transient=False,
        ) as progress,
    ):
        for directory, on_vehicle, what, names in plans:
            task = progress.add_task(what, total=len(pairs))

            def done(label: str, kind: str, task=task) -> None:
                progress.update(task, advance=1, description=f"scenario {label} / {kind} done")

            tables.append(
                reproduce_runs(
                    directory,
                    engine,
                    timeseries_format,
                    on_run_done=done,
                    vehicle=on_vehicle,
                    scenario_names=names,
                )
            )
        study = None
        if realistic:
            batches = len(PAPER_SCENARIOS) * (2 + len(EFFECTS))
            task = progress.add_task("Monte Carlo: paper mode vs realism", total=batches)
            study = realism_study(
                out_dir / REALISTIC_DIR,
                realistic_runs,
                realistic_seed,
                engine,
                on_batch_done=lambda what, task=task: progress.update(
                    task, advance=1, description=what
                ),
                vehicle=vehicle,
            )
    for (_, on_vehicle, _, names), table in zip(plans, tables, strict=True):
        if names is not None:
            out.print("In a realistic ocean (scenario-a-real, scenario-b-real):", highlight=False)
        elif on_vehicle is not None:
            out.print(
                f"On the vehicle {on_vehicle} (the paper's controllers, 4-DoF laws, roll and "
                "pitch passive: docs/spec.md §8):",
                highlight=False,
            )
        for label in PAPER_SCENARIOS:
            out.print(_comparison_table(label, table[label]))
    if study is not None:
        from .report.realism import verdict_lines

        for line in verdict_lines(study):
            out.print(line, highlight=False)
    out.print("Why the numbers differ from the paper's (docs/spec.md):")
    for line in DIFFERENCES:
        out.print(f"  - {line}", highlight=False)
    out.print(f"metrics: {out_dir / 'metrics.json'}")
    if report:
        from .report.commands import reproduction_figures

        with errors():
            page = reproduction_figures(out_dir, err)
        out.print(f"figures: {out_dir / 'figures'}\nreport: {page}", highlight=False)


@app.command()
def check(scenario: ScenarioArg) -> None:
    """Validate a scenario file without running it."""
    from .budget import check_run_budget, size
    from .scenario import load_scenario

    with errors():
        sc = load_scenario(scenario)
        budget = check_run_budget(sc)  # refuses a run that cannot fit in memory
    ocean = [k for k in ("actuators", "current", "sensors", "faults") if k in sc.ocean_summary()]
    out.print(
        f"{sc.source}: ok — {sc.name}, {sc.steps} steps of {sc.dt} s "
        f"(time series {size(budget.timeseries_bytes)}, about {size(budget.peak_bytes)} of "
        f"memory), trajectory "
        f"{sc.trajectory.kind}, {len(sc.disturbances)} disturbance(s), "
        f"controller {sc.controller_kind}"
        + (f", ocean effects: {', '.join(ocean)}" if ocean else ""),
        markup=False,
        highlight=False,
    )


@app.command()
def vehicle(
    name: Annotated[
        str,
        typer.Argument(
            help="A vehicle preset (haima, haima-6dof, rexrov, bluerov2-heavy, ...) "
            "or a vehicle file.",
            show_default=False,
        ),
    ],
    as_json: Annotated[bool, typer.Option("--json", help="Print the numbers as JSON.")] = False,
) -> None:
    """Show a vehicle's model, thrusters and hydrostatics.

    M, B_T, thrust limits, W - B, metacentric heights, roll and pitch periods.
    """
    import json

    from .vehicle.loader import load_vehicle
    from .vehicle_info import format_summary, vehicle_summary

    with errors():
        info = vehicle_summary(load_vehicle(name))
    if as_json:
        print(json.dumps(info, indent=2))
        return
    for line in format_summary(info):
        out.print(line, markup=False, highlight=False)


@app.command()
def scenarios() -> None:
    """List the built-in scenario files and where they are."""
    from .scenario import builtin_path, builtin_scenarios

    for name in builtin_scenarios():
        out.print(f"{name}\t{builtin_path(name)}", highlight=False)


from .montecarlo.commands import register as _register_montecarlo  # noqa: E402

_register_montecarlo(app)

from .report.commands import register as _register_report  # noqa: E402

_register_report(app)

from .sim.commands import register as _register_compile  # noqa: E402

_register_compile(app)

from .tuning.commands import register as _register_tuning  # noqa: E402
from .tuning.commands import register_benchmark as _register_benchmark  # noqa: E402

_register_tuning(app)
_register_benchmark(app)


def main() -> None:
    """Console-script entry point.

    An operating-system error no command turned into a typed error (e.g. a file name too long
    for the system) is still one line: exit 2 for a path that cannot be used, 1 otherwise.
    """
    import errno

    from .errors import one_line

    show_warnings_as_notes()
    report_compilation()
    try:
        app()
    except OSError as exc:
        where = f": {exc.filename}" if exc.filename else ""
        err.print(
            one_line(f"rovtrack: error: {exc.strerror or exc}{where}"),
            markup=False,
            highlight=False,
            soft_wrap=True,
        )
        bad_path = {errno.ENAMETOOLONG, errno.ENOTDIR, errno.EISDIR, errno.ELOOP, errno.ENOENT}
        sys.exit(EXIT_BAD_INPUT if exc.errno in bad_path else 1)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
