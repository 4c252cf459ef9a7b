"""The paper's claims about Figures 4–11 and Tables 3–4, checked against our runs.

Each check turns one sentence of the paper's §4 into a comparison of our numbers and says
whether it holds, holds in part, or does not hold, with the numbers as evidence. The thresholds
are stated in the evidence text; they are this report's reading of the paper's words, not the
paper's.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..axes import AXES, SYMBOLS
from .figures import window_tv
from .runset import LoadedRun
from .style import controller_name

HOLDS = "holds"
PARTLY = "partly"
FAILS = "does not hold"

#: The paper's three controllers: DSMC, STDSMC, NDO-STDSMC.
PAPER_THREE = ("dsmc", "stdsmc", "ndo-stdsmc")
#: "Almost the same" chattering: largest over smallest mean total variation below this.
SAME_CHATTER_RATIO = 1.25
#: "Clearly less" chattering: total variation below this fraction of the other controller's.
LESS_CHATTER = 0.8
#: "Short-term" saturation: at most this fraction of the run at a limit, per thruster.
SHORT_SATURATION = 0.10
#: "Very accurate" estimate: observer RMSE below this fraction of the RMS of tau_L, per axis.
ACCURATE_OBSERVER = 0.05


@dataclass(frozen=True)
class Claim:
    """One checked claim: where the paper makes it, its words, our verdict and the numbers."""

    scenario: str
    source: str
    statement: str
    verdict: str
    evidence: str


def _verdict(passed: int, total: int) -> str:
    if total and passed == total:
        return HOLDS
    return PARTLY if passed else FAILS


def _rmse(run: LoadedRun) -> dict[str, float]:
    return run.metrics["rmse"]


def _axes_where(better: LoadedRun, worse: LoadedRun, strict: bool = True) -> list[str]:
    a, b = _rmse(better), _rmse(worse)
    return [ax for ax in AXES if (a[ax] < b[ax] if strict else a[ax] <= b[ax])]


def _axis(ax: str) -> str:
    return SYMBOLS[ax]


def _fmt_axes(axes: list[str]) -> str:
    return ", ".join(map(_axis, axes)) if axes else "none"


def _observer_claim(label: str, source: str, run: LoadedRun) -> Claim:
    from ..metrics import rms  # the accumulator law (loads numba): only here

    r = run.result
    rel = rms(r.tau_hat_L - r.tau_L) / np.maximum(rms(r.tau_L), 1e-12)  # observer_rmse / RMS
    ok = [ax for ax, v in zip(AXES, rel, strict=True) if v < ACCURATE_OBSERVER]
    detail = ", ".join(f"{_axis(ax)} {100 * v:.1f} %" for ax, v in zip(AXES, rel, strict=True))
    return Claim(
        label,
        source,
        "The observer estimates the lumped disturbance very accurately.",
        _verdict(len(ok), len(AXES)),
        f"Estimation RMSE relative to the RMS of τ_L: {detail} "
        f"(read as accurate below {100 * ACCURATE_OBSERVER:.0f} %).",
    )


def check_claims(groups: Mapping[str, Mapping[str, LoadedRun]]) -> list[Claim]:
    """Check the paper's claims that our runs can speak to.

    Parameters
    ----------
    groups : mapping
        ``scenario label ("A"/"B") -> controller kind -> LoadedRun``; missing runs skip the
        claims that need them.

    Returns
    -------
    list of Claim
    """
    claims: list[Claim] = []
    a = groups.get("A", {})
    b = groups.get("B", {})
    n = "ndo-stdsmc"
    if all(k in a for k in PAPER_THREE):
        claims += _scenario_a_claims(a)
    if n in a and a[n].result.tau_hat_L is not None:
        claims.append(_observer_claim("A", "Fig. 6", a[n]))
    if all(k in b for k in PAPER_THREE):
        claims += _scenario_b_claims(b)
    if n in b and b[n].result.tau_hat_L is not None:
        claims.append(_observer_claim("B", "Fig. 11", b[n]))
    if a and b:
        claims += _a_against_b_claims(a, b)
    return claims


def _scenario_a_claims(a: Mapping[str, LoadedRun]) -> list[Claim]:
    """Scenario A: accuracy against DSMC (Fig. 5, Table 3) and chattering in 70-90 s (Fig. 7)."""
    claims: list[Claim] = []
    d, s, n = PAPER_THREE
    st_better, ndo_better = _axes_where(a[s], a[d]), _axes_where(a[n], a[d])
    both = [ax for ax in AXES if ax in st_better and ax in ndo_better]
    claims.append(
        Claim(
            "A",
            "Fig. 5, Table 3",
            "STDSMC and NDO-STDSMC track markedly more accurately than DSMC.",
            _verdict(len(both), len(AXES)),
            f"RMSE of both below DSMC's on: {_fmt_axes(both)} (of x, y, z, ψ). "
            "The paper's own Table 3 has DSMC best in x.",
        )
    )
    better = _axes_where(a[n], a[s])
    claims.append(
        Claim(
            "A",
            "Table 3",
            "NDO-STDSMC's errors are smaller than STDSMC's.",
            _verdict(len(better), len(AXES)),
            f"NDO-STDSMC RMSE below STDSMC's on: {_fmt_axes(better)}.",
        )
    )
    lo, hi = 70.0, 90.0
    tv = {k: float(window_tv(a[k].result, lo, hi).mean()) for k in (d, s, n)}
    wins = [k for k in (d, s) if tv[n] < LESS_CHATTER * tv[k]]
    claims.append(
        Claim(
            "A",
            "Fig. 7",
            "From 70 to 90 s NDO-STDSMC shows almost no chattering, while DSMC and STDSMC "
            "chatter visibly.",
            _verdict(len(wins), 2),
            "Total variation of the thrust in 70–90 s, mean over thrusters: "
            + ", ".join(f"{controller_name(k)} {tv[k]:.0f} N" for k in (d, s, n))
            + f"; NDO-STDSMC clearly below (under {100 * LESS_CHATTER:.0f} % of): "
            + (", ".join(controller_name(k) for k in wins) or "neither")
            + ".",
        )
    )
    return claims


def _scenario_b_claims(b: Mapping[str, LoadedRun]) -> list[Claim]:
    """Scenario B: the RMSE ordering (Fig. 9, Table 4), chattering and saturation (Fig. 10)."""
    claims: list[Claim] = []
    d, s, n = PAPER_THREE
    order = [ax for ax in AXES if _rmse(b[n])[ax] <= _rmse(b[s])[ax] < _rmse(b[d])[ax]]
    claims.append(
        Claim(
            "B",
            "Fig. 9, Table 4",
            "Under large disturbances the ordering is NDO-STDSMC ≤ STDSMC < DSMC.",
            _verdict(len(order), len(AXES)),
            f"The RMSE ordering holds on: {_fmt_axes(order)} (of x, y, z, ψ).",
        )
    )
    tvm = {k: float(b[k].metrics["chattering"]["tv_mean"]) for k in (d, s, n)}
    ratio = max(tvm.values()) / max(min(tvm.values()), 1e-12)
    claims.append(
        Claim(
            "B",
            "Fig. 10",
            "Chattering is almost the same for the three controllers.",
            HOLDS if ratio < SAME_CHATTER_RATIO else FAILS,
            "Mean total variation over thrusters: "
            + ", ".join(f"{controller_name(k)} {tvm[k] / 1000:.1f} kN" for k in (d, s, n))
            + f"; largest/smallest = {ratio:.2f} (read as the same below "
            f"{SAME_CHATTER_RATIO:.2f}).",
        )
    )
    sat = np.asarray(b[n].metrics["saturation"], dtype=float)
    hit = [f"T{j + 1} {100 * v:.1f} %" for j, v in enumerate(sat) if v > 0]
    if not hit:
        verdict = FAILS
    else:
        verdict = HOLDS if sat.max() <= SHORT_SATURATION else PARTLY
    claims.append(
        Claim(
            "B",
            "Fig. 10",
            "The disturbance exceeds single thrusters' capacity at times; some thrusters "
            "saturate for short stretches (thrusters 1–5 in the paper).",
            verdict,
            "NDO-STDSMC time at a limit: "
            + (", ".join(hit) if hit else "none")
            + f" (read as short when at most {100 * SHORT_SATURATION:.0f} % of the run).",
        )
    )
    return claims


def _a_against_b_claims(a: Mapping[str, LoadedRun], b: Mapping[str, LoadedRun]) -> list[Claim]:
    """Scenario B tracks less accurately than A (Figs. 8-9), per controller run in both."""
    claims: list[Claim] = []
    common = [k for k in PAPER_THREE if k in a and k in b]
    worse = [
        k
        for k in common
        if np.mean([_rmse(b[k])[ax] for ax in AXES[:3]])
        > np.mean([_rmse(a[k])[ax] for ax in AXES[:3]])
    ]
    if common:
        claims.append(
            Claim(
                "A/B",
                "Figs. 8–9",
                "Tracking in scenario B is markedly less accurate than in scenario A.",
                _verdict(len(worse), len(common)),
                "Mean position RMSE (x, y, z) larger in B than in A for: "
                f"{', '.join(controller_name(k) for k in worse) or 'none'}.",
            )
        )
    return claims
