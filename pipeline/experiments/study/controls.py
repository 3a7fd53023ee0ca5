"""Negative controls and seed replicates: variants of a study's cases, run as studies.

A controls folder's ``controls.yaml`` (:func:`load_controls`) names the study folder it varies
and, per control, the keys it changes and the findings that must then come out "not
reproduced"; :func:`run_controls` runs each as a study of its own and reports a
:class:`ControlOutcome`. :func:`seed_replicate` gives the same cases with other fixed seeds (the
study's tests over seeds). :func:`run_variant_study` runs any such derived scenarios.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from pipeline.experiments.study.cases import (
    CaseResult,
)
from pipeline.experiments.study.findings import (
    CLAIMS,
)
from pipeline.experiments.study.result import (
    StudyResult,
)
from pipeline.experiments.study.runner import (
    StudyInputError,
    _merge,
    load_study_folder,
    run_study,
)

#: The manifest of a controls folder.
CONTROLS_FILE = "controls.yaml"


@dataclass(frozen=True)
class Control:
    """One negative control: the study's cases with inputs changed so that findings must fail.

    Attributes
    ----------
    name : str
        Folder name of the control's study.
    must_fail : tuple of int
        Findings that must come out "not reproduced".
    changes : str
        What the control changes, in words.
    override : dict
        Keys merged into every case.
    by_case : dict
        Scenario name → keys merged into that case (after ``override``).
    """

    name: str
    must_fail: tuple[int, ...]
    changes: str
    override: dict = field(default_factory=dict)
    by_case: dict = field(default_factory=dict)


@dataclass(frozen=True)
class ControlSet:
    """A controls folder: the study folder the controls vary and the controls."""

    source: Path
    cases_folder: Path
    controls: tuple[Control, ...]


def load_controls(folder) -> ControlSet:
    """Read and check a controls folder's ``controls.yaml`` (nothing is run).

    Parameters
    ----------
    folder : str or pathlib.Path
        Folder holding :data:`CONTROLS_FILE`, or the file itself.

    Returns
    -------
    ControlSet

    Raises
    ------
    StudyInputError
        One line per problem, naming the file and key.
    """
    from pipeline.documents import DocumentError, read_yaml

    path = Path(folder)
    if path.is_dir():
        path = path / CONTROLS_FILE
    if not path.is_file():
        raise StudyInputError([f"--controls: {path}: no such file (a controls folder holds "
                               f"{CONTROLS_FILE})"])  # fmt: skip
    try:
        data = read_yaml(path, "controls file")
    except DocumentError as exc:
        raise StudyInputError(exc.problems) from None
    return parse_controls(data, path)


def parse_controls(data, path) -> ControlSet:
    """Check a parsed controls file (:func:`load_controls` reads one).

    Parameters
    ----------
    data : object
        The parsed YAML document.
    path : str or pathlib.Path
        The file it came from (``controls_of`` is relative to its folder).

    Returns
    -------
    ControlSet

    Raises
    ------
    StudyInputError
        One line per problem, naming the file and key.
    """
    import re

    path = Path(path)
    problems: list[str] = []
    if not isinstance(data, dict):
        raise StudyInputError([f"{path}: must be a mapping with controls_of and controls"])
    unknown = sorted(set(data) - {"name", "description", "controls_of", "override", "controls"})
    if unknown:
        problems.append(f"{path}: unknown key(s) {', '.join(unknown)} (allowed: name, "
                        "description, controls_of, override, controls)")  # fmt: skip
    common = data.get("override", {})
    if not isinstance(common, dict):
        problems.append(f"{path}: override: must be a mapping (keys merged into every case)")
        common = {}
    cases_folder = path.parent / str(data.get("controls_of", ""))
    if not isinstance(data.get("controls_of"), str) or not cases_folder.is_dir():
        problems.append(f"{path}: controls_of: must name the study's scenario folder, relative to "
                        "this file")  # fmt: skip
    entries = data.get("controls")
    if not isinstance(entries, list) or not entries:
        problems.append(f"{path}: controls: must be a list of controls")
        entries = []
    controls, names = [], set()
    allowed = {"name", "must_fail", "changes", "override", "by_case"}
    for index, entry in enumerate(entries):
        where = f"{path}: controls[{index}]"
        if not isinstance(entry, dict):
            problems.append(f"{where}: must be a mapping")
            continue
        extra = sorted(set(entry) - allowed)
        if extra:
            problems.append(f"{where}: unknown key(s) {', '.join(extra)} (allowed: "
                            f"{', '.join(sorted(allowed))})")  # fmt: skip
        name = entry.get("name")
        if not isinstance(name, str) or not re.match(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,99}$", name):
            problems.append(f"{where}.name: must be a folder name (letters, digits, . _ -)")
        elif name in names:
            problems.append(f"{where}.name: '{name}' is given twice")
        names.add(name)
        must_fail = entry.get("must_fail")
        if (
            not isinstance(must_fail, list)
            or not must_fail
            or not all(
                isinstance(n, int) and not isinstance(n, bool) and n in CLAIMS for n in must_fail
            )
        ):
            problems.append(f"{where}.must_fail: must list finding numbers 1-7")
            must_fail = []
        for key in ("override", "by_case"):
            if not isinstance(entry.get(key, {}), dict):
                problems.append(f"{where}.{key}: must be a mapping")
        by_case = entry.get("by_case", {})
        if isinstance(by_case, dict) and not all(isinstance(v, dict) for v in by_case.values()):
            problems.append(f"{where}.by_case: every case's keys must be a mapping")
        if not isinstance(entry.get("changes", ""), str):
            problems.append(f"{where}.changes: must be text")
        controls.append(
            Control(
                name=str(name),
                must_fail=tuple(must_fail),
                changes=str(entry.get("changes", "")),
                override=_merge(
                    common,
                    entry.get("override", {}) if isinstance(entry.get("override", {}), dict) else {},
                ),
                by_case=by_case if isinstance(by_case, dict) else {},
            )
        )
    if problems:
        raise StudyInputError(problems)
    return ControlSet(source=path, cases_folder=cases_folder, controls=tuple(controls))


@dataclass(frozen=True)
class ControlOutcome:
    """What a negative control gave.

    Attributes
    ----------
    name, changes : str
        The control and what it changes.
    must_fail : tuple of int
        Findings that had to come out "not reproduced".
    verdicts : dict
        Finding number → verdict of the control's study.
    study_dir : str
        The control's study folder.
    failed_cases : int
        Cases of the control that did not run [-].
    """

    name: str
    changes: str
    must_fail: tuple[int, ...]
    verdicts: dict
    study_dir: str
    failed_cases: int = 0

    @property
    def failed_as_it_must(self) -> bool:
        """Every finding of :attr:`must_fail` came out "not reproduced"."""
        return all(self.verdicts.get(n) == "not reproduced" for n in self.must_fail)

    def to_dict(self) -> dict:
        """Plain dict for JSON."""
        return {
            "name": self.name,
            "changes": self.changes,
            "must_fail": list(self.must_fail),
            "verdicts": {str(k): v for k, v in self.verdicts.items()},
            "failed_as_it_must": self.failed_as_it_must,
            "study_dir": self.study_dir,
            "failed_cases": self.failed_cases,
        }


def control_scenarios(control: Control, cases_folder, override: dict | None = None):
    """The control's scenarios: the study folder's cases with the control's changes merged.

    Parameters
    ----------
    control : Control
    cases_folder : str or pathlib.Path
        The study's scenario folder.
    override : dict, optional
        Keys merged into every case after the control's (e.g. shorter records for a test).

    Returns
    -------
    list of (str, dict)
        File name and scenario mapping, validated.
    """
    from pipeline.scenario import ScenarioError, parse_scenario

    loaded = load_study_folder(cases_folder, control.override)
    unknown = sorted(set(control.by_case) - {data.get("name") for _, data in loaded})
    problems = [f"control {control.name}: by_case: no case named '{n}'" for n in unknown]
    out = []
    for path, data in loaded:
        data = _merge(data, control.by_case.get(data.get("name"), {}))
        if override:
            data = _merge(data, override)
        try:
            out.append((path.name, parse_scenario(data).to_dict()))
        except ScenarioError as exc:
            problems += [f"control {control.name}: {path.name}: {p}" for p in exc.problems]
    if problems:
        raise StudyInputError(problems)
    return out


_VARIANT_HEADER = "# Written by gustpipe: "


def write_variant_scenarios(folder, scenarios, note: str) -> Path:
    """Write derived scenarios (a control's, a seed replicate's) into a folder gustpipe owns.

    Each file starts with a comment line naming what it is; files of an earlier variant that
    carry that header and are no longer wanted are removed, nothing else is touched.

    Parameters
    ----------
    folder : str or pathlib.Path
        Target folder (created).
    scenarios : sequence of (str, dict)
        File name and scenario mapping.
    note : str
        What the scenarios are, for the header line.

    Returns
    -------
    pathlib.Path
        The folder.
    """
    import yaml

    from pipeline.outputs.runfolder import write_file_atomic

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    wanted = {name for name, _ in scenarios}
    header = _VARIANT_HEADER + " ".join(note.split()) + "\n"
    for name, data in scenarios:
        text = header + yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
        write_file_atomic(folder / name, lambda path, text=text: path.write_text(text, "utf-8"))
    for stale in folder.glob("*.yaml"):
        if stale.name not in wanted and stale.read_text(encoding="utf-8").startswith(
            _VARIANT_HEADER
        ):
            stale.unlink()
    return folder


def seed_replicate(folder, replicate: int, override: dict | None = None) -> list[tuple[str, dict]]:
    """The study folder's cases with every seed replaced by seed × 1000 + ``replicate``.

    The same experiment with other, equally fixed draws: what the study's statistical tests run
    over (``benchmarks/tr89_seed_robustness.py``).

    Parameters
    ----------
    folder : str or pathlib.Path
        The study's scenario folder.
    replicate : int
        Replicate number 1 … 999 (0 would be the shipped seeds) [-].
    override : dict, optional
        Keys merged into every case (e.g. outputs off).
    """
    if not (isinstance(replicate, int) and 1 <= replicate <= 999):
        raise ValueError(f"replicate must be a whole number 1-999, got {replicate!r}")
    out = []
    for path, data in load_study_folder(folder, override):
        out.append((path.name, {**data, "seed": int(data["seed"]) * 1000 + replicate}))
    return out


def run_variant_study(
    scenarios,
    study_dir,
    note: str,
    workers: int | None = None,
    progress: Callable[[CaseResult, int, int], None] | None = None,
    fresh: bool = False,
    write: bool = True,
) -> StudyResult:
    """Run derived scenarios (a control's, a seed replicate's) as a study of their own.

    The study folder is opened first (the output-folder rule, its marker), the scenarios are
    written to ``<study_dir>/scenarios/`` (so the study can be rerun by hand) and
    :func:`run_study` runs them into ``study_dir``.

    Parameters
    ----------
    scenarios : sequence of (str, dict)
        File name and scenario mapping (e.g. :func:`control_scenarios`, :func:`seed_replicate`).
    study_dir : str or pathlib.Path
        The study folder.
    note : str
        What the scenarios are (the files' header line).
    workers : int, optional
        Worker processes [-].
    progress : callable, optional
        ``progress(case, done, total)`` after each case.
    fresh : bool, optional
        Fly every case again instead of reusing finished run folders.
    write : bool, optional
        Write the study's report files (the run folders and scenarios are always written).

    Returns
    -------
    StudyResult
    """
    from pipeline.outputs.runfolder import OutputFolderError, open_output_folder

    try:
        study_dir, _ = open_output_folder(study_dir, "study")
    except OutputFolderError as exc:
        raise StudyInputError(list(exc.problems)) from None
    folder = write_variant_scenarios(study_dir / "scenarios", scenarios, note)
    return run_study(
        folder, out_dir=study_dir, workers=workers, progress=progress, fresh=fresh, write=write
    )


def prepare_controls(controls, override: dict | None = None):
    """Check every control of a controls folder and build its scenarios (nothing is run).

    Parameters
    ----------
    controls : str, pathlib.Path or ControlSet
        A controls folder (:func:`load_controls`).
    override : dict, optional
        Keys merged into every case of every control (after the control's own).

    Returns
    -------
    (ControlSet, list of (Control, list of (str, dict)))

    Raises
    ------
    StudyInputError
        One line per problem of any control.
    """
    control_set = controls if isinstance(controls, ControlSet) else load_controls(controls)
    problems: list[str] = []
    prepared = []
    for control in control_set.controls:
        try:
            prepared.append((control, control_scenarios(control, control_set.cases_folder,
                                                        override)))  # fmt: skip
        except StudyInputError as exc:
            problems += exc.problems
    if problems:
        raise StudyInputError(problems)
    return control_set, prepared


def run_controls(
    controls,
    out_dir,
    workers: int | None = None,
    override: dict | None = None,
    progress: Callable[[str, CaseResult, int, int], None] | None = None,
    fresh: bool = False,
    write: bool = True,
) -> tuple[ControlOutcome, ...]:
    """Run every negative control of a controls folder as a study of its own.

    Each control's scenarios are written to ``<out_dir>/<name>/scenarios/`` (so it can be rerun
    by hand) and run by :func:`run_study` into ``<out_dir>/<name>/``.

    Parameters
    ----------
    controls : str, pathlib.Path or ControlSet
        A controls folder (:func:`load_controls`).
    out_dir : str or pathlib.Path
        Folder of the controls' study folders (e.g. ``studies/tr89/controls``).
    workers : int, optional
        Worker processes per control study [-].
    override : dict, optional
        Keys merged into every case of every control (after the control's own).
    progress : callable, optional
        ``progress(control_name, case, done, total)`` after each case.
    fresh : bool, optional
        Fly every case again instead of reusing finished run folders.
    write : bool, optional
        Write each control study's report files.

    Returns
    -------
    tuple of ControlOutcome
    """
    control_set, prepared = prepare_controls(controls, override)  # all checked before any runs
    out_dir = Path(out_dir)
    outcomes = []
    for control, scenarios in prepared:
        study_dir = out_dir / control.name
        result = run_variant_study(
            scenarios,
            study_dir,
            f"negative control '{control.name}' of {control_set.source}: {control.changes}",
            workers=workers,
            progress=None if progress is None else functools.partial(progress, control.name),
            fresh=fresh,
            write=write,
        )
        outcomes.append(
            ControlOutcome(
                name=control.name,
                changes=control.changes,
                must_fail=control.must_fail,
                verdicts={f.number: f.status for f in result.findings},
                study_dir=str(study_dir),
                failed_cases=len(result.failed),
            )
        )
    return tuple(outcomes)
