"""Sweep files: a base scenario, parameter axes and explicit cases, expanded into scenarios.

Private helper of :mod:`pipeline.sweep` (the public names are re-exported there). Everything
here is pure: :func:`plan_sweep` turns already-loaded YAML data into a :class:`SweepPlan`, and
:func:`load_sweep` adds the file reading. Every problem becomes one line of a
:class:`SweepError`, naming the field path in the sweep file (``axes.flight.tas_mps[2]: must be
<= 150``, ``cases[3].flight.altitude_m: ...``, ``base.duration_s: ...``).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from pipeline.documents import DocumentError, path_part, read_yaml, strict_validate
from pipeline.scenario import Scenario, ScenarioError, describe_error, parse_scenario

if TYPE_CHECKING:
    import pandas as pd

#: Characters of the scenario hash appended to the base name to name a case (48 bits: a
#: collision among 10⁵ cases has probability ≈ 2·10⁻⁵, and is reported if it happens).
CASE_HASH_CHARS = 12
#: At most this many problem lines are reported (a bad axis value repeats in every combination).
MAX_PROBLEMS = 40

_NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9._-]{0,99}$"
_MAX_CASES = 1_000_000


class SweepError(DocumentError):
    """A sweep file or option that cannot be used; ``problems`` holds one line per problem."""


# -- the sweep-file model -----------------------------------------------------------------------
class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class RangeAxis(_Model):
    """``{start, stop, num}``: ``num`` evenly spaced values, both ends included."""

    start: float = Field(description="First value [unit of the field].")
    stop: float = Field(description="Last value [unit of the field].")
    num: int = Field(ge=1, le=_MAX_CASES, description="Number of values [-].")

    def values(self) -> list[float]:
        points = np.linspace(self.start, self.stop, self.num)
        # 12 significant digits: 0.1-steps read as 0.3, not 0.30000000000000004
        return [float(f"{value:.12g}") for value in points]


class SeedsAxis(_Model):
    """``{seeds: N}`` for the ``seed`` axis: the seeds 1, 2, …, N."""

    seeds: int = Field(ge=1, le=_MAX_CASES, description="Number of seeds [-].")

    def values(self) -> list[int]:
        return list(range(1, self.seeds + 1))


class SweepFile(_Model):
    """The sweep file as written (see ``docs/sweeps.md``)."""

    name: Annotated[str, Field(pattern=_NAME_PATTERN, description="Sweep folder name.")]
    description: str | None = None
    base: dict[str, Any] | None = Field(None, description="Base scenario mapping.")
    base_file: str | None = Field(None, description="Base scenario YAML, relative to this file.")
    axes: dict[str, Any] = Field(default_factory=dict, description="Dotted path -> values.")
    mode: Literal["grid", "zip"] = "grid"
    cases: list[dict[str, Any]] | None = Field(None, description="Explicit override mappings.")
    frf_frequencies_hz: list[Annotated[float, Field(gt=0.0)]] = Field(
        default_factory=list, description="Frequencies to pick FRF gain/coherency at [Hz]."
    )
    report_columns: list[str] | None = Field(None, description="Index columns to plot.")
    truth_slope: float = Field(-5.0 / 3.0, description="True spectral slope for coverage [-].")

    @model_validator(mode="after")
    def _one_base(self) -> SweepFile:
        if (self.base is None) == (self.base_file is None):
            raise ValueError("base: give exactly one of base (a mapping) or base_file (a path)")
        return self


# -- the expanded plan ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Case:
    """One scenario of a sweep.

    Attributes
    ----------
    index : int
        Position in the sweep's case order [-].
    name : str
        Unique case (and run folder) name: ``<base name>-<12 hex of the hash>``, or the explicit
        ``name`` of a ``cases`` entry when there are no axes.
    scenario_hash : str
        Content hash of the case's resolved scenario (:func:`run_form`): the
        ``scenario_hash`` its run folder's ``summary.json`` records.
    parameters : dict
        Swept values by dotted scenario path (axes and case overrides).
    scenario : Scenario
        The full, validated scenario.
    """

    index: int
    name: str
    scenario_hash: str
    parameters: Mapping[str, Any]
    scenario: Scenario


@dataclass(frozen=True)
class SweepPlan:
    """A validated sweep: its file, base scenario, expanded axes and cases."""

    spec: SweepFile
    base: Scenario
    axes: Mapping[str, tuple]
    cases: tuple[Case, ...]
    source: Path | None = None
    parameter_names: tuple[str, ...] = field(default=())

    def to_pandas(self) -> pd.DataFrame:
        """One row per case: ``case_index``, ``case``, ``scenario_hash`` and the parameters."""
        import pandas as pd  # not needed to read and check a sweep file

        rows = [
            {
                "case_index": case.index,
                "case": case.name,
                "scenario_hash": case.scenario_hash,
                **{name: case.parameters.get(name) for name in self.parameter_names},
            }
            for case in self.cases
        ]
        return pd.DataFrame(rows)


# -- helpers ---------------------------------------------------------------------------------------
def _join_path(prefix: str, loc: Sequence[Any]) -> str:
    path = prefix
    for part in loc:
        if part == "[key]":
            continue
        if isinstance(part, int):
            path += f"[{part}]"
        else:
            path = f"{path}.{path_part(part)}" if path else path_part(part)
    return path or "(sweep)"


def _model_problems(exc: ValidationError, prefix: str) -> list[str]:
    problems = []
    for error in exc.errors():
        message = describe_error(error)
        path = _join_path(prefix, error["loc"])
        named = re.match(r"^([a-z_][a-z0-9_.]*): (.*)$", message)
        if named:  # a model-level check names its own field
            path, message = _join_path(prefix, named.group(1).split(".")), named.group(2)
        if error["type"] == "extra_forbidden" and not prefix:
            message = f"unknown field (allowed: {', '.join(SweepFile.model_fields)})"
        problems.append(f"{path}: {message}")
    return list(dict.fromkeys(problems))


def _scenario_section(annotation: Any) -> type[BaseModel] | None:
    candidates = [annotation, *getattr(annotation, "__args__", ())]
    return next((c for c in candidates if isinstance(c, type) and issubclass(c, BaseModel)), None)


def check_scenario_path(path: str) -> str | None:
    """Why a dotted path is not a scenario field (None if it is one).

    Parameters
    ----------
    path : str
        Dotted scenario path, e.g. ``"flight.tas_mps"`` [-].
    """
    model: type[BaseModel] | None = Scenario
    parts = path.split(".")
    for depth, part in enumerate(parts):
        if model is None:
            return f"'{'.'.join(parts[:depth])}' is a value, not a section"
        if part not in model.model_fields:
            return f"unknown scenario field '{part}' (allowed: {', '.join(model.model_fields)})"
        model = _scenario_section(model.model_fields[part].annotation)
    return None


def _flatten_overrides(overrides: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested and dotted override keys as one mapping of dotted leaf paths to values."""
    flat: dict[str, Any] = {}
    for key, value in overrides.items():
        path = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, Mapping) and value:
            flat.update(_flatten_overrides(value, path))
        else:
            flat[path] = value
    return flat


