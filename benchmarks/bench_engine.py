"""Benchmark of the compiled engine against the plain-Python loop (issue 4; docs/engine.md).

Prints, in one run:

- µs per step of the plain-Python loop and of the compiled engine (one run of scenario B,
  NDO-STDSMC, 16,000 steps) and their ratio;
- run-steps per second of a metrics-only batch (scenario B, plants with independent
  ``delta_i ~ U(-0.2, 0.2)``, seeded) with 1 and 2 workers;
- the first-call time in a new process with a warm disk cache (``rovtrack run scenario-b`` and
  a bare ``run_loop``), each in a subprocess;
- the peak memory (``ru_maxrss``) of a subprocess running the metrics-only batch.

Run from the repository root::

    .venv/bin/python benchmarks/bench_engine.py            # 1,000-run batch
    .venv/bin/python benchmarks/bench_engine.py --runs 200 # quicker

Wall-clock figures: run on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
COMMAND = "python benchmarks/bench_engine.py"


def _loops(runs: int, seed: int = 2022):
    from rovtrack.scenario import load_scenario

    scenario = load_scenario("scenario-b")
    rng = np.random.default_rng(seed)
    return [scenario.build("ndo-stdsmc", delta=rng.uniform(-0.2, 0.2, 12)) for _ in range(runs)]


def _best(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _subprocess_seconds(args: list[str], cwd: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run(args, cwd=cwd, check=True, capture_output=True)
    return time.perf_counter() - t0


_FIRST_RUN = """
import time
t0 = time.perf_counter()
from rovtrack.scenario import load_scenario
from rovtrack.sim.engines import run_loop
run_loop(load_scenario("scenario-b").build("ndo-stdsmc"), "compiled")
print(time.perf_counter() - t0)
"""

_PEAK_MEMORY = """
import resource, sys
import numpy as np
sys.path.insert(0, {bench_dir!r})
from bench_engine import _loops
from rovtrack.sim.batch import run_batch
loops = _loops({runs})
metrics = run_batch(loops, "compiled", workers=2)
assert len(metrics) == {runs} and not any(m["diverged"] for m in metrics)
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
"""


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=1000, help="runs in the batch (default 1000)")
    parser.add_argument("--repeats", type=int, default=10, help="repeats of the single run")
    args = parser.parse_args(argv)

    from rovtrack.scenario import load_scenario
    from rovtrack.sim import _kernel as kernel
    from rovtrack.sim import simulate
    from rovtrack.sim.batch import run_batch
    from rovtrack.sim.compiled import _execute, pack, simulate_compiled

    cmd = f"{COMMAND} --runs {args.runs}" if args.runs != 1000 else COMMAND
    print(f"# rovtrack engine benchmark — reproduce with: {cmd}")
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    print(
        f"# python {sys.version.split()[0]}, numpy {np.__version__}, cores {os.cpu_count()}, "
        f"load average {load} (wall figures need an idle machine)"
    )

    t0 = time.perf_counter()
    loop = load_scenario("scenario-b").build("ndo-stdsmc")
    simulate_compiled(loop)  # compile, or load the disk cache
    print(f"compile or cache load in this process: {time.perf_counter() - t0:.2f} s")
    n = loop.steps

    python_s = _best(lambda: simulate(loop), 1)
    compiled_s = _best(lambda: simulate_compiled(loop), args.repeats)
    packed = pack([loop])
    kernel_s = _best(lambda: _execute(packed, 0, 0, parallel=False), args.repeats)
    print(f"\nsingle run, scenario B, NDO-STDSMC, {n} steps")
    print(f"  python loop        {1e6 * python_s / n:9.2f} µs/step  ({python_s:.2f} s)")
    print(
        f"  compiled, full log {1e6 * compiled_s / n:9.3f} µs/step  ({1e3 * compiled_s:.1f} ms, "
        "pack + kernel + SimResult)"
    )
    print(f"  compiled, kernel   {1e6 * kernel_s / n:9.3f} µs/step  (metrics only)")
    print(f"  ratio python / compiled (full log): {python_s / compiled_s:.0f}x")

    loops = _loops(args.runs)
    steps = sum(lp.steps for lp in loops)
    t0 = time.perf_counter()
    pack(loops)
    pack_s = time.perf_counter() - t0
    print(f"\nbatch, {args.runs} runs of scenario B (varied plants), metrics only")
    print(f"  packing: {1e6 * pack_s / args.runs:.1f} µs per run")
    results = {}
    for workers in (1, 2):
        cpu0, t0 = time.process_time(), time.perf_counter()
        results[workers] = run_batch(loops, "compiled", workers)
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        print(
            f"  workers {workers}: {wall:6.2f} s  {steps / wall / 1e6:6.2f} M run-steps/s  "
            f"(CPU {1e9 * cpu / steps:.0f} ns per run-step)"
        )
    if results[1] != results[2]:
        raise SystemExit("batch results differ between 1 and 2 workers")

    print(f"\nnew process, warm disk cache ({kernel.run_serial._cache._cache_path})")
    with tempfile.TemporaryDirectory() as tmp:
        cli = Path(sys.executable).with_name("rovtrack")
        wall = _subprocess_seconds(
            [str(cli), "run", "scenario-b", "--out", str(Path(tmp) / "b")], cwd=REPO
        )
        print(f"  rovtrack run scenario-b (whole command, wall): {wall:.2f} s")
    out = subprocess.run(
        [sys.executable, "-c", _FIRST_RUN], cwd=REPO, check=True, capture_output=True, text=True
    )
    print(f"  import + first run_loop(scenario B, 'compiled'): {float(out.stdout):.2f} s")

    code = _PEAK_MEMORY.format(bench_dir=str(Path(__file__).parent), runs=args.runs)
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO, check=True, capture_output=True, text=True
    )
    peak = float(out.stdout)
    print(f"\npeak memory, {args.runs}-run metrics-only batch: {peak:.0f} MB (ru_maxrss)")


if __name__ == "__main__":
    main()
