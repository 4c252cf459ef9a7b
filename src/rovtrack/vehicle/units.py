"""The unit each vehicle-file parameter is written in, checked (rovtrack converts no units).

Every ``[parameters]`` entry carries a ``unit`` string. rovtrack computes in SI only, so a
unit is checked, not converted: a scalar parameter's unit must be its SI unit (a few spellings
of it are accepted, e.g. ``"kg m^2"``, ``"kg*m^2"``, ``"kg·m²"``); a vector or matrix that
mixes forces and moments (``M_A``, the damping) may describe its units in words, but every unit
it names must be an SI one. ``unit = "lb"`` is refused, naming the unit expected.
"""

from __future__ import annotations

import re

#: The SI unit of each scalar parameter (4-DoF form and the 6-DoF scalars), and the spellings
#: of the same unit that are accepted (after :func:`normalized`).
SCALAR_UNITS: dict[str, tuple[str, ...]] = {
    "m": ("kg",),
    "Iz": ("kg m^2",),
    "Xud": ("kg",),
    "Yvd": ("kg",),
    "Zwd": ("kg",),
    "Nrd": ("kg m^2",),
    "Xu": ("N s/m", "kg/s"),
    "Yv": ("N s/m", "kg/s"),
    "Zw": ("N s/m", "kg/s"),
    "Nr": ("N m s", "kg m^2/s"),
    "Xuu": ("N s^2/m^2", "kg/m"),
    "Yvv": ("N s^2/m^2", "kg/m"),
    "Zww": ("N s^2/m^2", "kg/m"),
    "Nrr": ("N m s^2", "kg m^2"),
    "W_minus_B": ("N",),
    "W": ("N",),
    "B": ("N",),
    "volume": ("m^3",),
    "rho": ("kg/m^3",),
    "g": ("m/s^2",),
    "inertia": ("kg m^2",),
    "r_g": ("m",),
    "r_b": ("m",),
}
#: Parameters whose entries mix units (forces and moments): their unit is free text whose unit
#: words must all be SI (:data:`SI_WORDS`).
MIXED_UNITS = ("M_A", "linear_damping", "quadratic_damping")
#: The unit symbols and words a mixed description may use.
SI_WORDS = frozenset({"kg", "m", "s", "N", "SI", "forces", "moments", "force", "moment", "rad"})

_SUPERSCRIPTS = str.maketrans({"²": "^2", "³": "^3"})


def normalized(unit: str) -> str:
    """``unit`` with ``*``, ``·`` and runs of spaces as one space, ``²``/``³`` as ``^2``/``^3``."""
    text = unit.translate(_SUPERSCRIPTS).replace("·", " ").replace("*", " ")
    return " ".join(text.split())


def unit_problem(key: str, unit: str) -> str | None:
    """Why ``unit`` is not the unit of parameter ``key`` (None: it is)."""
    if key in MIXED_UNITS:
        words = set(re.findall(r"[A-Za-z]+", unit))
        foreign = sorted(words - SI_WORDS)
        if foreign:
            return f"expected SI units (kg, m, s, N), got {unit!r} ({', '.join(foreign)})"
        return None
    expected = SCALAR_UNITS.get(key)
    if expected is None or normalized(unit) in expected:
        return None
    return f"expected the unit {expected[0]!r} (SI; rovtrack converts no units), got {unit!r}"
