"""Runs driven period by period from Python: :class:`Stepper` over :mod:`.stepwise`'s laws.

A :class:`Stepper` packs ``N`` closed loops once (:func:`~.pack.pack`), keeps their workspace
and their step counters, and advances all of them by one control period per call, each with
its own command, in one compiled call (``prange`` over runs, as :func:`.kernel.run_batch`).
A run can be given a new closed loop (another plant, initial state, current, ...) between
periods (:meth:`Stepper.replace`): its rows of the packed arrays are overwritten in place.

>>> stepper = Stepper([sc.build("ndo-stdsmc") for _ in range(8)])
>>> stepper.reset()
>>> stepper.advance("wrench", commands)   # commands: (8, n), N and N m
"""

from __future__ import annotations

import mmap
from collections.abc import Sequence

import numpy as np

from ..errors import RovtrackError
from ..kinds import ACTIONS
from ..ocean.disturbance import MEMO_SIZE
from .engines import _POOL_LOCK, _compiling, _threads
from .layout import (
    I_CTRL_DOF,
    I_DOF,
    I_REF,
    I_STEPS,
    I_THRUSTERS,
    OK,
    markers,
    series_width,
    workspace,
)
from .pack import pack

#: Huge page (bytes; x86-64 Linux's transparent huge pages) and the batch size from which
#: the runs' arrays are moved onto them (:func:`_on_huge_pages`).
HUGE_PAGE = 2 << 20
HUGE_FROM = 2 * HUGE_PAGE


class Stepper:
    """``N`` closed loops advanced one control period at a time.

    Attributes
    ----------
    loops : the closed loops, one per run.
    packed, ws : their packed arrays and workspace (:mod:`.layout`).
    k : (N,) steps done by each run.  reason : (N,) ``layout.OK`` or why it stopped.
    workers : threads of the compiled calls (default all of numba's; 1: the calling thread).

    A batch of at least :data:`HUGE_FROM` bytes keeps ``packed`` and ``ws`` on transparent
    huge pages (:func:`_on_huge_pages`: the same arrays, in other memory).
    """

    def __init__(self, loops: Sequence, workers: int | None = None) -> None:
        self.loops = list(loops)
        if not self.loops:
            raise ValueError("a Stepper needs at least one closed loop")
        self.packed, self.ws = _on_huge_pages(*_fresh(self.loops))
        self.launch = markers(self.packed)
        runs = len(self.loops)
        self.k = np.zeros(runs, dtype=np.int64)
        self.reason = np.full(runs, OK, dtype=np.int64)
        self.workers = _threads(workers)
        self.dof = int(self.packed.ints[:, I_DOF].max())
        self.thrusters = int(self.packed.ints[:, I_THRUSTERS].max())
        self._no_series = np.zeros((runs, 1, 1))
        self._all = np.ones(runs, dtype=np.bool_)
        self._entries: dict = {}

    @property
    def steps(self) -> np.ndarray:
        """(N,) each run's number of steps."""
        return self.packed.ints[:, I_STEPS]

    def _launch(self, dispatcher, args: tuple, parallel: bool = True) -> None:
        """``dispatcher(*args)``. The first call of each dispatcher goes through numba's
        dispatcher (compiling, or loading from the disk cache, with Ctrl-C kept prompt:
        ``engines._compiling``); later calls go straight to the compiled entry point of
        those argument types, which skips numba's typing of ~20 arguments (~15 µs a call,
        more than one env's step). The arrays passed are this object's own, created once,
        so their types do not change between calls (:meth:`advance` checks ``series``)."""
        import numba

        threads = self.workers if parallel else 1
        entry = self._entries.get(dispatcher)
        if entry is None:

            def call() -> None:
                numba.set_num_threads(threads)
                dispatcher(*args)

            with _POOL_LOCK:
                _compiling(dispatcher, args, call)
            signature = tuple(dispatcher.typeof_pyval(a) for a in args)
            self._entries[dispatcher] = dispatcher.overloads[signature].entry_point
        elif parallel:
            with _POOL_LOCK:
                numba.set_num_threads(threads)
                entry(*args)
        else:
            entry(*args)

    def launch_entry(self, entry, args: tuple) -> None:
        """``entry(*args)``: the machine code :meth:`_launch` found, on :attr:`workers`
        threads (numba's pool: one launch at a time). numba's ``set_num_threads`` (a few µs)
        only when the calling thread's setting differs."""
        import numba

        with _POOL_LOCK:
            if numba.get_num_threads() != self.workers:
                numba.set_num_threads(self.workers)
            entry(*args)

    def reset(self, which: np.ndarray | None = None) -> None:
        """Put the runs with ``which[r]`` (default all) at their initial state."""
        from . import stepwise

        mask = self._all if which is None else np.ascontiguousarray(which, dtype=np.bool_)
        self._launch(
            stepwise.reset_runs, (self.packed, self.ws, mask, self.k, self.reason, self.launch)
        )

    def advance(
        self,
        action: str,
        commands: np.ndarray,
        repeat: int = 1,
        series: np.ndarray | None = None,
        log_every: int = 0,
    ) -> None:
        """Advance every running run by ``repeat`` steps holding its row of ``commands``.

        ``action``: a kind of :data:`~rovtrack.kinds.ACTIONS`; ``commands`` (N, width): the
        wrench (n, N and N m), the thrusts (m, N) or the residual ``[X, Y, Z, N]``.
        ``series`` (N, rows, ``layout.series_width``): row ``k // log_every`` of each run
        receives its logged values, as in ``run_one`` (``log_every = 0``: nothing logged).
        """
        from . import stepwise

        tag = ACTIONS.tag(action)
        commands = np.ascontiguousarray(commands, dtype=float)
        if commands.ndim != 2 or commands.shape[0] != len(self.loops):
            raise ValueError(f"commands must have one row per run ({len(self.loops)})")
        if series is None:
            series, log_every = self._no_series, 0
        elif not (
            isinstance(series, np.ndarray)
            and series.dtype == np.float64
            and series.ndim == 3
            and series.flags.c_contiguous
            and series.flags.writeable
        ):
            raise ValueError("series must be a writeable C-contiguous float64 (N, rows, width)")
        args = (
            self.packed,
            self.ws,
            self.k,
            self.reason,
            tag,
            commands,
            int(repeat),
            int(log_every),
            series,
            self.launch,
        )
        self._launch(stepwise.advance_runs, args)

    def series_buffer(self, rows: int) -> np.ndarray:
        """A zeroed ``(N, rows, width)`` array for :meth:`advance`'s ``series``."""
        c = int(self.packed.ints[:, I_CTRL_DOF].max(initial=4))
        return np.zeros((len(self.loops), rows, series_width(self.dof, self.thrusters, c)))

    def replace(self, r: int, loop) -> None:
        """Make ``loop`` run ``r`` (its rows of the packed arrays overwritten; call
        :meth:`reset` on it before advancing). ``loop`` must fit the batch's arrays: the same
        vehicle, reference and allocator tables as the loops packed at the start."""
        one = pack([loop])
        ref = int(self.packed.ints[r, I_REF])
        for name in ("ints", "sim", "plant", "nominal", "alloc", "init", "control", "state", "env"):
            _put_row(getattr(self.packed, name), r, getattr(one, name)[0], name)
        _put_row(self.packed.dist_kinds, r, one.dist_kinds[0], "dist_kinds")
        _put_row(self.packed.dist, r, one.dist[0], "dist")
        if not np.array_equal(one.ref[0], self.packed.ref[ref, : one.ref.shape[1]]):
            raise RovtrackError("a replaced run must have the batch's reference trajectory")
        self.packed.ints[r, I_REF] = ref
        if one.table.size > 1 and not np.array_equal(one.table, self.packed.table):
            raise RovtrackError("a replaced run must have the batch's allocation tables")
        self.loops[r] = loop


