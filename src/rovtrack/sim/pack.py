"""Closed loops into the arrays of :class:`~rovtrack.sim.layout.PackedBatch`.

Each component packs itself (``TAG`` and a block: ``plant.pack()``, ``allocator.block``,
``disturbance.pack(dof)``, ``controller.params``); this module only stacks the blocks, pads
them to the batch's largest and samples the references. A component without a ``TAG`` is not
a built-in kind: a user's Python controller runs on the Python loop only
(:class:`UnsupportedByCompiledEngine` here), and a disturbance or allocator must be one of the
built-in kinds on either engine.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..errors import RovtrackError
from ..ocean import currents, sensors
from ..ocean.disturbance import BLOCK_SIZE, BODY_FRAME, INERTIAL_FRAME, SumOfDisturbances
from ..reference import sample
from .layout import (
    ENV_CURRENT,
    ENV_FAULTS,
    ENV_SENSORS,
    ENV_SIZE,
    I_ALLOC,
    I_CTRL,
    I_DISTS,
    I_DOF,
    I_PLANT,
    I_REF,
    I_SEED,
    I_STEPS,
    I_TABLE,
    I_THRUSTERS,
    N_INTS,
    N_SIM,
    NO_SEED,
    PackedBatch,
    RunModel,
)

#: Tag of a controller the kernel cannot run (a Python object; the Python loop runs it).
PYTHON_CONTROLLER = -1


class UnsupportedByCompiledEngine(RovtrackError, TypeError):
    """A closed loop uses a component the compiled engine cannot run."""

    def __init__(self, what: str, obj: object) -> None:
        self.what = what
        self.obj = obj
        super().__init__(
            f"the compiled engine cannot run this closed loop: its {what} is a "
            f"{type(obj).__module__}.{type(obj).__qualname__}, a Python object with no "
            "compiled law; use the plain-Python engine (--engine python, engine='python')"
        )


class UnsupportedComponent(RovtrackError, TypeError):
    """A closed loop holds a component that is not one of the built-in kinds."""


def component_tag(obj, default: int = -1) -> int:
    """The law tag of a built-in component: its class's own ``TAG``, so matched by exact type.

    A subclass may override what the law computes (``allocate``, ``__call__``, ``command``);
    unless it declares a ``TAG`` itself it is not the built-in kind (``docs/engine.md``).
    """
    return vars(type(obj)).get("TAG", default)


def disturbance_parts(disturbance) -> tuple:
    """The built-in disturbances a loop's disturbance sums (an error for anything else)."""
    parts = disturbance.parts if type(disturbance) is SumOfDisturbances else (disturbance,)
    for part in parts:
        if component_tag(part) < 0:
            raise UnsupportedComponent(
                f"disturbance {type(part).__qualname__} is not a built-in kind (both engines "
                "evaluate disturbances inside every RK4 stage); use the kinds of "
                "rovtrack.scenario.schema.DISTURBANCES"
            )
    return parts


def _reference_key(trajectory, steps: int, dt: float) -> tuple:
    """Runs whose references are equal share one sampled array (built-ins compare by block)."""
    block = getattr(trajectory, "block", None)
    if block is not None and component_tag(trajectory) >= 0:
        return (type(trajectory).TAG, block.tobytes(), steps, dt)
    return (id(trajectory), steps, dt)


def _check_allocator(allocator) -> None:
    if component_tag(allocator) < 0:
        raise UnsupportedComponent(
            f"allocator {type(allocator).__qualname__} is not a built-in kind; use the kinds "
            "of rovtrack.actuators.allocation.ALLOCATORS"
        )


def _state_vector(values, dof: int, name: str) -> np.ndarray:
    v = np.asarray(values, dtype=float)
    if v.shape != (dof,):
        raise RovtrackError(f"{name} has {v.size} entries; this {dof}-DoF vehicle needs {dof}")
    return v


