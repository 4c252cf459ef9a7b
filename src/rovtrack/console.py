"""The command line's consoles, exit statuses and one-line errors (shared by every command).

Library code never prints or exits; the commands turn rovtrack's typed errors into one line on
stderr and an exit status: 0 success; 2 bad input (scenario file, option); 3 the simulation
diverged; 1 any other error. Lines never wrap, at any terminal width.
"""

from __future__ import annotations

import atexit
import warnings
from contextlib import contextmanager

import typer
from rich.console import Console

from .errors import RovtrackError, ScenarioError, SimulationDiverged

out = Console(soft_wrap=True)  # one message = one line, at any terminal width
err = Console(stderr=True, soft_wrap=True)

EXIT_BAD_INPUT = 2
EXIT_DIVERGED = 3
EXIT_INTERRUPTED = 130


@contextmanager
def errors(interrupted: str = "interrupted"):
    """Turn rovtrack's typed errors into one-line messages and exit statuses; Ctrl-C into
    ``rovtrack: note: <interrupted>`` and exit status 130 (say there what was kept)."""
    try:
        yield
    except KeyboardInterrupt:
        note(interrupted)
        raise typer.Exit(EXIT_INTERRUPTED) from None
    except ScenarioError as exc:
        err.print(f"rovtrack: error: {exc}", markup=False, highlight=False, soft_wrap=True)
        raise typer.Exit(EXIT_BAD_INPUT) from None
    except SimulationDiverged as exc:
        err.print(f"rovtrack: error: {exc}", markup=False, highlight=False, soft_wrap=True)
        raise typer.Exit(EXIT_DIVERGED) from None
    except RovtrackError as exc:
        err.print(f"rovtrack: error: {exc}", markup=False, highlight=False, soft_wrap=True)
        raise typer.Exit(1) from None


def check_choice(value: str | None, choices, option: str) -> None:
    if value is not None and value not in choices:
        err.print(
            f"rovtrack: error: {option}: unknown value {value!r} (expected one of: "
            f"{', '.join(choices)})",
            markup=False,
            highlight=False,
            soft_wrap=True,
        )
        raise typer.Exit(EXIT_BAD_INPUT)


def fail(message: str, status: int = EXIT_BAD_INPUT):
    """Print ``rovtrack: error: message`` (one line) and exit with ``status``."""
    err.print(f"rovtrack: error: {message}", markup=False, highlight=False, soft_wrap=True)
    raise typer.Exit(status)


def note(message: str) -> None:
    """One ``rovtrack: note:`` line on stderr."""
    err.print(f"rovtrack: note: {message}", markup=False, highlight=False, soft_wrap=True)


COMPILING = "compiling the engine (first run only) …"


def report_compilation() -> None:
    """Say on stderr, at once, when the engine starts compiling, and how long it took.

    In a terminal the line counts the elapsed seconds while LLVM works (a rich progress line;
    where another progress display is already live, a plain note line above it instead);
    elsewhere it is one note line when compilation starts and one when it ends.
    """
    from rich.errors import LiveError
    from rich.progress import Progress, TextColumn, TimeElapsedColumn

    from .sim.compiling import set_reporter

    live: dict[str, Progress] = {}

    def started() -> None:
        if err.is_terminal:
            progress = Progress(
                TextColumn(f"rovtrack: note: {COMPILING}"),
                TimeElapsedColumn(),
                console=err,
                transient=True,
            )
            try:
                progress.start()
                progress.add_task("compile", total=None)
                live["progress"] = progress
                return
            except LiveError:
                pass
        note(COMPILING)

    def finished(seconds: float) -> None:
        progress = live.pop("progress", None)
        if progress is not None:
            progress.stop()
        note(f"compiled the engine in {seconds:.0f} s (cached on disk for later runs)")

    def stop_at_exit() -> None:  # a live line left running would keep the cursor hidden
        progress = live.pop("progress", None)
        if progress is not None:
            progress.stop()

    atexit.register(stop_at_exit)
    set_reporter(started, finished)


def show_warnings_as_notes() -> None:
    """Print rovtrack's warnings (e.g. an engine fallback) as one ``note`` line each."""

    def show(message, category, filename, lineno, file=None, line=None):
        note(str(message))

    warnings.showwarning = show
