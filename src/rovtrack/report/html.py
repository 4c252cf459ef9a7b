"""Self-contained HTML pages: figures embedded as base64 PNG, CSS inline, no network.

Nothing here refers to a remote resource; links are in-page anchors or relative paths to the
figure files written beside the page (the page works without them).
"""

from __future__ import annotations

import base64
import html
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .claims import FAILS, HOLDS, PARTLY, Claim
from .render import FigureFile
from .tables import fmt_number

CSS = """
:root { --ink:#1d2330; --muted:#5a6272; --line:#d9dde5; --bg:#f6f7f9; --card:#fff;
        --accent:#0072B2; --ok:#1b7f4b; --part:#a66300; --bad:#b2182b; }
* { box-sizing: border-box; }
body { margin:0; font:15px/1.55 system-ui, -apple-system, "Segoe UI", "DejaVu Sans", sans-serif;
       color:var(--ink); background:var(--bg); }
header { background:#12263f; color:#fff; padding:28px 40px 22px; }
header h1 { margin:0 0 6px; font-size:26px; }
header p { margin:2px 0; color:#c9d6e8; }
nav { background:#fff; border-bottom:1px solid var(--line); padding:8px 40px; position:sticky;
      top:0; z-index:2; }
nav a { margin-right:18px; color:var(--accent); text-decoration:none; font-weight:600; }
main { max-width:1240px; margin:0 auto; padding:10px 40px 40px; }
section { background:var(--card); border:1px solid var(--line); border-radius:8px;
          padding:18px 24px; margin:22px 0; }
h2 { margin:4px 0 12px; font-size:22px; border-bottom:2px solid var(--accent);
     padding-bottom:4px; }
h3 { margin:22px 0 8px; font-size:17px; }
p.lead { color:var(--muted); margin-top:0; }
.tablewrap { overflow-x:auto; max-width:100%; }
table { border-collapse:collapse; margin:8px 0 14px; font-variant-numeric:tabular-nums; }
th, td { border:1px solid var(--line); padding:4px 9px; text-align:right; }
.tablewrap table { font-size:14px; }
th { background:#eef1f6; }
td.name, th.name { text-align:left; }
tr.group td { background:#f3f5f9; font-weight:700; text-align:left; }
td.paper { color:var(--muted); }
td.best { font-weight:700; }
.verdict { display:inline-block; padding:1px 8px; border-radius:10px; color:#fff;
           font-size:12px; font-weight:700; white-space:nowrap; }
.v-holds { background:var(--ok); } .v-partly { background:var(--part); }
.v-fails { background:var(--bad); }
figure { margin:18px 0 26px; }
figure img { max-width:100%; height:auto; border:1px solid var(--line); border-radius:4px;
             background:#fff; }
figcaption { color:var(--ink); margin-top:6px; max-width:1000px; }
figcaption b { display:block; }
figcaption .files { color:var(--muted); font-size:13px; }
figcaption .files a { color:var(--muted); }
dl.prov { display:grid; grid-template-columns:max-content 1fr; gap:3px 16px; margin:6px 0; }
dl.prov dt { font-weight:600; } dl.prov dd { margin:0; font-family:ui-monospace, monospace; }
pre { background:#f3f5f9; border:1px solid var(--line); padding:10px 12px; overflow:auto;
      font-size:13px; border-radius:4px; }
details summary { cursor:pointer; font-weight:600; margin:6px 0; }
ul.diff li { margin:4px 0; }
footer { text-align:center; color:var(--muted); font-size:13px; padding:10px 0 30px; }
"""


def esc(text: Any) -> str:
    """HTML-escape ``text`` (``None`` becomes an em dash)."""
    return "—" if text is None else html.escape(str(text), quote=True)


