"""Figures and reports: the paper's Figs. 4–11, Tables 3–4 and a self-contained HTML report.

- :mod:`.style` — colours per controller, fonts (shared by every rovtrack figure);
- :mod:`.figures` — one function per figure kind, returning a matplotlib ``Figure``;
- :mod:`.plans` — which figures a report draws, with titles and captions;
- :mod:`.render` — saving PNG + PDF/SVG;
- :mod:`.claims`, :mod:`.tables`, :mod:`.html` — the report's checks, tables and HTML;
- :mod:`.build` — the reproduction report, per-run figures and comparisons;
- :mod:`.commands` — the ``plot``, ``compare`` and ``report`` CLI commands.
"""

from __future__ import annotations

from .._lazy import lazy_exports

_EXPORTS: dict[str, str] = {
    "build_reproduction_report": "build",
    "plan_reproduction": "build",
    "plan_runs": "build",
    "write_comparison": "build",
    "write_reproduction_report": "build",
    "write_run_figures": "build",
}

__all__ = sorted(_EXPORTS)

__getattr__ = lazy_exports(__name__, _EXPORTS)
