"""rovtrack benchmark's ablation: the held-out runs are stored, the ablation table and the
contribution sentences (observer, super-twisting term; starting and tuned gains) are computed
from them, in benchmark.md, benchmark.json and report.html; a local Dask scheduler gives the
same numbers."""

from __future__ import annotations

import html
import json
import re
import shutil

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from rovtrack.cli import app
from rovtrack.report.tables import fmt_number
from rovtrack.tuning.ablation import AXES

KINDS = ["dsmc", "stdsmc", "ndo-stdsmc", "pid", "ndo-pid"]
HELD = range(2, 7)  # --plants 2 --held-out 5


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "b"
    args = ["benchmark", "scenario-b", "--controllers", ",".join(KINDS), "--trials", "3",
            "--plants", "2", "--held-out", "5", "--out", str(out)]  # fmt: skip
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    return out, result.output


def expected(frame: pd.DataFrame, kind: str, label: str) -> dict:
    """The numbers the ablation must show, computed here from heldout.csv."""
    sub = frame[(frame["controller"] == kind) & (frame["gains"] == label)]
    held = sub[~sub["diverged"]]
    return {
        "objective": float(np.median(sub["score"])),
        **{a: float(np.median(held[f"rmse_{a}"])) for a in AXES},
    }


def test_every_held_out_run_is_stored(bench):
    out, _ = bench
    frame = pd.read_csv(out / "heldout.csv")
    assert len(frame) == len(KINDS) * 2 * len(HELD)
    for (kind, label), sub in frame.groupby(["controller", "gains"]):
        assert kind in KINDS and label in ("start", "tuned")
        assert list(sub["run"]) == list(HELD)
    held = frame[~frame["diverged"]]
    means = held[[f"rmse_{a}" for a in AXES]].mean(axis=1)
    np.testing.assert_allclose(held["score"], means, rtol=1e-12)  # score = mean of the RMSEs
    table = json.loads((out / "benchmark.json").read_text())
    for kind in KINDS:
        for label in ("start", "tuned"):
            want = expected(frame, kind, label)
            got = table["controllers"][kind][label]
            assert got["objective"] == pytest.approx(want["objective"], rel=1e-12)
            for a in AXES:
                assert got["median_rmse"][a][0] == pytest.approx(want[a], rel=1e-12)


def _md_rows(text: str) -> dict[str, list[str]]:
    section = text.split("## Ablation", 1)[1]
    rows = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells and cells[0] in KINDS:
            rows[cells[0]] = cells[1:]
    return rows


def test_benchmark_md_has_the_ablation_table_from_the_stored_runs(bench):
    out, _ = bench
    frame = pd.read_csv(out / "heldout.csv")
    rows = _md_rows((out / "benchmark.md").read_text())
    assert list(rows) == KINDS
    for kind in KINDS:
        s, t = expected(frame, kind, "start"), expected(frame, kind, "tuned")
        want = [s["objective"], t["objective"]]
        for a in AXES:
            want += [s[a], t[a]]
        assert rows[kind] == [f"{v:.4f}" for v in want]


def _html_rows(page: str) -> dict[str, list[str]]:
    block = page.split('<div id="ablation-table">', 1)[1].split("</div>", 1)[0]
    rows = {}
    for tr in re.findall(r"<tr>(.*?)</tr>", block):
        cells = [html.unescape(c) for c in re.findall(r"<td[^>]*>(.*?)</td>", tr)]
        if cells:
            rows[cells[0]] = cells[1:]
    return rows


def test_report_html_shows_the_ablation_and_follows_heldout_csv(bench, tmp_path):
    source, _ = bench
    out = tmp_path / "copy"
    shutil.copytree(source, out)
    page = (out / "report.html").read_text()
    assert "Ablation: starting against tuned gains" in page and "data:image/png;base64," in page
    assert "http://" not in page and "https://" not in page  # self-contained
    frame = pd.read_csv(out / "heldout.csv")
    rows = _html_rows(page)
    assert list(rows) == KINDS
    x_start = expected(frame, "stdsmc", "start")["x"]
    assert rows["stdsmc"][2] == fmt_number(x_start)  # objective start, tuned, then x start
    # the page is recomputed from the stored runs: change them and the page follows
    changed = frame.copy()
    mask = (changed["controller"] == "stdsmc") & (changed["gains"] == "start")
    changed.loc[mask, "rmse_x"] *= 10.0
    changed.to_csv(out / "heldout.csv", index=False)
    result = CliRunner().invoke(app, ["report", str(out)])
    assert result.exit_code == 0, result.output
    rows = _html_rows((out / "report.html").read_text())
    assert rows["stdsmc"][2] == fmt_number(10.0 * x_start) != fmt_number(x_start)


