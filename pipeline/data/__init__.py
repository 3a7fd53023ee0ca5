"""What the package ships besides code: the project's JSBSim aircraft and its scenarios.

The repository keeps them at its top level (``aircraft/``, ``scenarios/``);
``pipeline/data/aircraft`` and ``pipeline/data/scenarios`` are symbolic links to those folders.
A build follows the links, so a wheel carries the files themselves as package data, and a
checkout (an editable install, or ``PYTHONPATH`` pointing at it) reads the originals. Code finds
them only through :mod:`importlib.resources` and the functions below, never through the source
tree's layout.
"""

from __future__ import annotations

import contextlib
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import yaml

#: The scenario ``gustpipe run`` flies without an argument, below :func:`scenarios_root`.
DEFAULT_SCENARIO = "tr89/580m_a.yaml"

#: Scenario kinds, as ``gustpipe scenarios`` lists them (``controls``: a study's negative
#: controls, run with ``gustpipe study FOLDER --controls DIR``; ``recorded``: a data file's
#: analysis, the file shipped beside the scenario).
KINDS = ("gust", "engine", "recorded", "sweep", "controls")


class ShippedScenarioError(ValueError):
    """A shipped scenario that does not exist, or a copy that would overwrite a file."""


def _shipped_folder(name: str) -> Path:
    folder = resources.files(__name__) / name
    if not isinstance(folder, Path):  # a zip import: JSBSim reads its models from disk only
        raise RuntimeError(f"pipeline's {name}/ is not on the file system ({folder!r})")
    return folder.resolve()


def aircraft_root() -> Path:
    """Folder holding the project's JSBSim model folders (``queenair_b65/`` …)."""
    return _shipped_folder("aircraft")


def scenarios_root() -> Path:
    """Folder holding the shipped scenario files, grouped in sub-folders (``tr89/`` …)."""
    return _shipped_folder("scenarios")


def default_scenario() -> Path:
    """The scenario file ``gustpipe run`` uses when none is given (TR-89's 580 m record a)."""
    return scenarios_root() / DEFAULT_SCENARIO


@dataclass(frozen=True)
class ShippedScenario:
    """One shipped scenario file.

    Parameters
    ----------
    file : str
        Path below :func:`scenarios_root`, with ``/`` separators (``tr89/580m_a.yaml``).
    kind : str
        ``gust``, ``engine`` or ``sweep``.
    name : str
        The file's ``name:`` (run, study case or sweep folder name).
    description : str
        One line: the file's ``description:``, else the first sentence of its leading comment.
    path : pathlib.Path
        The file.
    companions : tuple of str
        Files the scenario reads, relative to its folder (a recorded scenario's ``data.file``);
        they are copied with it.
    """

    file: str
    kind: str
    name: str
    description: str
    path: Path
    companions: tuple[str, ...] = ()


def _kind(data: dict) -> str:
    if data.get("experiment") in ("engine", "recorded"):
        return data["experiment"]
    if any(key in data for key in ("axes", "base", "base_file")):
        return "sweep"
    if "controls_of" in data:
        return "controls"
    return "gust"


def _first_sentence(text: str) -> str:
    """The first sentence of the file's leading comment paragraph (up to a blank ``#`` line)."""
    lines = []
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        words = line.lstrip("#").strip()
        if not words:
            if lines:
                break
            continue
        lines.append(words)
    paragraph = " ".join(lines)
    match = re.match(r"(.+?[.?!])(\s|$)", paragraph)
    return match.group(1) if match else paragraph


def _describe(path: Path, file: str) -> ShippedScenario:
    text = path.read_text(encoding="utf-8")
    data = yaml.safe_load(text)
    if not isinstance(data, dict):
        raise RuntimeError(f"shipped scenario {file} is not a mapping")  # a packaging bug
    description = data.get("description")
    if not isinstance(description, str) or not description.strip():
        description = _first_sentence(text)
    kind = _kind(data)
    companions: tuple[str, ...] = ()
    if kind == "recorded":
        companions = (str(data["data"]["file"]),)  # relative, beside the scenario
    return ShippedScenario(
        file=file,
        kind=kind,
        name=str(data.get("name", path.stem)),
        description=" ".join(description.split()),
        path=path,
        companions=companions,
    )


