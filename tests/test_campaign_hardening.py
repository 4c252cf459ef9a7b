"""Issue 9, item 4: campaigns — the fingerprint covers everything read, chunks are checksummed,
bad manifests, seeds, run counts and schedulers are one-line errors that block no retry."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time
import tracemalloc
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from rovtrack.cli import app
from rovtrack.montecarlo import CampaignError, CampaignPlan, Case, run_campaign
from rovtrack.montecarlo.table import checksum_path, chunk_path, combine_chunks, read_chunk
from rovtrack.scenario import builtin_path, load_scenario

PRESET = builtin_path("scenario-b").parents[2] / "vehicle" / "presets" / "haima.toml"

SCENARIO = """
name = "short-b"
duration = 0.5
dt = 0.01
seed = 11
[vehicle]
{vehicle}
[initial]
eta = [0.0, 1.0, 9.0, 0.0]
[trajectory]
kind = "paper-b"
[[disturbance]]
kind = "sinusoid"
amplitude = [5000.0, 5000.0, 5000.0, 5000.0]
omega = [0.2, 0.3, 0.1, 0.2]
"""


def files(tmp_path: Path, vehicle: str = 'file = "rov.toml"') -> Path:
    shutil.copy(PRESET, tmp_path / "rov.toml")
    path = tmp_path / "s.toml"
    path.write_text(SCENARIO.format(vehicle=vehicle), encoding="utf-8")
    return path


def plan_of(path: Path, runs: int = 6, chunk_size: int = 4) -> CampaignPlan:
    sc = load_scenario(path)
    return CampaignPlan("mc", sc, runs, 1, (Case("dsmc"), Case("stdsmc")), chunk_size)


def one_line(result, *words: str) -> str:
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output and isinstance(result.exception, SystemExit)
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    lines = [line for line in lines if "━" not in line]  # a progress bar may have been drawn
    assert len(lines) == 1 and lines[0].startswith("rovtrack: error: "), lines
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


@pytest.fixture
def campaign(tmp_path):
    path = files(tmp_path)
    out = tmp_path / "mc"
    reference = run_campaign(plan_of(path), out, engine="python").results
    return path, out, reference


# -- the fingerprint ---------------------------------------------------------------------
def test_resume_refuses_after_the_vehicle_file_changed(campaign, tmp_path):
    path, out, _ = campaign
    rov = tmp_path / "rov.toml"
    rov.write_text(rov.read_text().replace("value = 4500.0", "value = 9000.0", 1))
    with pytest.raises(CampaignError) as info:
        run_campaign(plan_of(path), out, resume=True, engine="python")
    message = str(info.value)
    assert "vehicle.parameters.m (campaign: 4500.0, now: 9000.0)" in message
    assert "rov.toml changed" in message


def test_resume_refuses_after_any_change_of_a_file_read(campaign, tmp_path):
    path, out, _ = campaign
    rov = tmp_path / "rov.toml"
    rov.write_text(rov.read_text() + "\n# only a comment\n")
    with pytest.raises(CampaignError, match=r"files\.vehicle .*rov\.toml changed"):
        run_campaign(plan_of(path), out, resume=True, engine="python")
    rov.write_text(PRESET.read_text())  # back as it was: resumes
    assert run_campaign(plan_of(path), out, resume=True, engine="python").chunks_run == 0


def test_resume_refuses_a_vehicle_override_and_a_thruster_change(tmp_path):
    path = files(tmp_path, 'preset = "haima"')
    out = tmp_path / "mc"
    run_campaign(plan_of(path, runs=2), out, engine="python")
    path.write_text(path.read_text().replace('preset = "haima"', 'preset = "haima"\nm = 5000.0'))
    with pytest.raises(CampaignError, match=r"vehicle\.parameters\.m \(campaign: 4500.0"):
        run_campaign(plan_of(path, runs=2), out, resume=True, engine="python")
    other = tmp_path / "other"
    other.mkdir()
    path2 = files(other)
    run_campaign(plan_of(path2, runs=2), other / "mc", engine="python")
    rov = other / "rov.toml"
    rov.write_text(rov.read_text().replace("upper = 3481.4", "upper = 3000.0", 1))
    with pytest.raises(CampaignError, match=r"vehicle\.thrusters\[0\]\.upper"):
        run_campaign(plan_of(path2, runs=2), other / "mc", resume=True, engine="python")


# -- checksums ---------------------------------------------------------------------------
def _flip(path: Path, at: float = 0.5) -> None:
    data = bytearray(path.read_bytes())
    data[int(len(data) * at)] ^= 0x04
    path.write_bytes(bytes(data))


def test_a_flipped_bit_is_named_and_recomputed_on_resume(campaign):
    path, out, reference = campaign
    assert json.loads(checksum_path(out, 1).read_text())["rows"] == 4
    _flip(chunk_path(out, 1))
    with pytest.raises(CampaignError, match=r"chunk-000001\.parquet: checksum mismatch"):
        combine_chunks(out, 3)
    with pytest.raises(CampaignError, match="--resume"):
        read_chunk(out, 1)
    done = run_campaign(plan_of(path), out, resume=True, engine="python")
    assert done.chunks_run == 1 and list(done.damaged) == [1]
    pd.testing.assert_frame_equal(done.results, reference, check_exact=True)


@pytest.mark.parametrize("damage", ["no-sidecar", "bad-sidecar", "truncated-chunk"])
def test_chunks_that_cannot_be_verified_are_redone(campaign, damage):
    path, out, reference = campaign
    if damage == "no-sidecar":
        checksum_path(out, 0).unlink()
    elif damage == "bad-sidecar":
        checksum_path(out, 0).write_text('{"format": ')
    else:
        data = chunk_path(out, 0).read_bytes()
        chunk_path(out, 0).write_bytes(data[: len(data) // 3])
    done = run_campaign(plan_of(path), out, resume=True, engine="python")
    assert list(done.damaged) == [0] and done.chunks_run == 1
    pd.testing.assert_frame_equal(done.results, reference, check_exact=True)


def test_a_chunk_copied_under_another_number_is_named_and_redone(campaign):
    """A chunk file copied with its sidecar under another chunk's number verifies by checksum,
    rows and campaign, but its sidecar records its own number: named, then recomputed."""
    path, out, reference = campaign
    shutil.copy(chunk_path(out, 0), chunk_path(out, 1))
    shutil.copy(checksum_path(out, 0), checksum_path(out, 1))
    with pytest.raises(CampaignError, match=r"chunk-000001\.parquet: .*copied from another"):
        combine_chunks(out, 3)
    done = run_campaign(plan_of(path), out, resume=True, engine="python")
    assert list(done.damaged) == [1] and "copied from another chunk" in done.damaged[1]
    assert done.chunks_run == 1
    pd.testing.assert_frame_equal(done.results, reference, check_exact=True)


def test_resume_removes_only_the_temporaries_of_dead_processes(campaign):
    """A concurrent ``mc --resume`` must not delete the chunk another live process is writing;
    the half-written chunk of a killed process is removed."""
    path, out, reference = campaign
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    try:
        mine = out / "chunks" / f".chunk-000001.parquet.{live.pid}-abcdefgh.tmp"
        gone = out / "chunks" / f".chunk-000002.parquet.{dead.pid}-ijklmnop.tmp"
        mine.write_bytes(b"being written")
        gone.write_bytes(b"half a chunk")
        done = run_campaign(plan_of(path), out, resume=True, engine="python")
        assert mine.exists() and not gone.exists()
        pd.testing.assert_frame_equal(done.results, reference, check_exact=True)
    finally:
        live.kill()
        live.wait()


def test_the_cli_names_the_recomputed_chunk(campaign):
    path, out, _ = campaign
    _flip(chunk_path(out, 2), 0.3)
    args = ["mc", str(path), "--runs", "6", "--seed", "1", "--out", str(out),
            "--controllers", "dsmc,stdsmc", "--engine", "python", "--resume"]  # fmt: skip
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "chunk-000002.parquet" in result.stdout


# -- manifests, seeds, run counts, schedulers ------------------------------------------
def mc_args(path: Path, out: Path, *more: str) -> list[str]:
    return ["mc", str(path), "--runs", "6", "--seed", "1", "--out", str(out), "--controllers",
            "dsmc,stdsmc", "--chunk-size", "4", "--engine", "python", *more]  # fmt: skip


def test_truncated_manifest(campaign):
    path, out, reference = campaign
    manifest = out / "campaign.json"
    manifest.write_text(manifest.read_text()[:200])
    one_line(CliRunner().invoke(app, mc_args(path, out)), "campaign.json", "damaged", "--resume")
    result = CliRunner().invoke(app, mc_args(path, out, "--resume"))
    assert result.exit_code == 0, result.output
    assert "rebuilt" in result.stdout
    pd.testing.assert_frame_equal(
        pd.read_parquet(out / "results.parquet"), reference, check_exact=True
    )
    assert json.loads(manifest.read_text())["complete"] is True


def test_truncated_manifest_with_chunks_of_another_campaign(campaign):
    path, out, _ = campaign
    (out / "campaign.json").write_text("{")
    args = mc_args(path, out, "--resume")
    args[args.index("--seed") + 1] = "2"
    one_line(CliRunner().invoke(app, args), "another campaign")


@pytest.mark.parametrize(
    ("option", "value", "words"),
    [
        ("--seed", "18446744073709551616", ["--seed", "2^63"]),
        ("--seed", "-1", ["--seed"]),
        ("--runs", "1000000000000", ["--runs", "memory", "fewer --runs"]),
        ("--scheduler", "bogus", ["--scheduler", "bogus"]),
        ("--scheduler", "tcp://host-without-port", ["--scheduler"]),
    ],
)
def test_bad_options_exit_2_and_leave_nothing(tmp_path, monkeypatch, option, value, words):
    import rovtrack.montecarlo.campaign as campaign_module

    path = files(tmp_path)
    out = tmp_path / "mc"
    args = mc_args(path, out)
    if option in args:
        args[args.index(option) + 1] = value
    else:
        args += [option, value]

    def never(*_args, **_kwargs):
        raise AssertionError("a refused campaign simulated a chunk")

    with monkeypatch.context() as patch:  # refused before simulating anything (exit 2, not 1)
        patch.setattr(campaign_module, "run_chunk", never)
        one_line(CliRunner().invoke(app, args), *words)
    assert not out.exists()  # nothing that blocks a retry
    assert CliRunner().invoke(app, mc_args(path, out)).exit_code == 0


def test_seed_in_the_scenario_file_is_bounded(tmp_path):
    path = files(tmp_path)
    path.write_text(path.read_text().replace("seed = 11", "seed = 18446744073709551616"))
    one_line(CliRunner().invoke(app, ["check", str(path)]), "seed")


def test_an_unreachable_scheduler_leaves_no_manifest(tmp_path):
    import dask
    import distributed  # noqa: F401  (its config defaults must exist before dask.config.set)

    path = files(tmp_path)
    out = tmp_path / "mc"
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}), pytest.raises(OSError):
        run_campaign(plan_of(path), out, scheduler="tcp://127.0.0.1:9")
    assert not (out / "campaign.json").exists()
    run_campaign(plan_of(path), out, engine="python")  # the retry is not refused


def test_a_huge_campaign_is_refused_before_allocating(tmp_path):
    path = files(tmp_path)
    plan = replace(plan_of(path), runs=10**15)
    # refused before allocating: the peak of what Python and numpy allocate stays small (was a
    # wall-time bound, which a loaded machine can break; tests assert no timing)
    tracemalloc.start()
    try:
        with pytest.raises(CampaignError, match="fewer --runs"):
            run_campaign(plan, tmp_path / "mc")
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 32 * 2**20, peak
    assert not (tmp_path / "mc").exists()


# -- kill -9 ----------------------------------------------------------------------------
def test_kill_9_then_resume_loses_no_row(tmp_path):
    path = files(tmp_path)
    path.write_text(path.read_text().replace("duration = 0.5", "duration = 1.0"))
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "rovtrack.cli", "mc", str(path), "--runs", "40", "--seed", "1",
           "--controllers", "dsmc,stdsmc", "--out", str(out), "--chunk-size", "2",
           "--engine", "python"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 300  # a bound for a loaded machine, not a timing check
    while (
        len(list((out / "chunks").glob("*.sha256.json"))) < 3
        and proc.poll() is None
        and time.monotonic() < deadline
    ):
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    kept = len(list((out / "chunks").glob("chunk-*.parquet")))
    assert 3 <= kept < 40
    sc = load_scenario(path)
    plan = CampaignPlan("mc", sc, 40, 1, (Case("dsmc"), Case("stdsmc")), 2)
    done = run_campaign(plan, out, resume=True, engine="python")
    assert len(done.results) == 80 and done.chunks_reused >= 3
    assert list(done.results["index"]) == [i for i in range(40) for _ in range(2)]
    fresh = run_campaign(replace(plan, runs=4), tmp_path / "fresh", engine="python").results
    pd.testing.assert_frame_equal(
        done.results.iloc[:8].reset_index(drop=True), fresh, check_exact=True
    )
    assert not list((out / "chunks").glob(".*tmp"))


def test_a_ctrl_c_between_a_chunk_and_its_sidecar_waits_for_both(tmp_path, monkeypatch):
    """A Ctrl-C that arrives once the chunk file is written but before its checksum sidecar is
    held until both are on disk: a finished chunk is never left unverifiable (it was redone)."""
    import os

    from rovtrack.montecarlo import table

    previous = signal.signal(signal.SIGINT, signal.default_int_handler)  # as in a command
    real = table._atomic

    def atomic_then_ctrl_c(path, write):
        real(path, write)
        if path.suffix == ".parquet":
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(table, "_atomic", atomic_then_ctrl_c)
    try:
        with pytest.raises(KeyboardInterrupt):
            table.write_chunk(tmp_path, 0, pd.DataFrame({"a": [1.0, 2.0]}), "campaign-key")
    finally:
        signal.signal(signal.SIGINT, previous)
    check = table.read_checksum(tmp_path, 0)
    assert check is not None and check["rows"] == 2 and check["campaign"] == "campaign-key"
    assert table.read_chunk(tmp_path, 0, 2, "campaign-key")["a"].tolist() == [1.0, 2.0]
