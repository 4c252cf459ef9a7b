"""Paired comparison of two Monte Carlo campaigns of one controller (docs/anti_windup.md).

Usage::

    .venv/bin/python examples/anti-windup/compare.py mc-b-none mc-b-aw-stdsmc stdsmc

Prints RMSE percentiles (50/95/max) per axis, the share of plants that lose tracking
(max(RMSE x, RMSE y) > 1 m), the share where the second campaign has the lower mean RMSE, the
median saturation of thrusters 1-4 and the median chattering (TV per thruster per second).
Both campaigns must use the same seed and number of runs, so that row i is the same plant.
"""

from __future__ import annotations

import sys

import pandas as pd

AXES = ("x", "y", "z", "psi")


def load(run_dir: str, kind: str) -> pd.DataFrame:
    frame = pd.read_parquet(f"{run_dir}/results.parquet")
    return frame[frame.controller == kind].set_index("index").sort_index()


def describe(label: str, f: pd.DataFrame) -> str:
    cells = [
        f"{a} {f[f'rmse_{a}'].median():.3f}/{f[f'rmse_{a}'].quantile(0.95):.3f}/"
        f"{f[f'rmse_{a}'].max():.3f}"
        for a in ("x", "y", "psi")
    ]
    lost = (f[["rmse_x", "rmse_y"]].max(axis=1) > 1.0).mean()
    sat = f[[f"saturation_{j}" for j in range(1, 5)]].mean(axis=1).median()
    return (
        f"{label:12s} n={len(f)} diverged={int(f.diverged.sum())} {' '.join(cells)} "
        f"lost={100 * lost:.0f}% sat1-4={sat:.3f} tv/s={f.tv_per_second_mean.median():.0f}"
    )


def main(base_dir: str, other_dir: str, kind: str) -> None:
    base, other = load(base_dir, kind), load(other_dir, kind)
    if not (base.delta_Xu == other.delta_Xu).all():
        raise SystemExit("the campaigns do not hold the same plants (seed or runs differ)")
    print(describe(base_dir, base))
    print(describe(other_dir, other))
    cols = [f"rmse_{a}" for a in AXES]
    better = (other[cols].mean(axis=1) < base[cols].mean(axis=1)).mean()
    print(f"{other_dir} has the lower mean RMSE on {100 * better:.0f}% of plants")


if __name__ == "__main__":
    if len(sys.argv) != 4:
        raise SystemExit(__doc__)
    main(*sys.argv[1:])
