"""Opening recordings: rerun's native viewer, or its web viewer served on localhost.

Both bind to 127.0.0.1 only (rerun's own default is every interface). :func:`recording_files`
finds what a folder holds: a run folder's ``recording.rrd``, or every case's of a study
(``runs/<case>/``) or a sweep (``cases/<case>/``) — one recording per case, listed by the case's
name in the viewer. :func:`serve_web_viewer` starts rerun's server for one or more ``.rrd`` on
two free local ports and returns a
:class:`WebViewer` with the page's URL; it stops the server on :meth:`WebViewer.stop` or at the
end of a ``with`` block::

    with serve_web_viewer("runs/tr89-580m-a/recording.rrd") as viewer:
        print(viewer.url)   # open in a browser on this machine
        viewer.wait()       # until the server ends (Ctrl-C)
"""

from __future__ import annotations

import importlib.util
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.parse
import urllib.request
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

#: The only address the viewers listen on.
LOOPBACK = "127.0.0.1"


def rerun_command() -> list[str]:
    """How to start the rerun binary that ships with rerun-sdk (its own process, its own pid).

    ``python -m rerun`` would start it as a child of a second Python process; calling the
    binary directly leaves one process to stop.
    """
    spec = importlib.util.find_spec("rerun_cli")
    if spec is not None and spec.origin:
        binary = Path(spec.origin).parent / ("rerun.exe" if sys.platform == "win32" else "rerun")
        if binary.is_file():
            return [str(binary)]
    return [sys.executable, "-m", "rerun"]


#: Sub-folders whose run folders are a study's (``runs``) or a sweep's (``cases``) cases.
CASE_FOLDERS = ("runs", "cases")


def recording_files(target: str | Path) -> list[Path]:
    """The recordings a path stands for, in case-name order (empty: none).

    Parameters
    ----------
    target : str or pathlib.Path
        An ``.rrd`` file; a run folder (its ``recording.rrd``); or a study or sweep folder
        (the ``recording.rrd`` of every run folder in its ``runs/`` or ``cases/``; a study's
        ``controls/`` are studies of their own, viewed by their own folder).
    """
    from pipeline.outputs.runfolder import output_kind

    target = Path(target)
    if not target.is_dir():
        return [target] if target.is_file() else []
    if (target / "recording.rrd").is_file():
        return [target / "recording.rrd"]
    found = []
    for sub in CASE_FOLDERS:
        if (target / sub).is_dir():
            for case in sorted((target / sub).iterdir()):
                if output_kind(case) == "run" and (case / "recording.rrd").is_file():
                    found.append(case / "recording.rrd")
    return found


def _recordings(recording: str | Path | Sequence[str | Path]) -> list[Path]:
    many = [recording] if isinstance(recording, str | Path) else list(recording)
    if not many:
        raise ValueError("no recording given")
    return [Path(r) for r in many]


def native_viewer_command(recording: str | Path | Sequence[str | Path]) -> list[str]:
    """The command that opens recordings in rerun's native viewer, listening on 127.0.0.1.

    Parameters
    ----------
    recording : str or pathlib.Path, or a sequence of them
        One or more ``.rrd`` files (one viewer, one entry each in its recordings list).
    """
    return [*rerun_command(), *map(str, _recordings(recording)), "--bind", LOOPBACK]


def free_local_port() -> int:
    """A TCP port that is free on 127.0.0.1 now [-]."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind((LOOPBACK, 0))
        return probe.getsockname()[1]


@dataclass
class WebViewer:
    """A running rerun web-viewer server (see :func:`serve_web_viewer`).

    Attributes
    ----------
    url : str
        The page that shows the recording.
    web_port : int
        Port of the HTTP server of the viewer's page [-].
    grpc_port : int
        Port of the gRPC server the page loads the recording from [-].
    process : subprocess.Popen
        The rerun process.
    log_path : pathlib.Path
        Where rerun's own output goes (removed by :meth:`stop`).
    """

    url: str
    web_port: int
    grpc_port: int
    process: subprocess.Popen
    log_path: Path
    _log: object = field(default=None, repr=False)

    @property
    def recording_url(self) -> str:
        """The ``rerun+http://`` address the page loads the recording from."""
        return f"rerun+http://{LOOPBACK}:{self.grpc_port}/proxy"

    def running(self) -> bool:
        """Whether the server process is alive."""
        return self.process.poll() is None

    def wait(self) -> int:
        """Block until the server ends; return its exit code."""
        return self.process.wait()

    def stop(self, timeout_s: float = 10.0) -> None:
        """Stop the server: SIGTERM, then SIGKILL if it is still running after the grace time.

        Parameters
        ----------
        timeout_s : float
            Grace time [s].
        """
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if self._log is not None:
            self._log.close()
            self._log = None
            self.log_path.unlink(missing_ok=True)

    def __enter__(self) -> WebViewer:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def _answers(url: str) -> bool:
    try:
        with urllib.request.urlopen(url, timeout=2.0) as response:
            return response.status == 200
    except (urllib.error.URLError, OSError):
        return False


def _accepts(port: int) -> bool:
    try:
        with socket.create_connection((LOOPBACK, port), timeout=1.0):
            return True
    except OSError:
        return False


def serve_web_viewer(
    recording: str | Path | Sequence[str | Path],
    renderer: str | None = None,
    timeout_s: float = 60.0,
) -> WebViewer:
    """Serve rerun's web viewer for recordings on 127.0.0.1; return when the page answers.

    Parameters
    ----------
    recording : str or pathlib.Path, or a sequence of them
        One or more ``.rrd`` files (the page lists each by its recording name).
    renderer : str, optional
        ``"webgl"`` or ``"webgpu"`` in the URL (default: the viewer chooses).
    timeout_s : float
        How long to wait for the server to answer [s].

    Returns
    -------
    WebViewer
        The running server; stop it with :meth:`WebViewer.stop` (or use it in ``with``).

    Raises
    ------
    FileNotFoundError
        No such recording.
    RuntimeError
        The server did not come up (its last output lines are in the message).
    """
    recordings = _recordings(recording)
    for path in recordings:
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no such recording")
    web_port = free_local_port()
    grpc_port = free_local_port()
    while grpc_port == web_port:
        grpc_port = free_local_port()
    log = tempfile.NamedTemporaryFile(prefix="gustpipe-viewer-", suffix=".log", delete=False)
    command = [
        *rerun_command(),
        *map(str, recordings),
        "--serve-web",  # host the page and the recording; opens no browser
        "--bind",
        LOOPBACK,
        "--web-viewer-port",
        str(web_port),
        "--port",
        str(grpc_port),
    ]
    process = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=log, stderr=log)
    query = {"url": f"rerun+http://{LOOPBACK}:{grpc_port}/proxy"}
    if renderer:
        query["renderer"] = renderer
    viewer = WebViewer(
        url=f"http://{LOOPBACK}:{web_port}/?{urllib.parse.urlencode(query)}",
        web_port=web_port,
        grpc_port=grpc_port,
        process=process,
        log_path=Path(log.name),
        _log=log,
    )
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and viewer.running():
        if _answers(f"http://{LOOPBACK}:{web_port}/") and _accepts(grpc_port):
            return viewer
        time.sleep(0.2)
    log.flush()
    tail = Path(log.name).read_text(errors="replace").strip().splitlines()[-3:]
    viewer.stop()
    raise RuntimeError(
        f"rerun's web viewer did not start ({' | '.join(tail) or 'no output'}); "
        f"command: {' '.join(command)}"
    )
