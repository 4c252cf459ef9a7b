"""``summary.md`` and figures of a Monte Carlo table.

Definitions used in the summary:

- percentiles (5/50/95) are over the runs that did not diverge;
- controller A *beats* B on a plant (run index) on an axis when A's RMSE there is strictly lower;
  *on the mean of axes* compares the arithmetic mean of the four RMSEs (x, y, z in m, psi in rad,
  summed as numbers, as the paper's tables are read); a run that diverged loses to one that did
  not, and when both diverged neither wins. The fraction is over all plants run with both.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..sim.result import AXES
from ..store.storage import _atomic, write_text

PERCENTILES = (5, 50, 95)
#: The controller whose robustness the summary asks about, and its rivals.
CHALLENGER = "ndo-stdsmc"


def controller_colors(controllers: list[str]) -> dict[str, str]:
    """A colour per controller, :func:`rovtrack.report.style.controller_color`'s."""
    from ..report.style import controller_color

    return {c: controller_color(c) for c in controllers}


def _controllers(frame: pd.DataFrame) -> list[str]:
    return list(dict.fromkeys(frame["controller"]))


def mean_rmse(frame: pd.DataFrame) -> pd.Series:
    """Arithmetic mean of the four per-axis RMSEs of each row."""
    return frame[[f"rmse_{a}" for a in AXES]].mean(axis=1)


def rmse_percentiles(frame: pd.DataFrame) -> pd.DataFrame:
    """Rows (controller, axis), columns p5/p50/p95, over non-diverged runs."""
    ok = frame[~frame["diverged"]]
    records = []
    for ctrl in _controllers(frame):
        sub = ok[ok["controller"] == ctrl]
        for axis in (*AXES, "mean"):
            values = mean_rmse(sub) if axis == "mean" else sub[f"rmse_{axis}"]
            pct = np.percentile(values, PERCENTILES) if len(values) else [np.nan] * 3
            records.append(
                {"controller": ctrl, "axis": axis, **dict(zip(_pct_names(), pct, strict=True))}
            )
    return pd.DataFrame.from_records(records)


def _pct_names() -> list[str]:
    return [f"p{p}" for p in PERCENTILES]


def _wins(a: pd.Series, b: pd.Series, a_div: pd.Series, b_div: pd.Series) -> pd.Series:
    both_ok = ~a_div & ~b_div
    return (both_ok & (a < b)) | (~a_div & b_div)


def beats(frame: pd.DataFrame, challenger: str, rival: str) -> dict[str, float] | None:
    """Fraction of plants on which ``challenger`` beats ``rival`` per axis, on all, on the mean.

    Returns ``None`` when the table lacks one of the two controllers.
    """
    if "case" in frame and frame.groupby("controller")["case"].nunique().max() > 1:
        return None  # several gain sets per controller: pairing by plant is ambiguous
    a = frame[frame["controller"] == challenger].set_index("index")
    b = frame[frame["controller"] == rival].set_index("index")
    common = a.index.intersection(b.index)
    if len(common) == 0:
        return None
    a, b = a.loc[common], b.loc[common]
    out: dict[str, float] = {"plants": float(len(common))}
    every = pd.Series(True, index=common)
    for axis in AXES:
        w = _wins(a[f"rmse_{axis}"], b[f"rmse_{axis}"], a["diverged"], b["diverged"])
        out[axis] = float(w.mean())
        every &= w
    out["all axes"] = float(every.mean())
    out["mean of axes"] = float(
        _wins(mean_rmse(a), mean_rmse(b), a["diverged"], b["diverged"]).mean()
    )
    return out


def _distribution(frame: pd.DataFrame, values: pd.Series) -> dict[str, dict[str, float]]:
    out = {}
    ok = ~frame["diverged"]
    for ctrl in _controllers(frame):
        v = values[ok & (frame["controller"] == ctrl)]
        pct = np.percentile(v, PERCENTILES) if len(v) else [np.nan] * 3
        out[ctrl] = dict(zip(_pct_names(), (float(p) for p in pct), strict=True))
    return out


def saturation_mean(frame: pd.DataFrame) -> pd.Series:
    """Mean over thrusters of the saturated fraction of each row."""
    cols = [c for c in frame.columns if c.startswith("saturation_")]
    return frame[cols].mean(axis=1)


def _fmt(x: float) -> str:
    return "—" if x != x else f"{x:.4g}"