def page(title: str, header: str, nav: Sequence[tuple[str, str]], body: str, footer: str) -> str:
    """A whole HTML document with the inline stylesheet.

    Parameters
    ----------
    title : str
        The document title (escaped here).
    header : str
        HTML of the banner.
    nav : sequence of (anchor, text)
        In-page navigation links.
    body, footer : str
        HTML of the main part and the footer.
    """
    links = "".join(f'<a href="#{esc(a)}">{esc(t)}</a>' for a, t in nav)
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{esc(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n"
        f"<header>{header}</header>\n<nav>{links}</nav>\n<main>\n{body}\n</main>\n"
        f"<footer>{footer}</footer>\n</body>\n</html>\n"
    )


def figure_html(fig: FigureFile, relative_to: Path | None = None) -> str:
    """A ``<figure>`` with the PNG embedded as base64 and a caption naming the files."""
    data = base64.b64encode(fig.png.read_bytes()).decode("ascii")
    files = ""
    if relative_to is not None:
        links = []
        for p in fig.paths:
            rel = Path(os.path.relpath(p, relative_to)).as_posix()
            links.append(f'<a href="{esc(rel)}">{esc(rel)}</a>')
        files = f'<br><span class="files">files: {" · ".join(links)}</span>'
    return (
        f'<figure id="{esc(fig.stem)}">'
        f'<img alt="{esc(fig.title)}" src="data:image/png;base64,{data}">'
        f"<figcaption><b>{esc(fig.title)}</b>{esc(fig.caption)}{files}</figcaption></figure>"
    )


def comparison_table_html(
    caption: str, kinds_names: Sequence[str], rows: Sequence[Mapping[str, Any]]
) -> str:
    """Table 3/4 style: per controller a *paper* and a *rovtrack* column; best per row bold."""
    head1 = '<th class="name" rowspan="2"></th>' + "".join(
        f'<th colspan="2">{esc(n)}</th>' for n in kinds_names
    )
    head2 = "".join("<th>paper</th><th>rovtrack</th>" for _ in kinds_names)
    out = [
        f"<table><caption>{esc(caption)}</caption><thead><tr>{head1}</tr>"
        f"<tr>{head2}</tr></thead><tbody>"
    ]
    group = None
    for row in rows:
        if row["group"] != group:
            group = row["group"]
            out.append(
                f'<tr class="group"><td colspan="{1 + 2 * len(kinds_names)}">{esc(group)}</td></tr>'
            )
        cells = []
        for i, (p, o) in enumerate(row["cells"]):
            pc = "paper best" if row["best_paper"] == i and row["group"] == "RMSE" else "paper"
            oc = "best" if row["best_ours"] == i and row["group"] == "RMSE" else ""
            cells.append(
                f'<td class="{pc}">{esc(fmt_number(p))}</td>'
                f'<td class="{oc}">{esc(fmt_number(o))}</td>'
            )
        out.append(f'<tr><td class="name">{esc(row["axis"])}</td>{"".join(cells)}</tr>')
    out.append("</tbody></table>")
    return '<div class="tablewrap">' + "".join(out) + "</div>"


def simple_table_html(
    header: Sequence[str],
    rows: Iterable[Sequence[Any]],
    caption: str | None = None,
    left: int = 1,
) -> str:
    """A plain table; the first ``left`` columns (text) are left-aligned, the rest right."""
    cap = f"<caption>{esc(caption)}</caption>" if caption else ""
    th = "".join(
        f'<th class="name">{esc(h)}</th>' if i < left else f"<th>{esc(h)}</th>"
        for i, h in enumerate(header)
    )
    body = "".join(
        "<tr>"
        + "".join(
            f'<td class="name">{esc(c)}</td>' if i < left else f"<td>{esc(c)}</td>"
            for i, c in enumerate(row)
        )
        + "</tr>"
        for row in rows
    )
    return (
        f'<div class="tablewrap"><table>{cap}<thead><tr>{th}</tr></thead>'
        f"<tbody>{body}</tbody></table></div>"
    )


_VERDICT_CLASS = {HOLDS: "v-holds", PARTLY: "v-partly", FAILS: "v-fails"}


def claims_table_html(claims: Sequence[Claim]) -> str:
    """The paper's claims, each with our verdict and the numbers behind it."""
    rows = []
    for c in claims:
        cls = _VERDICT_CLASS.get(c.verdict, "v-partly")
        rows.append(
            f'<tr><td class="name">{esc(c.scenario)}</td><td class="name">{esc(c.source)}</td>'
            f'<td class="name">{esc(c.statement)}</td>'
            f'<td class="name"><span class="verdict {cls}">{esc(c.verdict)}</span></td>'
            f'<td class="name">{esc(c.evidence)}</td></tr>'
        )
    return (
        '<div class="tablewrap"><table><thead><tr><th class="name">scenario</th>'
        '<th class="name">paper</th>'
        '<th class="name">the paper says</th><th class="name">in rovtrack</th>'
        '<th class="name">numbers</th></tr></thead><tbody>'
        + "".join(rows)
        + "</tbody></table></div>"
    )


def provenance_html(items: Sequence[tuple[str, Any]]) -> str:
    """A definition list of provenance facts."""
    return (
        '<dl class="prov">'
        + "".join(f"<dt>{esc(k)}</dt><dd>{esc(v)}</dd>" for k, v in items)
        + "</dl>"
    )


def scenario_files_html(files: Sequence[tuple[str, str]]) -> str:
    """The scenario files' text, each in a collapsible block."""
    return "".join(
        f"<details><summary>{esc(name)}</summary><pre>{esc(text)}</pre></details>"
        for name, text in files
    )
