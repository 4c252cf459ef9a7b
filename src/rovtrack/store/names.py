"""Names of output directories made from scenario and controller names.

A scenario's ``name`` and a controller's kind become directory names under ``results/`` when
no ``--out`` is given. Whatever they hold, the directory they name stays inside the output
root: :func:`path_component` makes one safe directory name of any string.
"""

from __future__ import annotations

import re

#: The longest directory name made from a scenario or controller name (characters); a longer
#: name keeps its start. Most file systems allow 255 bytes per name.
MAX_COMPONENT = 100

_UNSAFE = re.compile(r"[/\\\x00-\x1f\x7f]")


def path_component(name: str) -> str:
    """``name`` as one directory name: path separators (``/``, ``\\``) and control characters
    become ``_``, a leading ``.`` (``..``, hidden names) becomes ``_``, surrounding spaces are
    dropped, at most :data:`MAX_COMPONENT` characters; an empty result is ``_``.

    A name that is already safe (``scenario-b``, ``ndo-stdsmc``) is returned unchanged.
    """
    safe = _UNSAFE.sub("_", name).strip()[:MAX_COMPONENT]
    if safe.startswith("."):
        safe = "_" + safe[1:]
    return safe or "_"
