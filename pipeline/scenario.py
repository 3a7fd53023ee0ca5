"""Scenario files: the validated, defaults-resolved description of one run.

The contract (keys, units, defaults) is documented in ``docs/scenario.md`` and mirrored by the
pydantic models below; unknown keys are rejected everywhere. :func:`load_scenario` turns any
problem with a file (missing, a directory, empty, bad YAML, wrong types, out-of-range values,
unknown aircraft) into a :class:`ScenarioError` whose ``problems`` are one line each, naming the
field path, e.g. ``flight.tas_mps: must be >= 30``.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

import pipeline.data as package_data
from pipeline.documents import DocumentError, as_written, path_part, read_yaml, strict_validate
from pipeline.flight import check_model_files, jsbsim_root, project_aircraft, shipped_aircraft
from pipeline.instruments import EFFECT_FIELDS, InstrumentsConfig


class ScenarioError(DocumentError):
    """A scenario that cannot be used; ``problems`` holds one line per problem."""


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ScenarioDocument:
    """What every scenario kind (gust, engine) does as a file: dict, YAML and content hash."""

    def to_dict(self) -> dict[str, Any]:
        """Every field, defaults filled in, as plain YAML/JSON types."""
        return self.model_dump(mode="json")

    def to_yaml(self) -> str:
        """The scenario as YAML (what the run folder's ``scenario.yaml`` holds)."""
        return yaml.safe_dump(self.to_dict(), sort_keys=False, allow_unicode=True)

    def content_hash(self) -> str:
        """SHA-256 of the scenario's canonical JSON: equal hashes, equal runs."""
        canonical = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(canonical.encode()).hexdigest()

    def aircraft_root(self) -> Path:
        """The folder holding the scenario's model: ``aircraft_path``, else the project's."""
        if self.aircraft_path is not None:
            return Path(self.aircraft_path)
        return package_data.aircraft_root()


#: Description of ``aircraft_path``, the same in every scenario kind.
AIRCRAFT_PATH_DESCRIPTION = (
    "Folder of JSBSim model folders (NAME/NAME.xml) holding `aircraft`; relative to the scenario "
    "file. Default: the project's models, shipped with the package."
)


def check_aircraft(aircraft: str, aircraft_path: str | None, jsbsim_models: bool = False) -> None:
    """Check that a scenario's model exists with every engine and thruster file it names.

    Parameters
    ----------
    aircraft : str
        Model name (its folder and XML file name).
    aircraft_path : str or None
        Folder of model folders; None: the project's (:func:`pipeline.data.aircraft_root`).
    jsbsim_models : bool, optional
        Also accept the models shipped in JSBSim's data folder (after ``aircraft_path``).

    Raises
    ------
    ValueError
        One line naming the field and the file looked for and where.
    """
    root = Path(aircraft_path) if aircraft_path is not None else package_data.aircraft_root()
    if aircraft_path is not None and not root.is_dir():
        raise ValueError(f"aircraft_path: {root}: no such folder")
    if aircraft in project_aircraft(root):
        check_model_files(root / aircraft)
        return
    if jsbsim_models and aircraft in shipped_aircraft():
        check_model_files(jsbsim_root() / "aircraft" / aircraft)
        return
    allowed = ", ".join(project_aircraft(root)) or f"no model in {root}"
    if jsbsim_models:
        allowed += ", or a model shipped with JSBSim, e.g. T38"
    raise ValueError(
        f"aircraft: unknown aircraft '{aircraft}' (allowed: {allowed}; "
        f"looked for {root / aircraft / (aircraft + '.xml')})"
    )


def anchor_paths(data: Any, base_dir: str | Path | None) -> Any:
    """Scenario data with a relative ``aircraft_path`` made absolute against ``base_dir``.

    Parameters
    ----------
    data : object
        Loaded scenario data (returned unchanged unless it is a mapping with a relative
        ``aircraft_path``; the input is never modified).
    base_dir : str or pathlib.Path or None
        The scenario file's folder; None: the working directory.
    """
    if not (isinstance(data, dict) and isinstance(data.get("aircraft_path"), str)):
        return data
    path = Path(data["aircraft_path"]).expanduser()
    if path.is_absolute():
        return data
    anchored = os.path.abspath(Path(base_dir if base_dir is not None else Path.cwd()) / path)
    return {**data, "aircraft_path": anchored}


class FlightConfig(_Section):
    """Trimmed straight-and-level flight condition."""

    altitude_m: float = Field(580.0, ge=0.0, le=6000.0, description="Altitude above sea level [m].")
    tas_mps: float = Field(75.0, ge=30.0, le=150.0, description="True airspeed [m/s].")
    engine_rpm: float = Field(
        2750.0, ge=1500.0, le=3400.0, description="Engine speed held by the governors [rpm]."
    )
    ground_elevation_m: float = Field(
        0.0,
        ge=-500.0,
        le=5000.0,
        description="Terrain elevation under the track [m]; height above ground drives the MIL laws.",
    )

    @model_validator(mode="after")
    def _above_ground(self) -> FlightConfig:
        if self.altitude_m - self.ground_elevation_m < 10.0:
            raise ValueError("altitude_m: must be at least 10 m above ground_elevation_m")
        return self


class PatchyConfig(_Section):
    """Patchy turbulence: Gaussian patches whose σ is itself random (see docs/atmosphere.md)."""

    patch_length_m: float = Field(
        2000.0,
        gt=0.0,
        le=1.0e6,
        description="Length of every patch along the track (patch boundaries at a random phase) [m].",
    )
    sigma_log_spread: float = Field(
        0.5, ge=0.0, le=2.0, description="Standard deviation of ln σ between patches [-]."
    )


class TurbulenceConfig(_Section):
    """Continuous frozen turbulence along the flight path."""

    model: Literal["von_karman", "dryden", "power_law", "none"] = "von_karman"
    sigma_w_mps: float | None = Field(
        None, gt=0.0, le=10.0, description="Vertical gust rms [m/s]; omit for the MIL law."
    )
    scale_length_m: float | None = Field(
        None, gt=0.0, le=10000.0, description="Scale length L_w [m]; omit for the MIL law."
    )
    intensity: Literal["light", "moderate", "severe"] = Field(
        "moderate", description="MIL-HDBK-1797 intensity used when sigma_w_mps is omitted."
    )
    slope: float = Field(
        -5.0 / 3.0, ge=-3.0, le=-1.0, description="Spectral slope of the power_law model [-]."
    )
    spanwise_strips: int = Field(
        1, ge=1, le=32, description="Spanwise wing strips of a 2-D field (1: a 1-D field)."
    )
    patchy: PatchyConfig | None = None


class DiscreteGustConfig(_Section):
    """A 1 − cos gust (CS-25.341 shape) defined in distance along the path."""

    shape: Literal["one_minus_cosine"] = "one_minus_cosine"
    gradient_m: float = Field(30.0, ge=1.0, le=1000.0, description="Gust gradient H [m].")
    amplitude_mps: float = Field(
        3.0, ge=-30.0, le=30.0, description="Peak gust velocity, positive up [m/s]."
    )
    start_s: float = Field(
        2.0, ge=0.0, description="Time the wing's AC enters the gust, from the record start [s]."
    )


class AtmosphereConfig(_Section):
    turbulence: TurbulenceConfig | None = None
    discrete_gust: DiscreteGustConfig | None = None


class AirframeConfig(_Section):
    """Airframe-fidelity elements beyond rigid, quasi-steady JSBSim (docs/airframe.md).

    Spanwise gust structure is switched on by ``atmosphere.turbulence.spanwise_strips`` > 1.
    """

    penetration: bool = Field(
        False, description="Tail sees its own gust l_t/V after the wing; α̇ terms see the gust rate."
    )
    unsteady_lift: bool = Field(False, description="Küssner/Sears lag of the wing's gust lift.")
    bending_mode: bool = Field(
        False, description="Wing first bending mode adds to the CG acceleration."
    )
    bending_frequency_hz: float = Field(
        6.5, ge=1.0, le=30.0, description="Natural frequency of the wing first bending mode [Hz]."
    )
    bending_damping_ratio: float | Literal["auto"] = Field(
        "auto",
        description=(
            "Total in-flight damping ratio of the bending mode [-], 0.001-0.5; 'auto': derived at "
            "the flight condition, structural + the model's aerodynamic damping (docs/airframe.md)."
        ),
    )
    bending_structural_damping_ratio: float = Field(
        # pipeline.airframe.STRUCTURAL_DAMPING_RATIO, written out so that validating a scenario
        # does not import the airframe's numerics (tests/test_light_imports.py checks they agree)
        0.005,
        ge=0.0,
        le=0.2,
        description="Structural part of an 'auto' bending damping (Fearnow, NACA 1952) [-].",
    )

    @field_validator("bending_damping_ratio")
    @classmethod
    def _damping_range(cls, value):
        if value != "auto" and not 0.001 <= value <= 0.5:
            raise ValueError("must be 'auto' or a number within 0.001 … 0.5")
        return value


class SpectralConfig(_Section):
    lags: int = Field(100, ge=4, le=20000, description="Maximum lag h of the correlations [-].")
    window: Literal["W1", "W2", "W3", "TR238"] = "W2"
    confidence: float = Field(0.95, gt=0.5, lt=1.0, description="Confidence level δ [-].")
    shift: int | Literal["auto"] = Field("auto", description="Lag shift k [samples] or 'auto'.")
    prewhiten: Literal["auto", "ar", "difference", "none"] = Field(
        "auto",
        description="Prewhitening: 'auto' (an AR filter where a channel's in-band range > 10²), "
        "'ar' (always), 'difference' (first differences) or 'none'.",
    )
    figure_band_hz: tuple[float, float] | None = Field(
        None, description="Frequency range of Fig. 5 [Hz]; None: the analysis band slope_band_hz."
    )

    @field_validator("figure_band_hz")
    @classmethod
    def _figure_band(cls, band: tuple[float, float] | None) -> tuple[float, float] | None:
        if band is not None and not 0.0 < band[0] < band[1]:
            raise ValueError("must be [low, high] with 0 < low < high")
        return band


class CountingConfig(_Section):
    level_width_mps: float = Field(0.5, gt=0.0, le=10.0, description="Level width Δw [m/s].")
    deadband_mps: float = Field(0.0, ge=0.0, le=10.0, description="Dead band D [m/s].")
    deadband_position: Literal["centred", "above", "below"] = Field(
        "centred", description="Where the slicer pair lies relative to each level."
    )
    n_levels: int = Field(11, ge=3, le=41, description="Number of levels (odd) [-].")

    @field_validator("n_levels")
    @classmethod
    def _odd(cls, value: int) -> int:
        if value % 2 == 0:
            raise ValueError("must be odd (a centre level at zero)")
        return value


class ErrorBudgetConfig(_Section):
    enabled: bool = Field(True, description="Compare the reconstructed gust with the truth.")
    effects: bool | None = Field(
        None,
        description="Also switch every instrument effect on/off alone (None: for records <= 120 s).",
    )


class AnalysisConfig(_Section):
    reconstruction: Literal["eq1", "full"] = Field(
        "eq1", description="TR-89 eq. (1) as printed, or the improved nonlinear variant."
    )
    reconstruction_correction: Literal["auto", "none", "invert_linear"] = Field(
        "auto",
        description="Remove the chain's known linear distortion (sensor dynamics, low-pass phase, "
        "channel delays) from every channel before the reconstruction and the analysis: "
        "'invert_linear'; 'none'; 'auto': none for eq1, invert_linear for full.",
    )
    vane_to_wing_m: float | None = Field(
        None,
        ge=0.0,
        le=50.0,
        description="Vane to wing-AC distance l' for the phase correction [m]; None: the model's stations.",
    )
    spectral: SpectralConfig = SpectralConfig()
    slope_band_hz: tuple[float, float] = Field(
        (0.5, 10.0), description="Band of the spectral-slope fit [Hz]."
    )
    slope_method: Literal["whittle", "loglog"] = "whittle"
    counting: CountingConfig = CountingConfig()
    error_budget: ErrorBudgetConfig = ErrorBudgetConfig()

    @field_validator("slope_band_hz")
    @classmethod
    def _band(cls, band: tuple[float, float]) -> tuple[float, float]:
        if not 0.0 < band[0] < band[1]:
            raise ValueError("must be [low, high] with 0 < low < high")
        return band


class OutputsConfig(_Section):
    figures: bool = True
    recording: bool = True


_NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9._-]{0,99}$"


