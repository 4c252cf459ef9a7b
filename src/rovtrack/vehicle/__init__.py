"""The ROV: parameters, derived model, dynamics (2) and vehicle files."""

from .dynamics import (
    acceleration,
    coriolis_times_nu,
    damping_times_nu,
    kinetic_energy,
    nonlinear_terms,
    rk4_step,
    rotation,
    rotation_inverse,
)
from .loader import load_preset, load_vehicle_file, preset_names
from .model import VehicleModel
from .params import HYDRODYNAMIC_COEFFICIENTS, Thruster, Vehicle, VehicleParams

__all__ = [
    "HYDRODYNAMIC_COEFFICIENTS",
    "Thruster",
    "Vehicle",
    "VehicleModel",
    "VehicleParams",
    "acceleration",
    "coriolis_times_nu",
    "damping_times_nu",
    "kinetic_energy",
    "load_preset",
    "load_vehicle_file",
    "nonlinear_terms",
    "preset_names",
    "rk4_step",
    "rotation",
    "rotation_inverse",
]
