"""Paths that used to fall silently to a default are errors with a clear message (#16 item 6)."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from rovtrack.ocean import currents
from rovtrack.ocean.disturbance import CableTMS, Constant, Sinusoid
from rovtrack.report.build import SIX_DOF_DIR, _six_dof_section
from rovtrack.report.realism import realistic_figure_jobs, realistic_section
from rovtrack.store.storage import RunDirectoryError
from rovtrack.vehicle.loader import load_preset
from rovtrack.vehicle.model import VehicleModel, VehicleModel6, build_model


@pytest.mark.parametrize(
    "make",
    [
        lambda frame: Sinusoid([1.0] * 4, [0.1] * 4, frame=frame),
        lambda frame: Constant([1.0, 0.0, 0.0, 0.0], frame=frame),
        lambda frame: CableTMS(frame=frame),
    ],
    ids=["sinusoid", "constant", "cable-tms"],
)
def test_an_unknown_frame_is_refused_by_every_disturbance(make):
    with pytest.raises(ValueError, match=r"frame: expected one of .*'Inertial'"):
        make("Inertial")
    for frame in ("body", "inertial"):
        assert make(frame).frame == frame


def test_the_frame_is_applied_in_the_python_shell():
    """The shells evaluate their own law (no import of the engines' dispatch): an inertial
    force is rotated by J(psi)^T, a body one is not."""
    eta = np.array([0.0, 0.0, 0.0, np.pi / 2])
    body = Constant([1.0, 0.0, 0.0, 0.0], frame="body")(0.0, eta, np.zeros(4))
    inertial = Constant([1.0, 0.0, 0.0, 0.0], frame="inertial")(0.0, eta, np.zeros(4))
    np.testing.assert_allclose(body, [1.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(inertial, [0.0, -1.0, 0.0, 0.0], atol=1e-15)  # north is -y
    t = 2.0
    s = Sinusoid([3.0, 0.0, 0.0, 2.0], [0.5, 0.0, 0.0, 0.25], [0.1, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(
        s(t, np.zeros(4), np.zeros(4)), [3.0 * np.sin(1.1), 0.0, 0.0, 2.0 * np.sin(0.5)]
    )


def test_an_unknown_restoring_sign_is_refused():
    p4, p6 = load_preset("haima").params, load_preset("haima-6dof").params
    for cls, p in ((VehicleModel, p4), (VehicleModel6, p6)):
        with pytest.raises(ValueError, match=r"restoring: expected one of .*'Paper'"):
            cls.from_params(p, "Paper")
    paper, fossen = build_model(p4, "paper"), build_model(p4, "fossen")
    assert paper.restoring[2] == p4.W_minus_B == -fossen.restoring[2]


def test_advance_refuses_an_unknown_current_tag_as_initial_does():
    block = currents.CurrentModel("constant", (0.1, 0.2, 0.0)).pack()
    now, following = np.zeros(3), np.array([0.1, 0.2, 0.0])
    currents.advance(block, 0.01, now, following)  # a known tag: v_k <- v_{k+1}
    np.testing.assert_array_equal(now, [0.1, 0.2, 0.0])
    block[currents.C_KIND] = 7.0
    with pytest.raises(ValueError, match="unknown current tag"):
        currents.initial(block, np.zeros(3))
    with pytest.raises(ValueError, match="unknown current tag"):
        currents.advance(block, 0.01, now, following)


def test_a_damaged_six_dof_table_is_an_error_naming_it(tmp_path):
    metrics = tmp_path / SIX_DOF_DIR / "metrics.json"
    assert _six_dof_section(metrics) == ""  # not run: no section (optional by design)
    metrics.parent.mkdir()
    metrics.write_text('{"A": {"dsmc": {"rmse": ', encoding="utf-8")
    with pytest.raises(RunDirectoryError, match=r"metrics\.json is damaged"):
        _six_dof_section(metrics)
    metrics.write_text(json.dumps({"A": {"dsmc": {"rmse": {"x": 0.25}}}}), encoding="utf-8")
    assert "0.25" in _six_dof_section(metrics)


@pytest.mark.parametrize("name", ["metrics.json", "realism.json"])
def test_a_damaged_realistic_file_is_an_error_naming_it(tmp_path, name):
    directory = tmp_path / "realistic"
    directory.mkdir()
    assert realistic_section(directory, tmp_path) == ""  # not run: no section
    (directory / name).write_text("{not json", encoding="utf-8")
    with pytest.raises(RunDirectoryError, match=f"{re.escape(name)} is damaged"):
        realistic_section(directory, tmp_path)
    with pytest.raises(RunDirectoryError, match=f"{re.escape(name)} is damaged"):
        realistic_figure_jobs(directory)


def test_a_missing_realistic_run_is_an_error_not_a_missing_figure(tmp_path):
    directory = tmp_path / "realistic"
    directory.mkdir()
    (directory / "metrics.json").write_text(
        json.dumps({"B": {"ndo-stdsmc": {"rmse": {"x": 0.1}}}}), encoding="utf-8"
    )
    with pytest.raises(RunDirectoryError, match="ndo-stdsmc"):
        realistic_figure_jobs(directory)


def test_the_monte_carlo_summary_has_no_palette_of_its_own():
    from rovtrack.montecarlo import summary

    assert not hasattr(summary, "_PALETTE") and not hasattr(summary, "_OTHER")


def test_plot_of_a_time_series_with_an_infinity_is_one_line(tmp_path):
    """A time series rovtrack wrote holds finite numbers only (a diverged run is never written):
    an infinity is a damaged or foreign file, named with its column and row, exit 2 and no
    figures, not a matplotlib traceback."""
    import numpy as np
    import pandas as pd
    from typer.testing import CliRunner

    from rovtrack.cli import app

    run = tmp_path / "run"
    assert CliRunner().invoke(app, ["run", "scenario-a", "--out", str(run)]).exit_code == 0
    frame = pd.read_parquet(run / "timeseries.parquet")
    frame.loc[5, "u_1"] = np.inf
    frame.to_parquet(run / "timeseries.parquet")
    result = CliRunner().invoke(app, ["plot", str(run)])
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "'u_1'" in lines[0] and "row 5" in lines[0], lines
    assert not (run / "figures").exists()
