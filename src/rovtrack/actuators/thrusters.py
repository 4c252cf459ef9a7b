"""Thruster configuration matrix ``B_T`` and thrust allocation (docs/spec.md §2.2, §8).

``tau_T = B_T u`` maps the thrusts ``u`` (N) to the body-frame generalized force ``tau_T``
(4-DoF ``[X, Y, Z, N]`` or 6-DoF ``[X, Y, Z, K, M, N]``; N and N m). Paper-mode allocation is
``u = clip(pinv(B_T) tau_c, lower, upper)`` (:class:`PseudoInverseClipAllocator`);
:class:`RedistributedPseudoInverseAllocator` is the optional redistributed pseudo-inverse.
:data:`ALLOCATORS` maps the scenario's ``[allocation] kind`` to the class.

The allocation laws work on one packed block per allocator (:func:`pack_block`): ``pinv(B_T)``
(m x n, row-major), ``B_T`` (n x m), lower and upper limits (m each), with ``n`` the vehicle's
DoF and ``m`` its thruster count. Products are summed left to right.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Protocol, runtime_checkable

import numpy as np

from .._jit import law
from .._shapes import Sized
from ..vehicle.params import Vehicle

PINV_CLIP_TAG, REDISTRIBUTED_TAG = 0, 1

#: The allocation block of ``m`` thrusters on ``n`` DoF (sizes per ``m n``, per ``m``, fixed):
#: ``pinv(B_T)`` (m x n, row-major), ``B_T`` (n x m, row-major), lower and upper limits (N).
ALLOCATION = Sized(
    "A_",
    ("mn", "m"),
    ("pinv", (1, 0, 0)),
    ("matrix", (1, 0, 0)),
    ("lower", (0, 1, 0)),
    ("upper", (0, 1, 0)),
)
A_PINV, A_MATRIX, A_LOWER, A_UPPER, _A_END = range(len(ALLOCATION.names) + 1)
_A_MN, _A_M, _A_1 = ALLOCATION.starts
#: The thruster dynamics' block (:meth:`ThrusterDynamics.pack`; sizes per ``m``, fixed): a
#: flag, ``T``, ``R``, ``d`` per thruster, then the thrust curve (its own block, or a 0).
DYNAMICS = Sized(
    "D_",
    ("m",),
    ("flag", (0, 1)),
    ("time_constant", (1, 0)),
    ("rate_limit", (1, 0)),
    ("deadband", (1, 0)),
)
D_FLAG, D_TIME_CONSTANT, D_RATE_LIMIT, D_DEADBAND, D_CURVE = range(len(DYNAMICS.names) + 1)
_D_M, _D_1 = DYNAMICS.starts
#: A thrust curve's block of ``k`` points (:meth:`ThrustCurve.pack`): the point count, the
#: command resolution, the scale, the commands, the thrusts.
CURVE = Sized(
    "CURVE_",
    ("k",),
    ("count", (0, 1)),
    ("resolution", (0, 1)),
    ("scale", (0, 1)),
    ("command", (1, 0)),
    ("thrust", (1, 0)),
)
CURVE_COUNT, CURVE_RESOLUTION, CURVE_SCALE, CURVE_COMMAND, CURVE_THRUST = range(len(CURVE.names))
_C_K, _C_1 = CURVE.starts


@law(inline="ir")
def alloc_start(i, m, n):
    """Where field ``i`` (``A_*``; ``len(ALLOCATION.names)``: the block's end) starts."""
    return _A_MN[i] * (m * n) + _A_M[i] * m + _A_1[i]


@law(inline="ir")
def dynamics_start(i, m):
    """Where field ``i`` (``D_*``; ``D_CURVE``: the thrust curve) starts in the dynamics block."""
    return _D_M[i] * m + _D_1[i]


@law(inline="ir")
def curve_start(i, k):
    """Where field ``i`` (``CURVE_*``) starts in a ``k``-point thrust curve's block."""
    return _C_K[i] * k + _C_1[i]


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def pack_block(pinv: np.ndarray, matrix: np.ndarray, lower, upper) -> np.ndarray:
    """The allocation block (:data:`ALLOCATION`): ``pinv`` (m x n), ``B_T`` (n x m), lower
    (m), upper (m)."""
    n, m = matrix.shape
    return ALLOCATION.pack((m * n, m), pinv=pinv, matrix=matrix, lower=lower, upper=upper)


@law(inline="ir")
def pseudo_inverse_thrusts(p, m, n, tau, u_cmd):
    """``u_cmd = pinv(B_T) tau``, each row summed left to right."""
    o = alloc_start(A_PINV, m, n)
    for j in range(m):
        a = p[o + n * j] * tau[0]
        for i in range(1, n):
            a = a + p[o + n * j + i] * tau[i]
        u_cmd[j] = a


@law(inline="ir")
def apply(p, m, n, u, tau_T):
    """``tau_T = B_T u``, each row summed left to right."""
    b = alloc_start(A_MATRIX, m, n)
    for i in range(n):
        a = p[b + i * m] * u[0]
        for j in range(1, m):
            a = a + p[b + i * m + j] * u[j]
        tau_T[i] = a


@law(inline="llvm")
def saturate_and_apply(p, m, n, u, sat, tau_T):
    """Clip ``u`` into the limits in place, flag saturated thrusters, ``tau_T = B_T u``."""
    lo = alloc_start(A_LOWER, m, n)
    hi = alloc_start(A_UPPER, m, n)
    for j in range(m):
        a = u[j]
        a = a if a >= p[lo + j] else p[lo + j]
        a = a if a <= p[hi + j] else p[hi + j]
        u[j] = a
        sat[j] = (a <= p[lo + j]) or (a >= p[hi + j])
    apply(p, m, n, u, tau_T)


@law(inline="ir")
def dynamics_offset(m, n):
    """Where the thruster-dynamics block starts in a run's allocation row (after the limits;
    self-contained, so that its Python source runs while a batch is packed)."""
    return _A_MN[_A_END] * (m * n) + _A_M[_A_END] * m + _A_1[_A_END]


@law(inline="llvm")
def curve_thrust(p, c, u):
    """The thrust a thruster delivers when asked for ``u`` N, through the thrust curve at
    ``p[c:]`` (``ThrusterDynamics.pack``): the command ``u`` maps to on the curve (its inverse;
    on a flat stretch, its first command), rounded to the command resolution and clipped to the
    curve's range, then the curve's thrust at that command times ``scale``."""
    k = int(p[c + CURVE_COUNT])
    resolution, scale = p[c + CURVE_RESOLUTION], p[c + CURVE_SCALE]
    cmd, thr = c + curve_start(CURVE_COMMAND, k), c + curve_start(CURVE_THRUST, k)
    if u <= p[thr]:
        command = p[cmd]
    elif u >= p[thr + k - 1]:
        command = p[cmd + k - 1]
    else:
        i = 0
        while p[thr + i + 1] < u:
            i += 1
        lo, hi = p[thr + i], p[thr + i + 1]
        command = p[cmd + i] + (u - lo) / (hi - lo) * (p[cmd + i + 1] - p[cmd + i])
    if resolution > 0.0:
        command = math.floor(command / resolution + 0.5) * resolution
        command = min(max(command, p[cmd]), p[cmd + k - 1])
    i = 0
    while i < k - 2 and p[cmd + i + 1] < command:
        i += 1
    x0, x1 = p[cmd + i], p[cmd + i + 1]
    f = (command - x0) / (x1 - x0)
    return scale * (p[thr + i] + f * (p[thr + i + 1] - p[thr + i]))


@law(inline="llvm")
def respond(p, m, n, dt, u, state, force, now):
    """Thruster dynamics over one step (``ThrusterDynamics``): the thrust each thruster delivers.

    ``u`` is what the allocation asks (within the limits); ``state`` the delivered thrust at the
    end of the last step (updated here to this step's end); ``force`` receives the thrust held
    over this step (its mean over the step, what the plant integrates), ``now`` its value at
    the step's start (the right limit: continuous with the last step under a lag or a rate
    limit, else it jumps at once; what the time series log).

    Per thruster: a dead band (``|u| < d`` gives 0), the thrust curve (when there is one:
    :func:`curve_thrust`), then a first-order lag of time constant ``T`` solved exactly for a
    command held over the step (``state`` follows ``u + (state - u) exp(-dt/T)``, ``force`` is
    its mean over the step), then a rate limit (the change of ``state`` at most ``R dt``;
    ``force`` the mean of the ramp, exact without a lag; with both, the lag's mean where the
    rate limit does not bind).
    """
    a = dynamics_offset(m, n)
    curve = a + dynamics_start(D_CURVE, m)
    for j in range(m):
        T = p[a + dynamics_start(D_TIME_CONSTANT, m) + j]
        R = p[a + dynamics_start(D_RATE_LIMIT, m) + j]
        d = p[a + dynamics_start(D_DEADBAND, m) + j]
        target = u[j]
        if d > 0.0 and abs(target) < d:
            target = 0.0
        if p[curve + CURVE_COUNT] > 0.0:
            target = curve_thrust(p, curve, target)
        start = state[j]
        now[j] = start if (T > 0.0 or R > 0.0) else target
        if T > 0.0:
            decay = math.exp(-dt / T)
            end = target + (start - target) * decay
            mean = target + (start - target) * (T / dt) * (1.0 - decay)
        else:
            end = target
            mean = target
        if R > 0.0:
            step = R * dt
            change = end - start
            if change > step:
                end = start + step
                mean = start + 0.5 * step
            elif change < -step:
                end = start - step
                mean = start - 0.5 * step
            elif T == 0.0:  # the ramp reaches the target within the step, then holds
                mean = end - change * abs(change) / (2.0 * step)
        state[j] = end
        force[j] = mean


@law(inline="ir")
def pinv_clip(p, m, n, tau, u_cmd, u, sat, tau_T):
    """Paper-mode allocation: ``u = clip(pinv(B_T) tau)``, ``tau_T = B_T u``."""
    pseudo_inverse_thrusts(p, m, n, tau, u_cmd)
    for j in range(m):
        u[j] = u_cmd[j]
    saturate_and_apply(p, m, n, u, sat, tau_T)


@law(inline="llvm")
def redistribute(p, table, m, n, tau, u, free, tau_r):
    """Redistributed pseudo-inverse, in place on ``u = pinv(B_T) tau``.

    Fix the free thrusters outside their limits at the limit, re-solve
    ``tau - B_fixed u_fixed`` with the reduced pseudo-inverse of the free set (``table``
    holds them, ``m n`` floats per free-set mask; bit j of the mask: thruster j free); at most
    m rounds. ``free`` (m bools) and ``tau_r`` (n floats) are scratch.
    """
    b = alloc_start(A_MATRIX, m, n)
    lo = alloc_start(A_LOWER, m, n)
    hi = alloc_start(A_UPPER, m, n)
    mask = (1 << m) - 1
    for j in range(m):
        free[j] = True
    for _ in range(m):
        before = mask
        for j in range(m):
            if free[j] and (u[j] > p[hi + j] or u[j] < p[lo + j]):
                u[j] = p[hi + j] if u[j] > p[hi + j] else p[lo + j]
                free[j] = False
                mask -= 1 << j
        if mask == before or mask == 0:  # nothing violated, or nothing left free
            return
        for i in range(n):  # tau - B[:, fixed] u[fixed], summed left to right
            a = 0.0
            first = True
            for j in range(m):
                if not free[j]:
                    if first:
                        a = p[b + i * m + j] * u[j]
                        first = False
                    else:
                        a = a + p[b + i * m + j] * u[j]
            tau_r[i] = tau[i] - a
        o = n * m * mask
        for j in range(m):
            if free[j]:
                a = table[o + n * j] * tau_r[0]
                for i in range(1, n):
                    a = a + table[o + n * j + i] * tau_r[i]
                u[j] = a


@law(inline="ir")
def redistributed(p, table, m, n, tau, u_cmd, u, sat, tau_T, free, tau_r):
    """Redistributed allocation: ``pinv_clip`` with :func:`redistribute` before the clip."""
    pseudo_inverse_thrusts(p, m, n, tau, u_cmd)
    for j in range(m):
        u[j] = u_cmd[j]
    redistribute(p, table, m, n, tau, u, free, tau_r)
    saturate_and_apply(p, m, n, u, sat, tau_T)


@dataclass(frozen=True)
class ThrusterConfig:
    """The layout as arrays.

    Attributes
    ----------
    matrix : ``B_T``, shape (dof, n_thrusters); column j is thruster j's generalized force per
        newton (docs/spec.md §2.2 for 4 DoF, ``[d_j; r_j x d_j]`` for 6 DoF).
    lower, upper : thrust limits, N, shape (n_thrusters,).
    names : thruster labels.
    """

    matrix: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    names: tuple[str, ...]

    @classmethod
    def from_vehicle(cls, vehicle: Vehicle) -> ThrusterConfig:
        return cls(
            matrix=_frozen(np.column_stack([t.column(vehicle.dof) for t in vehicle.thrusters])),
            lower=_frozen([t.lower for t in vehicle.thrusters]),
            upper=_frozen([t.upper for t in vehicle.thrusters]),
            names=tuple(t.name for t in vehicle.thrusters),
        )

    @property
    def count(self) -> int:
        """Number of thrusters m."""
        return self.matrix.shape[1]

    @property
    def dof(self) -> int:
        """Rows of ``B_T``: the vehicle's DoF."""
        return self.matrix.shape[0]

    def pseudo_inverse(self) -> np.ndarray:
        """Moore-Penrose pseudo-inverse of ``B_T``, shape (n_thrusters, dof)."""
        return np.linalg.pinv(self.matrix)


@dataclass(frozen=True)
class Allocation:
    """One allocation: what was asked, what the thrusters gave.

    Attributes
    ----------
    commanded : unconstrained thrusts (before saturation), N.
    applied : thrusts after saturation, N; these act on the vehicle.
    tau : ``B_T @ applied``, the body force/moment actually applied.
    saturated : True where ``applied`` sits at a limit.
    """

    commanded: np.ndarray
    applied: np.ndarray
    tau: np.ndarray
    saturated: np.ndarray


@runtime_checkable
class Allocator(Protocol):
    """Anything that turns a desired generalized force ``tau_c`` (dof,) into thruster commands."""

    config: ThrusterConfig

    def allocate(self, tau_c: np.ndarray) -> Allocation: ...


class PseudoInverseClipAllocator:
    """Paper-mode allocation (docs/spec.md §2.2): ``u = clip(pinv(B_T) tau_c, lower, upper)``."""

    kind = "pinv-clip"
    TAG = PINV_CLIP_TAG

    def __init__(self, config: ThrusterConfig) -> None:
        self.config = config
        self._pinv = config.pseudo_inverse()
        self.block = _frozen(pack_block(self._pinv, config.matrix, config.lower, config.upper))
        #: The redistributed allocator's table; none here.
        self.table = _frozen(np.zeros(1))

    def _outputs(self):
        m = self.config.count
        return np.empty(m), np.empty(m), np.zeros(m, dtype=np.bool_), np.empty(self.config.dof)

    def _force(self, tau_c) -> np.ndarray:
        """``tau_c`` as a float array of the DoF of ``B_T`` (the laws do not check bounds)."""
        tau = np.asarray(tau_c, dtype=float)
        if tau.shape != (self.config.dof,):
            raise ValueError(f"tau_c has shape {tau.shape}; this B_T needs ({self.config.dof},)")
        return tau

    def on_matrix(self, matrix: np.ndarray, removed: list[int]) -> PseudoInverseClipAllocator:
        """This allocator's kind on ``B_T = matrix`` (an aware fault allocation's,
        ``ocean.faults``), asking the ``removed`` thrusters for exactly nothing (``pinv`` leaves
        ~1e-13 in their rows, of the pseudo-inverse and of a redistributed table's)."""
        aware = type(self)(replace(self.config, matrix=matrix))
        pinv = aware.config.pseudo_inverse()
        pinv[removed] = 0.0
        aware.block = pack_block(pinv, matrix, aware.config.lower, aware.config.upper)
        if aware.table.size > 1:
            table = aware.table.reshape(-1, matrix.shape[1], matrix.shape[0]).copy()
            table[:, removed] = 0.0
            aware.table = table.ravel()
        return aware

    def allocate(self, tau_c: np.ndarray) -> Allocation:
        """Allocate ``tau_c`` (dof,); see :class:`Allocation`."""
        u_cmd, u, sat, tau = self._outputs()
        tau_c = self._force(tau_c)
        pinv_clip(self.block, self.config.count, self.config.dof, tau_c, u_cmd, u, sat, tau)
        return Allocation(u_cmd, u, tau, sat)


class RedistributedPseudoInverseAllocator(PseudoInverseClipAllocator):
    """Redistributed pseudo-inverse allocation (an option; paper mode is ``pinv-clip``).

    Algorithm (Bodson 2002, "Evaluation of optimization methods for control allocation",
    J. Guidance Control Dyn. 25(4), 703-711; Fossen, Handbook of Marine Craft Hydrodynamics and
    Motion Control, 2011, Ch. 12, thrust allocation):

    1. ``u = pinv(B_T) tau_c`` (the ``commanded`` thrusts, as in paper mode); all thrusters free;
    2. while a free thruster is outside its limits (at most ``n_thrusters`` rounds): fix every
       such thruster at the limit it exceeds; if no thruster is left free, stop; else re-solve
       what the fixed ones leave, ``tau_r = tau_c - B_fixed u_fixed``, with the pseudo-inverse
       of the free columns: ``u_free = pinv(B_free) tau_r``;
    3. clip ``u`` into the limits (for safety; a no-op after step 2).

    When ``pinv(B_T) tau_c`` is within the limits the result is paper mode's, bit for bit. When
    it is not, the free thrusters take over what the saturated ones cannot give, so the residual
    ``|B_T u - tau_c|`` is typically smaller than with plain clipping. It is never larger when
    one re-solve lands within the limits; after several rounds it can be (rarely: this is not a
    constrained optimum; ``docs/allocation.md``).

    The pseudo-inverses of all ``2^n_thrusters`` free sets are computed once, with numpy, at
    construction (:attr:`reduced`).

    Parameters
    ----------
    config : the thruster layout and limits (N).

    Attributes
    ----------
    reduced : shape ``(2^n, n, dof)``; ``reduced[mask]`` holds ``pinv(B_T[:, free])`` in the
        rows of the free thrusters (bit ``j`` of ``mask`` set: thruster ``j`` free) and zeros
        elsewhere.
    """

    kind = "redistributed"
    TAG = REDISTRIBUTED_TAG
    #: Largest thruster count whose table of ``2^n`` reduced pseudo-inverses is built.
    MAX_THRUSTERS = 12

    def __init__(self, config: ThrusterConfig) -> None:
        m = config.count
        if m > self.MAX_THRUSTERS:
            raise ValueError(
                f"redistributed allocation supports at most {self.MAX_THRUSTERS} thrusters, got {m}"
            )
        super().__init__(config)
        bits = 1 << np.arange(m, dtype=np.int64)
        reduced = np.zeros((1 << m, m, config.dof))
        for mask in range(1, 1 << m):
            free = (mask & bits) != 0
            reduced[mask, free] = np.linalg.pinv(config.matrix[:, free])
        self.reduced = _frozen(reduced)
        self.table = _frozen(reduced.ravel())

    def allocate(self, tau_c: np.ndarray) -> Allocation:
        """Allocate ``tau_c`` (dof,); see :class:`Allocation`."""
        u_cmd, u, sat, tau = self._outputs()
        m, n = self.config.count, self.config.dof
        tau_c = self._force(tau_c)
        free, tau_r = np.zeros(m, dtype=np.bool_), np.empty(n)
        redistributed(self.block, self.table, m, n, tau_c, u_cmd, u, sat, tau, free, tau_r)
        return Allocation(u_cmd, u, tau, sat)


#: ``[allocation] kind`` -> allocator class (each with its law's ``TAG``).
ALLOCATORS: dict[str, type] = {
    cls.kind: cls for cls in (PseudoInverseClipAllocator, RedistributedPseudoInverseAllocator)
}


@dataclass(frozen=True)
class ThrusterDynamics:
    """Per-thruster dynamics (an option; paper mode has none): what a thruster delivers.

    Attributes (one value per thruster, or one for all)
    ----------
    time_constant : first-order lag ``T``, s (0: instantaneous). uuv_simulator's RexROV
        thrusters use 0.05 s.
    rate_limit : largest change of the delivered thrust, N/s (0: none).
    deadband : commands below this magnitude deliver nothing, N (0: none).

    The allocation's saturated command drives the dynamics, the plant and the observer feel
    the delivered thrust's mean over each step (:func:`respond`); the time series log the asked
    ``u_j`` and the delivered ``u_del_j`` at the step's start.
    """

    time_constant: tuple[float, ...]
    rate_limit: tuple[float, ...]
    deadband: tuple[float, ...]
    #: The thrust curve (:class:`ThrustCurve`), or None: the thruster delivers what it is asked.
    curve: ThrustCurve | None = None

    @classmethod
    def create(
        cls, m: int, time_constant=0.0, rate_limit=0.0, deadband=0.0, curve=None
    ) -> ThrusterDynamics:
        def per_thruster(name, value):
            a = np.broadcast_to(np.asarray(value, dtype=float), (m,))
            if not (np.all(np.isfinite(a)) and np.all(a >= 0)):
                raise ValueError(f"{name}: expected finite numbers >= 0, got {value}")
            return tuple(float(v) for v in a)

        return cls(
            per_thruster("time_constant", time_constant),
            per_thruster("rate_limit", rate_limit),
            per_thruster("deadband", deadband),
            curve,
        )

    def pack(self) -> np.ndarray:
        """The dynamics block: a flag (1), T, R, d per thruster, then the curve
        (:meth:`ThrustCurve.pack`, or a 0 when there is none)."""
        curve = self.curve.pack() if self.curve is not None else np.zeros(1)
        head = DYNAMICS.pack(
            (len(self.time_constant),),
            flag=1.0,
            time_constant=self.time_constant,
            rate_limit=self.rate_limit,
            deadband=self.deadband,
        )
        return np.concatenate([head, curve])


@dataclass(frozen=True)
class ThrustCurve:
    """A thruster's static thrust curve: thrust (N) against its command (PWM µs, throttle, ...).

    The vehicle's software turns the allocated thrust into a command through this curve (its
    inverse), the command is sent at ``resolution`` (its quantum, e.g. 1 µs; 0: continuous),
    and the thruster delivers ``scale`` times the curve's thrust at that command (``scale``
    < 1: a thruster weaker than the curve the software uses, e.g. a battery below the curve's
    voltage). With ``scale = 1`` and no resolution it only adds the curve's dead zone and its
    ends, where the delivered thrust saturates.

    Attributes
    ----------
    command : strictly increasing command values (at least 2).
    thrust : the thrust at each command, N, non-decreasing.
    resolution : command quantum (>= 0).  scale : delivered / curve thrust (> 0).
    """

    command: tuple[float, ...]
    thrust: tuple[float, ...]
    resolution: float = 0.0
    scale: float = 1.0

    def __post_init__(self) -> None:
        c, t = np.asarray(self.command, float), np.asarray(self.thrust, float)
        if c.size < 2 or c.shape != t.shape:
            raise ValueError("thrust_curve: command and thrust need the same length, at least 2")
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(t))):
            raise ValueError("thrust_curve: expected finite numbers")
        if np.any(np.diff(c) <= 0):
            raise ValueError("thrust_curve: expected strictly increasing commands")
        if np.any(np.diff(t) < 0):
            raise ValueError("thrust_curve: expected thrusts that never decrease with the command")
        if t[-1] <= t[0]:
            raise ValueError("thrust_curve: expected the thrust to rise somewhere")
        if not (self.resolution >= 0 and math.isfinite(self.resolution)):
            raise ValueError(f"thrust_curve.resolution: expected >= 0, got {self.resolution}")
        if not (self.scale > 0 and math.isfinite(self.scale)):
            raise ValueError(f"thrust_curve.scale: expected > 0, got {self.scale}")

    def pack(self) -> np.ndarray:
        """The curve's block: point count, resolution, scale, commands, thrusts."""
        return CURVE.pack(
            (len(self.command),),
            count=len(self.command),
            resolution=self.resolution,
            scale=self.scale,
            command=self.command,
            thrust=self.thrust,
        )
