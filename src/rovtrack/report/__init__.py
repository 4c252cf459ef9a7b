"""Figures and reports: the paper's Figs. 4–11, Tables 3–4 and a self-contained HTML report.

- :mod:`.style` — colours per controller, fonts (shared by every rovtrack figure);
- :mod:`.figures` — one function per figure kind, returning a matplotlib ``Figure``;
- :mod:`.plans` — which figures a report draws, with titles and captions;
- :mod:`.render` — drawing figure sets (in worker processes); :mod:`.saving` — PNG + PDF/SVG;
- :mod:`.claims`, :mod:`.tables`, :mod:`.html` — the report's checks, tables and HTML;
- :mod:`.build` — the reproduction report; :mod:`.compare` — per-run figures and comparisons;
- :mod:`.benchmark`, :mod:`.montecarlo` — a benchmark's report, a Monte Carlo table's figures;
- :mod:`.commands` — the ``plot``, ``compare`` and ``report`` CLI commands.
"""

from __future__ import annotations

from .._lazy import lazy_exports

_EXPORTS: dict[str, str] = {
    "build_reproduction_report": "build",
    "plan_reproduction": "build",
    "plan_runs": "compare",
    "write_comparison": "compare",
    "write_reproduction_report": "build",
    "write_run_figures": "compare",
}

__all__ = sorted(_EXPORTS)

__getattr__ = lazy_exports(__name__, _EXPORTS)
