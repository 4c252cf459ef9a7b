"""Running a campaign's chunks locally or on Dask, writing each as it finishes, resuming.

Only the driver (this process) writes files; workers return tables. A chunk file present is a
complete chunk (atomic writes), so an interrupted campaign (Ctrl-C, a killed worker, a lost
machine) loses at most the chunks in flight, and ``resume=True`` redoes exactly the missing ones.
"""

from __future__ import annotations

import contextlib
import os
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from ..errors import RovtrackError
from ..scheduler import check_scheduler as _check_scheduler
from ..scheduler import dask_session
from ..store.fingerprint import differences, identity_hash, listed
from ..store.provenance import provenance
from ..store.storage import stale_temporaries
from .plan import CampaignPlan, run_chunk
from .table import (
    CampaignError,
    DamagedManifest,
    chunk_path,
    combine_chunks,
    read_manifest,
    scan_chunks,
    write_chunk,
    write_manifest,
    write_results,
)

#: ``progress(done_rows, total_rows)``: called once before any work, then after every chunk.
ProgressCallback = Callable[[int, int], None]


@dataclass
class CampaignOutcome:
    """A finished campaign: its table and what this invocation did.

    ``damaged``: chunk files found damaged (or without a valid checksum) and recomputed, with
    the reason; ``manifest_rebuilt``: ``campaign.json`` was damaged and written anew.
    """

    out_dir: Path
    results: pd.DataFrame
    chunks_run: int
    chunks_reused: int
    damaged: dict[int, str] = field(default_factory=dict)
    manifest_rebuilt: bool = False


def check_campaign_budget(plan: CampaignPlan, out_dir: Path) -> None:
    """Refuse (:class:`CampaignError`) a campaign whose table cannot fit in memory or on disk,
    or that would take longer than :data:`rovtrack.budget.MAX_CAMPAIGN_SECONDS`; before any file
    is written or any per-chunk structure allocated."""
    from ..budget import campaign_budget, size
    from ..store.rundir import check_disk

    b = campaign_budget(plan)
    if b.problem is not None:
        raise CampaignError(
            f"--runs {plan.runs} × {len(plan.cases)} controller(s) = {plan.total} simulations "
            f"of {b.steps} steps: {b.problem}; use fewer --runs (at most about "
            f"{b.max_runs} fit)"
        )
    try:
        check_disk(out_dir, b.disk_bytes, f"the campaign ({plan.total} rows)")
    except RovtrackError as exc:
        raise CampaignError(f"{exc}; use fewer --runs (needs {size(b.disk_bytes)})") from None


def check_scheduler(scheduler: str | None) -> None:
    """``None``, ``"local"`` or a Dask address ``tcp://HOST:PORT`` (also tls://, ucx://, ...);
    :class:`CampaignError` otherwise (see :func:`rovtrack.scheduler.check_scheduler`)."""
    _check_scheduler(scheduler, CampaignError)


def prepare(plan: CampaignPlan, out_dir: Path, resume: bool) -> set[int]:
    """Check ``out_dir`` against ``plan``, write the manifest; return the chunks already done.

    Raises
    ------
    CampaignError
        ``out_dir`` holds a campaign and ``resume`` is false, or it holds a different campaign.
    """
    return _prepare(plan, Path(out_dir), resume)[0]


def _new_manifest(plan: CampaignPlan, identity: dict[str, Any]) -> dict[str, Any]:
    return {
        "parameters": identity,
        "identity_sha256": identity_hash(identity),
        "n_chunks": plan.n_chunks,
        "rows": plan.total,
        "columns": plan.columns(),
        "complete": False,
        "provenance": provenance(),
    }


def _prepare(plan: CampaignPlan, out_dir: Path, resume: bool):
    """``(done chunks, damaged chunks, manifest created?, manifest rebuilt?)``."""
    identity = plan.identity()
    key = identity_hash(identity)
    sizes = plan.chunk_sizes()
    try:
        manifest = read_manifest(out_dir)
    except DamagedManifest as exc:
        if not resume:
            raise CampaignError(
                f"{exc}; rerun with --resume to rebuild it from the chunks, or choose another --out"
            ) from None
        scan = scan_chunks(out_dir, plan.n_chunks, sizes, key)
        if scan.foreign:
            raise CampaignError(
                f"{exc}, and the chunks in {out_dir / 'chunks'} belong to another campaign "
                f"(e.g. chunk {scan.foreign[0]}): cannot resume; choose another --out"
            ) from None
        write_manifest(out_dir, _new_manifest(plan, identity))
        return scan.done, scan.damaged, False, True
    if manifest is not None:
        if not resume:
            raise CampaignError(
                f"{out_dir}: already holds a campaign; pass --resume to continue it, "
                "or choose another --out"
            )
        diff = differences(manifest.get("parameters", {}), identity, "campaign")
        if diff:
            raise CampaignError(
                f"{out_dir}: cannot resume, the campaign there has different parameters: "
                f"{listed(diff)} (see {out_dir / 'campaign.json'})"
            )
        scan = scan_chunks(out_dir, plan.n_chunks, sizes, key)
        scan.damaged.update(dict.fromkeys(scan.foreign, "belongs to another campaign"))
        return scan.done, scan.damaged, False, False
    write_manifest(out_dir, _new_manifest(plan, identity))
    return set(), {}, True, False


