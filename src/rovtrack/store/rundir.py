"""A run directory is one whole run: built in a temporary sibling, then renamed into place.

``rovtrack run --out DIR`` (and every run directory of ``rovtrack reproduce``) goes through
:class:`StagedDirectory`:

1. Before the simulation starts, ``DIR`` is checked (:func:`check_output_dir`): it must not be a
   file, nor lie under a file, nor be a directory holding anything but a run's own files (so
   nothing of the user's is ever replaced), its parent must be writable, and its file system must
   have room for the estimated output. Problems are :class:`OutputError` (exit status 2).
2. The files are written into a hidden sibling ``.DIR.tmp-<pid>-<random>`` that this process holds
   an exclusive ``flock`` on while it lives.
3. :meth:`StagedDirectory.commit` renames the sibling into place, under an ``flock`` of the parent
   directory so that concurrent runs on one ``DIR`` commit one after another: the last complete
   run wins, and ``DIR`` always holds the files of exactly one run. When ``DIR`` exists, the two
   directories are swapped in one atomic ``renameat2(RENAME_EXCHANGE)`` (Linux) and the old run
   is then removed; elsewhere the old run is first renamed aside to ``.DIR.old-<pid>-<random>``
   (a reader may then briefly find no ``DIR``, never a mix).
4. A run that fails, diverges or is interrupted removes its sibling; a killed one (``kill -9``)
   leaves it, and the next run in the same parent directory removes every such leftover whose
   owner is gone (its ``flock`` is free and its process is dead, or it is older than an hour).
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import secrets
import shutil
import sys
import time
from pathlib import Path

from ..budget import size
from ..errors import ScenarioError
from .storage import process_alive

try:  # POSIX; without it (Windows) liveness falls back to the pid in the name
    import fcntl
except ImportError:  # pragma: no cover
    fcntl = None  # type: ignore[assignment]

#: The files ``rovtrack run`` writes into a run directory (``files``: the files the scenario
#: read besides itself, :mod:`rovtrack.store.kept_files`).
RUN_FILES = (
    "metrics.json",
    "run.json",
    "scenario.toml",
    "timeseries.parquet",
    "timeseries.csv",
    "files",
)
#: What else may be in a run directory that a new run replaces (``rovtrack plot``'s default).
REPLACEABLE = (*RUN_FILES, "figures")
#: Hidden temporaries: ours (``.NAME.tmp-PID-HEX``, ``.NAME.old-PID-HEX``) and the per-file
#: temporaries of :func:`rovtrack.store.storage._atomic` (``.FILE.XXXX.tmp``).
_STAGE_RE = re.compile(r"^\..+\.(?:tmp|old)-(\d+)-[0-9a-f]{8}$")
_FILE_TMP_RE = re.compile(r"^\..+\.tmp$")
#: A leftover whose pid is alive (reused) but whose lock is free is removed after this long, s.
STALE_AGE = 3600.0


class OutputError(ScenarioError):
    """An output directory (``--out``) that cannot be used: exit status 2, like bad input."""

    def __init__(self, path: Path | str, reason: str) -> None:
        super().__init__(str(path), "", reason)


def _is_replaceable(directory: Path) -> bool:
    """Whether ``directory`` holds nothing but (parts of) a rovtrack run."""
    try:
        names = os.listdir(directory)
    except OSError:
        return False
    return all(n in REPLACEABLE or _FILE_TMP_RE.match(n) for n in names)


def _reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def check_output_dir(target: Path) -> None:
    """Raise :class:`OutputError` when ``target`` cannot become a run directory; creates nothing.

    Refused: an existing file; a path under a file; a directory holding other files than a run's
    (:data:`REPLACEABLE`); a parent directory that cannot be written; a path the system rejects
    (too long, a NUL byte, ...).
    """
    target = Path(target)
    try:
        _check_output_dir(target)
    except (OSError, ValueError) as exc:  # ENAMETOOLONG, ELOOP, embedded NUL, ...
        reason = getattr(exc, "strerror", None) or str(exc)
        raise OutputError(target, f"cannot be used ({reason})") from None


def _check_output_dir(target: Path) -> None:
    if target.exists() or target.is_symlink():
        if not target.is_dir():
            raise OutputError(target, "exists and is not a directory: choose another --out")
        if not _is_replaceable(target):
            raise OutputError(
                target,
                "exists and holds files that are not a rovtrack run's (a new run replaces the "
                "whole directory): choose another --out, or empty it",
            )
    probe = target.parent
    while not probe.exists():
        if probe == probe.parent:
            break
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise OutputError(target, f"cannot be created: {probe} is a file, not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise OutputError(target, f"cannot be created: {probe} is not writable")


def _lock(fd: int, blocking: bool) -> bool:
    if fcntl is None:  # pragma: no cover
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | (0 if blocking else fcntl.LOCK_NB))
    except BlockingIOError:
        return False
    except OSError:  # a file system without flock: treat as unlocked
        return True
    return True


def remove_stale(parent: Path) -> list[Path]:
    """Remove the leftover staging directories in ``parent`` of processes that are gone.

    Returns the paths removed. A staging directory is left alone while its owner holds its lock.
    """
    removed: list[Path] = []
    try:
        entries = list(os.scandir(parent))
    except OSError:
        return removed
    for entry in entries:
        match = _STAGE_RE.match(entry.name)
        if not match or not entry.is_dir(follow_symlinks=False):
            continue
        path = Path(entry.path)
        try:
            fd = os.open(path, os.O_RDONLY)
        except OSError:
            continue
        try:
            if not _lock(fd, blocking=False):
                continue  # its owner is alive and running
            try:
                age = time.time() - entry.stat(follow_symlinks=False).st_mtime
            except OSError:
                continue
            if process_alive(int(match.group(1))) and age < STALE_AGE:
                continue  # just being created (not yet locked), or a reused pid: not yet
            shutil.rmtree(path, ignore_errors=True)
            removed.append(path)
        finally:
            os.close(fd)
    return removed


_RENAME_EXCHANGE = 2


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux ``renameat2``); ``False`` when not supported here."""
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd = -100
    if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(code, os.strerror(code), str(b))


