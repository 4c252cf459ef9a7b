"""Array layouts shared by the two drivers: one run's parameters, its workspace, its log.

A run is described by a :class:`RunModel` (read-only arrays: the plant, the allocator, the
disturbances, the limits) and advanced in a :class:`Workspace` (its state and scratch arrays,
allocated once per run). Both are ``NamedTuple`` s of arrays, which numba passes to compiled
code and caches; they are defined here, in an importable module, so that it can.

Every block is declared once, as an ordered list of named fields: a
:class:`~rovtrack._shapes.Block` (the header :data:`INTS`, the floats :data:`SIM`, the
environment row :data:`ENV`, the workspace rows :data:`ROWS` and :data:`THRUSTS`) or, for the
logged row whose columns are sized by the vehicle's DoF ``n`` and thruster count ``m``, a
:class:`~rovtrack._shapes.Sized` (:data:`SERIES`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._jit import law
from .._shapes import Block, Sized
from ..actuators.allocation import PINV_CLIP_TAG
from ..actuators.configuration import dynamics_offset
from ..actuators.dynamics import D_FLAG
from ..control import compiled, pid, sliding
from ..control.sliding import DSMC_TAG, NDO_STDSMC_TAG, STDSMC_TAG
from ..metrics import accumulator_size
from ..ocean import currents, faults, sensors
from ..reference import ROW_WIDTH
from ..vehicle import dof6

#: The paper's controllers (:class:`Markers`: every other kind is a baseline).
SLIDING_TAGS = (DSMC_TAG, STDSMC_TAG, NDO_STDSMC_TAG)

#: Controlled components the paper's controllers see (x, y, z, psi / u, v, w, r); a 6-DoF
#: controller sees all six (the run's ``I_CTRL_DOF``).
CONTROLLED = 4
#: Floats of a sampled reference row (``reference.ROW``): the 6-DoF eta_d, its rate and
#: acceleration.
REF_WIDTH = ROW_WIDTH
#: Largest DoF (the padding of a run's DoF-sized rows).
MAX_DOF = dof6.DOF
#: Stages of the RK4 step (``integrate``; a row of slopes of eta and of nu each).
RK4_STAGES = 4

# -- header of a run (one row of ``PackedBatch.ints``) -------------------------------------------
INTS = Block(
    "I_",
    ("plant", 1),
    ("dof", 1),
    ("ctrl", 1),
    ("alloc", 1),
    ("thrusters", 1),
    ("steps", 1),
    ("dists", 1),
    ("ref", 1),
    ("table", 1),
    ("seed", 1),
    ("ctrl_dof", 1),
)
(
    I_PLANT,
    I_DOF,
    I_CTRL,
    I_ALLOC,
    I_THRUSTERS,
    I_STEPS,
    I_DISTS,
    I_REF,
    I_TABLE,
    I_SEED,
    I_CTRL_DOF,
) = INTS.offsets
N_INTS = INTS.size
#: ``I_SEED`` of a run that draws no random numbers.
NO_SEED = -1
# -- simulation floats of a run: dt (s) and the divergence limits (m/s, rad/s, m) -------------
SIM = Block("F_", ("dt", 1), ("speed", 1), ("rate", 1), ("distance", 1))
F_DT, F_SPEED, F_RATE, F_DISTANCE = SIM.offsets
N_SIM = SIM.size

# -- a run's environment row (``PackedBatch.env``): current, sensors, faults blocks -------------
ENV = Block(
    "ENV_",
    ("current", currents.BLOCK_SIZE),
    ("sensors", sensors.BLOCK_SIZE),
    ("faults", faults.BLOCK_SIZE),
)
ENV_CURRENT, ENV_SENSORS, ENV_FAULTS = ENV.offsets
ENV_SIZE = ENV.size
#: A run's last state and divergence value (``kernel.run_one``'s ``final``): eta, nu, value.
FINAL_SIZE = 2 * MAX_DOF + 1

#: Divergence reasons (``step.divergence_reason``): what left the envelope.
OK, NONFINITE_STATE, SPEED, RATE, DISTANCE, PITCH, NONFINITE_COMMAND, NONFINITE_FORCE = range(8)

# -- a logged row: (name, size per DoF n, per thruster m, per controlled axis c, fixed) ---------
_PER_DOF, _PER_THRUSTER, _PER_CONTROLLED = (1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0)
SERIES = Sized(
    "S_",
    ("n", "m", "c"),
    ("eta", _PER_DOF),
    ("nu", _PER_DOF),
    ("eta_d", _PER_DOF),
    ("eta_d_dot", _PER_DOF),
    ("error", _PER_DOF),
    ("tau_c", _PER_DOF),
    ("tau_T", _PER_DOF),
    ("tau_d", _PER_DOF),
    ("tau_L", _PER_CONTROLLED),
    ("tau_hat_L", _PER_CONTROLLED),
    ("u_cmd", _PER_THRUSTER),
    ("u", _PER_THRUSTER),
    ("saturated", _PER_THRUSTER),
    ("u_del", _PER_THRUSTER),
    ("eta_meas", _PER_DOF),
    ("nu_meas", _PER_DOF),
    ("current", (0, 0, 0, 3)),
)
SERIES_NAMES: tuple[str, ...] = SERIES.names
#: Index of each series in :data:`SERIES` (``series_column``'s first argument).
(
    S_ETA,
    S_NU,
    S_ETA_D,
    S_ETA_D_DOT,
    S_ERROR,
    S_TAU_C,
    S_TAU_T,
    S_TAU_D,
    S_TAU_L,
    S_TAU_HAT_L,
    S_U_CMD,
    S_U,
    S_SATURATED,
    S_U_DEL,
    S_ETA_MEAS,
    S_NU_MEAS,
    S_CURRENT,
) = range(len(SERIES.names))
_START_N, _START_M, _START_C, _START_1 = SERIES.starts
_ROW_END = len(SERIES.names)


@law(inline="ir")
def series_column(i, n, m, c):
    """Where series ``i`` (``S_*``) starts in a logged row of an ``n``-DoF, ``m``-thruster run
    whose controller acts on ``c`` axes (``i = len(SERIES.names)``: the row's width)."""
    return _START_N[i] * n + _START_M[i] * m + _START_C[i] * c + _START_1[i]


def series_columns(n: int, m: int, c: int = CONTROLLED) -> dict[str, slice]:
    """The logged row's columns as ``name -> slice`` (the law's source, run as Python)."""
    o = [int(series_column.py_func(i, n, m, c)) for i in range(_ROW_END + 1)]
    return {name: slice(o[i], o[i + 1]) for i, name in enumerate(SERIES_NAMES)}


def series_width(n: int, m: int, c: int = CONTROLLED) -> int:
    """Floats of one logged row."""
    return int(series_column.py_func(_ROW_END, n, m, c))


class RunModel(NamedTuple):
    """One run's read-only parameters (shapes for a DoF ``n``, ``m`` thrusters, ``q`` forces).

    ints : the header (``I_*``).  sim : dt (s) and the divergence limits (``F_*``).
    plant : the plant's packed model (:mod:`rovtrack.vehicle.dof4` / ``dof6``).
    nominal : the controller's nominal model ``tau_L`` is measured against (docs/spec.md
        §4.1): the 4-DoF block, or the 6-DoF one for a 6-DoF controller.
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


#: Rows of a run's workspace matrix ``x`` (:data:`X_WIDTH` floats each; a DoF-sized vector uses
#: its first n entries), each with one meaning: the state and its controlled components; the
#: forces of the step (the controller's 4-DoF command, the force asked, the applied force and
#: its controlled components, the logged disturbance, ``tau_L``, the estimate ``tau_hat_L``);
#: the error; the attitude of a stage; the RK4 stage's state, disturbance and one
#: disturbance's part; the redistributed allocator's residual; the divergence value; the RK4
#: slopes (4 rows each); the measured state; the current at the step's start and end (NED), the
#: body current and its rate, the force an aware allocation is asked; and the scratch rows of
#: the laws that need one (each its own): the controller's, the plant's, ``record``'s true
#: ``u, v, w, r`` and ``N0`` at them, the sensors' dead reckoning (attitude, pose rate).
ROWS = Block(
    "X_",
    ("eta", 1),
    ("nu", 1),
    ("eta4", 1),
    ("nu4", 1),
    ("tau4", 1),
    ("tau_req", 1),
    ("tau_t", 1),
    ("tau_t4", 1),
    ("tau_d", 1),
    ("tau_l", 1),
    ("est", 1),
    ("error", 1),
    ("att", 1),
    ("plant_scratch", 1),
    ("se", 1),
    ("sn", 1),
    ("td_stage", 1),
    ("part", 1),
    ("tau_r", 1),
    ("info", 1),
    ("ke", RK4_STAGES),
    ("kn", RK4_STAGES),
    ("eta_m", 1),
    ("nu_m", 1),
    ("cur0", 1),
    ("cur1", 1),
    ("nuc", 1),
    ("nuc_dot", 1),
    ("tau_a", 1),
    ("control_scratch", 1),
    ("true_nu4", 1),
    ("n0", 1),
    ("nav_att", 1),
    ("nav_rate", 1),
)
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
    X_PLANT_SCRATCH,
    X_SE,
    X_SN,
    X_TD_STAGE,
    X_PART,
    X_TAU_R,
    X_INFO,
    X_KE,
    X_KN,
    X_ETA_M,
    X_NU_M,
    X_CUR0,
    X_CUR1,
    X_NUC,
    X_NUC_DOT,
    X_TAU_A,
    X_CONTROL_SCRATCH,
    X_TRUE_NU4,
    X_N0,
    X_NAV_ATT,
    X_NAV_RATE,
) = ROWS.offsets
N_X = ROWS.size
#: Floats of the plant's scratch row (``dof6.derivative_in_current``: two 6-vectors).
PLANT_SCRATCH = 2 * MAX_DOF
#: The widest row: the 6-DoF attitude, the plant's and the controllers' scratch.
X_WIDTH = max(dof6.ATT_SIZE, PLANT_SCRATCH, sliding.SCRATCH, pid.SCRATCH, MAX_DOF)
#: Rows of a run's thruster matrix ``th`` (m floats each; flags as 0/1): the thrusts a
#: controller commands directly, the allocation's command, the saturated thrusts and their
#: flags, the redistributed allocator's free thrusters, the thruster dynamics' state,
#: ``T_FORCE`` the delivered thrust's mean over the step (what the plant feels), ``T_NOW``
#: its value at the step's start (what is logged as ``u_del``).
THRUSTS = Block(
    "T_",
    ("direct", 1),
    ("cmd", 1),
    ("u", 1),
    ("sat", 1),
    ("free", 1),
    ("state", 1),
    ("force", 1),
    ("now", 1),
)
T_DIRECT, T_CMD, T_U, T_SAT, T_FREE, T_STATE, T_FORCE, T_NOW = THRUSTS.offsets
N_T = THRUSTS.size


class Workspace(NamedTuple):
    """Runs' mutable state and scratch (allocated by :func:`workspace`), one leading row per run.

    x : (R, N_X, X_WIDTH) the vectors of the step, rows ``X_*``; th : (R, N_T, m) the thrusts,
    rows ``T_*``; memo : (R, q, MEMO_SIZE) the sinusoids' memos; acc : (R, ·) the metric
    accumulators; state : (R, Z) the controllers' states; nav : (R, Q, sensors.RING_WIDTH) the
    sensors' samples in flight and the estimates when they were taken (``sensors.measure``).
    """

    x: np.ndarray
    th: np.ndarray
    memo: np.ndarray
    acc: np.ndarray
    state: np.ndarray
    nav: np.ndarray


class PackedBatch(NamedTuple):
    """Runs as the kernel's inputs: one leading row per run (``r``), padded to the largest.

    ints (R, N_INTS); sim (R, N_SIM); plant (R, P); nominal (R, dof4.SIZE); alloc (R, A);
    table (T,); dist_kinds (R, Q, 2); dist (R, Q, BLOCK_SIZE); init (R, 2 n of the largest run):
    eta0 then nu0 (n each);
    control (R, C) and state (R, Z): the controllers' parameters and initial state;
    ref (NR, steps_max, REF_WIDTH): the sampled references (a run's is ``ref[ints[r, I_REF]]``);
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
        np.zeros((runs, accumulator_size(m))),
        packed.state.copy(),
        np.zeros((runs, ring, sensors.RING_WIDTH)),
    )


class Markers(NamedTuple):
    """What the laws of one launch of the kernel may need; each field None or True.

    A None field is a promise that no run of the launch uses the feature: numba then drops
    its laws from the compiled code (a branch on an argument that is None is pruned before
    typing; :mod:`rovtrack.sim.step`), so a launch compiles only what its runs use. A True
    field only allows the feature; each run's tags and blocks still choose.

    six : a 6-DoF plant.  ocean : a current, navigation sensors, thruster faults or thruster
    dynamics.  baselines : a built-in controller other than the paper's sliding modes (the
    PID baselines, open loop).  redistributing : the redistributed allocator.  plugins : not
    a flag but, when a run has a compiled plugin controller, the registered plugins' laws
    (``control.compiled.launch_laws``).
    """

    six: bool | None
    ocean: bool | None
    baselines: bool | None
    redistributing: bool | None
    plugins: tuple | None = None


def _has_dynamics(packed: PackedBatch, r: int) -> bool:
    """Whether run ``r`` has thruster dynamics (the flag of its dynamics block)."""
    m, n = int(packed.ints[r, I_THRUSTERS]), int(packed.ints[r, I_DOF])
    return packed.alloc[r, dynamics_offset.py_func(m, n) + D_FLAG] != 0.0


def markers(packed: PackedBatch) -> Markers:
    """The :class:`Markers` of a launch of ``packed``'s runs."""
    ints, env = packed.ints, packed.env
    ocean = (
        np.any(env[:, ENV_CURRENT + currents.C_KIND] != currents.NONE_TAG)
        or np.any(env[:, ENV_SENSORS + sensors.S_ON] != 0.0)
        or np.any(env[:, ENV_FAULTS + faults.F_COUNT] > 0.0)
        or any(_has_dynamics(packed, r) for r in range(ints.shape[0]))
    )
    found = (
        np.any(ints[:, I_PLANT] == dof6.TAG),
        ocean,
        np.any(~np.isin(ints[:, I_CTRL], (*SLIDING_TAGS, compiled.PLUGIN_TAG))),
        np.any(ints[:, I_ALLOC] != PINV_CLIP_TAG),
    )
    plugins = compiled.launch_laws() if np.any(ints[:, I_CTRL] == compiled.PLUGIN_TAG) else None
    return Markers(*(True if f else None for f in found), plugins)
