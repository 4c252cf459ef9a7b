"""Lazy package exports (PEP 562), so importing a light submodule does not load heavy siblings.

The CLI imports ``rovtrack.report.commands`` and ``rovtrack.montecarlo.commands`` at start-up;
their packages export names from modules that import matplotlib, pandas and dask.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any


def lazy_exports(package: str, exports: dict[str, str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` that imports ``package.<exports[name]>`` when ``name`` is used."""

    def __getattr__(name: str) -> Any:
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(f"{package}.{module}"), name)

    return __getattr__
