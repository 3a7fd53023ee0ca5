"""Continuous turbulence through the whole flight stage (issue 3, item 4)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pipeline.experiments.gust import flight_stage, gust_stage, step_times_s
from pipeline.flight import STATIONS
from pipeline.scenario import parse_scenario

STATION = STATIONS["queenair_b65"]


def _scenario(**turbulence):
    return parse_scenario(
        {
            "name": "turb",
            "duration_s": 120.0,
            "settle_s": 2.0,
            "flight": {"altitude_m": 580.0, "tas_mps": 75.0, "ground_elevation_m": 200.0},
            "atmosphere": {"turbulence": {"model": "von_karman", **turbulence}},
        }
    ).resolved()


def test_mil_law_fills_sigma_and_scale_from_height_above_ground():
    resolved = _scenario()
    turbulence = resolved.atmosphere.turbulence
    # 380 m above ground = 1247 ft: between the low-altitude law at 1000 ft (L_w = 1000 ft) and
    # 2500 ft at 2000 ft, linear in height (MIL-F-8785C)
    expected_scale_ft = 1000.0 + (1246.72 - 1000.0) / 1000.0 * 1500.0
    assert turbulence.scale_length_m == pytest.approx(expected_scale_ft * 0.3048, rel=1e-3)
    assert 0.5 < turbulence.sigma_w_mps < 2.0  # moderate: W20 = 30 kt gives 1.54 m/s low down
    # resolving is idempotent and the resolved scenario is a valid file
    assert parse_scenario(resolved.to_dict()).resolved().to_dict() == resolved.to_dict()


def test_stations_see_one_field_shifted_by_their_distance():
    scenario = _scenario(sigma_w_mps=1.0, scale_length_m=580.0)
    gusts = gust_stage(scenario, STATION)
    dt_s = 1.0 / scenario.sim_rate_hz
    assert len(gusts.t_s) == len(step_times_s(scenario))

    def lag_steps(leading, trailing):
        leading = leading - leading.mean()
        trailing = trailing - trailing.mean()
        lags = np.arange(0, 200)
        correlation = [np.dot(leading[: len(leading) - k], trailing[k:]) for k in lags]
        return lags[int(np.argmax(correlation))]

    vane_to_wing_s = (STATION.vane_m - STATION.wing_ac_m) / 75.0
    wing_to_tail_s = (STATION.wing_ac_m - STATION.tail_m) / 75.0
    # the peak falls on the nearest simulation step of the transit time
    assert lag_steps(gusts.vane_mps, gusts.wing_mps) == round(vane_to_wing_s / dt_s)
    assert lag_steps(gusts.wing_mps, gusts.tail_mps) == round(wing_to_tail_s / dt_s)
    # frozen field: shifted by the transit time, the tail's history is the wing's (the field is
    # band-limited to the step rate, so a phase shift in the Fourier domain is exact)
    n = len(gusts.wing_mps)
    f_hz = np.fft.rfftfreq(n, dt_s)
    shifted = np.fft.irfft(
        np.fft.rfft(gusts.wing_mps) * np.exp(-2j * np.pi * f_hz * wing_to_tail_s), n
    )
    inner = slice(2000, n - 2000)  # away from the wrap of the periodic shift
    error = np.abs(shifted[inner] - gusts.tail_mps[inner]).max()
    assert error < 0.05 * gusts.wing_mps.std()


def test_turbulent_flight_truth_and_reproducibility():
    scenario = _scenario(sigma_w_mps=1.0, scale_length_m=580.0)
    trim, truth = flight_stage(scenario, gust_stage(scenario, STATION))
    record = truth[truth["t_s"] >= 0]
    # 120 s of a von Kármán process with L = 580 m (9000 m of track, 15 L): the sample σ of a
    # single record scatters by ~10 %; 0.7-1.3 is > 3 standard deviations
    assert 0.7 < record["w_gust_true_mps"].std() < 1.3
    assert record["accel_up_true_mps2"].std() > 0.5  # the airplane responds
    assert abs(record["altitude_m"] - 580.0).max() < 50.0
    _, again = flight_stage(scenario, gust_stage(scenario, STATION))
    assert truth.equals(again)
    other = scenario.model_copy(update={"seed": 2})
    gust_other = gust_stage(other, STATION).wing_mps
    gust_this = truth["w_gust_true_mps"].to_numpy()
    # independent seeds: correlation of two 24 000-sample records of L/V = 7.7 s correlation
    # time has a standard error of about sqrt(2 × 7.7 s / 122 s) = 0.36; 0.99 would mean equal
    assert abs(np.corrcoef(gust_this, gust_other)[0, 1]) < 0.99


def _gustpipe_strict(*args: str, cwd) -> subprocess.CompletedProcess:
    """``gustpipe ARGS`` in a subprocess with every RuntimeWarning an error."""
    return subprocess.run(
        [sys.executable, "-W", "error::RuntimeWarning", "-m", "pipeline.cli", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parent.parent)},
        timeout=300,
    )


@pytest.mark.parametrize("preset", ["tr89", "ideal"])
def test_calm_air_run_says_one_line_and_stores_no_number_for_undefined_ratios(tmp_path, preset):
    # calm air: the true gust is zero, so coherences and correlations against it are 0/0
    (tmp_path / "calm.yaml").write_text(
        f"name: calm\nduration_s: 6\nsettle_s: 1\ninstruments: {{preset: {preset}}}\n"
        "atmosphere: {turbulence: {model: none}}\nanalysis: {spectral: {lags: 50}}\n"
        "outputs: {recording: false}\n"
    )
    finished = _gustpipe_strict("run", "calm.yaml", "--out", "calm", cwd=tmp_path)
    assert finished.returncode == 0, finished.stderr
    assert finished.stderr == ""
    summary = json.loads((tmp_path / "calm" / "summary.json").read_text())
    assert summary["gust"]["sigma_w_vane_true_mps"] == 0.0
    budget = summary["error_budget"]
    assert budget["coherence_min_in_band"] is None  # undefined, not a number
    assert budget["coherence_min_at_hz"] is None
    if preset != "tr89":
        return
    # a study of the calm case: no truth slope to compare with, and still no warning
    (tmp_path / "study").mkdir()
    (tmp_path / "study" / "calm.yaml").write_text((tmp_path / "calm.yaml").read_text())
    finished = _gustpipe_strict(
        "study", "study", "--out", "calm-study", "--workers", "1", cwd=tmp_path
    )
    assert finished.returncode == 0, finished.stderr
    assert "FAILED" not in finished.stderr and "Warning" not in finished.stderr
