"""Labelled simulation results (docs/spec.md §5's log) that convert to pandas."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

# Suffixes of the 4- and 6-DoF columns (generalized axes, body velocities): the one table.
from ..axes import AXES, AXES_6DOF, VELOCITY_AXES, VELOCITY_AXES_6DOF, axes_of

#: Suffixes of the current's columns (NED velocity components).
CURRENT_AXES: tuple[str, ...] = ("n", "e", "d")
#: Series over the controller's axes (the observer's): x, y, z, psi, or all six of a 6-DoF
#: controller.
_CONTROLLED_SERIES = ("tau_L", "tau_hat_L")

#: Logged 4-vector series: attribute -> column prefix.
_VECTOR_SERIES: dict[str, str] = {
    "eta": "eta",
    "eta_d": "eta_d",
    "eta_d_dot": "eta_d_dot",
    "error": "e",
    "tau_c": "tau_c",
    "tau_T": "tau_T",
    "tau_d": "tau_d",
    "tau_L": "tau_L",
    "tau_hat_L": "tau_hat_L",
}


@dataclass
class SimResult:
    """One closed-loop run, one row per step ``k = 0 … n-1`` (logged before the plant step).

    Attributes (shape ``(n, dof)`` unless stated, dof = 4 or 6; frames, units: docs/spec.md §1, §8)
    ----------
    t : (n,) time, s.
    eta, nu : pose (inertial) and body velocity.
    eta_d, eta_d_dot : reference pose and rate (inertial; roll and pitch references are 0).
    error : ``eta_d - eta``, angles wrapped to [-pi, pi).
    u_cmd : (n, m) thrusts asked for before saturation, N.
    u : (n, m) thrusts applied after saturation, N.
    saturated : (n, m) bool, thruster at a limit.
    tau_c : the generalized force asked of the allocation (the controller's).
    tau_T : applied body force ``B_T u``.
    tau_d : external disturbance, body frame.
    tau_L : (n, c) lumped disturbance ``M0 nu_dot + N0(nu) - tau_T`` over the controller's
        axes: x, y, z, psi (c = 4), or all six of a 6-DoF controller (docs/spec.md §4.1).
    tau_hat_L : (n, c) the observer's estimate, or None for controllers without one.
    meta : scenario name, controller kind, dt, thrust limits, ...
    u_delivered : (n, m) thrusts the thrusters delivered (thruster dynamics, faults), N, or None.
    eta_meas, nu_meas : what the navigation sensors measured (the controller's inputs), or None.
    current : (n, 3) the current's velocity, NED, m/s, or None in still water.
    engine_metrics : the metrics (:func:`rovtrack.metrics.compute_metrics`'s dict) that the
        compiled engine accumulated while it ran, the same numbers ``compute_metrics`` gives
        for this result (the one accumulator law over the same values, tested); None from the
        Python engine and for results derived from another (a slice, ``controlled()``).
    """

    t: np.ndarray
    eta: np.ndarray
    nu: np.ndarray
    eta_d: np.ndarray
    eta_d_dot: np.ndarray
    error: np.ndarray
    u_cmd: np.ndarray
    u: np.ndarray
    saturated: np.ndarray
    tau_c: np.ndarray
    tau_T: np.ndarray
    tau_d: np.ndarray
    tau_L: np.ndarray
    tau_hat_L: np.ndarray | None
    meta: dict[str, Any] = field(default_factory=dict)
    u_delivered: np.ndarray | None = None
    eta_meas: np.ndarray | None = None
    nu_meas: np.ndarray | None = None
    current: np.ndarray | None = None
    engine_metrics: dict[str, Any] | None = field(default=None, repr=False, compare=False)

    @property
    def steps(self) -> int:
        return self.t.size

    @property
    def dt(self) -> float:
        return float(self.meta["dt"])

    @property
    def dof(self) -> int:
        """4 or 6."""
        return self.eta.shape[1]

    def controlled(self) -> SimResult:
        """The paper's 4 controlled axes of this result: itself on 4 DoF; on 6 DoF ``x, y, z,
        psi`` of the pose, reference, error and forces and ``u, v, w, r`` of the velocity
        (what the 4-DoF tables and figures show)."""
        if self.dof == 4:
            return self
        pose = [0, 1, 2, 5]

        def pick(a):
            return None if a is None else np.ascontiguousarray(a[:, pose])

        def pick_controlled(a):  # a 6-DoF controller's tau_L has 6 columns, a 4-DoF one's 4
            return a if a is None or a.shape[1] == 4 else pick(a)

        return SimResult(
            t=self.t,
            eta=pick(self.eta),
            nu=pick(self.nu),
            eta_d=pick(self.eta_d),
            eta_d_dot=pick(self.eta_d_dot),
            error=pick(self.error),
            u_cmd=self.u_cmd,
            u=self.u,
            saturated=self.saturated,
            tau_c=pick(self.tau_c),
            tau_T=pick(self.tau_T),
            tau_d=pick(self.tau_d),
            tau_L=pick_controlled(self.tau_L),
            tau_hat_L=pick_controlled(self.tau_hat_L),
            meta=self.meta,
            u_delivered=self.u_delivered,
            eta_meas=pick(self.eta_meas),
            nu_meas=pick(self.nu_meas),
            current=self.current,
        )

    def columns(self) -> dict[str, np.ndarray]:
        """Flat, named columns (the CSV/Parquet layout; see ``docs/notation.md``)."""
        axes, velocity = (AXES_6DOF, VELOCITY_AXES_6DOF) if self.dof == 6 else (AXES, VELOCITY_AXES)
        cols: dict[str, np.ndarray] = {"t": self.t}
        for attr, prefix in _VECTOR_SERIES.items():
            values = getattr(self, attr)
            if attr == "eta":
                cols.update({f"eta_{a}": values[:, i] for i, a in enumerate(axes)})
                cols.update({f"nu_{a}": self.nu[:, i] for i, a in enumerate(velocity)})
                continue
            if values is None:
                continue
            names = axes_of(values.shape[1]) if attr in _CONTROLLED_SERIES else axes
            cols.update({f"{prefix}_{a}": values[:, i] for i, a in enumerate(names)})
        for j in range(self.u.shape[1]):
            cols[f"u_cmd_{j + 1}"] = self.u_cmd[:, j]
            cols[f"u_{j + 1}"] = self.u[:, j]
            cols[f"sat_{j + 1}"] = self.saturated[:, j]
            if self.u_delivered is not None:
                cols[f"u_del_{j + 1}"] = self.u_delivered[:, j]
        if self.eta_meas is not None:
            cols.update({f"eta_meas_{a}": self.eta_meas[:, i] for i, a in enumerate(axes)})
            cols.update({f"nu_meas_{a}": self.nu_meas[:, i] for i, a in enumerate(velocity)})
        if self.current is not None:
            cols.update({f"current_{a}": self.current[:, i] for i, a in enumerate(CURRENT_AXES)})
        return cols

    def to_frame(self):
        """A :class:`pandas.DataFrame` of :meth:`columns`, indexed by step."""
        import pandas as pd

        return pd.DataFrame(self.columns())

    @classmethod
    def from_frame(cls, frame, meta: dict[str, Any]) -> SimResult:
        """Rebuild a result from :meth:`to_frame`'s layout (e.g. a ``timeseries.parquet``)."""

        six = "eta_phi" in frame.columns
        full, velocity = (AXES_6DOF, VELOCITY_AXES_6DOF) if six else (AXES, VELOCITY_AXES)
        controlled = AXES_6DOF if "tau_L_phi" in frame.columns else AXES

        def vec(prefix: str, axes=full):
            names = [f"{prefix}_{a}" for a in axes]
            if not all(n in frame.columns for n in names):
                return None
            return frame[names].to_numpy(dtype=float)

        m = sum(1 for c in frame.columns if c.startswith("u_cmd_"))
        return cls(
            t=frame["t"].to_numpy(dtype=float),
            eta=vec("eta"),
            nu=vec("nu", velocity),
            eta_d=vec("eta_d"),
            eta_d_dot=vec("eta_d_dot"),
            error=vec("e"),
            u_cmd=frame[[f"u_cmd_{j + 1}" for j in range(m)]].to_numpy(dtype=float),
            u=frame[[f"u_{j + 1}" for j in range(m)]].to_numpy(dtype=float),
            saturated=frame[[f"sat_{j + 1}" for j in range(m)]].to_numpy(dtype=bool),
            tau_c=vec("tau_c"),
            tau_T=vec("tau_T"),
            tau_d=vec("tau_d"),
            tau_L=vec("tau_L", controlled),
            tau_hat_L=vec("tau_hat_L", controlled),
            meta=dict(meta),
            u_delivered=frame[[f"u_del_{j + 1}" for j in range(m)]].to_numpy(dtype=float)
            if f"u_del_{1}" in frame.columns
            else None,
            eta_meas=vec("eta_meas"),
            nu_meas=vec("nu_meas", velocity),
            current=vec("current", CURRENT_AXES),
        )
