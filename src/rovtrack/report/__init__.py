"""Figures and reports: the paper's Figs. 4–11, Tables 3–4 and a self-contained HTML report.

- :mod:`.style` — colours per controller, fonts (shared by every rovtrack figure);
- :mod:`.figures` — one function per figure kind, returning a matplotlib ``Figure``;
- :mod:`.plans` — which figures a report draws, with titles and captions;
- :mod:`.render` — saving PNG + PDF/SVG;
- :mod:`.claims`, :mod:`.tables`, :mod:`.html` — the report's checks, tables and HTML;
- :mod:`.build` — the reproduction report, per-run figures and comparisons;
- :mod:`.commands` — the ``plot``, ``compare`` and ``report`` CLI commands.
"""

from .build import (
    build_reproduction_report,
    plan_reproduction,
    plan_runs,
    write_comparison,
    write_reproduction_report,
    write_run_figures,
)

__all__ = [
    "build_reproduction_report",
    "plan_reproduction",
    "plan_runs",
    "write_comparison",
    "write_reproduction_report",
    "write_run_figures",
]
