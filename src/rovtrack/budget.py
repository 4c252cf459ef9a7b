"""What a run or a campaign will cost, estimated before any work starts; refusing what won't fit.

A single run keeps its whole time series in memory (one row per step, ``docs/notation.md``):
``41 + 3 m`` float64 columns and ``m`` boolean columns for ``m`` thrusters (528 bytes a step for
the 8-thruster vehicle). Measured peak memory of ``rovtrack run`` is about
:data:`PEAK_FACTOR` times that (engine buffers, the result, the Arrow table being written), plus
the interpreter and its libraries (:data:`BASE_BYTES`). A run is refused when that peak exceeds
the memory this process may use: the smallest of ``MemAvailable`` (``/proc/meminfo``), the cgroup
limit and ``RLIMIT_AS``.

A campaign keeps one row per simulation (a few hundred bytes) and writes each chunk as it
finishes; its cost is ``runs × controllers`` simulations of ``steps`` each (see
:func:`campaign_budget`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from .errors import ScenarioError

#: Peak memory of a run / size of its time series (measured: 1.25 GB for 10^6 steps).
PEAK_FACTOR = 2.5
#: Memory of the interpreter with numpy, numba, pyarrow loaded, bytes.
BASE_BYTES = 250 * 2**20
#: Memory kept free beyond the estimate (later imports, the metrics, the JSON files), bytes.
MARGIN_BYTES = 100 * 2**20
#: Bytes of a Parquet time series per in-memory byte (floats barely compress; measured 0.84).
PARQUET_FACTOR = 0.9
#: Simulated steps per second of the slowest engine ("python", measured ~7000/s); used only to
#: word the time estimate of campaigns, never to refuse a single run.
SLOW_STEPS_PER_SECOND = 5_000.0
#: Steps per second of the compiled engine on one core (measured ~200 000/s).
FAST_STEPS_PER_SECOND = 150_000.0


def size(n: float) -> str:
    """``n`` bytes in words: ``"1.2 GiB"``."""
    for unit, scale in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{int(n)} B"


def timeseries_row_bytes(n_thrusters: int, dof: int = 4) -> int:
    """Bytes of one row of the in-memory time series (with the observer's columns).

    ``t``, ten series of ``dof`` values (eta, nu, eta_d, eta_d_dot, error, tau_c, tau_T,
    tau_d, eta_meas, nu_meas), two of 4 (tau_L, tau_hat_L), the current (3) and three of ``m``
    floats (u_cmd, u, u_del), plus ``m`` flags.
    """
    return (1 + 10 * dof + 11 + 3 * n_thrusters) * 8 + n_thrusters


def _read_int(path: str) -> int | None:
    try:
        text = Path(path).read_text().strip()
    except OSError:
        return None
    return int(text) if text.isdigit() else None


def _own_address_space() -> int:
    """This process's virtual memory size (what ``RLIMIT_AS`` counts), bytes; 0 if unknown."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return 0


def available_memory() -> int | None:
    """Bytes this process may still allocate (best estimate), or ``None`` if unknown."""
    limits: list[int] = []
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemAvailable:"):
                limits.append(int(line.split()[1]) * 1024)
    except (OSError, ValueError, IndexError):
        pass
    cgroup = _read_int("/sys/fs/cgroup/memory.max")  # cgroup v2 ("max" = none)
    if cgroup is None:
        cgroup = _read_int("/sys/fs/cgroup/memory/memory.limit_in_bytes")  # cgroup v1
    if cgroup is not None and cgroup < 2**60:
        used = _read_int("/sys/fs/cgroup/memory.current") or 0
        limits.append(max(cgroup - used, 0))
    try:
        import resource

        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
        if soft not in (resource.RLIM_INFINITY, -1) and soft > 0:
            limits.append(max(soft - _own_address_space(), 0))
    except (ImportError, OSError, ValueError):
        pass
    if not limits and hasattr(os, "sysconf"):
        try:
            limits.append(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
        except (OSError, ValueError):
            pass
    return min(limits) if limits else None


@dataclass(frozen=True)
class RunBudget:
    """The estimated cost of one run."""

    steps: int
    timeseries_bytes: int
    peak_bytes: int
    file_bytes: int

    def describe(self) -> str:
        return f"{self.steps} steps, time series {size(self.timeseries_bytes)}"


def run_budget(scenario) -> RunBudget:
    """The estimated memory and output size of one run of ``scenario``."""
    steps = int(scenario.steps)
    row = timeseries_row_bytes(len(scenario.vehicle.thrusters), scenario.vehicle.dof)
    series = steps * row
    return RunBudget(
        steps=steps,
        timeseries_bytes=series,
        peak_bytes=int(PEAK_FACTOR * series) + BASE_BYTES,
        file_bytes=int(PARQUET_FACTOR * series),
    )


def check_run_budget(scenario, available: int | None = None) -> RunBudget:
    """The cost of one run; :class:`ScenarioError` (exit 2) when it cannot fit in memory.

    Parameters
    ----------
    scenario : a loaded :class:`~rovtrack.scenario.Scenario`.
    available : bytes that may be used; default :func:`available_memory`.
    """
    budget = run_budget(scenario)
    limit = available_memory() if available is None else available
    need = budget.peak_bytes - BASE_BYTES + MARGIN_BYTES  # the interpreter is already loaded
    if limit is not None and need > limit:
        row = budget.timeseries_bytes / budget.steps
        fit = max((limit - MARGIN_BYTES) / PEAK_FACTOR / row, 0)
        raise ScenarioError(
            scenario.source,
            "duration",
            f"{budget.steps} steps need a {size(budget.timeseries_bytes)} time series "
            f"(about {size(budget.peak_bytes)} of memory in all), more than the "
            f"{size(limit)} available: reduce duration or increase dt (at most about "
            f"{float(f'{fit:.2g}'):.0f} steps fit)",
        )
    return budget


#: A campaign estimated to take longer than this (on every core, compiled engine) is refused, s.
MAX_CAMPAIGN_SECONDS = 366 * 86400.0
#: Memory of one table row beyond its float columns (pandas strings, index), bytes.
ROW_OVERHEAD_BYTES = 200


@dataclass(frozen=True)
class CampaignBudget:
    """The estimated cost of a campaign; ``problem`` says why it cannot run, if it cannot."""

    steps: int
    rows: int
    memory_bytes: int
    disk_bytes: int
    seconds: float
    problem: str | None
    max_runs: int


def campaign_budget(plan, available: int | None = None, cores: int | None = None):
    """The memory (the whole table is combined in memory at the end), disk (chunks plus
    ``results.parquet``) and time a campaign needs, from its plan alone (nothing allocated)."""
    steps = int(plan.scenario.steps)
    rows = int(plan.total)
    cases = len(plan.cases)
    row_bytes = 8 * len(plan.columns()) + ROW_OVERHEAD_BYTES
    memory = 3 * rows * row_bytes + MARGIN_BYTES
    disk = 2 * rows * row_bytes
    cores = cores or os.cpu_count() or 1
    seconds = rows * steps / (FAST_STEPS_PER_SECOND * cores)
    limit = available_memory() if available is None else available
    problem = None
    fit_rows = [int(MAX_CAMPAIGN_SECONDS * FAST_STEPS_PER_SECOND * cores / max(steps, 1))]
    if limit is not None:
        fit_rows.append(max(int((limit - MARGIN_BYTES) / (3 * row_bytes)), 0))
        if memory > limit:
            problem = f"the table needs about {size(memory)} of memory, {size(limit)} available"
    if problem is None and seconds > MAX_CAMPAIGN_SECONDS:
        problem = f"about {seconds / 86400 / 365.25:.3g} years of computing on {cores} core(s)"
    return CampaignBudget(
        steps, rows, memory, disk, seconds, problem, max(min(fit_rows) // max(cases, 1), 0)
    )


#: Memory of one closed loop of a batch beyond its reference samples (packed arrays), bytes.
LOOP_OVERHEAD_BYTES = 64 * 1024


def check_tuning_budget(scenario, trials: int, plants: int, held_out: int, batch: int):
    """Why a tuning study cannot run (None: it can), from its sizes alone: one batch holds
    ``batch * plants`` closed loops in memory at once (each with its sampled reference, 8
    numbers per step), and the study simulates ``trials * plants + held_out`` plants."""
    steps = int(scenario.steps)
    loops = batch * max(plants, held_out)
    memory = loops * (steps * 8 * 8 + LOOP_OVERHEAD_BYTES) + MARGIN_BYTES
    limit = available_memory()
    if limit is not None and memory > limit:
        return (
            f"{plants} plants per trial (batch {batch}) need about {size(memory)} of memory, "
            f"{size(limit)} available"
        )
    cores = os.cpu_count() or 1
    seconds = (trials * plants + 2 * held_out) * steps / (FAST_STEPS_PER_SECOND * cores)
    if seconds > MAX_CAMPAIGN_SECONDS:
        return f"about {seconds / 86400 / 365.25:.3g} years of computing on {cores} core(s)"
    return None
