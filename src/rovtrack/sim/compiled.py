"""The compiled engine: packs closed loops into the kernel's flat arrays and unpacks the results.

:func:`simulate_compiled` is a drop-in for :func:`rovtrack.sim.loop.simulate` (same
:class:`SimResult`, same ``meta``, same :class:`SimulationDiverged`); :func:`batch_metrics` is the
metrics-only batch behind :func:`rovtrack.sim.batch.run_batch` (``engine="compiled"``). The numba
code itself is in :mod:`rovtrack.sim._kernel`; the layout of the arrays is documented there and
in ``docs/engine.md``.

Only the components this module knows are compiled: DSMC, STDSMC, NDO-STDSMC; the paper-a,
paper-b and waypoints trajectories; cable-tms, sinusoid and constant disturbances (each in either
frame, any number of them summed); the pinv-clip and redistributed allocators. Anything else raises
:class:`UnsupportedByCompiledEngine`; ``engine="python"`` runs every loop.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from functools import lru_cache
from typing import Any

import numpy as np

from ..control.observer import NonlinearDisturbanceObserver
from ..control.sliding import DSMC, NDOSTDSMC, STDSMC
from ..disturbance import CableTMS, Constant, Sinusoid, SumOfDisturbances
from ..errors import RovtrackError, SimulationDiverged
from ..reference import PaperA, PaperB, Waypoints
from ..thrusters import PseudoInverseClipAllocator, RedistributedPseudoInverseAllocator
from . import _kernel as K
from .loop import ClosedLoop, DivergenceLimits, run_meta
from .result import SimResult

__all__ = [
    "PackedRuns",
    "UnsupportedByCompiledEngine",
    "batch_metrics",
    "batch_series",
    "pack",
    "simulate_compiled",
]


class UnsupportedByCompiledEngine(RovtrackError, TypeError):
    """A closed loop uses a component the compiled engine cannot run."""

    def __init__(self, what: str, obj: object) -> None:
        self.what = what
        self.obj = obj
        super().__init__(
            f"the compiled engine cannot run this closed loop: its {what} is a "
            f"{type(obj).__module__}.{type(obj).__qualname__}, which has no compiled "
            "counterpart; use the plain-Python engine (--engine python, engine='python')"
        )


_CONTROLLERS = {DSMC: K.CTRL_DSMC, STDSMC: K.CTRL_STDSMC, NDOSTDSMC: K.CTRL_NDO_STDSMC}
_ANTI_WINDUP = {"none": K.AW_NONE, "conditional": K.AW_CONDITIONAL}
_ALLOCATORS = {
    PseudoInverseClipAllocator: K.ALLOC_PINV_CLIP,
    RedistributedPseudoInverseAllocator: K.ALLOC_REDISTRIBUTED,
}
_GAIN_ORDER = ("gamma1", "gamma2", "rho1", "rho2", "rho3", "k", "K")
_ZEROS4 = np.zeros(4)
#: numba's thread pool takes one parallel launch at a time (the workqueue layer is not
#: re-entrant): batches from several Python threads queue here. Serial calls need no lock.
_POOL_LOCK = threading.Lock()


def _vec4(a) -> np.ndarray:
    if type(a) is np.ndarray and a.shape == (4,) and a.dtype == np.float64:
        return a  # the common case, without broadcast_to's overhead
    return np.broadcast_to(np.asarray(a, dtype=float), (4,))


def _model_pieces(model) -> list[np.ndarray]:
    return [model.mass, model.linear_damping, model.quadratic_damping, model.restoring]


def _trajectory_block(traj) -> tuple[int, list[np.ndarray], int]:
    """(tag, float pieces, number of knots) of a trajectory (``reference.py``)."""
    kind = type(traj)
    if kind is Waypoints:
        return K.TRAJ_WAYPOINTS, [traj.times, traj.poses.ravel()], traj.times.size
    if kind is PaperA:
        planar = traj._planar
        pieces = [planar.times, planar.poses.ravel(), PaperA._PSI, np.array([traj.depth_offset])]
        return K.TRAJ_PAPER_A, pieces, planar.times.size
    if kind is PaperB:
        planar = traj._planar
        return K.TRAJ_PAPER_B, [planar.times, planar.poses.ravel()], planar.times.size
    raise UnsupportedByCompiledEngine("trajectory", traj)


def _disturbance_block(part) -> tuple[int, int, list[np.ndarray]]:
    """(tag, frame tag, float pieces) of one disturbance (``disturbance.py``)."""
    kind = type(part)
    frame = K.FRAME_INERTIAL if getattr(part, "frame", None) == "inertial" else K.FRAME_BODY
    if kind is CableTMS:
        return K.DIST_CABLE, frame, [part.coefficients.ravel(), np.array([part.moment_arm])]
    if kind is Sinusoid:
        return K.DIST_SINUSOID, frame, [_vec4(part.amplitude), _vec4(part.omega), _vec4(part.phase)]
    if kind is Constant:
        return K.DIST_CONSTANT, frame, [_vec4(part.value)]
    raise UnsupportedByCompiledEngine("disturbance", part)


def _parts(disturbance) -> tuple:
    if type(disturbance) is SumOfDisturbances:
        for part in disturbance.parts:
            if type(part) is SumOfDisturbances:
                raise UnsupportedByCompiledEngine("disturbance (a nested sum)", part)
        return disturbance.parts
    return (disturbance,)


@lru_cache(maxsize=64)
def pairwise_program(count: int) -> np.ndarray:
    """numpy's pairwise summation tree over ``count`` contiguous values, as a program.

    ``numpy.sum`` of a contiguous float64 array sums blocks of at most 128 values (8 interleaved
    lanes) and adds the halves of larger ranges recursively (split at ``n/2`` rounded down to a
    multiple of 8). The kernel streams the effort ``Σ|u|`` through this tree so that it equals
    ``np.abs(u).sum()`` bit for bit. Post order: a positive entry is a leaf of that many
    values, ``_kernel.PW_COMBINE`` adds the two last partial sums.
    """
    ops: list[int] = []
    # iterative post-order of: leaf(n) if n <= 128 else (left, right, combine)
    pending: list[tuple[int, bool]] = [(count, False)]
    while pending:
        n, expanded = pending.pop()
        if expanded:
            ops.append(K.PW_COMBINE)
        elif n <= 128:
            ops.append(n)
        else:
            half = n // 2
            half -= half % 8
            pending += [(n, True), (n - half, False), (half, False)]
    program = np.array(ops, dtype=np.int64)
    program.setflags(write=False)
    return program


class PackedRuns:
    """Closed loops as the kernel's inputs (layout: :mod:`rovtrack.sim._kernel`).

    Attributes
    ----------
    ints : (R, N_INTS) int64, one header row per run.
    dists : (D, 3) int64, the disturbances of all runs.
    floats : (F,) float64, every run's parameter block.
    thrusters : the largest thruster count m_max.
    programs : (P,) int64, the pairwise-sum programs of the effort (one per distinct n m).
    steps : (R,) int64, steps per run.  dt : (R,) float64, step per run, s.
    """

    def __init__(self, ints, dists, floats, programs, thrusters, loops):
        self.ints = ints
        self.dists = dists
        self.floats = floats
        self.programs = programs
        self.thrusters = thrusters
        self.loops = loops
        self.steps = ints[:, K.I_STEPS]
        self.dt = floats[ints[:, K.I_FLOAT_BASE] + K.F_DT]

    def __len__(self) -> int:
        return self.ints.shape[0]


def pack(loops: Sequence[ClosedLoop]) -> PackedRuns:
    """Pack closed loops into the kernel's flat arrays.

    Raises
    ------
    UnsupportedByCompiledEngine
        If a loop uses a component (controller, trajectory, disturbance, allocator, limits)
        the kernel has no tag for.
    """
    loops = list(loops)
    ints = np.zeros((len(loops), K.N_INTS), dtype=np.int64)
    pieces: list[np.ndarray] = []
    dist_rows: list[tuple[int, int, int]] = []
    programs: dict[int, tuple[int, np.ndarray]] = {}  # n m -> (offset, program)
    tables: dict[int, int] = {}  # id(allocator) -> offset of its reduced pseudo-inverses
    program_size = 0
    offset = 0
    m_max = 0
    for r, loop in enumerate(loops):
        ctrl = loop.controller
        tag = _CONTROLLERS.get(type(ctrl))
        if tag is None:
            raise UnsupportedByCompiledEngine("controller", ctrl)
        observer = ctrl.observer
        if tag == K.CTRL_NDO_STDSMC:
            if type(observer) is not NonlinearDisturbanceObserver:
                raise UnsupportedByCompiledEngine("observer", observer)
            obs_model, obs_gain = observer.model, observer.gain
        elif observer is not None:
            raise UnsupportedByCompiledEngine("observer", observer)
        else:
            obs_model, obs_gain = ctrl.model, _ZEROS4
        allocator = loop.allocator
        alloc_tag = _ALLOCATORS.get(type(allocator))
        if alloc_tag is None:
            raise UnsupportedByCompiledEngine("allocator", allocator)
        if type(loop.limits) is not DivergenceLimits:
            raise UnsupportedByCompiledEngine("divergence limits", loop.limits)
        config = allocator.config
        m = config.count
        m_max = max(m_max, m)
        gains = ctrl.gains
        lim = loop.limits
        run = [
            *_model_pieces(loop.plant),
            *_model_pieces(loop.nominal),
            *_model_pieces(ctrl.model),
            *_model_pieces(obs_model),
            *(getattr(gains, name) for name in _GAIN_ORDER),
            _vec4(obs_gain),
            _vec4(loop.eta0),
            _vec4(loop.nu0),
            np.array(
                [loop.dt, ctrl.sample_time, lim.speed, lim.yaw_rate, lim.distance], dtype=float
            ),
            allocator._pinv.ravel(),
            config.matrix.ravel(),
            config.lower,
            config.upper,
        ]
        traj_tag, traj_pieces, knots = _trajectory_block(loop.trajectory)
        traj_offset = offset + K.N_FIXED_FLOATS + 10 * m
        run += traj_pieces
        cursor = traj_offset + sum(p.size for p in traj_pieces)
        parts = _parts(loop.disturbance)
        values = loop.steps * m
        if values not in programs:
            programs[values] = (program_size, pairwise_program(max(values, 1)))
            program_size += programs[values][1].size
        prog_offset, prog = programs[values]
        ints[r] = (
            tag, traj_tag, m, loop.steps, knots, len(dist_rows), len(parts), offset, traj_offset,
            prog_offset, prog.size, alloc_tag, 0, _ANTI_WINDUP[ctrl.anti_windup],
        )  # fmt: skip
        for part in parts:
            kind, frame, dist_pieces = _disturbance_block(part)
            dist_rows.append((kind, frame, cursor))
            cursor += K.DIST_SIZES[kind]
            run += dist_pieces
        if alloc_tag == K.ALLOC_REDISTRIBUTED:  # one table per allocator object in the batch
            if id(allocator) not in tables:
                tables[id(allocator)] = cursor
                run.append(allocator.reduced.ravel())
                cursor += allocator.reduced.size
            ints[r, K.I_ALLOC_TABLE] = tables[id(allocator)]
        pieces += run
        offset = cursor
    floats = np.concatenate(pieces) if pieces else np.zeros(0)
    if floats.size != offset:  # a component's arrays did not have the expected sizes
        raise RovtrackError("internal error: packed float block size mismatch")
    dists = np.array(dist_rows, dtype=np.int64).reshape(-1, K.N_DIST_INTS)
    program = np.concatenate([p for _, p in programs.values()] or [np.zeros(1, np.int64)])
    return PackedRuns(ints, dists, floats, program, m_max, loops)


def _execute(packed: PackedRuns, log_every: int, n_log: int, parallel: bool = True):
    """Run the kernel on ``packed``; return (series, metrics, status, step, final)."""
    runs = len(packed)
    m = packed.thrusters
    series = np.zeros((runs, n_log, K.S_THRUSTERS + 3 * m))
    metrics = np.zeros((runs, K.M_THRUSTERS + 2 * m))
    status = np.zeros(runs, dtype=np.int64)
    step = np.zeros(runs, dtype=np.int64)
    final = np.zeros((runs, 8))
    args = (
        packed.ints, packed.dists, packed.floats, packed.programs, log_every, series, metrics,
        status, step, final,
    )  # fmt: skip
    if parallel and runs > 1:
        with _POOL_LOCK:
            K.run_batch(*args)
    else:
        K.run_serial(*args)
    return series, metrics, status, step, final


def _divergence(loop: ClosedLoop, step: int, state: np.ndarray) -> SimulationDiverged:
    """The exception the Python loop raises for this divergence (same checks, same message)."""
    try:
        loop.limits.check(step, step * loop.dt + loop.dt, state[:4].copy(), state[4:].copy())
    except SimulationDiverged as exc:
        return exc
    raise RovtrackError(f"internal error: the kernel reported a divergence at step {step}")


def simulate_compiled(loop: ClosedLoop) -> SimResult:
    """Run ``loop`` with the compiled kernel; the same result as :func:`simulate`.

    Raises
    ------
    SimulationDiverged
        As the Python loop, at the same step with the same message.
    UnsupportedByCompiledEngine
        If the loop uses a component the kernel cannot run.
    """
    packed = pack([loop])
    n = loop.steps
    series, _, status, step, final = _execute(packed, 1, n, parallel=False)
    if status[0] == K.STATUS_DIVERGED:
        raise _divergence(loop, int(step[0]), final[0])
    rows = series[0]
    m = loop.allocator.config.count
    mm = packed.thrusters

    def vec(col: int) -> np.ndarray:
        return np.ascontiguousarray(rows[:, col : col + 4])

    return SimResult(
        t=np.arange(n) * loop.dt,
        eta=vec(K.S_ETA),
        nu=vec(K.S_NU),
        eta_d=vec(K.S_ETA_D),
        eta_d_dot=vec(K.S_ETA_D_DOT),
        error=vec(K.S_ERROR),
        u_cmd=np.ascontiguousarray(rows[:, K.S_THRUSTERS : K.S_THRUSTERS + m]),
        u=np.ascontiguousarray(rows[:, K.S_THRUSTERS + mm : K.S_THRUSTERS + mm + m]),
        saturated=rows[:, K.S_THRUSTERS + 2 * mm : K.S_THRUSTERS + 2 * mm + m] > 0.5,
        tau_c=vec(K.S_TAU_C),
        tau_T=vec(K.S_TAU_T),
        tau_d=vec(K.S_TAU_D),
        tau_L=vec(K.S_TAU_L),
        tau_hat_L=vec(K.S_TAU_HAT) if type(loop.controller) is NDOSTDSMC else None,
        meta=run_meta(loop),
    )


def _metrics_dict(row: np.ndarray, m: int, m_max: int, n: int, dt: float, observer: bool):
    """``compute_metrics`` from the kernel's accumulators, with numpy doing the same final ops."""
    duration = n * dt
    axes = ("x", "y", "z", "psi")
    base = K.M_THRUSTERS
    tv = row[base : base + m].copy()
    sat = row[base + m_max : base + m_max + m] / n

    def per_axis(values: np.ndarray) -> dict[str, float]:
        return {a: float(v) for a, v in zip(axes, values, strict=True)}

    return {
        "rmse": per_axis(np.sqrt(row[K.M_SUM_E2 : K.M_SUM_E2 + 4] / n)),
        "mean": per_axis(row[K.M_SUM_E : K.M_SUM_E + 4] / n),
        "max_abs_error": per_axis(row[K.M_MAX_E : K.M_MAX_E + 4]),
        "chattering": {
            "tv_mean": float(tv.mean()),
            "tv_per_thruster": tv.tolist(),
            "tv_per_second_mean": float(tv.mean() / duration),
            "tv_per_second_per_thruster": (tv / duration).tolist(),
        },
        "saturation": sat.tolist(),
        "observer_rmse": per_axis(np.sqrt(row[K.M_OBS_E2 : K.M_OBS_E2 + 4] / n))
        if observer
        else None,
        "effort": float(row[K.M_EFFORT] * dt),
        "steps": n,
        "duration": duration,
        "diverged": False,
    }