class Scenario(ScenarioDocument, _Section):
    """One run of the pipeline: see ``docs/scenario.md`` for every key."""

    experiment: Literal["gust"] = Field(
        "gust",
        description="Scenario kind; engine scenarios (experiment: engine) are pipeline.experiments.engine's.",
    )
    name: Annotated[str, Field(pattern=_NAME_PATTERN, description="Run folder name.")]
    aircraft: str = Field("queenair_b65", description="JSBSim model: a folder of aircraft_path.")
    aircraft_path: str | None = Field(None, description=AIRCRAFT_PATH_DESCRIPTION)
    flight: FlightConfig = FlightConfig()
    duration_s: float = Field(
        15.0, gt=0.0, le=7200.0, description="Length of the analysed record, after settling [s]."
    )
    settle_s: float = Field(
        5.0, ge=0.0, le=600.0, description="Flight before the record starts, in the same air [s]."
    )
    sample_rate_hz: float = Field(100.0, ge=20.0, le=2000.0, description="Recorder rate [Hz].")
    sim_rate_hz: float = Field(
        200.0, ge=100.0, le=2000.0, description="JSBSim step rate, a multiple of the recorder [Hz]."
    )
    seed: int = Field(1, ge=0, le=2**63 - 1, description="Seed of every random draw.")
    atmosphere: AtmosphereConfig = AtmosphereConfig()
    airframe: AirframeConfig = AirframeConfig()
    instruments: InstrumentsConfig = InstrumentsConfig()
    analysis: AnalysisConfig = AnalysisConfig()
    outputs: OutputsConfig = OutputsConfig()

    @model_validator(mode="after")
    def _known_aircraft(self, info: ValidationInfo) -> Scenario:
        checked = (info.context or {}).get("checked_aircraft")
        model = (self.aircraft, self.aircraft_path)
        if checked is None or model not in checked:
            check_aircraft(*model)
            if checked is not None:
                checked.add(model)
        return self

    @model_validator(mode="after")
    def _rates(self) -> Scenario:
        ratio = self.sim_rate_hz / self.sample_rate_hz
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(
                f"sim_rate_hz: must be an integer multiple of sample_rate_hz ({self.sample_rate_hz:g})"
            )
        n_record = int(round(self.duration_s * self.sample_rate_hz))
        max_lags = n_record // 2 - 2
        lags = self.analysis.spectral.lags
        if lags > max_lags:
            # M/2 - 2 >= h: the shortest record for these lags, rounded up to a sample
            shortest_s = math.ceil(2 * (lags + 2)) / self.sample_rate_hz
            fewer = (
                f", or analysis.spectral.lags <= {max_lags}"
                if max_lags >= SpectralConfig.model_fields["lags"].metadata[0].ge
                else ""
            )
            raise ValueError(
                f"duration_s: a {self.duration_s:g} s record at {self.sample_rate_hz:g} Hz is too "
                f"short for analysis.spectral.lags = {lags} (lags <= samples/2 - 2): set "
                f"duration_s >= {shortest_s:g} s{fewer}; Appendix A note 3 wants samples >= 5 x lags"
            )
        nyquist = self.sample_rate_hz / 2.0
        if self.analysis.slope_band_hz[1] > nyquist:
            raise ValueError(
                f"analysis.slope_band_hz: upper edge must be <= Nyquist {nyquist:g} Hz"
            )
        figure_band = self.analysis.spectral.figure_band_hz
        if figure_band is not None and figure_band[0] >= nyquist:
            raise ValueError(
                f"analysis.spectral.figure_band_hz: lower edge must be < Nyquist {nyquist:g} Hz"
            )
        return self

    # -- derived ------------------------------------------------------------------------------
    def resolved(self) -> Scenario:
        """The same run with every implicit value written out.

        Instrument values taken from the preset become explicit fields (the ``enable`` and
        ``disable`` lists are kept, since an effect switched off has no value to write); an
        omitted turbulence σ_w or L_w takes the MIL-F-8785C law at the height above ground
        (``flight.altitude_m − flight.ground_elevation_m``; von Kármán's law for the power law's
        outer scale). Resolving twice changes nothing.
        """
        spec = self.instruments.resolve()
        switched_off = {f for effect in self.instruments.disable for f in EFFECT_FIELDS[effect]}
        explicit = {
            k: v for k, v in spec.to_dict().items() if v is not None and k not in switched_off
        }
        instruments = InstrumentsConfig(
            preset=self.instruments.preset,
            enable=self.instruments.enable,
            disable=self.instruments.disable,
            **explicit,
        )
        update = {"instruments": instruments}
        if self.analysis.reconstruction_correction == "auto":
            correction = "invert_linear" if self.analysis.reconstruction == "full" else "none"
            update["analysis"] = self.analysis.model_copy(
                update={"reconstruction_correction": correction}
            )
        turbulence = self.atmosphere.turbulence
        if turbulence is not None and turbulence.model != "none":
            from pipeline import atmosphere  # the MIL laws; not needed to validate a file

            height_agl_m = self.flight.altitude_m - self.flight.ground_elevation_m
            law_model = "dryden" if turbulence.model == "dryden" else "von_karman"
            filled = {}
            if turbulence.sigma_w_mps is None:
                filled["sigma_w_mps"] = round(
                    float(atmosphere.mil_sigma_mps(height_agl_m, turbulence.intensity, "w")), 6
                )
            if turbulence.scale_length_m is None:
                filled["scale_length_m"] = round(
                    float(atmosphere.mil_scale_length_m(height_agl_m, "w", law_model)), 3
                )
            if filled:
                update["atmosphere"] = self.atmosphere.model_copy(
                    update={"turbulence": turbulence.model_copy(update=filled)}
                )
        return self.model_copy(update=update)


