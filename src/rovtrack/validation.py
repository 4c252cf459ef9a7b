"""Strict validation of TOML input with errors that name the file, the key path and the expectation.

Every input model derives from :class:`StrictModel` (unknown keys are errors, no silent type
coercion); :func:`validate` runs a model and turns the first pydantic error into a
:class:`~rovtrack.errors.ScenarioError` such as
``scenario.toml: disturbance[1].amplitude: expected a list of 4 numbers, got 3``.
"""

from __future__ import annotations

import difflib
import sys
from pathlib import Path
from typing import Annotated, Any, TypeVar

from pydantic import AfterValidator, BaseModel, ConfigDict, ValidationError

from .errors import ScenarioError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

M = TypeVar("M", bound=BaseModel)


class StrictModel(BaseModel):
    """Base of every input table: unknown keys rejected, numbers never parsed from strings."""

    model_config = ConfigDict(extra="forbid", strict=True, frozen=True)


def _finite(x: float) -> float:
    if x != x or x in (float("inf"), float("-inf")):
        raise ValueError("expected a finite number")
    return x


def _vector(n: int):
    def check(values: list[float]) -> list[float]:
        if len(values) != n:
            raise ValueError(f"expected a list of {n} numbers, got {len(values)}")
        for v in values:
            _finite(v)
        return values

    return AfterValidator(check)


#: A finite float (ints accepted, strings and booleans rejected).
Number = Annotated[float, AfterValidator(_finite)]
#: A list of exactly 4 finite numbers (one per DoF: x/surge, y/sway, z/heave, psi/yaw).
Vec4 = Annotated[list[float], _vector(4)]


def _vector_4_or_6(values: list[float]) -> list[float]:
    for v in values:
        _finite(v)
    return values


#: A list of finite numbers, one per DoF of the vehicle: 4 (x, y, z, psi) or 6 (x, y, z, phi,
#: theta, psi). The length is checked against the vehicle once it is known, so the error can say
#: which vehicle wants how many (``rovtrack.scenario.build``).
VecDof = Annotated[list[float], AfterValidator(_vector_4_or_6)]


def short_repr(value: Any, limit: int = 60) -> str:
    """``repr(value)``, cut to about ``limit`` characters (error lines stay short and one line)."""
    if isinstance(value, (list, dict)) and len(value) > limit:
        return f"<a {type(value).__name__} of {len(value)} items>"
    try:
        text = repr(value)
    except (ValueError, RecursionError):  # e.g. an int too long for str(), a deep nest
        return f"<a {type(value).__name__}>"
    if len(text) > limit:
        text = f"{text[: limit - 20]}… ({len(text)} characters)"
    return text.replace("\n", " ")


