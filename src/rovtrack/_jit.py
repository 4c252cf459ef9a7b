"""The one decorator every law of rovtrack is compiled with, and the guard of numba's disk cache.

Each law (a plant's state derivative, a control law, an allocation, a disturbance, a
trajectory, a metric accumulator) is a module-level function decorated with :func:`law`. Both
simulation engines run these very functions: the Python loop calls them one stage at a time
(with the user's Python components in between), the batch kernel calls them from its compiled
loop (``docs/engine.md``). With ``NUMBA_DISABLE_JIT=1`` every law runs as the plain Python it
is written in, which is how to step through one in a debugger.

Compilation options, chosen so that the compiled code performs the IEEE operations the source
spells out, in its order: no ``fastmath`` (no reassociation, no fused multiply-add), and
``error_model="numpy"`` (a division by zero gives inf or NaN, as numpy arrays do, instead of an
exception), so a run that blows up ends as a clean divergence.

numba's disk cache (``cache=True``) keys a compiled function on its own file only: when a law
in another file changes, a caller's cached machine code would still inline the old one (numba
issue #1833). :func:`guard_cache` therefore hashes the source of every law module and removes
rovtrack's cached machine code whenever that hash changes; it runs once, when this module is
first imported, before any law is compiled.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np
from numba import njit
from numba.core import config as numba_config
from numba.core import event

#: Modules (relative to the package) that define laws; their sources key the disk cache.
LAW_MODULES: tuple[str, ...] = (
    "_jit.py",
    "_shapes.py",  # the blocks' layouts (no laws, but the laws compile their offsets in)
    "kinds.py",  # the law tags (no laws, but the laws compile its values in)
    "kinematics.py",
    "vehicle/dof4.py",
    "vehicle/dof6.py",
    "actuators/configuration.py",
    "actuators/allocation.py",
    "actuators/dynamics.py",
    "ocean/disturbance.py",
    "ocean/currents.py",
    "ocean/sensors.py",
    "ocean/faults.py",
    "reference.py",
    "trajectories.py",
    "metrics.py",
    "control/nominal.py",
    "control/observer.py",
    "control/sliding.py",
    "control/openloop.py",
    "control/compiled.py",
    "control/pid.py",
    "control/windup.py",
    "sim/layout.py",
    "sim/dispatch.py",
    "sim/axes.py",
    "sim/integrate.py",
    "sim/record.py",
    "sim/step.py",
    "sim/kernel.py",
    "sim/stepwise.py",
    "gym/features.py",
)
_PACKAGE = Path(__file__).resolve().parent
_STAMP = "rovtrack-laws.sha256"


#: How a law may be inlined into its callers (:func:`law`'s ``inline``).
INLINE_MODES = (False, "ir", "llvm")


def law(fn=None, *, inline: bool | str = False, **options):
    """``numba.njit`` with rovtrack's options: ``cache=True``, ``error_model="numpy"``, no
    reference counting (``_nrt=False``) and no C-callable wrapper (``no_cfunc_wrapper``:
    nothing takes a law's address).

    Without numba's runtime (NRT) a law cannot allocate an array; every array it uses is
    passed in. That is the point: with NRT on, every array variable an inlined law binds is
    reference-counted with atomic operations, and those took ~80 % of the step (measured;
    docs/engine.md). Borrowed arrays need no counting.

    ``inline`` says how the law reaches its callers' machine code:

    - ``False``: a call (the controllers' laws, the drivers);
    - ``"llvm"``: inlined by LLVM (numba's ``forceinline``, LLVM's ``alwaysinline``): the law
      is typed and lowered once, and LLVM pastes its optimized code into each caller;
    - ``"ir"``: inlined in numba's IR (numba's ``inline="always"``), for helpers of a few
      lines, which then cost no compilation unit of their own.

    Both give the speed of one hand-inlined kernel; inlining everything in numba's IR, as
    rovtrack 0.2 did, made the cold compile ~4x longer (docs/engine.md, "Compilation").
    ``forceinline`` is inherited by the functions a law calls unless they set it, so every
    law states it.
    """
    if inline not in INLINE_MODES:
        raise ValueError(f"inline must be one of {INLINE_MODES}, not {inline!r}")
    settings = {
        "cache": True,
        "error_model": "numpy",
        "_nrt": False,
        "no_cfunc_wrapper": True,
        "forceinline": inline == "llvm",
        **options,
    }
    if inline == "ir":
        settings["inline"] = "always"
    if fn is None:
        return lambda f: njit(**settings)(f)
    return njit(**settings)(fn)


@law(inline="ir")
def variable(i):
    """The integer ``i``, typed as a plain ``int64`` even when it is a constant.

    numba types a constant argument as ``Literal[int]`` and compiles a law once per constant
    value it is called with; LLVM folds the constant after inlining either way, so passing a
    constant offset through ``variable`` gives one compilation for all call sites (each costs
    0.3-1 s of a cold start). A constant that numba must see to prune a branch (a mode, a DoF
    count) is passed as it is.
    """
    return i + 0


def law_sources_digest() -> str:
    """SHA-256 over the source of every module in :data:`LAW_MODULES`."""
    digest = hashlib.sha256()
    for name in LAW_MODULES:
        digest.update(name.encode())
        digest.update((_PACKAGE / name).read_bytes())
    return digest.hexdigest()


def _cache_dirs() -> list[Path]:
    """The directories numba may keep rovtrack's cached machine code in."""
    dirs = [p for p in _PACKAGE.rglob("__pycache__") if p.is_dir()]
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        dirs += [p for p in Path(user).rglob("*") if p.is_dir() and "rovtrack" in str(p)]
    return dirs


def guard_cache() -> bool:
    """Drop rovtrack's numba cache if any law's source changed since it was written.

    Returns True when stale cache files were removed. Never fails a run: an unwritable cache
    directory only means numba recompiles (or caches elsewhere), as it would anyway.
    """
    stamp_dir = _PACKAGE / "__pycache__"
    stamp = stamp_dir / _STAMP
    try:
        current = law_sources_digest()
        if stamp.exists() and stamp.read_text().strip() == current:
            return False
        for directory in _cache_dirs():
            for pattern in ("*.nbi", "*.nbc"):
                for cached in directory.glob(pattern):
                    cached.unlink(missing_ok=True)
        stamp_dir.mkdir(exist_ok=True)
        tmp = stamp.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(current)
        os.replace(tmp, stamp)
        return True
    except OSError:
        return False


guard_cache()


def compiles_ours(ev: event.Event) -> bool:
    """Whether numba's ``numba:compile`` event ``ev`` compiles a function of rovtrack."""
    dispatcher = ev.data.get("dispatcher") if isinstance(ev.data, dict) else None
    module = getattr(getattr(dispatcher, "py_func", None), "__module__", "") or ""
    return module.split(".")[0] == __name__.split(".")[0]


class _ScalarCodegen(event.Listener):
    """Compile rovtrack's laws without LLVM's loop and SLP vectorizers.

    The laws loop over 4-8 components with trip counts known only at run time (or unrolled
    once the caller's constant reaches them), where a vector body with its scalar remainder and
    run-time checks buys nothing: the step took the same time with and without them (measured,
    docs/engine.md "Compilation"), while they cost 10-20 % of LLVM's time at a cold start. The
    results are the same bits either way (no ``fastmath``: nothing is reassociated).

    numba reads ``config.LOOP_VECTORIZE`` / ``SLP_VECTORIZE`` whenever it builds a pass
    manager, so they are switched off while one of rovtrack's laws compiles (numba compiles
    under one lock, one function at a time; the laws it compiles meanwhile, a compiled
    plugin's among them, nest inside) and put back after it: the user's own numba functions
    keep numba's defaults. Setting ``NUMBA_LOOP_VECTORIZE`` or ``NUMBA_SLP_VECTORIZE`` in the
    environment keeps that choice for rovtrack too.
    """

    _SETTINGS = ("LOOP_VECTORIZE", "SLP_VECTORIZE")

    def __init__(self) -> None:
        self._depth = 0
        self._saved: dict[str, object] = {}
        self._chosen = {name for name in self._SETTINGS if "NUMBA_" + name in os.environ}

    def on_start(self, ev: event.Event) -> None:
        if self._depth == 0 and not compiles_ours(ev):
            return
        if self._depth == 0:
            for name in self._SETTINGS:
                if name not in self._chosen:
                    self._saved[name] = getattr(numba_config, name)
                    setattr(numba_config, name, 0)
        self._depth += 1

    def on_end(self, ev: event.Event) -> None:
        if self._depth == 0:
            return
        self._depth -= 1
        if self._depth == 0:
            for name, value in self._saved.items():
                setattr(numba_config, name, value)
            self._saved.clear()


event.register("numba:compile", _ScalarCodegen())


@law(inline="ir")
def standard_normal():
    """One draw of N(0, 1) from the calling thread's numba random stream.

    numba compiles only NumPy's legacy ``np.random`` API; each run seeds the stream at its start
    (``sim.step.start``) and draws in a fixed order, so a run's draws do not depend on the
    thread or the engine that runs it.
    """
    return np.random.standard_normal()  # noqa: NPY002 -- the legacy API is what numba compiles
