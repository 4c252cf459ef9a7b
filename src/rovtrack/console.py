"""The command line's consoles, exit statuses and one-line errors (shared by every command).

Library code never prints or exits; the commands turn rovtrack's typed errors into one line on
stderr and an exit status: 0 success; 2 bad input (scenario file, option); 3 the simulation
diverged; 1 any other error. Lines never wrap, at any terminal width.
"""

from __future__ import annotations

import atexit
import errno
import sys
import warnings
from contextlib import contextmanager

import typer
from rich.console import Console
from typer._click.exceptions import ClickException, UsageError  # typer vendors click
from typer.core import TyperGroup

from .errors import RovtrackError, ScenarioError, SimulationDiverged, one_line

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
        interrupted_note(interrupted)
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
    global _INTERRUPT_NOTED
    if status == EXIT_INTERRUPTED:  # the command said what was kept: no second note
        _INTERRUPT_NOTED = True
    err.print(f"rovtrack: error: {message}", markup=False, highlight=False, soft_wrap=True)
    raise typer.Exit(status)


class OneLineErrors(TyperGroup):
    """The ``rovtrack`` app's command group: a usage error is one line, like every other error.

    click prints a usage error (``--runs abc``, a missing option, an unknown one) as the
    command's usage, a hint and the message on three or more lines; here it is
    ``rovtrack: error: <message> (rovtrack mc --help)`` on one line, exit status 2. ``--help``
    and every other exit status are click's.
    """

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        try:
            status = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except KeyboardInterrupt:  # outside click's context (typer turns the rest into 130)
            status = EXIT_INTERRUPTED
        except typer.Abort:
            note("aborted")
            sys.exit(1)
        except UsageError as exc:
            usage(exc.format_message(), exc.ctx.command_path if exc.ctx else None)
            sys.exit(EXIT_BAD_INPUT)
        except ClickException as exc:
            err.print(one_line(f"rovtrack: error: {exc.format_message()}"), **_PLAIN)
            sys.exit(exc.exit_code)
        except OSError as exc:  # one no command turned into a typed error (a name too long)
            where = f": {exc.filename}" if exc.filename else ""
            err.print(one_line(f"rovtrack: error: {exc.strerror or exc}{where}"), **_PLAIN)
            sys.exit(EXIT_BAD_INPUT if exc.errno in _BAD_PATH else 1)
        if status == EXIT_INTERRUPTED and not _INTERRUPT_NOTED:  # outside every errors() block
            interrupted_note("interrupted (Ctrl-C)")
        sys.exit(status if isinstance(status, int) else 0)


_PLAIN = {"markup": False, "highlight": False, "soft_wrap": True}
#: Operating-system errors that mean "a path that cannot be used": bad input, exit status 2.
_BAD_PATH = {errno.ENAMETOOLONG, errno.ENOTDIR, errno.EISDIR, errno.ELOOP, errno.ENOENT}


def usage(message: str, command: str | None = None) -> None:
    """One line for a usage error: the message, and where to read the command's help."""
    where = f" (see: {command} --help)" if command else ""
    err.print(one_line(f"rovtrack: error: {' '.join(message.split())}{where}"), **_PLAIN)


_INTERRUPT_NOTED = False


def interrupted_note(message: str) -> None:
    """The one note of an interrupted command (``errors`` or, outside it, the app's group)."""
    global _INTERRUPT_NOTED
    _INTERRUPT_NOTED = True
    note(message)


def note(message: str) -> None:
    """One ``rovtrack: note:`` line on stderr."""
    err.print(f"rovtrack: note: {message}", markup=False, highlight=False, soft_wrap=True)


def progress_bar(console: Console | None = None):
    """The commands' progress display on stderr: description, bar, done/total, elapsed time."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    return Progress(
        TextColumn("[progress.description]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console or err,
        transient=False,
    )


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