# -- error messages ---------------------------------------------------------------------------
def _model_at(model: type[BaseModel], loc: tuple) -> type[BaseModel] | None:
    """The pydantic model class found by walking ``loc`` from ``model`` (None if not a model)."""
    current: Any = model
    for part in loc:
        fields = getattr(current, "model_fields", None)
        if fields is None or part not in fields:
            return None
        annotation = fields[part].annotation
        candidates = [annotation, *getattr(annotation, "__args__", ())]
        current = next(
            (c for c in candidates if isinstance(c, type) and issubclass(c, BaseModel)), None
        )
        if current is None:
            return None
    return current


def _number(value: Any) -> str:
    return f"{value:g}" if isinstance(value, int | float) else str(value)


def _shown(error: dict) -> str:
    return as_written(error.get("input"))


def describe_error(error: dict) -> str:
    """A pydantic error's message in the project's words (``must be >= 30``, ``unknown field``).

    Parameters
    ----------
    error : dict
        One entry of ``pydantic.ValidationError.errors()``.
    """
    kind = error["type"]
    ctx = error.get("ctx", {})
    if kind == "greater_than":
        return f"must be > {_number(ctx['gt'])}"
    if kind == "greater_than_equal":
        return f"must be >= {_number(ctx['ge'])}"
    if kind == "less_than":
        return f"must be < {_number(ctx['lt'])}"
    if kind == "less_than_equal":
        return f"must be <= {_number(ctx['le'])}"
    if kind == "literal_error":
        return f"must be one of {ctx['expected']}"
    if kind == "missing":
        return "required field is missing"
    if kind == "finite_number":
        return "must be a finite number"
    if kind in ("float_parsing", "float_type", "int_parsing", "int_type", "int_from_float"):
        return f"must be a {'whole ' if kind.startswith('int') else ''}number, got {_shown(error)}"
    if kind in ("bool_parsing", "bool_type"):
        return f"must be true or false, got {_shown(error)}"
    if kind in ("string_type",):
        return f"must be a string, got {_shown(error)}"
    if kind == "string_pattern_mismatch":
        return "must be 1-100 letters, digits, '.', '_' or '-', starting with a letter or digit"
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return "must be a mapping of keys to values"
    if kind in ("tuple_type", "list_type", "too_short", "too_long"):
        return "must be a list of the right length"
    if kind == "value_error":
        return str(ctx.get("error", error["msg"])).removeprefix("Value error, ")
    return error["msg"]


