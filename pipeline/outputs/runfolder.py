"""The run folder: written under a temporary name and renamed into place when complete."""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from pipeline.outputs.recording import write_recording
from pipeline.results import RunResult, add_elapsed


def write_parquet(frame: pd.DataFrame, path: Path) -> None:
    """Write a DataFrame as Parquet, byte-for-byte reproducible for equal data.

    Parameters
    ----------
    frame : pandas.DataFrame
        Table to write (its index is dropped).
    path : pathlib.Path
        Target file.
    """
    table = pa.Table.from_pandas(frame, preserve_index=False)
    # dictionary pages only for text columns: on measured floats (all values distinct) they
    # triple the write time and grow the file (tests/test_runfolder.py reads every table back)
    text = [
        field.name
        for field in table.schema
        if pa.types.is_string(field.type) or pa.types.is_large_string(field.type)
    ]
    pq.write_table(table, path, compression="zstd", use_dictionary=text)


def json_ready(value):
    """Plain JSON types; NaN and infinities become null (JSON has no such numbers).

    Parameters
    ----------
    value : object
        Nested dicts, lists, tuples, numpy scalars and arrays, numbers, strings.
    """
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return json_ready(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


#: The marker every gustpipe output folder holds: JSON ``{"kind", "experiment", "gustpipe"}``.
MARKER = ".gustpipe-output"
#: Kinds of output folder: a run (any experiment), a study, a sweep.
OUTPUT_KINDS = ("run", "study", "sweep")


class OutputFolderError(ValueError):
    """An output folder gustpipe must not write; ``problems`` holds the one line why."""

    def __init__(self, problem: str):
        self.problems = [problem]
        super().__init__(problem)


def _umask() -> int:
    try:  # Linux: read it without changing it (os.umask would race other threads)
        with open("/proc/self/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def folder_mode() -> int:
    """Mode of a new folder under the user's umask (0755 for umask 022)."""
    return 0o777 & ~_umask()


def file_mode() -> int:
    """Mode of a new file under the user's umask (0644 for umask 022)."""
    return 0o666 & ~_umask()


def output_kind(folder: str | Path) -> str | None:
    """The kind a gustpipe output folder's marker names (None: no readable marker).

    Parameters
    ----------
    folder : str or pathlib.Path
        Folder to look at.
    """
    marker = Path(folder) / MARKER
    if marker.is_symlink() or not marker.is_file():
        return None
    try:
        kind = json.loads(marker.read_text(encoding="utf-8")).get("kind")
    except (OSError, ValueError, AttributeError):
        return None
    return kind if kind in OUTPUT_KINDS else None


def write_marker(folder: str | Path, kind: str, experiment: str | None = None) -> None:
    """Write the output-folder marker (see :data:`MARKER`).

    Parameters
    ----------
    folder : str or pathlib.Path
        The output folder (or its staging folder).
    kind : str
        One of :data:`OUTPUT_KINDS`.
    experiment : str, optional
        The experiment of a run folder (``"gust"``, ``"engine"``).
    """
    (Path(folder) / MARKER).write_text(_marker_text(kind, experiment), encoding="utf-8")


def _marker_text(kind: str, experiment: str | None = None) -> str:
    from pipeline import __version__

    if kind not in OUTPUT_KINDS:
        raise ValueError(f"kind must be one of {', '.join(OUTPUT_KINDS)}, got {kind!r}")
    return json.dumps({"kind": kind, "experiment": experiment, "gustpipe": __version__}) + "\n"


def _inside(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def check_output_folder(target: str | Path, kind: str) -> Path:
    """Apply the output-folder rule; return the real path to write.

    A target that does not exist (or an empty folder) may be created; a gustpipe output folder
    of the same ``kind`` (its :data:`MARKER` says so) may be replaced or, for studies and sweeps,
    updated. Refused: anything else that exists (a file, a non-empty folder without the marker,
    another kind's folder), the working directory and its parents, the home folder, and a path
    through a symbolic link that points outside the folder holding the link.

    Parameters
    ----------
    target : str or pathlib.Path
        The output folder asked for (``~`` is expanded).
    kind : str
        One of :data:`OUTPUT_KINDS`.

    Returns
    -------
    pathlib.Path
        The target with every symbolic link resolved.

    Raises
    ------
    OutputFolderError
        One line naming the path and the reason; nothing is touched.
    """
    given = Path(os.path.expanduser(str(target)))
    absolute = given if given.is_absolute() else Path.cwd() / given
    parts = absolute.parts
    for depth in range(2, len(parts) + 1):
        prefix = Path(*parts[:depth])
        if prefix.is_symlink():
            pointed = prefix.resolve()
            holder = prefix.parent.resolve()
            if not _inside(pointed, holder):
                raise OutputFolderError(
                    f"{given}: goes through the symbolic link {prefix} -> {pointed}, which points "
                    f"outside {holder}; give the real path ({absolute.resolve()})"
                )
    real = absolute.resolve()
    cwd = Path.cwd().resolve()
    try:
        home = Path.home().resolve()
    except (RuntimeError, KeyError):  # no HOME and no password entry
        home = None
    if real == home:
        raise OutputFolderError(f"{given}: is your home folder; give a new folder for the output")
    if real == cwd:
        raise OutputFolderError(
            f"{given}: is the working directory; give a new folder for the output"
        )
    if real in cwd.parents:
        raise OutputFolderError(
            f"{given}: is a parent of the working directory; give a new folder for the output"
        )
    ancestor = real.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputFolderError(f"{given}: {ancestor} is a file, not a folder")
    if real.exists() or real.is_symlink():
        if not real.is_dir():
            raise OutputFolderError(f"{given}: exists and is not a folder")
        found = output_kind(real)
        if found is not None and found != kind:
            raise OutputFolderError(
                f"{given}: is a gustpipe {found} folder, not a {kind} folder; give another folder"
            )
        if found is None and any(real.iterdir()):
            raise OutputFolderError(
                f"{given}: is not empty and was not written by gustpipe (no {MARKER} marker); "
                "give a new folder, gustpipe never replaces files it did not write"
            )
    return real


def _remove_tree(path: Path) -> None:
    """Remove a staging folder, also when a writer's thread was still finishing a file in it."""
    for _ in range(20):
        shutil.rmtree(path, ignore_errors=True)
        if not os.path.lexists(path):
            return
        time.sleep(0.05)


@contextmanager
def atomic_folder(out_dir: str | Path, kind: str = "run", experiment: str | None = None):
    """Assemble an output folder under a hidden temporary name and rename it into place.

    The folder rule (:func:`check_output_folder`) is applied before anything is written and
    again at the rename. Yields the staging folder; on a clean exit the marker is written and
    an existing gustpipe folder of the same kind is replaced (only then); on any exception,
    Ctrl-C included, the staging folder is removed and ``out_dir`` is untouched. The rename
    itself finishes before a SIGINT/SIGTERM takes effect.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        Folder to create or replace (its parent is created if needed).
    kind : str
        Output kind of the folder (:data:`OUTPUT_KINDS`).
    experiment : str, optional
        Experiment of a run folder, recorded in the marker.

    Raises
    ------
    OutputFolderError
        The folder rule refuses ``out_dir`` (nothing is written).
    """
    from pipeline.interrupts import deferred_signals, raise_if_interrupted

    real = check_output_folder(out_dir, kind)
    real.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{real.name}.partial-", dir=real.parent))
    try:
        yield staging
        raise_if_interrupted()  # a signal whose exception library code swallowed: not in place
        write_marker(staging, kind, experiment)
        os.chmod(staging, folder_mode())
        with deferred_signals():
            real = check_output_folder(out_dir, kind)  # the folder may have changed meanwhile
            if real.is_dir() and any(real.iterdir()):
                retired = Path(tempfile.mkdtemp(prefix=f".{real.name}.old-", dir=real.parent))
                os.replace(real, retired / real.name)
                os.replace(staging, real)
                shutil.rmtree(retired, ignore_errors=True)
            else:
                os.replace(staging, real)  # onto nothing, or onto an empty folder
    except BaseException:
        _remove_tree(staging)
        raise


def open_output_folder(out_dir: str | Path, kind: str) -> tuple[Path, bool]:
    """An output folder that is updated in place (a study, a sweep): reuse it or create it.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        The folder.
    kind : str
        ``"study"`` or ``"sweep"``.

    Returns
    -------
    (pathlib.Path, bool)
        The real path, and whether this call created it (with its marker, atomically).

    Raises
    ------
    OutputFolderError
        The folder rule refuses ``out_dir`` (nothing is written).
    """
    real = check_output_folder(out_dir, kind)
    if real.is_dir():
        if output_kind(real) is None:  # an empty folder: it becomes this kind's
            text = _marker_text(kind)
            write_file_atomic(real / MARKER, lambda path: path.write_text(text, encoding="utf-8"))
        return real, False
    with atomic_folder(real, kind):
        pass
    return real, True


def remove_stale_staging(folder: str | Path) -> int:
    """Delete the half-written folders and files a killed writer left in ``folder``.

    Only gustpipe's own staging names are touched (``.<name>.partial-*``, ``.<name>.old-*``).

    Parameters
    ----------
    folder : str or pathlib.Path
        A folder that receives output folders (a sweep's ``cases/``, a study's ``runs/``).

    Returns
    -------
    int
        How many were removed.
    """
    folder = Path(folder)
    if not folder.is_dir():
        return 0
    stale = [
        p
        for p in folder.iterdir()
        if p.name.startswith(".") and (".partial-" in p.name or ".old-" in p.name)
    ]
    for path in stale:
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
    return len(stale)


def write_file_atomic(path: str | Path, write) -> None:
    """Write a file under a hidden temporary name and rename it into place (umask mode).

    Parameters
    ----------
    path : str or pathlib.Path
        Target file (its folder must exist).
    write : callable
        Called with the temporary path; writes the content there.
    """
    path = Path(path)
    handle, staging = tempfile.mkstemp(prefix=f".{path.name}.partial-", dir=path.parent)
    os.close(handle)
    try:
        write(Path(staging))
        os.chmod(staging, file_mode())
        os.replace(staging, path)
    except BaseException:
        Path(staging).unlink(missing_ok=True)
        raise


def write_results(
    folder: Path, scenario_yaml: str, summary: dict, tables=None, figures=None
) -> None:
    """The files every run folder has: scenario, Parquet tables, PNG figures, summary.

    Parameters
    ----------
    folder : pathlib.Path
        Folder to write into (a staging folder of :func:`atomic_folder`).
    scenario_yaml : str
        The resolved scenario as YAML.
    summary : dict
        ``summary.json`` content (NaN becomes null).
    tables : dict of str to pandas.DataFrame, optional
        Written as ``<name>.parquet``.
    figures : dict of str to matplotlib.figure.Figure, optional
        Written as ``figures/<name>.png``.
    """
    write_tables(folder, scenario_yaml, tables)
    write_figures(folder, figures)
    write_summary(folder, summary)


def write_tables(folder: Path, scenario_yaml: str, tables) -> None:
    """``scenario.yaml`` and one ``<name>.parquet`` per table.

    Parameters
    ----------
    folder : pathlib.Path
        Folder to write into (a staging folder of :func:`atomic_folder`).
    scenario_yaml : str
        The resolved scenario as YAML.
    tables : dict of str to pandas.DataFrame or None
        The tables by file name.
    """
    (folder / "scenario.yaml").write_text(scenario_yaml, encoding="utf-8")
    for name, table in (tables or {}).items():
        write_parquet(table, folder / f"{name}.parquet")


def write_figures(folder: Path, figures) -> None:
    """``figures/<name>.png`` per figure (none: no ``figures`` folder).

    Parameters
    ----------
    folder : pathlib.Path
        Folder to write into (a staging folder of :func:`atomic_folder`).
    figures : dict of str to matplotlib.figure.Figure or None
        The figures by file name.
    """
    if figures:
        (folder / "figures").mkdir()
        for name, figure in figures.items():
            figure.savefig(folder / "figures" / f"{name}.png", dpi=110)


def write_summary(folder: Path, summary: dict) -> None:
    """``summary.json``, indented, NaN and infinities as null (:func:`json_ready`).

    Parameters
    ----------
    folder : pathlib.Path
        Folder to write into (a staging folder of :func:`atomic_folder`).
    summary : dict
        The summary.
    """
    (folder / "summary.json").write_text(
        json.dumps(json_ready(summary), indent=2, allow_nan=False) + "\n", encoding="utf-8"
    )


def write_run_folder(
    result: RunResult, out_dir: str | Path, *, started_s: float | None = None
) -> Path:
    """Write every output of a run to ``out_dir`` atomically.

    The folder is assembled under a hidden temporary name beside ``out_dir`` and renamed when
    complete; an existing folder of the same name is replaced only then. If anything fails, the
    temporary folder is removed and ``out_dir`` is untouched.

    ``summary.json`` ``wall_time_s`` gets the writer's parts: ``write_tables`` (scenario and
    Parquet files), ``recording``, ``figures`` (drawing, from the run, plus saving), and, when
    ``started_s`` is known, ``startup`` (from ``started_s`` to the run's start: imports and
    parsing) and ``total`` (from ``started_s`` to the summary's writing).

    Parameters
    ----------
    result : RunResult
        Output of :func:`pipeline.experiments.gust.run_scenario`.
    out_dir : str or pathlib.Path
        Run folder to create (its parent is created if needed).
    started_s : float or None
        :func:`time.perf_counter` reading the total counts from: the process start for
        ``gustpipe run`` (:func:`pipeline.results.process_started_s`), the case's start in a
        sweep worker; None: no ``startup`` or ``total`` [s].

    Returns
    -------
    pathlib.Path
        The run folder.
    """
    times = {}
    if started_s is not None and math.isfinite(result.started_s):
        times["startup"] = round(result.started_s - started_s, 4)
    times.update(result.summary.get("wall_time_s", {}))
    with atomic_folder(out_dir, "run", result.scenario.experiment) as staging:
        started = time.perf_counter()
        write_parquet(result.timeseries, staging / "timeseries.parquet")
        if result.tape is not None:
            write_parquet(result.tape, staging / "tape.parquet")
        write_tables(staging, result.scenario.to_yaml(), result.tables)
        add_elapsed(times, "write_tables", started)
        if result.scenario.outputs.recording:
            started = time.perf_counter()
            write_recording(
                staging / "recording.rrd",
                result.timeseries,
                result.tables.get("spectra"),
                recording_id=result.summary.get("scenario_hash", result.scenario.name),
                recording_name=result.scenario.name,
                # a recorded run has no instrument model to draw an ideal vane from (no truth)
                instruments=(
                    result.scenario.instruments.resolve()
                    if result.scenario.experiment == "gust"
                    else None
                ),
                recorded=result.scenario.experiment == "recorded",
            )
            add_elapsed(times, "recording", started)
        if result.figures:
            started = time.perf_counter()
            write_figures(staging, result.figures)
            add_elapsed(times, "figures", started)
        if started_s is not None:
            times["total"] = round(time.perf_counter() - started_s, 4)
        write_summary(staging, {**result.summary, "wall_time_s": times})
    return Path(out_dir)
