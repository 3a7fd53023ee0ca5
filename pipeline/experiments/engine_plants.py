"""The engines an ``experiment: engine`` scenario can name: a small registry of plants.

``plant.model`` picks one entry of :data:`PLANTS`; each entry knows which scenario keys it
uses and builds the plant (``factory(mode) -> plant``, the interface of
:mod:`pipeline.experiments.engine`). The physics is imported only when a plant is built, so
that validating a scenario stays light.

=================  ===========================================================================
``plant.model``    engine
=================  ===========================================================================
``jsbsim``         the default: the engines of the JSBSim model ``aircraft`` (keys ``aircraft``,
                   ``aircraft_path``, ``flight``, ``mode``, ``governor``)
``jr100h``         TR-238's own engine: the component-level JR100H turbojet
                   (:mod:`pipeline.turbojet`), static, in a test cell
``jr100h_linear``  negative control: the JR100H linearised at each operating point
``jr100h_frozen``  negative control: linearised once (``plant.frozen_speed_rpm``), the same
                   transfer functions at every operating point
=================  ===========================================================================
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

__all__ = [
    "PLANTS",
    "TURBOJET_OUTPUTS",
    "PlantConfig",
    "PlantKind",
    "plant_factory",
    "plant_problems",
]

#: What a turbojet test cell records (``pipeline.turbojet.testcell.TURBOJET_OUTPUTS``; repeated
#: here so that validation imports no physics; a test keeps the two equal).
TURBOJET_OUTPUTS = (
    "speed_rpm",
    "thrust_n",
    "p3_pa",
    "t4_k",
    "t5_k",
    "fuel_flow_kgps",
    "airflow_kgps",
)
#: Keys of ``plant`` that only a turbojet uses.
TURBOJET_KEYS = (
    "altitude_m",
    "fuel_dead_time_s",
    "combustor_lag_s",
    "instruments",
    "noise_scale",
    "outputs",
    "frozen_speed_rpm",
)


class PlantConfig(BaseModel):
    """Which engine the experiment tests, and the turbojet test cell's settings."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    model: str = Field(
        "jsbsim",
        description="Engine: jsbsim (the aircraft's), jr100h, jr100h_linear, jr100h_frozen.",
    )
    altitude_m: float = Field(
        0.0, ge=0.0, le=15000.0, description="Turbojets: ISA test-cell altitude [m]."
    )
    fuel_dead_time_s: float = Field(
        0.01, ge=0.0, le=0.5, description="Turbojets: fuel-line and combustion dead time [s]."
    )
    combustor_lag_s: float = Field(
        0.0, ge=0.0, le=1.0, description="Turbojets: first-order lag of the heat release [s]."
    )
    instruments: bool = Field(
        True,
        description="Turbojets: TR-238's measuring chain (speed converter and thermocouple lags, "
        "noise); false: outputs read exactly.",
    )
    noise_scale: float = Field(
        1.0, ge=0.0, le=100.0, description="Turbojets: factor on the instruments' noise [-]."
    )
    outputs: list[str] | None = Field(
        None, description="Turbojets: recorded outputs, speed_rpm first; default all seven."
    )
    frozen_speed_rpm: float | None = Field(
        None,
        gt=0.0,
        description="jr100h_frozen: speed of the one linearisation [rpm]; default the middle "
        "operating speed.",
    )

    @field_validator("model")
    @classmethod
    def _known(cls, value: str) -> str:
        if value not in PLANTS:
            allowed = ", ".join(PLANTS)
            raise ValueError(f"must be one of {allowed}; got {value!r}")
        return value

    @field_validator("outputs")
    @classmethod
    def _outputs(cls, value):
        if value is None:
            return value
        unknown = [n for n in value if n not in TURBOJET_OUTPUTS]
        if unknown:
            raise ValueError(f"unknown {unknown}; allowed: {', '.join(TURBOJET_OUTPUTS)}")
        if not value or value[0] != "speed_rpm" or len(set(value)) != len(value):
            raise ValueError("must list distinct outputs, speed_rpm first")
        return value

    @property
    def kind(self) -> PlantKind:
        """The registry entry."""
        return PLANTS[self.model]


@dataclass(frozen=True)
class PlantKind:
    """One entry of the plant registry.

    Attributes
    ----------
    description : str
        One line on the engine.
    build : callable
        ``build(scenario, mode) -> plant`` (imports its physics when called).
    jsbsim : bool
        The plant is a JSBSim model: the scenario's ``aircraft``, ``flight``, ``mode`` and
        ``governor`` apply, the turbojet keys of ``plant`` do not.
    """

    description: str
    build: Callable[[Any, str], Any]
    jsbsim: bool = False


