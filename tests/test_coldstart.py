"""Start-up: a launch compiles only the laws its runs use, says when it compiles, and Ctrl-C
during a cold compile exits 130 at once and leaves the cache usable (docs/engine.md)."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from rovtrack.metrics import compute_metrics
from rovtrack.scenario import load_scenario
from rovtrack.sim import engines
from rovtrack.sim.compiling import interruptible
from rovtrack.sim.layout import Markers, markers
from rovtrack.sim.pack import pack


def _fresh_process(code: str, cache, timeout: float = 600) -> subprocess.CompletedProcess:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), MPLBACKEND="Agg")
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=True,
    )


def test_markers_name_exactly_what_a_batch_uses():
    paper = load_scenario("scenario-b").build("ndo-stdsmc")
    assert markers(pack([paper])) == Markers(None, None, None, None)
    six = load_scenario("bluerov2-helix").build("dsmc")
    real = load_scenario("scenario-b-real").build("ndo-stdsmc")
    pid = load_scenario("scenario-b").build("pid")
    assert markers(pack([paper, six])) == Markers(True, None, None, None)
    assert markers(pack([real])).ocean is True
    assert markers(pack([pid])) == Markers(None, None, True, None)
    assert markers(pack([paper, six, real, pid])) == Markers(True, True, True, None)


def test_a_mixed_batch_computes_what_each_run_computes_alone():
    """A launch whose markers allow more than a run needs (True) gives that run bit for bit
    what its own minimal launch (None markers) gives."""
    names = [
        ("scenario-b", "ndo-stdsmc"),
        ("bluerov2-helix", "stdsmc"),
        ("scenario-b-real", "dsmc"),
        ("scenario-a", "ndo-pid"),
    ]
    loops = [
        dataclasses.replace(load_scenario(name).build(kind), steps=400) for name, kind in names
    ]
    together = engines.run_batch(loops, engine="compiled", workers=1)
    for loop, batched in zip(loops, together, strict=True):
        alone = engines.run_batch([loop], engine="compiled", workers=1)[0]
        assert json.dumps(alone, sort_keys=True) == json.dumps(batched, sort_keys=True)


def test_interruptible_returns_the_value_and_raises_the_error():
    assert interruptible(lambda a, b: a + b, 2, 3) == 5

    def fail():
        raise ValueError("boom")

    with pytest.raises(ValueError, match="boom"):
        interruptible(fail)
    # off the main thread it runs in place
    seen = {}
    worker = threading.Thread(target=lambda: seen.update(t=interruptible(threading.get_ident)))
    worker.start()
    worker.join()
    assert seen["t"] == worker.ident


def _rovtrack(*args: str) -> list[str]:
    code = "import sys; from rovtrack.cli import main; sys.exit(main())"  # as the console script
    return [sys.executable, "-c", code, *args]


def test_ctrl_c_at_any_moment_of_a_cold_start_exits_130_with_one_note(tmp_path):
    """Ctrl-C while the console script loads the command line, parses, loads the scenario or
    compiles the first small laws: exit 130 and one ``rovtrack: note: interrupted`` line, never
    a traceback, never a finished run."""
    script = Path(sys.executable).with_name("rovtrack")
    if not script.exists():
        pytest.skip("no rovtrack console script beside this Python")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), MPLBACKEND="Agg")
    for delay in (0.3, 0.8, 1.5):
        out = tmp_path / f"run-{delay}"
        proc = subprocess.Popen(
            [str(script), "run", "scenario-b", "--out", str(out)],
            env=env,
            stderr=subprocess.PIPE,
            stdout=subprocess.DEVNULL,
            text=True,
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        )
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        rest = proc.stderr.read()
        assert proc.wait(timeout=60) == 130, (delay, rest)
        lines = [line for line in rest.splitlines() if "compil" not in line]
        assert len(lines) == 1 and lines[0].startswith("rovtrack: note: interrupted"), (delay, rest)
        assert not out.exists()


def test_an_interrupt_wrapped_by_a_class_creation_is_still_an_interrupt():
    """A Ctrl-C inside a descriptor's ``__set_name__`` (an import creating a class) arrives as
    a RuntimeError caused by the KeyboardInterrupt; the console script treats it as Ctrl-C
    (CI once saw it escape as a traceback, in the standard library's ipaddress)."""
    from rovtrack._entry import _an_interrupt

    class Interrupting:
        def __set_name__(self, owner, name):
            raise KeyboardInterrupt

    with pytest.raises(RuntimeError) as caught:

        class Module:  # created for its side effect
            field = Interrupting()

    assert _an_interrupt(caught.value)
    assert _an_interrupt(KeyboardInterrupt())
    assert not _an_interrupt(RuntimeError("not an interrupt"))


def test_ctrl_c_during_a_cold_compile_exits_130_at_once_and_keeps_the_cache(tmp_path):
    """Ctrl-C in a cold compile: exit 130 within seconds, nothing written; then a paper-mode
    run on that cache completes, equals this process's run, and has compiled no law of a
    6-DoF plant, the ocean or the baselines (its launch's markers are all None)."""
    cache = tmp_path / "cache"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), MPLBACKEND="Agg")
    proc = subprocess.Popen(
        _rovtrack("run", "scenario-b", "--out", str(tmp_path / "a")),
        env=env,
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        text=True,
    )
    first = proc.stderr.readline()
    assert "compiling the engine (first run only)" in first
    time.sleep(3.0)  # inside the kernel's compile (>10 s of CPU)
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    rest = proc.stderr.read()
    status = proc.wait(timeout=30)
    waited = time.monotonic() - sent
    assert status == 130, rest
    # the target is 1 s; the allowance is for a loaded machine: in CI the other xdist worker
    # compiles at the same time, and one such run took 3.8 s
    assert waited < 5.0, waited
    assert "interrupted" in rest
    assert not (tmp_path / "a").exists()
    out = _fresh_process(
        """
        import json
        from rovtrack.metrics import compute_metrics
        from rovtrack.scenario import load_scenario
        from rovtrack.sim.engines import run_loop
        from rovtrack.vehicle import dof6
        from rovtrack.actuators import allocation, dynamics
        from rovtrack.ocean import currents, faults, sensors
        from rovtrack.control import pid
        rmse = compute_metrics(run_loop(load_scenario("scenario-b").build("ndo-stdsmc")))["rmse"]
        laws = [dof6.derivative, dof6.derivative_in_current, currents.body_current,
                sensors.measure, faults.deliver, dynamics.respond, allocation.redistribute,
                pid.command, pid.update]
        print(json.dumps({"unused": sum(len(law.signatures) for law in laws), "rmse": rmse}))
        """,
        cache,
    )
    again = json.loads(out.stdout.splitlines()[-1])
    assert again["unused"] == 0
    here = compute_metrics(engines.run_loop(load_scenario("scenario-b").build("ndo-stdsmc")))
    assert np.array_equal(
        [again["rmse"][a] for a in ("x", "y", "z", "psi")],
        [here["rmse"][a] for a in ("x", "y", "z", "psi")],
    )


def test_run_help_lists_every_controller_kind():
    from rovtrack.control.registry import CONTROLLERS

    text = subprocess.run(
        _rovtrack("run", "--help"),
        capture_output=True,
        text=True,
        check=True,
        env=dict(os.environ, COLUMNS="80"),
    ).stdout
    flat = " ".join(text.split())
    for kind in CONTROLLERS:
        assert kind in flat, kind
    assert max(len(line) for line in text.splitlines()) <= 80
    assert "…" not in text
