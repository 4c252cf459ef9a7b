"""One closed-loop step (docs/spec.md §5), written once, in the stages both drivers call.

Per step ``k`` (``t_k = k dt``) the drivers (:func:`rovtrack.sim.loop.simulate`, a Python loop
that also accepts Python-object controllers, and :func:`rovtrack.sim.kernel.run_one`, the
compiled batch loop) do exactly this:

0. :func:`sense`: the navigation sensors' measurements of ``eta_k``, ``nu_k`` (when the run
   has sensors; otherwise the controller reads the true state);
1. the controller's command (steps 1-2: it reads ``eta_k``, ``nu_k`` and the reference);
2. :func:`actuate` (step 3): allocate and saturate; thruster dynamics and faults give the
   delivered thrust;
3. :func:`first_stage` and :func:`record`: the current's step, the first RK4 stage (which also
   gives the logged ``tau_d`` and the ``nu_dot`` of ``tau_L``), the error, the log row, the
   metric accumulators;
4. the controller's update (steps 4-5: observer and integrals, forward Euler);
5. :func:`advance` (step 6): RK4 stages 2-4 with ``tau_T`` held and the disturbance evaluated
   at each stage, then the divergence check.

The paper's controllers see the 4 controlled components ``x, y, z, psi`` and ``u, v, w, r``
(:func:`controlled_axis`); on a 6-DoF vehicle they ask for no roll or pitch moment.

Some arguments of the stages and of :mod:`~rovtrack.sim.dispatch` are *markers*, each
``None`` or ``True``, that the driver sets for a whole launch (:class:`~.layout.Markers`):
``six`` is None when no run of the launch has a 6-DoF plant, ``ocean`` when none has a
current, sensors, faults or thruster dynamics, ``baselines`` when every controller is one of
the paper's sliding modes, ``redistributing`` when every allocator is the paper's
pseudo-inverse. numba prunes a branch on an argument that is None before typing it, so the
laws behind such a branch are not compiled at all: a paper-mode run compiles only the
paper's laws. A marker that is True only allows the feature; each run's own tags and blocks
still say whether it has it. (A law that branches on a marker is compiled on its own,
``inline="llvm"``: numba's IR inliner does not prune.)

The stages take the run's arrays one by one (the fields of :class:`~.layout.RunModel`) and the
workspace matrices ``x`` (vectors, rows ``X_*``) and ``th`` (thrusts, rows ``T_*``), not
``NamedTuple`` s and not dozens of arrays: numba reference-counts every array variable an
inlined function binds, and with tuples or many arrays per call that cost ~10x the step itself
(``docs/engine.md``).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import law
from ..actuators.configuration import apply, dynamics_offset, saturate_and_apply
from ..actuators.dynamics import respond
from ..kinematics import PITCH_SINGULARITY_MARGIN, wrap
from ..metrics import accumulate
from ..ocean import currents, faults, sensors
from ..vehicle import dof4
from . import dispatch
from .layout import (
    DISTANCE,
    ENV_CURRENT,
    ENV_FAULTS,
    ENV_SENSORS,
    F_DISTANCE,
    F_DT,
    F_RATE,
    F_SPEED,
    I_ALLOC,
    I_DISTS,
    I_DOF,
    I_PLANT,
    I_SEED,
    I_THRUSTERS,
    NONFINITE_COMMAND,
    NONFINITE_FORCE,
    NONFINITE_STATE,
    OK,
    PITCH,
    RATE,
    SPEED,
    T_CMD,
    T_DIRECT,
    T_FORCE,
    T_FREE,
    T_NOW,
    T_SAT,
    T_STATE,
    T_U,
    X_ATT,
    X_CUR0,
    X_CUR1,
    X_ERROR,
    X_EST,
    X_ETA,
    X_ETA4,
    X_ETA_M,
    X_INFO,
    X_KE,
    X_KN,
    X_NU,
    X_NU4,
    X_NU_M,
    X_NUC,
    X_NUC_DOT,
    X_PART,
    X_SCRATCH,
    X_SE,
    X_SN,
    X_TAU4,
    X_TAU_A,
    X_TAU_D,
    X_TAU_L,
    X_TAU_R,
    X_TAU_REQ,
    X_TAU_T,
    X_TAU_T4,
    X_TD_STAGE,
    series_offsets,
)

_COS_PITCH_LIMIT = math.sin(PITCH_SINGULARITY_MARGIN)


@law(inline="ir")
def controlled_axis(n, i):
    """Index in an ``n``-DoF vector of the controlled component ``i`` (x, y, z, psi)."""
    return i if (n == 4 or i < 3) else 5


@law(inline="ir")
def gather_controlled(n, x):
    """The controlled components (rows ``X_ETA4``, ``X_NU4``) of the state."""
    for i in range(4):
        a = controlled_axis(n, i)
        x[X_ETA4, i] = x[X_ETA, a]
        x[X_NU4, i] = x[X_NU, a]


@law
def start(ints, env, eta0, nu0, x, memo, acc, ocean):
    """Set the initial state; zero the accumulators and the sinusoid memos; seed the run's
    random stream (when it draws: a Gauss-Markov current or noisy sensors) and set the
    current at ``t = 0``."""
    n = ints[I_DOF]
    for row in range(x.shape[0]):
        for i in range(x.shape[1]):
            x[row, i] = 0.0
    for i in range(n):
        x[X_ETA, i] = eta0[i]
        x[X_NU, i] = nu0[i]
    gather_controlled(n, x)
    for i in range(acc.size):
        acc[i] = 0.0
    for q in range(memo.shape[0]):
        for i in range(memo.shape[1]):
            memo[q, i] = math.nan
    if ints[I_SEED] >= 0:
        np.random.seed(ints[I_SEED])  # noqa: NPY002 -- numba compiles the legacy API only
    if ocean is not None and env[ENV_CURRENT + currents.C_KIND] != currents.NONE_TAG:
        currents.initial(env[ENV_CURRENT:ENV_SENSORS], x[X_CUR1])


@law(inline="llvm")
def sense(k, ints, sim, env, x, ring, ocean):
    """Step 0: the sensors' measurements of step ``k`` (rows ``X_ETA_M``, ``X_NU_M``) and the
    controlled components the controller reads (``X_ETA4``, ``X_NU4``); without sensors the
    controller reads the true state (``gather_controlled``, already done)."""
    if ocean is None or env[ENV_SENSORS + sensors.S_ON] == 0.0:
        return
    n = ints[I_DOF]
    sensors.measure(
        env[ENV_SENSORS:ENV_FAULTS],
        k,
        n,
        sim[F_DT],
        x[X_ETA],
        x[X_NU],
        ring,
        x[X_ETA_M],
        x[X_NU_M],
        x[X_ATT],
        x[X_KE : X_KE + 1],  # scratch: the RK4 slopes are set later in the step
    )
    for i in range(4):
        a = controlled_axis(n, i)
        x[X_ETA4, i] = x[X_ETA_M, a]
        x[X_NU4, i] = x[X_NU_M, a]


@law(inline="llvm")
def stage_derivative(ints, sim, plant, kinds, dist, memo, env, x, t, state, tau_d, s, six, ocean):
    """Stage ``s``'s slopes (rows ``X_KE + s``, ``X_KN + s``) at time ``t`` and the state in
    rows ``state`` (eta) and ``state + 1`` (nu), ``tau_T`` held.

    Leaves the disturbance it used (the sum of the run's, in order) in row ``tau_d``. In a
    current the plant sees ``nu_c`` at the stage's point of the step (``currents.body_current``).
    """
    n = ints[I_DOF]
    tag = ints[I_PLANT]
    eta = x[state]
    att = x[X_ATT]
    part = x[X_PART]
    force = x[tau_d]
    dispatch.attitude(six, tag, eta, att)
    for i in range(n):
        force[i] = 0.0
    for q in range(ints[I_DISTS]):
        dispatch.disturbance(kinds[q, 0], kinds[q, 1], dist, q, n, t, eta, att, memo, part)
        for i in range(n):
            force[i] = force[i] + part[i]
    if ocean is None or env[ENV_CURRENT + currents.C_KIND] == currents.NONE_TAG:
        dispatch.derivative(
            six,
            tag,
            plant,
            eta,
            x[state + 1],
            att,
            x[X_TAU_T],
            force,
            x[X_SCRATCH],
            x[X_KE : X_KE + 4],
            x[X_KN : X_KN + 4],
            s,
        )
        return
    frac = 0.0 if s == 0 else (0.5 if s < 3 else 1.0)
    currents.body_current(
        n,
        att,
        att[dof4.ATT_C],
        att[dof4.ATT_S],
        x[state + 1],
        x[X_CUR0],
        x[X_CUR1],
        frac,
        sim[F_DT],
        x[X_NUC],
        x[X_NUC_DOT],
    )
    dispatch.derivative_in_current(
        six,
        tag,
        plant,
        eta,
        x[state + 1],
        x[X_NUC],
        x[X_NUC_DOT],
        att,
        x[X_TAU_T],
        force,
        x[X_SCRATCH],
        x[X_KE : X_KE + 4],
        x[X_KN : X_KN + 4],
        s,
    )


@law(inline="llvm")
def actuate(mode, k, ints, sim, alloc, table, env, x, th, ocean, redistributing):
    """Step 3: the generalized force asked for, allocated and saturated, then delivered;
    ``OK`` or ``NONFINITE_COMMAND``.

    ``mode`` says what the controller produced (``dispatch.MODE_*``): row ``X_TAU4``
    (scattered into the controlled axes of ``X_TAU_REQ``), a full ``X_TAU_REQ``, or thrusts
    ``T_DIRECT``. Leaves ``T_CMD``, ``T_U``, ``T_SAT``, the delivered thrusts ``T_FORCE`` (the
    step's mean) and ``T_NOW`` (at the step's start; thruster dynamics, then faults),
    ``tau_T = B_T`` times the step's mean, and its controlled
    components ``X_TAU_T4``. An aware allocation (``faults``) allocates with its epoch's block.
    """
    n = ints[I_DOF]
    m = ints[I_THRUSTERS]
    tau_req = x[X_TAU_REQ]
    if mode == dispatch.MODE_CONTROLLED:
        for i in range(n):
            tau_req[i] = 0.0
        for i in range(4):
            tau_req[controlled_axis(n, i)] = x[X_TAU4, i]
    elif mode == dispatch.MODE_THRUST:
        for i in range(n):
            tau_req[i] = 0.0
    for i in range(n):
        if not math.isfinite(tau_req[i]):
            return NONFINITE_COMMAND
    u = th[T_U]
    if mode == dispatch.MODE_THRUST:
        for j in range(m):
            if not math.isfinite(th[T_DIRECT, j]):
                return NONFINITE_COMMAND
            th[T_CMD, j] = th[T_DIRECT, j]
            u[j] = th[T_DIRECT, j]
        saturate_and_apply(alloc, m, n, u, th[T_SAT], x[X_TAU_T])
    else:
        fault = env[ENV_FAULTS:]
        e = -1 if ocean is None else faults.epoch(fault, k)
        if ocean is None or e < 0:
            dispatch.allocate(
                redistributing,
                ints[I_ALLOC],
                alloc,
                table,
                m,
                n,
                tau_req,
                th[T_CMD],
                u,
                th[T_SAT],
                x[X_TAU_T],
                th[T_FREE],
                x[X_TAU_R],
            )
        else:  # aware of the faults: this epoch's allocation, the stuck force taken off
            for i in range(n):
                x[X_TAU_A, i] = tau_req[i] - fault[e + 3 + i]
            dispatch.allocate(
                redistributing,
                ints[I_ALLOC],
                alloc[int(fault[e + 1]) :],
                table[int(fault[e + 2]) :],
                m,
                n,
                x[X_TAU_A],
                th[T_CMD],
                u,
                th[T_SAT],
                x[X_TAU_T],
                th[T_FREE],
                x[X_TAU_R],
            )
    delivered = False
    if ocean is not None and alloc[dynamics_offset(m, n)] != 0.0:  # thruster dynamics
        respond(alloc, m, n, sim[F_DT], u, th[T_STATE], th[T_FORCE], th[T_NOW])
        delivered = True
    else:
        for j in range(m):
            th[T_FORCE, j] = u[j]
            th[T_NOW, j] = u[j]
    if ocean is not None and env[ENV_FAULTS + faults.F_COUNT] > 0.0:
        faults.deliver(env[ENV_FAULTS:], k, m, th[T_FORCE], th[T_STATE], th[T_NOW])
        delivered = True
    if delivered:
        apply(alloc, m, n, th[T_FORCE], x[X_TAU_T])
    for i in range(4):
        x[X_TAU_T4, i] = x[X_TAU_T, controlled_axis(n, i)]
    return OK


@law(inline="ir")
def first_stage(k, ints, sim, plant, kinds, dist, memo, env, x, six, ocean):
    """The current's step (rows ``X_CUR0``, ``X_CUR1`` become ``v_k``, ``v_{k+1}``) and RK4
    stage 1 of step ``k`` (slopes ``X_KE``, ``X_KN``; the logged ``X_TAU_D``)."""
    if ocean is not None and env[ENV_CURRENT + currents.C_KIND] != currents.NONE_TAG:
        currents.advance(env[ENV_CURRENT:ENV_SENSORS], sim[F_DT], x[X_CUR0], x[X_CUR1])
    t = k * sim[F_DT]
    stage_derivative(ints, sim, plant, kinds, dist, memo, env, x, t, X_ETA, X_TAU_D, 0, six, ocean)


@law(inline="llvm")
def record(k, has_estimate, log_every, ref, series, ints, nominal, x, th, acc):
    """The records of step ``k``: ``tau_L``, the error, the log row, the metric accumulators;
    ``OK``, or ``NONFINITE_FORCE`` when the applied force, the disturbance or ``tau_L`` is not
    finite (nothing of the step is recorded then).

    ``tau_L = M0 nu_dot + N0(nu) - tau_T`` over the controlled axes (``nu_dot`` from stage 1);
    the error ``eta_d - eta`` with roll and pitch references 0 and angles wrapped; row
    ``k // log_every`` of ``series`` is written when ``log_every > 0`` divides ``k``.
    """
    n = ints[I_DOF]
    m = ints[I_THRUSTERS]
    for i in range(n):
        if not (math.isfinite(x[X_TAU_T, i]) and math.isfinite(x[X_TAU_D, i])):
            return NONFINITE_FORCE
    scratch = x[X_SCRATCH]
    true_nu4 = x[X_PART]  # the true u, v, w, r (X_NU4 holds what the controller measured)
    for i in range(4):
        true_nu4[i] = x[X_NU, controlled_axis(n, i)]
    dof4.nonlinear_terms(nominal, true_nu4, scratch)
    for i in range(4):
        slope = x[X_KN, controlled_axis(n, i)]
        x[X_TAU_L, i] = nominal[dof4.MASS + i] * slope + scratch[i] - x[X_TAU_T4, i]
        if not math.isfinite(x[X_TAU_L, i]):
            return NONFINITE_FORCE
    for i in range(n):
        x[X_ERROR, i] = 0.0 - x[X_ETA, i]
    for i in range(4):
        a = controlled_axis(n, i)
        x[X_ERROR, a] = ref[k, i] - x[X_ETA, a]
    for a in range(3, n):
        x[X_ERROR, a] = wrap(x[X_ERROR, a])
    if not has_estimate:
        for i in range(4):
            x[X_EST, i] = 0.0
    if log_every > 0 and k % log_every == 0:
        log_row(n, m, ref, k, series, k // log_every, x, th)
    accumulate(acc, k, n, x[X_ERROR], has_estimate, x[X_EST], x[X_TAU_L], m, th[T_U], th[T_SAT])
    return OK


@law(inline="llvm")
def log_row(n, m, ref, k, series, r, x, th):
    """Write step ``k``'s logged values into row ``r`` of ``series`` (``layout.series_offsets``)."""
    o = series_offsets(n, m)
    for i in range(n):
        series[r, o[0] + i] = x[X_ETA, i]
        series[r, o[1] + i] = x[X_NU, i]
        series[r, o[2] + i] = 0.0
        series[r, o[3] + i] = 0.0
        series[r, o[4] + i] = x[X_ERROR, i]
        series[r, o[5] + i] = x[X_TAU_REQ, i]
        series[r, o[6] + i] = x[X_TAU_T, i]
        series[r, o[7] + i] = x[X_TAU_D, i]
    for i in range(4):
        a = controlled_axis(n, i)
        series[r, o[2] + a] = ref[k, i]
        series[r, o[3] + a] = ref[k, 4 + i]
        series[r, o[8] + i] = x[X_TAU_L, i]
        series[r, o[9] + i] = x[X_EST, i]
    for j in range(m):
        series[r, o[10] + j] = th[T_CMD, j]
        series[r, o[11] + j] = th[T_U, j]
        series[r, o[12] + j] = 1.0 if th[T_SAT, j] != 0.0 else 0.0
        series[r, o[13] + j] = th[T_NOW, j]
    for i in range(n):
        series[r, o[14] + i] = x[X_ETA_M, i]
        series[r, o[15] + i] = x[X_NU_M, i]
    for i in range(3):
        series[r, o[16] + i] = x[X_CUR0, i]


@law(inline="llvm")
def advance(t, ints, sim, plant, kinds, dist, memo, env, x, six, ocean):
    """RK4 stages 2-4 of the step from ``t`` (stage 1 is :func:`first_stage`), the new state.

    Stages start from ``eta + a k_prev`` with ``a = dt/2, dt/2, dt`` at ``t + a``. Returns the
    divergence reason of the new state (``OK`` when within the limits).
    """
    n = ints[I_DOF]
    dt = sim[F_DT]
    h = 0.5 * dt
    for stage in range(1, 4):
        a = h if stage < 3 else dt
        for i in range(n):
            x[X_SE, i] = x[X_ETA, i] + a * x[X_KE + stage - 1, i]
            x[X_SN, i] = x[X_NU, i] + a * x[X_KN + stage - 1, i]
        stage_derivative(
            ints, sim, plant, kinds, dist, memo, env, x, t + a, X_SE, X_TD_STAGE, stage, six, ocean
        )
    for i in range(n):
        ke = x[X_KE, i] + 2.0 * x[X_KE + 1, i] + 2.0 * x[X_KE + 2, i] + x[X_KE + 3, i]
        kn = x[X_KN, i] + 2.0 * x[X_KN + 1, i] + 2.0 * x[X_KN + 2, i] + x[X_KN + 3, i]
        x[X_ETA, i] = x[X_ETA, i] + (dt / 6.0) * ke
        x[X_NU, i] = x[X_NU, i] + (dt / 6.0) * kn
    gather_controlled(n, x)
    return divergence_reason(n, sim, x[X_ETA], x[X_NU], x[X_INFO])


@law(inline="llvm")
def divergence_reason(n, sim, eta, nu, info):
    """Why the state left the envelope (``layout`` reasons), or ``OK``; the value in info[0].

    Non-finite state; speed ``max |u, v, w|``; angular rate ``max |p, q, r|`` (4 DoF: ``|r|``);
    position ``max |x, y, z|``; on 6 DoF the pitch within the singularity margin of ±90°.
    """
    for i in range(n):
        if not (math.isfinite(eta[i]) and math.isfinite(nu[i])):
            return NONFINITE_STATE
    speed = max(abs(nu[0]), abs(nu[1]), abs(nu[2]))
    if speed > sim[F_SPEED]:
        info[0] = speed
        return SPEED
    rate = 0.0
    for i in range(3, n):
        rate = max(rate, abs(nu[i]))
    if rate > sim[F_RATE]:
        info[0] = rate
        return RATE
    distance = max(abs(eta[0]), abs(eta[1]), abs(eta[2]))
    if distance > sim[F_DISTANCE]:
        info[0] = distance
        return DISTANCE
    if n == 6 and abs(math.cos(eta[4])) < _COS_PITCH_LIMIT:
        info[0] = eta[4]
        return PITCH
    return OK
