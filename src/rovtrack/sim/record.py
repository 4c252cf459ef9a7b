"""What a step records (docs/spec.md §5): ``tau_L``, the error, the log row, the metrics."""

from __future__ import annotations

import math

from .._jit import law
from ..kinematics import wrap
from ..metrics import accumulate
from ..vehicle import dof4
from .axes import controlled_axis
from .layout import (
    CONTROLLED,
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
def record(k, has_estimate, log_every, ref, series, ints, nominal, x, th, acc):
    """The records of step ``k``: ``tau_L``, the error, the log row, the metric accumulators;
    ``OK``, or ``NONFINITE_FORCE`` when the applied force, the disturbance or ``tau_L`` is not
    finite (nothing of the step is recorded then).

    ``tau_L = M0 nu_dot + N0(nu) - tau_T`` over the controlled axes (``nu_dot`` from stage 1,
    ``nu`` the true state, not what the controller measured); the error ``eta_d - eta`` with
    roll and pitch references 0 and angles wrapped; row ``k // log_every`` of ``series`` is
    written when ``log_every > 0`` divides ``k``.
    """
    n = ints[I_DOF]
    m = ints[I_THRUSTERS]
    for i in range(n):
        if not (math.isfinite(x[X_TAU_T, i]) and math.isfinite(x[X_TAU_D, i])):
            return NONFINITE_FORCE
    n0 = x[X_N0]
    true_nu4 = x[X_TRUE_NU4]
    for i in range(CONTROLLED):
        true_nu4[i] = x[X_NU, controlled_axis(n, i)]
    dof4.nonlinear_terms(nominal, true_nu4, n0)
    for i in range(CONTROLLED):
        slope = x[X_KN, controlled_axis(n, i)]
        x[X_TAU_L, i] = nominal[dof4.MASS + i] * slope + n0[i] - x[X_TAU_T4, i]
        if not math.isfinite(x[X_TAU_L, i]):
            return NONFINITE_FORCE
    for i in range(n):
        x[X_ERROR, i] = 0.0 - x[X_ETA, i]
    for i in range(CONTROLLED):
        a = controlled_axis(n, i)
        x[X_ERROR, a] = ref[k, i] - x[X_ETA, a]
    for a in range(3, n):
        x[X_ERROR, a] = wrap(x[X_ERROR, a])
    if not has_estimate:
        for i in range(CONTROLLED):
            x[X_EST, i] = 0.0
    if log_every > 0 and k % log_every == 0:
        log_row(n, m, ref, k, series, k // log_every, x, th)
    accumulate(acc, k, n, x[X_ERROR], has_estimate, x[X_EST], x[X_TAU_L], m, th[T_U], th[T_SAT])
    return OK


@law(inline="llvm")
def log_row(n, m, ref, k, series, r, x, th):
    """Write step ``k``'s logged values into row ``r`` of ``series`` (``layout.SERIES``)."""
    eta, nu = series_column(S_ETA, n, m), series_column(S_NU, n, m)
    eta_d, eta_d_dot = series_column(S_ETA_D, n, m), series_column(S_ETA_D_DOT, n, m)
    error, tau_c = series_column(S_ERROR, n, m), series_column(S_TAU_C, n, m)
    tau_t, tau_d = series_column(S_TAU_T, n, m), series_column(S_TAU_D, n, m)
    tau_l, tau_hat_l = series_column(S_TAU_L, n, m), series_column(S_TAU_HAT_L, n, m)
    u_cmd, u = series_column(S_U_CMD, n, m), series_column(S_U, n, m)
    saturated, u_del = series_column(S_SATURATED, n, m), series_column(S_U_DEL, n, m)
    eta_meas, nu_meas = series_column(S_ETA_MEAS, n, m), series_column(S_NU_MEAS, n, m)
    current = series_column(S_CURRENT, n, m)
    for i in range(n):
        series[r, eta + i] = x[X_ETA, i]
        series[r, nu + i] = x[X_NU, i]
        series[r, eta_d + i] = 0.0
        series[r, eta_d_dot + i] = 0.0
        series[r, error + i] = x[X_ERROR, i]
        series[r, tau_c + i] = x[X_TAU_REQ, i]
        series[r, tau_t + i] = x[X_TAU_T, i]
        series[r, tau_d + i] = x[X_TAU_D, i]
    for i in range(CONTROLLED):
        a = controlled_axis(n, i)
        series[r, eta_d + a] = ref[k, i]
        series[r, eta_d_dot + a] = ref[k, CONTROLLED + i]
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
