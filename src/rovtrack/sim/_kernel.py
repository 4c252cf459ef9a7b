"""The numba kernel of the compiled engine: every numba-specific line of rovtrack lives here.

One closed-loop step repeats SPEC §5 (and :func:`rovtrack.sim.loop.simulate`) operation by
operation, in the same order, so that the compiled engine reproduces the plain-Python loop to
the last bit wherever the C library and IEEE arithmetic allow (``docs/engine.md``). The
NDO-STDSMC loop is chaotic in its thrust commands, so "close" would not be enough: a different
summation order or a fused multiply-add grows into visible differences.

Design rules (measured, see ``/work/shared/ARCHITECTURE.md``, "What numba rewards"):

- module-level ``@njit(cache=True)`` functions only, calling each other directly; components are
  chosen by integer tags (``TRAJ_*``, ``DIST_*``, ``CTRL_*``, ``ALLOC_*``), never passed as
  functions;
- inputs are flat ``int64`` / ``float64`` arrays whose layout is given by the ``F_*``, ``I_*``,
  ``D_*``, ``M_*`` and ``S_*`` constants below (packed by :mod:`rovtrack.sim.compiled`);
- no ``fastmath`` (no reassociation, no FMA contraction), ``error_model="numpy"`` (IEEE
  division, as numpy arrays in the Python loop).

Frames and units are SPEC §1's: ``eta = [x, y, z, psi]`` inertial (m, rad), ``nu = [u, v, w, r]``
body (m/s, rad/s), forces body frame (N, N m), time s.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

# -- component tags -----------------------------------------------------------------------------
CTRL_DSMC, CTRL_STDSMC, CTRL_NDO_STDSMC = 0, 1, 2
TRAJ_WAYPOINTS, TRAJ_PAPER_A, TRAJ_PAPER_B = 0, 1, 2
DIST_CABLE, DIST_SINUSOID, DIST_CONSTANT = 0, 1, 2
FRAME_BODY, FRAME_INERTIAL = 0, 1
ALLOC_PINV_CLIP, ALLOC_REDISTRIBUTED = 0, 1
STATUS_OK, STATUS_DIVERGED = 0, 1
AW_NONE, AW_CONDITIONAL = 0, 1  # anti-windup of the controller (control/sliding.py)
#: ``control.sliding.ANTI_WINDUP_RTOL`` (a literal here: numba freezes globals into its cache,
#: keyed on this file only; a test checks the two are equal).
AW_RTOL = 1e-6

# -- per-run integer header (one row of ``ints``) ---------------------------------------------
I_CTRL = 0  # CTRL_* tag
I_TRAJ = 1  # TRAJ_* tag
I_THRUSTERS = 2  # m, number of thrusters
I_STEPS = 3  # n, number of steps
I_KNOTS = 4  # number of trajectory knots
I_DIST_START = 5  # first row of this run's disturbances in ``dists``
I_DIST_COUNT = 6  # number of disturbances (summed in order)
I_FLOAT_BASE = 7  # offset of this run's float block in ``floats``
I_TRAJ_OFFSET = 8  # absolute offset of the trajectory block in ``floats``
I_SUM_PROGRAM = 9  # offset of the pairwise-sum program of the effort in ``programs``
I_SUM_PROGRAM_LENGTH = 10
I_ALLOC = 11  # ALLOC_* tag
I_ALLOC_TABLE = 12  # redistributed: absolute offset of the 2^m reduced pseudo-inverses (m x 4)
I_ANTI_WINDUP = 13  # AW_* tag
N_INTS = 14

#: A pairwise-sum program: numpy's summation tree of ``np.abs(u).sum()`` over the ``n m``
#: values in row order, in post order: ``L >= 1`` a leaf summing the next ``L`` values,
#: ``PW_COMBINE`` "add the two last partial sums" (``compiled.pairwise_program``).
PW_COMBINE = -1

# -- one row of ``dists`` ---------------------------------------------------------------------
D_KIND, D_FRAME, D_OFFSET = 0, 1, 2  # DIST_* tag, FRAME_* tag, absolute float offset
N_DIST_INTS = 3
#: Float parameters per disturbance kind: cable 3x7 coefficients + moment arm; sinusoid
#: amplitude, omega, phase; constant value.
DIST_SIZES = (22, 12, 4)

# -- per-run float block, offsets from ``ints[I_FLOAT_BASE]`` -----------------------------------
# A model is 16 floats: mass (diag M), linear damping, quadratic damping, restoring g.
F_PLANT = 0  # the simulated vehicle
F_NOMINAL = 16  # loop.nominal (for tau_L)
F_CTRL_MODEL = 32  # the controller's model (M0, N0)
F_OBS_MODEL = 48  # the observer's model (= controller's for NDO-STDSMC)
F_GAINS = 64  # gamma1, gamma2, rho1, rho2, rho3, k, K: 7 x 4
F_OBS_GAIN = 92  # the observer's K (4)
F_ETA0 = 96
F_NU0 = 100
F_DT = 104  # integration step, s
F_SAMPLE_TIME = 105  # the controller's Ts for the backward difference of v_c, s
F_LIMITS = 106  # speed (m/s), yaw rate (rad/s), distance (m)
F_ALLOC = 109  # pinv(B_T) (m x 4), B_T (4 x m), lower (m), upper (m): 10 m floats
N_FIXED_FLOATS = F_ALLOC
G_GAMMA1, G_GAMMA2, G_RHO1, G_RHO2, G_RHO3, G_K, G_KOBS = 0, 4, 8, 12, 16, 20, 24

# -- metrics accumulators, one row of ``metrics`` (m_max = (width - 17) // 2) ------------------
M_SUM_E = 0  # Σ e_k (4)
M_SUM_E2 = 4  # Σ e_k² (4)
M_MAX_E = 8  # max |e_k| (4)
M_OBS_E2 = 12  # Σ (tau_hat_L - tau_L)² (4)
M_EFFORT = 16  # Σ_k Σ_j |u_j[k]| in numpy's pairwise order (np.abs(u).sum())
M_THRUSTERS = 17  # then TV (m_max), saturated counts (m_max)

# -- logged series, columns of ``series[run]`` (m_max = (width - 40) // 3) ---------------------
S_ETA, S_NU, S_ETA_D, S_ETA_D_DOT, S_ERROR = 0, 4, 8, 12, 16
S_TAU_C, S_TAU_T, S_TAU_D, S_TAU_L, S_TAU_HAT = 20, 24, 28, 32, 36
S_THRUSTERS = 40  # then u_cmd (m_max), u (m_max), saturated as 0/1 (m_max)

TWO_PI = 2.0 * np.pi


# -- numpy's pairwise summation, streamed --------------------------------------------------------
@njit(cache=True, error_model="numpy", inline="always")
def _lanes(r):
    """The final combination of numpy's 8 partial sums of a leaf (``pairwise_sum``)."""
    return ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))


