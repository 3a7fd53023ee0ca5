"""How an engine scenario names its plant (``plant.model``), and what it may not combine."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from pipeline.experiments import engine
from pipeline.experiments.engine_plants import PLANTS, TURBOJET_KEYS
from pipeline.scenario import ScenarioError


def _problems(**data) -> list[str]:
    with pytest.raises(ScenarioError) as caught:
        engine.parse_engine_scenario({"experiment": "engine", "name": "x", **data})
    return caught.value.problems


def test_registry_names_every_plant():
    assert list(PLANTS) == ["jsbsim", "jr100h", "jr100h_linear", "jr100h_frozen"]
    assert PLANTS["jsbsim"].jsbsim and not PLANTS["jr100h"].jsbsim
    default = engine.parse_engine_scenario({"experiment": "engine", "name": "x"})
    assert default.plant.model == "jsbsim" and default.aircraft == "queenair_b65"


@pytest.mark.parametrize(
    ("data", "expected"),
    [
        ({"plant": {"model": "rr_avon"}}, "plant.model: must be one of jsbsim, jr100h"),
        (
            {"plant": {"model": "jr100h"}, "aircraft": "T38"},
            "aircraft: only for plant.model jsbsim",
        ),
        (
            {"plant": {"model": "jr100h"}, "flight": {"altitude_m": 3000}},
            "flight: only for plant.model jsbsim",
        ),
        ({"plant": {"model": "jr100h"}, "mode": "free_flight"}, "mode: a turbojet plant runs"),
        ({"plant": {"noise_scale": 2.0}}, "plant.noise_scale: only for a turbojet plant"),
        (
            {"plant": {"model": "jr100h", "frozen_speed_rpm": 11000}},
            "plant.frozen_speed_rpm: only for plant.model jr100h_frozen",
        ),
        ({"plant": {"model": "jr100h", "outputs": ["thrust_n"]}}, "plant.outputs: must list"),
        ({"plant": {"model": "jr100h", "outputs": ["speed_rpm", "n2"]}}, "plant.outputs: unknown"),
        (
            {"step": {"amplitude": 0.05, "speed_amplitude": 500}},
            "step.speed_amplitude: give amplitude or speed_amplitude",
        ),
        (
            {"methods": ["step"], "analysis": {"dead_time_from": "random_speed"}},
            "analysis.dead_time_from: random_speed needs the random method",
        ),
        (
            {"plant": {"model": "jr100h"}, "report": {"controls": ["no_dead_time"]}},
            "report.controls: only with report.findings tr238",
        ),
        ({"report": {"findings": "tr238", "controls": ["x"]}}, "report.controls: unknown"),
        (
            {"report": {"findings": "tr238", "controls": ["no_dead_time"]}},
            "report.controls: the controls are variants of plant.model jr100h",
        ),
    ],
)
def test_scenario_errors_name_the_field(data, expected):
    problems = _problems(**data)
    assert len(problems) == 1 and problems[0].startswith(expected), problems


def test_a_written_turbojet_scenario_validates_again():
    scenario = engine.parse_engine_scenario(
        {
            "experiment": "engine",
            "name": "x",
            "plant": {"model": "jr100h_frozen", "frozen_speed_rpm": 11000, "noise_scale": 0.5},
            "operating_speeds": [10500, 11500],
            "step": {"speed_amplitude": 500},
            "report": {"findings": "tr238"},
        }
    )
    again = engine.parse_engine_scenario(scenario.to_dict())
    assert again == scenario and again.content_hash() == scenario.content_hash()
    assert set(TURBOJET_KEYS) <= set(type(scenario.plant).model_fields)


def test_validation_imports_no_plant_physics(tmp_path):
    # gustpipe validate stays light: the turbojet (and JSBSim's model loading) only when run
    code = textwrap.dedent(
        """
        import sys
        from pipeline.experiments import engine
        engine.load_engine_scenario("scenarios/engine/jr100h_test_cell.yaml")
        heavy = [m for m in sys.modules if m.startswith("pipeline.turbojet")]
        assert not heavy, heavy
        """
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=Path(__file__).parents[1])
