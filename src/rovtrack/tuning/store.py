"""The study store ``DIR/study.db``: checked before Optuna opens it, written by one process.

A tuning study is worth hours of simulation; this module gives it the guarantees a Monte Carlo
campaign has (docs/tuning.md, "The study store"):

- **Integrity on open** (:func:`check_database`): an existing ``study.db`` must be an SQLite
  database that passes ``PRAGMA integrity_check``, holds Optuna's tables and a study named
  :data:`STUDY_NAME`. A truncated, random, emptied or foreign file is refused naming the path,
  and is never written to (Optuna would otherwise start a new study in it, or fail with a
  traceback).
- **One writer** (:class:`StudyLock`): ``DIR/study.lock`` is held (``flock``) for as long as a
  study is open for writing; a second ``tune`` on the same ``--out`` is refused at once, naming
  the process that holds it.
- **Fingerprint**: the study's identity (:meth:`TuningPlan.identity
  <rovtrack.tuning.study.TuningPlan.identity>`) includes the resolved vehicle and the SHA-256 of
  every file the scenario reads (:mod:`rovtrack.store.fingerprint`), so ``--resume`` after the
  vehicle file changed is refused with each difference named
  (:func:`rovtrack.store.fingerprint.differences`).
"""

from __future__ import annotations

import os
import sqlite3
from pathlib import Path
from typing import Any

from ..errors import RovtrackError
from ..store.fingerprint import differences, listed

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None  # type: ignore[assignment]

#: The name of the Optuna study inside ``study.db``.
STUDY_NAME = "rovtrack-tune"
#: The tables of Optuna's RDB storage that a study database must hold.
OPTUNA_TABLES = frozenset({"studies", "trials", "trial_params", "trial_values", "version_info"})
DATABASE = "study.db"
LOCK = "study.lock"


class TuningError(RovtrackError, ValueError):
    """A tuning request that cannot be carried out (exit 2 in the CLI)."""


class StudyStoreError(TuningError):
    """``study.db`` cannot be used as asked: damaged, foreign, or held by another process
    (exit status 2; the file is left as it is)."""


def check_database(db: Path) -> None:
    """Refuse an existing ``db`` that is not an intact rovtrack study (read-only check).

    Raises :class:`StudyStoreError` naming ``db`` and what is wrong; opens nothing for writing.
    """
    db = Path(db)
    advice = "it is left as it is; choose another --out (or move it away)"
    try:
        size = db.stat().st_size
    except OSError as exc:
        raise StudyStoreError(f"{db}: cannot be read ({exc.strerror or exc})") from None
    if size == 0:
        raise StudyStoreError(f"{db}: empty file, not a study; {advice}")
    try:
        with open(db, "rb") as fh:
            header = fh.read(16)
    except OSError as exc:
        raise StudyStoreError(f"{db}: cannot be read ({exc.strerror or exc})") from None
    if header != b"SQLite format 3\x00":
        raise StudyStoreError(f"{db}: not an SQLite database; {advice}")
    try:
        connection = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
        try:
            verdict = connection.execute("PRAGMA integrity_check").fetchall()
            tables = {row[0] for row in connection.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table'"
            )}  # fmt: skip
            names = (
                {row[0] for row in connection.execute("SELECT study_name FROM studies")}
                if "studies" in tables
                else set()
            )
        finally:
            connection.close()
    except sqlite3.Error as exc:
        raise StudyStoreError(f"{db}: damaged database ({exc}); {advice}") from None
    if verdict != [("ok",)]:
        first = verdict[0][0] if verdict else "no answer"
        raise StudyStoreError(f"{db}: damaged database (integrity check: {first}); {advice}")
    missing = sorted(OPTUNA_TABLES - tables)
    if missing:
        raise StudyStoreError(
            f"{db}: not an Optuna study database (no table {', '.join(missing)}); {advice}"
        )
    if STUDY_NAME not in names:
        found = ", ".join(sorted(names)) or "none"
        raise StudyStoreError(f"{db}: holds no rovtrack study (studies in it: {found}); {advice}")


class StudyLock:
    """``DIR/study.lock``, held exclusively while a study is open for writing.

    The lock is the kernel's (``flock``): it is released when the holder exits, however it
    exits (``kill -9`` included), so a stale lock file never blocks a later run.
    """

    def __init__(self, out_dir: Path) -> None:
        self.path = Path(out_dir) / LOCK
        self._fd: int | None = None

    def __enter__(self) -> StudyLock:
        if fcntl is None:  # pragma: no cover
            return self
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "another process"
            os.close(fd)
            raise StudyStoreError(
                f"{self.path.parent}: the study is being written by process {holder}; wait for "
                "it to finish (or stop it), then --resume"
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode("ascii"), 0)
        self._fd = fd
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._fd is not None:
            os.close(self._fd)  # releases the lock
            self._fd = None


def open_study(plan, out_dir: Path, resume: bool):
    """Create ``out_dir/study.db`` (or, with ``resume``, reopen it after checking it is this
    plan's). Trials left running by a killed process stay as they are (:func:`run_tuning`
    finishes those whose gains were stored)."""
    import optuna

    out_dir = Path(out_dir)
    db = out_dir / DATABASE
    if db.exists():
        check_database(db)  # damaged or foreign: refused, never written to
        if not resume:
            raise TuningError(f"{out_dir}: holds a study already: use --resume or another --out")
    elif resume:
        raise TuningError(f"{out_dir}: no study.db to resume")
    prepare_out_dir(out_dir)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    storage = f"sqlite:///{db}"
    identity = plan.identity()
    try:
        study = optuna.create_study(
            study_name=STUDY_NAME, storage=storage, direction="minimize", load_if_exists=resume
        )
    except Exception as exc:  # a damaged or foreign SQLite file
        raise TuningError(f"{db}: cannot be opened as a study ({type(exc).__name__})") from None
    stored = study.user_attrs.get("identity")
    if stored is None and resume:
        raise StudyStoreError(f"{db}: the study there records no identity; choose another --out")
    if stored is None:
        study.set_user_attr("identity", identity)
    elif stored != identity:
        raise TuningError(
            f"{out_dir}: cannot resume, the study there differs in: "
            + listed(differences(stored, identity, "study"))
        )
    return study, storage


def prepare_out_dir(out_dir: Path) -> bool:
    """Create ``out_dir`` for a study; whether it was created (removed again if the study
    writes nothing). An existing file, or a path the system refuses, is a one-line error."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise TuningError(f"{out_dir}: exists and is not a directory: choose another --out")
    existed = out_dir.exists()
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise TuningError(f"{out_dir}: cannot be created ({exc.strerror or exc})") from None
    return not existed
