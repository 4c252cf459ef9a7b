"""Derived, read-only model arrays, computed once from the parameters (4-DoF and 6-DoF).

:class:`VehicleModel` is the 4-DoF model of (2); :class:`VehicleModel6` the 6-DoF rigid body of
docs/spec.md §8. Each knows its plant law module (``law``: :mod:`.dof4` or :mod:`.dof6`), packs
into that module's float block and gives the 4-DoF model the paper's controllers use
(:meth:`controller_model`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import dof4, dof6
from .params import Vehicle6Params, VehicleParams

#: The heave restoring signs of a 4-DoF plant (``[vehicle] restoring``; docs/spec.md §2).
RESTORING: tuple[str, ...] = ("paper", "fossen")


def _restoring(value: str) -> str:
    """``value`` if it is one of :data:`RESTORING`, else ValueError (never a silent default)."""
    if value not in RESTORING:
        raise ValueError(f"restoring: expected one of {RESTORING}, got {value!r}")
    return value


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def skew(a) -> np.ndarray:
    """``S(a)`` with ``S(a) b = a x b`` (Fossen 2021 (2.10))."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


@dataclass(frozen=True)
class VehicleModel:
    """Vectors of the 4-DoF model equations; all in the body frame, SI units.

    Attributes
    ----------
    mass : diagonal of ``M = diag(m - Xud, m - Yvd, m - Zwd, Iz - Nrd)`` (Table 1), shape (4,).
    linear_damping : ``[Xu, Yv, Zw, Nr]`` (negative numbers), shape (4,).
    quadratic_damping : ``[Xuu, Yvv, Zww, Nrr]`` (negative numbers), shape (4,).
    restoring : the restoring vector ``g`` on the left of (2), shape (4,): ``[0, 0, W - B, 0]``
        in paper mode (Table 1), ``[0, 0, -(W - B), 0]`` with Fossen's sign (docs/spec.md).
    added_mass : ``diag M_A = [-Xud, -Yvd, -Zwd, -Nrd]`` (positive), shape (4,): the part of
        ``mass`` that a current's relative velocity acts on (``M_RB = mass - added_mass``).
        None: not known (the plant cannot then be simulated in a current).
    """

    mass: np.ndarray
    linear_damping: np.ndarray
    quadratic_damping: np.ndarray
    restoring: np.ndarray
    added_mass: np.ndarray | None = None

    dof = 4
    law = dof4

    @classmethod
    def from_params(cls, p: VehicleParams, restoring: str = "paper") -> VehicleModel:
        """The model of ``p``; ``restoring="fossen"`` flips the heave restoring sign.

        Raises ValueError for any ``restoring`` but those of :data:`RESTORING`.
        """
        heave = p.W_minus_B if _restoring(restoring) == "paper" else -p.W_minus_B
        return cls(
            mass=_frozen([p.m - p.Xud, p.m - p.Yvd, p.m - p.Zwd, p.Iz - p.Nrd]),
            linear_damping=_frozen([p.Xu, p.Yv, p.Zw, p.Nr]),
            quadratic_damping=_frozen([p.Xuu, p.Yvv, p.Zww, p.Nrr]),
            restoring=_frozen([0.0, 0.0, heave, 0.0]),
            added_mass=_frozen([-p.Xud, -p.Yvd, -p.Zwd, -p.Nrd]),
        )

    def pack(self) -> np.ndarray:
        """The model as the 16-float block of :mod:`.dof4`."""
        return dof4.pack(self)

    def plant_block(self) -> np.ndarray:
        """The model as the simulated plant's block (:func:`.dof4.pack_plant`, 20 floats)."""
        return dof4.pack_plant(self)

    @property
    def mass_matrix(self) -> np.ndarray:
        """``M`` as a 4x4 matrix."""
        return np.diag(self.mass)

    def controller_model(self) -> VehicleModel:
        """The model the paper's controllers use on this vehicle: itself."""
        return self


@dataclass(frozen=True)
class VehicleModel6:
    """Matrices of the 6-DoF model (docs/spec.md §8); body frame FRD about CO, SI units.

    Attributes
    ----------
    rigid_mass : ``M_RB`` (6x6), Fossen 2021 (3.44) with ``I_o = I_g - m S(r_g)^2``.
    added_mass : ``M_A`` (6x6, symmetric).
    inverse_mass : ``(M_RB + M_A)^-1``.
    linear_damping, quadratic_damping : damping derivatives (6,), negative numbers.
    weight, buoyancy : ``W``, ``B``, N.  r_g, r_b : CG and CB from CO, m.
    """

    rigid_mass: np.ndarray
    added_mass: np.ndarray
    inverse_mass: np.ndarray
    linear_damping: np.ndarray
    quadratic_damping: np.ndarray
    weight: float
    buoyancy: float
    r_g: np.ndarray
    r_b: np.ndarray

    dof = 6
    law = dof6

    @classmethod
    def from_params(cls, p: Vehicle6Params, restoring: str = "paper") -> VehicleModel6:
        """The model of ``p`` (``restoring`` is checked and otherwise unused: 6 DoF is Fossen's)."""
        _restoring(restoring)
        r_g = p.array("r_g")
        S = skew(r_g)
        rigid = np.zeros((6, 6))
        rigid[:3, :3] = p.m * np.eye(3)
        rigid[:3, 3:] = -p.m * S
        rigid[3:, :3] = p.m * S
        rigid[3:, 3:] = p.array("inertia") - p.m * S @ S
        added = p.array("added_mass")
        return cls(
            rigid_mass=_frozen(rigid),
            added_mass=_frozen(added),
            inverse_mass=_frozen(np.linalg.inv(rigid + added)),
            linear_damping=_frozen(p.linear_damping),
            quadratic_damping=_frozen(p.quadratic_damping),
            weight=float(p.W),
            buoyancy=float(p.B),
            r_g=_frozen(r_g),
            r_b=_frozen(p.r_b),
        )

    def pack(self) -> np.ndarray:
        """The model as the 128-float block of :mod:`.dof6`."""
        return dof6.pack(self)

    def plant_block(self) -> np.ndarray:
        """The simulated plant's block: :meth:`pack` (``M_RB`` and ``M_A`` are in it)."""
        return dof6.pack(self)

    @property
    def mass_matrix(self) -> np.ndarray:
        """``M = M_RB + M_A`` (6x6)."""
        return self.rigid_mass + self.added_mass

    def controller_model(self) -> VehicleModel:
        """The 4-DoF model the paper's controllers use on this vehicle (docs/spec.md §8).

        ``M0 = diag(M11, M22, M33, M66)`` of ``M = M_RB + M_A``; ``C0`` from ``m11 = M11`` and
        ``m22 = M22`` as in (2); ``D0`` the u, v, w, r damping; ``g0 = [0, 0, -(W - B), 0]``,
        Fossen's restoring vector at zero roll and pitch.
        """
        M = self.mass_matrix
        axes = [0, 1, 2, 5]
        return VehicleModel(
            mass=_frozen(M[axes, axes]),
            linear_damping=_frozen(self.linear_damping[axes]),
            quadratic_damping=_frozen(self.quadratic_damping[axes]),
            restoring=_frozen([0.0, 0.0, -(self.weight - self.buoyancy), 0.0]),
            added_mass=_frozen(self.added_mass[axes, axes]),
        )


def build_model(params: VehicleParams | Vehicle6Params, restoring: str = "paper"):
    """The model of a 4- or 6-DoF parameter set."""
    if isinstance(params, Vehicle6Params):
        return VehicleModel6.from_params(params, restoring)
    return VehicleModel.from_params(params, restoring)
