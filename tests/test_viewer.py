"""``gustpipe view``: the web viewer served on localhost only, tested against the real server.

The page must answer over HTTP, the recording must come back whole from the server (rerun's own
client saves what the page would load, and its entity counts equal the file's), every socket
the server listens on must be a loopback address (read from ``/proc``), and — where Debian's
chromium and chromedriver are installed — a headless browser must draw the recording.
"""

from __future__ import annotations

import importlib.metadata
import ipaddress
import os
import shutil
import subprocess
import sys
import time
import urllib.parse
import urllib.request
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from rerun.chunk import RrdReader

from pipeline.cli import main
from pipeline.outputs.recording import GUST_COLUMNS, MEASURED_COLUMNS, read_entity_counts
from pipeline.outputs.viewer import (
    native_viewer_command,
    recording_files,
    rerun_command,
    serve_web_viewer,
)

_RERUN_VERSION = tuple(int(part) for part in importlib.metadata.version("rerun-sdk").split(".")[:2])
linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/net")


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    from pipeline.outputs.recording import write_recording

    rng = np.random.default_rng(3)
    n = 500
    columns = {"t_s": np.arange(n) / 100.0, "altitude_m": 580 + rng.normal(size=n).cumsum() * 0.01}
    columns["tas_mps"] = 75 + 0.1 * rng.normal(size=n)
    for name in ("theta_true_rad", "phi_rad", *GUST_COLUMNS, *MEASURED_COLUMNS):
        columns[name] = rng.normal(size=n) * 0.5
    path = tmp_path_factory.mktemp("view") / "recording.rrd"
    write_recording(path, pd.DataFrame(columns), recording_id="view-test")
    return path


def _decode(address: str) -> ipaddress._BaseAddress:
    host, port = address.split(":")
    raw = bytes.fromhex(host)
    # /proc/net/tcp{,6} print the address as host-order 32-bit words
    words = [raw[i : i + 4][::-1] for i in range(0, len(raw), 4)]
    return ipaddress.ip_address(b"".join(words)), int(port, 16)


def listening_sockets(pid: int) -> list[tuple[ipaddress._BaseAddress, int]]:
    """(address, port) of every TCP socket process ``pid`` listens on."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A" and fields[9] in inodes:  # 0A: LISTEN
                found.append(_decode(fields[1]))
    return found


def _served(url: str, copy: Path, read, expected, timeout_s: float = 90.0):
    """What a page loads from the server: rerun's client saves the served stream to ``copy``;
    ``read(copy)`` until it equals ``expected`` or the time is up; returns the last reading."""
    client = subprocess.Popen(
        [*rerun_command(), url, "--save", str(copy)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    seen = None
    try:
        deadline = time.monotonic() + timeout_s
        while seen != expected and time.monotonic() < deadline:
            time.sleep(0.5)
            if copy.is_file() and copy.stat().st_size:
                with warnings.catch_warnings():  # a stream has no footer until it ends
                    warnings.simplefilter("ignore")
                    try:
                        seen = read(copy)
                    except Exception:  # a chunk still being written
                        seen = None
    finally:
        client.terminate()
        client.wait(10)
    return seen


@linux_only
def test_web_viewer_serves_page_and_recording_on_localhost_only(recording, tmp_path):
    with serve_web_viewer(recording) as viewer:
        assert viewer.url.startswith(f"http://127.0.0.1:{viewer.web_port}/?url=rerun%2Bhttp")
        with urllib.request.urlopen(f"http://127.0.0.1:{viewer.web_port}/", timeout=10) as page:
            html = page.read().decode()
        assert page.status == 200 and "Rerun" in html and ".wasm" in html
        sockets = listening_sockets(viewer.process.pid)
        assert {port for _, port in sockets} >= {viewer.web_port, viewer.grpc_port}
        assert all(address.is_loopback for address, _ in sockets), sockets
        # what the page loads: rerun's client saves the served stream; it must be the whole file
        expected = read_entity_counts(recording)
        served = _served(viewer.recording_url, tmp_path / "served.rrd", read_entity_counts, expected)
        assert served == expected
    assert viewer.process.poll() is not None  # stopped with the block


def test_view_without_a_display_says_what_to_do(recording, monkeypatch, capsys):
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", str(recording.parent)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "no display" in err[0] and f"gustpipe view {recording.parent} --web" in err[0]


def test_view_of_a_folder_without_recording_exit_2(tmp_path, capsys):
    assert main(["view", str(tmp_path)]) == 2
    assert "no recording.rrd" in capsys.readouterr().err


@linux_only
def test_view_web_prints_the_url_and_stops_on_ctrl_c(recording):
    import signal

    process = subprocess.Popen(
        [sys.executable, "-m", "pipeline.cli", "view", str(recording), "--web"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parent.parent)},
        start_new_session=True,
    )
    url = process.stdout.readline().strip()
    assert url.startswith("http://127.0.0.1:")
    with urllib.request.urlopen(url, timeout=10) as page:
        assert page.status == 200
    os.killpg(process.pid, signal.SIGINT)  # Ctrl-C in the terminal
    _, err = process.communicate(timeout=30)
    assert process.returncode == 130
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1] == "gustpipe: interrupted (SIGINT)"


@linux_only
def test_native_viewer_listens_on_loopback_only(recording):
    # no display here: rerun's headless mode starts the same server the window would
    process = subprocess.Popen(
        [*native_viewer_command(recording), "--port", "0", "--headless"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env={k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")},
    )
    seen: list = []
    try:
        deadline = time.monotonic() + 20
        while not seen and process.poll() is None and time.monotonic() < deadline:
            try:
                seen = listening_sockets(process.pid)
            except FileNotFoundError:
                break
            time.sleep(0.05)
    finally:
        process.kill()
        process.wait()
    if not seen:
        pytest.skip("rerun's headless viewer ended before it listened (no render context here)")
    assert all(address.is_loopback for address, _ in seen), seen


def _recording_names(path: Path) -> dict[str, str]:
    """Recording id → recording name of every recording in an .rrd."""
    reader = RrdReader(str(path))
    names = {}
    for store in reader.recordings():
        for chunk in reader.stream(store=store):
            if chunk.entity_path == "/__properties":
                batch = chunk.to_record_batch()
                if "RecordingInfo:name" in batch.schema.names:
                    name = batch.column("RecordingInfo:name").to_pylist()[-1]
                    names[store.recording_id] = name[0]
    return names


def _ids(out: Path) -> list[str]:
    """The recording ids of a study's cases, in case-name order."""
    return [RrdReader(str(p)).recordings()[0].recording_id for p in recording_files(out)]


