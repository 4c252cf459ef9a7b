"""The fair comparison (``rovtrack benchmark``): every controller tuned with the same budget on
the same training plants, then all evaluated on the same held-out plants.

For each controller kind a study (:mod:`.study`) of ``trials`` trials runs in ``DIR/<kind>/``;
the tuned gains and the starting gains (Table 2, or the file's for its own kind) are then run on
the held-out plants (runs ``P … P+H-1`` of the campaign, never trained on). Reported per
controller and per set of gains: the median RMSE per axis with a bootstrap 95 % confidence
interval (percentile bootstrap of the median over plants, seeded), the objective, the diverged
runs; and per pair of controllers the paired win fraction: the share of held-out plants on
which one's score (the mean of the four RMSEs) is lower than the other's. Every held-out
evaluation is stored, one row per controller, gains and plant, in ``DIR/heldout.csv``; the
ablation (:mod:`.ablation`: what the observer and the super-twisting term contribute under
both sets of gains) and ``DIR/report.html`` are computed from it.

With a Dask ``scheduler`` (:mod:`rovtrack.scheduler`) the studies' trials and the held-out runs
are evaluated on its workers; the numbers are the same as in this process.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..axes import AXES
from ..scheduler import check_scheduler, dask_session
from ..store.storage import write_json, write_text
from .ablation import HELDOUT_CSV, ablation, ablation_markdown, heldout_rows
from .outputs import write_outputs
from .study import (
    DIVERGED_SCORE,
    Evaluator,
    TuningError,
    TuningPlan,
    run_tuning,
    starting_gains,
)

BOOTSTRAP_RESAMPLES = 2000


def bootstrap_median(values: np.ndarray, seed: int) -> tuple[float, float, float]:
    """``(median, low, high)``: the median and its percentile-bootstrap 95 % interval."""
    values = np.asarray(values, dtype=float)
    rng = np.random.default_rng(seed)
    draws = rng.choice(values, size=(BOOTSTRAP_RESAMPLES, values.size), replace=True)
    medians = np.median(draws, axis=1)
    return (
        float(np.median(values)),
        float(np.quantile(medians, 0.025)),
        float(np.quantile(medians, 0.975)),
    )


def _scores(plan: TuningPlan, rows: list[dict[str, Any]]) -> np.ndarray:
    return np.array([plan.objective.plant_score(m) for m in rows])


def _axis_stats(rows: list[dict[str, Any]], seed: int) -> dict[str, Any]:
    out = {}
    for axis in AXES:
        values = np.array(
            [m["rmse"][axis] if not m.get("diverged") else np.inf for m in rows], dtype=float
        )
        finite = values[np.isfinite(values)]
        out[axis] = bootstrap_median(finite, seed) if finite.size else None
    return out


def win_fractions(scores: dict[str, np.ndarray]) -> dict[str, dict[str, float]]:
    """``[a][b]``: the share of plants on which ``a`` scores lower than ``b`` (paired)."""
    kinds = list(scores)
    return {a: {b: float(np.mean(scores[a] < scores[b])) for b in kinds if b != a} for a in kinds}


def run_benchmark(
    base: TuningPlan,
    controllers: list[str],
    out_dir: Path,
    resume: bool = False,
    workers: int | None = None,
    on_trial: Callable[[str, int, int, float], None] | None = None,
    scheduler: str | None = None,
    client: Any = None,
) -> dict[str, Any]:
    """Tune every kind of ``controllers`` like ``base`` and compare them on the held-out plants.

    Writes ``DIR/<kind>/`` (each study and its outputs), ``DIR/benchmark.json``,
    ``DIR/benchmark.md``, ``DIR/benchmark.png`` and ``DIR/heldout.csv`` (every held-out run);
    returns what ``benchmark.json`` holds. ``DIR/ablation.png`` and ``DIR/report.html`` are the
    report's (:func:`rovtrack.report.benchmark.write_benchmark_report`; ``rovtrack benchmark``
    writes them after this, ``rovtrack report DIR`` again).
    ``workers``, ``scheduler`` and ``client`` as in :func:`rovtrack.tuning.study.run_tuning`
    (one cluster serves every study).
    """
    out_dir = Path(out_dir)
    check_scheduler(scheduler, TuningError)
    plans = {kind: replace(base, controller=kind) for kind in controllers}  # validates each
    with dask_session(scheduler, workers, client) as dask:
        table = _run(base, plans, out_dir, resume, workers, on_trial, dask)
    return table


def _run(base, plans, out_dir, resume, workers, on_trial, dask) -> dict[str, Any]:
    evaluator = Evaluator(workers, dask)
    held = base.held_out_indices()
    table: dict[str, Any] = {
        "scenario": base.scenario.name,
        "trials": base.trials,
        "training_plants": [0, base.plants],
        "held_out_plants": [held.start, held.stop],
        "seed": base.seed,
        "sampler": base.sampler,
        "batch": base.batch,
        "controllers": {},
    }
    tuned_scores: dict[str, np.ndarray] = {}
    stored: list[dict[str, Any]] = []
    for kind, plan in plans.items():
        study_dir = out_dir / kind
        result = run_tuning(
            plan,
            study_dir,
            resume=resume and (study_dir / "study.db").exists(),
            workers=workers,
            on_trial=None if on_trial is None else (lambda n, t, b, k=kind: on_trial(k, n, t, b)),
            client=dask,
        )
        write_outputs(replace(plan, held_out=0), result, study_dir, workers, evaluator)
        entry: dict[str, Any] = {}
        sets = {"start": starting_gains(plan), "tuned": result.best_gains}
        for (label, gains), rows in zip(
            sets.items(), evaluator(plan, list(sets.values()), held), strict=True
        ):
            scores = _scores(plan, rows)
            stored += heldout_rows(kind, label, held, rows, scores)
            if label == "tuned":
                tuned_scores[kind] = scores
            entry[label] = {
                "gains": gains,
                "objective": plan.objective(rows),
                "median_rmse": _axis_stats(rows, base.seed),
                "diverged": int(np.sum(scores >= DIVERGED_SCORE)),
            }
        table["controllers"][kind] = entry
    table["win_fractions"] = win_fractions(tuned_scores)
    frame = pd.DataFrame(stored)
    write_text(out_dir / HELDOUT_CSV, frame.to_csv(index=False))
    ab = ablation(frame)
    table["ablation"] = {"contributions": ab["contributions"], "sentences": ab["sentences"]}
    write_json(out_dir / "benchmark.json", table)
    write_text(out_dir / "benchmark.md", benchmark_markdown(table) + "\n" + ablation_markdown(ab))
    _figure(tuned_scores, out_dir / "benchmark.png")
    return table


def _cell(stat) -> str:
    if stat is None:
        return "–"
    median, lo, hi = stat
    return f"{median:.4f} [{lo:.4f}, {hi:.4f}]"


def benchmark_markdown(table: dict[str, Any]) -> str:
    """The comparison as Markdown: tuned and starting gains per controller, then wins."""
    lines = [
        f"# Benchmark on {table['scenario']}",
        "",
        f"Every controller tuned with {table['trials']} trials on the training plants "
        f"(runs {table['training_plants'][0]}-{table['training_plants'][1] - 1} of seed "
        f"{table['seed']}), then evaluated on the held-out plants (runs "
        f"{table['held_out_plants'][0]}-{table['held_out_plants'][1] - 1}). Median RMSE per axis "
        "with its bootstrap 95 % interval; objective = median over plants of the mean of the "
        "four RMSEs.",
        "",
        "| controller | gains | objective | "
        + " | ".join(f"RMSE {a}" for a in AXES)
        + " | diverged |",
        "|---|---|---|" + "---|" * len(AXES) + "---|",
    ]
    for kind, entry in table["controllers"].items():
        for label in ("start", "tuned"):
            row = entry[label]
            cells = [_cell(row["median_rmse"][a]) for a in AXES]
            lines.append(
                f"| {kind} | {label} | {row['objective']:.4f} | "
                + " | ".join(cells)
                + f" | {row['diverged']} |"
            )
    kinds = list(table["win_fractions"])
    lines += [
        "",
        "Paired win fractions of the tuned controllers (row beats column on that share "
        "of the held-out plants):",
        "",
        "| | " + " | ".join(kinds) + " |",
        "|---|" + "---|" * len(kinds),
    ]
    for a in kinds:
        cells = ["–" if a == b else f"{table['win_fractions'][a][b]:.2f}" for b in kinds]
        lines.append(f"| {a} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _figure(scores: dict[str, np.ndarray], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.6), layout="constrained")
    kinds = list(scores)
    data = [np.minimum(scores[k], DIVERGED_SCORE) for k in kinds]
    ax.boxplot(data, tick_labels=kinds, showfliers=True)
    ax.set_ylabel("held-out score (mean of the 4 RMSEs)")
    ax.set_yscale("log")
    ax.set_title("tuned controllers on the held-out plants")
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    tmp.replace(path)
