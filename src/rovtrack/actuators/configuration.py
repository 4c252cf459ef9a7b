"""The thruster configuration matrix ``B_T``: ``tau_T = B_T u`` and saturation (docs/spec.md §2.2).

``tau_T = B_T u`` maps the thrusts ``u`` (N) to the body-frame generalized force ``tau_T``
(4-DoF ``[X, Y, Z, N]`` or 6-DoF ``[X, Y, Z, K, M, N]``; N and N m).

The laws work on one packed block per allocator (:func:`pack_block`): ``pinv(B_T)``
(m x n, row-major), ``B_T`` (n x m), lower and upper limits (m each), with ``n`` the vehicle's
DoF and ``m`` its thruster count; the thruster-dynamics block follows
(:func:`dynamics_offset`, :mod:`.dynamics`). Products are summed left to right.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._jit import law
from ..vehicle.params import Vehicle


def frozen(a: np.ndarray) -> np.ndarray:
    """``a`` as a read-only float array."""
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def pack_block(pinv: np.ndarray, matrix: np.ndarray, lower, upper) -> np.ndarray:
    """The allocation block: ``pinv`` (m x n), ``B_T`` (n x m), lower (m), upper (m)."""
    return np.concatenate([pinv.ravel(), matrix.ravel(), lower, upper])


@law(inline="ir")
def apply(p, m, n, u, tau_T):
    """``tau_T = B_T u``, each row summed left to right."""
    b = m * n
    for i in range(n):
        a = p[b + i * m] * u[0]
        for j in range(1, m):
            a = a + p[b + i * m + j] * u[j]
        tau_T[i] = a


@law(inline="llvm")
def saturate_and_apply(p, m, n, u, sat, tau_T):
    """Clip ``u`` into the limits in place, flag saturated thrusters, ``tau_T = B_T u``."""
    lo = 2 * m * n
    hi = lo + m
    for j in range(m):
        a = u[j]
        a = a if a >= p[lo + j] else p[lo + j]
        a = a if a <= p[hi + j] else p[hi + j]
        u[j] = a
        sat[j] = (a <= p[lo + j]) or (a >= p[hi + j])
    apply(p, m, n, u, tau_T)


@law(inline="ir")
def dynamics_offset(m, n):
    """Where the thruster-dynamics block starts in a run's allocation row (after the limits)."""
    return 2 * m * n + 2 * m


@dataclass(frozen=True)
class ThrusterConfig:
    """The layout as arrays.

    Attributes
    ----------
    matrix : ``B_T``, shape (dof, n_thrusters); column j is thruster j's generalized force per
        newton (docs/spec.md §2.2 for 4 DoF, ``[d_j; r_j x d_j]`` for 6 DoF).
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
            matrix=frozen(np.column_stack([t.column(vehicle.dof) for t in vehicle.thrusters])),
            lower=frozen([t.lower for t in vehicle.thrusters]),
            upper=frozen([t.upper for t in vehicle.thrusters]),
            names=tuple(t.name for t in vehicle.thrusters),
        )

    @property
    def count(self) -> int:
        """Number of thrusters m."""
        return self.matrix.shape[1]

    @property
    def dof(self) -> int:
        """Rows of ``B_T``: the vehicle's DoF."""
        return self.matrix.shape[0]

    def pseudo_inverse(self) -> np.ndarray:
        """Moore-Penrose pseudo-inverse of ``B_T``, shape (n_thrusters, dof)."""
        return np.linalg.pinv(self.matrix)