def _view_web(target: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "pipeline.cli", "view", str(target), "--web"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parent.parent)},
        start_new_session=True,
    )


def _interrupt(process: subprocess.Popen) -> str:
    import signal

    os.killpg(process.pid, signal.SIGINT)
    _, err = process.communicate(timeout=30)
    return err


def test_a_sweep_folder_stands_for_its_cases_recordings(recording, tmp_path):
    from pipeline.outputs.runfolder import write_marker

    sweep = tmp_path / "sweep"
    for name in ("case-b", "case-a", "not-a-run"):
        (sweep / "cases" / name).mkdir(parents=True)
        (sweep / "cases" / name / "recording.rrd").write_bytes(recording.read_bytes())
        if name != "not-a-run":  # only gustpipe's run folders count, by their marker
            write_marker(sweep / "cases" / name, "run", "gust")
    (sweep / "cases" / "case-c").mkdir()  # a run without a recording
    write_marker(sweep / "cases" / "case-c", "run", "gust")
    found = recording_files(sweep)
    assert found == [sweep / "cases" / n / "recording.rrd" for n in ("case-a", "case-b")]
    assert recording_files(sweep / "cases" / "case-b") == [found[1]]
    assert recording_files(found[0]) == [found[0]]
    assert recording_files(tmp_path / "nothing") == []
    command = native_viewer_command(found)
    assert command[-4:] == [str(found[0]), str(found[1]), "--bind", "127.0.0.1"]


@linux_only
def test_view_of_a_study_serves_every_case_named_by_case(tr89_study, tmp_path):
    result, out, _ = tr89_study
    cases = sorted(case.name for case in result.cases)
    assert [p.parent.name for p in recording_files(out)] == cases
    process = _view_web(out)
    try:
        url = process.stdout.readline().strip()
        assert url.startswith("http://127.0.0.1:")
        recording_url = urllib.parse.parse_qs(urllib.parse.urlsplit(url).query)["url"][0]
        expected = dict(zip(_ids(out), cases, strict=True))
        names = _served(recording_url, tmp_path / "served.rrd", _recording_names, expected)
    finally:
        err = _interrupt(process)
    assert names == expected, err


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = shutil.which("chromedriver")


