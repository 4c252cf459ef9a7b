"""A run directory keeps every file its scenario read, so that it can be run again from itself.

``rovtrack run`` copies the scenario file into ``DIR/scenario.toml``. A scenario on a vehicle
file (``[vehicle] file = "rov.toml"``) also reads that file: it is kept as
``DIR/files/rov.toml`` and the copy's ``file`` value is changed to point at it, so that
``rovtrack run DIR/scenario.toml`` runs the same vehicle wherever ``DIR`` is moved. The change
is made in the text (comments and layout stay) and checked by parsing the result: it must
differ from the original in that one value only.
"""

from __future__ import annotations

import copy
import json
import re
from dataclasses import dataclass, field
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

#: The folder of a run directory that holds the files the scenario read.
KEPT_DIR = "files"

#: A ``file = "..."`` (or ``'...'``) assignment: where the vehicle file's value may be written.
_FILE_VALUE = re.compile(r"""\bfile\s*=\s*("(?:[^"\\\n]|\\.)*"|'[^'\n]*')""")


@dataclass(frozen=True)
class KeptFiles:
    """What a run directory keeps of its scenario.

    Attributes
    ----------
    scenario_text : the text of ``DIR/scenario.toml``.
    copies : name under ``DIR/files/`` -> the file it copies.
    self_contained : False when the vehicle file's value could not be rewritten (the copy is
        kept, but ``DIR/scenario.toml`` still names the original path).
    """

    scenario_text: str
    copies: dict[str, Path] = field(default_factory=dict)
    self_contained: bool = True


def _pointing_at(text: str, value: str) -> str | None:
    """``text`` with ``[vehicle] file`` set to ``value``, or None if no rewrite is exact."""
    try:
        expected = tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return None
    expected = copy.deepcopy(expected)
    if not isinstance(expected.get("vehicle"), dict) or "file" not in expected["vehicle"]:
        return None
    expected["vehicle"]["file"] = value
    for match in _FILE_VALUE.finditer(text):
        candidate = text[: match.start(1)] + json.dumps(value) + text[match.end(1) :]
        try:
            if tomllib.loads(candidate) == expected:
                return candidate
        except tomllib.TOMLDecodeError:
            continue
    return None


def kept_files(scenario) -> KeptFiles:
    """The scenario text and the files a run directory of ``scenario`` keeps."""
    source = Path(scenario.source)
    text = source.read_text(encoding="utf-8")
    vehicle_file = scenario.spec.vehicle.file
    if vehicle_file is None:
        return KeptFiles(text)
    path = Path(vehicle_file)
    if not path.is_absolute():
        path = source.parent / path
    name = path.name
    rewritten = _pointing_at(text, f"{KEPT_DIR}/{name}")
    return KeptFiles(rewritten or text, {name: path}, rewritten is not None)
