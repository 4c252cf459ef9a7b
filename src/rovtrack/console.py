"""The command line's consoles, exit statuses and one-line errors (shared by every command).

Library code never prints or exits; the commands turn rovtrack's typed errors into one line on
stderr and an exit status: 0 success; 2 bad input (scenario file, option); 3 the simulation
diverged; 1 any other error. Lines never wrap, at any terminal width.
"""

from __future__ import annotations

import atexit
import errno
import warnings
from contextlib import contextmanager

import typer
from rich.console import Console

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
    except RovtrackError as exc:  # ScenarioError 2, SimulationDiverged 3, any other 1
        one_line_error(str(exc))
        raise typer.Exit(_status_of(exc)) from None


def _status_of(exc: RovtrackError) -> int:
    if isinstance(exc, ScenarioError):
        return EXIT_BAD_INPUT
    return EXIT_DIVERGED if isinstance(exc, SimulationDiverged) else 1


def check_choice(value: str | None, choices, option: str) -> None:
    if value is not None and value not in choices:
        fail(f"{option}: unknown value {value!r} (expected one of: {', '.join(choices)})")


def fail(message: str, status: int = EXIT_BAD_INPUT):
    """Print ``rovtrack: error: message`` (one line) and exit with ``status``."""
    global _INTERRUPT_NOTED
    if status == EXIT_INTERRUPTED:  # the command said what was kept: no second note
        _INTERRUPT_NOTED = True
    one_line_error(message)
    raise typer.Exit(status)


_PLAIN = {"markup": False, "highlight": False, "soft_wrap": True}
#: Operating-system errors that mean "a path that cannot be used": bad input, exit status 2.
BAD_PATH_ERRNOS = {errno.ENAMETOOLONG, errno.ENOTDIR, errno.EISDIR, errno.ELOOP, errno.ENOENT}


def one_line_error(message: str) -> None:
    """``rovtrack: error: message`` on stderr, as one line whatever the message holds."""
    err.print(one_line(f"rovtrack: error: {message}"), **_PLAIN)


def interrupted_noted() -> bool:
    """Whether this command has already said it was interrupted (:func:`interrupted_note`)."""
    return _INTERRUPT_NOTED


def usage(message: str, command: str | None = None) -> None:
    """One line for a usage error: the message, and where to read the command's help."""
    where = f" (see: {command} --help)" if command else ""
    one_line_error(f"{' '.join(message.split())}{where}")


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
