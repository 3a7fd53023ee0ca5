"""The wheel is installable anywhere: built from the checkout, it carries the Queen Air model and
the shipped scenarios, and once installed in a fresh virtual environment ``gustpipe run`` works
from an empty folder.

No download but the build's own setuptools: the fresh environment gets its dependencies through
a ``.pth`` line naming this environment's site-packages, which adds that folder to ``sys.path``
without running its ``.pth`` files, so an editable install of the checkout there stays invisible
and only the wheel can answer ``import pipeline``.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import site
import stat
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import pipeline

REPO = Path(__file__).resolve().parent.parent
#: Top-level folders of a working tree that are outputs or caches, not sources.
NOT_SOURCES = {".git", "build", "dist", "runs", "studies", "sweeps", ".benchmarks"}
CACHES = shutil.ignore_patterns("__pycache__", "*.egg-info", ".pytest_cache", ".ruff_cache",
                                ".hypothesis")  # fmt: skip
#: Figures of a gust run with the error budget on (README: the run folder).
GUST_FIGURES = {"fig5_response", "counting_distributions", "deadband_study", "error_budget",
                "time_history"}  # fmt: skip


def _copy_sources(target: Path) -> Path:
    def ignore(folder: str, names: list[str]) -> set[str]:
        top = NOT_SOURCES if Path(folder) == REPO else set()
        return (set(names) & top) | CACHES(folder, names)

    shutil.copytree(REPO, target, symlinks=True, ignore=ignore)  # links stay links, as in git
    return target


def _clean_env() -> dict[str, str]:
    """This environment without anything that would point Python at the source tree."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env.pop("VIRTUAL_ENV", None)
    return env


def _run(command, cwd, env, timeout=600) -> subprocess.CompletedProcess:
    done = subprocess.run(
        [str(c) for c in command], cwd=cwd, env=env, capture_output=True, text=True,
        timeout=timeout,
    )  # fmt: skip
    assert done.returncode == 0, f"{command}: {done.stdout[-2000:]}{done.stderr[-3000:]}"
    return done


def _contract_files() -> list[str]:
    """The files of the run-folder table in README.md (``figures/*.png`` as a pattern)."""
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    section = readme.split("## The run folder", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"^\| `([^`]+)` \|", section, re.M)


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    work = tmp_path_factory.mktemp("wheel")
    source = _copy_sources(work / "source")
    _run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", work / "dist", source],
         cwd=work, env=_clean_env())  # fmt: skip
    (built,) = (work / "dist").glob("gustpipe-*.whl")
    return built


def test_wheel_carries_the_aircraft_and_every_scenario(wheel):
    with zipfile.ZipFile(wheel) as archive:
        entries = {info.filename: info for info in archive.infolist()}
        for kind, pattern in (("aircraft", "**/*.xml"), ("scenarios", "**/*.yaml"), ("scenarios", "**/*.csv")):
            shipped = sorted((REPO / kind).glob(pattern))
            assert shipped, kind
            for path in shipped:
                name = f"pipeline/data/{kind}/{path.relative_to(REPO / kind).as_posix()}"
                assert name in entries, f"{name} missing from the wheel"
                assert not stat.S_ISLNK(entries[name].external_attr >> 16), f"{name} is a link"
                assert archive.read(name) == path.read_bytes()
    # every other file of the package too (data files such as the turbojet's JSON tables)
    for folder, dirs, files in os.walk(REPO / "pipeline", followlinks=True):
        dirs[:] = [d for d in dirs if d != "__pycache__"]
        for file in files:
            name = (Path(folder) / file).relative_to(REPO).as_posix()
            if name.startswith("pipeline/data/aircraft/") and file.endswith(".py"):
                continue  # the model's table-making tools are not shipped
            assert name in entries, f"{name} missing from the wheel"
    tops = {name.split("/", 1)[0] for name in entries}
    assert tops == {"pipeline", f"gustpipe-{pipeline.__version__}.dist-info"}
    assert not any(name.endswith(".py") and "/data/aircraft/" in name for name in entries)


def test_installed_wheel_runs_from_an_empty_folder(wheel, tmp_path):
    env = _clean_env()
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv], cwd=tmp_path, env=env)
    python = venv / "bin" / "python"
    purelib = _run([python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                   cwd=tmp_path, env=env).stdout.strip()  # fmt: skip
    outer = [p for p in [*site.getsitepackages(), site.getusersitepackages()] if Path(p).is_dir()]
    (Path(purelib) / "outer_environment.pth").write_text("\n".join(outer) + "\n")
    _run([sys.executable, "-m", "pip", "--python", python, "install", "-q", "--no-deps", wheel],
         cwd=tmp_path, env=env)  # fmt: skip

    empty = tmp_path / "empty"
    empty.mkdir()
    gustpipe = venv / "bin" / "gustpipe"
    where = _run([python, "-c", "import pipeline; print(pipeline.__file__)"], cwd=empty, env=env)
    assert where.stdout.strip().startswith(purelib), where.stdout  # the wheel, not the checkout

    version = _run([gustpipe, "--version"], cwd=empty, env=env)
    assert version.stdout.strip() == f"gustpipe {pipeline.__version__}"

    listing = _run([gustpipe, "scenarios"], cwd=empty, env=env).stdout
    for name in ("tr89-580m-a", "one-minus-cosine-3mps", "tr238-queenair-test-cell", "coverage"):
        assert re.search(rf"^\w+ +{re.escape(name)} ", listing, re.M), name

    # the done-when of issue 17: the default scenario, from the package, into ./runs/<name>
    out = _run([gustpipe, "run"], cwd=empty, env=env)
    assert out.stdout.strip() == "runs/tr89-580m-a"
    run = empty / "runs" / "tr89-580m-a"
    for entry in _contract_files():
        if "*" in entry:
            found = {p.stem for p in run.glob(entry)}
            assert GUST_FIGURES <= found, f"{entry}: {sorted(found)}"
        else:
            assert (run / entry).is_file(), f"{entry} missing from the run folder"
    summary = json.loads((run / "summary.json").read_text())
    assert summary["scenario"] == "tr89-580m-a"

    # copied out for editing, then run by a path relative to the working directory
    _run([gustpipe, "scenarios", "copy", "one-minus-cosine-3mps", "."], cwd=empty, env=env)
    out = _run([gustpipe, "run", "one_minus_cosine.yaml"], cwd=empty, env=env)
    assert out.stdout.strip() == "runs/one-minus-cosine-3mps"
    assert (empty / "runs" / "one-minus-cosine-3mps" / "summary.json").is_file()
    assert sorted(p.name for p in empty.iterdir()) == ["one_minus_cosine.yaml", "runs"]

    # issue 16: the recorded example's data file rides in the wheel, and its relative data.file
    # works where the copy lands
    mine = tmp_path / "mine"
    mine.mkdir()
    _run([gustpipe, "scenarios", "copy", "recorded", "."], cwd=mine, env=env)
    assert sorted(p.name for p in (mine / "recorded").iterdir()) == ["tr89_580m_minute.csv",
                                                                   "tr89_580m_minute.yaml"]  # fmt: skip
    out = _run([gustpipe, "run", "recorded/tr89_580m_minute.yaml"], cwd=mine, env=env)
    assert out.stdout.strip() == "runs/recorded-tr89-580m-minute"
    assert (mine / "runs" / "recorded-tr89-580m-minute" / "spectra.parquet").is_file()
