"""Per-run parameters of a Monte Carlo campaign, a pure function of ``(seed, index)``.

Run ``i`` of a campaign with seed ``S`` draws from ``numpy.random.SeedSequence(S).spawn(n)[i]``
(written ``SeedSequence(S, spawn_key=(i,))``, which does not depend on ``n``), so any run can be
re-drawn alone. That child is split once more into independent streams, one per aspect
(:data:`STREAMS`), so that switching on, say, disturbance randomization does not change the
coefficients drawn for the same run.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..axes import AXES, AXES_6DOF
from ..scenario import Scenario
from ..scenario.schema import ConstantDisturbance, InitialSection, SinusoidDisturbance
from ..sim.loop import ClosedLoop
from ..vehicle.params import HYDRODYNAMIC_COEFFICIENTS

#: Stream number of each randomized aspect inside a run's ``SeedSequence``.
STREAMS: dict[str, int] = {
    "coefficients": 0,
    "disturbance": 1,
    "initial": 2,
    "current": 3,
    "sensors": 4,
    "faults": 5,
    "actuators": 6,
    "noise": 7,
}

#: Names of the body-velocity components, in ``nu`` order (4 and 6 DoF).
NU_NAMES: tuple[str, ...] = ("u", "v", "w", "r")
NU_NAMES_6DOF: tuple[str, ...] = ("u", "v", "w", "p", "q", "r")


def _pose_names(n: int) -> tuple[str, ...]:
    return AXES_6DOF if n == 6 else AXES


def _velocity_names(n: int) -> tuple[str, ...]:
    return NU_NAMES_6DOF if n == 6 else NU_NAMES


@dataclass(frozen=True)
class RunParameters:
    """What varies from run to run: the plant, the disturbances and the initial state.

    Attributes
    ----------
    index : run number inside the campaign (``-1`` for the scenario's own single run).
    seed : campaign seed (``None`` for the single run).
    delta : relative perturbation of the vehicle's coefficients (``params.coefficients``: the
        12 of :data:`HYDRODYNAMIC_COEFFICIENTS` on 4 DoF, 18 on 6 DoF).
    disturbance_scale : per disturbance of the file, amplitude factors per axis (1 = unchanged).
    disturbance_phase : per disturbance, phase offsets per axis, rad (0 = unchanged).
    eta0, nu0 : initial pose (m, rad) and body velocity (m/s, rad/s), one entry per DoF.
    coefficients : the names of ``delta``'s entries.
    ocean : the drawn ocean effects (``[uncertainty.current]``, ``.sensors``, ``.fault``,
        ``.actuators``) and the run's noise seed, by column name (``current_speed``,
        ``current_direction_deg``, ``sensor_noise_scale``, ``fault{j}_time``,
        ``time_constant``, ``noise_seed``); empty when nothing is drawn.
    """

    index: int
    seed: int | None
    delta: np.ndarray
    disturbance_scale: tuple[np.ndarray, ...]
    disturbance_phase: tuple[np.ndarray, ...]
    eta0: np.ndarray
    nu0: np.ndarray
    coefficients: tuple[str, ...] = HYDRODYNAMIC_COEFFICIENTS
    ocean: tuple[tuple[str, float], ...] = ()

    def columns(self) -> dict[str, float]:
        """The parameters as flat columns (``delta_Xud``, ``dist0_scale_x``, ``eta0_x``, ...)."""
        row: dict[str, float] = {
            f"delta_{name}": float(d) for name, d in zip(self.coefficients, self.delta, strict=True)
        }
        for j, (scale, phase) in enumerate(
            zip(self.disturbance_scale, self.disturbance_phase, strict=True)
        ):
            names = _pose_names(len(scale))
            row.update({f"dist{j}_scale_{a}": float(v) for a, v in zip(names, scale, strict=True)})
            row.update({f"dist{j}_phase_{a}": float(v) for a, v in zip(names, phase, strict=True)})
        pose, velocity = _pose_names(len(self.eta0)), _velocity_names(len(self.nu0))
        row.update({f"eta0_{a}": float(v) for a, v in zip(pose, self.eta0, strict=True)})
        row.update({f"nu0_{a}": float(v) for a, v in zip(velocity, self.nu0, strict=True)})
        row.update({name: float(v) for name, v in self.ocean})
        return row

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready description (used in ``run.json`` of ``rovtrack run --mc-index``)."""
        return {"index": self.index, "seed": self.seed, **self.columns()}


