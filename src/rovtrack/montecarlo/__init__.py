"""Monte Carlo robustness campaigns and gain sweeps on top of :func:`rovtrack.sim.batch.run_batch`.

Modules, one job each: :mod:`.sampling` (a run's parameters from ``(seed, index)``), :mod:`.plan`
(rows, chunks, one chunk's computation), :mod:`.table` (Parquet chunks, manifest),
:mod:`.campaign` (local or Dask execution, resume), :mod:`.summary` (summary.md and figures),
:mod:`.sweep` (gain grids), :mod:`.commands` (the ``mc`` and ``sweep`` CLI commands).
See docs/montecarlo.md.
"""

from __future__ import annotations

from .._lazy import lazy_exports

_EXPORTS: dict[str, str] = {
    "CampaignError": "table",
    "CampaignOutcome": "campaign",
    "CampaignPlan": "plan",
    "Case": "plan",
    "DEFAULT_CHUNK_SIZE": "plan",
    "RunParameters": "sampling",
    "build_run": "sampling",
    "nominal_run": "sampling",
    "perturbed_scenario": "sampling",
    "run_campaign": "campaign",
    "run_chunk": "plan",
    "sample_run": "sampling",
}

__all__ = sorted(_EXPORTS)

__getattr__ = lazy_exports(__name__, _EXPORTS)