_FIELD_PREFIX = re.compile(r"^([a-z_][a-z0-9_.]*): (.*)$")


def validation_problems(exc: ValidationError, model: type[BaseModel]) -> list[str]:
    """One line per problem of a pydantic validation error, each naming the field path.

    Parameters
    ----------
    exc : pydantic.ValidationError
        The error raised by ``model.model_validate``.
    model : type of pydantic.BaseModel
        The root model validated (for the allowed keys of an unknown field).
    """
    by_path: dict[str, list[str]] = {}
    for error in exc.errors():
        # union members ("int", "literal['auto']") appear in loc; they are not field names
        loc = [
            p
            for p in error["loc"]
            if not (isinstance(p, str) and ("[" in p or p in ("int", "float", "str")))
        ]
        message = describe_error(error)
        if error["type"] == "extra_forbidden":
            parent = _model_at(model, tuple(loc[:-1]))
            allowed = (
                ", ".join(parent.model_fields) if parent is not None else "see docs/scenario.md"
            )
            message = f"unknown field (allowed: {allowed})"
        named = _FIELD_PREFIX.match(message) if error["type"] == "value_error" else None
        if named:  # a model-level check names the field it is about
            loc = [*loc, *named.group(1).split(".")]
            message = named.group(2)
        path = ".".join(path_part(p) for p in loc) or "(scenario)"
        by_path.setdefault(path, []).append(message)
    # a union field fails once per member: one line, its alternatives joined
    return [
        f"{path}: {' or '.join(dict.fromkeys(messages))}"
        for path, messages in sorted(by_path.items())
    ]


