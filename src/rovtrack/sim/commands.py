"""``rovtrack compile``: build the engine's compiled code now, instead of at the first run."""

from __future__ import annotations

import time
from typing import Annotated

import typer


def register(app: typer.Typer) -> None:
    """Add the ``compile`` command to ``app``."""

    @app.command("compile")
    def compile_command(
        everything: Annotated[
            bool,
            typer.Option(
                "--all",
                help="Also compile what the realistic ocean, the PID baselines, parallel "
                "batches and the Python engine need (what the test suite uses).",
            ),
        ] = False,
    ) -> None:
        """Compile the engine now, instead of at the first run.

        For the paper's 4- and 6-DoF plants (--all: for everything). The compiled code is cached
        on disk next to the package; later runs load it in about a second. Any command compiles
        what it needs on its first run anyway: this only moves the wait (make run does it during
        set-up). Nothing that is cached is compiled again.
        """
        from ..console import errors, note
        from .warmup import EVERYTHING, PAPER, compile_engine

        variants = EVERYTHING if everything else PAPER
        t0 = time.monotonic()
        with errors("interrupted (Ctrl-C); what was compiled is cached"):
            for i, variant in enumerate(compile_engine(variants), start=1):
                note(f"engine ready for {variant.what} ({i}/{len(variants)})")
        note(f"engine compiled and cached in {time.monotonic() - t0:.0f} s")
