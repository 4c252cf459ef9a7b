"""Monte Carlo robustness campaigns and gain sweeps on top of :func:`rovtrack.sim.batch.run_batch`.

Modules, one job each: :mod:`.sampling` (a run's parameters from ``(seed, index)``), :mod:`.plan`
(rows, chunks, one chunk's computation), :mod:`.table` (Parquet chunks, manifest),
:mod:`.campaign` (local or Dask execution, resume), :mod:`.summary` (summary.md and figures),
:mod:`.sweep` (gain grids), :mod:`.commands` (the ``mc`` and ``sweep`` CLI commands).
See docs/montecarlo.md.
"""

from .campaign import CampaignOutcome, run_campaign
from .plan import DEFAULT_CHUNK_SIZE, CampaignPlan, Case, run_chunk
from .sampling import RunParameters, build_run, nominal_run, perturbed_scenario, sample_run
from .table import CampaignError

__all__ = [
    "DEFAULT_CHUNK_SIZE",
    "CampaignError",
    "CampaignOutcome",
    "CampaignPlan",
    "Case",
    "RunParameters",
    "build_run",
    "nominal_run",
    "perturbed_scenario",
    "run_campaign",
    "run_chunk",
    "sample_run",
]
