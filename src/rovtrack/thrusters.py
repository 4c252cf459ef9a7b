"""Thruster configuration matrix ``B_T`` and thrust allocation (SPEC §2.2).

``tau_T = B_T u`` maps the 8 thrusts ``u`` (N) to the body-frame force/moment ``tau_T``
(N, N, N, N m). Paper-mode allocation is ``u = clip(pinv(B_T) tau_c, lower, upper)``
(:class:`PseudoInverseClipAllocator`); :class:`RedistributedPseudoInverseAllocator` is the
optional redistributed pseudo-inverse. :data:`ALLOCATORS` maps the scenario's
``[allocation] kind`` to the class.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from .vehicle.params import Vehicle


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def ordered_matvec(a: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``a @ x`` with every row summed left to right: ``(a_i0 x_0 + a_i1 x_1) + a_i2 x_2 + ...``.

    Equal to ``a @ x`` up to rounding. A BLAS product may sum in another order or fuse
    multiply-adds; this fixed order is what the compiled engine repeats operation by operation
    (``docs/engine.md``).

    Parameters
    ----------
    a : matrix, shape (p, q).
    x : vector, shape (q,).
    """
    out = a[:, 0] * x[0]
    for j in range(1, a.shape[1]):
        out = out + a[:, j] * x[j]
    return out


@dataclass(frozen=True)
class ThrusterConfig:
    """The layout as arrays.

    Attributes
    ----------
    matrix : ``B_T``, shape (4, n_thrusters); column j is thruster j's force/moment per newton.
    lower, upper : thrust limits, N, shape (n_thrusters,).
    names : thruster labels.
    """

    matrix: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    names: tuple[str, ...]

    @classmethod
    def from_vehicle(cls, vehicle: Vehicle) -> ThrusterConfig:
        return cls(
            matrix=_frozen(np.column_stack([t.column() for t in vehicle.thrusters])),
            lower=_frozen([t.lower for t in vehicle.thrusters]),
            upper=_frozen([t.upper for t in vehicle.thrusters]),
            names=tuple(t.name for t in vehicle.thrusters),
        )

    @property
    def count(self) -> int:
        return self.matrix.shape[1]

    def pseudo_inverse(self) -> np.ndarray:
        """Moore-Penrose pseudo-inverse of ``B_T``, shape (n_thrusters, 4)."""
        return np.linalg.pinv(self.matrix)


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
    """Anything that turns a desired body force ``tau_c`` (4,) into thruster commands."""

    config: ThrusterConfig

    def allocate(self, tau_c: np.ndarray) -> Allocation: ...


class PseudoInverseClipAllocator:
    """Paper-mode allocation (SPEC §2.2): ``u = clip(pinv(B_T) tau_c, lower, upper)``."""

    kind = "pinv-clip"

    def __init__(self, config: ThrusterConfig) -> None:
        self.config = config
        self._pinv = config.pseudo_inverse()

    def allocate(self, tau_c: np.ndarray) -> Allocation:
        commanded = ordered_matvec(self._pinv, tau_c)
        applied = np.clip(commanded, self.config.lower, self.config.upper)
        saturated = (applied <= self.config.lower) | (applied >= self.config.upper)
        tau = ordered_matvec(self.config.matrix, applied)
        return Allocation(commanded, applied, tau, saturated)


class RedistributedPseudoInverseAllocator:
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
    construction (:attr:`reduced`); both simulation engines use the same table, so they agree
    bit for bit. Products are summed by :func:`ordered_matvec`.

    Parameters
    ----------
    config : the thruster layout and limits (N).

    Attributes
    ----------
    reduced : shape ``(2^n, n, 4)``; ``reduced[mask]`` holds ``pinv(B_T[:, free])`` (N per N in
        the force columns, N per N m = 1/m in the moment column) in the rows of the free
        thrusters (bit ``j`` of ``mask`` set: thruster ``j`` free) and zeros elsewhere.
    """

    kind = "redistributed"
    #: Largest thruster count whose table of ``2^n`` reduced pseudo-inverses is built.
    MAX_THRUSTERS = 12

    def __init__(self, config: ThrusterConfig) -> None:
        m = config.count
        if m > self.MAX_THRUSTERS:
            raise ValueError(
                f"redistributed allocation supports at most {self.MAX_THRUSTERS} thrusters, got {m}"
            )
        self.config = config
        self._pinv = config.pseudo_inverse()
        self._bits = 1 << np.arange(m, dtype=np.int64)
        reduced = np.zeros((1 << m, m, 4))
        for mask in range(1, 1 << m):
            free = (mask & self._bits) != 0
            reduced[mask, free] = np.linalg.pinv(config.matrix[:, free])
        self.reduced = _frozen(reduced)

    def allocate(self, tau_c: np.ndarray) -> Allocation:
        lower, upper, matrix = self.config.lower, self.config.upper, self.config.matrix
        commanded = ordered_matvec(self._pinv, tau_c)
        u = commanded.copy()
        free = np.ones(self.config.count, dtype=bool)
        for _ in range(self.config.count):
            high = free & (u > upper)
            low = free & (u < lower)
            if not (high.any() or low.any()):
                break
            u[high] = upper[high]
            u[low] = lower[low]
            free &= ~(high | low)
            if not free.any():
                break
            fixed = ~free
            tau_r = tau_c - ordered_matvec(matrix[:, fixed], u[fixed])
            u[free] = ordered_matvec(self.reduced[int(self._bits[free].sum())], tau_r)[free]
        applied = np.clip(u, lower, upper)
        saturated = (applied <= lower) | (applied >= upper)
        tau = ordered_matvec(matrix, applied)
        return Allocation(commanded, applied, tau, saturated)


#: ``[allocation] kind`` -> allocator class.
ALLOCATORS: dict[str, type] = {
    cls.kind: cls for cls in (PseudoInverseClipAllocator, RedistributedPseudoInverseAllocator)
}
