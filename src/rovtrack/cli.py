"""The ``rovtrack`` command line: one app gathering every command.

The commands are thin layers over the library: :mod:`rovtrack.commands` (``run``,
``reproduce``, ``check``, ``vehicle``, ``scenarios``) and each package's ``commands`` module
(``mc``, ``sweep``, ``plot``, ``compare``, ``report``, ``compile``, ``tune``, ``benchmark``).

Exit statuses: 0 success; 2 bad input (scenario file, option); 3 the simulation diverged;
130 interrupted (Ctrl-C); 1 any other error. Every error is one line on stderr.
"""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from .commands.reproduce import reproduce
from .commands.run import check, run, scenarios, vehicle
from .console import (
    EXIT_INTERRUPTED,
    OneLineErrors,
    interrupted_note,
    out,
    report_compilation,
    show_warnings_as_notes,
)
from .montecarlo.commands import register as register_montecarlo
from .report.commands import register as register_report
from .sim.commands import register as register_compile
from .tuning.commands import register as register_tuning
from .tuning.commands import register_benchmark

app = typer.Typer(
    name="rovtrack",
    cls=OneLineErrors,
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


for command in (run, reproduce, check, vehicle, scenarios):
    app.command()(command)
register_montecarlo(app)
register_report(app)
register_compile(app)
register_tuning(app)
register_benchmark(app)


def main() -> None:
    """Console-script entry point (every error one line: :class:`~rovtrack.console.OneLineErrors`;
    an operating-system error no command turned into a typed error, e.g. a file name too long
    for the system, is exit 2 for a path that cannot be used, 1 otherwise)."""
    try:
        show_warnings_as_notes()
        report_compilation()
        app()
    except KeyboardInterrupt:  # before click's context exists (in it, OneLineErrors says so)
        interrupted_note("interrupted (Ctrl-C)")
        sys.exit(EXIT_INTERRUPTED)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
