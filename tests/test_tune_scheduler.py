"""rovtrack tune on Dask and in batches: the same seed gives the same trials wherever they are
evaluated, bad schedulers write nothing, and killed studies (CMA-ES included) resume as if
never interrupted, every trial once."""

from __future__ import annotations

import signal
import subprocess
import sys
import textwrap
from dataclasses import replace

import pytest
from typer.testing import CliRunner

from oracle import toy_objective as toy
from rovtrack.cli import app
from rovtrack.scenario import load_scenario
from rovtrack.tuning.study import TuningError, TuningPlan, open_study, run_tuning


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("scenario-b")


def toy_plan(scenario, trials, sampler="cmaes", batch=1, seed=7):
    return TuningPlan(scenario, "pid", trials, plants=4, seed=seed, held_out=0, sampler=sampler,
                      batch=batch)  # fmt: skip


def trials_of(result):
    """(number, gains, value) of every complete trial, in trial order."""
    return [
        (t.number, t.params, t.value) for t in result.study.trials if t.state.name == "COMPLETE"
    ]


def states(result):
    return [t.state.name for t in result.study.trials]


# -- Dask ----------------------------------------------------------------------------------


def test_tune_on_a_local_scheduler_repeats_and_matches_this_process(scenario, tmp_path):
    """Real trials (4 of them, in batches of 2, on 3 plants): two runs on a LocalCluster and
    one in this process give the same gains and the same objective values, bit for bit."""
    plan = TuningPlan(scenario, "stdsmc", 4, plants=3, seed=5, held_out=0, batch=2)
    first = run_tuning(plan, tmp_path / "a", scheduler="local", workers=2)
    second = run_tuning(plan, tmp_path / "b", scheduler="local", workers=2)
    here = run_tuning(plan, tmp_path / "c")
    assert len(trials_of(first)) == 4 and states(first) == ["COMPLETE"] * 4
    assert trials_of(first) == trials_of(second)
    assert trials_of(first) == trials_of(here)
    assert len({v for _, _, v in trials_of(first)}) > 1  # the trials did differ


@pytest.mark.parametrize("command", ["tune", "benchmark"])
@pytest.mark.parametrize(
    "option, value, words",
    [
        ("--scheduler", "bogus", "--scheduler: expected 'local' or a Dask scheduler address"),
        ("--scheduler", "tcp://host-without-port", "--scheduler"),
        ("--batch", "0", "--batch: expected at least 1"),
        ("--workers", "0", "--workers: expected a number >= 1"),
    ],
)
def test_bad_options_are_exit_2_with_one_line_and_write_nothing(
    tmp_path, command, option, value, words
):
    out = tmp_path / "never"
    args = [command, "scenario-b", "--trials", "2", "--plants", "2", "--out", str(out),
            option, value]  # fmt: skip
    args += ["--controller", "pid"] if command == "tune" else ["--controllers", "pid"]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rovtrack: error: ") and words in lines[0]
    assert not out.exists()


def test_an_unreachable_scheduler_writes_no_study(scenario, tmp_path):
    import dask
    import distributed  # noqa: F401  (its config defaults must exist before dask.config.set)

    out = tmp_path / "t"
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}), pytest.raises(OSError):
        run_tuning(toy_plan(scenario, 3), out, scheduler="tcp://127.0.0.1:9")
    assert not out.exists()


# -- batches -------------------------------------------------------------------------------


def test_a_batch_is_asked_whole_before_any_of_it_is_told(scenario, tmp_path):
    result = run_tuning(toy_plan(scenario, 14, "tpe", batch=4), tmp_path / "t",
                        objective_function=toy)  # fmt: skip
    trials = result.study.trials
    assert [t.number for t in trials] == list(range(14)) and states(result) == ["COMPLETE"] * 14
    for start in range(0, 14, 4):
        batch = trials[start : start + 4]
        assert max(t.datetime_start for t in batch) <= min(t.datetime_complete for t in batch)
    completes = [t.datetime_complete for t in trials]
    assert completes == sorted(completes)  # told in trial order


