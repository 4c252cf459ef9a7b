"""Arguments and options shared by several commands (their names and help, written once)."""

from __future__ import annotations

from typing import Annotated

import typer


def engine_names() -> list[str]:
    """The ``--engine`` choices (:data:`rovtrack.sim.engines.ENGINES`)."""
    from ..sim.engines import ENGINES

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
#: The time-series file formats of ``--format``.
TIMESERIES_FORMATS = ["parquet", "csv"]
FormatOpt = Annotated[
    str, typer.Option("--format", help="Time-series file format: parquet or csv.")
]
