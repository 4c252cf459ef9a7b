"""One closed-loop step (docs/spec.md §5): its order, written once, in the stages both
drivers call.

The controller sits between the stages; per step ``k`` (``t_k = k dt``) each driver
(:func:`rovtrack.sim.kernel.run_one`, the compiled loop, and :func:`rovtrack.sim.loop.simulate`,
a Python loop that also accepts Python-object controllers) calls, in the manner of MuJoCo's
``mj_step1`` / ``mj_step2``:

1. :func:`pre_control`: the navigation sensors' measurements of ``eta_k``, ``nu_k`` (when the
   run has sensors; otherwise the controller reads the true state);
2. the controller's command (steps 1-2: it reads ``eta_k``, ``nu_k`` and the reference) and
   its disturbance estimate;
3. :func:`post_command`: allocate and saturate, the thruster dynamics and faults (step 3:
   :func:`actuate`); the current's step and RK4 stage 1 (:func:`.integrate.first_stage`, which
   also gives the logged ``tau_d`` and the ``nu_dot`` of ``tau_L``); the records
   (:func:`.record.record`: ``tau_L``, the error, the log row, the metric accumulators);
4. the controller's update (steps 4-5: observer and integrals, forward Euler);
5. :func:`post_update` (step 6): RK4 stages 2-4 with ``tau_T`` held and the disturbance
   evaluated at each stage's time, then the divergence check (:func:`.integrate.advance`).

``post_command`` and ``post_update`` return ``OK`` or the reason the run stops at step ``k``.
The paper's controllers see the 4 controlled components ``x, y, z, psi`` and ``u, v, w, r``
(:func:`~.axes.controlled_axis`); on a 6-DoF vehicle they ask for no roll or pitch moment.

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

from .._jit import law, variable
from ..actuators.configuration import apply, dynamics_offset, saturate_and_apply
from ..actuators.dynamics import D_FLAG, respond
from ..ocean import currents, faults, sensors
from . import dispatch
from .axes import controlled_axis, gather_controlled
from .integrate import advance, first_stage
from .layout import (
    ENV_CURRENT,
    ENV_FAULTS,
    ENV_SENSORS,
    F_DT,
    I_ALLOC,
    I_CTRL_DOF,
    I_DOF,
    I_SEED,
    I_THRUSTERS,
    NONFINITE_COMMAND,
    OK,
    T_CMD,
    T_DIRECT,
    T_FORCE,
    T_FREE,
    T_NOW,
    T_SAT,
    T_STATE,
    T_U,
    X_CUR1,
    X_ETA,
    X_ETA4,
    X_ETA_M,
    X_NAV_ATT,
    X_NAV_RATE,
    X_NU,
    X_NU4,
    X_NU_M,
    X_TAU4,
    X_TAU_A,
    X_TAU_R,
    X_TAU_REQ,
    X_TAU_T,
    X_TAU_T4,
)
from .record import record

__all__ = ["controlled_axis", "post_command", "post_update", "pre_control", "start"]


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
    gather_controlled(n, ints[I_CTRL_DOF], x)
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
def pre_control(k, ints, sim, env, x, ring, ocean):
    """Before the controller: the sensors' measurements of step ``k`` (rows ``X_ETA_M``,
    ``X_NU_M``) and the controlled components the controller reads (``X_ETA4``, ``X_NU4``);
    without sensors the controller reads the true state (``gather_controlled``, already done
    by :func:`start` and by the last step)."""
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
        x[X_NAV_ATT],
        x[X_NAV_RATE : X_NAV_RATE + 1],
    )
    c = ints[I_CTRL_DOF]
    for i in range(c):
        a = controlled_axis(n, c, i)
        x[X_ETA4, i] = x[X_ETA_M, a]
        x[X_NU4, i] = x[X_NU_M, a]


@law(inline="llvm")
def actuate(mode, k, ints, sim, alloc, table, env, x, th, ocean, redistributing):
    """Step 3 (in :func:`post_command`): the generalized force asked for, allocated and
    saturated, then delivered; ``OK`` or ``NONFINITE_COMMAND``.

    ``mode`` says what the controller produced (``dispatch.MODE_*``): row ``X_TAU4``
    (scattered into the controlled axes of ``X_TAU_REQ``), a full ``X_TAU_REQ``, or thrusts
    ``T_DIRECT``. Leaves ``T_CMD``, ``T_U``, ``T_SAT``, the delivered thrusts ``T_FORCE`` (the
    step's mean) and ``T_NOW`` (at the step's start; thruster dynamics, then faults),
    ``tau_T = B_T`` times the step's mean, and its controlled components ``X_TAU_T4``.
    """
    n = ints[I_DOF]
    m = ints[I_THRUSTERS]
    c = ints[I_CTRL_DOF]
    tau_req = x[X_TAU_REQ]
    if mode == dispatch.MODE_CONTROLLED:
        for i in range(n):
            tau_req[i] = 0.0
        for i in range(c):
            tau_req[controlled_axis(n, c, i)] = x[X_TAU4, i]
    elif mode == dispatch.MODE_THRUST:
        for i in range(n):
            tau_req[i] = 0.0
    for i in range(n):
        if not math.isfinite(tau_req[i]):
            return NONFINITE_COMMAND
    if mode == dispatch.MODE_THRUST:
        for j in range(m):
            if not math.isfinite(th[T_DIRECT, j]):
                return NONFINITE_COMMAND
            th[T_CMD, j] = th[T_DIRECT, j]
            th[T_U, j] = th[T_DIRECT, j]
        saturate_and_apply(alloc, m, n, th[T_U], th[T_SAT], x[X_TAU_T])
    else:
        allocate(k, ints, alloc, table, env, x, th, ocean, redistributing)
    deliver(k, ints, sim, alloc, env, x, th, ocean)
    for i in range(c):
        x[X_TAU_T4, i] = x[X_TAU_T, controlled_axis(n, c, i)]
    return OK


@law(inline="llvm")
def allocate(k, ints, alloc, table, env, x, th, ocean, redistributing):
    """Allocate ``X_TAU_REQ`` over the thrusters (``T_CMD``, ``T_U``, ``T_SAT``, ``X_TAU_T``).

    An aware allocation (``faults``) allocates, from its first fault's step on, with its
    epoch's block and table, the stuck thrusters' known force taken off (``X_TAU_A``).
    """
    n = ints[I_DOF]
    m = ints[I_THRUSTERS]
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
            x[X_TAU_REQ],
            th[T_CMD],
            th[T_U],
            th[T_SAT],
            x[X_TAU_T],
            th[T_FREE],
            x[X_TAU_R],
        )
        return
    for i in range(n):
        x[X_TAU_A, i] = x[X_TAU_REQ, i] - fault[e + faults.EPOCH_STUCK + i]
    dispatch.allocate(
        redistributing,
        ints[I_ALLOC],
        alloc[int(fault[e + faults.EPOCH_ALLOC]) :],
        table[int(fault[e + faults.EPOCH_TABLE]) :],
        m,
        n,
        x[X_TAU_A],
        th[T_CMD],
        th[T_U],
        th[T_SAT],
        x[X_TAU_T],
        th[T_FREE],
        x[X_TAU_R],
    )


@law(inline="llvm")
def deliver(k, ints, sim, alloc, env, x, th, ocean):
    """What the thrusters deliver of the saturated ``T_U``: ``T_FORCE`` (the step's mean) and
    ``T_NOW`` (at its start), through the thruster dynamics and then the faults (when the run
    has them; ``tau_T`` is then recomputed from ``T_FORCE``)."""
    n = ints[I_DOF]
    m = ints[I_THRUSTERS]
    u = th[T_U]
    delivered = False
    if ocean is not None and alloc[dynamics_offset(m, n) + D_FLAG] != 0.0:  # thruster dynamics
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


@law(inline="ir")
def post_command(
    mode,
    k,
    has_estimate,
    log_every,
    ref,
    series,
    ints,
    sim,
    plant,
    nominal,
    alloc,
    table,
    kinds,
    dist,
    memo,
    env,
    x,
    th,
    acc,
    six,
    ocean,
    redistributing,
):
    """After the controller's command (``mode``, ``dispatch.MODE_*``): :func:`actuate`, RK4
    stage 1 of step ``k`` and its records; ``OK`` or the reason the run stops (a non-finite
    command or force: nothing of the step is recorded then).

    Inlined in numba's IR (it only routes; the laws it calls prune on the markers
    themselves): one unit less that LLVM optimizes and emits whole, ~2 s of a cold start.
    The controller's DoF reaches :func:`.record.record` as a plain integer, so that numba
    compiles it once; LLVM still sees the constant after inlining and unrolls its loops.
    """
    reason = actuate(mode, k, ints, sim, alloc, table, env, x, th, ocean, redistributing)
    if reason != OK:
        return reason
    first_stage(k, ints, sim, plant, kinds, dist, memo, env, x, six, ocean)
    if six is not None and ints[I_CTRL_DOF] == 6:  # the DoF as a constant to LLVM
        c = variable(6)
        return record(k, has_estimate, log_every, ref, series, ints, nominal, x, th, acc, six, c)
    c = variable(4)
    return record(k, has_estimate, log_every, ref, series, ints, nominal, x, th, acc, six, c)


#: After the controller's update: RK4 stages 2-4 of step ``k`` and the new state; ``OK`` or
#: the divergence reason of the new state (``post_update(k, ints, sim, plant, kinds, dist,
#: memo, env, x, six, ocean)``). The law itself, not a wrapper around it: a wrapper is one
#: more compilation unit that optimizes the whole of RK4 again (~1 s of a cold start).
post_update = advance
