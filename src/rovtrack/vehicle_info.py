"""What a user checks first about a vehicle: its mass matrix, thruster matrix and limits, and
its hydrostatics (``rovtrack vehicle``).

For a 6-DoF vehicle the small-angle roll and pitch dynamics about CO are
``M_44 phi_ddot + k_44 phi = 0`` with ``M_44 = I_xx + A_44`` (the rigid-body inertia about CO
plus the added inertia, i.e. the diagonal of ``M = M_RB + M_A``) and the restoring stiffness
``k_44 = dg_4/dphi = z_g W - z_b B`` (Fossen 2021 (4.6) at zero roll and pitch); the same
stiffness holds in pitch. The metacentric height of a submerged body is ``GM = k / B`` (the
distance of the CG below the CB when W = B), and the natural periods are
``T = 2 pi sqrt(M_ii / k)`` (undamped, uncoupled).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .actuators.configuration import ThrusterConfig
from .vehicle.model import build_model
from .vehicle.params import Vehicle


def _period(inertia: float, stiffness: float) -> float | None:
    """``2 pi sqrt(inertia / stiffness)`` (s), or None when not statically stable."""
    return 2.0 * math.pi * math.sqrt(inertia / stiffness) if stiffness > 0 else None


def vehicle_summary(vehicle: Vehicle) -> dict[str, Any]:
    """The vehicle's key numbers as plain data (lists, floats; JSON-ready)."""
    model = build_model(vehicle.params)
    config = ThrusterConfig.from_vehicle(vehicle)
    p = vehicle.params
    out: dict[str, Any] = {
        "name": vehicle.name,
        "dof": vehicle.dof,
        "mass_matrix": model.mass_matrix.tolist(),
        "thruster_matrix": config.matrix.tolist(),
        "thrusters": list(config.names),
        "lower": config.lower.tolist(),
        "upper": config.upper.tolist(),
        "W_minus_B": float(p.W_minus_B),
        "rank_B_T": int(np.linalg.matrix_rank(config.matrix)),
    }
    if vehicle.dof == 6:
        M = model.mass_matrix
        stiffness = p.r_g[2] * p.W - p.r_b[2] * p.B
        out.update(
            W=p.W,
            B=p.B,
            r_g=list(p.r_g),
            r_b=list(p.r_b),
            restoring_stiffness=stiffness,
            GM_T=stiffness / p.B,
            GM_L=stiffness / p.B,
            roll_period=_period(M[3, 3], stiffness),
            pitch_period=_period(M[4, 4], stiffness),
        )
    return out


def _matrix(rows, names) -> list[str]:
    width = max(len(n) for n in names)
    return [
        f"  {name:>{width}} " + " ".join(f"{v:10.4g}" for v in row)
        for name, row in zip(names, rows, strict=True)
    ]


def format_summary(info: dict[str, Any]) -> list[str]:
    """:func:`vehicle_summary` as lines of text."""
    axes = ("X", "Y", "Z", "K", "M", "N") if info["dof"] == 6 else ("X", "Y", "Z", "N")
    lines = [f"vehicle {info['name']}: {info['dof']} DoF, {len(info['thrusters'])} thrusters"]
    lines.append("mass matrix M = M_RB + M_A (kg, kg m, kg m^2):")
    lines += _matrix(info["mass_matrix"], axes)
    lines.append(f"thruster matrix B_T (rank {info['rank_B_T']}; columns: thrusters 1..m):")
    lines += _matrix(info["thruster_matrix"], axes)
    lines.append("thrusters (lower, upper limits in N):")
    for name, lo, hi in zip(info["thrusters"], info["lower"], info["upper"], strict=True):
        lines.append(f"  {name}: [{lo:g}, {hi:g}]")
    lines.append(f"W - B = {info['W_minus_B']:.6g} N (positive: the vehicle sinks)")
    if info["dof"] == 6:
        lines.append(
            f"W = {info['W']:.6g} N, B = {info['B']:.6g} N, r_g = {info['r_g']} m, "
            f"r_b = {info['r_b']} m"
        )
        lines.append(
            f"restoring stiffness z_g W - z_b B = {info['restoring_stiffness']:.6g} N m/rad; "
            f"metacentric heights GM_T = GM_L = {info['GM_T']:.4g} m"
        )
        for axis in ("roll", "pitch"):
            period = info[f"{axis}_period"]
            text = f"{period:.3f} s" if period is not None else "none (not statically stable)"
            lines.append(f"small-angle {axis} natural period: {text}")
    return lines
