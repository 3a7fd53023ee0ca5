"""The shipped TR-238 scenario (scenarios/engine/jr100h_test_cell.yaml) end to end, short.

CI runs it at three of TR-238's speeds, 500 Hz, eight of the 20 sine frequencies (the 0.01–0.08 Hz
ones take minutes) and shorter holds, with the four negative controls; everything else —
plant, instruments and their noise, ±500/±200/±100 rpm signals, Table 7's constants, the report —
as shipped. The full settings run outside CI (docs/turbojet.md quotes them).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from pipeline.experiments import engine

SHIPPED = Path(__file__).resolve().parent.parent / "scenarios" / "engine" / "jr100h_test_cell.yaml"
SPEEDS = [9500.0, 11000.0, 12500.0]


def short_data() -> dict:
    data = yaml.safe_load(SHIPPED.read_text(encoding="utf-8"))
    data["operating_speeds"] = SPEEDS
    data["sim_rate_hz"] = 500
    data["plant"]["outputs"] = ["speed_rpm", "thrust_n", "p3_pa", "t4_k", "t5_k"]
    data["step"]["hold_s"] = 6.0
    data["sine"].update(
        frequencies_hz=[0.1, 0.2, 0.4, 0.8, 1.6, 3.24, 6.4, 12.8],
        cycles=2,
        settle_time_constants=6,
    )
    return data


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tr238") / "run"
    engine.run_engine_scenario(engine.parse_engine_scenario(short_data()), folder)
    return folder


@pytest.fixture(scope="module")
def summary(run):
    return json.loads((run / "summary.json").read_text())


@pytest.fixture(scope="module")
def findings(run):
    return json.loads((run / "findings.json").read_text())


def _values(entry, key):
    return np.array(entry[key], dtype=float)


def _errors(entry, key):
    return np.array([e[key] for e in entry["standard_errors"]], dtype=float)


def test_shipped_scenario_names_the_turbojet():
    scenario = engine.load_engine_scenario(SHIPPED)
    assert scenario.plant.model == "jr100h" and scenario.plant.instruments
    assert scenario.operating_speeds == [float(s) for s in range(9500, 12501, 500)]
    assert (scenario.step.speed_amplitude, scenario.sine.speed_amplitude) == (500, 200)
    assert scenario.random.speed_amplitude == 100 and scenario.band_scale == 1.0
    assert scenario.sine.frequencies_hz is None  # TR-238's 20
    assert len(scenario.report.controls) == 4


def test_run_folder_has_the_report(run, findings):
    for name in ("report.md", "report.html", "findings.json", "summary.json", "steps.parquet"):
        assert (run / name).is_file(), name
    html = (run / "report.html").read_text()
    assert "data:image/png;base64," in html  # figures embedded
    markdown = (run / "report.md").read_text()
    assert "## Verdicts" in markdown and "figures/methods_vs_speed.png" in markdown
    assert [f["number"] for f in findings["findings"]] == [1, 2, 3, 4, 5, 6]
    assert findings["operating_speeds"] == SPEEDS


def test_time_constant_falls_with_speed_by_every_method(summary):
    methods = summary["engine"]["methods"]
    for name in ("static", "step", "sine", "random"):
        t_e = _values(methods[name], "time_constant_s")
        k_e = _values(methods[name], "gain")
        assert np.all(np.diff(t_e) < 0) and np.all(np.diff(k_e) < 0), name
    # and the static prediction is the plant's (phase 1: 0.6728, 0.4283, 0.2828 s)
    assert _values(methods["static"], "time_constant_s") == pytest.approx(
        [0.6728, 0.4283, 0.2828], abs=2e-4
    )


def test_acceleration_and_deceleration_steps_differ(summary):
    by = summary["engine"]["methods"]["step"]["by_direction"]
    up, down = _values(by["up"], "time_constant_s"), _values(by["down"], "time_constant_s")
    se = np.hypot(_errors(by["up"], "time_constant_s"), _errors(by["down"], "time_constant_s"))
    # acceleration faster (TR-238 Fig. 31), far beyond the fits' uncertainty
    assert np.all(down - up > 10 * se)
    assert np.all((down - up) / (0.5 * (up + down)) > 0.05)


def test_sine_and_random_agree_within_their_stated_uncertainty(summary):
    methods = summary["engine"]["methods"]
    sine, random = methods["sine"], methods["random"]
    difference = _values(sine, "time_constant_s") - _values(random, "time_constant_s")
    se = np.hypot(_errors(sine, "time_constant_s"), _errors(random, "time_constant_s"))
    assert np.all(np.abs(difference) <= 3 * se)
    assert np.all(se < 0.03 * _values(sine, "time_constant_s"))  # and the test has teeth


def test_instruments_are_corrected_as_tr238_did(summary):
    instruments = summary["engine"]["instruments"]
    assert instruments["speed_rpm"]["lag_known"] and not instruments["t5_k"]["lag_known"]
    applied = np.array(instruments["t5_k"]["lag_s"])
    assert applied == pytest.approx([1.14, 0.725, 0.70])
    sine_t5 = summary["engine"]["methods"]["sine"]["outputs"]["t5_k"]
    found = _values(sine_t5, "instrument_lag_s")
    # the thermocouple's lag found by the sine method's correction, within 4σ of the one applied
    assert np.all(np.abs(found - applied) <= 4 * _errors(sine_t5, "instrument_lag_s"))
    assert instruments["t5_k"]["found_by"] == "sine"
    for method in ("step", "sine", "random"):
        entry = summary["engine"]["methods"][method]
        assert entry["instrument_lag_s"] == pytest.approx([0.044] * 3)  # held
        t5 = entry["outputs"]["t5_k"]
        # the same correction in the other methods (TR-238 §6)
        assert _values(t5, "instrument_lag_s") == pytest.approx(found, rel=1e-12), method
        assert t5["structure"] == ["leadlag"] * 3  # the engine's part
        assert _values(t5, "second_time_constant_s") == pytest.approx([0.0] * 3)


def test_dead_time_is_recovered(summary):
    random = summary["engine"]["methods"]["random"]
    dead = _values(random, "dead_time_s")
    assert np.all(np.abs(dead - 0.01) <= np.maximum(0.003, 3 * _errors(random, "dead_time_s")))


def test_verdicts_on_the_engine_and_the_controls(findings):
    verdict = {f["number"]: f["verdict"] for f in findings["findings"]}
    assert verdict[2] == "reproduced" and verdict[5] == "reproduced"
    # acceleration/deceleration reproduced, the transient's lower mean not: a quasi-steady model
    assert verdict[3] == "partly reproduced"
    controls = findings["controls"]
    assert set(controls) == {"jr100h_linear", "jr100h_frozen", "no_dead_time", "combustor_lag"}
    for name, control in controls.items():
        assert control["fails_as_required"], name
        for finding in control["findings"]:
            if finding["number"] in control["must_fail"]:
                assert finding["verdict"] == "not reproduced", (name, finding["number"])
