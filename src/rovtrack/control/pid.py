"""PID baselines: ``pid``, ``ndo-pid`` (the same with the NDO of docs/spec.md §4.1) and ``fl-pid``
(a PID on the feedback-linearized plant, i.e. computed torque).

Errors (inertial frame, the paper's 4 controlled axes): ``e = eta_d - eta`` (yaw wrapped) and
``e_dot = eta_d_dot - J(psi) nu``.

- ``pid`` and ``ndo-pid``: ``tau_c = J^T (Kp e + Ki ∫e dt + Kd e_dot) + N0(v_d)`` with the
  reference feed-forward ``v_d = J^T eta_d_dot`` (the force that holds the reference velocity
  against drag and restoring: ``N0`` of (2) at ``v_d``); ``ndo-pid`` subtracts the observer's
  ``tau_hat_L``. The gains are forces per error (N/m, N s/m, N/(m s); N m per rad for yaw).
- ``fl-pid``: ``tau_c = N0(nu) + M0 J^T (Kp e + Ki ∫e dt + Kd e_dot)``, the computed-torque
  law of Fossen (2021), *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2nd ed.,
  §15.1 (feedback linearization in the inertial frame, here with the reference acceleration
  taken as zero, as the scenarios' piecewise-linear references have none). Its gains are
  accelerations per error (1/s², 1/s, 1/s³).

Default gains, the stated rule: each axis is tuned as a second-order loop of natural frequency
``omega`` (``bandwidth``, default :data:`DEFAULT_BANDWIDTH` rad/s) and damping ratio ``zeta``
(``damping``, default 1) on the nominal inertia ``M0_i``, with the integral corner a decade
below: ``Kp = M0_i omega^2``, ``Kd = 2 zeta M0_i omega``, ``Ki = Kp omega / 10`` (for
``fl-pid`` the same without ``M0_i``). Any of ``kp``, ``ki``, ``kd`` given replaces the rule's.

Anti-windup: conditional integration (``control/windup.py``, the sliding modes' rule):
an axis whose applied force differs from the commanded one holds its integral; ``anti_windup =
"none"`` integrates always. The integral is stepped by forward Euler after it is used.

Packed parameters (:data:`PARAMETERS`): the nominal model, ``Kp``, ``Ki``, ``Kd``, the
observer's ``K`` (4 each),
the anti-windup flag. State: ``∫e``, the observer's ``S``, the last error, command and estimate.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from .._jit import law
from .._shapes import Block
from ..kinds import CONTROLLERS
from ..kinematics import wrap, yaw_rotate, yaw_rotate_transpose
from ..vehicle import dof4
from ..vehicle.model import VehicleModel
from . import observer, windup
from .base import CompiledController

PID_TAG = CONTROLLERS.tag("pid")
NDO_PID_TAG = CONTROLLERS.tag("ndo-pid")
FL_PID_TAG = CONTROLLERS.tag("fl-pid")
DEFAULT_BANDWIDTH = 0.5  # rad/s
DEFAULT_DAMPING = 1.0
ANTI_WINDUP = ("conditional", "none")

#: Packed parameters: the nominal model, the gains (4 each), the anti-windup flag.
PARAMETERS = Block(
    "P_",
    ("model", dof4.SIZE),
    ("kp", 4),
    ("ki", 4),
    ("kd", 4),
    ("kobs", 4),
    ("anti_windup", 1),
)
P_MODEL, P_KP, P_KI, P_KD, P_KOBS, P_ANTI_WINDUP = PARAMETERS.offsets
PARAMS = PARAMETERS.size
#: State: the integral, the observer's S, the last error, command and estimate.
STATE_BLOCK = Block("Z_", ("int", 4), ("obs", 4), ("e", 4), ("tau_c", 4), ("est", 4))
Z_INT, Z_OBS, Z_E, Z_TAU_C, Z_EST = STATE_BLOCK.offsets
STATE = STATE_BLOCK.size
SCRATCH = 8


@law
def reset(tag, p, z, nu):
    """Zero the integral and the signals; the observer's ``tau_hat_L(0) = 0``."""
    for i in range(STATE):
        z[i] = 0.0
    if tag == NDO_PID_TAG:
        observer.reset(p, p, P_KOBS, z, Z_OBS, nu)


@law
def command(tag, p, z, eta, nu, ref, k, tau_c, scratch):
    """``tau_c`` (4,) of ``pid``, ``ndo-pid`` or ``fl-pid`` (``tag``); see the module docstring.

    ``ref[k]`` is the step's ``[eta_d, eta_d_dot]``; ``scratch`` holds :data:`SCRATCH` floats.
    """
    c = math.cos(eta[3])
    s = math.sin(eta[3])
    for i in range(4):
        z[Z_E + i] = ref[k, i] - eta[i]
    z[Z_E + 3] = wrap(z[Z_E + 3])
    # e_dot = eta_d_dot - J(psi) nu
    rate0, rate1 = yaw_rotate(c, s, nu[0], nu[1])
    a = scratch  # the inertial PID term, then rotated into the body frame
    for i in range(4):
        rate = rate0 if i == 0 else (rate1 if i == 1 else nu[i])
        e_dot = ref[k, 4 + i] - rate
        a[i] = p[P_KP + i] * z[Z_E + i] + p[P_KI + i] * z[Z_INT + i] + p[P_KD + i] * e_dot
    a[0], a[1] = yaw_rotate_transpose(c, s, a[0], a[1])
    model_terms = scratch[4:8]
    if tag == FL_PID_TAG:
        dof4.nonlinear_terms(p, nu, model_terms)
        for i in range(4):
            tau_c[i] = model_terms[i] + p[P_MODEL + dof4.MASS + i] * a[i]
    else:
        # reference feed-forward N0(v_d), v_d = J^T eta_d_dot (held in tau_c for the call)
        tau_c[0], tau_c[1] = yaw_rotate_transpose(c, s, ref[k, 4], ref[k, 5])
        tau_c[2] = ref[k, 6]
        tau_c[3] = ref[k, 7]
        dof4.nonlinear_terms(p, tau_c, model_terms)
        for i in range(4):
            tau_c[i] = a[i] + model_terms[i]
    if tag == NDO_PID_TAG:
        observer.estimate(p, p, P_KOBS, z, Z_OBS, nu, z, Z_EST)
        for i in range(4):
            tau_c[i] = tau_c[i] - z[Z_EST + i]
    for i in range(4):
        z[Z_TAU_C + i] = tau_c[i]


