"""Running a campaign's chunks locally or on Dask, writing each as it finishes, resuming.

Only the driver (this process) writes files; workers return tables. A chunk file present is a
complete chunk (atomic writes), so an interrupted campaign (Ctrl-C, a killed worker, a lost
machine) loses at most the chunks in flight, and ``resume=True`` redoes exactly the missing ones.
"""

from __future__ import annotations

import os
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from ..provenance import provenance
from .plan import CampaignPlan, run_chunk
from .table import (
    CampaignError,
    combine_chunks,
    finished_chunks,
    read_manifest,
    write_chunk,
    write_manifest,
    write_results,
)

#: ``progress(done_rows, total_rows)``: called once before any work, then after every chunk.
ProgressCallback = Callable[[int, int], None]


@dataclass
class CampaignOutcome:
    """A finished campaign: its table and what this invocation did."""

    out_dir: Path
    results: pd.DataFrame
    chunks_run: int
    chunks_reused: int


def _differences(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    out = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key), new.get(key)
        if a == b:
            continue
        simple = all(v is None or isinstance(v, (int, float, str)) for v in (a, b))
        out.append(f"{key} (campaign: {a!r}, now: {b!r})" if simple else key)
    return out


def prepare(plan: CampaignPlan, out_dir: Path, resume: bool) -> set[int]:
    """Check ``out_dir`` against ``plan``, write the manifest; return the chunks already done.

    Raises
    ------
    CampaignError
        ``out_dir`` holds a campaign and ``resume`` is false, or it holds a different campaign.
    """
    out_dir = Path(out_dir)
    manifest = read_manifest(out_dir)
    identity = plan.identity()
    if manifest is not None:
        if not resume:
            raise CampaignError(
                f"{out_dir}: already holds a campaign; pass --resume to continue it, "
                "or choose another --out"
            )
        diff = _differences(manifest.get("parameters", {}), identity)
        if diff:
            raise CampaignError(
                f"{out_dir}: cannot resume, the campaign there has different parameters: "
                f"{', '.join(diff)} (see {out_dir / 'campaign.json'})"
            )
        done = finished_chunks(out_dir, plan.n_chunks, plan.chunk_sizes())
    else:
        done = set()
        write_manifest(
            out_dir,
            {
                "parameters": identity,
                "n_chunks": plan.n_chunks,
                "rows": plan.total,
                "columns": plan.columns(),
                "complete": False,
                "provenance": provenance(),
            },
        )
    return done


def _run_local(plan, todo, engine, workers, write) -> None:
    threads = workers or os.cpu_count() or 1
    for c in todo:
        write(c, run_chunk(plan, c, engine=engine, workers=threads))


def _dask_client(scheduler: str, workers: int | None):
    from dask.distributed import Client, LocalCluster

    if scheduler == "local":
        cluster = LocalCluster(
            n_workers=workers or os.cpu_count() or 1,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        )
        return Client(cluster), cluster
    return Client(scheduler), None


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
    done = prepare(plan, out_dir, resume)
    todo = [c for c in range(plan.n_chunks) if c not in done]
    sizes = plan.chunk_sizes()
    finished = sum(sizes[c] for c in done)
    if progress is not None:
        progress(finished, plan.total)

    def write(chunk: int, frame: pd.DataFrame) -> None:
        nonlocal finished
        write_chunk(out_dir, chunk, frame)
        finished += len(frame)
        if on_chunk_written is not None:
            on_chunk_written(chunk)
        if progress is not None:
            progress(finished, plan.total)

    if todo:
        if client is not None:
            _run_dask(plan, todo, engine, client, write)
        elif scheduler is not None:
            own_client, cluster = _dask_client(scheduler, workers)
            try:
                _run_dask(plan, todo, engine, own_client, write)
            finally:
                own_client.close()
                if cluster is not None:
                    cluster.close()
        else:
            _run_local(plan, todo, engine, workers, write)

    results = combine_chunks(out_dir, plan.n_chunks)
    if len(results) != plan.total:
        raise CampaignError(f"{out_dir}: {len(results)} rows in the chunks, expected {plan.total}")
    write_results(out_dir, results)
    manifest = read_manifest(out_dir) or {}
    manifest.pop("format", None)
    manifest["complete"] = True
    write_manifest(out_dir, manifest)
    return CampaignOutcome(out_dir, results, len(todo), len(done))