def require_mapping(data: Any) -> dict:
    """The loaded YAML document if it is a mapping; else a one-line :class:`ScenarioError`.

    Parameters
    ----------
    data : object
        The parsed YAML document.
    """
    if data is None:
        raise ScenarioError(["(scenario): file is empty"])
    if not isinstance(data, dict):
        raise ScenarioError(
            [f"(scenario): must be a mapping of keys to values, got {type(data).__name__}"]
        )
    return data


def validate_document(
    model: type[BaseModel],
    data: Any,
    base_dir: str | Path | None = None,
    context: dict | None = None,
):
    """Validate a scenario document of any kind strictly; one :class:`ScenarioError` line per problem.

    Strict as in :func:`pipeline.documents.strict_validate`: a boolean is not a number, NaN
    and infinities are refused.

    Parameters
    ----------
    model : type of pydantic.BaseModel
        The kind's model (:class:`Scenario`, the engine scenario, ...).
    data : object
        The parsed YAML document (a mapping for a valid scenario).
    base_dir : str or pathlib.Path, optional
        Folder a relative ``aircraft_path`` is relative to (:func:`anchor_paths`).
    context : dict, optional
        Validation context for the model's validators (see :func:`parse_scenario`) [-].
    """
    try:
        return strict_validate(model, anchor_paths(require_mapping(data), base_dir), context)
    except ValidationError as exc:
        raise ScenarioError(validation_problems(exc, model)) from None
    except DocumentError as exc:
        raise ScenarioError([p.replace("(document)", "(scenario)") for p in exc.problems]) from None


