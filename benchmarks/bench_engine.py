"""Benchmark of the engines, side by side with a baseline checkout (docs/engine.md).

Prints, in one run, for this tree and (with ``--baseline``) for another checkout of rovtrack,
each measured in its own fresh process with a warm numba cache:

- µs per step of the Python engine (scenario B, NDO-STDSMC, 16,000 steps);
- µs per step of the compiled engine, one run with every series logged and one metrics-only;
- run-steps per second of a metrics-only batch (plants with ``delta_i ~ U(-0.2, 0.2)``) on 1
  and 2 workers;
- the same for the 6-DoF ``rexrov-lawnmower`` (NDO-STDSMC) and its ratio to the 4-DoF paper
  mode;
- the same for scenario B with every ocean effect on (``scenario-b-real``: thruster lag, USBL /
  DVL sensors with the dead-reckoning filter; plus a Gauss-Markov current and an aware
  thruster fault) and its ratio to paper mode (both also for a baseline that has them);
- the wall time of a whole ``rovtrack run scenario-b`` in a new process (warm cache);
- and, with a baseline, every ratio this tree / baseline measured in the same run.

Run from the repository root (the baseline: rovtrack 0.1, commit cd34cb4, in a worktree)::

    git worktree add ../rovtrack-0.1 cd34cb4
    .venv/bin/python benchmarks/bench_engine.py --baseline ../rovtrack-0.1
    .venv/bin/python benchmarks/bench_engine.py --runs 100   # this tree only, quicker

These machines are shared and noisy: compare the columns of one run, not runs of different days.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
COMMAND = "python benchmarks/bench_engine.py"

#: Measured inside a subprocess whose PYTHONPATH is the tree's ``src``; prints one JSON line.
PROBE = r"""
import json, sys, time
import numpy as np
from rovtrack.scenario import load_scenario
from rovtrack.sim import simulate
from rovtrack.sim.batch import run_batch
from rovtrack.sim.engines import run_loop

runs, six = int(sys.argv[1]), sys.argv[2] == "1"