def _fresh(loops: Sequence) -> tuple:
    """The packed arrays of ``loops`` and a fresh workspace for them."""
    packed = pack(loops)
    return packed, workspace(packed, MEMO_SIZE)


def _on_huge_pages(packed, ws) -> tuple:
    """``packed`` and ``ws`` copied, array by array, into one block of memory that Linux is
    asked to back with transparent huge pages (``madvise(MADV_HUGEPAGE)``), for batches of
    at least :data:`HUGE_FROM` bytes; the same arrays (shapes, types, values) otherwise.

    A step of ``N`` runs touches every run's rows of ~15 arrays: with 4 KiB pages, 1024 runs
    need ~2000 address translations a step, as many as the processor's TLB holds, and the
    step waited on page walks (measured: ~20 % of a vector env's step). Where huge pages are
    off or unknown (other systems), the block is ordinary memory: only slower.
    """
    arrays = [a for nt in (packed, ws) for a in nt if isinstance(a, np.ndarray)]
    total = sum(_lines(a.nbytes) for a in arrays)
    if total < HUGE_FROM:
        return packed, ws
    block = mmap.mmap(-1, total + HUGE_PAGE)
    if hasattr(mmap, "MADV_HUGEPAGE"):
        block.madvise(mmap.MADV_HUGEPAGE)
    memory = np.frombuffer(block, dtype=np.uint8)
    at = -memory.ctypes.data % HUGE_PAGE  # the first array at a huge page's start

    def moved(a):
        nonlocal at
        if not isinstance(a, np.ndarray):
            return a
        copy = memory[at : at + a.nbytes].view(a.dtype).reshape(a.shape)
        copy[...] = a
        at += _lines(a.nbytes)
        return copy

    return tuple(type(nt)(*[moved(a) for a in nt]) for nt in (packed, ws))


def _lines(nbytes: int) -> int:
    """``nbytes`` rounded up to whole cache lines (64 bytes)."""
    return -(-nbytes // 64) * 64


def _put_row(target: np.ndarray, r: int, row: np.ndarray, name: str) -> None:
    """``target[r] = row`` padded with zeros; an error if ``row`` is larger."""
    if any(a > b for a, b in zip(row.shape, target.shape[1:], strict=True)):
        raise RovtrackError(
            f"a replaced run's {name} block {row.shape} exceeds the batch's {target.shape[1:]}"
        )
    target[r] = 0
    target[(r, *tuple(slice(0, s) for s in row.shape))] = row
