"""Derived, read-only arrays of the 4-DoF model (2), computed once from :class:`VehicleParams`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .params import VehicleParams


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class VehicleModel:
    """Vectors of the model equations; all in the body frame, SI units.

    Attributes
    ----------
    mass : diagonal of ``M = diag(m - Xud, m - Yvd, m - Zwd, Iz - Nrd)`` (Table 1), shape (4,).
    linear_damping : ``[Xu, Yv, Zw, Nr]`` (negative numbers), shape (4,).
    quadratic_damping : ``[Xuu, Yvv, Zww, Nrr]`` (negative numbers), shape (4,).
    restoring : ``g = [0, 0, W - B, 0]``, shape (4,).
    """

    mass: np.ndarray
    linear_damping: np.ndarray
    quadratic_damping: np.ndarray
    restoring: np.ndarray

    @classmethod
    def from_params(cls, p: VehicleParams) -> VehicleModel:
        return cls(
            mass=_frozen([p.m - p.Xud, p.m - p.Yvd, p.m - p.Zwd, p.Iz - p.Nrd]),
            linear_damping=_frozen([p.Xu, p.Yv, p.Zw, p.Nr]),
            quadratic_damping=_frozen([p.Xuu, p.Yvv, p.Zww, p.Nrr]),
            restoring=_frozen([0.0, 0.0, p.W_minus_B, 0.0]),
        )

    def as_array(self) -> np.ndarray:
        """The model packed as one (16,) array: mass, linear, quadratic damping, restoring."""
        return np.concatenate(
            [self.mass, self.linear_damping, self.quadratic_damping, self.restoring]
        )