def test_the_contributions_of_the_observer_and_the_super_twisting_term(bench):
    out, output = bench
    frame = pd.read_csv(out / "heldout.csv")
    ablation = json.loads((out / "benchmark.json").read_text())["ablation"]
    pairs = [(c["term"], c["without"], c["with"]) for c in ablation["contributions"]]
    assert pairs == [
        ("observer", "stdsmc", "ndo-stdsmc"),
        ("observer", "pid", "ndo-pid"),
        ("super-twisting term", "dsmc", "stdsmc"),
    ]
    page = html.unescape((out / "report.html").read_text())
    for c, sentence in zip(ablation["contributions"], ablation["sentences"], strict=True):
        assert "with the starting gains" in sentence and "with the tuned gains" in sentence
        for label in ("start", "tuned"):
            a, b = expected(frame, c["without"], label), expected(frame, c["with"], label)
            assert c[label]["objective"] == pytest.approx([a["objective"], b["objective"]])
            assert f"{a['objective']:.4g} → {b['objective']:.4g}" in sentence
            change = (b["objective"] - a["objective"]) / a["objective"]
            assert c[label]["change"] == pytest.approx(change)
            for axis in AXES:
                assert c[label]["axes"][axis] == pytest.approx((b[axis] - a[axis]) / a[axis])
            pick = frame[frame["gains"] == label].pivot(
                index="run", columns="controller", values="score"
            )
            wins = float(np.mean(pick[c["with"]] < pick[c["without"]]))
            assert c[label]["wins"] == pytest.approx(wins)
        assert sentence in output  # printed by the command, one line each
        assert sentence in page
        assert sentence in (out / "benchmark.md").read_text()


def test_report_on_a_benchmark_without_its_held_out_runs_is_exit_2(bench, tmp_path):
    source, _ = bench
    out = tmp_path / "old"
    shutil.copytree(source, out)
    (out / "heldout.csv").unlink()
    result = CliRunner().invoke(app, ["report", str(out)])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and "heldout.csv" in lines[0] and "--resume" in lines[0]


def test_a_benchmark_on_a_local_scheduler_gives_the_same_numbers(tmp_path):
    from rovtrack.scenario import load_scenario
    from rovtrack.tuning.benchmark import run_benchmark
    from rovtrack.tuning.study import TuningPlan

    base = TuningPlan(load_scenario("scenario-b"), "pid", 4, plants=2, seed=3, held_out=3,
                      batch=2)  # fmt: skip
    here = run_benchmark(base, ["pid", "ndo-pid"], tmp_path / "here")
    there = run_benchmark(base, ["pid", "ndo-pid"], tmp_path / "dask", scheduler="local",
                          workers=2)  # fmt: skip
    assert there["controllers"] == here["controllers"]
    assert there["ablation"] == here["ablation"]
    assert (tmp_path / "dask" / "heldout.csv").read_text() == (
        tmp_path / "here" / "heldout.csv"
    ).read_text()
    for kind in ("pid", "ndo-pid"):
        a = pd.read_csv(tmp_path / "here" / kind / "trials.csv")
        b = pd.read_csv(tmp_path / "dask" / kind / "trials.csv")
        pd.testing.assert_frame_equal(
            a.filter(regex="^(number|value|params_)"),
            b.filter(regex="^(number|value|params_)"),
            check_exact=True,
        )


@pytest.mark.parametrize("damage", ["[1, 2]", '{"controllers": {}}', '{"scenario": "x"}'])
def test_report_on_a_benchmark_json_of_the_wrong_shape_is_one_line(bench, tmp_path, damage):
    """Valid JSON that is not what `rovtrack benchmark` writes: one line naming the file."""
    source, _ = bench
    out = tmp_path / "damaged"
    shutil.copytree(source, out)
    (out / "benchmark.json").write_text(damage, encoding="utf-8")
    result = CliRunner().invoke(app, ["report", str(out)])
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and "benchmark.json: damaged" in lines[0], lines