def best(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter(); fn(); times.append(time.perf_counter() - t0)
    return min(times)

def plants(name, n, coefficients):
    sc = load_scenario(name) if isinstance(name, str) else name
    rng = np.random.default_rng(2022)
    return [sc.build("ndo-stdsmc", delta=rng.uniform(-0.2, 0.2, coefficients)) for _ in range(n)]

def figures(name, coefficients, python_loop):
    sc = load_scenario(name) if isinstance(name, str) else name
    loop = sc.build("ndo-stdsmc")
    steps = loop.steps
    run_loop(loop)  # warm: compile or load the cache
    run_batch(plants(name, 2, coefficients), workers=2)
    out = {"steps": steps}
    if python_loop:
        out["python_us"] = best(lambda: simulate(sc.build("ndo-stdsmc")), 1) / steps * 1e6
    out["single_us"] = best(lambda: run_loop(sc.build("ndo-stdsmc")), 5) / steps * 1e6
    one = [sc.build("ndo-stdsmc")]
    out["metrics_us"] = best(lambda: run_batch(one, workers=1), 5) / steps * 1e6
    batch = plants(name, runs, coefficients)
    for w in (1, 2):
        out[f"batch{w}_msteps"] = runs * steps / best(lambda: run_batch(batch, workers=w), 2) / 1e6
    return out

def every_ocean_effect():
    from rovtrack.scenario.ocean import CurrentSection, FaultEntry
    sc = load_scenario("scenario-b-real")
    current = CurrentSection(
        kind="gauss-markov", speed=0.3, direction_deg=45.0, sigma=0.05, time_constant=300.0
    )
    fault = [FaultEntry(thruster=2, kind="efficiency", value=0.5, time=80.0)]
    allocation = sc.spec.allocation.model_copy(update={"faults": "aware"})
    spec = sc.spec.model_copy(update={"current": current, "fault": fault, "allocation": allocation})
    return sc.replace(spec=spec)

result = {"4dof": figures("scenario-b", 12, True)}
if six:
    result["6dof"] = figures("rexrov-lawnmower", 18, False)
    result["ocean"] = figures(every_ocean_effect(), 12, False)
print(json.dumps(result))
"""


def _env(tree: Path) -> dict[str, str]:
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    env.setdefault("MPLBACKEND", "Agg")
    return env


def _python(tree: Path, code: str) -> list[str]:
    """A command running ``code`` with ``tree/src`` as rovtrack.

    ``-S`` skips the site hooks, so the editable install's finder (which would import this
    tree's rovtrack whatever the path) is not loaded; site-packages are appended by hand.
    """
    packages = [p for p in sys.path if p.endswith("site-packages")]
    prefix = f"import sys; sys.path[:0] = [{str(tree / 'src')!r}]; sys.path += {packages!r}\n"
    return [sys.executable, "-S", "-c", prefix + code]


def measure(tree: Path, runs: int, six: bool) -> dict:
    """The probe's figures for the source tree ``tree`` (run twice: the first warms the cache)."""
    args = _python(tree, PROBE)
    warm = [*args, "2", "0"]
    subprocess.run(warm, env=_env(tree), check=True, capture_output=True)
    run = [*args, str(runs), "1" if six else "0"]
    done = subprocess.run(run, env=_env(tree), check=True, capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def cli_seconds(tree: Path, repeats: int = 3) -> float:
    """Best wall time of ``rovtrack run scenario-b`` in a new process (warm cache)."""
    code = "import sys; from rovtrack.cli import main; sys.argv[0] = 'rovtrack'; main()"
    best = float("inf")
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeats + 1):
            args = [*_python(tree, code), "run", "scenario-b", "--out", f"{tmp}/r{i}"]
            t0 = time.perf_counter()
            subprocess.run(args, env=_env(tree), check=True, capture_output=True, cwd=tmp)
            if i:  # the first run warms the cache
                best = min(best, time.perf_counter() - t0)
    return best


def _load() -> str:
    try:
        return " ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        return "n/a"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=200, help="runs per batch (default 200)")
    parser.add_argument("--baseline", type=Path, help="another rovtrack checkout to compare with")
    args = parser.parse_args()

    print(
        f"# {COMMAND} --runs {args.runs}" + (f" --baseline {args.baseline}" * bool(args.baseline))
    )
    print(
        f"# load average before: {_load()}; {os.cpu_count()} CPUs; Python {sys.version.split()[0]}"
    )
    here = measure(REPO, args.runs, six=True)
    here["cli_s"] = cli_seconds(REPO)
    base = None
    if args.baseline is not None:
        baseline = args.baseline.resolve()
        # a baseline with 6-DoF plants and the ocean (rovtrack 0.2 and later) runs them too
        package = baseline / "src" / "rovtrack"
        six = (package / "currents.py").exists() or (package / "ocean" / "currents.py").exists()
        base = measure(baseline, args.runs, six=six)
        base["cli_s"] = cli_seconds(args.baseline.resolve())
    rows = [
        ("Python engine, scenario B, NDO-STDSMC", "python_us", "µs/step"),
        ("compiled, one run, every series logged", "single_us", "µs/step"),
        ("compiled, one run, metrics only", "metrics_us", "µs/step"),
        (f"batch of {args.runs} runs, 1 worker", "batch1_msteps", "M run-steps/s"),
        (f"batch of {args.runs} runs, 2 workers", "batch2_msteps", "M run-steps/s"),
    ]
    print(f"{'figure':48} {'this tree':>12} {'baseline':>12} {'ratio':>7}  unit")
    for label, key, unit in rows:
        ours = here["4dof"][key]
        theirs = base["4dof"][key] if base else None
        ratio = f"{ours / theirs:7.2f}" if theirs else "      -"
        theirs_text = f"{theirs:12.3f}" if theirs else f"{'-':>12}"
        print(f"4-DoF {label:42} {ours:12.3f} {theirs_text} {ratio}  {unit}")
    ratio = here["4dof"]["python_us"] / here["4dof"]["single_us"]
    print(f"{'4-DoF Python / compiled (logged), this tree':48} {ratio:12.1f}")
    for group, title, versus in (
        ("6dof", "6-DoF rexrov", "4-DoF"),
        ("ocean", "every ocean effect", "paper mode"),
    ):
        for label, key, unit in rows[1:]:
            value = here[group][key]
            name = f"{title} {label.removeprefix('compiled, ')}"
            theirs = base[group][key] if base and group in base else None
            ratio = f"{value / theirs:7.2f}" if theirs else "      -"
            theirs_text = f"{theirs:12.3f}" if theirs else f"{'-':>12}"
            cost = value / here["4dof"][key]
            print(f"{name:48} {value:12.3f} {theirs_text} {ratio}  {unit} ({cost:.2f} vs {versus})")
    cli = f"{base['cli_s']:12.2f}" if base else f"{'-':>12}"
    cli_ratio = f"{here['cli_s'] / base['cli_s']:7.2f}" if base else "      -"
    label = "rovtrack run scenario-b, new process (wall)"
    print(f"{label:48} {here['cli_s']:12.2f} {cli} {cli_ratio}  s")
    print(f"# load average after: {_load()}")


if __name__ == "__main__":
    main()
