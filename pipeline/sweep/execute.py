"""Running sweep cases: the worker function, executors, run-folder installation and progress.

Private helper of :mod:`pipeline.sweep`. One code path for every backend: the sweep submits
:func:`execute_case` with a plain scenario mapping to a :class:`concurrent.futures.Executor`
(in-process :class:`SerialExecutor`, a local :class:`~concurrent.futures.ProcessPoolExecutor`,
or the executor of a ``dask.distributed`` client). The worker rebuilds the scenario, runs it,
writes the run folder in a local temporary directory and sends it back as an uncompressed tar
archive, so workers need no shared file system; the sweep process alone writes under the sweep
folder, installing each run folder with an atomic rename.
"""

from __future__ import annotations

import concurrent.futures
import io
import os
import socket
import tarfile
import tempfile
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from pipeline.interrupts import worker_pool


@dataclass(frozen=True)
class CaseOutcome:
    """What a worker sends back for one case.

    Attributes
    ----------
    status : str
        ``"ok"`` or ``"failed"``.
    wall_time_s : float
        Wall time of the case on the worker, run and run-folder writing [s].
    archive : bytes or None
        The run folder as an uncompressed tar archive (members relative to the folder).
    error : str or None
        One-line error message of a failed case.
    error_type : str or None
        Exception class name of a failed case, e.g. ``"FlightError"``.
    traceback : str or None
        Full traceback of a failed case.
    worker : str
        ``host:pid`` of the process that ran the case.
    """

    status: str
    wall_time_s: float
    archive: bytes | None = None
    error: str | None = None
    error_type: str | None = None
    traceback: str | None = None
    worker: str = ""


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def _pack(folder: Path) -> bytes:
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode="w") as archive:
        for path in sorted(folder.rglob("*")):
            archive.add(path, arcname=str(path.relative_to(folder)), recursive=False)
    return buffer.getvalue()


def execute_case(scenario_data: dict[str, Any], expected_hash: str) -> CaseOutcome:
    """Run one scenario and return its run folder as bytes (the function workers execute).

    Takes plain data only (JSBSim objects cannot be pickled; the worker builds its own). Any
    exception of the run becomes a ``"failed"`` outcome with its message and type.

    Parameters
    ----------
    scenario_data : dict
        The resolved scenario mapping (:meth:`pipeline.scenario.Scenario.to_dict`).
    expected_hash : str
        Content hash the rebuilt, resolved scenario must have (guards against version skew
        between the sweep process and a cluster's workers).

    Returns
    -------
    CaseOutcome
        Status, wall time, and the run-folder archive or the error.
    """
    from pipeline.experiments.gust import run_scenario
    from pipeline.outputs.runfolder import write_run_folder
    from pipeline.scenario import parse_scenario
    from pipeline.sweep.spec import run_form

    started = time.perf_counter()
    worker = f"{socket.gethostname()}:{os.getpid()}"
    try:
        scenario = parse_scenario(scenario_data)
        if run_form(scenario).content_hash() != expected_hash:
            raise RuntimeError(
                "scenario hash differs on the worker (a different gustpipe version?)"
            )
        result = run_scenario(scenario)
        with tempfile.TemporaryDirectory(prefix="gustpipe-case-") as scratch:
            folder = write_run_folder(result, Path(scratch) / scenario.name, started_s=started)
            archive = _pack(folder)
    except Exception as exc:  # a failed case is data for the index, not a crash of the sweep
        return CaseOutcome(
            status="failed",
            wall_time_s=time.perf_counter() - started,
            error=_one_line(exc),
            error_type=type(exc).__name__,
            traceback=traceback.format_exc(),
            worker=worker,
        )
    return CaseOutcome(
        status="ok", wall_time_s=time.perf_counter() - started, archive=archive, worker=worker
    )


def install_run_folder(archive: bytes, target: Path) -> Path:
    """Unpack a run-folder archive to ``target`` atomically (staged, then renamed).

    Parameters
    ----------
    archive : bytes
        Output of a worker (:attr:`CaseOutcome.archive`).
    target : pathlib.Path
        Run folder to create or replace.

    Returns
    -------
    pathlib.Path
        The run folder.
    """
    from pipeline.outputs.runfolder import atomic_folder

    with atomic_folder(target, "run", "gust") as staging:
        with tarfile.open(fileobj=io.BytesIO(archive), mode="r") as tar:
            tar.extractall(staging, filter="data")
    return target


