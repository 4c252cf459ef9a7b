"""``rovtrack identify`` and ``rovtrack excite`` (docs/identify.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .names import DOF_NAMES, GROUPS


def _names(text: str | None, choices, option: str) -> tuple:
    from ..console import fail

    if text is None:
        return tuple(choices)
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    bad = [n for n in names if n not in choices]
    if bad or not names:
        fail(f"{option}: unknown value {','.join(bad) or text!r} (expected a comma-separated "
             f"list of: {', '.join(choices)})")  # fmt: skip
    return names


def identify_command(
    logs: Annotated[
        list[Path],
        typer.Argument(help="Run directories, CSV logs, ArduSub .tlog or .bin, ROS 2 bags."),
    ],
    vehicle: Annotated[
        str,
        typer.Option(
            "--vehicle",
            help="BASE: a preset name or a vehicle file; everything not identified is its.",
        ),
    ],
    out_dir: Annotated[Path, typer.Option("--out", help="Output directory.")],
    dof: Annotated[
        str | None,
        typer.Option(
            "--dof",
            help="DoFs to identify, comma-separated: "
            "surge,sway,heave,roll,pitch,yaw (default all).",
        ),
    ] = None,
    free: Annotated[
        str | None,
        typer.Option(
            "--free",
            help="Parameter groups: added_mass,"
            "linear_damping,quadratic_damping,restoring (default all).",
        ),
    ] = None,
    window: Annotated[float, typer.Option("--window", help="Savitzky-Golay window, s.")] = 1.0,
    inputs: Annotated[
        str,
        typer.Option(
            "--input",
            help="auto | wrench | thrust: which logged input to use (auto: the wrench if logged).",
        ),
    ] = "auto",
    thruster_lag: Annotated[
        float,
        typer.Option(
            "--thruster-lag",
            help="First-order lag of the thrusters (s) applied to logged thrust commands.",
        ),
    ] = 0.0,
    hold_out: Annotated[
        float,
        typer.Option(
            "--hold-out", help="Share of each log's end kept out of the fit for the held-out check."
        ),
    ] = 0.2,
    voltage: Annotated[
        float,
        typer.Option("--voltage", help="Battery voltage of an ArduSub log's T200s (10-20 V)."),
    ] = 16.0,
    method: Annotated[
        str,
        typer.Option(
            "--method",
            help="oe: equation error refined by output error (default); ee: equation error only.",
        ),
    ] = "oe",
    attitude: Annotated[
        str,
        typer.Option(
            "--attitude",
            help="fused: the AHRS fused with the gyros by a Kalman smoother (default); "
            "measured: as logged.",
        ),
    ] = "fused",
    attitude_gain: Annotated[
        float,
        typer.Option(
            "--attitude-gain",
            help="1/s: the output error simulates the attitude pulled to the logged one at this "
            "rate; 0: the logged attitude as it is.",
        ),
    ] = 1.0,
    odom_topic: Annotated[
        str, typer.Option("--odom-topic", help="ROS 2 bag: the nav_msgs/msg/Odometry topic.")
    ] = "/odom",
    thrust_topic: Annotated[
        str | None,
        typer.Option(
            "--thrust-topic",
            help="ROS 2 bag: a std_msgs/msg/Float64MultiArray topic of thrusts (N), or a name "
            "with {j} for one std_msgs/msg/Float64 topic per thruster (j from 0).",
        ),
    ] = None,
    wrench_topic: Annotated[
        str | None,
        typer.Option(
            "--wrench-topic", help="ROS 2 bag: a geometry_msgs/msg/WrenchStamped body wrench."
        ),
    ] = None,
    ros_frames: Annotated[
        str,
        typer.Option("--ros-frames", help="ROS 2 bag: enu (ENU/FLU, REP 103) or ned (NED/FRD)."),
    ] = "enu",
) -> None:
    """Identify a vehicle's added mass, damping and restoring terms from logs.

    Writes DIR/vehicle.toml (a vehicle file: every identified value's source names the logs,
    the method and its 95 % interval) and DIR/identify.json (estimates, intervals, standard
    errors, identifiability, the fit per DoF and on held-out data) and DIR/report.html.
    """
    from ..console import check_choice, errors, fail, note, out
    from ..vehicle.loader import load_vehicle
    from .logs import read_log
    from .outputs import identified_vehicle_toml, summary_json
    from .pipeline import Settings, identify, write_outputs
    from .report import report_html
    from .ros2 import Topics

    check_choice(inputs, ["auto", "wrench", "thrust"], "--input")
    check_choice(method, ["oe", "ee"], "--method")
    check_choice(attitude, ["fused", "measured"], "--attitude")
    check_choice(ros_frames, ["enu", "ned"], "--ros-frames")
    if not 0.0 <= hold_out < 0.9:
        fail(f"--hold-out: expected 0 to 0.9, got {hold_out}")
    if window <= 0 or thruster_lag < 0 or attitude_gain < 0:
        fail("--window must be > 0 s, --thruster-lag >= 0 s and --attitude-gain >= 0 1/s")
    dofs = tuple(DOF_NAMES.index(n) for n in _names(dof, DOF_NAMES, "--dof"))
    settings = Settings(
        dofs=dofs,
        groups=_names(free, GROUPS, "--free"),
        window=window,
        inputs=inputs,
        thruster_lag=thruster_lag,
        hold_out=hold_out,
        method=method,
        attitude=attitude,
        attitude_gain=attitude_gain,
    )
    with errors("interrupted (Ctrl-C); nothing was written"):
        base = load_vehicle(vehicle)
        note(f"identifying {base.name} from {len(logs)} log(s) ...")
        topics = Topics(odom_topic, thrust_topic, wrench_topic, ros_frames)
        read = [read_log(p, len(base.thrusters), voltage, topics) for p in logs]
        result, summary = identify(read, base, settings)
        name = f"{base.name}-identified"
        files = {
            "vehicle.toml": identified_vehicle_toml(result, base, summary, name),
            "identify.json": summary_json(summary),
            "report.html": report_html(summary),
        }
        write_outputs(out_dir, files)
    ok = sum(result.identifiable.values())
    for weak in summary["weakly_excited"]:
        note(f"warning: {weak} is barely excited in every log")
    out.print(f"{name}: {ok} of {len(result.params)} parameters identified -> {out_dir}",
              highlight=False)  # fmt: skip


def excite_command(
    vehicle: Annotated[str, typer.Argument(help="A preset name or a vehicle file.")],
    out_dir: Annotated[Path, typer.Option("--out", help="Output directory.")],
    duration: Annotated[float, typer.Option("--duration", help="Record length, s.")] = 300.0,
    dt: Annotated[float, typer.Option("--dt", help="Sample time, s.")] = 0.02,
    dof: Annotated[str | None, typer.Option("--dof", help="DoFs to excite (default all).")] = None,
    fraction: Annotated[
        float, typer.Option("--fraction", help="Share of the thrust limits the excitation may use.")
    ] = 0.8,
    f_high: Annotated[float, typer.Option("--f-high", help="Highest frequency, Hz.")] = 0.5,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the random phases.")] = 0,
    depth: Annotated[float, typer.Option("--depth", help="Initial depth, m.")] = 10.0,
) -> None:
    """Write an excitation for a vehicle: a multisine wrench per DoF within the thruster limits.

    DIR/excite.toml plays it in rovtrack (rovtrack run DIR/excite.toml, then rovtrack identify
    on the run); DIR/excitation.csv has the thruster forces to play on the real vehicle.
    """
    from ..console import errors, fail, out
    from ..vehicle.loader import load_vehicle
    from .excitation import multisine
    from .outputs import excitation_csv, excitation_scenario
    from .pipeline import write_outputs

    if not (duration > 0 and dt > 0 and 0 < fraction <= 1 and f_high > 0):
        fail("--duration, --dt, --f-high must be > 0 and --fraction in (0, 1]")
    dofs = tuple(DOF_NAMES.index(n) for n in _names(dof, DOF_NAMES, "--dof"))
    with errors("interrupted (Ctrl-C); nothing was written"):
        v = load_vehicle(vehicle)
        if v.dof != 6:
            fail(f"{vehicle}: excite needs a 6-DoF vehicle")
        ex = multisine(v, duration, dt, dofs, f_high=f_high, fraction=fraction, seed=seed)
        path = Path(vehicle)
        ref = (f"file = {str(path.resolve())!r}" if path.exists()
               else f"preset = {vehicle!r}")  # fmt: skip
        write_outputs(out_dir, {"excite.toml": excitation_scenario(ex, ref, v.name, depth),
                                "excitation.csv": excitation_csv(ex)})  # fmt: skip
    peak = ", ".join(f"{DOF_NAMES[i]} {ex.amplitudes[i]:.3g}" for i in dofs)
    out.print(f"excitation of {v.name} (peak wrench {peak}) -> {out_dir}", highlight=False)


def register(app: typer.Typer) -> None:
    """Add ``identify`` and ``excite`` to ``app``."""
    app.command("identify")(identify_command)
    app.command("excite")(excite_command)
