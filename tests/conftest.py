"""Shared fixtures (the default vehicle, its model, scenario-file helpers), the order in which
the test files run, and a progress line per test file."""

from __future__ import annotations

import os
import textwrap
import time
from pathlib import Path

import pytest
import typer.testing

os.environ.setdefault("MPLBACKEND", "Agg")

from rovtrack.vehicle import VehicleModel, load_preset


def _built_once(get_command):
    """``typer.testing.CliRunner.invoke`` rebuilds the click command from the Typer app at
    every call: 48 ms for rovtrack's app, half of the suite's CLI tests' time (24 of the 27 s
    of test_fuzz_scenarios' 500 ``rovtrack check`` calls). The app's commands do not change
    during a test run (all are registered when ``rovtrack.cli`` is imported), so each app's
    command is built once; every invocation still gets its own click context."""
    built = {}

    def get(app):
        if id(app) not in built or built[id(app)][0] is not app:
            built[id(app)] = (app, get_command(app))
        return built[id(app)][1]

    return get


typer.testing._get_command = _built_once(typer.testing._get_command)

#: The files that take longest, longest first (seconds of one xdist worker with a warm numba
#: cache, 2-core AMD EPYC at load 3-4, ``pytest -n 2 --durations=0``); handed out first, so that
#: under ``make test`` (``-n 2 --dist loadfile --no-loadscope-reorder``, xdist >= 3.8) the
#: two workers end together instead of one waiting for a late long file. Why each is slow,
#: and stays so (none re-simulates what a shared fixture could share):
#: - test_tune_scheduler (~85-115 s): real Optuna studies (SQLite) on a Dask LocalCluster and
#:   in this process, and studies killed in subprocesses and resumed; the oracle is "the same
#:   trials, bit for bit, as the uninterrupted study", and CMA-ES needs 30 trials to pass its
#:   first generation.
#: - test_report (~85-110 s): a reproduction's figures and report (matplotlib, PNG and PDF;
#:   embedding the fonts in the PDFs, fontTools, is most of it), drawn once per module from
#:   short runs; `plot`, `compare` and `report` must each draw their own.
#: - test_benchmark_ablation (~35-45 s), test_tuning (~33-37 s): tuned benchmarks on held-out
#:   plants, one on a local Dask scheduler against one in-process; tuning that must find a
#:   known optimum.
#: - test_montecarlo (~20-40 s), test_campaign_hardening (~15-27 s), test_rundir (~10-16 s):
#:   campaigns and runs killed (SIGINT, SIGKILL) in subprocesses and resumed or replaced.
#: - test_fuzz_scenarios (~10 s): hypothesis over 500 mutated scenario files (its example
#:   count is the oracle's reach).
#: - test_realism (~9-25 s): `reproduce --realistic` and the paired realism study.
#: - test_input_hardening (~9-17 s): the CLI in subprocesses (paths the system rejects, narrow
#:   terminals).
#: - test_coldstart (~25 s): cold compiles in fresh processes with an empty numba cache,
#:   interrupted by SIGINT at several moments (the oracle is the cold start itself).
#: - test_report_drawing (~20 s): figures drawn at several pixel widths and in workers.
#: - test_engines, test_allocation_redistributed (~3-11 s): full 160 s paper runs, engine
#:   against engine, bit for bit (short runs would not reach the saturation and switching
#:   they test); with an empty numba cache these compile the engine first.
#: - test_identify_coverage, test_identify (~20 s, ~15 s): a 2000 s and a 120 s log simulated
#:   on the Python engine, then 50 + 1 identifications (the coverage of the intervals needs
#:   50 noise realizations; the known truth a log long enough to excite every DoF).
#: - test_identify_rexrov (~14 s): a 120 s rexrov log, its attitude smoothed and identified
#:   from BASE x 0.5 (the known truth of a stiff vehicle needs the whole excitation).
SLOW_FIRST = (
    "test_identify_coverage.py",
    "test_identify.py",
    "test_identify_rexrov.py",
    "test_tune_scheduler.py",
    "test_report.py",
    "test_benchmark_ablation.py",
    "test_tuning.py",
    "test_coldstart.py",
    "test_report_drawing.py",
    "test_montecarlo.py",
    "test_campaign_hardening.py",
    "test_rundir.py",
    "test_fuzz_scenarios.py",
    "test_realism.py",
    "test_input_hardening.py",
    "test_engines.py",
    "test_allocation_redistributed.py",
)


@pytest.fixture(scope="session")
def haima():
    return load_preset("haima")


@pytest.fixture(scope="session")
def model(haima):
    return VehicleModel.from_params(haima.params)


@pytest.fixture
def write_scenario(tmp_path):
    """Write a scenario TOML (dedented) into tmp_path and return its path."""

    def write(text: str, name: str = "scenario.toml") -> Path:
        path = tmp_path / name
        path.write_text(textwrap.dedent(text), encoding="utf-8")
        return path

    return write


def _file_of(nodeid: str) -> str:
    return nodeid.split("::", 1)[0]