# -- executors -------------------------------------------------------------------------------------
class SerialExecutor(concurrent.futures.Executor):
    """Runs each submitted call at once, in this process (``--workers 1``).

    The returned futures are already done, so the sweep loop is the same as for a pool.
    Ctrl-C (``KeyboardInterrupt``) propagates out of :meth:`submit`.
    """

    def submit(self, fn, /, *args) -> concurrent.futures.Future:
        """Call ``fn(*args)`` now; return a finished future with its result or exception.

        Parameters
        ----------
        fn : callable
            Function to call.
        args : tuple
            Its positional arguments (the sweep passes no keywords).
        """
        future: concurrent.futures.Future = concurrent.futures.Future()
        try:
            result = fn(*args)
        except Exception as exc:
            future.set_exception(exc)
        else:
            future.set_result(result)
        return future


def local_executor(workers: int) -> concurrent.futures.Executor:
    """Executor for ``workers`` local processes (1: in this process).

    Parameters
    ----------
    workers : int
        Number of worker processes, >= 1 [-].
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if workers == 1:
        return SerialExecutor()
    from pipeline.experiments.gust import RUN_MODULES

    return worker_pool(workers, preload=RUN_MODULES)


def dask_executor(address: str, timeout_s: float = 10.0):
    """Connect to an existing Dask scheduler; return ``(executor, client)``.

    Parameters
    ----------
    address : str
        Scheduler address, e.g. ``"tcp://10.0.0.5:8786"`` [-].
    timeout_s : float
        Connection timeout [s].

    Raises
    ------
    ImportError
        ``dask.distributed`` is not installed (``pip install -e .[cluster]``).
    OSError
        No scheduler answered at ``address`` within ``timeout_s``.
    """
    from dask.distributed import Client

    try:
        client = Client(address, timeout=timeout_s, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise OSError(f"cannot connect to {address} ({_one_line(exc)})") from None
    # pure=False: every submission is a new task, never a cached result
    return client.get_executor(pure=False), client


# -- progress --------------------------------------------------------------------------------------
class Progress:
    """A progress line on a stream: done / failed / skipped of the total, rate and ETA.

    On a terminal the line is redrawn in place (``\\r``); otherwise a full line is written at
    every 10 % of the cases (and at the end), so logs stay short.

    Parameters
    ----------
    total : int
        Number of cases [-].
    stream : file-like
        Where to write (the sweep uses ``sys.stderr``).
    label : str
        Prefix of every line, e.g. the sweep name.
    """

    def __init__(self, total: int, stream: TextIO | None, label: str = "sweep"):
        self.total = total
        self.stream = stream
        self.label = label
        self.counts = {"ok": 0, "failed": 0, "skipped": 0}
        self._started = time.perf_counter()
        self._interactive = bool(stream is not None and getattr(stream, "isatty", lambda: False)())
        self._last_decile = -1
        self._drawn = 0

    @property
    def finished(self) -> int:
        return sum(self.counts.values())

    def update(self, kind: str) -> None:
        """Count one case and redraw when due.

        Parameters
        ----------
        kind : str
            ``"ok"``, ``"failed"`` or ``"skipped"`` [-].
        """
        if kind not in self.counts:
            raise ValueError(f"kind must be one of {', '.join(self.counts)}, got {kind!r}")
        self.counts[kind] += 1
        self._draw()

    def skip(self, count: int) -> None:
        """Count cases skipped because their results exist; draw if any.

        Parameters
        ----------
        count : int
            Number of skipped cases [-].
        """
        if count:
            self.counts["skipped"] += count
            self._draw()

    def _line(self) -> str:
        width = 24
        filled = int(width * self.finished / self.total) if self.total else width
        bar = "#" * filled + "." * (width - filled)
        ran = self.counts["ok"] + self.counts["failed"]
        elapsed_s = time.perf_counter() - self._started
        remaining = self.total - self.finished
        eta = f", eta {elapsed_s / ran * remaining:.0f} s" if ran and remaining else ""
        return (
            f"{self.label} [{bar}] {self.finished}/{self.total}: {self.counts['ok']} done, "
            f"{self.counts['failed']} failed, {self.counts['skipped']} skipped, "
            f"{elapsed_s:.1f} s{eta}"
        )

    def _draw(self, final: bool = False) -> None:
        if self.stream is None:
            return
        if self._interactive:
            line = self._line()
            # pad over the end of a longer previous line
            self.stream.write("\r" + line.ljust(self._drawn) + ("\n" if final else ""))
            self._drawn = len(line)
        else:
            decile = 10 * self.finished // self.total if self.total else 10
            if decile == self._last_decile and not final:
                return
            if final and decile == self._last_decile and self.finished == self.total:
                return
            self._last_decile = decile
            self.stream.write(self._line() + "\n")
        self.stream.flush()

    def close(self) -> None:
        """Write the final line."""
        self._draw(final=True)
