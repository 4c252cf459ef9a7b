"""The report's section on the comparison in a realistic ocean (``reproduce --realistic``).

Reads ``DIR/realistic/metrics.json`` (one run per scenario and controller, as the paper's) and
``DIR/realistic/realism.json`` (the paired Monte Carlo study of :mod:`rovtrack.realism`), draws
two figures (what the controller saw in scenario B; median score per controller, paper mode
beside realism) and says, in words, whether the paper's ordering survives.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import partial
from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from ..axes import AXES
from ..store.storage import read_json_if_present
from . import html as H
from . import style
from .render import FigureFile, FigureJob, render
from .tables import fmt_number


def _read(path: Path) -> dict[str, Any] | None:
    """The JSON object at ``path``; None when it does not exist (the section is optional: only
    ``reproduce --realistic`` writes it); a damaged file is a RunDirectoryError naming it."""
    return read_json_if_present(path.parent, path.name)


def verdict_lines(study: dict[str, Any]) -> list[str]:
    """One sentence per scenario: the median scores, the wins, whether the ordering holds."""
    lines = [
        f"Monte Carlo, {study['runs']} paired plants (seed {study['seed']}), score = "
        f"{study['score']}:"
    ]
    for label, entry in study["scenarios"].items():
        for mode in ("paper", "realistic"):
            s = entry[mode]
            parts = ", ".join(
                f"{k} {c['median_score']:.3f} (wins {100 * c['wins']:.0f} %"
                + (f", {c['diverged']} diverged" if c["diverged"] else "")
                + ")"
                for k, c in s["controllers"].items()
            )
            holds = "holds" if s["ordering_holds"] else "does not hold"
            lines.append(
                f"  {label} {mode:9} ({s['scenario']}): median {parts}; NDO-STDSMC <= STDSMC < "
                f"DSMC {holds}"
            )
        for effect, s in entry.get("effects", {}).items():
            best = max(s["controllers"], key=lambda k: s["controllers"][k]["wins"])
            holds = "holds" if s["ordering_holds"] else "does not hold"
            lines.append(
                f"  {label} {effect}: the ordering {holds}; {best} wins "
                f"{100 * s['controllers'][best]['wins']:.0f} % of the plants"
            )
    return lines


#: The bars of the figure: (label, where in a scenario's entry, fill colour, hatch).
_BARS = (
    ("paper mode", ("paper",), "0.80", ""),
    ("lag only", ("effects", "lag only"), "0.62", ""),
    ("current only", ("effects", "current only"), "0.45", ""),
    ("sensors only", ("effects", "sensors only"), "0.28", ""),
    ("all: the realistic twin", ("realistic",), "0.10", "//"),
)


def _summary_at(entry: dict[str, Any], where: tuple[str, ...]) -> dict[str, Any] | None:
    for key in where:
        entry = entry.get(key) if isinstance(entry, dict) else None
        if entry is None:
            return None
    return entry


def study_figure(study: dict[str, Any]) -> Figure:
    """Median score per controller: paper mode, one effect at a time, and all effects."""
    from ..control.registry import PAPER_CONTROLLERS

    labels = list(study["scenarios"])
    with style.context():
        fig = Figure(figsize=(11.0, 4.4), layout="constrained")
        axes = fig.subplots(1, len(labels), squeeze=False)[0]
        bars = [b for b in _BARS if _summary_at(study["scenarios"][labels[0]], b[1]) is not None]
        width = 0.8 / len(bars)
        for ax, label in zip(axes, labels, strict=True):
            entry = study["scenarios"][label]
            for m, (name, where, color, hatch) in enumerate(bars):
                summary = _summary_at(entry, where)
                values = [summary["controllers"][k]["median_score"] for k in PAPER_CONTROLLERS]
                xs = [i + (m - (len(bars) - 1) / 2) * width for i in range(len(PAPER_CONTROLLERS))]
                ax.bar(
                    xs, values, width, label=name, color=color, hatch=hatch, edgecolor="black",
                    linewidth=0.6,
                )  # fmt: skip
            ax.set_xticks(range(len(PAPER_CONTROLLERS)), list(PAPER_CONTROLLERS))
            ax.set_title(f"scenario {label}")
            ax.set_ylabel("median of the mean RMSE (m, rad)")
        handles, names = axes[0].get_legend_handles_labels()
        fig.legend(handles, names, loc="outside lower center", ncols=len(bars), frameon=False)
    return fig


#: Title of the navigation figure of the section.
_NAVIGATION_TITLE = "Scenario B in the realistic ocean: what NDO-STDSMC saw"


def _navigation(result, title: str) -> Figure:
    from .figures import navigation_figure

    return navigation_figure(result, title)


def realistic_figure_jobs(directory: Path) -> list[FigureJob]:
    """The section's figures, to draw with the report's others (:func:`.render.render`).

    Scenario B's run of NDO-STDSMC in the realistic ocean, what the controller saw beside the
    truth (``realism-navigation``, when ``directory/runs/B/ndo-stdsmc`` has sensors), and the
    Monte Carlo study's scores (``realism``, when ``directory/realism.json`` exists).
    """
    from .runset import load_run

    directory = Path(directory)
    jobs = []
    single = _read(directory / "metrics.json")
    if single is not None and "ndo-stdsmc" in single.get("B", {}):
        run = load_run(directory / "runs" / "B" / "ndo-stdsmc").result  # damaged: an error
        if run.eta_meas is not None:
            jobs.append(
                FigureJob(
                    "realism-navigation",
                    _NAVIGATION_TITLE,
                    "Left: the desired path, the true path and the position the controller was "
                    "given (the dead-reckoning estimate from the DVL, corrected by the 1 Hz USBL "
                    "fixes). Right: the navigation's position error over time.",
                    partial(_navigation, run, _NAVIGATION_TITLE),
                    weight=2.0,
                )
            )
    study = _read(directory / "realism.json")
    if study is not None:
        jobs.append(
            FigureJob(
                "realism",
                "Paper mode, one effect at a time, and the realistic ocean",
                f"Median over {study['runs']} paired Monte Carlo plants of the mean of the four "
                "RMSEs, per controller: paper mode, then the realistic twin's thruster lag, "
                "current and navigation sensors one at a time, then all of them (hatched). "
                "Without the navigation filter the super-twisting controllers are off this scale "
                "(see the table).",
                partial(study_figure, study),
            )
        )
    return jobs


def realistic_section(
    directory: Path, base: Path, figures: Mapping[str, FigureFile] | None = None
) -> str:
    """The section, or "" when ``reproduce --realistic`` did not run (no ``directory``).

    ``figures`` are the saved :func:`realistic_figure_jobs` by stem; without them the section
    draws its figures itself, into ``base/figures``.
    """
    single = _read(directory / "metrics.json")
    study = _read(directory / "realism.json")
    if single is None and study is None:
        return ""
    if figures is None:
        drawn = render(realistic_figure_jobs(directory), Path(base) / "figures", workers=1)
        figures = {f.stem: f for f in drawn}
    parts = [
        '<section id="realistic"><h2>The comparison in a realistic ocean</h2>'
        '<p class="lead">The paper\'s scenarios with what a real ROV meets: thrusters with a '
        "0.05 s lag, a 0.3 m/s current, USBL (1 Hz, 0.16 m, 0.5 s late), depth, AHRS, DVL "
        "(5 Hz) and gyro sensors, with a dead-reckoning filter between the sensors and the "
        "controller (<code>scenario-a-real</code>, <code>scenario-b-real</code>; "
        "docs/ocean.md).</p>"
    ]
    if single is not None:
        rows = []
        for label, by_kind in single.items():
            for kind, m in by_kind.items():
                rmse = m.get("rmse", {})
                rows.append([f"{label} / {kind}", *(fmt_number(rmse.get(a)) for a in AXES)])
        parts.append("<h3>One run each (the scenario files' own plant)</h3>")
        parts.append(H.simple_table_html(["run", *(f"RMSE {a}" for a in AXES)], rows))
        nav = figures.get("realism-navigation")
        if nav is not None:
            parts.append(H.figure_html(nav, base))
    if study is not None:
        parts += _study_part(study, figures, base)
    parts.append("</section>")
    return "".join(parts)


def _study_part(study: dict[str, Any], figures: Mapping[str, FigureFile], base: Path) -> list[str]:
    """The section's paired Monte Carlo study: the table, one effect at a time, the verdicts."""
    from ..control.registry import PAPER_CONTROLLERS

    parts = ["<h3>Paired Monte Carlo: paper mode against realism</h3>"]
    rows = []
    for label, entry in study["scenarios"].items():
        for mode in ("paper", "realistic"):
            s = entry[mode]
            for kind, c in s["controllers"].items():
                rows.append(
                    [
                        f"{label} {mode} / {kind}",
                        *(fmt_number(c["median_rmse"][a]) for a in AXES),
                        fmt_number(c["median_score"]),
                        f"{100 * c['wins']:.0f} %",
                        str(c["diverged"]),
                    ]
                )
    header = ["plants", *(f"median RMSE {a}" for a in AXES), "median score", "wins", "div."]
    parts.append(H.simple_table_html(header, rows))
    effect_rows = []
    for label, entry in study["scenarios"].items():
        for effect, s in entry.get("effects", {}).items():
            c = s["controllers"]
            effect_rows.append(
                [
                    f"{label}: {effect}",
                    *(fmt_number(c[k]["median_score"]) for k in PAPER_CONTROLLERS),
                    *(f"{100 * c[k]['wins']:.0f} %" for k in PAPER_CONTROLLERS),
                    "yes" if s["ordering_holds"] else "no",
                ]
            )
    if effect_rows:
        parts.append("<h3>One effect at a time (same plants)</h3>")
        head = [
            "effect",
            *(f"median score {k}" for k in PAPER_CONTROLLERS),
            *(f"wins {k}" for k in PAPER_CONTROLLERS),
            "ordering holds",
        ]
        parts.append(H.simple_table_html(head, effect_rows))
    items = "".join(f"<li>{H.esc(line)}</li>" for line in verdict_lines(study)[1:])
    parts.append(f"<ul>{items}</ul>")
    if "realism" in figures:
        parts.append(H.figure_html(figures["realism"], base))
    return parts
