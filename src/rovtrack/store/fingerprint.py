"""What a result was computed from: a scenario's content, its resolved vehicle, and every file
it reads, as JSON-able values and hashes.

A Monte Carlo campaign records them in ``campaign.json`` and refuses ``--resume`` after any
change; a run directory records them in ``run.json`` (and keeps a copy of every file read).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path
from typing import Any

from ..scenario import Scenario


def scenario_fingerprint(scenario: Scenario) -> str:
    """SHA-256 of the scenario's parsed content (formatting and comments do not count)."""
    text = json.dumps(scenario.raw, sort_keys=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _plain(value: Any) -> Any:
    """Dataclasses, tuples and numpy values as JSON-able dicts, lists and numbers."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return _plain(value.tolist())
    return value


def vehicle_identity(scenario: Scenario) -> dict[str, Any]:
    """The resolved nominal vehicle: its name, every parameter value and every thruster.

    Whatever the vehicle came from (a preset, a file, overrides in the scenario), two campaigns
    share this only if their vehicles are equal.
    """
    vehicle = scenario.vehicle
    return {
        "name": vehicle.name,
        "parameters": _plain(vehicle.params),
        "thrusters": _plain(vehicle.thrusters),
    }


def _file_sha256(path: Path) -> str | None:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def scenario_files(scenario: Scenario) -> dict[str, dict[str, Any]]:
    """Every file the scenario reads, by role (``scenario``, ``vehicle``): path and SHA-256."""
    source = Path(scenario.source)
    files = {"scenario": {"path": str(source), "sha256": _file_sha256(source)}}
    vehicle_file = scenario.spec.vehicle.file
    if vehicle_file is not None:
        path = Path(vehicle_file)
        if not path.is_absolute():
            path = source.parent / path
        files["vehicle"] = {"path": str(path), "sha256": _file_sha256(path)}
    return files


def identity_hash(identity: dict[str, Any]) -> str:
    """SHA-256 of a campaign identity (recorded in every chunk's checksum sidecar)."""
    text = json.dumps(identity, sort_keys=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()
