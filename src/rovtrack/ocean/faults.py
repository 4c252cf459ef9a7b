"""Thruster faults: a thruster dead, stuck at a thrust, or at a reduced efficiency from a time on.

A fault changes what thruster ``j`` delivers (after the thruster dynamics, if any), from step
``start`` on:

* ``dead``: it delivers 0 N;
* ``stuck``: it delivers ``value`` N whatever it is asked;
* ``efficiency``: it delivers ``value`` (0 to 1) times what it would deliver healthy.

The applied force is ``tau_T = B_T u_delivered`` with the true ``B_T``. The allocation is either
*unaware* (it keeps allocating over all thrusters; the fault acts as a disturbance the
controller must reject) or *aware* (from each fault's time on it allocates over the healthy
thrusters: the column of a dead or stuck thruster is removed, an efficiency scales its column,
and a stuck thruster's known force ``b_j value`` is subtracted from the force asked of the
others). An aware allocator is the run's allocator kind built on the modified ``B_T``, one per
*epoch* (the times at which the set of active faults changes), computed before the run.

Block (:meth:`ThrusterFaults.pack_block`): count, ``MAX_FAULTS`` x [thruster, kind, start step,
value], epoch count, ``MAX_EPOCHS`` x [start step, allocation-block offset, table offset,
stuck force (6)].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._jit import law
from .._shapes import Block
from ..kinds import FAULTS
from ..vehicle import dof6

DEAD = FAULTS.tag("dead")
STUCK = FAULTS.tag("stuck")
EFFICIENCY = FAULTS.tag("efficiency")
#: ``[[fault]] kind`` -> law tag (:data:`rovtrack.kinds.FAULTS`).
FAULT_KINDS: dict[str, int] = {k: FAULTS.tag(k) for k in FAULTS.selectable()}
MAX_FAULTS = 8
MAX_EPOCHS = MAX_FAULTS + 1
#: One fault's record: thruster index, kind tag, start step, value.
FAULT = Block("FAULT_", ("thruster", 1), ("kind", 1), ("start", 1), ("value", 1))
FAULT_THRUSTER, FAULT_KIND, FAULT_START, FAULT_VALUE = FAULT.offsets
FAULT_SIZE = FAULT.size
#: One aware-allocation epoch's record: start step, allocation-block offset, table offset, the
#: stuck thrusters' force (one per DoF, 6 at most).
EPOCH = Block("EPOCH_", ("start", 1), ("alloc", 1), ("table", 1), ("stuck", dof6.DOF))
EPOCH_START, EPOCH_ALLOC, EPOCH_TABLE, EPOCH_STUCK = EPOCH.offsets
EPOCH_SIZE = EPOCH.size
#: The block: the fault count, the faults, the epoch count, the epochs.
BLOCK = Block(
    "F_",
    ("count", 1),
    ("faults", FAULT_SIZE * MAX_FAULTS),
    ("epochs", 1),
    ("epoch", EPOCH_SIZE * MAX_EPOCHS),
)
F_COUNT, F_FAULTS, F_EPOCHS, F_EPOCH = BLOCK.offsets
BLOCK_SIZE = BLOCK.size


@dataclass(frozen=True)
class Fault:
    """One fault: ``thruster`` index (0-based), ``kind`` (:data:`FAULT_KINDS`), ``time`` (s)
    from which it acts, ``value`` (N for ``stuck``; the efficiency 0-1 for ``efficiency``)."""

    thruster: int
    kind: str
    time: float
    value: float = 0.0


@dataclass(frozen=True)
class ThrusterFaults:
    """A run's faults, and whether the allocation knows of them (``aware``)."""

    faults: tuple[Fault, ...]
    aware: bool = False

    def __post_init__(self) -> None:
        if len(self.faults) > MAX_FAULTS:
            raise ValueError(f"at most {MAX_FAULTS} faults per run, got {len(self.faults)}")
        for f in self.faults:
            if f.kind not in FAULT_KINDS:
                known = ", ".join(FAULT_KINDS)
                raise ValueError(f"unknown fault kind {f.kind!r} (expected one of: {known})")

    def start_step(self, fault: Fault, dt: float) -> int:
        """The first step at which ``fault`` acts: the first ``k`` with ``k dt >= time``."""
        return int(np.ceil(fault.time / dt - 1e-9))

    def epochs(self, dt: float) -> list[int]:
        """The start steps at which the set of active faults changes (the healthy epoch 0 at 0
        is not listed)."""
        return sorted({self.start_step(f, dt) for f in self.faults})

    def matrix_at(self, matrix: np.ndarray, step: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """The ``B_T`` an aware allocation uses from ``step`` on, and the stuck thrusters' force
        ``sum b_j value`` it must subtract."""
        b = np.array(matrix, dtype=float)
        stuck = np.zeros(b.shape[0])
        for f in self.faults:
            if self.start_step(f, dt) > step:
                continue
            if f.kind == "stuck":
                stuck += matrix[:, f.thruster] * f.value
            scale = f.value if f.kind == "efficiency" else 0.0
            b[:, f.thruster] = b[:, f.thruster] * scale
        return b, stuck

    def removed(self, step: int, dt: float) -> list[int]:
        """The thrusters an aware allocation no longer uses from ``step`` on (dead or stuck)."""
        return sorted(
            {
                f.thruster
                for f in self.faults
                if f.kind != "efficiency" and self.start_step(f, dt) <= step
            }
        )

    def pack_block(self, dt: float, epochs: list[tuple[int, int, int, np.ndarray]]) -> np.ndarray:
        """The block; ``epochs``: (start step, allocation offset, table offset, stuck force)."""
        records = np.zeros((MAX_FAULTS, FAULT_SIZE))
        for i, f in enumerate(self.faults):
            records[i] = FAULT.pack(
                thruster=f.thruster,
                kind=FAULT_KINDS[f.kind],
                start=self.start_step(f, dt),
                value=f.value,
            )
        epoch_records = np.zeros((MAX_EPOCHS, EPOCH_SIZE))
        for e, (start, alloc_off, table_off, stuck) in enumerate(epochs):
            force = np.zeros(dof6.DOF)
            force[: stuck.size] = stuck
            epoch_records[e] = EPOCH.pack(
                start=start, alloc=alloc_off, table=table_off, stuck=force
            )
        return BLOCK.pack(
            count=len(self.faults), faults=records, epochs=len(epochs), epoch=epoch_records
        )

    def aware_allocators(self, allocator, dt: float) -> list[tuple[int, object, np.ndarray]]:
        """The allocations an aware run switches to: per epoch (:meth:`epochs`) its start
        step, the run's allocator kind built on that epoch's ``B_T`` (:meth:`matrix_at`; a
        removed thruster is asked for exactly nothing) and the stuck force to subtract."""
        out = []
        for step in self.epochs(dt):
            matrix, stuck = self.matrix_at(allocator.config.matrix, step, dt)
            out.append((step, allocator.on_matrix(matrix, self.removed(step, dt)), stuck))
        return out


def no_faults() -> np.ndarray:
    """The block of healthy thrusters."""
    return np.zeros(BLOCK_SIZE)


@law(inline="ir")
def epoch(f, k):
    """The aware-allocation epoch of step ``k``: its block offset in ``f``
    (``F_EPOCH + EPOCH_SIZE e``), or -1 before the first fault (healthy allocation)."""
    found = -1
    for e in range(int(f[F_EPOCHS])):
        o = F_EPOCH + EPOCH_SIZE * e
        if f[o + EPOCH_START] <= k:
            found = o
    return found


@law(inline="llvm")
def deliver(f, k, m, force, state, now):
    """Apply the faults active at step ``k`` to the delivered thrusts ``force`` (m, the step's
    mean), ``now`` (m, at the step's start) and the thruster-dynamics state ``state`` (m; a
    dead or stuck thruster's output is that value)."""
    for i in range(int(f[F_COUNT])):
        o = F_FAULTS + FAULT_SIZE * i
        if f[o + FAULT_START] > k:
            continue
        j = int(f[o + FAULT_THRUSTER])
        kind = f[o + FAULT_KIND]
        value = f[o + FAULT_VALUE]
        if kind == DEAD:
            force[j] = 0.0
            state[j] = 0.0
            now[j] = 0.0
        elif kind == STUCK:
            force[j] = value
            state[j] = value
            now[j] = value
        elif kind == EFFICIENCY:
            force[j] = force[j] * value
            now[j] = now[j] * value
        else:
            raise ValueError("unknown fault kind")
