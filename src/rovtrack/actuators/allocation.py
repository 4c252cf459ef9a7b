"""Thrust allocation: ``tau_c`` -> thrusts ``u`` (docs/spec.md §2.2, docs/allocation.md).

Paper-mode allocation is ``u = clip(pinv(B_T) tau_c, lower, upper)``
(:class:`PseudoInverseClipAllocator`); :class:`RedistributedPseudoInverseAllocator` is the
optional redistributed pseudo-inverse. :data:`ALLOCATORS` maps the scenario's
``[allocation] kind`` to the class. The laws read the block of
:func:`.configuration.pack_block`; products are summed left to right.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Protocol, runtime_checkable

import numpy as np

from .._jit import law
from ..kinds import ALLOCATORS as ALLOCATOR_KINDS
from .configuration import (
    A_LOWER,
    A_MATRIX,
    A_PINV,
    A_UPPER,
    ThrusterConfig,
    alloc_start,
    frozen,
    pack_block,
    saturate_and_apply,
)

PINV_CLIP_TAG = ALLOCATOR_KINDS.tag("pinv-clip")
REDISTRIBUTED_TAG = ALLOCATOR_KINDS.tag("redistributed")


@law(inline="ir")
def pseudo_inverse_thrusts(p, m, n, tau, u_cmd):
    """``u_cmd = pinv(B_T) tau``, each row summed left to right."""
    o = alloc_start(A_PINV, m, n)
    for j in range(m):
        a = p[o + n * j] * tau[0]
        for i in range(1, n):
            a = a + p[o + n * j + i] * tau[i]
        u_cmd[j] = a


@law(inline="ir")
def pinv_clip(p, m, n, tau, u_cmd, u, sat, tau_T):
    """Paper-mode allocation: ``u = clip(pinv(B_T) tau)``, ``tau_T = B_T u``."""
    pseudo_inverse_thrusts(p, m, n, tau, u_cmd)
    for j in range(m):
        u[j] = u_cmd[j]
    saturate_and_apply(p, m, n, u, sat, tau_T)


@law(inline="llvm")
def redistribute(p, table, m, n, tau, u, free, tau_r):
    """Redistributed pseudo-inverse, in place on ``u = pinv(B_T) tau``.

    Fix the free thrusters outside their limits at the limit, re-solve
    ``tau - B_fixed u_fixed`` with the reduced pseudo-inverse of the free set (``table``
    holds them, ``m n`` floats per free-set mask; bit j of the mask: thruster j free); at most
    m rounds. ``free`` (m bools) and ``tau_r`` (n floats) are scratch.
    """
    b = alloc_start(A_MATRIX, m, n)
    lo = alloc_start(A_LOWER, m, n)
    hi = alloc_start(A_UPPER, m, n)
    mask = (1 << m) - 1
    for j in range(m):
        free[j] = True
    for _ in range(m):
        before = mask
        for j in range(m):
            if free[j] and (u[j] > p[hi + j] or u[j] < p[lo + j]):
                u[j] = p[hi + j] if u[j] > p[hi + j] else p[lo + j]
                free[j] = False
                mask -= 1 << j
        if mask == before or mask == 0:  # nothing violated, or nothing left free
            return
        for i in range(n):  # tau - B[:, fixed] u[fixed], summed left to right
            a = 0.0
            first = True
            for j in range(m):
                if not free[j]:
                    if first:
                        a = p[b + i * m + j] * u[j]
                        first = False
                    else:
                        a = a + p[b + i * m + j] * u[j]
            tau_r[i] = tau[i] - a
        o = n * m * mask
        for j in range(m):
            if free[j]:
                a = table[o + n * j] * tau_r[0]
                for i in range(1, n):
                    a = a + table[o + n * j + i] * tau_r[i]
                u[j] = a


@law(inline="ir")
def redistributed(p, table, m, n, tau, u_cmd, u, sat, tau_T, free, tau_r):
    """Redistributed allocation: ``pinv_clip`` with :func:`redistribute` before the clip."""
    pseudo_inverse_thrusts(p, m, n, tau, u_cmd)
    for j in range(m):
        u[j] = u_cmd[j]
    redistribute(p, table, m, n, tau, u, free, tau_r)
    saturate_and_apply(p, m, n, u, sat, tau_T)


@dataclass(frozen=True)
class Allocation:
    """One allocation: what was asked, what the thrusters gave.

    Attributes
    ----------
    commanded : unconstrained thrusts (before saturation), N.
    applied : thrusts after saturation, N; these act on the vehicle.
    tau : ``B_T @ applied``, the body force/moment actually applied.
    saturated : True where ``applied`` sits at a limit.
    """

    commanded: np.ndarray
    applied: np.ndarray
    tau: np.ndarray
    saturated: np.ndarray


@runtime_checkable
class Allocator(Protocol):
    """Anything that turns a desired generalized force ``tau_c`` (dof,) into thruster commands."""

    config: ThrusterConfig

    def allocate(self, tau_c: np.ndarray) -> Allocation: ...


class PseudoInverseClipAllocator:
    """Paper-mode allocation (docs/spec.md §2.2): ``u = clip(pinv(B_T) tau_c, lower, upper)``."""

    kind = "pinv-clip"
    TAG = PINV_CLIP_TAG

    def __init__(self, config: ThrusterConfig) -> None:
        self.config = config
        self._pinv = config.pseudo_inverse()
        self.block = frozen(pack_block(self._pinv, config.matrix, config.lower, config.upper))
        #: The redistributed allocator's table; none here.
        self.table = frozen(np.zeros(1))

    def _outputs(self):
        m = self.config.count
        return np.empty(m), np.empty(m), np.zeros(m, dtype=np.bool_), np.empty(self.config.dof)

    def _force(self, tau_c) -> np.ndarray:
        """``tau_c`` as a float array of the DoF of ``B_T`` (the laws do not check bounds)."""
        tau = np.asarray(tau_c, dtype=float)
        if tau.shape != (self.config.dof,):
            raise ValueError(f"tau_c has shape {tau.shape}; this B_T needs ({self.config.dof},)")
        return tau

    def on_matrix(self, matrix: np.ndarray, removed: list[int]) -> PseudoInverseClipAllocator:
        """This allocator's kind on ``B_T = matrix`` (an aware fault allocation's,
        ``ocean.faults``), asking the ``removed`` thrusters for exactly nothing (``pinv`` leaves
        ~1e-13 in their rows, of the pseudo-inverse and of a redistributed table's)."""
        aware = type(self)(replace(self.config, matrix=matrix))
        pinv = aware.config.pseudo_inverse()
        pinv[removed] = 0.0
        aware.block = pack_block(pinv, matrix, aware.config.lower, aware.config.upper)
        if aware.table.size > 1:
            table = aware.table.reshape(-1, matrix.shape[1], matrix.shape[0]).copy()
            table[:, removed] = 0.0
            aware.table = table.ravel()
        return aware

    def allocate(self, tau_c: np.ndarray) -> Allocation:
        """Allocate ``tau_c`` (dof,); see :class:`Allocation`."""
        u_cmd, u, sat, tau = self._outputs()
        tau_c = self._force(tau_c)
        pinv_clip(self.block, self.config.count, self.config.dof, tau_c, u_cmd, u, sat, tau)
        return Allocation(u_cmd, u, tau, sat)


class RedistributedPseudoInverseAllocator(PseudoInverseClipAllocator):
    """Redistributed pseudo-inverse allocation (an option; paper mode is ``pinv-clip``).

    Algorithm (Bodson 2002, "Evaluation of optimization methods for control allocation",
    J. Guidance Control Dyn. 25(4), 703-711; Fossen, Handbook of Marine Craft Hydrodynamics and
    Motion Control, 2011, Ch. 12, thrust allocation):

    1. ``u = pinv(B_T) tau_c`` (the ``commanded`` thrusts, as in paper mode); all thrusters free;
    2. while a free thruster is outside its limits (at most ``n_thrusters`` rounds): fix every
       such thruster at the limit it exceeds; if no thruster is left free, stop; else re-solve
       what the fixed ones leave, ``tau_r = tau_c - B_fixed u_fixed``, with the pseudo-inverse
       of the free columns: ``u_free = pinv(B_free) tau_r``;
    3. clip ``u`` into the limits (for safety; a no-op after step 2).

    When ``pinv(B_T) tau_c`` is within the limits the result is paper mode's, bit for bit. When
    it is not, the free thrusters take over what the saturated ones cannot give, so the residual
    ``|B_T u - tau_c|`` is typically smaller than with plain clipping. It is never larger when
    one re-solve lands within the limits; after several rounds it can be (rarely: this is not a
    constrained optimum; ``docs/allocation.md``).

    The pseudo-inverses of all ``2^n_thrusters`` free sets are computed once, with numpy, at
    construction (:attr:`reduced`).

    Parameters
    ----------
    config : the thruster layout and limits (N).

    Attributes
    ----------
    reduced : shape ``(2^n, n, dof)``; ``reduced[mask]`` holds ``pinv(B_T[:, free])`` in the
        rows of the free thrusters (bit ``j`` of ``mask`` set: thruster ``j`` free) and zeros
        elsewhere.
    """

    kind = "redistributed"
    TAG = REDISTRIBUTED_TAG
    #: Largest thruster count whose table of ``2^n`` reduced pseudo-inverses is built.
    MAX_THRUSTERS = 12

    def __init__(self, config: ThrusterConfig) -> None:
        m = config.count
        if m > self.MAX_THRUSTERS:
            raise ValueError(
                f"redistributed allocation supports at most {self.MAX_THRUSTERS} thrusters, got {m}"
            )
        super().__init__(config)
        bits = 1 << np.arange(m, dtype=np.int64)
        reduced = np.zeros((1 << m, m, config.dof))
        for mask in range(1, 1 << m):
            free = (mask & bits) != 0
            reduced[mask, free] = np.linalg.pinv(config.matrix[:, free])
        self.reduced = frozen(reduced)
        self.table = frozen(reduced.ravel())

    def allocate(self, tau_c: np.ndarray) -> Allocation:
        """Allocate ``tau_c`` (dof,); see :class:`Allocation`."""
        u_cmd, u, sat, tau = self._outputs()
        m, n = self.config.count, self.config.dof
        tau_c = self._force(tau_c)
        free, tau_r = np.zeros(m, dtype=np.bool_), np.empty(n)
        redistributed(self.block, self.table, m, n, tau_c, u_cmd, u, sat, tau, free, tau_r)
        return Allocation(u_cmd, u, tau, sat)


#: ``[allocation] kind`` -> allocator class (each with its law's ``TAG``), from
#: :data:`rovtrack.kinds.ALLOCATORS`.
ALLOCATORS: dict[str, type] = {
    name: kind.resolve("factory") for name, kind in ALLOCATOR_KINDS.items()
}
