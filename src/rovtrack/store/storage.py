"""Writing and reading run directories, atomically.

A run directory holds ``metrics.json``, ``timeseries.parquet`` (or ``.csv``), ``run.json``
(provenance: scenario, controller, engine, versions, date) and ``scenario.toml`` (a copy of the
file that was run). Every file is written to a temporary name in the same directory and renamed
into place, so a reader never sees half a file and an interrupted write leaves nothing behind.
"""

from __future__ import annotations

import json
import os
import re
import tempfile
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import RovtrackError
from ..sim.result import SimResult

TIMESERIES_FORMATS = ("parquet", "csv")


class RunDirectoryError(RovtrackError, FileNotFoundError):
    """A directory is not a (complete) rovtrack run."""


#: A temporary of :func:`_atomic`: ``.NAME.PID-RANDOM.tmp`` (the writer's process id).
_TEMPORARY_RE = re.compile(r"^\..+\.(\d+)-[A-Za-z0-9_]+\.tmp$")
#: A temporary without a process id (rovtrack 0.2) is taken as stale after this long, s.
UNOWNED_STALE_AGE = 3600.0


def process_alive(pid: int) -> bool:
    """Whether process ``pid`` runs on this machine (this one included)."""
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # EPERM: alive, someone else's
        return True
    return True


def stale_temporaries(folder: Path) -> list[Path]:
    """The temporaries of :func:`_atomic` in ``folder`` whose writer is gone: its process id
    is not alive (or, for a temporary without one, it is older than
    :data:`UNOWNED_STALE_AGE`). Another process's file in the making is never among them."""
    import time

    stale = []
    try:
        names = sorted(os.listdir(folder))
    except OSError:
        return stale
    for name in names:
        if not (name.startswith(".") and name.endswith(".tmp")):
            continue
        match = _TEMPORARY_RE.match(name)
        if match is not None:
            if not process_alive(int(match.group(1))):
                stale.append(Path(folder) / name)
            continue
        try:
            age = time.time() - (Path(folder) / name).stat().st_mtime
        except OSError:
            continue
        if age > UNOWNED_STALE_AGE:
            stale.append(Path(folder) / name)
    return stale


