"""Benchmark of Monte Carlo campaigns: local engine vs a Dask LocalCluster on this machine.

Runs PLANTS plants x 3 controllers of a scenario (default scenario B, 160 s, 16,000 steps) twice:
in this process (the batch engine on all cores) and through a ``LocalCluster`` (one worker
process per core, one thread each). Prints the time, runs/s and run-steps/s of each, the ratio
(targets, issue 5: 10,000 plants of B in <= 3 min locally; LocalCluster within 1.3x), and checks
that both tables are equal.

Reproduce::

    .venv/bin/python benchmarks/bench_montecarlo.py --plants 1000
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from rovtrack.montecarlo import CampaignPlan, Case, run_campaign, run_chunk
from rovtrack.scenario import load_scenario
from rovtrack.sim.batch import BATCH_ENGINES
from rovtrack.sim.engines import DEFAULT_ENGINE

CONTROLLERS = ("dsmc", "stdsmc", "ndo-stdsmc")


def _equal(a: pd.DataFrame, b: pd.DataFrame) -> str:
    try:
        pd.testing.assert_frame_equal(a, b)
        return "identical"
    except AssertionError:
        num = a.select_dtypes("number").columns
        diff = np.nanmax(np.abs(a[num].to_numpy() - b[num].to_numpy()))
        return f"DIFFERENT (max abs difference {diff:.3g})"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--plants", type=int, default=1000)
    parser.add_argument("--scenario", default="scenario-b")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--chunk-size", type=int, default=240)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--engine", default=None, help=f"one of {', '.join(BATCH_ENGINES)}")
    parser.add_argument("--skip-cluster", action="store_true")
    args = parser.parse_args(argv)

    engine = args.engine or DEFAULT_ENGINE
    sc = load_scenario(args.scenario)
    cases = tuple(Case(k) for k in CONTROLLERS)
    plan = CampaignPlan("mc", sc, args.plants, args.seed, cases, chunk_size=args.chunk_size)
    steps = plan.total * sc.steps
    print(f"reproduce: {shlex.join([sys.executable, *sys.argv])}")
    if hasattr(os, "getloadavg"):  # other processes on the machine distort wall-clock times
        print("load average before: {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
    print(
        f"{args.plants} plants x {len(cases)} controllers of {sc.name} = {plan.total} runs, "
        f"{steps / 1e6:.1f} M run-steps; engine {engine}; {args.workers} cores; "
        f"{plan.n_chunks} chunks of {args.chunk_size}"
    )

    warm = CampaignPlan("mc", sc, 1, 0, cases, chunk_size=3)
    t0 = time.perf_counter()
    run_chunk(warm, 0, engine=args.engine, workers=args.workers)
    print(f"warm-up (compilation or cache load) in this process: {time.perf_counter() - t0:.1f} s")

    with tempfile.TemporaryDirectory(prefix="rovtrack-bench-") as tmp:
        t0, c0 = time.perf_counter(), time.process_time()
        local = run_campaign(plan, Path(tmp) / "local", engine=args.engine, workers=args.workers)
        t_local, cpu = time.perf_counter() - t0, time.process_time() - c0
        print(
            f"local:        {t_local:8.1f} s  {plan.total / t_local:8.1f} runs/s  "
            f"{steps / t_local / 1e6:6.2f} M run-steps/s  ({cpu:.1f} CPU s in this process: "
            f"{steps / cpu / 1e6:.2f} M run-steps per CPU second)"
        )
        if args.plants:
            per_10k = t_local * 10000 / args.plants
            print(f"  -> 10,000 plants x 3 would take ~{per_10k / 60:.1f} min (target <= 3 min)")
        if args.skip_cluster:
            return 0

        from dask.distributed import Client, LocalCluster

        t0 = time.perf_counter()
        cluster = LocalCluster(
            n_workers=args.workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        )
        client = Client(cluster)
        client.run(run_chunk, warm, 0, args.engine, 1)  # each worker loads the compiled kernels
        t_start = time.perf_counter() - t0
        try:
            t0 = time.perf_counter()
            dask = run_campaign(plan, Path(tmp) / "dask", engine=args.engine, client=client)
            t_dask = time.perf_counter() - t0
        finally:
            client.close()
            cluster.close()
        print(
            f"LocalCluster: {t_dask:8.1f} s  {plan.total / t_dask:8.1f} runs/s  "
            f"{steps / t_dask / 1e6:6.2f} M run-steps/s  (+ {t_start:.1f} s cluster start "
            "and warm-up)"
        )
        print(
            f"ratio LocalCluster / local: {t_dask / t_local:.2f} (target <= 1.3); "
            f"with start-up {(t_dask + t_start) / t_local:.2f}"
        )
        print(f"tables: {_equal(local.results, dask.results)}")
    if hasattr(os, "getloadavg"):
        print("load average after: {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
