"""The open-loop "controller": a constant body wrench or constant thruster forces.

For step responses and free-decay tests (``[controller] kind = "open-loop"``):

- ``tau = [...]``, one value per DoF of the vehicle (N, N m; ``[X, Y, Z, N]`` or
  ``[X, Y, Z, K, M, N]``), is a body wrench allocated like any command;
- ``u = [...]``, one force per thruster (N), is applied directly after clipping to the limits.

Neither uses the measurements; the scenario's trajectory only fills the error columns.
Packed parameters: the mode (:data:`MODE_WRENCH` or :data:`MODE_THRUST`), the number of values,
the values.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from .._jit import law
from .._shapes import Block
from ..kinds import CONTROLLERS

OPEN_LOOP_TAG = CONTROLLERS.tag("open-loop")
#: What a controller's command holds (shared with :mod:`rovtrack.sim.dispatch`).
MODE_CONTROLLED, MODE_WRENCH, MODE_THRUST = 0, 1, 2
#: Packed parameters: the mode, the number of values, then the values (``count`` floats: the
#: block's variable tail, declared with size 0).
PARAMETERS = Block("P_", ("mode", 1), ("count", 1), ("values", 0))
P_MODE, P_COUNT, P_VALUES = PARAMETERS.offsets


@law
def command(p, tau_req, u_direct):
    """Copy the constant wrench into ``tau_req`` or the thrusts into ``u_direct``; the mode."""
    n = int(p[P_COUNT])
    mode = int(p[P_MODE])
    target = tau_req if mode == MODE_WRENCH else u_direct
    for i in range(n):
        target[i] = p[P_VALUES + i]
    return mode


class OpenLoop:
    """Constant wrench (``tau``) or constant thrusts (``u``); exactly one must be given.

    The protocol's ``command`` returns the wrench (``tau`` mode) or zeros (``u`` mode, the
    thrusts being :attr:`direct_thrust`); ``update`` does nothing.
    """

    kind = "open-loop"
    TAG = OPEN_LOOP_TAG
    has_observer = False
    state = np.zeros(0)
    #: The settings a scenario may give (``[controller]`` keys): exactly one of them.
    GAINS = ("tau", "u")
    #: Nothing to tune.
    TUNABLE: ClassVar[dict[str, tuple[float, float]]] = {}

    def __init__(self, model=None, sample_time: float = 0.01, tau=None, u=None) -> None:
        if (tau is None) == (u is None):
            raise ValueError("open-loop needs exactly one of tau (a wrench) or u (thrusts)")
        values = np.asarray(tau if u is None else u, dtype=float)
        if values.ndim != 1 or values.size == 0 or not np.all(np.isfinite(values)):
            raise ValueError("open-loop tau/u must be a non-empty list of finite numbers")
        self.mode = MODE_WRENCH if u is None else MODE_THRUST
        self.values = values
        self.params = np.concatenate(
            [PARAMETERS.pack(mode=self.mode, count=values.size, values=()), values]
        )
        self.direct_thrust = values.copy() if self.mode == MODE_THRUST else None

    @property
    def gains(self):
        return None

    def reset(self, eta0, nu0) -> None:
        pass

    def command(self, t, eta, nu, eta_d, eta_d_dot) -> np.ndarray:
        return self.values.copy() if self.mode == MODE_WRENCH else np.zeros(4)

    def update(self, nu, tau_applied, dt) -> None:
        pass

    def disturbance_estimate(self) -> None:
        return None