def pytest_collection_modifyitems(config, items):
    """The slow files first (in :data:`SLOW_FIRST`'s order), then the others as collected.

    Every xdist worker collects, and they must agree on the order: this is a stable sort on
    names only."""
    rank = {name: i for i, name in enumerate(SLOW_FIRST)}
    items.sort(key=lambda item: rank.get(Path(_file_of(item.nodeid)).name, len(SLOW_FIRST)))


class FileProgress:
    """One line when a test file starts and one when its last test is done, with the share of
    the whole run done so far, instead of pytest's dots (which under xdist name no file):

        tests/test_report.py: 18 tests ...
               tests/test_report.py: 5 of 18 done ...
        [ 12%] tests/test_report.py: 18 passed in 48.2 s

    Failures and errors still print pytest's letter (F, E) at once, and the usual report at
    the end.
    Active at pytest's default verbosity in the process that reports (not in xdist workers);
    ``-v`` gives pytest's line per test, ``-q`` its dots.
    """

    def __init__(self, reporter):
        self.tr = reporter
        reporter.showfspath = False  # the file's own lines name it
        if hasattr(reporter, "_show_progress_info"):
            reporter._show_progress_info = False  # and they say how far the run is
        self.total: dict[str, int] = {}
        self.done: dict[str, int] = {}
        self.outcomes: dict[str, dict[str, int]] = {}
        self.started: dict[str, float] = {}
        self.said: dict[str, float] = {}
        self.finished = 0

    def _set_items(self, nodeids):
        if self.total:
            return
        for nodeid in nodeids:
            name = _file_of(nodeid)
            self.total[name] = self.total.get(name, 0) + 1

    def pytest_collection_finish(self, session):
        self._set_items(item.nodeid for item in session.items)

    @pytest.hookimpl(optionalhook=True)
    def pytest_xdist_node_collection_finished(self, node, ids):
        self._set_items(ids)

    def _line(self, text):
        if getattr(self.tr, "_width_of_current_line", 0):  # after an F or E
            self.tr.write_line("")
        self.tr.write_line(text)

    def pytest_runtest_logstart(self, nodeid, location):
        name = _file_of(nodeid)
        if name not in self.started:
            self.started[name] = self.said[name] = time.monotonic()
            self._line(f"{name}: {self.total.get(name, '?')} tests ...")

    @pytest.hookimpl(tryfirst=True)
    def pytest_report_teststatus(self, report, config):
        # counted, not drawn: the file's line says it
        if hasattr(report, "wasxfail"):
            return None
        if report.when == "call" and report.passed:
            return "passed", "", "PASSED"
        if report.when in ("setup", "call") and report.skipped:
            return "skipped", "", "SKIPPED"
        return None

    def pytest_runtest_logreport(self, report):
        name = _file_of(report.nodeid)
        counts = self.outcomes.setdefault(name, {})
        if report.when == "call" or (report.when == "setup" and not report.passed):
            outcome = "error" if report.when == "setup" and report.failed else report.outcome
            if hasattr(report, "wasxfail"):
                outcome = "xfailed" if report.skipped else "xpassed"
            counts[outcome] = counts.get(outcome, 0) + 1
        elif report.when == "teardown" and report.failed:
            counts["error"] = counts.get("error", 0) + 1
        if report.when != "teardown":
            return
        self.finished += 1
        self.done[name] = self.done.get(name, 0) + 1
        now = time.monotonic()
        if self.done[name] < self.total.get(name, 0) and now - self.said.get(name, now) >= 20:
            self.said[name] = now  # a long file says how far it is every 20 s or so
            self._line(f"       {name}: {self.done[name]} of {self.total[name]} done ...")
        if self.done[name] == self.total.get(name):
            seconds = now - self.started.get(name, now)
            summary = ", ".join(f"{n} {what}" for what, n in sorted(counts.items()))
            all_tests = sum(self.total.values()) or 1
            percent = 100 * self.finished // all_tests
            self._line(f"[{percent:3d}%] {name}: {summary} in {seconds:.1f} s")


def _numba_cache_entries() -> int:
    """How many of rovtrack's compiled laws numba's disk cache holds (0: a clean checkout)."""
    import rovtrack

    root = Path(os.environ.get("NUMBA_CACHE_DIR") or Path(rovtrack.__file__).parent)
    return sum(1 for _ in root.rglob("*.nbi"))


def pytest_report_header(config):
    entries = _numba_cache_entries()
    if entries:
        return f"numba cache: {entries} compiled laws of rovtrack"
    return (
        "numba cache: empty -- the first test of each worker compiles the engine "
        "(minutes of CPU; cached for the next run)"
    )


@pytest.hookimpl(trylast=True)  # after the terminal reporter (and xdist) are configured
def pytest_configure(config):
    reporter = config.pluginmanager.get_plugin("terminalreporter")
    worker = hasattr(config, "workerinput")
    if reporter is not None and not worker and config.get_verbosity() == 0:
        config.pluginmanager.register(FileProgress(reporter), "rovtrack-file-progress")
