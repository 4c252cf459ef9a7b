"""What a step records (docs/spec.md §5): ``tau_L``, the error, the log row, the metrics."""

from __future__ import annotations

import math

from .._jit import law
from ..control import nominal as controller_model
from ..kinematics import controlled_index, wrap
from ..metrics import accumulate
from ..reference import R_POSE, R_RATE
from ..vehicle import dof4
from .axes import controlled_axis
from .layout import (
    I_DOF,
    I_THRUSTERS,
    NONFINITE_FORCE,
    OK,
    S_CURRENT,
    S_ERROR,
    S_ETA,
    S_ETA_D,
    S_ETA_D_DOT,
    S_ETA_MEAS,
    S_NU,
    S_NU_MEAS,
    S_SATURATED,
    S_TAU_C,
    S_TAU_D,
    S_TAU_HAT_L,
    S_TAU_L,
    S_TAU_T,
    S_U,
    S_U_CMD,
    S_U_DEL,
    T_CMD,
    T_NOW,
    T_SAT,
    T_U,
    X_ATT,
    X_CUR0,
    X_ERROR,
    X_EST,
    X_ETA,
    X_ETA_M,
    X_KN,
    X_N0,
    X_NU,
    X_NU_M,
    X_TAU_D,
    X_TAU_L,
    X_TAU_REQ,
    X_TAU_T,
    X_TAU_T4,
    X_TRUE_NU4,
    series_column,
)


@law(inline="llvm")
def record(k, has_estimate, log_every, ref, series, ints, nominal, x, th, acc, six, c):
    """The records of step ``k``: ``tau_L``, the error, the log row, the metric accumulators;
    ``OK``, or ``NONFINITE_FORCE`` when the applied force, the disturbance or ``tau_L`` is not
    finite (nothing of the step is recorded then).

    ``tau_L = M0 nu_dot + N0(nu) - tau_T`` over the controller's ``c`` axes with its nominal
    model (``nu_dot`` from stage 1, ``nu`` the true state, not what the controller measured;
    on 6 DoF ``N0`` at the true attitude); the error ``eta_d - eta`` over the vehicle's DoF,
    angles wrapped; row ``k // log_every`` of ``series`` is written when ``log_every > 0``
    divides ``k``. ``c``: the controller's DoF, ``ints[I_CTRL_DOF]``: a constant in the
    caller (:func:`.step.post_command`), which LLVM propagates into this law once inlined and
    unrolls the loops over; numba sees a plain integer, so it compiles the law once.
    """
    n = ints[I_DOF]
    m = ints[I_THRUSTERS]
    for i in range(n):
        if not (math.isfinite(x[X_TAU_T, i]) and math.isfinite(x[X_TAU_D, i])):
            return NONFINITE_FORCE
    n0 = x[X_N0]
    true_nu4 = x[X_TRUE_NU4]
    for i in range(c):
        true_nu4[i] = x[X_NU, controlled_axis(n, c, i)]
    if six is not None and c == 6:
        controller_model.terms(six, c, nominal, x[X_ATT], true_nu4, n0)
        for i in range(c):
            slope = controller_model.mass_row(six, c, nominal, i, x[X_KN])
            x[X_TAU_L, i] = slope + n0[i] - x[X_TAU_T4, i]
    else:
        dof4.nonlinear_terms(nominal, true_nu4, n0)
        for i in range(c):
            slope = x[X_KN, controlled_axis(n, c, i)]
            x[X_TAU_L, i] = nominal[dof4.MASS + i] * slope + n0[i] - x[X_TAU_T4, i]
    for i in range(c):
        if not math.isfinite(x[X_TAU_L, i]):
            return NONFINITE_FORCE
    for i in range(n):
        x[X_ERROR, i] = ref[k, R_POSE + controlled_index(6, n, i)] - x[X_ETA, i]
    for a in range(3, n):
        x[X_ERROR, a] = wrap(x[X_ERROR, a])
    if not has_estimate:
        for i in range(c):
            x[X_EST, i] = 0.0
    if log_every > 0 and k % log_every == 0:
        log_row(n, m, c, ref, k, series, k // log_every, x, th)
    accumulate(acc, k, n, x[X_ERROR], has_estimate, c, x[X_EST], x[X_TAU_L], m, th[T_U], th[T_SAT])
    return OK


@law(inline="llvm")
def log_row(n, m, c, ref, k, series, r, x, th):
    """Write step ``k``'s logged values into row ``r`` of ``series`` (``layout.SERIES``)."""
    eta, nu = series_column(S_ETA, n, m, c), series_column(S_NU, n, m, c)
    eta_d, eta_d_dot = series_column(S_ETA_D, n, m, c), series_column(S_ETA_D_DOT, n, m, c)
    error, tau_c = series_column(S_ERROR, n, m, c), series_column(S_TAU_C, n, m, c)
    tau_t, tau_d = series_column(S_TAU_T, n, m, c), series_column(S_TAU_D, n, m, c)
    tau_l, tau_hat_l = series_column(S_TAU_L, n, m, c), series_column(S_TAU_HAT_L, n, m, c)
    u_cmd, u = series_column(S_U_CMD, n, m, c), series_column(S_U, n, m, c)
    saturated, u_del = series_column(S_SATURATED, n, m, c), series_column(S_U_DEL, n, m, c)
    eta_meas, nu_meas = series_column(S_ETA_MEAS, n, m, c), series_column(S_NU_MEAS, n, m, c)
    current = series_column(S_CURRENT, n, m, c)
    for i in range(n):
        pose = controlled_index(6, n, i)
        series[r, eta + i] = x[X_ETA, i]
        series[r, nu + i] = x[X_NU, i]
        series[r, eta_d + i] = ref[k, R_POSE + pose]
        series[r, eta_d_dot + i] = ref[k, R_RATE + pose]
        series[r, error + i] = x[X_ERROR, i]
        series[r, tau_c + i] = x[X_TAU_REQ, i]
        series[r, tau_t + i] = x[X_TAU_T, i]
        series[r, tau_d + i] = x[X_TAU_D, i]
    for i in range(c):
        series[r, tau_l + i] = x[X_TAU_L, i]
        series[r, tau_hat_l + i] = x[X_EST, i]
    for j in range(m):
        series[r, u_cmd + j] = th[T_CMD, j]
        series[r, u + j] = th[T_U, j]
        series[r, saturated + j] = 1.0 if th[T_SAT, j] != 0.0 else 0.0
        series[r, u_del + j] = th[T_NOW, j]
    for i in range(n):
        series[r, eta_meas + i] = x[X_ETA_M, i]
        series[r, nu_meas + i] = x[X_NU_M, i]
    for i in range(3):
        series[r, current + i] = x[X_CUR0, i]