def summary_markdown(frame: pd.DataFrame, info: dict[str, Any]) -> str:
    """The text of ``summary.md`` for a Monte Carlo table."""
    ctrls = _controllers(frame)
    plants = frame["index"].nunique()
    lines = [
        f"# Monte Carlo summary — {info.get('scenario', '?')}",
        "",
        f"{plants} plants × {len(ctrls)} controllers = {len(frame)} runs; seed "
        f"{info.get('seed')}; delta_i {info.get('distribution', '')}.",
        "Reproduce one row: `rovtrack run SCENARIO --controller C --mc-seed S --mc-index I`.",
        "",
        "## Divergence",
        "",
        "| controller | diverged runs | fraction |",
        "|---|---:|---:|",
    ]
    for c in ctrls:
        d = frame.loc[frame["controller"] == c, "diverged"]
        lines.append(f"| {c} | {int(d.sum())} | {_fmt(float(d.mean()))} |")
    lines += ["", "## Tracking RMSE percentiles (non-diverged runs; m, psi in rad)", ""]
    pct = rmse_percentiles(frame)
    lines += ["| controller | axis | p5 | p50 | p95 |", "|---|---|---:|---:|---:|"]
    for r in pct.itertuples():
        lines.append(
            f"| {r.controller} | {r.axis} | {_fmt(r.p5)} | {_fmt(r.p50)} | {_fmt(r.p95)} |"
        )
    rivals = [c for c in ctrls if c != CHALLENGER]
    if CHALLENGER in ctrls and rivals:
        lines += [
            "",
            f"## How often {CHALLENGER} beats the others",
            "",
            "Fraction of plants on which its RMSE is strictly lower (per axis; on every axis; on "
            "the mean of the four axes). A diverged run loses to one that did not diverge.",
            "",
            "| rival | plants | x | y | z | psi | all axes | mean of axes |",
            "|---|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for rival in rivals:
            b = beats(frame, CHALLENGER, rival)
            if b is None:
                continue
            cells = " | ".join(_fmt(b[k]) for k in (*AXES, "all axes", "mean of axes"))
            lines.append(f"| {rival} | {int(b['plants'])} | {cells} |")
    for title, series, unit in (
        ("Saturation (mean over thrusters of the fraction of samples at a limit)",
         saturation_mean(frame), ""),
        ("Chattering (tv_mean: mean over thrusters of the total variation of u)",
         frame["tv_mean"], " (N)"),
    ):  # fmt: skip
        lines += [
            "",
            f"## {title}",
            "",
            f"| controller | p5{unit} | p50 | p95 |",
            "|---|---:|---:|---:|",
        ]
        for c, d in _distribution(frame, series).items():
            lines.append(f"| {c} | {_fmt(d['p5'])} | {_fmt(d['p50'])} | {_fmt(d['p95'])} |")
    lines += [
        "",
        "## Figures",
        "",
        "![RMSE per axis](rmse_boxplot.png)",
        "",
        "![saturation and chattering](saturation_chattering.png)",
        "",
    ]
    return "\n".join(lines)


def _save(fig, path: Path) -> None:
    _atomic(path, lambda p: fig.savefig(p, format="png", dpi=110))


def write_figures(frame: pd.DataFrame, out_dir: Path) -> list[Path]:
    """``rmse_boxplot.png`` (one panel per axis) and ``saturation_chattering.png`` (violins)."""
    from ..report.style import context

    with context():
        return _draw_figures(frame, Path(out_dir))


def _draw_figures(frame: pd.DataFrame, out_dir: Path) -> list[Path]:
    from matplotlib.figure import Figure

    ctrls = _controllers(frame)
    colors = controller_colors(ctrls)
    ok = frame[~frame["diverged"]]
    paths = []

    fig = Figure(figsize=(13, 3.8), layout="constrained")
    axes = fig.subplots(1, 4)
    for ax, axis in zip(axes, AXES, strict=True):
        data = [ok.loc[ok["controller"] == c, f"rmse_{axis}"].to_numpy() for c in ctrls]
        box = ax.boxplot(
            data, patch_artist=True, whis=(5, 95), showfliers=False, medianprops={"color": "black"}
        )
        ax.set_xticks(range(1, len(ctrls) + 1), ctrls, rotation=20)
        for patch, c in zip(box["boxes"], ctrls, strict=True):
            patch.set_facecolor(colors[c])
        ax.set_title(f"RMSE {axis} ({'rad' if axis == 'psi' else 'm'})")
    fig.suptitle("Tracking RMSE over the sampled plants (whiskers: 5th-95th percentile)")
    paths.append(out_dir / "rmse_boxplot.png")
    _save(fig, paths[-1])

    fig = Figure(figsize=(10, 3.8), layout="constrained")
    axes = fig.subplots(1, 2)
    for ax, (series, title) in zip(
        axes,
        ((saturation_mean(ok), "saturated fraction (mean over thrusters)"),
         (ok["tv_mean"], "chattering tv_mean (N)")),
        strict=True,
    ):  # fmt: skip
        data = [series[ok["controller"] == c].to_numpy() for c in ctrls]
        present = [i for i, d in enumerate(data) if len(d)]
        if present:
            parts = ax.violinplot([data[i] for i in present], positions=[i + 1 for i in present])
            for body, i in zip(parts["bodies"], present, strict=True):
                body.set_facecolor(colors[ctrls[i]])
                body.set_alpha(0.7)
        ax.set_xticks(range(1, len(ctrls) + 1), ctrls, rotation=20)
        ax.set_title(title)
    paths.append(out_dir / "saturation_chattering.png")
    _save(fig, paths[-1])
    return paths


def write_summary(frame: pd.DataFrame, out_dir: Path, info: dict[str, Any]) -> Path:
    """Write ``DIR/summary.md`` and its figures; return the path of ``summary.md``."""
    out_dir = Path(out_dir)
    write_figures(frame, out_dir)
    path = out_dir / "summary.md"
    write_text(path, summary_markdown(frame, info))
    return path