@njit(cache=True, error_model="numpy", inline="always")
def pairwise_push(x, st, lanes, stack, program, o, length):
    """Add ``x`` to a streamed pairwise sum; the same tree and order as ``numpy.sum``.

    ``st`` is the int state ``[program index, leaf length, position in leaf, stack size]``,
    ``lanes`` holds the leaf's 8 partial sums and its running result at index 8, ``stack`` the
    finished partial sums. A leaf of ``L < 8`` values is summed left to right; ``8 <= L <= 128``
    in 8 interleaved lanes combined by :func:`_lanes`, the ``L mod 8`` last values added after.
    """
    n_leaf = st[1]
    p = st[2]
    if n_leaf < 8:
        lanes[8] = (0.0 if p == 0 else lanes[8]) + x
    else:
        full = n_leaf - n_leaf % 8
        if p < 8:
            lanes[p] = x
        elif p < full:
            lanes[p % 8] = lanes[p % 8] + x
        else:
            if p == full:
                lanes[8] = _lanes(lanes)
            lanes[8] = lanes[8] + x
    p += 1
    if p < n_leaf:
        st[2] = p
        return
    if n_leaf >= 8 and n_leaf % 8 == 0:
        lanes[8] = _lanes(lanes)
    _pairwise_finish_leaf(st, lanes, stack, program, o, length)