def _jsbsim(scenario, mode: str):
    from pipeline.flight import EngineTestCell

    return EngineTestCell(
        scenario.aircraft,
        scenario.flight.altitude_m,
        scenario.flight.tas_mps,
        sim_rate_hz=scenario.sim_rate_hz,
        mode=mode,
        aircraft_root=scenario.aircraft_root(),
    )


def _turbojet_arguments(scenario) -> dict:
    from pipeline.turbojet.instruments import tr238_measuring_chain

    plant = scenario.plant
    chain = None
    if plant.instruments:
        chain = tr238_measuring_chain().scaled(plant.noise_scale)
    # the instruments' noise: a stream of its own, apart from the test signals' seeds
    seed = np.random.SeedSequence(scenario.seed).spawn(4)[3]
    return {
        "sim_rate_hz": scenario.sim_rate_hz,
        "altitude_m": plant.altitude_m,
        "fuel_dead_time_s": plant.fuel_dead_time_s,
        "combustor_lag_s": plant.combustor_lag_s,
        "instruments": chain,
        "noise_seed": seed,
        "outputs": plant.outputs,
    }


def _jr100h(scenario, mode: str):
    from pipeline.turbojet.testcell import TurbojetTestCell

    return TurbojetTestCell(**_turbojet_arguments(scenario))


def _jr100h_linear(scenario, mode: str):
    from pipeline.turbojet.linear_plant import LinearTurbojetCell

    return LinearTurbojetCell(**_turbojet_arguments(scenario))


def _jr100h_frozen(scenario, mode: str):
    from pipeline.turbojet.linear_plant import LinearTurbojetCell

    speeds = scenario.operating_speeds
    frozen = scenario.plant.frozen_speed_rpm
    if frozen is None:
        frozen = speeds[(len(speeds) - 1) // 2]
    return LinearTurbojetCell(frozen_speed_rpm=frozen, **_turbojet_arguments(scenario))


#: The plants a scenario can name (``plant.model``).
PLANTS: dict[str, PlantKind] = {
    "jsbsim": PlantKind("the engines of the JSBSim model `aircraft`", _jsbsim, jsbsim=True),
    "jr100h": PlantKind("TR-238's JR100H turbojet, component model (pipeline.turbojet)", _jr100h),
    "jr100h_linear": PlantKind(
        "negative control: the JR100H linearised at each operating point", _jr100h_linear
    ),
    "jr100h_frozen": PlantKind(
        "negative control: the JR100H linearised once, the same T_E, K_E and leads everywhere",
        _jr100h_frozen,
    ),
}


def plant_problems(scenario) -> str | None:
    """The first key a scenario gives a value its plant does not use, as ``field: message``.

    Keys a plant does not use must keep their defaults (so that a scenario written out with
    every default, the run folder's ``scenario.yaml``, validates again).

    Parameters
    ----------
    scenario : EngineScenario
        The scenario (validated field by field).
    """
    plant = scenario.plant
    defaults = PlantConfig()
    if plant.kind.jsbsim:
        for key in TURBOJET_KEYS:
            if getattr(plant, key) != getattr(defaults, key):
                return f"plant.{key}: only for a turbojet plant (plant.model jr100h, …)"
        return None
    fields = type(scenario).model_fields
    for key in ("aircraft", "aircraft_path", "flight"):
        if getattr(scenario, key) != fields[key].get_default(call_default_factory=True):
            return (
                f"{key}: only for plant.model jsbsim (a turbojet runs static at plant.altitude_m)"
            )
    if scenario.mode != "test_cell":
        return "mode: a turbojet plant runs in the test cell only"
    if scenario.governor.enabled:
        return "governor.enabled: a turbojet has no propeller governor"
    if plant.frozen_speed_rpm is not None and plant.model != "jr100h_frozen":
        return "plant.frozen_speed_rpm: only for plant.model jr100h_frozen"
    return None


def plant_factory(scenario) -> Callable[[str], Any]:
    """``factory(mode) -> plant`` for a scenario's ``plant.model``.

    Parameters
    ----------
    scenario : EngineScenario
        The scenario.
    """
    kind = scenario.plant.kind

    def factory(mode: str):
        return kind.build(scenario, mode)

    return factory