def format_path(loc: tuple[Any, ...]) -> str:
    """Render a pydantic location tuple as ``a.b[2].c``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            name = str(part)
            if len(name) > 60:  # a key is echoed in the error line: keep that line short
                name = f"{name[:40]}… ({len(name)} characters)"
            out += ("." if out else "") + name
    return out


def _describe(err: dict[str, Any], model: type[BaseModel], loc: tuple[Any, ...]) -> str:
    kind = err["type"]
    got = err.get("input")
    if kind == "extra_forbidden":
        parent: type[BaseModel] | None = model
        for part in loc[:-1]:
            if parent is None or isinstance(part, int):
                continue
            field = parent.model_fields.get(str(part))
            parent = _model_of(field.annotation) if field else None
        allowed = sorted(parent.model_fields) if parent is not None else []
        hint = f" (expected one of: {', '.join(allowed)})" if allowed else ""
        close = difflib.get_close_matches(str(loc[-1]), allowed, n=1, cutoff=0.6)
        suggestion = f"; did you mean {close[0]!r}?" if close else ""
        return f"unknown key{hint}{suggestion}"
    if kind == "missing":
        return "missing required key"
    msg = err["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    elif msg.startswith("Input should be"):
        msg = "expected" + msg[len("Input should be") :]
    if "got" not in msg and got is not None and not isinstance(got, dict):
        msg += f", got {short_repr(got)}"
    return msg


def _model_of(annotation: Any) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in getattr(annotation, "__args__", ()) or ():
        found = _model_of(arg)
        if found is not None:
            return found
    return None


def validate(model: type[M], data: Any, source: str, prefix: str = "") -> M:
    """Validate ``data`` against ``model``; raise :class:`ScenarioError` naming the key path.

    Parameters
    ----------
    model
        The pydantic model of the table.
    data
        The parsed TOML table.
    source
        File name used in the error message.
    prefix
        Key path of ``data`` inside the file (e.g. ``"disturbance[2]"``).
    """
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        errors = exc.errors()
        # a misspelled key is reported as the unknown key it is, not as the key it misses
        err = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
        loc = tuple(err["loc"])
        path = format_path(loc)
        if prefix:
            path = prefix + ("" if not path or path.startswith("[") else ".") + path
        raise ScenarioError(source, path, _describe(err, model, loc)) from None


#: Largest input file read (bytes): scenario, vehicle and sweep files are small text files.
MAX_FILE_BYTES = 32 * 1024 * 1024
#: Deepest nesting of arrays / tables accepted in an input file.
MAX_DEPTH = 32


def _depth_exceeds(value: Any, limit: int) -> bool:
    """Whether ``value`` (parsed TOML) nests arrays/tables deeper than ``limit`` (iteratively)."""
    stack = [(value, 0)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, dict):
            children = item.values()
        elif isinstance(item, list):
            children = item
        else:
            continue
        if depth >= limit:
            return True
        stack.extend((child, depth + 1) for child in children)
    return False


class _NotARegularFile(OSError):
    """The path names a FIFO, a socket or a device: reading it could block or never end."""


def _read_regular_file(path: Path, limit: int) -> bytes:
    """At most ``limit`` bytes of the regular file ``path``.

    The file is opened without blocking and checked to be a regular file before anything is
    read: ``open()`` of a named pipe waits for a writer, forever if none comes.
    """
    import os
    import stat

    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise IsADirectoryError(path)
        if not stat.S_ISREG(mode):
            kind = "a named pipe (FIFO)" if stat.S_ISFIFO(mode) else "not a regular file"
            raise _NotARegularFile(kind)
        with os.fdopen(fd, "rb", closefd=True) as fh:
            fd = -1
            return fh.read(limit)
    finally:
        if fd >= 0:
            os.close(fd)


def read_toml(path: Path) -> dict[str, Any]:
    """Read a TOML file; every way it can be unreadable becomes one :class:`ScenarioError`.

    Syntax errors name the line; a missing, empty, non-UTF-8, oversized or unreadable file, a
    directory, a named pipe or device (which could block forever), and arrays/tables nested
    deeper than :data:`MAX_DEPTH` are errors too.
    """
    source = str(path)
    try:
        raw = _read_regular_file(path, MAX_FILE_BYTES + 1)
    except _NotARegularFile as exc:
        raise ScenarioError(source, "", f"is {exc}, expected a TOML file") from None
    except FileNotFoundError:
        raise ScenarioError(source, "", "file not found") from None
    except IsADirectoryError:
        raise ScenarioError(source, "", "is a directory, expected a TOML file") from None
    except PermissionError:
        raise ScenarioError(source, "", "cannot be read (permission denied)") from None
    except (OSError, ValueError) as exc:  # ENAMETOOLONG, a NUL in the name, EIO, ...
        reason = getattr(exc, "strerror", None) or str(exc)
        raise ScenarioError(source, "", f"cannot be read ({reason})") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ScenarioError(
            source, "", f"file too large (more than {MAX_FILE_BYTES // 2**20} MiB of TOML)"
        )
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            source, "", f"not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start})"
        ) from None
    if not text.strip():
        raise ScenarioError(source, "", "empty file, expected TOML keys and tables")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, "", f"not valid TOML: {exc}") from None
    except RecursionError:
        raise ScenarioError(
            source, "", f"arrays or tables nested too deeply (at most {MAX_DEPTH} levels)"
        ) from None
    if _depth_exceeds(data, MAX_DEPTH):
        raise ScenarioError(
            source, "", f"arrays or tables nested too deeply (at most {MAX_DEPTH} levels)"
        )
    return data