def run_seed_sequence(seed: int, index: int) -> np.random.SeedSequence:
    """``SeedSequence(seed).spawn(n)[index]`` for any ``n > index``."""
    if seed < 0 or index < 0:
        raise ValueError(f"seed and index must be >= 0, got seed={seed}, index={index}")
    return np.random.SeedSequence(seed, spawn_key=(index,))


def _streams(seed: int, index: int) -> dict[str, np.random.SeedSequence]:
    children = run_seed_sequence(seed, index).spawn(len(STREAMS))
    return {aspect: children[i] for aspect, i in STREAMS.items()}


def _randomizable(spec) -> bool:
    return isinstance(spec, (SinusoidDisturbance, ConstantDisturbance))


def _axes_of(spec) -> int:
    """Entries of a disturbance's vectors (4: [X, Y, Z, N]; 6: [X, Y, Z, K, M, N])."""
    values = getattr(spec, "amplitude", None) or getattr(spec, "value", None)
    return len(values) if values is not None else 4


def nominal_run(scenario: Scenario) -> RunParameters:
    """The scenario's own single run: ``[uncertainty] delta`` on every coefficient, the file's
    disturbances and initial state."""
    coefficients = scenario.vehicle.params.coefficients
    eta0, nu0 = scenario.spec.initial.state(scenario.dof)
    return RunParameters(
        index=-1,
        seed=None,
        delta=np.full(len(coefficients), float(scenario.spec.uncertainty.delta)),
        disturbance_scale=tuple(np.ones(_axes_of(d)) for d in scenario.disturbances),
        disturbance_phase=tuple(np.zeros(_axes_of(d)) for d in scenario.disturbances),
        eta0=np.array(eta0, dtype=float),
        nu0=np.array(nu0, dtype=float),
        coefficients=tuple(coefficients),
    )


def sample_run(scenario: Scenario, seed: int, index: int) -> RunParameters:
    """Draw run ``index`` of a campaign with ``seed`` from the scenario's ``[uncertainty]``.

    Parameters
    ----------
    scenario : the scenario; its ``[uncertainty]`` table says what is drawn and how.
    seed : campaign seed (>= 0).
    index : run number (>= 0).

    Returns
    -------
    RunParameters
        Coefficients: one independent ``delta_i`` per coefficient of the vehicle (12 on 4 DoF,
        18 on 6 DoF; ``uniform`` on ``range``, or ``normal`` clipped into ``range``).
        Disturbances and initial state: as in the file unless ``[uncertainty.disturbance]`` /
        ``[uncertainty.initial]`` randomize them.
    """
    unc = scenario.spec.uncertainty
    lo, hi = unc.delta_range()
    streams = _streams(seed, index)
    rng = np.random.default_rng(streams["coefficients"])
    base = nominal_run(scenario)
    n = len(base.coefficients)
    if unc.distribution == "uniform":
        delta = rng.uniform(lo, hi, n)
    else:
        delta = np.clip(rng.normal(unc.mean or 0.0, float(unc.std), n), lo, hi)

    scales, phases = list(base.disturbance_scale), list(base.disturbance_phase)
    rnd = unc.disturbance
    if rnd is not None:
        rng = np.random.default_rng(streams["disturbance"])
        for j, spec in enumerate(scenario.disturbances):
            if not _randomizable(spec):
                continue
            axes = _axes_of(spec)
            if rnd.amplitude_scale is not None:
                s = rng.uniform(*rnd.amplitude_scale, axes)
                scales[j] = s if rnd.per_axis else np.full(axes, s[0])
            if rnd.phase is not None and isinstance(spec, SinusoidDisturbance):
                p = rng.uniform(*rnd.phase, axes)
                phases[j] = p if rnd.per_axis else np.full(axes, p[0])

    eta0, nu0 = base.eta0, base.nu0
    if unc.initial is not None:
        rng = np.random.default_rng(streams["initial"])
        dof = eta0.size
        eta0 = eta0 + rng.uniform(-1.0, 1.0, dof) * np.array(unc.initial.eta or [0.0] * dof)
        nu0 = nu0 + rng.uniform(-1.0, 1.0, dof) * np.array(unc.initial.nu or [0.0] * dof)
    return RunParameters(
        index,
        seed,
        delta,
        tuple(scales),
        tuple(phases),
        eta0,
        nu0,
        base.coefficients,
        _ocean_draws(scenario, streams),
    )