def _set_path(data: dict, path: str, value: Any) -> None:
    """Set a dotted path, creating sections that are missing or null (a deep merge)."""
    parts = path.split(".")
    node = data
    for part in parts[:-1]:
        if not isinstance(node.get(part), dict):
            node[part] = {}
        node = node[part]
    node[parts[-1]] = copy.deepcopy(value)


def _axis_values(path: str, raw: Any) -> tuple[list, list[str]]:
    """The values of one axis, or the problems with it."""
    where = f"axes.{path}"
    if isinstance(raw, list):
        if not raw:
            return [], [f"{where}: must list at least one value"]
        return raw, []
    if isinstance(raw, Mapping):
        model: type[RangeAxis] | type[SeedsAxis] = SeedsAxis if "seeds" in raw else RangeAxis
        if model is SeedsAxis and path != "seed":
            return [], [f"{where}: {{seeds: N}} is only for the seed axis"]
        try:
            return strict_validate(model, dict(raw)).values(), []
        except ValidationError as exc:
            return [], _model_problems(exc, where)
        except DocumentError as exc:
            return [], [p.replace("(document)", where, 1) for p in exc.problems]
    return [], [f"{where}: must be a list of values, {{start, stop, num}} or (seed) {{seeds: N}}"]


def expand_axes(axes: Mapping[str, Sequence], mode: str = "grid") -> list[dict[str, int]]:
    """The combinations of axis values, as indices into each axis.

    Parameters
    ----------
    axes : mapping of str to sequence
        Values of each axis, in file order [-].
    mode : str
        ``"grid"`` (every combination, the last axis varying fastest) or ``"zip"`` (the i-th
        value of every axis together; all axes must have the same length) [-].

    Returns
    -------
    list of dict
        One ``{axis: value index}`` per combination; a single empty mapping without axes.
    """
    if mode not in ("grid", "zip"):
        raise ValueError(f"mode must be 'grid' or 'zip', got {mode!r}")
    names = list(axes)
    if mode == "zip":
        lengths = {len(values) for values in axes.values()}
        if len(lengths) > 1:
            raise ValueError("axes: mode zip needs axes of equal length")
        count = lengths.pop() if lengths else 1
        return [dict.fromkeys(names, i) for i in range(count)]
    ranges = [range(len(axes[name])) for name in names]
    return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*ranges)]