def run_model(packed: PackedBatch, r: int) -> RunModel:
    """Run ``r`` of a packed batch as a :class:`RunModel` (views, no copies)."""
    q = max(int(packed.ints[r, I_DISTS]), 1)
    n = int(packed.ints[r, I_DOF])
    return RunModel(
        packed.ints[r],
        packed.sim[r],
        packed.plant[r],
        packed.nominal[r],
        packed.alloc[r],
        packed.table[packed.ints[r, I_TABLE] :],
        packed.dist_kinds[r, :q],
        packed.dist[r, :q],
        packed.init[r, :n],
        packed.init[r, n : 2 * n],
        packed.env[r],
    )


def pack(loops: Sequence, python_controllers: bool = False) -> PackedBatch:
    """Pack closed loops (one run each) for :mod:`rovtrack.sim.kernel` or the Python loop.

    Parameters
    ----------
    loops : :class:`~rovtrack.sim.loop.ClosedLoop` s, any mix of vehicles and components.
    python_controllers : accept controllers without a compiled law (tag
        :data:`PYTHON_CONTROLLER`; for the Python loop, which calls them itself).

    Raises
    ------
    UnsupportedByCompiledEngine
        A controller has no compiled law and ``python_controllers`` is False.
    UnsupportedComponent
        A disturbance or allocator is not a built-in kind.
    """
    loops = list(loops)
    runs = len(loops)
    ints = np.zeros((runs, N_INTS), dtype=np.int64)
    sim = np.zeros((runs, N_SIM))
    plants, nominals, allocs, controls, states, dists, kinds, inits = [], [], [], [], [], [], [], []
    env = np.zeros((runs, ENV_SIZE))
    keep: list = []
    refs: dict[tuple, int] = {}
    ref_list: list[np.ndarray] = []
    tables: dict[int, int] = {}
    table_list: list[np.ndarray] = []
    table_size = 0
    for r, loop in enumerate(loops):
        plant = loop.plant
        dof = plant.dof
        ctrl = loop.controller
        tag = component_tag(ctrl, PYTHON_CONTROLLER)
        if tag < 0 and not python_controllers:
            raise UnsupportedByCompiledEngine("controller", ctrl)
        allocator = loop.allocator
        _check_allocator(allocator)
        if allocator.config.dof != dof:
            raise RovtrackError(
                f"the allocator's B_T has {allocator.config.dof} rows; the plant has {dof} DoF"
            )
        parts = disturbance_parts(loop.disturbance)
        key = _reference_key(loop.trajectory, loop.steps, loop.dt)
        if key not in refs:
            refs[key] = len(ref_list)
            ref_list.append(sample(loop.trajectory, loop.steps, loop.dt))

        def table_of(alloc) -> int:
            nonlocal table_size
            if alloc.table.size <= 1:
                return 0
            if id(alloc) not in tables:
                tables[id(alloc)] = table_size
                table_list.append(alloc.table)
                table_size += alloc.table.size
            return tables[id(alloc)]

        table_offset = table_of(allocator)
        ints[r, I_PLANT] = plant.law.TAG
        ints[r, I_DOF] = dof
        ints[r, I_CTRL] = tag
        ints[r, I_ALLOC] = allocator.TAG
        ints[r, I_THRUSTERS] = allocator.config.count
        ints[r, I_STEPS] = loop.steps
        ints[r, I_DISTS] = len(parts)
        ints[r, I_REF] = refs[key]
        ints[r, I_TABLE] = table_offset
        ints[r, I_SEED] = _seed(loop)
        lim = loop.limits
        sim[r] = (loop.dt, lim.speed, lim.yaw_rate, lim.distance)
        plants.append(plant.plant_block())
        nominals.append(loop.nominal.pack())
        dynamics = loop.actuators.pack() if loop.actuators is not None else np.zeros(1)
        alloc_row = [allocator.block, dynamics]
        env[r, ENV_CURRENT:ENV_SENSORS] = _current_block(loop)
        env[r, ENV_SENSORS:ENV_FAULTS] = (
            loop.sensors.pack(dof, loop.dt) if loop.sensors is not None else sensors.no_sensors()
        )
        if loop.faults is not None:
            epochs = []
            if loop.faults.aware:
                offset = allocator.block.size + dynamics.size
                for step in loop.faults.epochs(loop.dt):
                    aware = _aware_allocator(allocator, loop.faults, step, loop.dt)
                    keep.append(aware)  # its id keys the table while packing
                    alloc_row.append(aware.block)
                    _, stuck = loop.faults.matrix_at(allocator.config.matrix, step, loop.dt)
                    epochs.append((step, offset, table_of(aware) - table_offset, stuck))
                    offset += aware.block.size
            env[r, ENV_FAULTS:] = loop.faults.pack_block(loop.dt, epochs)
            _check_faults(loop.faults, allocator.config.count)
        allocs.append(np.concatenate(alloc_row))
        controls.append(getattr(ctrl, "params", None) if tag >= 0 else None)
        states.append(getattr(ctrl, "state", None) if tag >= 0 else None)
        dists.append([p.pack(dof) for p in parts])
        kinds.append(
            [(p.TAG, INERTIAL_FRAME if p.frame == "inertial" else BODY_FRAME) for p in parts]
        )
        inits.append(
            np.concatenate(
                [
                    _state_vector(loop.eta0, dof, "[initial] eta"),
                    _state_vector(loop.nu0, dof, "[initial] nu"),
                ]
            )
        )
    q = max([len(d) for d in dists] + [1])
    dist = np.zeros((runs, q, BLOCK_SIZE))
    dist_kinds = np.zeros((runs, q, 2), dtype=np.int64)
    for r in range(runs):
        for i, block in enumerate(dists[r]):
            dist[r, i] = block
            dist_kinds[r, i] = kinds[r][i]
    steps_max = max([ref.shape[0] for ref in ref_list] + [1])
    ref = np.zeros((max(len(ref_list), 1), steps_max, 8))
    for i, sampled in enumerate(ref_list):
        ref[i, : sampled.shape[0]] = sampled
    table = np.concatenate(table_list) if table_list else np.zeros(1)
    return PackedBatch(
        ints,
        sim,
        _stack(plants),
        _stack(nominals),
        _stack(allocs),
        table,
        dist_kinds,
        dist,
        _stack(inits),
        _stack(controls),
        _stack(states),
        ref,
        env,
    )


