"""Gains of the double-loop sliding-mode controllers and their Table 2 defaults."""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

#: Table 2 of the paper, per controller kind. Every gain applies to all 4 DoF unless a 4-vector
#: is given.
TABLE2: dict[str, dict[str, float]] = {
    "dsmc": {"gamma1": 0.3, "gamma2": 3.0, "rho1": 0.1, "rho3": 0.01},
    "stdsmc": {"gamma1": 0.3, "gamma2": 3.0, "rho1": 0.1, "rho2": 0.15, "rho3": 0.01, "k": 1.0},
    "ndo-stdsmc": {
        "gamma1": 0.3,
        "gamma2": 3.0,
        "rho1": 0.1,
        "rho2": 0.036,
        "rho3": 0.0005,
        "k": 1.0,
        "K": 30.0,
    },
}


@dataclass(frozen=True)
class SlidingModeGains:
    """Gains of (18), (21), (31), (33) and the observer (10), each a (4,) array (one per DoF).

    Attributes
    ----------
    gamma1 : Gamma_1 of the outer surface (18), 1/s.
    gamma2 : Gamma_2 of the inner surface (31), 1/s.
    rho1 : outer reaching-law gain (21) (DSMC: linear gain of its law).
    rho2 : inner super-twisting gain (33); unused by DSMC.
    rho3 : inner switching gain: of ``sign S_n`` (DSMC) or of ``∫ sign S_n`` (33).
    k : outer linear reaching gain of (21), 1/s; unused by DSMC.
    K : observer gain of (10), 1/s; used by NDO-STDSMC only.
    """

    gamma1: np.ndarray
    gamma2: np.ndarray
    rho1: np.ndarray
    rho2: np.ndarray
    rho3: np.ndarray
    k: np.ndarray
    K: np.ndarray

    @classmethod
    def for_kind(cls, kind: str, **overrides) -> SlidingModeGains:
        """Table 2 gains of ``kind`` with ``overrides`` (scalars or 4-vectors) applied."""
        if kind not in TABLE2:
            raise KeyError(f"no Table 2 gains for controller kind {kind!r}")
        unknown = set(overrides) - set(TABLE2[kind])
        if unknown:
            raise KeyError(
                f"{kind} has no gain(s) {sorted(unknown)}; it has {sorted(TABLE2[kind])}"
            )
        values = {f.name: 0.0 for f in fields(cls)}
        values.update(TABLE2[kind])
        values.update(overrides)
        return cls(**{k: _vec4(k, v) for k, v in values.items()})

    def as_dict(self) -> dict[str, list[float]]:
        return {f.name: getattr(self, f.name).tolist() for f in fields(self)}


def _vec4(name: str, value) -> np.ndarray:
    a = np.array(value, dtype=float)
    if a.ndim == 0:
        a = np.full(4, float(a))
    elif a.shape != (4,):
        raise ValueError(f"gain {name} must be a number or 4 numbers, got {value}")
    if not (np.isfinite(a).all() and (a >= 0).all()):
        raise ValueError(f"gain {name} must be finite and non-negative, got {value}")
    a.setflags(write=False)
    return a
