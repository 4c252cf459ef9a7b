"""TOML fuzzing helpers shared by the fuzz tests: a serializer of parsed files back to TOML,
the key paths of a parsed file, and hypothesis strategies of hostile values."""

from __future__ import annotations

import json
import math
import re
from typing import Any

from hypothesis import strategies as st

_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(k: str) -> str:
    return k if _BARE.match(k) else to_toml_value(k)


def to_toml_value(v: Any) -> str:
    """A TOML inline value (tables become inline tables)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):  # TOML basic string: JSON's escapes, and DEL escaped too
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(v, list):
        return "[" + ", ".join(to_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {to_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(data: dict[str, Any]) -> str:
    return "".join(f"{_key(k)} = {to_toml_value(v)}\n" for k, v in data.items())


def paths(value: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path (dict keys and list indices) inside a parsed file."""
    out = []
    if isinstance(value, dict):
        for k, v in value.items():
            out.append((*prefix, k))
            out += paths(v, (*prefix, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out.append((*prefix, i))
            out += paths(v, (*prefix, i))
    return out


# fmt: off
NUMBERS = st.sampled_from(
    [0, -1, 1, 0.0, -0.0, 1e308, -1e308, 1e-308, 5e-324, 1e-300, 1e300, 1e9, 1e6, 1e-9,
     math.nan, math.inf, -math.inf, 2**63, -(2**63), 2**64, 10**400, 1, 3, 4, 5, 7, 1e-3]
)
SCALARS = st.one_of(
    NUMBERS,
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.booleans(),
    st.text(max_size=20),
    st.sampled_from(["", "paper-a", "paper-b", "waypoints", "sinusoid", "constant", "cable-tms",
                     "dsmc", "stdsmc", "ndo-stdsmc", "haima", "body", "inertial", "normal",
                     "uniform", "pinv-clip", "redistributed", "conditional", "é∂ß🚀", "\u0000",
                     "../../etc/passwd", "x" * 300]),
)
VALUES = st.recursive(
    SCALARS,
    lambda inner: st.one_of(
        st.lists(inner, max_size=9), st.dictionaries(st.text(max_size=8), inner, max_size=4)
    ),
    max_leaves=12,
)
# fmt: on


def nested(depth: int) -> Any:
    value: Any = 0.0
    for _ in range(depth):
        value = [value]
    return value
