"""The ``experiment: engine`` scenario document (TR-238): its sections, validation and loading.

Apart from :mod:`pipeline.experiments.engine` (the experiment itself) so that ``gustpipe
validate`` of an engine scenario imports only pydantic and the plants' configuration, none of
the analysis (scipy, pandas, the identification) or the physics (``tests/test_light_imports.py``).
The experiment's module re-exports every name here.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from pipeline.experiments import tr238
from pipeline.experiments.engine_plants import PlantConfig, plant_problems
from pipeline.scenario import (
    AIRCRAFT_PATH_DESCRIPTION,
    ScenarioDocument,
    check_aircraft,
    read_scenario_data,
    validate_document,
)

__all__ = [
    "METHODS",
    "EngineAnalysisConfig",
    "EngineFlightConfig",
    "EngineOutputsConfig",
    "EngineScenario",
    "GovernorConfig",
    "LinearityConfig",
    "RandomConfig",
    "ReportConfig",
    "SineConfig",
    "StaticConfig",
    "StepConfig",
    "load_engine_scenario",
    "parse_engine_scenario",
]

#: The identification methods of TR-238, in the order they run.
METHODS = ("static", "step", "sine", "random")


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class EngineFlightConfig(_Section):
    """Flight condition of the test cell or of the trimmed flight."""

    altitude_m: float = Field(
        580.0, ge=0.0, le=15000.0, description="Altitude above sea level [m]."
    )
    tas_mps: float = Field(75.0, ge=30.0, le=300.0, description="True airspeed [m/s].")


class StepConfig(_Section):
    """Throttle steps up and down about the operating point (TR-238 Table 4)."""

    amplitude: float = Field(0.02, gt=0.0, le=0.2, description="Step size [throttle fraction].")
    speed_amplitude: float | None = Field(
        None,
        gt=0.0,
        description="Step size as the steady speed change it makes [speed unit] (TR-238: 500 rpm); "
        "the throttle step is this over the point's steady gain K_E. Replaces amplitude.",
    )
    hold_s: float | Literal["auto"] = Field(
        "auto", description="Time at each level [s]; auto: 10 T_E (at least 1 s)."
    )
    pre_s: float = Field(
        1.0, ge=0.05, le=60.0, description="Steady record before the first step [s]."
    )
    repeats: int = Field(1, ge=1, le=10, description="Repeats of the up-down-down-up sequence.")

    @field_validator("hold_s")
    @classmethod
    def _hold(cls, value):
        if value != "auto" and not 0.1 <= value <= 600.0:
            raise ValueError("must be 'auto' or between 0.1 and 600 s")
        return value


class SineConfig(_Section):
    """Sinusoidal tests at TR-238's frequencies scaled to the engine's band."""

    amplitude: float = Field(
        0.02, gt=0.0, le=0.2, description="Sine amplitude [throttle fraction]."
    )
    speed_amplitude: float | None = Field(
        None,
        gt=0.0,
        description="Amplitude as the steady speed swing it makes [speed unit] (TR-238: ±200 "
        "rpm): throttle amplitude = this / K_E. Replaces amplitude.",
    )
    frequencies_hz: list[float] | None = Field(
        None, description="Test frequencies [Hz]; None: TR-238's 20 times the band scale."
    )
    max_frequency_hz: float | None = Field(
        None, gt=0.0, description="Frequencies above are dropped [Hz]; None: sample rate / 4."
    )
    cycles: int = Field(3, ge=1, le=50, description="Analysed cycles per frequency.")
    settle_time_constants: float = Field(
        8.0, ge=0.0, le=100.0, description="Settling before the analysed cycles [T_E]."
    )

    @field_validator("frequencies_hz")
    @classmethod
    def _frequencies(cls, value):
        if value is not None:
            if not 1 <= len(value) <= 40:
                raise ValueError("must list 1 to 40 frequencies")
            if any(not (f > 0 and math.isfinite(f)) for f in value):
                raise ValueError("frequencies must be > 0")
        return value


class RandomConfig(_Section):
    """Random binary test signal and TR-238 Table 7 constants."""

    amplitude: float = Field(
        0.02, gt=0.0, le=0.2, description="Binary levels ± [throttle fraction]."
    )
    speed_amplitude: float | None = Field(
        None,
        gt=0.0,
        description="Levels as the steady speed change they make [speed unit] (TR-238: ±100 "
        "rpm): throttle levels = this / K_E. Replaces amplitude.",
    )
    samples: int = Field(2048, ge=256, le=65536, description="Record length n [samples].")
    lags: int = Field(256, ge=16, le=8192, description="Correlation lags m [-].")
    bit_samples: int = Field(1, ge=1, le=64, description="Samples per binary digit (band limit).")
    slow_interval_s: float | Literal["auto"] = Field(
        "auto", description="Δ of speed and temperatures [s]; auto: Table 7's 0.0395 s / scale."
    )
    fast_interval_s: float | Literal["auto"] = Field(
        "auto", description="Δ of thrust, pressure, fuel flow [s]; auto: 0.0159 s / scale."
    )

    @field_validator("slow_interval_s", "fast_interval_s")
    @classmethod
    def _interval(cls, value):
        if value != "auto" and not 1e-4 <= value <= 10.0:
            raise ValueError("must be 'auto' or between 1e-4 and 10 s")
        return value

    @model_validator(mode="after")
    def _lags(self) -> RandomConfig:
        if self.lags > self.samples // 2 - 2:
            raise ValueError(f"lags: must be <= samples/2 - 2 = {self.samples // 2 - 2}")
        return self


class LinearityConfig(_Section):
    """Steps of several amplitudes at the middle operating point (amplitude dependence)."""

    enabled: bool = True
    amplitude_factors: list[float] = Field(
        [0.25, 0.5, 1.0, 2.0, 4.0], description="Step amplitudes as multiples of step.amplitude."
    )

    @field_validator("amplitude_factors")
    @classmethod
    def _factors(cls, value):
        if not 2 <= len(value) <= 12:
            raise ValueError("must list 2 to 12 factors")
        if any(not 0 < f <= 20 for f in value):
            raise ValueError("factors must be in (0, 20]")
        return value


class GovernorConfig(_Section):
    """Random-signal test of the propeller governor's closed loop at the middle speed."""

    enabled: bool = Field(
        False, description="Identify throttle → speed and blade angle with the governor on."
    )