def _threads(workers: int | None) -> int:
    """Threads for a batch: ``workers`` capped at numba's pool size (default: all of it)."""
    import numba

    limit = numba.config.NUMBA_NUM_THREADS
    return limit if workers is None else max(1, min(int(workers), limit))


def _run_packed(packed: PackedRuns, workers: int | None, log_every: int, n_log: int):
    """Run a batch on ``workers`` threads; one worker runs on the calling thread."""
    import numba

    threads = _threads(workers)
    if threads == 1:
        return _execute(packed, log_every, n_log, parallel=False)
    with _POOL_LOCK:
        numba.set_num_threads(threads)
    return _execute(packed, log_every, n_log)


def _metrics_of_runs(packed, metrics, status, step, final) -> list[dict[str, Any]]:
    """The kernel's per-run accumulators as metrics dicts (diverged runs: where and why)."""
    from .batch import diverged_metrics

    out = []
    for r, loop in enumerate(packed.loops):
        if status[r] == K.STATUS_DIVERGED:
            out.append(diverged_metrics(_divergence(loop, int(step[r]), final[r])))
            continue
        out.append(
            _metrics_dict(
                metrics[r],
                int(packed.ints[r, K.I_THRUSTERS]),
                packed.thrusters,
                int(packed.steps[r]),
                float(loop.dt),
                packed.ints[r, K.I_CTRL] == K.CTRL_NDO_STDSMC,
            )
        )
    return out


