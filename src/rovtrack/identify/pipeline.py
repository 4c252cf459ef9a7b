"""From logs to an identified vehicle: prepare, estimate, check on held-out data, write.

:func:`identify` is the library behind ``rovtrack identify`` (docs/identify.md).
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..actuators.configuration import ThrusterConfig
from ..errors import ScenarioError
from ..vehicle.params import Vehicle
from . import signals
from .estimate import Estimate, Segment, estimate
from .logs import Log, LogError
from .model import describe, model_forces, parameters
from .names import DOF_NAMES, GROUPS

#: How each ``--method`` is named in the outputs.
METHODS = {
    "ee": "equation-error least squares (Savitzky-Golay derivatives), Newey-West 95 % intervals",
    "oe": "equation-error least squares (Savitzky-Golay derivatives) refined by output error "
    "(scipy least_squares on simulated velocities), Gauss-Newton/Newey-West 95 % intervals",
}
#: What ``DIR`` may hold to be replaced by a new identification.
OUTPUTS = ("vehicle.toml", "identify.json", "report.html", "excite.toml", "excitation.csv")


@dataclass(frozen=True)
class Settings:
    """How to identify (the options of ``rovtrack identify``).

    dofs : DoF indices (0-5: surge, sway, heave, roll, pitch, yaw) whose equations and
        parameters are identified.  groups : parameter groups (:data:`.model.GROUPS`).
    window : Savitzky-Golay window, s.  order : its polynomial degree.
    inputs : ``"auto"`` (the log's wrench if it has one, else its thrusts), ``"wrench"`` or
        ``"thrust"`` (through BASE's ``B_T`` and a first-order lag of ``thruster_lag`` s).
    hold_out : the share of each log's end kept out of the fit, for the held-out check.
    method : ``"oe"`` (equation error, then output-error refinement) or ``"ee"`` (equation
        error only).
    attitude : ``"fused"`` (the AHRS's attitude fused with the gyros' rates by the smoother
        of :mod:`.attitude`; a log without body rates has nothing to fuse and keeps its
        attitude) or ``"measured"`` (the logged attitude as it is).
    attitude_gain : 1/s; > 0: the output error simulates the attitude too, pulled towards the
        logged (fused) one at this rate (:mod:`.simulate`); 0: the logged attitude drives the
        restoring moments as it is.
    """

    dofs: tuple[int, ...] = (0, 1, 2, 3, 4, 5)
    groups: tuple[str, ...] = GROUPS
    window: float = 1.0
    order: int = 3
    inputs: str = "auto"
    thruster_lag: float = 0.0
    hold_out: float = 0.2
    method: str = "oe"
    attitude: str = "fused"
    attitude_gain: float = 1.0


def with_attitude(log: Log, settings: Settings) -> Log:
    """``log`` with its roll, pitch and yaw fused with its body rates (:mod:`.attitude`) when
    ``settings.attitude`` is ``"fused"`` and the log has rates; else ``log`` itself."""
    if settings.attitude == "measured" or log.nu is None:
        return log
    from .attitude import fused_attitude

    eta = log.eta.copy()
    eta[:, 3:] = fused_attitude(log.t, log.eta[:, 3:], log.nu[:, 3:])
    return dataclasses.replace(log, eta=eta)


def wrench_of(log: Log, vehicle: Vehicle, settings: Settings) -> np.ndarray:
    """The body wrench (n, 6) the log's input stands for (:class:`Settings` ``inputs``)."""
    use = settings.inputs
    if use == "auto":
        use = "wrench" if log.wrench is not None else "thrust"
    if use == "wrench":
        if log.wrench is None:
            raise LogError(log.source, "", "--input wrench: the log has no tau_X..tau_N")
        return log.wrench
    if log.thrust is None:
        raise LogError(log.source, "", "--input thrust: the log has no thrust_j columns")
    config = ThrusterConfig.from_vehicle(vehicle)
    if log.thrust.shape[1] != config.count:
        raise LogError(log.source, "thrust_*", f"expected {config.count} thrusters (those of "
                       f"{vehicle.name}), got {log.thrust.shape[1]}")  # fmt: skip
    delivered = signals.first_order_lag(log.thrust, log.dt, settings.thruster_lag)
    return delivered @ config.matrix.T


def measured(log: Log, vehicle: Vehicle, settings: Settings) -> dict:
    """The log for the output error: pose and velocity un-held, the wrench held per sample,
    and ``fresh``: the rows where the held velocity sensors have new samples (the residuals
    are taken there only: no interpolated value, independent noise), or None."""
    t = log.t
    eta = np.column_stack([signals.unhold(t, c) for c in log.eta.T])
    eta[:, 5] = np.unwrap(eta[:, 5])  # the simulated yaw is continuous
    fresh = None
    if log.nu is None:
        nu = signals.body_velocity(eta, signals.savgol(eta, log.dt, settings.window, 3, 1))
    else:
        nu = np.column_stack([signals.unhold(t, c) for c in log.nu.T])
        for i in settings.dofs:  # the rows where every held velocity has a new sample
            rows = signals.fresh_rows(log.nu[:, i])
            if rows is not None:
                fresh = rows if fresh is None else fresh & rows
    tau = wrench_of(log, vehicle, settings)
    return {"eta": eta, "nu": nu, "tau": tau, "dt": log.dt, "fresh": fresh,
            "gain": settings.attitude_gain}  # fmt: skip


def prepare(log: Log, vehicle: Vehicle, settings: Settings) -> Segment:
    """Smoothed signals and derivatives of one log, the filter's edges cut off."""
    dt, t = log.dt, log.t
    eta = np.column_stack([signals.unhold(t, c) for c in log.eta.T])
    held = wrench_of(log, vehicle, settings)  # over [t_k, t_k+1): to t_k, the two steps' mean
    tau = np.vstack([held[:1], 0.5 * (held[1:] + held[:-1])])
    if log.nu is None:
        nu = signals.body_velocity(eta, signals.savgol(eta, dt, settings.window, 3, deriv=1))
    else:
        nu = np.column_stack([signals.unhold(t, c) for c in log.nu.T])
    smooth = lambda x, d=0: signals.savgol(x, dt, settings.window, settings.order, d)  # noqa: E731
    cut = signals.window_samples(settings.window, dt, settings.order)
    if t.size <= 4 * cut:
        raise LogError(log.source, "", f"too short for a {settings.window:g} s window")
    rows = slice(cut, -cut)
    return Segment(log.source, t[rows], smooth(eta)[rows], smooth(nu)[rows],
                   smooth(nu, 1)[rows], smooth(tau)[rows], lags=cut)  # fmt: skip


def split(log: Log, share: float) -> tuple[Log, Log | None]:
    """The log's first ``1 - share`` to fit on and the rest to check the fit on."""
    if share <= 0:
        return log, None
    n = log.t.size
    k = round(n * (1.0 - share))
    return log.part(slice(0, k)), log.part(slice(k, n))


def nrmse(seg: Segment, params, dofs) -> dict[str, float]:
    """Per DoF: 100 RMS(tau - model force) / std(tau), % (equation error on ``seg``)."""
    f = model_forces(params, seg.eta, seg.nu, seg.nu_dot)
    out = {}
    for i in dofs:
        spread = float(np.std(seg.tau[:, i]))
        rms = float(np.sqrt(np.mean((seg.tau[:, i] - f[:, i]) ** 2)))
        out[DOF_NAMES[i]] = 100.0 * rms / spread if spread > 0 else float("nan")
    return out


#: The first seconds of a simulated log left out of its NRMSE (the initial velocity's transient).
SETTLE = 5.0


def simulated(log: dict, candidates) -> np.ndarray:
    """Velocities (K, n, 6) of ``candidates`` driven by a :func:`measured` log."""
    from .simulate import simulate_velocities

    return simulate_velocities(candidates, log["eta"], log["tau"], log["nu"][0], log["dt"],
                               log.get("gain", 0.0))  # fmt: skip


def velocity_nrmse(log: dict, sim: np.ndarray, dofs) -> dict[str, float]:
    """Per DoF: 100 RMS(nu_meas - nu_sim) / std(nu_meas), %, after :data:`SETTLE` s (at the
    fresh samples of held sensors); a candidate that blew up gives inf."""
    start = int(np.ceil(SETTLE / log["dt"]))
    rows = np.arange(start, log["nu"].shape[0])
    if log.get("fresh") is not None:
        rows = rows[log["fresh"][start:]]
    out = {}
    for i in dofs:
        meas, model = log["nu"][rows, i], sim[rows, i]
        spread = float(np.std(meas))
        rms = float(np.sqrt(np.mean((meas - model) ** 2)))
        out[DOF_NAMES[i]] = 100.0 * rms / spread if spread > 0 and np.isfinite(rms) else np.inf
    return out


def weak_dofs(segments: list[Segment], dofs) -> list[str]:
    """DoFs whose velocity barely moves in every log (a warning in the results)."""
    weak = []
    for i in dofs:
        spread = max(float(np.std(s.nu[:, i])) for s in segments)
        if spread < 1e-3:  # m/s or rad/s
            weak.append(DOF_NAMES[i])
    return weak


def identify(logs: list[Log], base: Vehicle, settings: Settings):
    """Identify ``base``'s parameters from ``logs``; returns (estimate, summary dict)."""
    if base.dof != 6:
        raise ScenarioError(base.name, "dof", "identification needs a 6-DoF vehicle (dof = 6)")
    if settings.method not in ("oe", "ee"):
        raise ValueError(f"method: expected 'oe' or 'ee', got {settings.method!r}")
    if settings.attitude not in ("fused", "measured"):
        raise ValueError(f"attitude: expected 'fused' or 'measured', got {settings.attitude!r}")
    fit, held, parts = [], [], []
    for log in logs:
        a, b = split(with_attitude(log, settings), settings.hold_out)
        parts.append(a)
        fit.append(prepare(a, base, settings))
        if b is not None:
            held.append(measured(b, base, settings))
    params = parameters(settings.dofs, settings.groups)
    result = estimate(fit, base.params, params, settings.dofs)
    if settings.method == "oe":
        result = refined(result, [measured(a, base, settings) for a in parts], base, settings)
    fitted = [measured(a, base, settings) for a in parts]
    summary = summarize(result, base, settings, fit, fitted, held)
    return result, summary


def refined(ee: Estimate, logs: list[dict], base: Vehicle, settings: Settings) -> Estimate:
    """The output-error refinement (:mod:`.output_error`) of every parameter, started from the
    equation error's estimate where it found one that is physical (added mass >= 0, damping
    <= 0), else from BASE; the output error applies the identifiability rules itself (the
    equation error's verdicts, made on noisy regressors, are not carried over)."""
    from .model import with_values
    from .output_error import refine

    start = {p.name: ee.values[p.name] for p in ee.free if _physical(p, ee.values[p.name])}
    values, cov, condition, reasons, _ = refine(
        logs, base.params, with_values(base.params, start), ee.params, settings.dofs
    )
    free = [p for p in ee.params if p.name in values]
    se = np.sqrt(np.maximum(np.diag(cov), 0.0)) if free else np.zeros(0)
    corr = cov / np.outer(se, se) if free else cov
    all_values = {p.name: _base_value(base, p.name) for p in ee.params}
    all_values.update(values)
    stderr = {p.name: float("nan") for p in ee.params}
    stderr.update({p.name: float(s) for p, s in zip(free, se, strict=True)})
    why = reasons
    return Estimate(ee.params, all_values, stderr, {p.name: p.name in values for p in ee.params},
                    why, corr, condition, with_values(base.params, values), ee.residual_std,
                    free, "output error")  # fmt: skip


def summarize(result: Estimate, base: Vehicle, settings: Settings, fit, fitted, held) -> dict:
    """The content of ``identify.json`` (the simulated velocities in ``"curves"``)."""
    table = {}
    for p in result.params:
        lo, hi = result.interval(p.name) if result.identifiable[p.name] else (None, None)
        se = result.stderr[p.name]
        table[p.name] = {
            "description": describe(p),
            "unit": p.unit,
            "estimate": result.values[p.name],
            "stderr": se if np.isfinite(se) else None,
            "interval95": [lo, hi] if lo is not None else None,
            "identifiable": result.identifiable[p.name],
            "reason": result.reasons.get(p.name),
            "base": float(_base_value(base, p.name)),
        }
    free = [p.name for p in result.free]
    candidates = [result.vehicle, base.params]
    curves = {"fit": [], "held": []}
    nrmse_of = {"fit": {"identified": [], "base": []}, "held": {"identified": [], "base": []}}
    for part, logs in (("fit", fitted), ("held", held)):
        for log in logs:
            sim = simulated(log, candidates)
            curves[part].append((log, sim))
            for who, k in (("identified", 0), ("base", 1)):
                nrmse_of[part][who].append(velocity_nrmse(log, sim[k], settings.dofs))
    held_fit = None
    if held:
        held_fit = {who: _mean_nrmse(v) for who, v in nrmse_of["held"].items()}
    return {
        "base": base.name,
        "logs": sorted({s.source for s in fit}),
        "method": METHODS[settings.method],
        "settings": dataclasses.asdict(settings),
        "parameters": table,
        "correlation": {"names": free, "matrix": np.asarray(result.correlation).tolist()},
        "condition_number": result.condition,
        "fit_nrmse_percent": {who: _mean_nrmse(v) for who, v in nrmse_of["fit"].items()},
        "held_out_nrmse_percent": held_fit,
        "equation_error_nrmse_percent": _mean_nrmse(
            [nrmse(s, result.vehicle, settings.dofs) for s in fit]
        ),
        "weakly_excited": weak_dofs(fit, settings.dofs),
        "curves": curves,
    }


def _physical(p, value: float) -> bool:
    if p.group == "added_mass":
        return value >= 0.0
    return value <= 0.0 if p.group.endswith("damping") else True


def _base_value(base: Vehicle, name: str) -> float:
    from .model import value_of

    return value_of(base.params, name)


def _mean_nrmse(items: list[dict[str, float]]) -> dict[str, float]:
    return {k: float(np.mean([d[k] for d in items])) for k in items[0]} if items else {}


def write_outputs(target: Path, files: dict[str, str]) -> Path:
    """Write ``files`` (name -> text) as the directory ``target``, whole or not at all.

    Built in a hidden sibling and renamed into place; an existing ``target`` is replaced only
    if it holds nothing but :data:`OUTPUTS`.
    """
    target = Path(target)
    if target.exists():
        if not target.is_dir() or any(p.name not in OUTPUTS for p in target.iterdir()):
            raise LogError(str(target), "", "exists and is not an identification's directory: "
                           "refusing to replace it")  # fmt: skip
    target.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-", dir=target.parent))
    try:
        for name, text in files.items():
            (stage / name).write_text(text, encoding="utf-8")
        if target.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{target.name}.old-", dir=target.parent))
            os.replace(target, old / "x")
            os.replace(stage, target)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(stage, target)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return target