@njit(cache=True, error_model="numpy", inline="always")
def _pairwise_finish_leaf(st, lanes, stack, program, o, length):
    """Push the finished leaf ``lanes[8]`` and apply the combinations that follow it."""
    sp = st[3]
    stack[sp] = lanes[8]
    sp += 1
    pi = st[0]
    while pi < length and program[o + pi] == PW_COMBINE:
        sp -= 1
        stack[sp - 1] = stack[sp - 1] + stack[sp]
        pi += 1
    if pi < length:
        st[1] = program[o + pi]
        pi += 1
    st[0] = pi
    st[2] = 0
    st[3] = sp


@njit(cache=True, error_model="numpy", inline="always")
def pairwise_push_row(u, m, st, lanes, stack, program, o, length):
    """Add ``|u_0| ... |u_{m-1}|`` (one step's thrusts) to the streamed pairwise sum.

    With 8 thrusters every leaf of numpy's tree starts on a step and holds whole steps (all
    splits fall on multiples of 8), so lane j is thruster j: one add per thruster and step.
    Other counts go value by value through :func:`pairwise_push`.
    """
    if m != 8:
        for j in range(m):
            pairwise_push(abs(u[j]), st, lanes, stack, program, o, length)
        return
    if st[2] == 0:
        for j in range(8):
            lanes[j] = abs(u[j])
    else:
        for j in range(8):
            lanes[j] = lanes[j] + abs(u[j])
    st[2] += 8
    if st[2] == st[1]:
        lanes[8] = _lanes(lanes)
        _pairwise_finish_leaf(st, lanes, stack, program, o, length)


@njit(cache=True, error_model="numpy", inline="always")
def pairwise_start(st, program, o):
    """Reset a streamed pairwise sum to the first leaf of its program."""
    st[0] = 1
    st[1] = program[o]
    st[2] = 0
    st[3] = 0