class StaticConfig(_Section):
    """Central differences of steady points for the static prediction."""

    speed_step_fraction: float = Field(
        0.005, gt=0.0, le=0.1, description="Speed step ± as a fraction of the operating speed [-]."
    )
    throttle_step: float = Field(0.01, gt=0.0, le=0.1, description="Throttle step ± [-].")


class EngineAnalysisConfig(_Section):
    @model_validator(mode="before")
    @classmethod
    def _removed_keys(cls, data):
        if isinstance(data, dict) and "allow_advance" in data:
            raise ValueError(
                "allow_advance: removed; dead times are >= 0 and the recording removes JSBSim's "
                "half-frame lead (docs/engine.md, dead times)"
            )
        return data

    structure: Literal["auto", "first_order", "second_order"] = Field(
        "auto", description="Model order: chosen by the data, or forced."
    )
    max_dead_time_s: float = Field(0.1, ge=0.0, le=2.0, description="Dead-time search bound [s].")
    confidence: float = Field(0.95, gt=0.5, lt=1.0, description="Confidence level δ [-].")
    agreement_tolerance: float = Field(
        0.05, gt=0.0, le=1.0, description="Relative agreement with the static prediction [-]."
    )
    outputs_share_speed_lag: bool = Field(
        True,
        description="Fit the other outputs with the speed's lag T_E of the same test (TR-238 "
        "practice: only the lead and the second lag remain), or with every parameter free.",
    )
    dead_time_from: Literal["each", "random_speed"] = Field(
        "each",
        description="each: every fit finds its own dead time; random_speed: the random-signal "
        "method's speed dead time at the point is held in the step fits and in the random "
        "test's other outputs (TR-238 §5.2: only the lag, or the lead, is searched). The sine "
        "fits keep their own.",
    )
    structure_test: bool = Field(
        False,
        description="Sine and random-signal methods: fit every output once more with its lags "
        "free (the speed's instrument lag too), to test that speed is a first-order lag and "
        "the other outputs share its lag (TR-238 finding 1).",
    )


