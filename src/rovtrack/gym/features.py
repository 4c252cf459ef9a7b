"""The compiled step of the environments: action -> command, one control period, observation,
reward, for every env in one call (:func:`step_envs`, ``prange``; :func:`step_env`, one
thread).

The period itself is :func:`rovtrack.sim.stepwise.advance_run` (the stages of
``sim/step.py`` in ``run_one``'s order). Around it, per env ``r``:

- the action ``a`` (normalized, clipped into ``[-1, 1]``) becomes the command
  ``offset + scale * a`` (N, N m; :mod:`.spaces` sets ``offset`` and ``scale``);
- the reward of the period is ``-sum_i w_i e_i^2 - c_effort |a|^2 - c_smooth |a - a_prev|^2``
  with ``e`` the tracking error of the new state (m, rad; the observation's first ``n``
  entries before scaling), minus ``c_divergence`` when the run stopped (diverged) or the
  position error exceeds ``max_error``;
- the observation (:func:`observe`, layout in :mod:`.spaces`) is each raw entry divided by its
  scale and clipped into ``[-bound, bound]`` (a non-finite entry becomes 0);
- ``trunc[r]``: the episode is at its last step and not stopped.

Memory: a period of one env touches ~100 cache lines of its rows of the packed arrays and the
workspace (~6 KB, measured), and a step of 1024 envs touches all of them once, more than this
machine's share of cache holds; each env was waiting on its lines (a call cost ~3.5 µs per env
against ~1 µs for the same period inside ``run_one``, whose run stays in cache). The loops
over envs therefore ask the processor to fetch the next env's rows while the current env
runs (:func:`prefetch_env`, LLVM's ``llvm.prefetch``: a hint, no value changes).

Configuration floats (:data:`CONFIG`): the action tag, the steps per period, the horizon and its
stride (steps), whether the estimate and the last action are observed, the bound, the penalty
coefficients and ``max_error`` (m).
"""

from __future__ import annotations

import math

from llvmlite import binding, ir
from numba import prange, types
from numba.core import cgutils
from numba.extending import intrinsic, overload

from .._jit import law
from .._shapes import Block
from ..kinematics import controlled_index, rotate_transpose, rotation_zyx, wrap
from ..reference import R_POSE
from ..sim.axes import controlled_axis
from ..sim.layout import I_DOF, I_REF, I_STEPS, OK, X_EST, X_ETA, X_NU
from ..sim.stepwise import advance_run, reset_run

CONFIG = Block(
    "C_",
    ("action", 1),
    ("repeat", 1),
    ("horizon", 1),
    ("stride", 1),
    ("estimate", 1),
    ("last", 1),
    ("bound", 1),
    ("effort", 1),
    ("smooth", 1),
    ("divergence", 1),
    ("max_error", 1),
)
(
    C_ACTION,
    C_REPEAT,
    C_HORIZON,
    C_STRIDE,
    C_ESTIMATE,
    C_LAST,
    C_BOUND,
    C_EFFORT,
    C_SMOOTH,
    C_DIVERGENCE,
    C_MAX_ERROR,
) = CONFIG.offsets


#: What a call does to an env (``what[r]``): advance it, start its episode, leave it.
STEP, RESET, HOLD = 0, 1, 2

#: Bytes of a cache line (x86-64, ARMv8): the stride of :func:`prefetch_row`.
LINE = 64
#: ``llvm.prefetch``'s name for an opaque pointer (``p0``), LLVM 17 and later (tested with
#: llvmlite 0.50, LLVM 22); with an older LLVM the hint is left out (nothing else changes).
PREFETCH = "llvm.prefetch.p0" if binding.llvm_version_info[0] >= 17 else None


def prefetch_line(a, r, offset):
    """Ask the processor to bring byte ``offset`` of row ``r`` of ``a`` into its cache, for
    writing (a hint: nothing is read or written; never faults). Plain Python: nothing."""


