"""Ctrl-C and SIGTERM on real ``gustpipe`` processes: exit 130 / 143, one line, no traceback,
no partial folder; a study keeps its finished run folders, a sweep resumes.

Each process runs in its own session, so a signal to its process group reaches the command and
its workers the way a terminal's Ctrl-C does, and nothing else. The points are found by looking
at the process from outside: its CPU time (past the imports, inside the run), a staging folder
appearing (writing), a first run folder finished (a study or sweep with cases still queued).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

REPO = Path(__file__).resolve().parent.parent
TICKS_PER_S = os.sysconf("SC_CLK_TCK")
pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")


def _scenario(name: str, duration_s: float, figures: bool = False, recording: bool = False):
    return (
        f"name: {name}\nduration_s: {duration_s}\nsettle_s: 0.0\ninstruments: {{preset: ideal}}\n"
        "atmosphere: {turbulence: {model: von_karman}}\n"
        "analysis: {spectral: {lags: 20}, error_budget: {enabled: false}}\n"
        f"outputs: {{figures: {str(figures).lower()}, recording: {str(recording).lower()}}}\n"
    )


def _start(*args: str, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "pipeline.cli", *args],
        cwd=cwd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        start_new_session=True,  # its own process group: signals reach it and its workers only
    )


def _cpu_s(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS_PER_S  # utime + stime


def _wait_for(condition, process: subprocess.Popen, timeout_s: float = 120.0, poll_s=0.005):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if process.poll() is not None:
            pytest.fail(f"finished before the point was reached: {process.stderr.read()}")
        if condition():
            return
        time.sleep(poll_s)
    pytest.fail("the point was never reached")


def _stop(process: subprocess.Popen, signum: int, group: bool = True) -> tuple[int, list[str]]:
    if group:
        os.killpg(process.pid, signum)  # the group of the session this test started
    else:
        process.send_signal(signum)
    _, err = process.communicate(timeout=60)
    return process.returncode, err.strip().splitlines()


def _staging(folder: Path) -> list[Path]:
    if not folder.is_dir():
        return []
    return [p for p in folder.iterdir() if ".partial-" in p.name or ".old-" in p.name]


def _assert_one_interrupt_line(lines: list[str], name: str, allowed_before=()):
    assert not any("Traceback" in line for line in lines), "\n".join(lines)
    assert lines and lines[-1].startswith(f"gustpipe: interrupted ({name})"), lines
    others = [line for line in lines[:-1] if not line.startswith(tuple(allowed_before))]
    assert others == [], lines


# -- run -----------------------------------------------------------------------------------------
def test_run_interrupted_while_starting(tmp_path):
    (tmp_path / "s.yaml").write_text(_scenario("start", 2.0))
    process = _start("run", "s.yaml", "--out", "out/start", cwd=tmp_path)
    _wait_for(lambda: _cpu_s(process.pid) >= 0.3, process)  # importing the pipeline
    code, lines = _stop(process, signal.SIGINT)
    assert code == 130
    _assert_one_interrupt_line(lines, "SIGINT")
    assert not (tmp_path / "out").exists() or list((tmp_path / "out").iterdir()) == []


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_run_interrupted_during_the_flight(tmp_path, signum, code):
    # a 30-minute record: the run stages take ~15 s of CPU after ~2 s of imports
    (tmp_path / "s.yaml").write_text(_scenario("long", 1800.0))
    process = _start("run", "s.yaml", "--out", "out/long", cwd=tmp_path)
    _wait_for(lambda: _cpu_s(process.pid) >= 4.0, process)
    assert _staging(tmp_path / "out") == []  # still flying: nothing is being written yet
    returned, lines = _stop(process, signum, group=signum == signal.SIGINT)
    assert returned == code
    _assert_one_interrupt_line(lines, signal.Signals(signum).name)
    assert not (tmp_path / "out" / "long").exists()
    assert _staging(tmp_path / "out") == []


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130)])
def test_run_interrupted_while_writing_the_folder(tmp_path, signum, code):
    # Writing lasts well under a second: on a loaded machine the run can finish between the
    # staging folder being seen and the signal arriving. Such an attempt must have left a whole
    # folder and nothing else; the test tries again (at most three times) until it catches one.
    (tmp_path / "s.yaml").write_text(_scenario("write", 3.0, figures=True, recording=True))
    out = tmp_path / "runs"
    for attempt in range(3):
        name = f"write{attempt}"
        process = _start("run", "s.yaml", "--out", f"runs/{name}", cwd=tmp_path)
        deadline = time.monotonic() + 120.0
        while not _staging(out) and process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.001)
        if process.poll() is None and not _staging(out):
            process.kill()
            pytest.fail("the run neither wrote nor finished within 120 s")
        returned, lines = _stop(process, signum) if process.poll() is None else (0, [])
        if process.returncode == 0:  # finished before the signal: a whole folder, no staging
            assert (out / name / "summary.json").is_file() and _staging(out) == []
            continue
        assert returned == code
        _assert_one_interrupt_line(lines, signal.Signals(signum).name)
        assert _staging(out) == []
        assert not (out / name).exists()
        return
    pytest.fail("three runs finished before the signal reached them while writing")


# -- study ---------------------------------------------------------------------------------------
def _study_folder(tmp_path: Path, cases: int, duration_s: float) -> None:
    folder = tmp_path / "cases"
    folder.mkdir()
    for index in range(cases):
        (folder / f"c{index}.yaml").write_text(_scenario(f"case-{index}", duration_s))


def test_study_interrupted_with_cases_queued(tmp_path):
    _study_folder(tmp_path, 8, 6.0)
    process = _start("study", "cases", "--workers", "2", "--out", "studies/s", cwd=tmp_path)
    runs = tmp_path / "studies" / "s" / "runs"
    finished = lambda: [p for p in runs.iterdir() if not p.name.startswith(".")]  # noqa: E731
    _wait_for(lambda: runs.is_dir() and finished(), process, poll_s=0.02)
    code, lines = _stop(process, signal.SIGINT)
    assert code == 130
    _assert_one_interrupt_line(lines, "SIGINT", allowed_before=("gustpipe: study [",))
    assert "study stopped" in lines[-1] and "no report written" in lines[-1]
    # the queued cases were cancelled, not run: far fewer than 8 folders
    kept = finished()
    assert 1 <= len(kept) <= 4, kept
    for run in kept:  # every folder kept is a whole run folder
        assert (run / "summary.json").is_file() and (run / ".gustpipe-output").is_file()
    assert _staging(runs) == []
    assert not (tmp_path / "studies" / "s" / "report.md").exists()


def test_study_stopped_by_sigterm_to_the_parent_stops_its_workers(tmp_path):
    _study_folder(tmp_path, 4, 900.0)
    process = _start("study", "cases", "--workers", "2", "--out", "studies/t", cwd=tmp_path)
    children = Path(f"/proc/{process.pid}/task/{process.pid}/children")
    workers: list[int] = []

    def two_workers_busy() -> bool:
        workers[:] = [int(pid) for pid in children.read_text().split()]
        return len(workers) >= 2 and all(_cpu_s(pid) > 0.5 for pid in workers)

    _wait_for(two_workers_busy, process, poll_s=0.05)
    code, lines = _stop(process, signal.SIGTERM, group=False)  # a service manager's stop
    assert code == 143
    _assert_one_interrupt_line(lines, "SIGTERM")
    assert "before a case finished" in lines[-1]
    assert not (tmp_path / "studies" / "t").exists()  # made by this study, nothing in it
    for pid in workers:
        assert not Path(f"/proc/{pid}").exists() or "Z" in Path(f"/proc/{pid}/stat").read_text()


# -- sweep ---------------------------------------------------------------------------------------
def test_sweep_interrupted_keeps_its_resume_guarantee(tmp_path):
    base = _scenario("sw", 2.0).replace("\n", "\n  ")
    (tmp_path / "sweep.yaml").write_text(
        f"name: sw\nbase:\n  {base}\naxes:\n  seed: {{seeds: 6}}\n"
    )
    process = _start("sweep", "sweep.yaml", "--workers", "2", "--out", "sw", cwd=tmp_path)
    cases = tmp_path / "sw" / "cases"
    done = lambda: [p for p in cases.iterdir() if not p.name.startswith(".")]  # noqa: E731
    _wait_for(lambda: cases.is_dir() and done(), process, poll_s=0.02)
    code, lines = _stop(process, signal.SIGINT)
    assert code == 130
    _assert_one_interrupt_line(lines, "SIGINT", allowed_before=("sweep sw [",))
    assert "the same command resumes" in lines[-1]
    assert _staging(cases) == []
    index = pd.read_parquet(tmp_path / "sw" / "index.parquet")
    kept = sorted(p.name for p in done())
    # a case whose folder was put in place just as the signal came counts as skipped-ok
    has_results = index["status"].isin(["ok", "skipped-ok"])
    assert sorted(index.loc[has_results, "case"]) == kept
    assert (index["status"] == "not-run").sum() == 6 - len(kept) > 0
    again = subprocess.run(
        [sys.executable, "-m", "pipeline.cli", "sweep", "sweep.yaml", "--workers", "2"]
        + ["--out", "sw"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        timeout=300,
    )
    assert again.returncode == 0, again.stderr
    assert f"{len(kept)} skipped-ok" in again.stderr
    assert (pd.read_parquet(tmp_path / "sw" / "index.parquet")["status"] != "not-run").all()
