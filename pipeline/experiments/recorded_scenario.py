"""The ``experiment: recorded`` scenario document: a recorded flight's analysis, validated.

Apart from :mod:`pipeline.experiments.recorded` (the run) so that ``gustpipe validate`` of a
recorded scenario imports what reading its data file needs (pandas) and none of the analysis
(scipy) or the physics (``tests/test_light_imports.py``). The run's module re-exports the
scenario, ``parse_recorded_scenario`` and ``load_recorded_scenario``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from pipeline.documents import DocumentError, read_yaml
from pipeline.flight_record import DataConfig, Record, RecordError, read_record
from pipeline.instruments import IDEAL
from pipeline.scenario import (
    _NAME_PATTERN,
    AnalysisConfig,
    ErrorBudgetConfig,
    OutputsConfig,
    ScenarioDocument,
    ScenarioError,
    _Section,
    validate_document,
)

__all__ = [
    "DriftHighpassConfig",
    "GeometryConfig",
    "RecordedAnalysisConfig",
    "RecordedScenario",
    "check_against_record",
    "load_recorded_scenario",
    "parse_recorded_scenario",
]


class GeometryConfig(_Section):
    """Where the sensors are (TR-89 eq. 1 and its phase correction)."""

    vane_arm_m: float = Field(
        ge=0.0, le=20.0, description="Vane ahead of the CG, TR-89's l in eq. (1) [m]."
    )
    vane_to_wing_m: float = Field(
        ge=0.0,
        le=50.0,
        description="Vane ahead of the wing aerodynamic centre, l' of the phase correction [m].",
    )
    vane_upwash_factor: float = Field(
        0.0,
        ge=-0.5,
        le=1.0,
        description="Upwash ε at the vane: it reads (1 + ε)·α_local [-]; 0: a calibrated vane.",
    )


class DriftHighpassConfig(_Section):
    """The drift high-pass of gust and acceleration (TR-89 Fig. 3): a Butterworth filter."""

    order: int = Field(2, ge=1, le=4, description="Filter order [-].")
    corner_hz: float = Field(0.1, gt=0.0, le=5.0, description="−3 dB corner [Hz].")


class RecordedAnalysisConfig(AnalysisConfig):
    """The gust scenario's analysis section; what needs the truth or the sensor model is refused."""

    error_budget: ErrorBudgetConfig = ErrorBudgetConfig(enabled=False)

    @model_validator(mode="after")
    def _no_truth(self) -> RecordedAnalysisConfig:
        if self.error_budget.enabled:
            raise ValueError(
                "error_budget.enabled: a recorded run has no true gust to compare with; "
                "set it false or omit it"
            )
        if self.vane_to_wing_m is not None:
            raise ValueError("vane_to_wing_m: give it as geometry.vane_to_wing_m in a recorded run")
        if self.reconstruction_correction == "invert_linear":
            raise ValueError(
                "reconstruction_correction: 'invert_linear' needs the sensors' dynamics, which a "
                "recorded scenario does not describe; use 'none' or 'auto'"
            )
        return self


class RecordedScenario(ScenarioDocument, _Section):
    """A recorded flight's analysis: see ``docs/recorded.md`` for every key."""

    experiment: Literal["recorded"]
    name: Annotated[str, Field(pattern=_NAME_PATTERN, description="Run folder name.")]
    description: str | None = Field(None, description="One line on the data.")
    data: DataConfig
    geometry: GeometryConfig
    drift_highpass: DriftHighpassConfig | None = Field(
        DriftHighpassConfig(),
        description="Drift high-pass of gust and acceleration; null: the record mean is removed.",
    )
    analysis: RecordedAnalysisConfig = RecordedAnalysisConfig()
    outputs: OutputsConfig = OutputsConfig()

    def resolved(self) -> RecordedScenario:
        """The same scenario with ``reconstruction_correction: auto`` written out (``none``)."""
        if self.analysis.reconstruction_correction != "auto":
            return self
        analysis = self.analysis.model_copy(update={"reconstruction_correction": "none"})
        return self.model_copy(update={"analysis": analysis})

    def instrument_spec(self):
        """The reconstruction's view of the sensors: geometry, gravity sensing, drift filter."""
        highpass = self.drift_highpass
        return dataclasses.replace(
            IDEAL,
            vane_arm_m=self.geometry.vane_arm_m,
            vane_upwash_factor=self.geometry.vane_upwash_factor,
            accel_senses_gravity=self.data.channels.accel_up.senses_gravity,
            highpass_order=highpass.order if highpass else IDEAL.highpass_order,
            highpass_corner_hz=highpass.corner_hz if highpass else None,
        )


