"""The ablation of ``rovtrack benchmark``: what the observer and the super-twisting term each
contribute, with the starting gains (the paper's Table 2; the PIDs' bandwidth rule) and with the
tuned gains.

Everything here is computed from the stored held-out evaluations, ``DIR/heldout.csv``: one row
per controller, set of gains (``start`` or ``tuned``) and held-out plant (campaign run ``run``),
with the plant's ``score`` (the mean of the four RMSEs; 1000 when the run diverged), whether it
diverged and its RMSE per axis (x, y, z in m, psi in rad). Per controller and gains:

- the objective: the median of the scores over the held-out plants;
- the median RMSE per axis over the plants on which the run held.

A contribution compares two controllers that differ by one term: the observer (STDSMC →
NDO-STDSMC, PID → NDO-PID) and the super-twisting term (DSMC → STDSMC), giving the relative
change of the objective and of each axis's median RMSE and the paired share of plants on which
the controller with the term scores lower.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..axes import AXES

GAIN_SETS = ("start", "tuned")
GAIN_SET_NAMES = {"start": "the starting gains", "tuned": "the tuned gains"}
HELDOUT_CSV = "heldout.csv"
COLUMNS = ["controller", "gains", "run", "diverged", "score", *(f"rmse_{a}" for a in AXES)]
#: (term, without it, with it): the pairs of controllers that differ by one term.
CONTRIBUTIONS: tuple[tuple[str, str, str], ...] = (
    ("observer", "stdsmc", "ndo-stdsmc"),
    ("observer", "pid", "ndo-pid"),
    ("super-twisting term", "dsmc", "stdsmc"),
)
#: A relative change of the objective within this is called "about the same" (1 %).
SAME = 0.01


def heldout_rows(
    kind: str, label: str, runs: range, rows: list[dict[str, Any]], scores: np.ndarray
) -> list[dict[str, Any]]:
    """The rows of ``heldout.csv`` for one controller and set of gains (``rows``: the metrics
    of the runs ``runs``, ``scores`` their plant scores)."""
    out = []
    for run, metrics, score in zip(runs, rows, scores, strict=True):
        diverged = bool(metrics.get("diverged"))
        rmse = metrics.get("rmse") or {}
        out.append(
            {
                "controller": kind,
                "gains": label,
                "run": int(run),
                "diverged": diverged,
                "score": float(score),
                **{
                    f"rmse_{a}": float("nan") if diverged else float(rmse.get(a, np.nan))
                    for a in AXES
                },
            }
        )
    return out


def read_heldout(out_dir: Path) -> pd.DataFrame:
    """``DIR/heldout.csv`` as a table (``FileNotFoundError`` when the benchmark wrote none)."""
    frame = pd.read_csv(Path(out_dir) / HELDOUT_CSV)
    missing = [c for c in COLUMNS if c not in frame.columns]
    if missing:
        raise ValueError(f"{HELDOUT_CSV}: missing columns {', '.join(missing)}")
    return frame


def _stats(sub: pd.DataFrame) -> dict[str, Any]:
    held = sub[~sub["diverged"].astype(bool)]
    median_rmse = {}
    for a in AXES:
        values = held[f"rmse_{a}"].to_numpy(dtype=float)
        values = values[np.isfinite(values)]
        median_rmse[a] = float(np.median(values)) if values.size else None
    return {
        "objective": float(np.median(sub["score"].to_numpy(dtype=float))),
        "median_rmse": median_rmse,
        "diverged": int(sub["diverged"].astype(bool).sum()),
        "plants": len(sub),
    }


def _change(before: float | None, after: float | None) -> float | None:
    if before is None or after is None or not before:
        return None
    return (after - before) / before


def ablation(frame: pd.DataFrame) -> dict[str, Any]:
    """The ablation of a benchmark from its held-out rows (see the module docstring).

    Returns ``{"table": {kind: {"start"|"tuned": stats}}, "contributions": [...],
    "sentences": [...]}``; a contribution whose two controllers are not both in the benchmark
    is left out.
    """
    kinds = list(dict.fromkeys(frame["controller"]))
    table: dict[str, dict[str, Any]] = {}
    scores: dict[tuple[str, str], pd.Series] = {}
    for kind in kinds:
        table[kind] = {}
        for label in GAIN_SETS:
            sub = frame[(frame["controller"] == kind) & (frame["gains"] == label)]
            if len(sub):
                table[kind][label] = _stats(sub)
                scores[kind, label] = sub.set_index("run")["score"].astype(float)
    contributions = []
    for term, base, added in CONTRIBUTIONS:
        if base not in table or added not in table:
            continue
        entry: dict[str, Any] = {"term": term, "without": base, "with": added}
        for label in GAIN_SETS:
            if label not in table[base] or label not in table[added]:
                continue
            a, b = table[base][label], table[added][label]
            pair = pd.concat([scores[base, label], scores[added, label]], axis=1, join="inner")
            entry[label] = {
                "objective": [a["objective"], b["objective"]],
                "change": _change(a["objective"], b["objective"]),
                "axes": {x: _change(a["median_rmse"][x], b["median_rmse"][x]) for x in AXES},
                "wins": float(np.mean(pair.iloc[:, 1] < pair.iloc[:, 0])) if len(pair) else None,
                "plants": len(pair),
            }
        contributions.append(entry)
    return {
        "table": table,
        "contributions": contributions,
        "sentences": [contribution_sentence(c) for c in contributions],
    }


def _name(kind: str) -> str:
    """A controller in the ablation's sentences: its kind in capitals (DSMC, NDO-PID; the
    report's names of the paper's three are the same)."""
    return kind.upper()


def _pct(value: float | None) -> str:
    return "–" if value is None else f"{100 * value:+.1f} %".replace("-", "−")


def _clause(c: dict[str, Any], label: str) -> str:
    part = c.get(label)
    if part is None:
        return f"with {GAIN_SET_NAMES[label]} not evaluated"
    before, after = part["objective"]
    change = part["change"]
    if change is None or abs(change) <= SAME:
        verb = "leaves the held-out objective about the same"
    elif change < 0:
        verb = "lowers the held-out objective"
    else:
        verb = "raises the held-out objective"
    axes = ", ".join(f"{'ψ' if a == 'psi' else a} {_pct(v)}" for a, v in part["axes"].items())
    wins = (
        f"; {_name(c['with'])} scores lower on {100 * part['wins']:.0f} % of the "
        f"{part['plants']} plants"
        if part["wins"] is not None
        else ""
    )
    return (
        f"with {GAIN_SET_NAMES[label]} it {verb}, {before:.4g} → {after:.4g} ({_pct(change)}; "
        f"median RMSE {axes}){wins}"
    )


def contribution_sentence(c: dict[str, Any]) -> str:
    """One sentence: what adding the term does under both sets of gains."""
    return (
        f"The {c['term']} ({_name(c['without'])} → {_name(c['with'])}): "
        f"{_clause(c, 'start')}; {_clause(c, 'tuned')}."
    )


def _cell(value: float | None) -> str:
    return "–" if value is None else f"{value:.4f}"


def ablation_markdown(ab: dict[str, Any]) -> str:
    """The ablation table (objective and median RMSE per axis, starting and tuned gains) and
    the contribution sentences, as Markdown."""
    head = ["controller", "objective start", "objective tuned"]
    head += [f"RMSE {a} {g}" for a in AXES for g in ("start", "tuned")]
    lines = [
        "## Ablation: starting against tuned gains",
        "",
        "Held-out objective (median over plants of the mean of the four RMSEs) and median RMSE "
        "per axis (x, y, z in m, psi in rad; over the plants on which the run held), with the "
        "starting gains (Table 2; the PIDs' bandwidth rule) and with the tuned gains.",
        "",
        "| " + " | ".join(head) + " |",
        "|---|" + "---|" * (len(head) - 1),
    ]
    for kind, sets in ab["table"].items():
        s, t = sets.get("start"), sets.get("tuned")
        cells = [_cell(s and s["objective"]), _cell(t and t["objective"])]
        for a in AXES:
            cells += [_cell(s and s["median_rmse"][a]), _cell(t and t["median_rmse"][a])]
        lines.append(f"| {kind} | " + " | ".join(cells) + " |")
    if ab["sentences"]:
        lines += ["", *(f"- {s}" for s in ab["sentences"])]
    return "\n".join(lines) + "\n"
