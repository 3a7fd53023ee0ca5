"""``gustpipe study``: the command line's study command."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pipeline.experiments.study.cases import (
    CaseResult,
)
from pipeline.experiments.study.controls import (
    prepare_controls,
    run_controls,
)
from pipeline.experiments.study.runner import (
    StudyInputError,
    default_study_dir,
    run_study,
)

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def run_study_command(args: argparse.Namespace) -> int:
    """``gustpipe study FOLDER [--out DIR] [--workers N] [--controls DIR] [--fresh]``.

    With ``--controls`` the controls are checked before anything runs, run after the main study
    under ``<out>/controls/<name>/``, and the main report lists their verdicts. Finished cases
    of an earlier run are reused unless ``--fresh``.

    Parameters
    ----------
    args : argparse.Namespace
        ``folder``, ``out`` (or None), ``workers`` (or None), ``controls`` (or None),
        ``fresh``.

    Returns
    -------
    int
        0 when every case ran, 1 when a case failed (after the others and the report), 2 for a
        bad folder or option (one line per problem on stderr, nothing run).
    """

    def report(case: CaseResult, done: int, total: int, label: str = "study") -> None:
        state = ("reused" if case.reused else "ok") if case.ok else f"FAILED: {case.error}"
        timing = "" if case.reused else f" ({case.wall_time_s:.1f} s)"
        print(
            f"gustpipe: {label} [{done}/{total}] {case.name} {state}{timing}",
            file=sys.stderr,
            flush=True,
        )

    def control_report(name: str, case: CaseResult, done: int, total: int) -> None:
        report(case, done, total, label=f"control {name}")

    workers = getattr(args, "workers", None)
    if workers is not None and workers < 1:
        print(f"gustpipe: error: --workers: must be >= 1, got {workers}", file=sys.stderr)
        return EXIT_BAD_INPUT
    fresh = bool(getattr(args, "fresh", False))
    controls_dir = getattr(args, "controls", None)
    out_dir = (
        Path(args.out).expanduser()
        if getattr(args, "out", None)
        else default_study_dir(args.folder)
    )
    try:
        control_set = prepare_controls(controls_dir)[0] if controls_dir else None
        study = run_study(args.folder, out_dir=out_dir, workers=workers, progress=report,
                          write=control_set is None, fresh=fresh)  # fmt: skip
        if control_set is not None:
            import dataclasses

            from pipeline.interrupts import deferred_signals
            from pipeline.outputs.report import write_study_folder

            outcomes = run_controls(control_set, out_dir / "controls", workers=workers,
                                    progress=control_report, fresh=fresh)  # fmt: skip
            study = dataclasses.replace(study, controls=outcomes)
            with deferred_signals():
                write_study_folder(study, out_dir)
            for outcome in outcomes:
                if not outcome.failed_as_it_must:
                    print(f"gustpipe: control {outcome.name} did NOT fail finding(s) "
                          f"{', '.join(map(str, outcome.must_fail))}", file=sys.stderr)  # fmt: skip
    except StudyInputError as exc:
        for line in exc.problems:
            print(f"gustpipe: error: {line}", file=sys.stderr)
        return EXIT_BAD_INPUT
    for case in study.failed:
        print(f"gustpipe: case {case.name} failed: {case.error}", file=sys.stderr)
    print(out_dir / "report.md")
    return EXIT_FAILED if study.failed else EXIT_OK
