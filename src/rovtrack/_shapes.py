"""Shape checks for the Python shells around the laws.

The laws index their arrays without bounds checks (numba's default), so a shell checks what a
caller hands it before passing it on: a wrong length is a ``ValueError`` naming the argument,
never a silent read past the end of an array.
"""

from __future__ import annotations

import numpy as np


def vector(values, size: int, name: str) -> np.ndarray:
    """``values`` as a float array of exactly ``size`` entries (a copy)."""
    a = np.array(values, dtype=float)
    if a.shape != (size,):
        raise ValueError(f"{name}: expected {size} numbers, got shape {a.shape}")
    return a


class Block:
    """A packed block declared once: an ordered list of named fields ``(name, size)`` laid end
    to end in one float array.

    The offsets follow from the sizes (:attr:`offsets`, in declaration order) and a module
    binds them to plain int constants, ``PREFIX + NAME.upper()`` (e.g. ``P_GAMMA1``), which the
    compiled laws read as numbers (numba freezes module globals: no cost per step).
    :meth:`pack` builds the block from one value per field, so the packing cannot drift from
    the offsets; ``tests/test_layouts.py`` checks every block's constants against its fields.
    """

    def __init__(self, prefix: str, *fields: tuple[str, int]) -> None:
        self.prefix = prefix
        self.sizes: dict[str, int] = {}
        self.offset: dict[str, int] = {}
        at = 0
        for name, size in fields:
            if name in self.sizes:
                raise ValueError(f"field {name!r} declared twice")
            if int(size) != size or size < 0:
                raise ValueError(f"field {name!r}: size {size!r} is not a count")
            self.sizes[name] = int(size)
            self.offset[name] = at
            at += int(size)
        #: Floats of the whole block.
        self.size = at

    @property
    def names(self) -> tuple[str, ...]:
        """The fields' names, in order."""
        return tuple(self.sizes)

    @property
    def offsets(self) -> tuple[int, ...]:
        """The fields' offsets, in declaration order (a module unpacks them into constants)."""
        return tuple(self.offset.values())

    def constants(self) -> dict[str, int]:
        """``PREFIX + NAME.upper() -> offset`` of every field: the names a module must bind."""
        return {self.prefix + name.upper(): o for name, o in self.offset.items()}

    def slice(self, name: str) -> slice:
        """Field ``name``'s slice of a block."""
        return slice(self.offset[name], self.offset[name] + self.sizes[name])

    def pack(self, dtype=float, **values) -> np.ndarray:
        """The block from one value per field (a number, or ``size`` numbers), in any order;
        an array of ``dtype`` (floats unless asked).

        Raises ValueError for a missing or unknown field, or a value of the wrong size.
        """
        unknown = set(values) - set(self.sizes)
        missing = set(self.sizes) - set(values)
        if unknown or missing:
            raise ValueError(
                f"block {self.prefix}*: unknown fields {sorted(unknown)}, missing {sorted(missing)}"
            )
        out = np.empty(self.size, dtype=dtype)
        for name, size in self.sizes.items():
            value = np.ravel(np.asarray(values[name], dtype=dtype))
            if value.size != size:
                raise ValueError(f"{name}: expected {size} numbers, got {value.size}")
            out[self.offset[name] : self.offset[name] + size] = value
        return out
