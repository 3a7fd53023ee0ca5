"""``gustpipe``: the command line. Thin: parse, call, report.

Exit codes: 0 success; 2 bad input (scenario, path, option), one line naming the field;
1 failure while running (trim, divergence), with the reason. A failed run leaves no run folder.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse's usage errors are bad input: exit 2
        self.exit(EXIT_BAD_INPUT, f"gustpipe: error: {message}\n")


def _default_scenario() -> Path:
    """The default scenario: the one the package ships (``gustpipe scenarios`` lists them)."""
    from pipeline.data import default_scenario

    return default_scenario()


def _report_problems(problems: list[str]) -> int:
    for line in problems:
        print(f"gustpipe: error: {line}", file=sys.stderr)
    return EXIT_BAD_INPUT


# -- document kinds ---------------------------------------------------------------------------
@dataclass(frozen=True)
class DocumentKind:
    """How ``validate`` checks, and ``run`` runs, one kind of YAML file.

    Attributes
    ----------
    parse : callable
        ``parse(data, path)``: the validated document; raises a
        :class:`~pipeline.documents.DocumentError` with one line per problem.
    run : callable or None
        ``run(document, out_dir)``: runs it and writes the output folder; None for a kind that
        ``gustpipe run`` does not run.
    command : str
        The command that runs this kind (for the message when another command is given it).
    experiment : bool
        Whether the kind is named by an ``experiment:`` value (a sweep is known by its shape).
    """

    parse: Callable[[Any, Path], Any]
    run: Callable[[Any, Path], Any] | None = None
    command: str = "gustpipe run FILE"
    experiment: bool = True


def _parse_gust(data, path):
    from pipeline.scenario import parse_scenario

    return parse_scenario(data, base_dir=path.parent)


def _parse_engine(data, path):
    from pipeline.experiments.engine_scenario import parse_engine_scenario

    return parse_engine_scenario(data, base_dir=path.parent)


def _parse_recorded(data, path):
    from pipeline.experiments.recorded_scenario import parse_recorded_scenario

    return parse_recorded_scenario(data, base_dir=path.parent)


def _parse_sweep(data, path):
    from pipeline.sweep import plan_sweep

    return plan_sweep(data, base_dir=path.parent)


def _parse_controls(data, path):
    from pipeline.documents import DocumentError
    from pipeline.experiments.study import StudyInputError, parse_controls

    try:
        return parse_controls(data, path)
    except StudyInputError as exc:
        raise DocumentError(exc.problems) from None


def _run_gust(scenario, out_dir):
    from pipeline.experiments.gust import run_scenario
    from pipeline.outputs.runfolder import write_run_folder
    from pipeline.results import process_started_s

    # summary.json's total counts from the process start: imports and parsing included
    return write_run_folder(run_scenario(scenario), out_dir, started_s=process_started_s())


def _run_engine(scenario, out_dir):
    from pipeline.experiments.engine import run_engine_scenario
    from pipeline.results import process_started_s

    return run_engine_scenario(scenario, out_dir, started_s=process_started_s())


def _run_recorded(scenario, out_dir):
    from pipeline.experiments.recorded import run_recorded_scenario
    from pipeline.results import process_started_s

    return run_recorded_scenario(scenario, out_dir, started_s=process_started_s())


#: Every kind of gustpipe YAML file, by :func:`pipeline.documents.document_kind`. A new
#: experiment kind is one entry here.
DOCUMENT_KINDS: dict[str, DocumentKind] = {
    "gust": DocumentKind(_parse_gust, _run_gust),
    "engine": DocumentKind(_parse_engine, _run_engine),
    "recorded": DocumentKind(_parse_recorded, _run_recorded),
    "sweep": DocumentKind(_parse_sweep, command="gustpipe sweep FILE", experiment=False),
    "controls": DocumentKind(
        _parse_controls, command="gustpipe study FOLDER --controls DIR", experiment=False
    ),
}


def load_document(path: Path) -> tuple[str, Any]:
    """(kind, validated document) of any gustpipe YAML file.

    Parameters
    ----------
    path : pathlib.Path
        The file.

    Raises
    ------
    pipeline.documents.DocumentError
        One line per problem, each naming the file and the field.
    """
    from pipeline.documents import DocumentError, as_written, document_kind, read_yaml

    try:
        data = read_yaml(path, "scenario or sweep file")
        kind = document_kind(data)
        if kind is None:  # not a mapping: the gust parser says so in its words
            kind = "gust"
        elif "experiment" in data and not (
            isinstance(data["experiment"], str)
            and kind in DOCUMENT_KINDS
            and DOCUMENT_KINDS[kind].experiment
        ):
            allowed = ", ".join(repr(k) for k, v in DOCUMENT_KINDS.items() if v.experiment)
            got = as_written(data["experiment"])
            raise DocumentError([f"experiment: must be one of {allowed}, got {got}"])
        return kind, DOCUMENT_KINDS[kind].parse(data, path)
    except DocumentError as exc:
        raise DocumentError(
            [p if p.startswith(str(path)) else f"{path}: {p}" for p in exc.problems]
        ) from None


def cmd_validate(args: argparse.Namespace) -> int:
    from pipeline.documents import DocumentError

    problems = []
    for path in args.files:
        try:
            load_document(Path(path))
        except DocumentError as exc:
            problems += exc.problems
    if problems:
        return _report_problems(problems)
    print("ok")
    return EXIT_OK


def cmd_schema(args: argparse.Namespace) -> int:
    from pipeline.scenario import json_schema

    print(json.dumps(json_schema(), indent=2))
    return EXIT_OK


def cmd_run(args: argparse.Namespace) -> int:
    from pipeline.documents import DocumentError
    from pipeline.experiments.gust import StageError
    from pipeline.flight import FlightError
    from pipeline.outputs.runfolder import OutputFolderError, check_output_folder

    path = Path(args.scenario) if args.scenario else _default_scenario()
    try:
        kind, document = load_document(path)
    except DocumentError as exc:
        return _report_problems(exc.problems)
    runner = DOCUMENT_KINDS[kind]
    if runner.run is None:
        return _report_problems(
            [f"{path}: is a {kind} file, not a scenario; run it with {runner.command}"]
        )
    out_dir = Path(args.out).expanduser() if args.out else Path("runs") / document.name
    try:
        check_output_folder(out_dir, "run")  # refuse before flying, not after
        runner.run(document, out_dir)
    except OutputFolderError as exc:
        return _report_problems([f"--out: {p}" for p in exc.problems])
    except DocumentError as exc:  # a recorded run's data file changed since it was checked
        return _report_problems([f"{path}: {p}" for p in exc.problems])
    except (FlightError, StageError) as exc:
        print(f"gustpipe: run failed: {exc}", file=sys.stderr)
        return EXIT_FAILED
    print(f"{out_dir}")
    return EXIT_OK


def _has_display() -> bool:
    """Whether a native window can open (X11/Wayland on Linux and the BSDs; always elsewhere)."""
    if not sys.platform.startswith(("linux", "freebsd", "openbsd", "netbsd")):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def cmd_view(args: argparse.Namespace) -> int:
    import subprocess

    from pipeline.outputs.viewer import native_viewer_command, recording_files, serve_web_viewer

    recording = recording_files(args.run)  # a run's, or every case's of a study or sweep
    if not recording:
        return _report_problems(
            [
                f"{args.run}: no recording.rrd, nor run folders with one in runs/ or cases/ "
                "(run with outputs.recording: true)"
            ]
        )
    if len(recording) > 1:
        print(
            f"gustpipe: {len(recording)} recordings, one per case; the viewer's left panel "
            "(its toggle at the top right) lists them by case name",
            file=sys.stderr,
            flush=True,
        )
    if not args.web:
        if not _has_display():
            print(
                "gustpipe: error: no display here (DISPLAY and WAYLAND_DISPLAY are unset); "
                f"serve the viewer to a browser instead: gustpipe view {args.run} --web",
                file=sys.stderr,
            )
            return EXIT_FAILED
        return subprocess.call(native_viewer_command(recording))
    with serve_web_viewer(recording) as viewer:
        print(viewer.url, flush=True)
        print(
            "gustpipe: serving on 127.0.0.1 only; from another machine forward both ports "
            f"(ssh -L {viewer.web_port}:127.0.0.1:{viewer.web_port} "
            f"-L {viewer.grpc_port}:127.0.0.1:{viewer.grpc_port} HOST); Ctrl-C stops",
            file=sys.stderr,
            flush=True,
        )
        viewer.wait()
    return EXIT_OK


def cmd_scenarios(args: argparse.Namespace) -> int:
    """``gustpipe scenarios``: the shipped scenarios, one line each."""
    from pipeline.data import DEFAULT_SCENARIO, ShippedScenarioError, shipped_scenarios

    try:
        shipped = shipped_scenarios()
    except ShippedScenarioError as exc:
        print(f"gustpipe: error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    rows = [("kind", "name", "file", "description")]
    for item in shipped:
        note = " (the default of gustpipe run)" if item.file == DEFAULT_SCENARIO else ""
        rows.append((item.kind, item.name, item.file, item.description + note))
    widths = [max(len(row[i]) for row in rows) for i in range(3)]
    for row in rows:
        cells = [cell.ljust(width) for cell, width in zip(row[:3], widths, strict=True)]
        print("  ".join([*cells, row[3]]))
    print(
        "copy one out to edit it: gustpipe scenarios copy NAME DIR (a folder: tr89; all: --all DIR)",
        file=sys.stderr,
    )
    return EXIT_OK


def cmd_scenarios_copy(args: argparse.Namespace) -> int:
    """``gustpipe scenarios copy NAME|--all DIR``: copy shipped scenarios out for editing."""
    from pipeline.data import ShippedScenarioError, copy_shipped

    if (args.name is None) == (not args.all):
        return _report_problems(["scenarios copy: give NAME and DIR, or --all and DIR"])
    try:
        written = copy_shipped(None if args.all else args.name, args.dir)
    except ShippedScenarioError as exc:
        return _report_problems([str(exc)])
    except OSError as exc:
        return _report_problems(
            [f"{args.dir}: cannot copy ({exc.strerror or exc}); nothing copied"]
        )
    for path in written:
        print(path)
    return EXIT_OK


def cmd_export(args: argparse.Namespace) -> int:
    """``gustpipe export RUN``: a run's measured channels and a matching recorded scenario."""
    from pipeline.experiments.recorded import ExportError, export_run

    try:
        written = export_run(args.run, args.format, args.out, args.units)
    except ExportError as exc:
        return _report_problems(exc.problems)
    for path in written:
        print(path)
    return EXIT_OK