def _seed(loop) -> int:
    """The run's noise seed in the header, or ``NO_SEED`` when it draws nothing."""
    if not getattr(loop, "draws_random", False):
        return NO_SEED
    seed = int(loop.noise_seed)
    if not 0 <= seed < 2**32:
        raise RovtrackError(f"noise seed {seed} is outside [0, 2**32)")
    return seed


def _current_block(loop) -> np.ndarray:
    if loop.current is None:
        return currents.no_current()
    if loop.plant.dof == 4 and loop.plant.added_mass is None:
        raise RovtrackError(
            "a current needs the plant's added masses (VehicleModel.added_mass) to split "
            "M_RB from M_A"
        )
    return loop.current.pack()


def _check_faults(fault_set, count: int) -> None:
    for f in fault_set.faults:
        if not 0 <= f.thruster < count:
            raise RovtrackError(f"fault on thruster {f.thruster + 1}: the vehicle has {count}")


def _aware_allocator(allocator, fault_set, step: int, dt: float):
    """The run's allocator kind on the ``B_T`` an aware allocation uses from ``step`` on."""
    from dataclasses import replace

    from ..actuators.configuration import pack_block

    matrix, _ = fault_set.matrix_at(allocator.config.matrix, step, dt)
    aware = type(allocator)(replace(allocator.config, matrix=matrix))
    # a removed thruster is asked for exactly nothing (pinv leaves ~1e-13 in its row)
    removed = fault_set.removed(step, dt)
    pinv = aware.config.pseudo_inverse()
    pinv[removed] = 0.0
    aware.block = pack_block(pinv, matrix, aware.config.lower, aware.config.upper)
    if aware.table.size > 1:
        table = aware.table.reshape(-1, matrix.shape[1], matrix.shape[0]).copy()
        table[:, removed] = 0.0
        aware.table = table.ravel()
    return aware


def _stack(blocks: list) -> np.ndarray:
    """Rows padded with zeros to the longest block (None: an empty row)."""
    width = max([0 if b is None else np.size(b) for b in blocks] + [1])
    out = np.zeros((len(blocks), width))
    for r, block in enumerate(blocks):
        if block is not None:
            out[r, : np.size(block)] = np.ravel(block)
    return out