def check_against_record(scenario: RecordedScenario, record: Record) -> None:
    """The analysis section's checks that need the record (a gust scenario's, in its words).

    Parameters
    ----------
    scenario : RecordedScenario
        The validated scenario [-].
    record : pipeline.flight_record.Record
        Its data file, read [-].

    Raises
    ------
    pipeline.flight_record.RecordError
        One line per problem, naming the field and the record's length or rate.
    """
    rate_hz = record.sample_rate_hz
    n_samples = record.segment.stop - record.segment.start
    lags = scenario.analysis.spectral.lags
    length_s = n_samples / rate_hz
    if lags > n_samples // 2 - 2:
        shortest_s = 2 * (lags + 2) / rate_hz
        raise RecordError(
            [
                f"analysis.spectral.lags: the analysed {length_s:g} s ({n_samples} samples at "
                f"{rate_hz:g} Hz) is too short for lags = {lags} (lags <= samples/2 - 2): give a "
                f"segment of at least {shortest_s:g} s or fewer lags"
            ]
        )
    nyquist = rate_hz / 2.0
    if scenario.analysis.slope_band_hz[1] > nyquist:
        raise RecordError(
            [f"analysis.slope_band_hz: upper edge must be <= Nyquist {nyquist:g} Hz of the record"]
        )
    band = scenario.analysis.spectral.figure_band_hz
    if band is not None and band[0] >= nyquist:
        raise RecordError(
            [f"analysis.spectral.figure_band_hz: lower edge must be < Nyquist {nyquist:g} Hz"]
        )
    highpass = scenario.drift_highpass
    if highpass is not None and not rate_hz > 2.0 * highpass.corner_hz:
        raise RecordError([f"drift_highpass.corner_hz: must be < {nyquist:g} Hz (Nyquist)"])


def _anchor_data_file(data: Any, base_dir: str | Path | None) -> Any:
    if not (isinstance(data, dict) and isinstance(data.get("data"), dict)):
        return data
    file = data["data"].get("file")
    if not isinstance(file, str):
        return data
    path = Path(file).expanduser()
    if not path.is_absolute():
        path = Path(base_dir if base_dir is not None else Path.cwd()) / path
    return {**data, "data": {**data["data"], "file": str(path.resolve())}}


def parse_recorded_scenario(data: Any, base_dir: str | Path | None = None) -> RecordedScenario:
    """Validate an ``experiment: recorded`` scenario and check its data file.

    The data file is read and checked here, so that ``gustpipe validate`` and ``gustpipe run``
    refuse bad data before anything is written.

    Parameters
    ----------
    data : Any
        The loaded YAML document.
    base_dir : str or pathlib.Path, optional
        Folder a relative ``data.file`` is relative to (the scenario file's); default the
        working directory. The scenario holds the absolute path.

    Returns
    -------
    RecordedScenario

    Raises
    ------
    pipeline.scenario.ScenarioError
        One line per problem, each naming the field (and the column).
    """
    scenario = validate_document(RecordedScenario, _anchor_data_file(data, base_dir), base_dir)
    try:
        check_against_record(scenario, read_record(scenario.data))
    except RecordError as exc:
        raise ScenarioError(exc.problems) from None
    return scenario


def load_recorded_scenario(path: str | Path) -> RecordedScenario:
    """Read and validate an ``experiment: recorded`` scenario file (and its data file).

    Parameters
    ----------
    path : str or pathlib.Path
        Scenario YAML file.
    """
    try:
        data = read_yaml(path, "scenario file")
    except DocumentError as exc:
        raise ScenarioError(exc.problems) from None
    return parse_recorded_scenario(data, base_dir=Path(path).parent)
