"""``DIR/report.html`` of a ``rovtrack benchmark`` directory: the held-out comparison, the
ablation (starting against tuned gains; what the observer and the super-twisting term
contribute), the paired win fractions and the studies, as one self-contained page.

The ablation's numbers and its figure are recomputed here from the stored held-out evaluations
(``DIR/heldout.csv``, :mod:`rovtrack.tuning.ablation`); the bootstrap intervals and win
fractions are read from ``DIR/benchmark.json``. ``rovtrack report DIR`` rebuilds the page.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from ..axes import AXES
from ..store.storage import RunDirectoryError, write_text
from . import html as H
from .render import FigureFile
from .style import assign_colors
from .tables import fmt_number

AXIS_LABELS = {"x": "x [m]", "y": "y [m]", "z": "z [m]", "psi": "ψ [rad]"}


def is_benchmark_dir(path: Path) -> bool:
    """Whether ``path`` holds a benchmark (``benchmark.json``)."""
    try:
        return (Path(path) / "benchmark.json").is_file()
    except (OSError, ValueError):
        return False


#: The keys of ``benchmark.json`` the report reads.
_BENCHMARK_KEYS = (
    "controllers",
    "training_plants",
    "held_out_plants",
    "trials",
    "seed",
    "scenario",
)


def _load(out_dir: Path) -> tuple[dict[str, Any], Any]:
    from ..tuning.ablation import HELDOUT_CSV, read_heldout

    try:
        table = json.loads((out_dir / "benchmark.json").read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise RunDirectoryError(f"{out_dir / 'benchmark.json'}: cannot be read ({exc})") from None
    missing = [k for k in _BENCHMARK_KEYS if k not in table] if isinstance(table, dict) else ["all"]
    if missing or not isinstance(table["controllers"], dict):
        raise RunDirectoryError(
            f"{out_dir / 'benchmark.json'}: damaged (not what `rovtrack benchmark` writes: "
            f"{'missing ' + ', '.join(missing) if missing else 'controllers is not a table'})"
        )
    try:
        frame = read_heldout(out_dir)
    except FileNotFoundError:
        raise RunDirectoryError(
            f"{out_dir}: a benchmark without {HELDOUT_CSV} (written by an older rovtrack): "
            "rerun the same `rovtrack benchmark` command with --resume to write it"
        ) from None
    except ValueError as exc:
        raise RunDirectoryError(f"{out_dir}: {exc}") from None
    return table, frame


def _ci(stat) -> str:
    if stat is None:
        return "—"
    median, lo, hi = stat
    return f"{fmt_number(median)} [{fmt_number(lo)}, {fmt_number(hi)}]"


def _comparison_html(table: dict[str, Any]) -> str:
    rows = []
    for kind, entry in table["controllers"].items():
        for label in ("start", "tuned"):
            row = entry[label]
            rows.append(
                [
                    kind,
                    label,
                    fmt_number(row["objective"]),
                    *(_ci(row["median_rmse"][a]) for a in AXES),
                    row["diverged"],
                ]
            )
    return H.simple_table_html(
        ["controller", "gains", "objective", *(f"RMSE {AXIS_LABELS[a]}" for a in AXES), "diverged"],
        rows,
        left=2,
    )


def _ablation_html(ab: dict[str, Any]) -> str:
    header = ["controller", "objective: start", "objective: tuned"]
    header += [f"{AXIS_LABELS[a]}: {g}" for a in AXES for g in ("start", "tuned")]
    rows = []
    for kind, sets in ab["table"].items():
        s, t = sets.get("start"), sets.get("tuned")
        cells = [fmt_number(s and s["objective"]), fmt_number(t and t["objective"])]
        for a in AXES:
            cells += [
                fmt_number(s and s["median_rmse"][a]),
                fmt_number(t and t["median_rmse"][a]),
            ]
        rows.append([kind, *cells])
    sentences = "".join(f"<li>{H.esc(s)}</li>" for s in ab["sentences"])
    return (
        '<div id="ablation-table">'
        + H.simple_table_html(header, rows)
        + "</div>"
        + (f'<ul class="diff" id="contributions">{sentences}</ul>' if sentences else "")
    )


def _wins_html(table: dict[str, Any]) -> str:
    wins = table.get("win_fractions") or {}
    kinds = list(wins)
    rows = [[a, *("—" if a == b else f"{wins[a][b]:.2f}" for b in kinds)] for a in kinds]
    return H.simple_table_html(["row beats column", *kinds], rows)


def _studies_html(table: dict[str, Any]) -> str:
    rows = []
    for kind, entry in table["controllers"].items():
        gains = entry["tuned"]["gains"]
        rows.append(
            [
                kind,
                ", ".join(f"{k} = {v:.4g}" for k, v in gains.items()),
                f"{kind}/summary.md, {kind}/best.toml, {kind}/study.db",
            ]
        )
    return H.simple_table_html(["controller", "tuned gains", "files"], rows, left=3)


def benchmark_html(table: dict[str, Any], ab: dict[str, Any], figures: list[FigureFile],
                   base: Path) -> str:  # fmt: skip
    """The benchmark report as one self-contained HTML document."""
    from .build import _report_provenance

    train, held = table["training_plants"], table["held_out_plants"]
    settings = (
        f"{table['trials']} trials per controller ({table.get('sampler', 'tpe')}) on the "
        f"training plants (runs {train[0]}–{train[1] - 1} of seed {table['seed']}); compared on "
        f"the held-out plants (runs {held[0]}–{held[1] - 1})."
    )
    header = f"<h1>rovtrack — benchmark on {H.esc(table['scenario'])}</h1><p>{H.esc(settings)}</p>"
    nav = [
        ("comparison", "Held out"),
        ("ablation", "Ablation"),
        ("wins", "Wins"),
        ("studies", "Studies"),
        ("provenance", "Provenance"),
    ]
    figs = {f.stem: f for f in figures}
    body = [
        '<section id="comparison"><h2>Held-out comparison</h2>'
        '<p class="lead">Objective: the median over the held-out plants of the mean of the four '
        "RMSEs (a diverged plant scores 1000). Median RMSE per axis over the plants on which the "
        "run held, with its percentile-bootstrap 95 % interval.</p>",
        _comparison_html(table),
        H.figure_html(figs["benchmark"], base) if "benchmark" in figs else "",
        "</section>",
        '<section id="ablation"><h2>Ablation: starting against tuned gains</h2>'
        '<p class="lead">Each controller with its starting gains (the paper\'s Table 2; the '
        "PIDs' bandwidth rule) and with the gains tuned on the training plants, on the same "
        "held-out plants; recomputed from the stored evaluations (heldout.csv). The "
        "contributions compare controllers that differ by one term.</p>",
        _ablation_html(ab),
        H.figure_html(figs["ablation"], base) if "ablation" in figs else "",
        "</section>",
        '<section id="wins"><h2>Paired win fractions (tuned gains)</h2>'
        '<p class="lead">The share of the held-out plants on which the row\'s controller scores '
        "lower than the column's.</p>",
        _wins_html(table),
        "</section>",
        '<section id="studies"><h2>Studies</h2>',
        _studies_html(table),
        "</section>",
        '<section id="provenance"><h2>Provenance</h2>',
        H.provenance_html(_report_provenance()),
        "</section>",
    ]
    footer = "Generated by rovtrack. Self-contained: figures are embedded; no network needed."
    return H.page(
        f"rovtrack — benchmark on {table['scenario']}", header, nav, "".join(body), footer
    )


def write_benchmark_report(out_dir: Path) -> Path:
    """Redraw ``DIR/ablation.png`` from ``DIR/heldout.csv`` and write ``DIR/report.html``.

    Raises
    ------
    RunDirectoryError
        ``out_dir`` holds no readable benchmark, or no ``heldout.csv``.
    """
    from ..tuning.ablation import ablation

    out_dir = Path(out_dir)
    table, frame = _load(out_dir)
    ab = ablation(frame)
    ablation_figure(ab, out_dir / "ablation.png")
    figures = [
        FigureFile(
            "benchmark",
            "Tuned controllers on the held-out plants",
            "Each plant's score (the mean of the four RMSEs), log scale.",
            [out_dir / "benchmark.png"],
        ),
        FigureFile(
            "ablation",
            "Ablation: median RMSE per axis, starting (open) against tuned (filled) gains",
            "Log scale; over the held-out plants on which the run held.",
            [out_dir / "ablation.png"],
        ),
    ]
    figures = [f for f in figures if f.png.is_file()]
    target = out_dir / "report.html"
    write_text(target, benchmark_html(table, ab, figures, out_dir))
    return target


def ablation_figure(ab: dict[str, Any], path: Path) -> None:
    """Median RMSE per axis (one panel each), per controller: the starting gains as an open
    circle, the tuned gains as a filled one, joined by a line (log scale); written to ``path``
    (PNG)."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    from ..tuning.ablation import _name

    kinds = list(ab["table"])
    colors = assign_colors(kinds)
    fig = Figure(figsize=(9.6, 3.7), layout="constrained")
    axes = fig.subplots(1, len(AXES))
    for ax, axis in zip(axes, AXES, strict=True):
        for x, (kind, color) in enumerate(zip(kinds, colors, strict=True)):
            start, tuned = (
                (ab["table"][kind].get(label) or {}).get("median_rmse", {}).get(axis)
                for label in ("start", "tuned")
            )
            if start is not None and tuned is not None:
                ax.plot([x, x], [start, tuned], color=color, lw=1.5)
            if start is not None:
                ax.plot(x, start, "o", ms=7, mfc="white", mec=color, mew=1.8)
            if tuned is not None:
                ax.plot(x, tuned, "o", ms=7, color=color)
        names = [_name(k) for k in kinds]
        ax.set_xticks(range(len(kinds)), names, rotation=45, ha="right", fontsize=8)
        ax.set_xlim(-0.6, len(kinds) - 0.4)
        ax.set_yscale("log")
        ax.grid(axis="y", which="both", color="0.9", lw=0.6)
        ax.set_title(f"median RMSE {'ψ [rad]' if axis == 'psi' else axis + ' [m]'}", fontsize=9)
    fig.legend(
        handles=[
            Line2D([], [], ls="", marker="o", mfc="white", mec="0.3", label="starting gains"),
            Line2D([], [], ls="", marker="o", color="0.3", label="tuned gains"),
        ],
        loc="outside upper center",
        ncols=2,
        fontsize=8,
    )
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=120)
    tmp.replace(path)
