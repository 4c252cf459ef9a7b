"""Saying that the engine compiles, and keeping Ctrl-C prompt while it does.

numba compiles a law the first time it is called with new argument types, unless its disk
cache has the machine code (``_jit``). A cold compile takes seconds to tens of seconds, inside
LLVM, where Python cannot deliver a ``KeyboardInterrupt``. Two tools here:

- :func:`set_reporter` installs the command line's callbacks, told when rovtrack's laws start
  compiling and when they are done (from numba's ``numba:compile`` events; loading machine
  code from the disk cache is not a compile and says nothing). Library code never prints:
  without a reporter nothing is shown.
- :func:`interruptible` runs a call in a worker thread while the calling thread waits in
  short slices, so Ctrl-C reaches the caller within a tenth of a second even while LLVM
  works. The worker is a daemon thread: when the caller gives up, the process can exit at once;
  numba writes each cache file to a temporary name and renames it, so an interrupted compile
  leaves the cache as it was (the next run compiles what is missing).
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Callable
from typing import Any, TypeVar

from numba.core import event

from .._jit import compiles_ours

T = TypeVar("T")

#: A burst of compiles ends when none has run for this long (s): numba compiles a kernel as
#: dozens of nested and consecutive units, reported as one.
IDLE = 0.5


class _Reporter:
    """The installed callbacks and the state of the current burst of compiles."""

    def __init__(self) -> None:
        self.started: Callable[[], None] | None = None
        self.finished: Callable[[float], None] | None = None
        self.depth = 0  # nested compiles in flight
        self.burst_start: float | None = None  # None: no burst in progress
        self.last_end = 0.0
        self.lock = threading.Lock()

    def begin(self) -> None:
        with self.lock:
            self.depth += 1
            new_burst = self.burst_start is None
            if new_burst:
                self.burst_start = time.monotonic()
        if new_burst:
            if self.started is not None:
                self.started()
            threading.Thread(target=self._watch, name="rovtrack-compile-watch", daemon=True).start()

    def end(self) -> None:
        with self.lock:
            self.depth = max(self.depth - 1, 0)
            self.last_end = time.monotonic()

    def _watch(self) -> None:
        """Wait for the burst to end (no compile for :data:`IDLE` s), then say so."""
        while True:
            time.sleep(IDLE / 4)
            with self.lock:
                idle = self.depth == 0 and time.monotonic() - self.last_end >= IDLE
                if not idle:
                    continue
                seconds = self.last_end - (self.burst_start or self.last_end)
                self.burst_start = None
            if self.finished is not None:
                self.finished(seconds)
            return


_REPORTER = _Reporter()


class _MainThreadGuard:
    """Hold Ctrl-C back while the *main* thread holds numba's compiler lock, and deliver it
    when the outermost hold ends.

    A compile in the main thread (a small law called from Python, e.g. while packing a run, or
    numba's own helpers) cannot be interrupted safely: a ``KeyboardInterrupt`` raised in the
    ctypes callback LLVM makes when it emits machine code is *ignored* by ctypes ("Exception
    ignored on calling ctypes callback function"), so the Ctrl-C was lost and the run went on
    to finish; raised elsewhere in numba it leaves a library without its code. While the lock
    is held (every compile and cache load takes it; these take well under a second in the
    main thread), SIGINT only sets a flag; the ``KeyboardInterrupt`` is raised when it is
    released.
    """

    def __init__(self) -> None:
        self.depth = 0
        self.previous = None
        self.pending = False

    def _hold(self, signum, frame) -> None:
        self.pending = True

    def begin(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return
        self.depth += 1
        if self.depth == 1:
            self.pending = False
            if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
                self.previous = signal.signal(signal.SIGINT, self._hold)

    def end(self) -> None:
        if threading.current_thread() is not threading.main_thread() or self.depth == 0:
            return
        self.depth -= 1
        if self.depth == 0 and self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)
            self.previous = None
            if self.pending:
                self.pending = False
                raise KeyboardInterrupt


_GUARD = _MainThreadGuard()


class _CompileListener(event.Listener):
    """numba's ``numba:compile`` events of rovtrack's laws -> the reporter."""

    def on_start(self, ev: event.Event) -> None:
        if compiles_ours(ev):
            _REPORTER.begin()

    def on_end(self, ev: event.Event) -> None:
        if compiles_ours(ev):
            _REPORTER.end()


class _CompilerLockListener(event.Listener):
    """numba's ``numba:compiler_lock`` events (any thread, any compile) -> the guard."""

    def on_start(self, ev: event.Event) -> None:
        _GUARD.begin()

    def on_end(self, ev: event.Event) -> None:
        _GUARD.end()


event.register("numba:compile", _CompileListener())
event.register("numba:compiler_lock", _CompilerLockListener())


def set_reporter(
    started: Callable[[], None] | None, finished: Callable[[float], None] | None
) -> None:
    """Install the callbacks told when the engine starts compiling and when it has finished
    (with the seconds it took); ``None`` for both to stay silent (the default).

    A burst of compiles (the units of one kernel, one after another) is reported once:
    ``started`` at its first compile, ``finished`` once no compile has run for :data:`IDLE`
    seconds. Both are called from threads that may not be the main one.
    """
    _REPORTER.started, _REPORTER.finished = started, finished


def interruptible(fn: Callable[..., T], *args: Any) -> T:
    """``fn(*args)``, run in a daemon worker thread while this thread waits in 0.1 s slices.

    A ``KeyboardInterrupt`` in the waiting (main) thread propagates at once; the worker is
    abandoned (it ends with the process). An exception of ``fn`` is re-raised here. Called
    from any thread but the main one, ``fn`` simply runs in place (only the main thread
    receives signals).
    """
    if threading.current_thread() is not threading.main_thread():
        return fn(*args)
    outcome: dict[str, Any] = {}

    def work() -> None:
        try:
            outcome["value"] = fn(*args)
        except BaseException as exc:  # handed to the caller below
            outcome["error"] = exc

    worker = threading.Thread(target=work, name="rovtrack-engine", daemon=True)
    worker.start()
    while worker.is_alive():
        worker.join(0.1)
    if "error" in outcome:
        raise outcome["error"]
    return outcome["value"]