class EngineOutputsConfig(_Section):
    figures: bool = True
    timeseries: bool = True


class ReportConfig(_Section):
    """A findings report in the run folder (``report.md``, ``report.html``, ``findings.json``)."""

    findings: Literal["none", "tr238"] = Field(
        "none", description="none, or tr238: TR-238's findings 1–6 with verdicts."
    )
    controls: list[str] = Field(
        [],
        description="Negative controls run beside the engine (plant.model jr100h): "
        + ", ".join(tr238.CONTROLS)
        + ".",
    )

    @field_validator("controls")
    @classmethod
    def _controls(cls, value):
        unknown = [c for c in value if c not in tr238.CONTROLS]
        if unknown:
            raise ValueError(f"unknown {unknown}; allowed: {', '.join(tr238.CONTROLS)}")
        if len(set(value)) != len(value):
            raise ValueError("controls must not repeat")
        return value


_NAME_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9._-]{0,99}$"


class EngineScenario(ScenarioDocument, _Section):
    """An engine transfer-function experiment: see ``docs/engine.md`` for every key."""

    experiment: Literal["engine"]
    name: Annotated[str, Field(pattern=_NAME_PATTERN, description="Run folder name.")]
    plant: PlantConfig = PlantConfig()
    aircraft: str = Field(
        "queenair_b65", description="JSBSim model: a folder of aircraft_path, or one of JSBSim's."
    )
    aircraft_path: str | None = Field(None, description=AIRCRAFT_PATH_DESCRIPTION)
    flight: EngineFlightConfig = EngineFlightConfig()
    mode: Literal["test_cell", "free_flight"] = Field(
        "test_cell", description="Airframe frozen at the condition, or free trimmed flight."
    )
    operating_speeds: list[float] = Field(
        [2400.0, 2750.0, 3100.0],
        description="Engine speeds of the steady points [rpm] (turbines: N2 [%]).",
    )
    sim_rate_hz: float = Field(200.0, ge=100.0, le=2000.0, description="JSBSim step rate [Hz].")
    sample_rate_hz: float = Field(
        100.0, ge=10.0, le=1000.0, description="Recorder rate of the step and sine tests [Hz]."
    )
    seed: int = Field(1, ge=0, le=2**63 - 1, description="Seed of the random binary signal.")
    band_scale: float | Literal["auto"] = Field(
        "auto",
        description="TR-238 frequencies × scale, Table 7 intervals ÷ scale; auto: 0.75 s / T_E.",
    )
    methods: list[Literal["static", "step", "sine", "random"]] = Field(
        list(METHODS), description="Methods to run."
    )
    step: StepConfig = StepConfig()
    sine: SineConfig = SineConfig()
    random: RandomConfig = RandomConfig()
    linearity: LinearityConfig = LinearityConfig()
    governor: GovernorConfig = GovernorConfig()
    static: StaticConfig = StaticConfig()
    analysis: EngineAnalysisConfig = EngineAnalysisConfig()
    outputs: EngineOutputsConfig = EngineOutputsConfig()
    report: ReportConfig = ReportConfig()

    @field_validator("operating_speeds")
    @classmethod
    def _speeds(cls, value: list[float]) -> list[float]:
        if not 1 <= len(value) <= 8:
            raise ValueError("must list 1 to 8 speeds")
        if any(not (0 < s <= 20000 and math.isfinite(s)) for s in value):
            raise ValueError("speeds must be in (0, 20000]")
        if len(set(value)) != len(value):
            raise ValueError("speeds must differ")
        return sorted(value)

    @field_validator("methods")
    @classmethod
    def _methods(cls, value):
        if not value:
            raise ValueError("must list at least one method")
        if len(set(value)) != len(value):
            raise ValueError("methods must not repeat")
        return [m for m in METHODS if m in value]

    @model_validator(mode="after")
    def _known_aircraft(self) -> EngineScenario:
        problem = plant_problems(self)
        if problem is not None:
            raise ValueError(problem)
        if self.plant.kind.jsbsim:
            check_aircraft(self.aircraft, self.aircraft_path, jsbsim_models=True)
        return self

    @model_validator(mode="after")
    def _dead_time_source(self) -> EngineScenario:
        if self.analysis.dead_time_from == "random_speed" and "random" not in self.methods:
            raise ValueError("analysis.dead_time_from: random_speed needs the random method")
        return self

    @model_validator(mode="after")
    def _report(self) -> EngineScenario:
        if self.report.controls and self.plant.model != "jr100h":
            raise ValueError("report.controls: the controls are variants of plant.model jr100h")
        if self.report.controls and self.report.findings == "none":
            raise ValueError("report.controls: only with report.findings tr238")
        return self

    @model_validator(mode="after")
    def _amplitudes(self) -> EngineScenario:
        for section in ("step", "sine", "random"):
            config = getattr(self, section)
            default = type(config).model_fields["amplitude"].default
            if config.speed_amplitude is not None and config.amplitude != default:
                raise ValueError(f"{section}.speed_amplitude: give amplitude or speed_amplitude")
        return self

    @model_validator(mode="after")
    def _consistent(self) -> EngineScenario:
        ratio = self.sim_rate_hz / self.sample_rate_hz
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(
                f"sim_rate_hz: must be an integer multiple of sample_rate_hz ({self.sample_rate_hz:g})"
            )
        if self.band_scale != "auto" and not 1e-3 <= self.band_scale <= 1e3:
            raise ValueError("band_scale: must be 'auto' or between 0.001 and 1000")
        nyquist = self.sample_rate_hz / 2.0
        if self.sine.frequencies_hz and max(self.sine.frequencies_hz) > nyquist / 2:
            raise ValueError(
                f"sine.frequencies_hz: must be <= sample_rate_hz / 4 = {nyquist / 2:g} Hz"
            )
        if self.mode == "free_flight":
            from pipeline.flight import project_aircraft

            if self.aircraft not in project_aircraft(self.aircraft_root()):
                raise ValueError(
                    "mode: free_flight needs a model of aircraft_path or the project's (its trim)"
                )
        return self


def parse_engine_scenario(data: Any, base_dir: str | Path | None = None) -> EngineScenario:
    """Validate loaded YAML data of an ``experiment: engine`` scenario.

    Parameters
    ----------
    data : Any
        The loaded YAML document.
    base_dir : str or pathlib.Path, optional
        Folder a relative ``aircraft_path`` is relative to (the scenario file's); default the
        working directory.

    Returns
    -------
    EngineScenario

    Raises
    ------
    pipeline.scenario.ScenarioError
        One line per problem, each naming the field path (``step.amplitude: must be <= 0.2``).
    """
    return validate_document(EngineScenario, data, base_dir)


def load_engine_scenario(path: str | Path) -> EngineScenario:
    """Read and validate an ``experiment: engine`` scenario file.

    Parameters
    ----------
    path : str or pathlib.Path
        Scenario YAML file.

    Returns
    -------
    EngineScenario

    Raises
    ------
    pipeline.scenario.ScenarioError
        One line per problem (file, YAML or field), each naming the file or field path.
    """
    return parse_engine_scenario(read_scenario_data(path), base_dir=Path(path).parent)
