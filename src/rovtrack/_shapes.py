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


def padded(values, size: int) -> np.ndarray:
    """``values`` (at most ``size`` numbers) at the start of ``size`` floats, zeros after: a
    field that reserves room for the largest case (e.g. one entry per DoF of 6)."""
    a = np.ravel(np.asarray(values, dtype=float))
    if a.size > size:
        raise ValueError(f"expected at most {size} numbers, got {a.size}")
    out = np.zeros(size)
    out[: a.size] = a
    return out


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


def _frozen(values: list[int]) -> np.ndarray:
    """``values`` as a read-only int64 array."""
    out = np.array(values, dtype=np.int64)
    out.flags.writeable = False
    return out


class Sized:
    """A block whose field sizes depend on a run: fields ``(name, coefficients)``, each size
    ``c_1 d_1 + ... + c_k d_k + c_0`` in the dimensions ``dims = (d_1, ..., d_k)`` (e.g. a
    vehicle's DoF ``n`` and thruster count ``m``), the fixed part ``c_0`` last.

    :attr:`starts` holds, per coefficient, each field's start (and, last, the block's end)
    as a read-only int64 array: a module binds them to constants, and its one-line law
    evaluates ``start = sum_d starts[d][i] dim_d + starts[-1][i]`` for field index ``i``.
    numba freezes a global array into a constant of the machine code, so a field's start costs
    a multiply-add per dimension, folded when the index is a constant. (Tuples, frozen the
    same way, cost more: numba compiles an indexing function per tuple and constant index,
    ~0.05 s each, 80 of them in one cold run.)
    """

    def __init__(
        self, prefix: str, dims: tuple[str, ...], *fields: tuple[str, tuple[int, ...]]
    ) -> None:
        #: The module constants' prefix: field ``name`` is index ``PREFIX + NAME.upper()``.
        self.prefix = prefix
        self.dims = tuple(dims)
        names = [name for name, _ in fields]
        if len(set(names)) != len(names):
            raise ValueError(f"a field declared twice in {names}")
        self.names: tuple[str, ...] = tuple(names)
        width = len(self.dims) + 1
        starts = [[0] for _ in range(width)]
        for name, coefficients in fields:
            if len(coefficients) != width or any(int(c) != c or c < 0 for c in coefficients):
                raise ValueError(f"field {name!r}: expected {width} counts, got {coefficients}")
            for d in range(width):
                starts[d].append(starts[d][-1] + int(coefficients[d]))
        self.starts: tuple[np.ndarray, ...] = tuple(_frozen(s) for s in starts)

    def constants(self) -> dict[str, int]:
        """``PREFIX + NAME.upper() -> index`` of every field: the names a module must bind."""
        return {self.prefix + name.upper(): i for i, name in enumerate(self.names)}

    def index(self, name: str) -> int:
        """Field ``name``'s position (the law's first argument)."""
        return self.names.index(name)

    def start(self, i: int, *dims: int) -> int:
        """Where field ``i`` starts (``i = len(names)``: the block's size) for ``dims``."""
        if len(dims) != len(self.dims):
            raise ValueError(f"expected the dimensions {self.dims}, got {dims}")
        varying = sum(s[i] * d for s, d in zip(self.starts, dims, strict=False))
        return int(varying + self.starts[-1][i])

    def columns(self, *dims: int) -> dict[str, slice]:
        """``name -> slice`` of every field for ``dims``."""
        o = [self.start(i, *dims) for i in range(len(self.names) + 1)]
        return {name: slice(o[i], o[i + 1]) for i, name in enumerate(self.names)}

    def size(self, *dims: int) -> int:
        """Floats of the block for ``dims``."""
        return self.start(len(self.names), *dims)

    def pack(self, dims: tuple[int, ...], dtype=float, **values) -> np.ndarray:
        """The block for ``dims`` from one value per field (see :meth:`Block.pack`)."""
        cols = self.columns(*dims)
        unknown, missing = set(values) - set(cols), set(cols) - set(values)
        if unknown or missing:
            raise ValueError(f"unknown fields {sorted(unknown)}, missing {sorted(missing)}")
        out = np.empty(self.size(*dims), dtype=dtype)
        for name, cut in cols.items():
            value = np.ravel(np.asarray(values[name], dtype=dtype))
            want = cut.stop - cut.start
            if value.size != want:
                raise ValueError(f"{name}: expected {want} numbers, got {value.size}")
            out[cut] = value
        return out