def _ocean_draws(scenario: Scenario, streams) -> tuple[tuple[str, float], ...]:
    """The run's draws of the ocean effects (``[uncertainty.*]``) and its noise seed."""
    unc, spec = scenario.spec.uncertainty, scenario.spec
    out: list[tuple[str, float]] = []
    if unc.current is not None:
        rng = np.random.default_rng(streams["current"])
        speed = rng.uniform(*unc.current.speed) if unc.current.speed else spec.current.speed
        direction = (
            rng.uniform(*unc.current.direction_deg)
            if unc.current.direction_deg
            else spec.current.direction_deg
        )
        out += [("current_speed", speed), ("current_direction_deg", direction)]
    if unc.sensors is not None and unc.sensors.noise_scale is not None:
        rng = np.random.default_rng(streams["sensors"])
        out.append(("sensor_noise_scale", rng.uniform(*unc.sensors.noise_scale)))
    if unc.fault is not None:
        rng = np.random.default_rng(streams["faults"])
        times = rng.uniform(*unc.fault.time, len(spec.fault))
        out += [(f"fault{j}_time", float(t)) for j, t in enumerate(times)]
    if unc.actuators is not None:
        rng = np.random.default_rng(streams["actuators"])
        out.append(("time_constant", rng.uniform(*unc.actuators.time_constant)))
    random_current = spec.current is not None and spec.current.kind == "gauss-markov"
    if random_current or spec.sensors is not None:
        seed = int(streams["noise"].generate_state(1)[0])  # uint32: numba's seed range
        out.append(("noise_seed", seed))
    return tuple((name, float(v)) for name, v in out)


def _ocean_spec(spec, draws: dict[str, float]):
    """The scenario file's tables with a run's ocean draws applied."""
    update: dict[str, Any] = {}
    if "current_speed" in draws:
        update["current"] = spec.current.model_copy(
            update={
                "speed": draws["current_speed"],
                "direction_deg": draws["current_direction_deg"],
            }
        )
    if "sensor_noise_scale" in draws:
        scale = draws["sensor_noise_scale"]
        channels = {}
        for name, channel in spec.sensors.channels().items():
            sigma = channel.resolved(name)["sigma"]
            sigma = [v * scale for v in sigma] if isinstance(sigma, list) else sigma * scale
            channels[name] = channel.model_copy(update={"sigma": sigma})
        update["sensors"] = spec.sensors.model_copy(update=channels)
    times = [draws[f"fault{j}_time"] for j in range(len(spec.fault)) if f"fault{j}_time" in draws]
    if times:
        update["fault"] = [
            f.model_copy(update={"time": min(t, spec.duration * (1 - 1e-9))})
            for f, t in zip(spec.fault, times, strict=True)
        ]
    if "time_constant" in draws:
        update["actuators"] = spec.actuators.model_copy(
            update={"time_constant": draws["time_constant"]}
        )
    if "noise_seed" in draws:
        update["noise_seed"] = int(draws["noise_seed"])
    return spec.model_copy(update=update)


def _perturbed_disturbance(spec, scale: np.ndarray, phase: np.ndarray):
    if isinstance(spec, SinusoidDisturbance):
        return spec.model_copy(
            update={
                "amplitude": (np.array(spec.amplitude) * scale).tolist(),
                "phase": (np.array(spec.phase or np.zeros(len(spec.amplitude))) + phase).tolist(),
            }
        )
    if isinstance(spec, ConstantDisturbance):
        return spec.model_copy(update={"value": (np.array(spec.value) * scale).tolist()})
    return spec


def perturbed_scenario(scenario: Scenario, params: RunParameters) -> Scenario:
    """The scenario with ``params``' disturbances and initial state (the plant stays nominal).

    The coefficients are applied by :func:`build_run` (``Scenario.build(delta=...)``).
    """
    disturbances = tuple(
        _perturbed_disturbance(spec, s, p)
        for spec, s, p in zip(
            scenario.disturbances, params.disturbance_scale, params.disturbance_phase, strict=True
        )
    )
    initial = InitialSection.model_construct(eta=params.eta0.tolist(), nu=params.nu0.tolist())
    spec = scenario.spec.model_copy(update={"initial": initial})
    if params.ocean:
        spec = _ocean_spec(spec, dict(params.ocean))
    return scenario.replace(spec=spec, disturbances=disturbances)


def build_run(
    scenario: Scenario,
    params: RunParameters,
    controller: str,
    gains: dict[str, Any] | None = None,
) -> ClosedLoop:
    """The closed loop of one Monte Carlo run for one controller (and optional gain overrides)."""
    return perturbed_scenario(scenario, params).build(controller, delta=params.delta, gains=gains)