def shipped_scenarios() -> list[ShippedScenario]:
    """Every shipped scenario file, sorted by file.

    Returns
    -------
    list of ShippedScenario

    Raises
    ------
    ShippedScenarioError
        The package's scenarios folder is missing (a broken installation).
    """
    root = scenarios_root()
    if not root.is_dir():
        raise ShippedScenarioError(f"{root}: missing; this installation of gustpipe is incomplete")
    files = sorted(p for p in root.rglob("*") if p.suffix in (".yaml", ".yml") and p.is_file())
    return [_describe(p, p.relative_to(root).as_posix()) for p in files]


def select_shipped(key: str | None) -> tuple[list[ShippedScenario], bool]:
    """The shipped scenarios a name selects, and whether the selection is a folder.

    Parameters
    ----------
    key : str or None
        A scenario's ``name`` (``tr89-580m-a``), its file with or without the suffix
        (``tr89/580m_a.yaml``, ``tr89/580m_a``), a folder (``tr89``), or None for every file.

    Returns
    -------
    (list of ShippedScenario, bool)
        The selected files; True when they are a folder (or all), whose copies keep their paths.

    Raises
    ------
    ShippedScenarioError
        No shipped scenario answers to ``key``.
    """
    every = shipped_scenarios()
    if key is None:
        return every, True
    wanted = key.strip("/")
    single = [s for s in every if wanted in (s.name, s.file, s.file.rsplit(".", 1)[0])]
    if single:
        return single[:1], False
    folder = [s for s in every if s.file.startswith(f"{wanted}/")]
    if folder:
        return folder, True
    groups = sorted({s.file.split("/")[0] for s in every if "/" in s.file})
    raise ShippedScenarioError(
        f"no shipped scenario or folder '{key}' (folders: {', '.join(groups)}; "
        "names: gustpipe scenarios)"
    )


def _file_in_the_way(target: Path, top: Path) -> Path | None:
    """The first of ``target``'s folders up to ``top`` that exists but is not a folder."""
    folder = target.parent
    while True:
        if folder.exists() and not folder.is_dir():
            return folder
        if folder == top or folder == folder.parent:
            return None
        folder = folder.parent


def copy_shipped(key: str | None, target_dir: str | Path) -> list[Path]:
    """Copy shipped scenarios into a folder for editing; never overwrite a file.

    A single scenario lands as ``target_dir/<file name>``; a folder's or every file keeps its
    path below the shipped folder (``target_dir/tr89/580m_a.yaml``), so that ``gustpipe study
    target_dir/tr89`` runs it. A recorded scenario's data file is copied beside it. Every target
    is checked before anything is written: if one
    exists, nothing is copied. Missing folders are created; the copies are byte-identical.

    Parameters
    ----------
    key : str or None
        What :func:`select_shipped` accepts (None: every shipped scenario).
    target_dir : str or pathlib.Path
        Folder to copy into.

    Returns
    -------
    list of pathlib.Path
        The files written.

    Raises
    ------
    ShippedScenarioError
        Unknown ``key``, ``target_dir`` is a file, or a target file exists (the first is named).
    """
    selected, keep_paths = select_shipped(key)
    target_dir = Path(target_dir)
    targets = []
    for s in selected:
        target = target_dir / (s.file if keep_paths else Path(s.file).name)
        targets.append((s.path, target))
        # a recorded scenario's data file lands beside it, where its relative path points
        targets += [(s.path.parent / c, target.parent / c) for c in s.companions]
    for _, target in targets:
        blocking = _file_in_the_way(target, target_dir)
        if blocking is not None:
            raise ShippedScenarioError(f"{blocking}: exists and is not a folder; nothing copied")
        if target.exists() or target.is_symlink():
            raise ShippedScenarioError(f"{target}: exists; nothing copied (no file is overwritten)")
    written: list[Path] = []
    made: list[Path] = []
    try:
        for source, target in targets:
            missing = [f for f in (target.parent, *target.parent.parents) if not f.exists()]
            for folder in reversed(missing):
                folder.mkdir()
                made.append(folder)
            with open(target, "xb") as out:  # exclusive: a file that appeared meanwhile stays
                written.append(target)
                out.write(source.read_bytes())
    except BaseException:
        for path in reversed(written):
            path.unlink(missing_ok=True)
        for folder in reversed(made):
            with contextlib.suppress(OSError):  # only folders this call made, if still empty
                folder.rmdir()
        raise
    return written
