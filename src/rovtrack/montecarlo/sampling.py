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

from ..scenario import Scenario
from ..scenario.schema import ConstantDisturbance, InitialSection, SinusoidDisturbance
from ..sim.loop import ClosedLoop
from ..sim.result import AXES
from ..vehicle.params import HYDRODYNAMIC_COEFFICIENTS

#: Stream number of each randomized aspect inside a run's ``SeedSequence``.
STREAMS: dict[str, int] = {"coefficients": 0, "disturbance": 1, "initial": 2}

#: Names of the body-velocity components, in ``nu`` order.
NU_NAMES: tuple[str, ...] = ("u", "v", "w", "r")


@dataclass(frozen=True)
class RunParameters:
    """What varies from run to run: the plant, the disturbances and the initial state.

    Attributes
    ----------
    index : run number inside the campaign (``-1`` for the scenario's own single run).
    seed : campaign seed (``None`` for the single run).
    delta : (12,) relative perturbation of :data:`HYDRODYNAMIC_COEFFICIENTS`.
    disturbance_scale : per disturbance of the file, (4,) amplitude factors (1 = unchanged).
    disturbance_phase : per disturbance, (4,) phase offsets, rad (0 = unchanged).
    eta0, nu0 : (4,) initial pose (m, m, m, rad) and body velocity (m/s, rad/s).
    """

    index: int
    seed: int | None
    delta: np.ndarray
    disturbance_scale: tuple[np.ndarray, ...]
    disturbance_phase: tuple[np.ndarray, ...]
    eta0: np.ndarray
    nu0: np.ndarray

    def columns(self) -> dict[str, float]:
        """The parameters as flat columns (``delta_Xud``, ``dist0_scale_x``, ``eta0_x``, ...)."""
        row: dict[str, float] = {
            f"delta_{name}": float(d)
            for name, d in zip(HYDRODYNAMIC_COEFFICIENTS, self.delta, strict=True)
        }
        for j, (scale, phase) in enumerate(
            zip(self.disturbance_scale, self.disturbance_phase, strict=True)
        ):
            row.update({f"dist{j}_scale_{a}": float(v) for a, v in zip(AXES, scale, strict=True)})
            row.update({f"dist{j}_phase_{a}": float(v) for a, v in zip(AXES, phase, strict=True)})
        row.update({f"eta0_{a}": float(v) for a, v in zip(AXES, self.eta0, strict=True)})
        row.update({f"nu0_{a}": float(v) for a, v in zip(NU_NAMES, self.nu0, strict=True)})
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


def nominal_run(scenario: Scenario) -> RunParameters:
    """The scenario's own single run: ``[uncertainty] delta`` on all 12, file disturbances."""
    n = len(scenario.disturbances)
    return RunParameters(
        index=-1,
        seed=None,
        delta=np.full(len(HYDRODYNAMIC_COEFFICIENTS), float(scenario.spec.uncertainty.delta)),
        disturbance_scale=tuple(np.ones(4) for _ in range(n)),
        disturbance_phase=tuple(np.zeros(4) for _ in range(n)),
        eta0=np.array(scenario.spec.initial.eta, dtype=float),
        nu0=np.array(scenario.spec.initial.nu, dtype=float),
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
        Coefficients: 12 independent ``delta_i`` (``uniform`` on ``range``, or ``normal`` clipped
        into ``range``). Disturbances and initial state: as in the file unless
        ``[uncertainty.disturbance]`` / ``[uncertainty.initial]`` randomize them.
    """
    unc = scenario.spec.uncertainty
    lo, hi = unc.delta_range()
    streams = _streams(seed, index)
    rng = np.random.default_rng(streams["coefficients"])
    n = len(HYDRODYNAMIC_COEFFICIENTS)
    if unc.distribution == "uniform":
        delta = rng.uniform(lo, hi, n)
    else:
        delta = np.clip(rng.normal(unc.mean or 0.0, float(unc.std), n), lo, hi)

    base = nominal_run(scenario)
    scales, phases = list(base.disturbance_scale), list(base.disturbance_phase)
    rnd = unc.disturbance
    if rnd is not None:
        rng = np.random.default_rng(streams["disturbance"])
        for j, spec in enumerate(scenario.disturbances):
            if not _randomizable(spec):
                continue
            if rnd.amplitude_scale is not None:
                s = rng.uniform(*rnd.amplitude_scale, 4)
                scales[j] = s if rnd.per_axis else np.full(4, s[0])
            if rnd.phase is not None and isinstance(spec, SinusoidDisturbance):
                p = rng.uniform(*rnd.phase, 4)
                phases[j] = p if rnd.per_axis else np.full(4, p[0])

    eta0, nu0 = base.eta0, base.nu0
    if unc.initial is not None:
        rng = np.random.default_rng(streams["initial"])
        eta0 = eta0 + rng.uniform(-1.0, 1.0, 4) * np.array(unc.initial.eta)
        nu0 = nu0 + rng.uniform(-1.0, 1.0, 4) * np.array(unc.initial.nu)
    return RunParameters(index, seed, delta, tuple(scales), tuple(phases), eta0, nu0)


def _perturbed_disturbance(spec, scale: np.ndarray, phase: np.ndarray):
    if isinstance(spec, SinusoidDisturbance):
        return spec.model_copy(
            update={
                "amplitude": (np.array(spec.amplitude) * scale).tolist(),
                "phase": (np.array(spec.phase) + phase).tolist(),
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
    return scenario.replace(spec=spec, disturbances=disturbances)


def build_run(
    scenario: Scenario,
    params: RunParameters,
    controller: str,
    gains: dict[str, Any] | None = None,
) -> ClosedLoop:
    """The closed loop of one Monte Carlo run for one controller (and optional gain overrides)."""
    return perturbed_scenario(scenario, params).build(controller, delta=params.delta, gains=gains)
