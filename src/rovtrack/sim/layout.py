"""Array layouts shared by the two drivers: one run's parameters, its workspace, its log.

A run is described by a :class:`RunModel` (read-only arrays: the plant, the allocator, the
disturbances, the limits) and advanced in a :class:`Workspace` (its state and scratch arrays,
allocated once per run). Both are ``NamedTuple`` s of arrays, which numba passes to compiled
code and caches; they are defined here, in an importable module, so that it can.

The logged series of a step are one row of floats, columns given by :func:`series_offsets`
(sized by the vehicle's DoF ``n`` and thruster count ``m``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._jit import law
from ..actuators.allocation import PINV_CLIP_TAG
from ..actuators.configuration import dynamics_offset
from ..control.sliding import DSMC_TAG, NDO_STDSMC_TAG, STDSMC_TAG
from ..metrics import A_THRUSTERS
from ..ocean import currents, faults, sensors
from ..vehicle import dof6

#: The paper's controllers (:class:`Markers`: every other kind is a baseline).
SLIDING_TAGS = (DSMC_TAG, STDSMC_TAG, NDO_STDSMC_TAG)

# -- header of a run (one row of ``PackedRuns.ints``) --------------------------------------------
I_PLANT, I_DOF, I_CTRL, I_ALLOC, I_THRUSTERS, I_STEPS, I_DISTS, I_REF, I_TABLE, I_SEED = range(10)
N_INTS = 10
#: ``I_SEED`` of a run that draws no random numbers.
NO_SEED = -1
# -- simulation floats of a run -------------------------------------------------------------------
F_DT, F_SPEED, F_RATE, F_DISTANCE = range(4)
N_SIM = 4

# -- a run's environment row (``PackedBatch.env``): current, sensors, faults blocks -------------
ENV_CURRENT = 0
ENV_SENSORS = ENV_CURRENT + currents.BLOCK_SIZE
ENV_FAULTS = ENV_SENSORS + sensors.BLOCK_SIZE
ENV_SIZE = ENV_FAULTS + faults.BLOCK_SIZE

#: Divergence reasons (``step.divergence_reason``): what left the envelope.
OK, NONFINITE_STATE, SPEED, RATE, DISTANCE, PITCH, NONFINITE_COMMAND, NONFINITE_FORCE = range(8)


@law
def series_offsets(n, m):
    """Columns of a logged row: eta, nu, eta_d, eta_d_dot, error, tau_c, tau_T, tau_d (n each),
    tau_L, tau_hat_L (4 each), u_cmd, u, saturated, u_del (m each), eta_meas, nu_meas (n each),
    current (3); and the row width."""
    tau_l = 8 * n
    u_cmd = tau_l + 8
    meas = u_cmd + 4 * m
    return (
        0,
        n,
        2 * n,
        3 * n,
        4 * n,
        5 * n,
        6 * n,
        7 * n,
        tau_l,
        tau_l + 4,
        u_cmd,
        u_cmd + m,
        u_cmd + 2 * m,
        u_cmd + 3 * m,
        meas,
        meas + n,
        meas + 2 * n,
        meas + 2 * n + 3,
    )


SERIES_NAMES: tuple[str, ...] = (
    "eta",
    "nu",
    "eta_d",
    "eta_d_dot",
    "error",
    "tau_c",
    "tau_T",
    "tau_d",
    "tau_L",
    "tau_hat_L",
    "u_cmd",
    "u",
    "saturated",
    "u_del",
    "eta_meas",
    "nu_meas",
    "current",
)


def series_columns(n: int, m: int) -> dict[str, slice]:
    """:func:`series_offsets` as ``name -> slice`` of a row."""
    o = series_offsets.py_func(n, m)  # the law's source, run as Python: nothing to compile
    return {name: slice(o[i], o[i + 1]) for i, name in enumerate(SERIES_NAMES)}


def series_width(n: int, m: int) -> int:
    """Floats of one logged row."""
    return series_offsets.py_func(n, m)[-1]


class RunModel(NamedTuple):
    """One run's read-only parameters (shapes for a DoF ``n``, ``m`` thrusters, ``q`` forces).

    ints : the header (``I_*``).  sim : dt (s) and the divergence limits (``F_*``).
    plant : the plant's packed model (:mod:`rovtrack.vehicle.dof4` / ``dof6``).
    nominal : the 4-DoF model ``tau_L`` is measured against (docs/spec.md §4.1).
    alloc : the allocator's block (:func:`rovtrack.actuators.configuration.pack_block`); table : the
        redistributed allocator's reduced pseudo-inverses (the whole batch's).
    dist_kinds : (q, 2) kind and frame tags; dist : (q, BLOCK_SIZE) their parameters.
    eta0, nu0 : initial state (n each).
    env : the current, sensors and faults blocks (``ENV_*`` offsets).
    """

    ints: np.ndarray
    sim: np.ndarray
    plant: np.ndarray
    nominal: np.ndarray
    alloc: np.ndarray
    table: np.ndarray
    dist_kinds: np.ndarray
    dist: np.ndarray
    eta0: np.ndarray
    nu0: np.ndarray
    env: np.ndarray


#: Rows of a run's workspace matrix ``x`` (:data:`X_WIDTH` floats each; a DoF-sized vector
#: uses its first n entries): the state, its controlled components, the forces of the step,
#: the error, scratch space, the RK4 stage and the slopes.
(
    X_ETA,
    X_NU,
    X_ETA4,
    X_NU4,
    X_TAU4,
    X_TAU_REQ,
    X_TAU_T,
    X_TAU_T4,
    X_TAU_D,
    X_TAU_L,
    X_EST,
    X_ERROR,
    X_ATT,
    X_SCRATCH,
    X_SE,
    X_SN,
    X_TD_STAGE,
    X_PART,
    X_TAU_R,
    X_INFO,
) = range(20)
X_KE = 20  # 4 rows: RK4 slopes of eta
X_KN = 24  # 4 rows: RK4 slopes of nu
#: The measured state (``sensors``), the current at the step's start and end (NED), the body
#: current and its rate (``currents.body_current``), the force an aware allocation is asked.
X_ETA_M, X_NU_M, X_CUR0, X_CUR1, X_NUC, X_NUC_DOT, X_TAU_A = range(28, 35)
N_X = 35
X_WIDTH = 13  # the widest row: the 6-DoF attitude scratch (dof6.ATT_SIZE)
#: Rows of a run's thruster matrix ``th`` (m floats each; flags as 0/1): ``T_FORCE`` the
#: delivered thrust's mean over the step (what the plant feels), ``T_NOW`` its value at the
#: step's start (what is logged as ``u_del``), ``T_STATE`` the dynamics' state.
T_DIRECT, T_CMD, T_U, T_SAT, T_FREE, T_STATE, T_FORCE, T_NOW = range(8)
N_T = 8


class Workspace(NamedTuple):
    """Runs' mutable state and scratch (allocated by :func:`workspace`), one leading row per run.

    x : (R, N_X, X_WIDTH) the vectors of the step, rows ``X_*``; th : (R, N_T, m) the thrusts,
    rows ``T_*``; memo : (R, q, MEMO_SIZE) the sinusoids' memos; acc : (R, ·) the metric
    accumulators; state : (R, Z) the controllers' states; nav : (R, Q, 24) the sensors' samples
    in flight and the estimates when they were taken (``sensors.measure``).
    """

    x: np.ndarray
    th: np.ndarray
    memo: np.ndarray
    acc: np.ndarray
    state: np.ndarray
    nav: np.ndarray


class PackedBatch(NamedTuple):
    """Runs as the kernel's inputs: one leading row per run (``r``), padded to the largest.

    ints (R, N_INTS); sim (R, N_SIM); plant (R, P); nominal (R, 16); alloc (R, A); table (T,);
    dist_kinds (R, Q, 2); dist (R, Q, BLOCK_SIZE); init (R, 12): eta0 then nu0 (n each);
    control (R, C) and state (R, Z): the controllers' parameters and initial state;
    ref (NR, steps_max, 8): the sampled references (a run's is ``ref[ints[r, I_REF]]``);
    env (R, ENV_SIZE): the current, sensors and faults blocks.
    """

    ints: np.ndarray
    sim: np.ndarray
    plant: np.ndarray
    nominal: np.ndarray
    alloc: np.ndarray
    table: np.ndarray
    dist_kinds: np.ndarray
    dist: np.ndarray
    init: np.ndarray
    control: np.ndarray
    state: np.ndarray
    ref: np.ndarray
    env: np.ndarray


def workspace(packed: PackedBatch, memo_size: int) -> Workspace:
    """Fresh workspaces for the runs of ``packed`` (sized by its largest run); allocated here
    because the laws cannot allocate (``_jit.law``). The controllers start from
    ``packed.state``."""
    runs = packed.ints.shape[0]
    m = int(packed.ints[:, I_THRUSTERS].max(initial=1))
    q = packed.dist.shape[1]
    ring = max([sensors.ring_size(row[ENV_SENSORS:ENV_FAULTS]) for row in packed.env] + [1])
    return Workspace(
        np.zeros((runs, N_X, X_WIDTH)),
        np.zeros((runs, N_T, m)),
        np.full((runs, q, memo_size), np.nan),
        np.zeros((runs, A_THRUSTERS + 3 * m)),
        packed.state.copy(),
        np.zeros((runs, ring, 2 * sensors.SLOTS)),
    )


class Markers(NamedTuple):
    """What the laws of one launch of the kernel may need; each field None or True.

    A None field is a promise that no run of the launch uses the feature: numba then drops
    its laws from the compiled code (a branch on an argument that is None is pruned before
    typing; :mod:`rovtrack.sim.step`), so a launch compiles only what its runs use. A True
    field only allows the feature; each run's tags and blocks still choose.

    six : a 6-DoF plant.  ocean : a current, navigation sensors, thruster faults or thruster
    dynamics.  baselines : a controller other than the paper's sliding modes (the PID
    baselines, open loop).  redistributing : the redistributed allocator.
    """

    six: bool | None
    ocean: bool | None
    baselines: bool | None
    redistributing: bool | None


def markers(packed: PackedBatch) -> Markers:
    """The :class:`Markers` of a launch of ``packed``'s runs."""
    ints, env, alloc = packed.ints, packed.env, packed.alloc
    ocean = (
        np.any(env[:, ENV_CURRENT + currents.C_KIND] != currents.NONE_TAG)
        or np.any(env[:, ENV_SENSORS + sensors.S_ON] != 0.0)
        or np.any(env[:, ENV_FAULTS + faults.F_COUNT] > 0.0)
        or any(
            alloc[r, dynamics_offset.py_func(int(ints[r, I_THRUSTERS]), int(ints[r, I_DOF]))] != 0.0
            for r in range(ints.shape[0])
        )
    )
    found = (
        np.any(ints[:, I_PLANT] == dof6.TAG),
        ocean,
        np.any(~np.isin(ints[:, I_CTRL], SLIDING_TAGS)),
        np.any(ints[:, I_ALLOC] != PINV_CLIP_TAG),
    )
    return Markers(*(True if f else None for f in found))