def _forget(out_dir: Path, existed: bool) -> None:
    """Remove what a campaign that wrote no chunk left (so that a retry is not refused)."""
    (out_dir / "campaign.json").unlink(missing_ok=True)
    for folder in (out_dir / "chunks", out_dir) if not existed else (out_dir / "chunks",):
        with contextlib.suppress(OSError):
            folder.rmdir()  # only if empty


def _run_local(plan, todo, engine, workers, write) -> None:
    threads = workers or os.cpu_count() or 1
    for c in todo:
        write(c, run_chunk(plan, c, engine=engine, workers=threads))


def _run_dask(plan, todo, engine, client, write) -> None:
    from dask.distributed import as_completed

    tag = uuid.uuid4().hex[:12]
    shared = client.scatter(plan, broadcast=True)
    futures = [
        client.submit(run_chunk, shared, c, engine, 1, key=f"rovtrack-chunk-{c:06d}-{tag}")
        for c in todo
    ]
    chunk_of = {f.key: c for f, c in zip(futures, todo, strict=True)}
    try:
        for future in as_completed(futures):
            write(chunk_of[future.key], future.result())
            future.release()
    except BaseException:
        client.cancel(futures)
        raise


def run_campaign(
    plan: CampaignPlan,
    out_dir: Path,
    *,
    resume: bool = False,
    engine: str | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    client: Any = None,
    progress: ProgressCallback | None = None,
    on_chunk_written: Callable[[int], None] | None = None,
) -> CampaignOutcome:
    """Run (or continue) a campaign and write its table to ``out_dir``.

    Parameters
    ----------
    plan : what to compute.
    out_dir : the campaign directory (``campaign.json``, ``chunks/``, ``results.parquet``).
    resume : continue the campaign already in ``out_dir`` (same parameters), redoing only
        the chunks without a file.
    engine : batch engine name; default the fastest available.
    workers : local: threads of the batch engine (default all cores); ``scheduler="local"``:
        number of worker processes of the ``LocalCluster`` (default all cores).
    scheduler : ``None`` runs in this process; ``"local"`` starts a Dask ``LocalCluster`` on
        127.0.0.1; ``"tcp://host:port"`` uses a running Dask scheduler.
    client : an existing ``dask.distributed.Client`` to use instead of ``scheduler``.
    progress : called as ``progress(done_rows, total_rows)``.
    on_chunk_written : called with the chunk number after each chunk file is in place.

    Returns
    -------
    CampaignOutcome
    """
    out_dir = Path(out_dir)
    check_campaign_budget(plan, out_dir)  # before any file or per-chunk list exists
    check_scheduler(scheduler)
    try:
        existed = out_dir.exists()
        out_dir.mkdir(parents=True, exist_ok=True)
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc)
        raise CampaignError(f"{out_dir}: cannot be created ({reason})") from None
    if not out_dir.is_dir():
        raise CampaignError(f"{out_dir}: exists and is not a directory")
    done, damaged, created, rebuilt = _prepare(plan, out_dir, resume)
    if resume:  # a chunk half-written by a killed run; another live process's are kept
        for stale in stale_temporaries(out_dir / "chunks"):
            stale.unlink(missing_ok=True)
    key = identity_hash(plan.identity())
    todo = [c for c in range(plan.n_chunks) if c not in done]
    sizes = plan.chunk_sizes()
    finished = sum(sizes[c] for c in done)
    written = 0
    if progress is not None:
        progress(finished, plan.total)

    def write(chunk: int, frame: pd.DataFrame) -> None:
        nonlocal finished, written
        write_chunk(out_dir, chunk, frame, key, chunk_size=plan.chunk_size)
        written += 1
        finished += len(frame)
        if on_chunk_written is not None:
            on_chunk_written(chunk)
        if progress is not None:
            progress(finished, plan.total)

    try:
        if todo:
            if client is not None:
                _run_dask(plan, todo, engine, client, write)
            elif scheduler is not None:
                with dask_session(scheduler, workers) as own_client:
                    _run_dask(plan, todo, engine, own_client, write)
            else:
                _run_local(plan, todo, engine, workers, write)
    except BaseException:
        if created and written == 0 and not any(chunk_path(out_dir, c).exists() for c in todo):
            _forget(out_dir, existed)
        raise

    results = combine_chunks(out_dir, plan.n_chunks, sizes, key)
    if len(results) != plan.total:
        raise CampaignError(f"{out_dir}: {len(results)} rows in the chunks, expected {plan.total}")
    write_results(out_dir, results)
    manifest = read_manifest(out_dir) or {}
    manifest.pop("format", None)
    manifest["complete"] = True
    write_manifest(out_dir, manifest)
    return CampaignOutcome(
        out_dir, results, len(todo), len(done), damaged=damaged, manifest_rebuilt=rebuilt
    )
