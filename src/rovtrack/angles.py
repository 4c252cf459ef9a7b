"""Angle conventions (SPEC §1)."""

from __future__ import annotations

import numpy as np


def wrap_angle(a):
    """Wrap an angle (rad) to ``[-pi, pi)``: ``(a + pi) mod 2 pi - pi``. Works on arrays."""
    return np.mod(np.asarray(a) + np.pi, 2.0 * np.pi) - np.pi


def pose_error(eta_d: np.ndarray, eta: np.ndarray) -> np.ndarray:
    """Tracking error ``eta_e = eta_d - eta`` with the yaw component wrapped (SPEC §1, §4)."""
    e = np.asarray(eta_d, dtype=float) - np.asarray(eta, dtype=float)
    e[..., 3] = wrap_angle(e[..., 3])
    return e
