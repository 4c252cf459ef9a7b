"""Scenario files: the strict TOML format and the closed loops they describe."""

from .build import (
    Scenario,
    builtin_path,
    builtin_scenarios,
    resolve_scenario_path,
)
from .loading import load_scenario

__all__ = [
    "Scenario",
    "builtin_path",
    "builtin_scenarios",
    "load_scenario",
    "resolve_scenario_path",
]