def test_the_batch_is_part_of_the_study(scenario, tmp_path):
    run_tuning(toy_plan(scenario, 4, "tpe"), tmp_path / "s", objective_function=toy)
    with pytest.raises(TuningError, match="differs in: batch"):
        run_tuning(toy_plan(scenario, 8, "tpe", batch=2), tmp_path / "s", resume=True,
                   objective_function=toy)  # fmt: skip
    # a study of batch 1 has the identity it had before batches existed
    assert "batch" not in toy_plan(scenario, 4).identity()
    assert toy_plan(scenario, 4, batch=3).identity()["batch"] == 3


# -- resume: CMA-ES and batches --------------------------------------------------------------


@pytest.mark.parametrize("sampler, batch", [("cmaes", 1), ("tpe", 4), ("cmaes", 3)])
def test_a_study_stopped_and_resumed_draws_the_uninterrupted_trials(
    scenario, tmp_path, sampler, batch
):
    whole = run_tuning(toy_plan(scenario, 30, sampler, batch), tmp_path / "whole",
                       objective_function=toy)  # fmt: skip
    run_tuning(toy_plan(scenario, 12, sampler, batch), tmp_path / "cut", objective_function=toy)
    resumed = run_tuning(toy_plan(scenario, 30, sampler, batch), tmp_path / "cut", resume=True,
                         objective_function=toy)  # fmt: skip
    assert trials_of(resumed) == trials_of(whole)
    assert states(resumed) == ["COMPLETE"] * 30
    # CMA-ES has moved past its first generation, so its own state was restored and used
    assert len({tuple(p.values()) for _, p, _ in trials_of(whole)}) == 30


KILLED = textwrap.dedent(
    """
    import math, os, signal, sys
    from rovtrack.scenario import load_scenario
    from rovtrack.tuning.study import TuningPlan, run_tuning

    out, sampler, batch, kill_at = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
    calls = 0

    def toy(gains):
        global calls
        calls += 1
        if calls == kill_at:  # dies mid-trial: no cleanup, no finally, as a kill -9 would
            os.kill(os.getpid(), signal.SIGKILL)
        return (math.log(gains["bandwidth"] / 0.4) ** 2 + math.log(gains["damping"] / 1.3) ** 2)

    plan = TuningPlan(load_scenario("scenario-b"), "pid", 20, plants=4, seed=7, held_out=0,
                      sampler=sampler, batch=batch)
    run_tuning(plan, out, objective_function=toy)
    """
)


@pytest.mark.parametrize(
    "sampler, batch, kill_at, in_flight",
    [("cmaes", 1, 9, 1), ("cmaes", 3, 11, 3), ("tpe", 4, 15, 4)],
)
def test_a_study_killed_mid_trial_resumes_as_if_uninterrupted(
    scenario, tmp_path, sampler, batch, kill_at, in_flight
):
    out = tmp_path / "killed"
    proc = subprocess.run(
        [sys.executable, "-c", KILLED, str(out), sampler, str(batch), str(kill_at)],
        capture_output=True,
        timeout=300,
    )
    assert proc.returncode == -signal.SIGKILL, proc.stderr.decode()
    plan = toy_plan(scenario, 20, sampler, batch)
    study, _ = open_study(plan, out, resume=True)
    left = [t.state.name for t in study.trials]
    assert left.count("RUNNING") == in_flight and "FAIL" not in left
    resumed = run_tuning(plan, out, resume=True, objective_function=toy)
    whole = run_tuning(plan, tmp_path / "whole", objective_function=toy)
    assert trials_of(resumed) == trials_of(whole)  # the trials in flight were finished as drawn
    assert states(resumed) == ["COMPLETE"] * 20  # every trial once, none failed or repeated


