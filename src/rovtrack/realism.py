"""The paper's comparison in a realistic ocean, on many plants: does its ordering survive?

For each paper scenario (A, B) and its realistic twin (``scenario-a-real``, ``scenario-b-real``:
a thruster lag, a current, USBL / DVL navigation; docs/ocean.md), the three paper controllers
run on the same Monte Carlo plants: run ``i`` of both twins draws its coefficients from the same
``SeedSequence`` stream, so the comparison is paired; the realistic twin also draws its current,
its sensor noise level and its thrusters' lag (``[uncertainty.*]`` of its file). Metrics only,
on the batch engine.

:func:`realism_study` writes ``DIR/realism.json``::

    {"seed": S, "runs": N, "score": "mean of the four RMSEs",
     "scenarios": {"A": {"paper": SUMMARY, "realistic": SUMMARY}, "B": {...}}}

with ``SUMMARY = {"scenario": name, "controllers": {kind: {"median_rmse": {axis: m},
"median_score": m, "wins": fraction, "diverged": count}}, "ordering_holds": bool}``, and per
scenario an ``"effects"`` entry: the same summary with one effect of the realistic twin at a
time (:data:`EFFECTS`: the lag alone, the current alone, the sensors alone, and the sensors
without the filter between them and the controller), on the same plants.
A controller *wins* a plant when its score is the lowest of the three there (a diverged run
scores infinity); the paper's ordering holds when the median scores are NDO-STDSMC <= STDSMC
< DSMC.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .axes import AXES
from .control.registry import PAPER_CONTROLLERS
from .metrics import mean_rmse
from .montecarlo.sampling import build_run, sample_run
from .paper import PAPER_SCENARIOS
from .scenario import load_scenario
from .sim.engines import run_batch
from .store.storage import write_json
from .vehicle.loader import load_vehicle

#: Paper scenario label -> its realistic twin (built-in scenarios).
REALISTIC_SCENARIOS: dict[str, str] = {"A": "scenario-a-real", "B": "scenario-b-real"}
#: Default number of plants and campaign seed of the study.
DEFAULT_RUNS = 32
DEFAULT_SEED = 2026


#: One effect at a time: name -> the realistic twin's tables it keeps (the others are dropped).
EFFECTS: dict[str, tuple[str, ...]] = {
    "lag only": ("actuators",),
    "current only": ("current",),
    "sensors only": ("sensors",),
    "sensors, no filter": ("sensors-unfiltered",),
}
_OCEAN_TABLES = ("actuators", "current", "sensors")


def one_effect(scenario, effect: str):
    """The realistic scenario with only ``effect`` (a key of :data:`EFFECTS`) left on."""
    keep = EFFECTS[effect]
    spec = scenario.spec
    unc = spec.uncertainty
    update: dict[str, Any] = {}
    drop_unc: dict[str, Any] = {}
    for table in _OCEAN_TABLES:
        if table in keep or (table == "sensors" and "sensors-unfiltered" in keep):
            continue
        update[table] = None
        drop_unc[table] = None
    if "sensors-unfiltered" in keep and spec.sensors is not None:
        update["sensors"] = spec.sensors.model_copy(update={"filter": "none"})
    update["uncertainty"] = unc.model_copy(update=drop_unc)
    return scenario.replace(spec=spec.model_copy(update=update))


def _score(metrics: dict[str, Any]) -> float:
    if metrics.get("diverged"):
        return float("inf")
    return float(mean_rmse(metrics["rmse"]))


def summarize(name: str, by_kind: dict[str, list[dict[str, Any]]]) -> dict[str, Any]:
    """The summary of one scenario's runs: ``by_kind[kind][i]`` is plant ``i``'s metrics."""
    kinds = list(by_kind)
    scores = np.array([[_score(m) for m in by_kind[k]] for k in kinds])  # (kinds, plants)
    best = np.argmin(scores, axis=0)
    out: dict[str, Any] = {"scenario": name, "controllers": {}}
    for i, kind in enumerate(kinds):
        ok = [m for m in by_kind[kind] if not m.get("diverged")]
        out["controllers"][kind] = {
            "median_rmse": {
                a: float(np.median([m["rmse"][a] for m in ok])) if ok else None for a in AXES
            },
            "median_score": float(np.median(scores[i])),
            "wins": float(np.mean(best == i)),
            "diverged": len(by_kind[kind]) - len(ok),
        }
    med = {k: out["controllers"][k]["median_score"] for k in kinds}
    out["ordering_holds"] = bool(med["ndo-stdsmc"] <= med["stdsmc"] < med["dsmc"])
    return out


def realism_study(
    out_dir: Path,
    runs: int = DEFAULT_RUNS,
    seed: int = DEFAULT_SEED,
    engine: str | None = None,
    workers: int | None = None,
    on_batch_done: Callable[[str], None] | None = None,
    vehicle: str | None = None,
) -> dict[str, Any]:
    """Run the study (see the module) and write ``out_dir/realism.json``; return its content.

    ``on_batch_done(description)`` is called after each batch (per scenario: paper mode, the
    realistic twin, each effect alone). ``vehicle`` (a preset name or a vehicle file) replaces
    the scenarios' ``haima``, as ``reproduce --vehicle`` does.
    """
    if runs < 1:
        raise ValueError(f"runs must be >= 1, got {runs}")
    study: dict[str, Any] = {
        "seed": seed,
        "runs": runs,
        "score": "mean of the four RMSEs (x, y, z, psi)",
        "scenarios": {},
    }
    replacement = load_vehicle(vehicle) if vehicle is not None else None

    def load(name: str):
        scenario = load_scenario(name)
        return scenario.with_vehicle(replacement) if replacement is not None else scenario

    if vehicle is not None:
        study["vehicle"] = vehicle
    for label, paper_name in PAPER_SCENARIOS.items():
        real = load(REALISTIC_SCENARIOS[label])
        cases = {"paper": load(paper_name), "realistic": real}
        cases.update({f"effect:{e}": one_effect(real, e) for e in EFFECTS})
        entry: dict[str, Any] = {"effects": {}}
        for mode, scenario in cases.items():
            params = [sample_run(scenario, seed, i) for i in range(runs)]
            loops = [build_run(scenario, p, kind) for kind in PAPER_CONTROLLERS for p in params]
            metrics = run_batch(loops, engine, workers)
            by_kind = {
                kind: metrics[j * runs : (j + 1) * runs] for j, kind in enumerate(PAPER_CONTROLLERS)
            }
            summary = summarize(scenario.name, by_kind)
            if mode.startswith("effect:"):
                entry["effects"][mode.removeprefix("effect:")] = summary
            else:
                entry[mode] = summary
            if on_batch_done is not None:
                what = mode.removeprefix("effect:")
                on_batch_done(f"{scenario.name} ({what}): {runs} plants x 3 controllers")
        study["scenarios"][label] = entry
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    write_json(Path(out_dir) / "realism.json", study)
    return study