def check_disk(directory: Path, needed: int, what: str) -> None:
    """:class:`OutputError` when the file system of ``directory`` has less than ``needed`` free."""
    probe = Path(directory)
    try:
        while not probe.exists() and probe != probe.parent:
            probe = probe.parent
        free = shutil.disk_usage(probe).free
    except (OSError, ValueError):  # the path itself is unusable: reported where it is created
        return
    if needed > free:
        raise OutputError(
            directory, f"{what} needs about {size(needed)} of disk, only {size(free)} free"
        )


class StagedDirectory:
    """Build a directory in a hidden sibling and :meth:`commit` it into place as a whole.

    Use as a context manager: entering checks ``target`` (:func:`check_output_dir`), removes
    stale leftovers and creates the sibling (:attr:`path`); leaving without :meth:`commit` (an
    error, a divergence, Ctrl-C) removes the sibling.

    Parameters
    ----------
    target : the directory to create or replace.
    needed_bytes : estimated size of what will be written (refused if the disk has less free).
    """

    def __init__(self, target: Path, needed_bytes: int = 0) -> None:
        target = Path(target)
        # a symlink is followed: the directory it points to is the one replaced
        self.target = target.resolve() if target.is_symlink() else target
        self.needed_bytes = needed_bytes
        self.path: Path | None = None
        self._fd: int | None = None
        self.committed = False

    # -- setup ----------------------------------------------------------------------------
    def __enter__(self) -> StagedDirectory:
        check_output_dir(self.target)
        parent = self.target.parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(self.target, f"cannot be created: {_reason(exc)}") from None
        remove_stale(parent)
        name = f".{self.target.name}.tmp-{os.getpid()}-{secrets.token_hex(4)}"
        stage = parent / name
        try:
            stage.mkdir()
            self._fd = os.open(stage, os.O_RDONLY)
        except OSError as exc:
            shutil.rmtree(stage, ignore_errors=True)
            raise OutputError(self.target, f"cannot be written: {_reason(exc)}") from None
        _lock(self._fd, blocking=True)
        self.path = stage
        if self.needed_bytes:
            try:
                check_disk(self.target, self.needed_bytes, "the run")
            except BaseException:
                self.__exit__(None, None, None)
                raise
        return self

    def __exit__(self, *exc_info) -> None:
        try:
            if not self.committed and self.path is not None:
                shutil.rmtree(self.path, ignore_errors=True)
        finally:
            if self._fd is not None:
                os.close(self._fd)
                self._fd = None

    # -- commit ---------------------------------------------------------------------------
    def commit(self) -> Path:
        """Put the staged directory in place of ``target`` (see the module docstring)."""
        if self.path is None:
            raise RuntimeError("StagedDirectory.commit() outside its `with` block")
        parent = self.target.parent
        with _parent_lock(parent):
            if self.target.exists() or self.target.is_symlink():
                if not self.target.is_dir() or not _is_replaceable(self.target):
                    raise OutputError(
                        self.target, "appeared while the run was going and is not a run: kept"
                    )
                if _exchange(self.path, self.target):
                    old = self.path  # now holds the previous run
                else:
                    old = parent / f".{self.target.name}.old-{os.getpid()}-{secrets.token_hex(4)}"
                    os.rename(self.target, old)
                    os.rename(self.path, self.target)
            else:
                os.rename(self.path, self.target)
                old = None
            self.committed = True
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
        return self.target


@contextlib.contextmanager
def _parent_lock(parent: Path):
    try:
        fd = os.open(parent, os.O_RDONLY)
    except OSError:
        yield
        return
    try:
        _lock(fd, blocking=True)
        yield
    finally:
        os.close(fd)