@law
def update(tag, p, z, nu, tau_applied, dt, scratch):
    """Advance the observer (``ndo-pid``) and the integral by forward Euler."""
    if tag == NDO_PID_TAG:
        observer.step(p, p, P_KOBS, z, Z_OBS, nu, tau_applied, dt, scratch)
    conditional = p[P_ANTI_WINDUP] != 0.0
    for i in range(4):
        if not windup.outer_held(conditional, z, Z_TAU_C, tau_applied, i):
            z[Z_INT + i] = z[Z_INT + i] + dt * z[Z_E + i]


def default_gains(
    kind: str, model: VehicleModel, bandwidth: float = DEFAULT_BANDWIDTH, damping: float = 1.0
) -> dict[str, np.ndarray]:
    """The stated rule: ``Kp = M0 omega^2``, ``Kd = 2 zeta M0 omega``, ``Ki = Kp omega / 10``
    per axis (``fl-pid``: without ``M0``)."""
    inertia = np.ones(4) if kind == "fl-pid" else np.asarray(model.mass, dtype=float)
    kp = inertia * bandwidth**2
    return {"kp": kp, "kd": 2.0 * damping * inertia * bandwidth, "ki": kp * bandwidth / 10.0}


def _gain(name: str, value) -> np.ndarray:
    a = np.broadcast_to(np.asarray(value, dtype=float), (4,)).copy()
    if not (np.all(np.isfinite(a)) and np.all(a >= 0)):
        raise ValueError(f"gain {name} must be finite and non-negative, got {value}")
    return a


class PID(CompiledController):
    """The protocol shell of ``pid`` (and, as subclasses, ``ndo-pid`` and ``fl-pid``).

    Parameters
    ----------
    model : the nominal 4-DoF model ``M0, N0``.
    sample_time : unused by the law (kept for the factory signature), s.
    kp, ki, kd : gains per axis (scalars or 4-vectors); default: the rule of the module docstring.
    bandwidth : ``omega`` of the rule, rad/s.  damping : ``zeta`` of the rule.
    K : the observer's gain (``ndo-pid``), 1/s.
    anti_windup : ``"conditional"`` (default) or ``"none"``.
    """

    kind = "pid"
    TAG = PID_TAG
    has_observer = False
    laws = (reset, command, update)
    scratch_size = SCRATCH
    estimate_offset = Z_EST
    #: The gains a scenario may set (``[controller]`` keys).
    GAINS = ("kp", "ki", "kd", "bandwidth", "damping")
    #: What a tuner searches (log space): the rule's bandwidth (rad/s) and damping ratio.
    TUNABLE: ClassVar[dict[str, tuple[float, float]]] = {
        "bandwidth": (0.05, 3.0),
        "damping": (0.3, 3.0),
    }

    def __init__(
        self,
        model,
        sample_time=0.01,
        kp=None,
        ki=None,
        kd=None,
        bandwidth=DEFAULT_BANDWIDTH,
        damping=DEFAULT_DAMPING,
        K=30.0,
        anti_windup="conditional",
    ):
        if anti_windup not in ANTI_WINDUP:
            raise ValueError(f"anti_windup must be one of {ANTI_WINDUP}, got {anti_windup!r}")
        if not (bandwidth > 0 and damping > 0):
            raise ValueError("bandwidth and damping must be positive")
        rule = default_gains(self.kind, model, float(bandwidth), float(damping))
        given = {"kp": kp, "ki": ki, "kd": kd}
        self.gains = {
            name: _gain(name, given[name] if given[name] is not None else rule[name])
            for name in ("kp", "ki", "kd")
        }
        self.gains["K"] = _gain("K", K)
        if self.has_observer and np.any(self.gains["K"] <= 0):
            raise ValueError("observer gain K must be positive")
        self.model = model
        self.anti_windup = anti_windup
        self.sample_time = float(sample_time)
        g = self.gains
        self.params = PARAMETERS.pack(
            model=model.pack(),
            kp=g["kp"],
            ki=g["ki"],
            kd=g["kd"],
            kobs=g["K"],
            anti_windup=float(anti_windup != "none"),
        )
        self.state = np.zeros(STATE)
        self.reset(np.zeros(4), np.zeros(4))

    @property
    def integral(self) -> np.ndarray:
        """``∫e dt`` (m s, rad s)."""
        return self.state[Z_INT : Z_INT + 4].copy()


class NDOPID(PID):
    """``pid`` minus the NDO's estimate ``tau_hat_L`` (observer (10), gain ``K``)."""

    kind = "ndo-pid"
    TAG = NDO_PID_TAG
    has_observer = True
    GAINS = (*PID.GAINS, "K")
    TUNABLE: ClassVar[dict[str, tuple[float, float]]] = {**PID.TUNABLE, "K": (3.0, 300.0)}


class FeedbackLinearizedPID(PID):
    """``fl-pid``: computed torque, ``tau_c = N0(nu) + M0 J^T (PID in accelerations)``."""

    kind = "fl-pid"
    TAG = FL_PID_TAG
