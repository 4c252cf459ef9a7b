"""Thruster configuration matrix ``B_T`` and thrust allocation (SPEC §2.2).

``tau_T = B_T u`` maps the 8 thrusts ``u`` (N) to the body-frame force/moment ``tau_T``
(N, N, N, N m). Paper-mode allocation is ``u = clip(pinv(B_T) tau_c, lower, upper)``.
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
