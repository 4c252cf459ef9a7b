"""Cold and warm start of the command line, side by side with a baseline checkout.

Prints, for this tree and (with ``--baseline``) another checkout of rovtrack, each command
run in a new process and timed from outside (CPU = user + system of the process and its
children, and wall):

- ``rovtrack run scenario-b`` **cold**: an empty numba cache (a fresh ``NUMBA_CACHE_DIR``), so
  it compiles every law the run needs (the issue's target: at most 20 s of CPU);
- ``rovtrack compile``, cold: what ``make run``'s set-up compiles (this tree only);
- ``rovtrack run scenario-b`` **warm**: the cache filled by the cold run;
- ``rovtrack plot RUN_DIR`` on that run (warm);
- ``rovtrack reproduce --out DIR`` warm: everything ``make run`` does after set-up.

Run from the repository root, the baseline in a worktree (e.g. rovtrack 0.2.0)::

    git worktree add ../rovtrack-base 96ee77f
    .venv/bin/python benchmarks/bench_coldstart.py --baseline ../rovtrack-base
    .venv/bin/python benchmarks/bench_coldstart.py --skip-reproduce     # quicker

CPU seconds are steadier than wall seconds on a shared machine, but a loaded machine makes
both worse: compare the columns of one run.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def timed(tree: Path, args: list[str], cache: Path | None, cwd: Path) -> tuple[float, float]:
    """(CPU s, wall s) of ``rovtrack ARGS`` run from ``tree``'s sources in a new process."""
    env = dict(os.environ, PYTHONPATH=str(tree / "src"), MPLBACKEND="Agg")
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = str(cache)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-c", "from rovtrack.cli import main; main()", *args],
        env=env,
        cwd=cwd,
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall


def measure(tree: Path, work: Path, reproduce: bool, compile_command: bool) -> dict:
    """Every figure of one tree; ``work`` holds its caches and outputs."""
    cache = work / "numba-cache"
    run_dir = work / "run"
    figures: dict[str, tuple[float, float]] = {}
    figures["run scenario-b, cold"] = timed(
        tree, ["run", "scenario-b", "--out", str(run_dir)], cache, work
    )
    if compile_command:
        figures["compile (make run's set-up), cold"] = timed(
            tree, ["compile"], work / "numba-cache-compile", work
        )
    figures["run scenario-b, warm"] = min(
        (timed(tree, ["run", "scenario-b", "--out", str(run_dir)], cache, work) for _ in range(3)),
        key=lambda f: f[1],
    )
    figures["plot RUN_DIR, warm"] = timed(tree, ["plot", str(run_dir)], cache, work)
    if reproduce:
        # warm the variants reproduce needs first (the 6-DoF plant), then time it warm
        timed(tree, ["reproduce", "--out", str(work / "paper"), "--no-report"], cache, work)
        figures["reproduce (make run), warm"] = timed(
            tree, ["reproduce", "--out", str(work / "paper")], cache, work
        )
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", type=Path, help="another rovtrack checkout to compare with")
    parser.add_argument(
        "--skip-reproduce", action="store_true", help="leave out the warm reproduce (~1-2 min)"
    )
    args = parser.parse_args()
    print(f"# python benchmarks/bench_coldstart.py {' '.join(sys.argv[1:])}")
    print(
        f"# load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}; "
        f"{os.cpu_count()} CPUs; Python {sys.version.split()[0]}"
    )
    root = Path(tempfile.mkdtemp(prefix="rovtrack-coldstart-"))
    try:
        trees = {"this tree": REPO}
        if args.baseline is not None:
            trees["baseline"] = args.baseline.resolve()
        results = {}
        for label, tree in trees.items():
            work = root / label.replace(" ", "-")
            work.mkdir()
            results[label] = measure(
                tree, work, not args.skip_reproduce, compile_command=label == "this tree"
            )
        names = list(results["this tree"])
        header = f"{'figure':38s} {'this tree CPU / wall':>22s}"
        if "baseline" in results:
            header += f" {'baseline CPU / wall':>22s} {'ratio (CPU)':>12s}"
        print(header)
        for name in names:
            cpu, wall = results["this tree"][name]
            line = f"{name:38s} {cpu:10.1f} / {wall:7.1f} s"
            if "baseline" in results and name in results["baseline"]:
                b_cpu, b_wall = results["baseline"][name]
                line += f" {b_cpu:10.1f} / {b_wall:7.1f} s {cpu / b_cpu:12.2f}"
            print(line)
        print(f"# load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    finally:
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
