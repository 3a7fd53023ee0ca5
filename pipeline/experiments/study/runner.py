"""Running a study: check the folder, fly (or reuse) the cases, write the study folder.

:func:`load_study_folder` validates every scenario first (a bad folder runs nothing);
:func:`run_study` reuses every case whose run folder is a finished run of the same resolved
scenario (:func:`reused_case`), flies the others in worker processes (:mod:`pipeline.interrupts`
stops them cleanly), and writes the study folder.
"""

from __future__ import annotations

import concurrent.futures
import math
import os
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from pipeline.experiments.study.cases import (
    CaseResult,
    _one_line,
    case_from_run_folder,
    reusable_run_folder,
    run_case,
)
from pipeline.experiments.study.result import (
    StudyResult,
    analyse_cases,
)
from pipeline.interrupts import as_interrupted


class StudyInputError(ValueError):
    """A study folder that cannot be run; ``problems`` holds one line per problem."""

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("; ".join(self.problems))


def _merge(base: dict, override: dict) -> dict:
    merged = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = _merge(merged[key], value)
        else:
            merged[key] = value
    return merged


def load_study_folder(folder, override: dict | None = None) -> list[tuple[Path, dict]]:
    """Validate every scenario of a folder; return (file, scenario mapping) in file order.

    Parameters
    ----------
    folder : str or pathlib.Path
        Folder of ``*.yaml`` / ``*.yml`` scenario files (not searched recursively).
    override : dict, optional
        Nested keys merged into every scenario before validation (e.g.
        ``{"duration_s": 5.0, "outputs": {"recording": False}}``).

    Returns
    -------
    list of (pathlib.Path, dict)

    Raises
    ------
    StudyInputError
        Missing folder, not a folder, no scenarios, invalid scenarios (one line per problem,
        naming the file and field) or duplicate scenario names.
    """
    from pipeline.documents import document_kind
    from pipeline.scenario import ScenarioError, parse_scenario, read_scenario_data

    folder = Path(folder)
    if not folder.exists():
        raise StudyInputError([f"{folder}: no such folder"])
    if not folder.is_dir():
        raise StudyInputError([f"{folder}: is not a folder of scenarios"])
    files = sorted([*folder.glob("*.yaml"), *folder.glob("*.yml")])
    if not files:
        raise StudyInputError([f"{folder}: holds no scenario files (*.yaml)"])
    problems: list[str] = []
    loaded: list[tuple[Path, dict]] = []
    names: dict[str, Path] = {}
    other_kinds: dict[str, str] = {}
    for path in files:
        try:
            data = read_scenario_data(path)
        except ScenarioError as exc:
            problems += exc.problems
            continue
        kind = document_kind(data)
        if kind not in (None, "gust"):
            other_kinds[path.name] = kind
            continue
        if override and isinstance(data, dict):
            data = _merge(data, override)
        try:
            scenario = parse_scenario(data, base_dir=path.parent)
        except ScenarioError as exc:
            problems += [f"{path}: {p}" for p in exc.problems]
            continue
        if scenario.name in names:
            problems.append(
                f"{path}: name: '{scenario.name}' is also the name of {names[scenario.name]}"
            )
            continue
        names[scenario.name] = path
        loaded.append((path, scenario.to_dict()))
    if other_kinds:
        kinds = sorted(set(other_kinds.values()))
        which = (
            f"holds {' and '.join(kinds)} files, not gust scenarios"
            if len(other_kinds) == len(files)
            else f"{len(other_kinds)} of {len(files)} files are not gust scenarios ("
            + ", ".join(f"{name}: {kind}" for name, kind in other_kinds.items())
            + ")"
        )
        hint = {
            ("sweep",): "gustpipe sweep FILE",
            ("controls",): f"gustpipe study STUDY_FOLDER --controls {folder}",
        }.get(tuple(kinds), "gustpipe run FILE")
        problems.insert(0, f"{folder}: {which}; a study runs gust scenarios (try {hint})")
    if problems:
        raise StudyInputError(problems)
    return loaded