@intrinsic
def _prefetch(typingctx, a, r, offset):
    """``llvm.prefetch(row r of a + offset, write, high locality, data)`` (LLVM Language
    Reference, "llvm.prefetch" intrinsic)."""

    def codegen(context, builder, signature, args):
        if PREFETCH is None:
            return context.get_dummy_value()
        array = context.make_array(signature.args[0])(context, builder, args[0])
        stride = builder.extract_value(array.strides, 0)
        start = builder.ptrtoint(array.data, cgutils.intp_t)
        at = builder.add(start, builder.add(builder.mul(args[1], stride), args[2]))
        i32 = ir.IntType(32)
        fn = cgutils.get_or_insert_function(
            builder.module,
            ir.FunctionType(ir.VoidType(), [cgutils.voidptr_t, i32, i32, i32]),
            PREFETCH,
        )
        builder.call(fn, [builder.inttoptr(at, cgutils.voidptr_t), i32(1), i32(3), i32(1)])
        return context.get_dummy_value()

    return types.void(a, types.intp, types.intp), codegen


@overload(prefetch_line, inline="always")
def _prefetch_line(a, r, offset):
    return lambda a, r, offset: _prefetch(a, r, offset)


@law(inline="llvm")
def prefetch_row(a, r):
    """:func:`prefetch_line` on every line of row ``r`` of ``a`` (C-contiguous)."""
    for offset in range(0, a.strides[0], LINE):
        prefetch_line(a, r, offset)


@law(inline="llvm")
def prefetch_env(packed, ws, r, markers):
    """Prefetch run ``r``'s rows of what a period reads and writes: the packed model (not the
    initial state, read at a reset only) and the workspace; the ocean's rows when the launch
    has an ocean (``markers[1]``)."""
    prefetch_row(packed.sim, r)
    prefetch_row(packed.plant, r)
    prefetch_row(packed.nominal, r)
    prefetch_row(packed.alloc, r)
    prefetch_row(packed.dist, r)
    prefetch_row(packed.control, r)
    prefetch_row(packed.ints, r)
    prefetch_row(packed.dist_kinds, r)
    prefetch_row(ws.x, r)
    prefetch_row(ws.th, r)
    prefetch_row(ws.memo, r)
    prefetch_row(ws.acc, r)
    prefetch_row(ws.state, r)
    if markers[1] is not None:
        prefetch_row(packed.env, r)
        prefetch_row(ws.nav, r)


@law(inline="llvm")
def _body(n, eta, rot, dx, dy, dz):
    """The inertial vector ``(dx, dy, dz)`` in the body frame: ``J(psi)^T`` on 4 DoF,
    ``R_zyx(phi, theta, psi)^T`` on 6 (``rot``: 9 floats of scratch)."""
    if n == 4:
        c, s = math.cos(eta[3]), math.sin(eta[3])
        return c * dx + s * dy, -s * dx + c * dy, dz
    phi, theta, psi = eta[3], eta[4], eta[5]
    rotation_zyx(
        math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi),
        math.sin(psi), rot, 0,
    )  # fmt: skip
    return rotate_transpose(rot, 0, dx, dy, dz)


@law
def observe(packed, r, ws, k, cfg, obs_scale, prev, rot, out):
    """Env ``r``'s observation into ``out``; returns the squared position error (m^2).

    Raw entries: the error ``eta_d - eta`` at step ``k`` (position in the body frame, angles
    wrapped; roll and pitch references 0), ``nu``, then for ``j = 1..K`` the reference at step
    ``k + j stride`` (last step at most) relative to the vehicle (body frame, heading wrapped),
    then the controller's estimate ``tau_hat_L`` (4) and the last action, when configured.
    """
    ints = packed.ints[r]
    n = ints[I_DOF]
    last = ints[I_STEPS] - 1
    ref = packed.ref[ints[I_REF]]
    x = ws.x[r]
    eta = x[X_ETA]
    kk = min(k[r], last)
    ex, ey, ez = _body(
        n,
        eta,
        rot,
        ref[kk, R_POSE] - eta[0],
        ref[kk, R_POSE + 1] - eta[1],
        ref[kk, R_POSE + 2] - eta[2],
    )
    out[0], out[1], out[2] = ex, ey, ez
    for a in range(3, n):  # the angles' references at their columns of the 6-DoF pose
        out[a] = wrap(ref[kk, R_POSE + controlled_index(6, n, a)] - eta[a])
    psi = controlled_axis(n, 4, 3)
    for i in range(n):
        out[n + i] = x[X_NU, i]
    at = 2 * n
    stride = int(cfg[C_STRIDE])
    for j in range(1, int(cfg[C_HORIZON]) + 1):
        kj = min(kk + j * stride, last)
        dx = ref[kj, R_POSE] - eta[0]
        dy = ref[kj, R_POSE + 1] - eta[1]
        dz = ref[kj, R_POSE + 2] - eta[2]
        out[at], out[at + 1], out[at + 2] = _body(n, eta, rot, dx, dy, dz)
        out[at + 3] = wrap(ref[kj, R_POSE + 5] - eta[psi])
        at += 4
    if cfg[C_ESTIMATE] != 0.0:
        for i in range(4):
            out[at + i] = x[X_EST, i]
        at += 4
    if cfg[C_LAST] != 0.0:
        for i in range(prev.size):
            out[at + i] = prev[i]
    bound = cfg[C_BOUND]
    for i in range(out.size):
        v = out[i] / obs_scale[i]
        out[i] = 0.0 if v != v else min(max(v, -bound), bound)
    return ex * ex + ey * ey + ez * ez


