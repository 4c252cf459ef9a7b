"""The ``rovtrack`` console script: Ctrl-C at any moment ends it with exit 130 and one note.

The command line's modules (typer, rich, every command) take a noticeable fraction of a second
to import on a loaded machine; a ``KeyboardInterrupt`` raised while they load would otherwise
end in a traceback. This module imports nothing heavy itself.
"""

from __future__ import annotations

import sys

#: Exit status of an interrupted command (128 + SIGINT), as :mod:`rovtrack.console` uses.
_INTERRUPTED = 130


def main() -> int | None:
    """Load the command line, then run it (:func:`rovtrack.cli.main`); the exit status for the
    console script's ``sys.exit(main())`` when it ends without ``SystemExit``."""
    try:
        from .cli import main as run_command_line
    except BaseException as exc:
        if not _an_interrupt(exc):
            raise
        sys.stderr.write("rovtrack: note: interrupted (Ctrl-C)\n")
        return _INTERRUPTED
    return run_command_line()


def _an_interrupt(exc: BaseException | None) -> bool:
    """Whether ``exc`` is a ``KeyboardInterrupt`` or was raised by one. Python wraps what a
    descriptor's ``__set_name__`` raises in a ``RuntimeError``, so a Ctrl-C that lands while a
    module's class is created (e.g. the standard library's ``ipaddress`` with its
    ``cached_property``) arrives as a ``RuntimeError`` caused by the interrupt (seen in CI)."""
    seen = 0
    while exc is not None and seen < 16:
        if isinstance(exc, KeyboardInterrupt):
            return True
        exc = exc.__cause__ or exc.__context__
        seen += 1
    return False