def available_cores() -> int:
    """Cores this process may run on [-]."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def _run_jobs(jobs, workers: int, results: dict, progress) -> None:
    """Run the cases in this process or a pool; fill ``results`` by case index as they finish."""
    from pipeline.interrupts import run_in_worker, stop_pool, worker_pool

    if workers <= 1:
        for index, job in enumerate(jobs):
            results[index] = run_case(*job)
            if progress is not None:
                progress(results[index], len(results), len(jobs))
        return
    executor = worker_pool(workers)
    try:
        futures = {
            executor.submit(run_in_worker, run_case, *job): index for index, job in enumerate(jobs)
        }
        for future in concurrent.futures.as_completed(futures):
            index = futures[future]
            try:
                results[index] = future.result()
            except Exception as exc:  # the worker itself died (killed, out of memory)
                results[index] = CaseResult(
                    name=str(jobs[index][0].get("name")),
                    source=jobs[index][1],
                    status="failed",
                    wall_time_s=math.nan,
                    error=_one_line(exc),
                    error_type=type(exc).__name__,
                )
            if progress is not None:
                progress(results[index], len(results), len(jobs))
    except BaseException:
        stop_pool(executor)  # queued cases are cancelled, running ones stopped
        raise
    executor.shutdown()


def _stopped(interrupt, out_dir: Path, created: bool, total: int):
    """Tidy an interrupted study: finished run folders stay, nothing half written does."""
    import shutil

    from pipeline.outputs.runfolder import output_kind, remove_stale_staging

    runs = out_dir / "runs"
    remove_stale_staging(runs)  # left by a worker killed mid-write
    # count on disk: a worker may have finished its folder after the last result came in
    kept = sum(1 for run in runs.iterdir() if output_kind(run) == "run")
    if created and not any(runs.iterdir()):
        shutil.rmtree(out_dir, ignore_errors=True)
        interrupt.detail = f"study stopped before a case finished; {out_dir} removed"
    else:
        interrupt.detail = (
            f"study stopped with {total} cases asked for: {runs} holds {kept} run folders, "
            "no report written"
        )
    return interrupt


def default_study_dir(folder) -> Path:
    """``studies/<folder name>`` (relative to the working directory).

    Parameters
    ----------
    folder : str or pathlib.Path
        The scenario folder.
    """
    return Path("studies") / Path(folder).resolve().name


def reused_case(scenario_data: dict, source: str, runs_dir) -> CaseResult | None:
    """The case read back from its run folder, when that folder is reusable; else None.

    Parameters
    ----------
    scenario_data : dict
        The case's scenario mapping (as :func:`load_study_folder` gives it).
    source : str
        Its scenario file, for the report.
    runs_dir : str or pathlib.Path
        The study's ``runs/`` folder.
    """
    import dataclasses

    from pipeline.outputs.runfolder import output_kind
    from pipeline.scenario import ScenarioError, parse_scenario

    try:
        scenario = parse_scenario(scenario_data).resolved()
    except (ScenarioError, ValueError):
        return None
    run_dir = Path(runs_dir) / scenario.name
    if output_kind(run_dir) != "run" or not reusable_run_folder(run_dir, scenario.content_hash()):
        return None
    try:
        case = case_from_run_folder(run_dir, source=source)
    except Exception:  # an unreadable folder is flown again, never trusted
        return None
    return dataclasses.replace(case, reused=True)


def run_study(
    folder,
    out_dir=None,
    workers: int | None = None,
    override: dict | None = None,
    progress: Callable[[CaseResult, int, int], None] | None = None,
    write: bool = True,
    fresh: bool = False,
) -> StudyResult:
    """Run every scenario of a folder and write the study folder.

    A case whose run folder under ``runs/`` is a finished run of the same resolved scenario by
    the same versions (:func:`reusable_run_folder`, as sweeps skip their done cases) is read
    back instead of flown again, and marked ``reused``; ``fresh=True`` flies every case.

    Parameters
    ----------
    folder : str or pathlib.Path
        Folder of scenario files.
    out_dir : str or pathlib.Path, optional
        Study folder; default :func:`default_study_dir`.
    workers : int, optional
        Worker processes (1: in this process); default the available cores, at most one per
        case [-].
    override : dict, optional
        Keys merged into every scenario (see :func:`load_study_folder`).
    progress : callable, optional
        Called as ``progress(case, done, total)`` after each case.
    write : bool, optional
        Write the study folder's report files (the run folders are always written).
    fresh : bool, optional
        Fly every case again instead of reusing finished run folders.

    Returns
    -------
    StudyResult

    Raises
    ------
    StudyInputError
        For a bad folder (nothing is run).
    """
    from pipeline.outputs.runfolder import OutputFolderError, open_output_folder

    started = time.perf_counter()
    scenarios = load_study_folder(folder, override)
    out_dir = Path(out_dir) if out_dir is not None else default_study_dir(folder)
    if workers is None:
        workers = min(available_cores(), len(scenarios))
    if not (isinstance(workers, int | np.integer) and workers >= 1):
        raise StudyInputError([f"--workers: must be a whole number >= 1, got {workers!r}"])
    workers = int(min(workers, len(scenarios)))
    try:
        out_dir, created = open_output_folder(out_dir, "study")
    except OutputFolderError as exc:
        raise StudyInputError([f"--out: {p}" for p in exc.problems]) from None
    runs_dir = out_dir / "runs"
    runs_dir.mkdir(exist_ok=True)
    results: dict[int, CaseResult] = {}
    pending: list[int] = []
    for index, (path, data) in enumerate(scenarios):
        case = None if fresh else reused_case(data, str(path), runs_dir)
        if case is None:
            pending.append(index)
            continue
        results[index] = case
        if progress is not None:
            progress(case, len(results), len(scenarios))
    jobs = [(scenarios[i][1], str(scenarios[i][0]), str(runs_dir)) for i in pending]
    flown: dict[int, CaseResult] = {}
    offset = len(results)

    def flown_progress(case: CaseResult, done: int, total: int) -> None:
        if progress is not None:
            progress(case, offset + done, len(scenarios))

    try:
        _run_jobs(jobs, workers, flown, flown_progress)
        results.update({pending[i]: case for i, case in flown.items()})
        study = analyse_cases(
            [results[i] for i in range(len(scenarios))],
            name=Path(folder).resolve().name,
            source=str(folder),
            wall_time_s=time.perf_counter() - started,
            workers=workers,
        )
    except KeyboardInterrupt as exc:
        raise _stopped(as_interrupted(exc), out_dir, created, len(scenarios)) from None
    if write:
        from pipeline.interrupts import deferred_signals
        from pipeline.outputs.report import write_study_folder

        with deferred_signals():  # the report's files are written all together, or not at all
            write_study_folder(study, out_dir)
    return study