#: The viewer's own record of the layout it shows (``WebHandle.save_blueprint``), base64.
_LIVE_BLUEPRINT_JS = """
const handle = window._handle;
if (!handle || handle.has_panicked()) return null;
let bytes;
try { bytes = handle.save_blueprint(); } catch (e) { return null; }  // no recording yet
let text = '';
for (let i = 0; i < bytes.length; i += 8192) {
  text += String.fromCharCode.apply(null, bytes.subarray(i, i + 8192));
}
return btoa(text);
"""
_STATE_JS = """
const canvas = document.getElementById('the_canvas_id');
return {
  loading: document.getElementById('loading_screen').classList.contains('visible'),
  canvas: !!canvas && canvas.classList.contains('visible'),
  panicked: !!window._handle && window._handle.has_panicked(),
};
"""
#: Colours of the Overview's lines (pipeline.outputs.recording): truth blue, measurement
#: orange, gain green, coherency purple; each must be drawn on the page. Measured on this
#: machine: the Overview of the default run draws 1000 to 13000 pixels of each, its "Airplane
#: states" tab no orange, its notes tab and the loading screen none of any.
_LINE_COLOURS = {"truth": (31, 119, 180), "measured": (230, 110, 0), "gain": (44, 160, 44),
                 "coherency": (148, 103, 189)}  # fmt: skip


def _colour_pixels(shot: Path) -> dict[str, int]:
    from PIL import Image

    pixels = np.asarray(Image.open(shot).convert("RGB")).reshape(-1, 3).astype(int)
    # within 12 per channel: the centre of a 1.5-point line keeps its colour; anti-aliased
    # edges blend with the white or grey background and fall outside
    return {
        name: int((np.abs(pixels - colour).max(axis=1) <= 12).sum())
        for name, colour in _LINE_COLOURS.items()
    }


@linux_only
@pytest.mark.skipif(
    not (CHROMIUM and CHROMEDRIVER),
    reason="needs Debian's chromium and chromium-driver (apt-get install chromium chromium-driver)",
)
@pytest.mark.skipif(
    _RERUN_VERSION < (0, 46),
    reason="reads the layout through the web viewer's window._handle.save_blueprint(), which "
    "rerun-sdk 0.38 does not have (the recording itself is tested by test_recording.py there)",
)
def test_a_headless_browser_shows_the_default_runs_overview(tr89_study, tmp_path):
    """``gustpipe view RUN --web`` of the default scenario's run, loaded in headless Chromium:
    the viewer's own layout holds the Overview's panels, and the page draws their lines."""
    import base64

    selenium = pytest.importorskip("selenium.webdriver", reason="needs selenium")
    from test_recording import OVERVIEW  # the panels the Overview must show

    from pipeline.outputs.recording import read_panel_titles

    _, out, _ = tr89_study
    run = out / "runs" / "tr89-580m-a"  # the default scenario, scenarios/tr89/580m_a.yaml
    options = selenium.ChromeOptions()
    options.binary_location = CHROMIUM
    for argument in ("--headless=new", "--no-sandbox", "--use-angle=swiftshader",
                     "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist",
                     "--window-size=1600,1000"):  # fmt: skip
        options.add_argument(argument)
    shot, live = tmp_path / "viewer.png", tmp_path / "live_blueprint.rrd"
    process = _view_web(run)
    shown: list[str] = []
    drawn = dict.fromkeys(_LINE_COLOURS, 0)
    enough = 300  # pixels of each colour
    try:
        url = process.stdout.readline().strip()
        assert url.startswith("http://127.0.0.1:") and "renderer" not in url
        driver = selenium.Chrome(
            service=selenium.chrome.service.Service(CHROMEDRIVER), options=options
        )
        try:
            # software rendering (SwiftShader) on a shared 2-core machine: generous deadlines
            driver.set_page_load_timeout(180)
            driver.get(url + "&renderer=webgl")
            assert driver.title == "Rerun Viewer"
            if driver.execute_script(_STATE_JS)["loading"]:  # the control: not yet drawn
                driver.save_screenshot(str(shot))
                assert min(_colour_pixels(shot).values()) < enough
            deadline = time.monotonic() + 180
            while set(OVERVIEW) - set(shown) and time.monotonic() < deadline:
                time.sleep(1.0)
                encoded = driver.execute_script(_LIVE_BLUEPRINT_JS)
                if encoded:
                    live.write_bytes(base64.b64decode(encoded))
                    try:
                        shown = read_panel_titles(live, shown_only=True)
                    except Exception:  # the layout is still arriving
                        shown = []
            state = driver.execute_script(_STATE_JS)
            while min(drawn.values()) < enough and time.monotonic() < deadline:
                time.sleep(2.0)
                driver.save_screenshot(str(shot))
                drawn = _colour_pixels(shot)
        finally:
            driver.quit()
    finally:
        _interrupt(process)
    missing = sorted(set(OVERVIEW) - set(shown))
    assert not missing, f"the viewer's layout lacks {missing}; shows {shown}"
    assert state == {"loading": False, "canvas": True, "panicked": False}, state
    assert min(drawn.values()) >= enough, f"lines not drawn: {drawn} pixels; see {shot}"