def _attribute(problem: str, sources: Mapping[str, str]) -> str:
    """Name a scenario problem after the sweep field (axis value, case entry) that caused it."""
    match = re.match(r"^(\S+): (.*)$", problem)
    path, message = (match.group(1), match.group(2)) if match else ("(scenario)", problem)
    for source_path, label in sources.items():
        if path == source_path or path.startswith(source_path + "."):
            inner = path[len(source_path) :]
            return f"{label}{inner}: {message}"
        if source_path.startswith(path + "."):
            return f"{label}: {path}: {message}"
    combination = ", ".join(sources.values()) or "base"
    return f"{path}: {message} (with {combination})"


def run_form(scenario: Scenario) -> Scenario:
    """The scenario as a run records it: every implicit value written out.

    :func:`pipeline.experiments.gust.run_scenario` runs (and hashes into ``summary.json``) the resolved
    scenario, so case hashes and duplicate checks use the same form.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario.
    """
    resolve = getattr(scenario, "resolved", None)
    return resolve() if callable(resolve) else scenario


def _short_hash(data: Mapping[str, Any]) -> str:
    canonical = json.dumps(data, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()[:CASE_HASH_CHARS]


def _cap(problems: list[str]) -> list[str]:
    problems = list(dict.fromkeys(problems))
    if len(problems) > MAX_PROBLEMS:
        extra = len(problems) - MAX_PROBLEMS
        problems = [*problems[:MAX_PROBLEMS], f"(sweep): {extra} more problems not shown"]
    return problems


# -- planning --------------------------------------------------------------------------------------
def _load_base_file(spec: SweepFile, base_dir: Path) -> tuple[Path, dict]:
    path = Path(spec.base_file)
    path = path if path.is_absolute() else base_dir / path
    if not path.is_file():
        raise SweepError([f"base_file: {path}: no such file"])
    try:
        data = read_yaml(path, "scenario file")
    except DocumentError as exc:
        raise SweepError([f"base_file: {p}" for p in exc.problems]) from None
    if not isinstance(data, dict):
        raise SweepError([f"base_file: {path}: must hold a scenario mapping"])
    return path, data


def plan_sweep(data: Any, base_dir: str | Path = ".") -> SweepPlan:
    """Validate sweep-file data and expand it into cases.

    Cases are the ``cases`` entries (or the base alone) times the axis combinations, in that
    order: ``len(cases) × Π len(axis)`` in grid mode. Each case is the base scenario with the
    case's overrides, then the axis values, merged in (dotted paths; a ``null`` removes a
    section), validated as a full :class:`~pipeline.scenario.Scenario`.

    Parameters
    ----------
    data : mapping
        The loaded sweep YAML.
    base_dir : str or pathlib.Path
        Folder that ``base_file`` is relative to (the sweep file's folder).

    Returns
    -------
    SweepPlan
        Validated spec, base scenario, axis values and cases.

    Raises
    ------
    SweepError
        One line per problem, each naming the field path in the sweep file.
    """
    if not isinstance(data, Mapping):
        raise SweepError(
            [f"(sweep): must be a mapping of keys to values, got {type(data).__name__}"]
        )
    try:
        spec = strict_validate(SweepFile, dict(data))
    except ValidationError as exc:
        raise SweepError(_cap(_model_problems(exc, ""))) from None
    except DocumentError as exc:
        raise SweepError(_cap([p.replace("(document)", "(sweep)") for p in exc.problems])) from None

    if spec.base_file is not None:
        base_path, base_data = _load_base_file(spec, Path(base_dir))
    else:
        base_path, base_data = None, spec.base
    # a relative aircraft_path is relative to the file that holds it
    scenario_dir = base_path.parent if base_path is not None else Path(base_dir)
    try:
        base = parse_scenario(base_data, base_dir=scenario_dir)
    except ScenarioError as exc:
        if base_path is not None:
            lines = [f"base_file: {base_path}: {p}" for p in exc.problems]
        else:
            lines = [f"base: {p}" if p.startswith("(") else f"base.{p}" for p in exc.problems]
        raise SweepError(_cap(lines)) from None

    problems: list[str] = []
    axes: dict[str, tuple] = {}
    for path, raw in spec.axes.items():
        if path == "name":
            problems.append("axes.name: case names are generated; give names in cases entries")
            continue
        reason = check_scenario_path(path)
        if reason:
            problems.append(f"axes.{path}: {reason}")
            continue
        values, axis_problems = _axis_values(path, raw)
        problems += axis_problems
        axes[path] = tuple(values)
    entries = [_flatten_overrides(entry) for entry in (spec.cases or [{}])]
    for i, entry in enumerate(entries):
        for path in entry:
            reason = check_scenario_path(path)
            if reason:
                problems.append(f"cases[{i}].{path}: {reason}")
            elif path in axes:
                problems.append(f"cases[{i}].{path}: also an axis; set it in one place")
    if spec.mode == "zip" and len({len(v) for v in axes.values()}) > 1:
        lengths = ", ".join(f"{k}: {len(v)}" for k, v in axes.items())
        problems.append(f"axes: mode zip needs axes of equal length ({lengths})")
    if problems:
        raise SweepError(_cap(problems))

    combos = expand_axes(axes, spec.mode)
    if len(entries) * len(combos) > _MAX_CASES:
        raise SweepError([f"axes: {len(entries) * len(combos)} cases, more than {_MAX_CASES}"])

    base_dict = base.to_dict()
    # the cases share a handful of models: each one's files are read once per plan
    checked_aircraft = {(base.aircraft, base.aircraft_path)}
    cases: list[Case] = []
    seen: dict[str, str] = {}
    names: dict[str, str] = {}
    parameter_names: dict[str, None] = {}
    for i, entry in enumerate(entries):
        explicit_name = entry.get("name")
        for combo in combos:
            scenario_data = copy.deepcopy(base_dict)
            sources: dict[str, str] = {}
            parameters: dict[str, Any] = {}
            for path, value in entry.items():
                _set_path(scenario_data, path, value)
                if spec.cases is not None:
                    sources[path] = f"cases[{i}].{path}"
                if path != "name":
                    parameters[path] = value
            for path, j in combo.items():
                _set_path(scenario_data, path, axes[path][j])
                sources[path] = f"axes.{path}[{j}]"
                parameters[path] = axes[path][j]
            label = ", ".join(dict.fromkeys(sources.values())) or "base"
            try:
                scenario = parse_scenario(
                    scenario_data, base_dir=base_dir, checked_aircraft=checked_aircraft
                )
            except ScenarioError as exc:
                problems += [_attribute(p, sources) for p in exc.problems]
                continue
            resolved = scenario.to_dict()
            key = _short_hash(run_form(scenario).to_dict())
            if key in seen:
                problems.append(f"{label}: same scenario as {seen[key]} (duplicate values?)")
                continue
            seen[key] = label
            if explicit_name is not None and not combos[0]:
                name = scenario.name
            else:
                prefix = scenario.name[: 99 - CASE_HASH_CHARS]
                name = f"{prefix}-{key}"
            if name in names:
                problems.append(f"{label}: case name {name!r} already used by {names[name]}")
                continue
            names[name] = label
            scenario = parse_scenario({**resolved, "name": name}, checked_aircraft=checked_aircraft)
            parameter_names.update(dict.fromkeys(parameters))
            cases.append(
                Case(
                    index=len(cases),
                    name=name,
                    scenario_hash=run_form(scenario).content_hash(),
                    parameters=parameters,
                    scenario=scenario,
                )
            )
    if problems:
        raise SweepError(_cap(problems))
    return SweepPlan(
        spec=spec,
        base=base,
        axes=axes,
        cases=tuple(cases),
        parameter_names=tuple(parameter_names),
    )


def load_sweep(path: str | Path) -> SweepPlan:
    """Read, validate and expand a sweep YAML file.

    Parameters
    ----------
    path : str or pathlib.Path
        Sweep file; ``base_file`` inside it is relative to its folder.

    Returns
    -------
    SweepPlan
        The validated sweep with its cases.

    Raises
    ------
    SweepError
        One line per problem (file, YAML or field), each naming the file or field path.
    """
    path = Path(path)
    try:
        data = read_yaml(path, "sweep file")
    except DocumentError as exc:
        raise SweepError(exc.problems) from None
    plan = plan_sweep(data, base_dir=path.parent)
    return SweepPlan(
        spec=plan.spec,
        base=plan.base,
        axes=plan.axes,
        cases=plan.cases,
        source=path,
        parameter_names=plan.parameter_names,
    )