def batch_metrics(loops: Sequence[ClosedLoop], workers: int | None = None) -> list[dict[str, Any]]:
    """Metrics of every loop (``run_batch(..., engine="compiled")``), no time series kept.

    Each entry equals ``compute_metrics(simulate(loop))`` plus ``"diverged": False``, or
    :func:`rovtrack.sim.batch.diverged_metrics` for a run that diverged. Memory is
    proportional to the number of runs.

    Parameters
    ----------
    loops : the runs; any mix of the supported components.
    workers : threads (``numba.set_num_threads``); default all of numba's threads. With 1, the
        batch runs on the calling thread (safe to call from several threads at once).
    """

    packed = pack(loops)
    if len(packed) == 0:
        return []
    _, metrics, status, step, final = _run_packed(packed, workers, 0, 0)
    return _metrics_of_runs(packed, metrics, status, step, final)


def batch_series(
    loops: Sequence[ClosedLoop], every: int = 10, workers: int | None = None
) -> tuple[list[dict[str, Any]], dict[str, np.ndarray]]:
    """Metrics plus time series decimated to every ``every``-th step, for a batch.

    Returns
    -------
    metrics : as :func:`batch_metrics` (computed over every step, not the decimated ones).
    series : name -> array of shape ``(runs, ceil(n_max / every), 4)`` (``u_cmd``, ``u``:
        ``(..., m_max)``) with rows ``k = 0, every, 2 every, ...``; ``t`` is
        ``(runs, rows)``. Rows past a run's end (or its divergence) are zero.
    """

    if every < 1:
        raise ValueError("every must be a positive number of steps")
    packed = pack(loops)
    n_log = -(-int(packed.steps.max(initial=0)) // every)
    series, metrics, status, step, final = _run_packed(packed, workers, every, n_log)
    out = _metrics_of_runs(packed, metrics, status, step, final)
    mm = packed.thrusters
    names = {
        "eta": K.S_ETA, "nu": K.S_NU, "eta_d": K.S_ETA_D, "eta_d_dot": K.S_ETA_D_DOT,
        "error": K.S_ERROR, "tau_c": K.S_TAU_C, "tau_T": K.S_TAU_T, "tau_d": K.S_TAU_D,
        "tau_L": K.S_TAU_L, "tau_hat_L": K.S_TAU_HAT,
    }  # fmt: skip
    arrays = {name: series[:, :, c : c + 4].copy() for name, c in names.items()}
    arrays["u_cmd"] = series[:, :, K.S_THRUSTERS : K.S_THRUSTERS + mm].copy()
    arrays["u"] = series[:, :, K.S_THRUSTERS + mm : K.S_THRUSTERS + 2 * mm].copy()
    arrays["t"] = (np.arange(n_log) * every)[None, :] * packed.dt[:, None]
    return out, arrays
