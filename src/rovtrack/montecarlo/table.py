"""The results table: one row per (run, case), stored as Parquet chunks written atomically.

A campaign directory holds

- ``campaign.json``: the manifest (the campaign's parameters, its chunk layout, provenance);
- ``chunks/chunk-000012.parquet``: the rows of chunk 12, each file written to a temporary name
  and renamed into place, so a chunk file present is a complete chunk;
- ``results.parquet``: every chunk combined, in row order, written once all chunks exist.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..errors import RovtrackError
from ..sim.result import AXES
from ..storage import _atomic, write_json

MANIFEST = "campaign.json"
CHUNKS = "chunks"
RESULTS = "results.parquet"
MANIFEST_FORMAT = "rovtrack-campaign/1"
_CHUNK_RE = re.compile(r"^chunk-(\d{6})\.parquet$")


class CampaignError(RovtrackError):
    """A campaign directory cannot be used as asked (exists, differs, incomplete)."""


def metric_columns(n_thrusters: int) -> list[str]:
    """The flattened metric columns, in table order."""
    cols = [f"rmse_{a}" for a in AXES] + [f"mean_{a}" for a in AXES]
    cols += [f"max_abs_error_{a}" for a in AXES]
    cols += ["tv_mean", "tv_per_second_mean"]
    cols += [f"tv_{j}" for j in range(1, n_thrusters + 1)]
    cols += [f"saturation_{j}" for j in range(1, n_thrusters + 1)]
    cols += [f"observer_rmse_{a}" for a in AXES]
    cols += ["effort", "steps", "duration"]
    return cols


def flatten_metrics(metrics: dict[str, Any], n_thrusters: int) -> dict[str, Any]:
    """One metrics dict of :func:`rovtrack.sim.batch.run_batch` as flat columns.

    A diverged run has NaN metrics, ``diverged = True`` and ``divergence_step``/``_time``/
    ``_reason``; a run without an observer has NaN ``observer_rmse_*``.
    """
    row: dict[str, Any] = dict.fromkeys(metric_columns(n_thrusters), math.nan)
    if metrics.get("diverged"):
        info = metrics.get("divergence") or {}
        row.update(
            diverged=True,
            divergence_step=float(info.get("step", math.nan)),
            divergence_time=float(info.get("time", math.nan)),
            divergence_reason=str(info.get("reason", "")),
        )
        return row
    for key in ("rmse", "mean", "max_abs_error"):
        row.update({f"{key}_{a}": metrics[key][a] for a in AXES})
    chat = metrics["chattering"]
    row["tv_mean"] = chat["tv_mean"]
    row["tv_per_second_mean"] = chat["tv_per_second_mean"]
    row.update({f"tv_{j + 1}": v for j, v in enumerate(chat["tv_per_thruster"])})
    row.update({f"saturation_{j + 1}": v for j, v in enumerate(metrics["saturation"])})
    if metrics.get("observer_rmse") is not None:
        row.update({f"observer_rmse_{a}": metrics["observer_rmse"][a] for a in AXES})
    row.update(effort=metrics["effort"], steps=metrics["steps"], duration=metrics["duration"])
    row.update(diverged=False, divergence_step=math.nan, divergence_time=math.nan)
    row["divergence_reason"] = ""
    return row


def rows_to_frame(rows: list[dict[str, Any]], columns: list[str]) -> pd.DataFrame:
    """Rows as a frame with exactly ``columns`` and stable dtypes (the same for every chunk)."""
    frame = pd.DataFrame.from_records(rows, columns=columns)
    for col in columns:
        if col in ("controller", "divergence_reason"):
            frame[col] = frame[col].astype(str)
        elif col in ("index", "seed", "point", "case"):
            frame[col] = frame[col].astype(np.int64)
        elif col == "diverged":
            frame[col] = frame[col].astype(bool)
        else:
            frame[col] = frame[col].astype(np.float64)
    return frame


def chunk_path(out_dir: Path, chunk: int) -> Path:
    """``DIR/chunks/chunk-000012.parquet``."""
    return Path(out_dir) / CHUNKS / f"chunk-{chunk:06d}.parquet"


def write_chunk(out_dir: Path, chunk: int, frame: pd.DataFrame) -> Path:
    """Write one chunk atomically (temporary file + rename)."""
    path = chunk_path(out_dir, chunk)
    _atomic(path, lambda p: frame.to_parquet(p, index=False))
    return path


def finished_chunks(out_dir: Path, n_chunks: int, sizes: Iterable[int]) -> set[int]:
    """Chunks whose file exists with the expected number of rows (others are to be redone)."""
    import pyarrow.parquet as pq

    sizes = list(sizes)
    done: set[int] = set()
    folder = Path(out_dir) / CHUNKS
    if not folder.is_dir():
        return done
    for path in folder.iterdir():
        match = _CHUNK_RE.match(path.name)
        if not match:
            continue
        c = int(match.group(1))
        if c >= n_chunks:
            continue
        try:
            rows = pq.read_metadata(path).num_rows
        except Exception:  # a foreign or damaged file: redo the chunk
            continue
        if rows == sizes[c]:
            done.add(c)
    return done


def combine_chunks(out_dir: Path, n_chunks: int) -> pd.DataFrame:
    """All chunk files concatenated in chunk order; every chunk must exist."""
    missing = [c for c in range(n_chunks) if not chunk_path(out_dir, c).exists()]
    if missing:
        raise CampaignError(f"{out_dir}: {len(missing)} chunk(s) missing, e.g. {missing[:5]}")
    frames = [pd.read_parquet(chunk_path(out_dir, c)) for c in range(n_chunks)]
    return pd.concat(frames, ignore_index=True)


def write_results(out_dir: Path, frame: pd.DataFrame) -> Path:
    """Write ``DIR/results.parquet`` atomically."""
    path = Path(out_dir) / RESULTS
    _atomic(path, lambda p: frame.to_parquet(p, index=False))
    return path


def read_manifest(out_dir: Path) -> dict[str, Any] | None:
    """The manifest of ``out_dir``, or ``None`` when there is none."""
    path = Path(out_dir) / MANIFEST
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise CampaignError(f"{path}: not valid JSON ({exc})") from None
    if data.get("format") != MANIFEST_FORMAT:
        raise CampaignError(f"{path}: not a rovtrack campaign manifest ({MANIFEST_FORMAT})")
    return data


def write_manifest(out_dir: Path, manifest: dict[str, Any]) -> None:
    """Write ``DIR/campaign.json`` atomically."""
    write_json(Path(out_dir) / MANIFEST, {"format": MANIFEST_FORMAT, **manifest})