@law
def env_step(packed, r, ws, k, reason, what, cfg, offset, scale, weight, obs_scale, actions,
             prev, cmd, rot, obs, reward, stop, trunc, series, markers):  # fmt: skip
    """One env's call, by ``what[r]``: :data:`STEP` advances it one period with its action,
    :data:`RESET` starts its episode again (reward 0, last action 0), :data:`HOLD` leaves it
    as it is (nothing written); then the observation. ``stop[r]``: the env diverged or its
    position error exceeds ``max_error``; ``trunc[r]``: not stopped, at its last step."""
    if what[r] == HOLD:
        return
    reset = what[r] == RESET
    if reset:
        reset_run(packed, r, ws, k, reason, markers)
        for i in range(prev.shape[1]):
            prev[r, i] = 0.0
        reward[r] = 0.0
    else:
        penalty = 0.0
        for i in range(actions.shape[1]):
            a = min(max(actions[r, i], -1.0), 1.0)
            d = a - prev[r, i]
            penalty += cfg[C_EFFORT] * a * a + cfg[C_SMOOTH] * d * d
            prev[r, i] = a
            cmd[r, i] = offset[i] + scale[i] * a
        if reason[r] == OK:
            action, repeat = int(cfg[C_ACTION]), int(cfg[C_REPEAT])
            reason[r] = advance_run(packed, r, ws, k, action, cmd[r], repeat, 0, series, markers)
        reward[r] = -penalty
    e2 = observe(packed, r, ws, k, cfg, obs_scale, prev[r], rot[r], obs[r])
    n = packed.ints[r, I_DOF]
    stop[r] = reason[r] != OK or not e2 <= cfg[C_MAX_ERROR] ** 2
    trunc[r] = k[r] >= packed.ints[r, I_STEPS] and not stop[r]
    if not reset:
        cost = 0.0
        for i in range(n):
            e = obs[r, i] * obs_scale[i]
            cost += weight[i] * e * e
        reward[r] -= cost
        if stop[r]:
            reward[r] -= cfg[C_DIVERGENCE]


@law(parallel=True)
def step_envs(packed, ws, k, reason, what, cfg, offset, scale, weight, obs_scale, actions,
              prev, cmd, rot, obs, reward, stop, trunc, series, markers):  # fmt: skip
    """:func:`env_step` for every env, over numba's threads, each prefetching the next env's
    rows first (:func:`prefetch_env`)."""
    runs = packed.ints.shape[0]
    for r in prange(runs):
        if r + 1 < runs:
            prefetch_env(packed, ws, r + 1, markers)
        env_step(packed, r, ws, k, reason, what, cfg, offset, scale, weight, obs_scale,
                 actions, prev, cmd, rot, obs, reward, stop, trunc, series, markers)  # fmt: skip


@law
def step_env(packed, ws, k, reason, what, cfg, offset, scale, weight, obs_scale, actions,
             prev, cmd, rot, obs, reward, stop, trunc, series, markers):  # fmt: skip
    """:func:`env_step` for every env on the calling thread (one env: no thread pool), as
    :func:`step_envs`."""
    runs = packed.ints.shape[0]
    for r in range(runs):
        if r + 1 < runs:
            prefetch_env(packed, ws, r + 1, markers)
        env_step(packed, r, ws, k, reason, what, cfg, offset, scale, weight, obs_scale,
                 actions, prev, cmd, rot, obs, reward, stop, trunc, series, markers)  # fmt: skip