@contextmanager
def ctrl_c_deferred():
    """Hold Ctrl-C back while the block runs (in the main thread), and deliver it at its end.

    For writes that belong together (a chunk and its checksum sidecar): a ``KeyboardInterrupt``
    between the two left a finished chunk that ``--resume`` could not verify and computed
    again. The block should be short (the writes, not the computation).
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread() or (
        signal.getsignal(signal.SIGINT) is not signal.default_int_handler
    ):
        yield
        return
    pending: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: pending.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if pending:
        raise KeyboardInterrupt


def _atomic(path: Path, write: Callable[[Path], None]) -> None:
    """Write ``path`` through ``write(tmp)`` into ``.NAME.PID-RANDOM.tmp`` beside it, then
    rename it into place (a reader never sees half a file)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.name}.{os.getpid()}-", suffix=".tmp", dir=path.parent
    )
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        write(tmp_path)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp_path, 0o666 & ~umask)
        os.replace(tmp_path, path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    return value


def write_json(path: Path, data: Any) -> None:
    """Write ``data`` as indented JSON, atomically."""
    text = json.dumps(_jsonable(data), indent=2, allow_nan=False) + "\n"
    _atomic(Path(path), lambda p: p.write_text(text, encoding="utf-8"))


def write_text(path: Path, text: str) -> None:
    """Write a text file atomically."""
    _atomic(Path(path), lambda p: p.write_text(text, encoding="utf-8"))


def _arrow_table(columns: dict[str, np.ndarray]):
    """A pyarrow table of float64 / bool columns, built from raw buffers.

    ``pa.array`` would import pandas (pyarrow checks for DataFrames), which costs ~0.4 s of every
    ``rovtrack run``; building from buffers does not.
    """
    import pyarrow as pa

    arrays = []
    for name, values in columns.items():
        values = np.asarray(values)
        if values.dtype == bool:
            bits = np.packbits(values, bitorder="little")
            arrays.append(
                pa.Array.from_buffers(pa.bool_(), values.size, [None, pa.py_buffer(bits)])
            )
        elif values.dtype == np.float64:
            data = np.ascontiguousarray(values)
            arrays.append(
                pa.Array.from_buffers(pa.float64(), data.size, [None, pa.py_buffer(data)])
            )
        else:
            raise TypeError(f"column {name}: unsupported dtype {values.dtype}")
    return pa.Table.from_arrays(arrays, names=list(columns))


def write_timeseries(path: Path, result: SimResult) -> Path:
    """Write one row per step; the format follows the suffix (``.parquet`` or ``.csv``).

    Written with pyarrow from raw buffers (no pandas import on the ``rovtrack run`` path);
    floats in the CSV round-trip exactly.
    """
    path = Path(path)
    if path.suffix == ".parquet":
        import pyarrow.parquet as pq

        table = _arrow_table(result.columns())
        _atomic(path, lambda p: pq.write_table(table, p))
    elif path.suffix == ".csv":
        import pyarrow.csv as pacsv

        table = _arrow_table(result.columns())
        _atomic(path, lambda p: pacsv.write_csv(table, p))
    else:
        raise ValueError(f"unknown time-series format {path.suffix!r} (use .parquet or .csv)")
    return path


def timeseries_path(run_dir: Path) -> Path:
    """The time-series file of a run directory, whichever format it was written in."""
    for fmt in TIMESERIES_FORMATS:
        candidate = Path(run_dir) / f"timeseries.{fmt}"
        if candidate.exists():
            return candidate
    raise RunDirectoryError(
        f"{run_dir}: no timeseries.parquet or timeseries.csv (not a run directory?)"
    )


def _read_json(run_dir: Path, name: str) -> dict[str, Any]:
    path = Path(run_dir) / name
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise RunDirectoryError(f"{run_dir}: no {name} (not a complete rovtrack run)") from None
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise RunDirectoryError(f"{run_dir}: {name} is damaged ({reason})") from None
    if not isinstance(data, dict):
        raise RunDirectoryError(f"{run_dir}: {name} is damaged (not a JSON object)")
    return data


def read_json_if_present(directory: Path, name: str) -> dict[str, Any] | None:
    """``directory/name`` as a JSON object, None when the file does not exist (an optional
    part of a run directory); :class:`RunDirectoryError` naming the file if it is damaged."""
    if not (Path(directory) / name).exists():
        return None
    return _read_json(directory, name)


def read_run(run_dir: Path) -> tuple[SimResult, dict[str, Any]]:
    """Load a run directory written by ``rovtrack run``: the result and its ``run.json``.

    Raises
    ------
    RunDirectoryError
        A file is missing, unreadable, truncated or not what ``rovtrack run`` writes.
    """
    import pandas as pd

    run_dir = Path(run_dir)
    if not (run_dir / "run.json").exists():
        raise RunDirectoryError(f"{run_dir}: no run.json (not a rovtrack run directory)")
    info = _read_json(run_dir, "run.json")
    meta = info.get("meta", {})
    if not isinstance(meta, dict):
        raise RunDirectoryError(f"{run_dir}: run.json is damaged (meta is not an object)")
    ts = timeseries_path(run_dir)
    try:
        frame = pd.read_parquet(ts) if ts.suffix == ".parquet" else pd.read_csv(ts)
        result = SimResult.from_frame(frame, meta)
    except Exception as exc:  # pyarrow / pandas errors of a truncated or foreign file
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise RunDirectoryError(
            f"{run_dir}: {ts.name} is damaged or incomplete ({type(exc).__name__}: {reason})"
        ) from None
    if result.eta is None or result.t.size == 0:
        raise RunDirectoryError(f"{run_dir}: {ts.name} is damaged or incomplete (no rows)")
    _check_finite(frame, run_dir / ts.name)
    return result, info


def _check_finite(frame, path: Path) -> None:
    """A run rovtrack wrote holds only finite numbers (a diverged run is never written): a
    NaN or infinity is a damaged or foreign file, named with its column and row."""
    import numpy as np

    values = frame.select_dtypes(include="number")
    bad = ~np.isfinite(values.to_numpy(dtype=float))
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise RunDirectoryError(
            f"{path}: column {values.columns[col]!r} holds a non-finite value at row {row} "
            f"({float(values.iat[row, col])!r}): not a time series rovtrack writes"
        )


def read_metrics(run_dir: Path) -> dict[str, Any]:
    """``metrics.json`` of a run directory; :class:`RunDirectoryError` if missing or damaged."""
    return _read_json(run_dir, "metrics.json")