def parse_scenario(
    data: Any, base_dir: str | Path | None = None, *, checked_aircraft: set | None = None
) -> Scenario:
    """Validate already-loaded YAML data; raise :class:`ScenarioError` with one line per problem.

    Parameters
    ----------
    data : object
        The parsed YAML document (a mapping for a valid scenario).
    base_dir : str or pathlib.Path, optional
        Folder a relative ``aircraft_path`` is relative to (the scenario file's); default the
        working directory. The scenario holds the absolute path.
    checked_aircraft : set, optional
        The caller's record of ``(aircraft, aircraft_path)`` pairs whose model files were
        checked already (a sweep validating hundreds of cases of one model): those are not read
        again, a new pair is checked and added. None: always check [-].
    """
    context = None if checked_aircraft is None else {"checked_aircraft": checked_aircraft}
    return validate_document(Scenario, data, base_dir, context)


def read_scenario_data(path: str | Path) -> Any:
    """Read a scenario file's YAML under the reader's limits, without validating its content.

    See :mod:`pipeline.documents` for the limits (1 MiB, aliases capped, no duplicate keys).

    Parameters
    ----------
    path : str or pathlib.Path
        Scenario file.

    Returns
    -------
    object
        The parsed document (a mapping for any valid scenario).

    Raises
    ------
    ScenarioError
        Missing file, a directory, unreadable, too large or empty file, bad YAML, a duplicate
        key, an alias bomb (one line, naming the file).
    """
    try:
        return read_yaml(path, "scenario file")
    except DocumentError as exc:
        raise ScenarioError(exc.problems) from None


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a gust scenario YAML file.

    Parameters
    ----------
    path : str or pathlib.Path
        Scenario file.

    Returns
    -------
    Scenario
        The validated scenario, defaults filled in.

    Raises
    ------
    ScenarioError
        One line per problem (file, YAML or field), each naming the file or field path.
    """
    return parse_scenario(read_scenario_data(path), base_dir=Path(path).parent)


def json_schema() -> dict:
    """JSON schema of the scenario file (for editors)."""
    return Scenario.model_json_schema()
