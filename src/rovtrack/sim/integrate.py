"""The plant's RK4 step (docs/spec.md §5, step 6): the stages, the new state, its envelope.

:func:`first_stage` (stage 1, whose slopes also give the logged ``tau_d`` and the ``nu_dot``
of ``tau_L``) and :func:`advance` (stages 2-4 and the new state) are called by
:mod:`rovtrack.sim.step`'s stages. The integrator owns the RK4 tableau: it hands every stage
its time, ``t_k + a`` with ``a = 0, dt/2, dt/2, dt``, to :func:`stage_derivative`, which
evaluates the vector field there (the disturbances at ``t``, the current ``a`` into the
step) without knowing which stage it is.
"""

from __future__ import annotations

import math

from .._jit import law, variable
from ..kinematics import PITCH_SINGULARITY_MARGIN
from ..ocean import currents
from ..vehicle import dof4
from . import dispatch
from .axes import gather_controlled
from .layout import (
    DISTANCE,
    ENV_CURRENT,
    ENV_SENSORS,
    F_DISTANCE,
    F_DT,
    F_RATE,
    F_SPEED,
    I_CTRL_DOF,
    I_DISTS,
    I_DOF,
    I_PLANT,
    NONFINITE_STATE,
    OK,
    PITCH,
    RATE,
    RK4_STAGES,
    SPEED,
    X_ATT,
    X_CUR0,
    X_CUR1,
    X_ETA,
    X_INFO,
    X_KE,
    X_KN,
    X_NU,
    X_NUC,
    X_NUC_DOT,
    X_PART,
    X_PLANT_SCRATCH,
    X_SE,
    X_SN,
    X_TAU_D,
    X_TAU_T,
    X_TD_STAGE,
)

_COS_PITCH_LIMIT = math.sin(PITCH_SINGULARITY_MARGIN)


@law(inline="llvm")
def stage_derivative(
    ints, sim, plant, kinds, dist, memo, env, x, t_k, a, state, tau_d, s, six, ocean
):
    """The state derivative at time ``t_k + a`` (``a`` s into the step from ``t_k``) and the
    state in rows ``state`` (eta) and ``state + 1`` (nu), ``tau_T`` held, into slope rows
    ``X_KE + s``, ``X_KN + s``.

    Leaves the disturbance it used (the sum of the run's, in order) in row ``tau_d``. In a
    current the plant sees ``nu_c`` ``a`` into the step (``currents.body_current``).
    """
    n = ints[I_DOF]
    tag = ints[I_PLANT]
    t = t_k + a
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
            x[X_PLANT_SCRATCH],
            x[X_KE : X_KE + RK4_STAGES],
            x[X_KN : X_KN + RK4_STAGES],
            s,
        )
        return
    currents.body_current(
        n,
        att,
        att[dof4.ATT_C],
        att[dof4.ATT_S],
        x[state + 1],
        x[X_CUR0],
        x[X_CUR1],
        a,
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
        x[X_PLANT_SCRATCH],
        x[X_KE : X_KE + RK4_STAGES],
        x[X_KN : X_KN + RK4_STAGES],
        s,
    )


@law(inline="ir")
def first_stage(k, ints, sim, plant, kinds, dist, memo, env, x, six, ocean):
    """The current's step (rows ``X_CUR0``, ``X_CUR1`` become ``v_k``, ``v_{k+1}``) and RK4
    stage 1 of step ``k`` at ``t_k = k dt`` (slopes ``X_KE``, ``X_KN``; the logged
    ``X_TAU_D``)."""
    if ocean is not None and env[ENV_CURRENT + currents.C_KIND] != currents.NONE_TAG:
        currents.advance(env[ENV_CURRENT:ENV_SENSORS], sim[F_DT], x[X_CUR0], x[X_CUR1])
    t_k = k * sim[F_DT]
    state, tau_d, stage = variable(X_ETA), variable(X_TAU_D), variable(0)  # one compilation
    stage_derivative(
        ints, sim, plant, kinds, dist, memo, env, x, t_k, 0.0, state, tau_d, stage, six, ocean
    )


@law(inline="llvm")
def advance(k, ints, sim, plant, kinds, dist, memo, env, x, six, ocean):
    """RK4 stages 2-4 of step ``k`` (stage 1 is :func:`first_stage`), the new state.

    Stages start from ``eta + a k_prev`` with ``a = dt/2, dt/2, dt`` at ``t_k + a``. Returns
    the divergence reason of the new state (``OK`` when within the limits).
    """
    n = ints[I_DOF]
    dt = sim[F_DT]
    t_k = k * dt
    h = 0.5 * dt
    for stage in range(1, RK4_STAGES):
        a = h if stage < 3 else dt
        for i in range(n):
            x[X_SE, i] = x[X_ETA, i] + a * x[X_KE + stage - 1, i]
            x[X_SN, i] = x[X_NU, i] + a * x[X_KN + stage - 1, i]
        state, tau_d = variable(X_SE), variable(X_TD_STAGE)  # as first_stage's: one compilation
        stage_derivative(
            ints, sim, plant, kinds, dist, memo, env, x, t_k, a, state, tau_d, stage, six, ocean
        )
    for i in range(n):
        ke = x[X_KE, i] + 2.0 * x[X_KE + 1, i] + 2.0 * x[X_KE + 2, i] + x[X_KE + 3, i]
        kn = x[X_KN, i] + 2.0 * x[X_KN + 1, i] + 2.0 * x[X_KN + 2, i] + x[X_KN + 3, i]
        x[X_ETA, i] = x[X_ETA, i] + (dt / 6.0) * ke
        x[X_NU, i] = x[X_NU, i] + (dt / 6.0) * kn
    gather_controlled(n, ints[I_CTRL_DOF], x)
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
