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


_MISSING = object()


def _short(value: Any) -> str:
    from ..validation import short_repr

    return "none" if value is _MISSING or value is None else short_repr(value, 40)


def differences(old: Any, new: Any, recorder: str, name: str = "") -> list[str]:
    """What differs between two identities (``old`` as recorded by the ``recorder``, e.g. a
    ``"campaign"`` or a ``"study"``, and ``new``), as dotted key paths with both values, e.g.
    ``runs (campaign: 1000, now: 2000)``; a changed file is named by its path."""
    if old == new:
        return []
    if isinstance(old, dict) and isinstance(new, dict):
        out: list[str] = []
        for key in sorted(set(old) | set(new), key=str):
            sub = f"{name}.{key}" if name else str(key)
            a, b = old.get(key, _MISSING), new.get(key, _MISSING)
            if key == "sha256" and a != b:
                path = new.get("path") or old.get("path") or name
                out.append(f"{name or 'content'} (the content of {path} changed)")
            elif key == "path" and "sha256" in new and old.get("sha256") != new.get("sha256"):
                continue  # reported with the content
            else:
                out += differences(a, b, recorder, sub)
        return out
    if isinstance(old, list) and isinstance(new, list) and len(old) == len(new):
        out = []
        for i, (a, b) in enumerate(zip(old, new, strict=True)):
            out += differences(a, b, recorder, f"{name}[{i}]")
        return out
    if old is _MISSING:
        return [f"{name} (not recorded by the {recorder}, which an older rovtrack started)"]
    return [f"{name} ({recorder}: {_short(old)}, now: {_short(new)})"]


def listed(items: list[str], limit: int = 6) -> str:
    """The first ``limit`` of ``items``, comma-separated, and how many more."""
    more = f", and {len(items) - limit} more" if len(items) > limit else ""
    return ", ".join(items[:limit]) + more