def cmd_study(args: argparse.Namespace) -> int:
    from pipeline.experiments.study import run_study_command

    return run_study_command(args)


def cmd_sweep(args: argparse.Namespace) -> int:
    from pipeline.sweep import run_sweep_command

    return run_sweep_command(args)


def build_parser() -> argparse.ArgumentParser:
    from pipeline import __version__
    from pipeline.data import DEFAULT_SCENARIO

    parser = _Parser(prog="gustpipe", description="Gust experiment pipeline (NAL TR-89 / TR-238).")
    parser.add_argument("--version", action="version", version=f"gustpipe {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = sub.add_parser("run", help="run a scenario and write its run folder")
    run.add_argument(
        "scenario", nargs="?", help=f"scenario YAML (default: the shipped {DEFAULT_SCENARIO})"
    )
    run.add_argument("--out", help="run folder (default runs/<name>)")
    run.set_defaults(func=cmd_run)
    validate = sub.add_parser(
        "validate", help="check scenario and sweep files; print ok or one line per problem"
    )
    validate.add_argument(
        "files", nargs="+", help="gust, engine or recorded scenario, sweep or controls YAML files"
    )
    validate.set_defaults(func=cmd_validate)
    schema = sub.add_parser("schema", help="print the scenario JSON schema")
    schema.set_defaults(func=cmd_schema)
    study = sub.add_parser("study", help="run every scenario in a folder and write a study report")
    study.add_argument("folder", help="folder of scenario YAML files (e.g. scenarios/tr89/)")
    study.add_argument("--out", help="study folder (default studies/<folder name>)")
    study.add_argument("--workers", type=int, help="parallel worker processes (default: cores)")
    study.add_argument(
        "--controls",
        metavar="DIR",
        help="also run the negative controls of DIR/controls.yaml (e.g. scenarios/tr89_controls/)",
    )
    study.add_argument(
        "--fresh",
        action="store_true",
        help="fly every case again (default: reuse run folders of the same resolved scenario)",
    )
    study.set_defaults(func=cmd_study)
    view = sub.add_parser(
        "view", help="open a run's recording.rrd (or every case's of a study or sweep) in rerun"
    )
    view.add_argument("run", help="run, study or sweep folder (or an .rrd file)")
    view.add_argument(
        "--web",
        action="store_true",
        help="serve rerun's web viewer on 127.0.0.1 and print its URL (for machines without a display)",
    )
    view.set_defaults(func=cmd_view)
    sweep = sub.add_parser(
        "sweep", help="run many scenarios from a sweep file (local pool or Dask)"
    )
    sweep.add_argument("file", help="sweep YAML")
    sweep.add_argument("--workers", type=int, help="local worker processes (default: cores)")
    sweep.add_argument("--scheduler", help="address of an existing Dask scheduler")
    sweep.add_argument("--out", help="sweep folder (default sweeps/<name>)")
    sweep.add_argument("--report", action="store_true", help="plot the index against the axes")
    sweep.set_defaults(func=cmd_sweep)
    export = sub.add_parser(
        "export",
        help="write a run's measured channels and a matching 'experiment: recorded' scenario",
    )
    export.add_argument("run", help="run folder of a simulated TR-89 (gust) run")
    export.add_argument("--format", choices=("csv", "parquet"), default="csv", help="data file")
    export.add_argument(
        "--out", help="data file (default ./<name>.<format>); the scenario goes beside it as .yaml"
    )
    export.add_argument(
        "--units",
        choices=("si", "deg-g-kt"),
        default="si",
        help="channel units: si (rad, rad/s, m/s^2, m/s) or deg-g-kt (deg, deg/s, g, kt)",
    )
    export.set_defaults(func=cmd_export)
    scenarios = sub.add_parser(
        "scenarios", help="list the shipped scenarios; 'copy' copies them out for editing"
    )
    scenarios.set_defaults(func=cmd_scenarios)
    scenarios_sub = scenarios.add_subparsers(dest="action", parser_class=_Parser)
    copy = scenarios_sub.add_parser(
        "copy", help="copy a shipped scenario (or folder, or --all) into DIR; never overwrites"
    )
    copy.add_argument("name", nargs="?", help="scenario name, file (tr89/580m_a) or folder (tr89)")
    copy.add_argument("dir", help="target folder (created if missing)")
    copy.add_argument("--all", action="store_true", help="every shipped scenario, paths kept")
    copy.set_defaults(func=cmd_scenarios_copy)
    return parser


#: Environment variables that set the BLAS libraries' thread counts; ``gustpipe`` defaults each
#: to 1 when it is not set.
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``gustpipe`` console script.

    SIGINT (Ctrl-C) and SIGTERM stop any command with one line on stderr and exit code 130
    (143 for SIGTERM); what the command was writing is removed (:mod:`pipeline.interrupts`).
    Each of :data:`BLAS_THREAD_VARIABLES` not set in the environment is set to 1.
    """
    # numpy's BLAS on one thread per process unless the user chose otherwise (before numpy is
    # imported): a run's products are thin (thousands of rows by a few columns), where a second
    # thread costs more than it gives, and a sweep's workers already use every core (a 600 s
    # run on 2 cores: 3.37 s against 3.50 s with two threads on a quiet machine, 3.2-3.4 s
    # against 4.0-4.4 s beside other work)
    for variable in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(variable, "1")
    from pipeline.interrupts import as_interrupted, pending_interrupt, signals_as_interrupts

    def interrupted(interrupt) -> int:
        detail = f": {interrupt.detail}" if interrupt.detail else ""
        print(f"gustpipe: interrupted ({interrupt.signal_name}){detail}", file=sys.stderr)
        return interrupt.exit_code

    with signals_as_interrupts():
        try:
            args = build_parser().parse_args(argv)
            return args.func(args)
        except KeyboardInterrupt as exc:
            return interrupted(as_interrupted(exc))
        except BrokenPipeError:
            # the reader went away (``gustpipe scenarios | head``): nothing left to say to it;
            # stdout goes to /dev/null so that the interpreter's final flush does not fail again
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 141  # 128 + SIGPIPE, what a shell reports for a killed writer
        except Exception:
            # an interrupt that a library turned into its own error (pandas' C modules fail
            # their import with ImportError when interrupted while they initialise)
            interrupt = pending_interrupt()
            if interrupt is None:
                raise
            return interrupted(interrupt)


if __name__ == "__main__":
    sys.exit(main())
