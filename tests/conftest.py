"""Shared fixtures: the default vehicle, its model, and scenario-file helpers."""

from __future__ import annotations

import os
import textwrap
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

from rovtrack.vehicle import VehicleModel, load_preset


@pytest.fixture(scope="session")
def haima():
    return load_preset("haima")


@pytest.fixture(scope="session")
def model(haima):
    return VehicleModel.from_params(haima.params)


@pytest.fixture
def write_scenario(tmp_path):
    """Write a scenario TOML (dedented) into tmp_path and return its path."""

    def write(text: str, name: str = "scenario.toml") -> Path:
        path = tmp_path / name
        path.write_text(textwrap.dedent(text), encoding="utf-8")
        return path

    return write
