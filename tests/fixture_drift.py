"""How far this machine's numbers are from the stored fixtures (not a test; pytest skips it).

``tests/data/v0.1-paper-metrics.json`` was computed on another machine. This script runs the
same six paper-mode runs as ``tests/test_paper_mode_unchanged.py`` and prints, for every stored
number, its relative difference to the fixture; ``--save F.npz`` also keeps this machine's
numbers and series, and ``--against F.npz`` compares with a file saved under another
configuration (e.g. ``NUMBA_CPU_NAME=generic`` with an empty ``NUMBA_CACHE_DIR``)::

    PYTHONPATH=src python tests/fixture_drift.py --save host.npz
    NUMBA_CPU_NAME=generic NUMBA_CACHE_DIR=$(mktemp -d) PYTHONPATH=src \\
        python tests/fixture_drift.py --save generic.npz --against host.npz

(``host.npz``, ``generic.npz``: any paths of yours; the commands above write them in the
current directory.)

The tolerance in ``tests/test_paper_mode_unchanged.py`` and docs/engine.md ("What is
reproducible, and where") come from these numbers.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np

FIXTURE = Path(__file__).parent / "data" / "v0.1-paper-metrics.json"
SERIES = ("eta", "nu", "u", "tau_hat_L")


def flat(metrics: dict) -> dict[str, float]:
    """The fixture's numbers (rmse per axis, every chattering figure) as ``path -> value``."""
    out = {f"rmse.{k}": float(v) for k, v in metrics["rmse"].items()}
    for key, value in metrics["chattering"].items():
        if isinstance(value, list):
            out.update({f"chattering.{key}[{j}]": float(x) for j, x in enumerate(value)})
        else:
            out[f"chattering.{key}"] = float(value)
    return out


def rel(a: float, b: float) -> float:
    return abs(a - b) / max(abs(b), 1e-300)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--save", type=Path, help="write this machine's numbers and series here")
    parser.add_argument("--against", type=Path, help="an .npz saved by --save elsewhere")
    args = parser.parse_args()

    from rovtrack.metrics import compute_metrics
    from rovtrack.scenario import load_scenario
    from rovtrack.sim.engines import run_loop

    reference = json.loads(FIXTURE.read_text())
    other = dict(np.load(args.against)) if args.against else None
    saved: dict[str, np.ndarray] = {}
    worst_fixture = worst_other = worst_series = 0.0
    print(f"NUMBA_CPU_NAME={os.environ.get('NUMBA_CPU_NAME', '(host)')}")
    for run in sorted(reference):
        name, kind = run.split("/")
        result = run_loop(load_scenario(name).build(kind), "compiled")
        here = flat(compute_metrics(result))
        for key, expected in flat(reference[run]).items():
            d = rel(here[key], expected)
            worst_fixture = max(worst_fixture, d)
            line = f"{run:24s} {key:38s} fixture {d:9.2e}"
            saved[f"{run}:{key}"] = np.array(here[key])
            if other is not None:
                d2 = rel(here[key], float(other[f"{run}:{key}"]))
                worst_other = max(worst_other, d2)
                line += f"   other {d2:9.2e}"
            print(line)
        for name_ in SERIES:
            series = getattr(result, name_)
            if series is None:  # no observer
                continue
            saved[f"{run}:series:{name_}"] = series
            if other is not None:
                theirs = other[f"{run}:series:{name_}"]
                scale = max(float(np.abs(theirs).max()), 1e-300)
                d3 = float(np.abs(series - theirs).max()) / scale
                worst_series = max(worst_series, d3)
                print(f"{run:24s} series {name_:31s} max|diff|/max|x| {d3:9.2e}")
    print(f"largest relative difference to the fixture: {worst_fixture:.3e}")
    if other is not None:
        print(f"largest relative difference to {args.against}: {worst_other:.3e}")
        print(f"largest series difference (max |diff| / max |x|): {worst_series:.3e}")
    if args.save:
        np.savez(args.save, **saved)


if __name__ == "__main__":
    main()