@pytest.mark.parametrize("sampler", ["cmaes", "tpe"])
def test_a_trial_killed_before_its_gains_were_stored_is_drawn_again_with_them(
    scenario, tmp_path, sampler
):
    whole = run_tuning(toy_plan(scenario, 16, sampler), tmp_path / "whole", objective_function=toy)
    run_tuning(toy_plan(scenario, 10, sampler), tmp_path / "cut", objective_function=toy)
    # a process killed inside Optuna's ask: the trial exists with one gain of two
    study, _ = open_study(toy_plan(scenario, 16, sampler), tmp_path / "cut", resume=True)
    study.ask().suggest_float("bandwidth", 0.05, 3.0, log=True)
    resumed = run_tuning(toy_plan(scenario, 16, sampler), tmp_path / "cut", resume=True,
                         objective_function=toy)  # fmt: skip
    complete = [(p, v) for _, p, v in trials_of(resumed)]
    assert complete == [(p, v) for _, p, v in trials_of(whole)]
    assert states(resumed).count("FAIL") == 1 and "RUNNING" not in states(resumed)
    assert len({tuple(p.values()) for p, _ in complete}) == 16  # no trial twice


def test_ctrl_c_on_tune_is_exit_130_and_resume_finishes_the_trials_in_flight(scenario, tmp_path):
    import time

    out = tmp_path / "interrupted"
    plan = TuningPlan(scenario, "pid", 400, plants=4, seed=2, held_out=0, batch=2)
    run_tuning(replace(plan, trials=1), tmp_path / "warm")  # compile first: a signal is lost
    cmd = [sys.executable, "-m", "rovtrack.cli", "tune", "scenario-b", "--controller", "pid",
           "--trials", "400", "--plants", "4", "--seed", "2", "--held-out", "0", "--batch", "2",
           "--out", str(out)]  # fmt: skip
    # the child must start with SIGINT's default disposition (an earlier Dask test may leave
    # this process ignoring it, and an ignored SIGINT is inherited)
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )

    def complete() -> int:
        # read-only, never create: Optuna's storage creates its tables when it connects, and
        # two processes creating them at once make the child's create_study fail
        import sqlite3

        db = out / "study.db"
        if not db.exists():
            return 0
        try:
            with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as c:
                (n,) = c.execute("SELECT COUNT(*) FROM trials WHERE state = 'COMPLETE'").fetchone()
            return n
        except sqlite3.Error:  # not created yet, or being created
            return 0

    deadline = time.monotonic() + 300  # a bound for a loaded machine, not a timing check
    while complete() < 4 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 130, stderr.decode()
    lines = stderr.decode().strip().splitlines()
    assert lines[-1].startswith("rovtrack: error: interrupted") and "--resume" in lines[-1]
    done = complete()
    assert 4 <= done < 400
    upto = replace(plan, trials=done + 4)
    resumed = run_tuning(upto, out, resume=True)
    whole = run_tuning(upto, tmp_path / "whole")
    # (a signal inside Optuna's ask leaves a failed trial, which shifts the trial numbers)
    assert [(p, v) for _, p, v in trials_of(resumed)] == [(p, v) for _, p, v in trials_of(whole)]
    assert len(trials_of(resumed)) == done + 4 and "RUNNING" not in states(resumed)


def test_a_kill_inside_the_first_ask_keeps_the_starting_gains_first(scenario, tmp_path):
    plan = toy_plan(scenario, 6, "tpe")
    whole = run_tuning(plan, tmp_path / "whole", objective_function=toy)
    study, _ = open_study(plan, tmp_path / "cut", resume=False)
    study.enqueue_trial(whole.study.trials[0].params)
    study.ask().suggest_float("bandwidth", 0.05, 3.0, log=True)  # killed inside trial 0's ask
    resumed = run_tuning(plan, tmp_path / "cut", resume=True, objective_function=toy)
    complete = [p for _, p, _ in trials_of(resumed)]
    assert complete[0] == whole.study.trials[0].params  # still the starting gains
    assert complete == [p for _, p, _ in trials_of(whole)]
