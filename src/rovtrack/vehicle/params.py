"""Vehicle parameters: plain, frozen data (SPEC §2, Table 1 of the paper).

Parameters are separate from the derived model (:mod:`rovtrack.vehicle.model`) and from the state
(``eta``, ``nu`` arrays owned by the simulation).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

#: The 12 hydrodynamic coefficients that model uncertainty scales (SPEC §2.3):
#: 4 added masses, 4 linear and 4 quadratic damping derivatives.
HYDRODYNAMIC_COEFFICIENTS: tuple[str, ...] = (
    "Xud", "Yvd", "Zwd", "Nrd",
    "Xu", "Yv", "Zw", "Nr",
    "Xuu", "Yvv", "Zww", "Nrr",
)  # fmt: skip


@dataclass(frozen=True)
class VehicleParams:
    """Rigid-body and hydrodynamic parameters of the 4-DoF model (2).

    Fossen's convention: added-mass (``*d``) and damping derivatives are negative numbers.

    Attributes
    ----------
    m : rigid-body mass, kg.
    Iz : moment of inertia about body z, kg m^2.
    Xud, Yvd, Zwd : added mass in surge, sway, heave, kg.
    Nrd : added inertia in yaw, kg m^2.
    Xu, Yv, Zw : linear damping, N s/m.  Nr : N m s.
    Xuu, Yvv, Zww : quadratic damping, N s^2/m^2.  Nrr : N m s^2.
    W_minus_B : weight minus buoyancy, N (positive sinks; body z points down).
    """

    m: float
    Iz: float
    Xud: float
    Yvd: float
    Zwd: float
    Nrd: float
    Xu: float
    Yv: float
    Zw: float
    Nr: float
    Xuu: float
    Yvv: float
    Zww: float
    Nrr: float
    W_minus_B: float

    def with_uncertainty(self, delta: float | np.ndarray) -> VehicleParams:
        """The plant of SPEC §2.3: each hydrodynamic coefficient times ``(1 + delta_i)``.

        Parameters
        ----------
        delta
            One relative perturbation for all 12 coefficients, or 12 of them in the order of
            :data:`HYDRODYNAMIC_COEFFICIENTS`. ``m``, ``Iz`` and ``W - B`` are not perturbed.
        """
        d = np.broadcast_to(np.asarray(delta, dtype=float), (len(HYDRODYNAMIC_COEFFICIENTS),))
        changes = {
            name: getattr(self, name) * (1.0 + float(di))
            for name, di in zip(HYDRODYNAMIC_COEFFICIENTS, d, strict=True)
        }
        return dataclasses.replace(self, **changes)

    def replace(self, **changes: float) -> VehicleParams:
        """A copy with single parameters replaced (e.g. ``m=4600.0``)."""
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class Thruster:
    """One thruster: position in the body frame and thrust direction.

    Attributes
    ----------
    name : label used in logs and figures.
    x, y : position in the body frame (FRD), m.
    alpha : thrust direction in the body x-y plane measured from body x about body z, rad
        (ignored when ``vertical``).
    vertical : pushes along body +z (down) when True.
    lower, upper : thrust limits, N (``lower < 0 < upper``).
    """

    name: str
    lower: float
    upper: float
    x: float = 0.0
    y: float = 0.0
    alpha: float = 0.0
    vertical: bool = False

    def column(self) -> np.ndarray:
        """This thruster's column of B_T (SPEC §2.2): force/moment per newton of thrust."""
        if self.vertical:
            return np.array([0.0, 0.0, 1.0, 0.0])
        c, s = np.cos(self.alpha), np.sin(self.alpha)
        return np.array([c, s, 0.0, self.x * s - self.y * c])


@dataclass(frozen=True)
class Vehicle:
    """A named vehicle: parameters plus thruster layout, with the provenance of each value."""

    name: str
    params: VehicleParams
    thrusters: tuple[Thruster, ...]
    provenance: dict[str, str] = field(default_factory=dict, compare=False)

    def with_params(self, params: VehicleParams) -> Vehicle:
        """The same vehicle with other parameters (e.g. the perturbed plant)."""
        return dataclasses.replace(self, params=params)