# -- small helpers ------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy", inline="always")
def sign(x):
    """``numpy.sign`` of a float: -1, 0 or 1 (SPEC §1: sign(0) = 0)."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@njit(cache=True, error_model="numpy", inline="always")
def signed_sqrt(x):
    """``sqrt(|x|) sign(x)`` as :func:`rovtrack.control.sliding.signed_sqrt`."""
    return math.sqrt(abs(x)) * sign(x)


@njit(cache=True, error_model="numpy", inline="always")
def wrap(a):
    """``(a + pi) mod 2 pi - pi`` (SPEC §1), the floor-modulo of :func:`numpy.mod`."""
    return (a + np.pi) % TWO_PI - np.pi


@njit(cache=True, error_model="numpy", inline="always")
def nonlinear_terms(model, nu, out):
    """``N(nu) = C(nu) nu + D(nu) nu + g`` (SPEC §2) into ``out``, as ``vehicle.dynamics``.

    ``model`` is a 16-float model block (mass, linear and quadratic damping, restoring).
    """
    m11 = model[0]
    m22 = model[1]
    u, v, r = nu[0], nu[1], nu[3]
    c0 = -m22 * v * r
    c1 = m11 * u * r
    c3 = (m22 - m11) * u * v
    out[0] = (c0 + -(model[4] + model[8] * abs(nu[0])) * nu[0]) + model[12]
    out[1] = (c1 + -(model[5] + model[9] * abs(nu[1])) * nu[1]) + model[13]
    out[2] = (0.0 + -(model[6] + model[10] * abs(nu[2])) * nu[2]) + model[14]
    out[3] = (c3 + -(model[7] + model[11] * abs(nu[3])) * nu[3]) + model[15]


# -- disturbances -------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy", inline="always")
def _rotate_into_body(c, s, f):
    """``J(psi)^T f`` in place, ``c, s = cos psi, sin psi`` (``disturbance.inertial_to_body``)."""
    f0, f1 = f[0], f[1]
    f[0] = c * f0 + s * f1
    f[1] = -s * f0 + c * f1


@njit(cache=True, error_model="numpy", inline="always")
def disturbance(dists, d0, nd, floats, t, eta, c, s, part, memo, out):
    """Sum of the run's disturbances at ``(t, eta)`` into ``out`` (SumOfDisturbances order).

    ``c, s`` are ``cos, sin`` of ``eta[3]``; ``part`` is a 4-float scratch array. ``memo`` (nd, 5)
    keeps each sinusoid's last ``[t, f]`` (before any rotation): RK4 stages 2 and 3 share their
    time, and the same inputs give the same bits, so the sines are not evaluated twice.
    """
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.0
    out[3] = 0.0
    for q in range(d0, d0 + nd):
        kind = dists[q, D_KIND]
        o = dists[q, D_OFFSET]
        if kind == DIST_CABLE:
            X, Y, Z = eta[0], eta[1], eta[2]
            XX, YY, ZZ = X * X, Y * Y, Z * Z
            for row in range(3):
                a = o + 7 * row
                f = floats[a] * 1.0
                f = f + floats[a + 1] * X
                f = f + floats[a + 2] * Y
                f = f + floats[a + 3] * Z
                f = f + floats[a + 4] * XX
                f = f + floats[a + 5] * YY
                f = f + floats[a + 6] * ZZ
                part[row] = f
            part[3] = floats[o + 21] * (part[0] + part[1] + part[2])
        elif kind == DIST_SINUSOID:
            slot = memo[q - d0]
            if slot[0] != t:
                slot[0] = t
                for i in range(4):
                    arg = floats[o + 4 + i] * t + floats[o + 8 + i]
                    slot[1 + i] = floats[o + i] * math.sin(arg)
            for i in range(4):
                part[i] = slot[1 + i]
        else:
            for i in range(4):
                part[i] = floats[o + i]
        if dists[q, D_FRAME] == FRAME_INERTIAL:
            _rotate_into_body(c, s, part)
        for i in range(4):
            out[i] = out[i] + part[i]


# -- trajectories -------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy", inline="always")
def _segment(times, nk, t):
    """``searchsorted(times, t, side="right") - 1``: -1 before the first knot."""
    i = -1
    for j in range(nk):
        if times[j] <= t:
            i = j
        else:
            break
    return i


@njit(cache=True, error_model="numpy", inline="always")
def trajectory(kind, floats, o, nk, t, eta_d, rate):
    """``eta_d(t), eta_d_dot(t)`` into ``eta_d, rate`` (``reference.py``, SPEC §3).

    The block at ``o`` holds knot times (nk), poses (nk x 4) and, for paper-a, the nk - 1
    headings of the legs and the depth offset.
    """
    times = floats[o : o + nk]
    p = o + nk
    i = _segment(times, nk, t)
    if i < 0 or i >= nk - 1:
        last = 0 if i < 0 else nk - 1
        for c in range(4):
            eta_d[c] = floats[p + 4 * last + c]
            rate[c] = 0.0
    else:
        span = times[i + 1] - times[i]
        for c in range(4):
            slope = (floats[p + 4 * (i + 1) + c] - floats[p + 4 * i + c]) / span
            eta_d[c] = floats[p + 4 * i + c] + slope * (t - times[i])
            rate[c] = slope
    if kind == TRAJ_PAPER_A:
        x, y = eta_d[0], eta_d[1]
        xd, yd = rate[0], rate[1]
        k = 0.1 * math.pi
        n_psi = nk - 1
        depth_offset = floats[p + 4 * nk + n_psi]
        eta_d[2] = (5.0 - 4.0 * math.cos(k * y) + 5.0 * math.sin(k * x)) + depth_offset
        rate[2] = 4.0 * k * math.sin(k * y) * yd + 5.0 * k * math.cos(k * x) * xd
        j = min(max(i, 0), n_psi - 1)
        eta_d[3] = floats[p + 4 * nk + j]
        rate[3] = 0.0
    elif kind == TRAJ_PAPER_B:
        k = 0.1 * math.pi
        eta_d[2] = 10.0
        rate[2] = 0.0
        if 50.0 <= t < 100.0:
            eta_d[2] = 10.0 + 2.0 * math.sin(k * eta_d[1])
            rate[2] = 2.0 * k * math.cos(k * eta_d[1]) * rate[1]
        eta_d[3] = math.pi if t >= 100.0 else 0.0
        rate[3] = 0.0


# -- allocation ---------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy", inline="always")
def redistribute(bmat, lower, upper, floats, table, m, tau_c, u, free, tau_r):
    """Redistributed pseudo-inverse, in place on ``u = pinv(B_T) tau_c`` (thrusters.py).

    ``RedistributedPseudoInverseAllocator.allocate`` operation by operation: fix the free
    thrusters outside their limits at the limit, re-solve ``tau_c - B_fixed u_fixed`` with the
    reduced pseudo-inverse of the free set (``floats[table + 4 m mask:]``, bit j of ``mask``:
    thruster j free), at most m rounds. ``free`` (m bools) and ``tau_r`` (4) are scratch.
    """
    mask = (1 << m) - 1
    for j in range(m):
        free[j] = True
    for _ in range(m):
        before = mask
        for j in range(m):
            if free[j] and (u[j] > upper[j] or u[j] < lower[j]):
                u[j] = upper[j] if u[j] > upper[j] else lower[j]
                free[j] = False
                mask -= 1 << j
        if mask == before or mask == 0:  # nothing violated, or nothing left free
            return
        for i in range(4):  # tau_c - ordered_matvec(B[:, fixed], u[fixed])
            a = 0.0
            first = True
            for j in range(m):
                if not free[j]:
                    if first:
                        a = bmat[i * m + j] * u[j]
                        first = False
                    else:
                        a = a + bmat[i * m + j] * u[j]
            tau_r[i] = tau_c[i] - a
        o = table + 4 * m * mask
        for j in range(m):
            if free[j]:
                a = floats[o + 4 * j] * tau_r[0]
                for i in range(1, 4):
                    a = a + floats[o + 4 * j + i] * tau_r[i]
                u[j] = a


# -- plant --------------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy", inline="always")
def state_derivative(
    plant, dists, d0, nd, floats, t, eta, nu, c, s, thrust, tau_d, n_of_nu, part, memo, eta_dot,
    nu_dot,
):  # fmt: skip
    """(2) at ``(t, eta, nu)``: ``eta_dot = J(psi) nu``, ``nu_dot = (tau_T + tau_d - N) / M``.

    ``c, s = cos(eta[3]), sin(eta[3])``. Also leaves the disturbance it used in ``tau_d``
    (``vehicle.dynamics.state_derivative``).
    """
    eta_dot[0] = c * nu[0] - s * nu[1]
    eta_dot[1] = s * nu[0] + c * nu[1]
    eta_dot[2] = nu[2]
    eta_dot[3] = nu[3]
    disturbance(dists, d0, nd, floats, t, eta, c, s, part, memo, tau_d)
    nonlinear_terms(plant, nu, n_of_nu)
    for i in range(4):
        nu_dot[i] = ((thrust[i] + tau_d[i]) - n_of_nu[i]) / plant[i]


# -- one run ------------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy", inline="always")
def diverged(eta, nu, floats, base):
    """True when the state leaves the limits (``DivergenceLimits.check``'s tests, in its order)."""
    for i in range(4):
        if not (math.isfinite(eta[i]) and math.isfinite(nu[i])):
            return True
    lim = base + F_LIMITS
    if max(abs(nu[0]), abs(nu[1]), abs(nu[2])) > floats[lim]:
        return True
    if abs(nu[3]) > floats[lim + 1]:
        return True
    return max(abs(eta[0]), abs(eta[1]), abs(eta[2])) > floats[lim + 2]


@njit(cache=True, error_model="numpy")
def run_one(header, dists, floats, programs, log_every, series, metrics, final):
    """Simulate one closed loop (SPEC §5); return ``(status, step)``.

    Parameters
    ----------
    header : the run's row of ``ints`` (``I_*`` columns).
    dists, floats : the batch's disturbance rows and float blocks.
    programs : the batch's pairwise-sum programs (``I_SUM_PROGRAM``).
    log_every : log every k-th step into ``series`` (0: log nothing).
    series : (n_log, 40 + 3 m_max) logged rows (``S_*`` columns).
    metrics : (17 + 2 m_max,) accumulators (``M_*`` columns), written here.
    final : (8,) the last state ``[eta, nu]`` (the diverged one on divergence).

    Returns
    -------
    status : ``STATUS_OK`` or ``STATUS_DIVERGED``.
    step : the step k after whose plant step the state left the limits (-1 when ok).
    """
    ctrl = header[I_CTRL]
    m = header[I_THRUSTERS]
    n = header[I_STEPS]
    nk = header[I_KNOTS]
    d0 = header[I_DIST_START]
    nd = header[I_DIST_COUNT]
    b = header[I_FLOAT_BASE]
    traj_kind = header[I_TRAJ]
    traj_off = header[I_TRAJ_OFFSET]
    m_max = (metrics.shape[0] - M_THRUSTERS) // 2
    s_max = (series.shape[1] - S_THRUSTERS) // 3

    plant = floats[b + F_PLANT : b + F_PLANT + 16]
    nominal = floats[b + F_NOMINAL : b + F_NOMINAL + 16]
    cmodel = floats[b + F_CTRL_MODEL : b + F_CTRL_MODEL + 16]
    omodel = floats[b + F_OBS_MODEL : b + F_OBS_MODEL + 16]
    g = floats[b + F_GAINS : b + F_GAINS + 28]
    kobs = floats[b + F_OBS_GAIN : b + F_OBS_GAIN + 4]
    dt = floats[b + F_DT]
    ts = floats[b + F_SAMPLE_TIME]
    pinv = floats[b + F_ALLOC : b + F_ALLOC + 4 * m]
    bmat = floats[b + F_ALLOC + 4 * m : b + F_ALLOC + 8 * m]
    lower = floats[b + F_ALLOC + 8 * m : b + F_ALLOC + 9 * m]
    upper = floats[b + F_ALLOC + 9 * m : b + F_ALLOC + 10 * m]
    has_observer = ctrl == CTRL_NDO_STDSMC
    alloc_kind = header[I_ALLOC]
    alloc_table = header[I_ALLOC_TABLE]
    conditional = header[I_ANTI_WINDUP] == AW_CONDITIONAL

    eta = floats[b + F_ETA0 : b + F_ETA0 + 4].copy()
    nu = floats[b + F_NU0 : b + F_NU0 + 4].copy()
    eta_d, eta_d_dot, eta_e = np.zeros(4), np.zeros(4), np.zeros(4)
    v_c, v_c_prev, v_e, s_n = np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4)
    tau_c, tau_t, tau_d, tau_l = np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4)
    est = np.zeros(4)
    int_eta_e, int_v_e, int_sign = np.zeros(4), np.zeros(4), np.zeros(4)
    n_c, n_o, n_n, n_p, part = np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4)
    ke, kn = np.zeros((4, 4)), np.zeros((4, 4))  # RK4 slopes k1..k4 of eta and nu
    k1e, k1n = ke[0], kn[0]
    se, sn, td_stage, rate = np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4)
    u_cmd, u, u_prev = np.zeros(m), np.zeros(m), np.zeros(m)
    sat = np.zeros(m, dtype=np.bool_)
    free, tau_r = np.zeros(m, dtype=np.bool_), np.zeros(4)
    obs = np.zeros(4)  # the observer state S
    memo = np.full((nd, 5), np.nan)
    pw_state = np.zeros(4, dtype=np.int64)
    pw_lanes = np.zeros(9)
    pw_stack = np.zeros(64)
    pw_o = header[I_SUM_PROGRAM]
    pw_len = header[I_SUM_PROGRAM_LENGTH]
    pairwise_start(pw_state, programs, pw_o)
    if has_observer:  # reset: S(0) = -K M0 nu0 (observer.py)
        for i in range(4):
            obs[i] = -kobs[i] * omodel[i] * nu[i]
    for i in range(metrics.shape[0]):
        metrics[i] = 0.0
    for i in range(4):
        metrics[M_MAX_E + i] = -1.0

    h = 0.5 * dt
    for k in range(n):
        t = k * dt
        # 1. reference
        trajectory(traj_kind, floats, traj_off, nk, t, eta_d, eta_d_dot)
        # 2. controller command (control/sliding.py, DoubleLoopSlidingMode.command)
        for i in range(4):
            eta_e[i] = eta_d[i] - eta[i]
        eta_e[3] = wrap(eta_e[3])
        c = math.cos(eta[3])
        s = math.sin(eta[3])
        for i in range(4):
            s_w = eta_e[i] + g[G_GAMMA1 + i] * int_eta_e[i]
            if ctrl == CTRL_DSMC:  # linear_reference
                rate[i] = eta_d_dot[i] + g[G_GAMMA1 + i] * eta_e[i] + g[G_RHO1 + i] * s_w
            else:  # super_twisting_reference (21)
                rate[i] = (
                    eta_d_dot[i]
                    + g[G_GAMMA1 + i] * eta_e[i]
                    + g[G_RHO1 + i] * signed_sqrt(s_w)
                    + g[G_K + i] * s_w
                )
        # v_c = J(psi)^-1 rate (vehicle.dynamics.inertial_to_body)
        v_c[0] = c * rate[0] + s * rate[1]
        v_c[1] = -s * rate[0] + c * rate[1]
        v_c[2] = rate[2]
        v_c[3] = rate[3]
        nonlinear_terms(cmodel, nu, n_c)
        if has_observer:
            for i in range(4):
                est[i] = obs[i] + kobs[i] * omodel[i] * nu[i]
        for i in range(4):
            v_c_dot = 0.0 if k == 0 else (v_c[i] - v_c_prev[i]) / ts
            v_e[i] = v_c[i] - nu[i]
            s_n[i] = v_e[i] + g[G_GAMMA2 + i] * int_v_e[i]
            if ctrl == CTRL_DSMC:
                reach = g[G_RHO3 + i] * sign(s_n[i])
            else:  # (33)
                reach = g[G_RHO2 + i] * signed_sqrt(s_n[i]) + g[G_RHO3 + i] * int_sign[i]
            tau_c[i] = n_c[i] + cmodel[i] * (v_c_dot + g[G_GAMMA2 + i] * v_e[i] + reach)
            if has_observer:
                tau_c[i] = tau_c[i] - est[i]
        # 3. allocation: u = clip(pinv(B_T) tau_c) (redistributed before the clip when so
        # tagged), tau_T = B_T u (thrusters.py)
        for j in range(m):
            a = pinv[4 * j] * tau_c[0]
            for i in range(1, 4):
                a = a + pinv[4 * j + i] * tau_c[i]
            u_cmd[j] = a
            u[j] = a
        if alloc_kind == ALLOC_REDISTRIBUTED:
            redistribute(bmat, lower, upper, floats, alloc_table, m, tau_c, u, free, tau_r)
        for j in range(m):
            a = u[j]
            a = a if a >= lower[j] else lower[j]
            a = a if a <= upper[j] else upper[j]
            u[j] = a
            sat[j] = (a <= lower[j]) or (a >= upper[j])
        for i in range(4):
            a = bmat[i * m] * u[0]
            for j in range(1, m):
                a = a + bmat[i * m + j] * u[j]
            tau_t[i] = a
        # first RK4 stage: also the logged tau_d and the nu_dot of tau_L (same inputs)
        state_derivative(
            plant, dists, d0, nd, floats, t, eta, nu, c, s, tau_t, tau_d, n_p, part, memo, k1e, k1n
        )
        nonlinear_terms(nominal, nu, n_n)
        for i in range(4):
            tau_l[i] = nominal[i] * k1n[i] + n_n[i] - tau_t[i]

        # log (before the plant step) and metrics
        if log_every > 0 and k % log_every == 0:
            row = series[k // log_every]
            for i in range(4):
                row[S_ETA + i] = eta[i]
                row[S_NU + i] = nu[i]
                row[S_ETA_D + i] = eta_d[i]
                row[S_ETA_D_DOT + i] = eta_d_dot[i]
                row[S_ERROR + i] = eta_e[i]
                row[S_TAU_C + i] = tau_c[i]
                row[S_TAU_T + i] = tau_t[i]
                row[S_TAU_D + i] = tau_d[i]
                row[S_TAU_L + i] = tau_l[i]
                row[S_TAU_HAT + i] = est[i]
            for j in range(m):
                row[S_THRUSTERS + j] = u_cmd[j]
                row[S_THRUSTERS + s_max + j] = u[j]
                row[S_THRUSTERS + 2 * s_max + j] = 1.0 if sat[j] else 0.0
        for i in range(4):
            e = eta_e[i]
            metrics[M_SUM_E + i] += e
            metrics[M_SUM_E2 + i] += e * e
            metrics[M_MAX_E + i] = max(metrics[M_MAX_E + i], abs(e))
            if has_observer:
                d = est[i] - tau_l[i]
                metrics[M_OBS_E2 + i] += d * d
        for j in range(m):
            if k > 0:
                metrics[M_THRUSTERS + j] += abs(u[j] - u_prev[j])
            if sat[j]:
                metrics[M_THRUSTERS + m_max + j] += 1.0
            u_prev[j] = u[j]
        pairwise_push_row(u, m, pw_state, pw_lanes, pw_stack, programs, pw_o, pw_len)

        # 4. observer (observer.py, step): S += dt (-K tau_hat + K (N0(nu) - tau_T))
        if has_observer:
            nonlinear_terms(omodel, nu, n_o)
            for i in range(4):
                th = obs[i] + kobs[i] * omodel[i] * nu[i]
                s_dot = -kobs[i] * th + kobs[i] * (n_o[i] - tau_t[i])
                obs[i] = obs[i] + dt * s_dot
        # 5. controller integrals (DoubleLoopSlidingMode.update). Conditional anti-windup: an
        # axis whose applied force is not the commanded one holds its integrals
        # (saturated_axes); the outer x and y are held together if body x or y is.
        tolerance = 0.0
        hold_xy = False
        if conditional:
            tau_max = 0.0
            for i in range(4):
                tau_max = max(tau_max, abs(tau_c[i]))
            tolerance = AW_RTOL * tau_max
            hold_xy = abs(tau_t[0] - tau_c[0]) > tolerance or abs(tau_t[1] - tau_c[1]) > tolerance
        for i in range(4):
            held = conditional and abs(tau_t[i] - tau_c[i]) > tolerance
            if not (hold_xy if i < 2 else held):
                int_eta_e[i] = int_eta_e[i] + dt * eta_e[i]
            if not held:
                int_v_e[i] = int_v_e[i] + dt * v_e[i]
                int_sign[i] = int_sign[i] + dt * sign(s_n[i])
            v_c_prev[i] = v_c[i]
        # 6. plant: classic RK4, tau_T held (vehicle/dynamics.py, rk4_step); stage 1 is above.
        # Stages 2-4 start from eta + a k_prev with a = dt/2, dt/2, dt at t + a.
        for stage in range(1, 4):
            a = h if stage < 3 else dt
            for i in range(4):
                se[i] = eta[i] + a * ke[stage - 1, i]
                sn[i] = nu[i] + a * kn[stage - 1, i]
            state_derivative(
                plant, dists, d0, nd, floats, t + a, se, sn, math.cos(se[3]), math.sin(se[3]),
                tau_t, td_stage, n_p, part, memo, ke[stage], kn[stage],
            )  # fmt: skip
        for i in range(4):
            eta[i] = eta[i] + (dt / 6.0) * (ke[0, i] + 2.0 * ke[1, i] + 2.0 * ke[2, i] + ke[3, i])
            nu[i] = nu[i] + (dt / 6.0) * (kn[0, i] + 2.0 * kn[1, i] + 2.0 * kn[2, i] + kn[3, i])
        if diverged(eta, nu, floats, b):
            for i in range(4):
                final[i] = eta[i]
                final[4 + i] = nu[i]
            return STATUS_DIVERGED, k
    metrics[M_EFFORT] = pw_stack[0]  # all n m values are in: the root of the tree
    for i in range(4):
        final[i] = eta[i]
        final[4 + i] = nu[i]
    return STATUS_OK, -1


@njit(cache=True, parallel=True, error_model="numpy")
def run_batch(ints, dists, floats, programs, log_every, series, metrics, status, step, final):
    """Run every row of ``ints`` (one closed loop each), spread over numba's threads.

    Each run is :func:`run_one` on its own slices, so a run in a batch computes exactly what it
    computes alone. Outputs (``series``, ``metrics``, ``status``, ``step``, ``final``) have one
    leading row per run; ``series`` may have zero rows per run when ``log_every`` is 0.
    """
    for r in prange(ints.shape[0]):
        st, k = run_one(
            ints[r], dists, floats, programs, log_every, series[r], metrics[r], final[r]
        )
        status[r] = st
        step[r] = k


@njit(cache=True, error_model="numpy")
def run_serial(ints, dists, floats, programs, log_every, series, metrics, status, step, final):
    """:func:`run_batch` on the calling thread (single runs: no thread pool to start)."""
    for r in range(ints.shape[0]):
        st, k = run_one(
            ints[r], dists, floats, programs, log_every, series[r], metrics[r], final[r]
        )
        status[r] = st
        step[r] = k
