"""Scenario parsing: every kind of bad input gives one line naming the field, never a traceback."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest
import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from pipeline.scenario import Scenario, ScenarioError, load_scenario, parse_scenario

MINIMAL = {"name": "t"}

BAD_INPUTS = [
    ({"name": "t", "flight": {"tas_mps": 20}}, "flight.tas_mps: must be >= 30"),
    ({"name": "t", "flight": {"tas_mps": 151}}, "flight.tas_mps: must be <= 150"),
    ({"name": "t", "flight": {"altitude_m": 7000}}, "flight.altitude_m: must be <= 6000"),
    ({"name": "t", "flight": {"altitude_m": "high"}}, "flight.altitude_m: must be a number"),
    ({"name": "t", "duration_s": 0}, "duration_s: must be > 0"),
    ({"name": "t", "sample_rate_hz": 10}, "sample_rate_hz: must be >= 20"),
    ({"name": "t", "sim_rate_hz": 150}, "sim_rate_hz: must be an integer multiple"),
    (
        {"name": "t", "aircraft": "c172x"},
        "aircraft: unknown aircraft 'c172x' (allowed: queenair_b65; looked for ",
    ),
    (
        {"name": "t", "flihgt": {}},
        "flihgt: unknown field (allowed: experiment, name, aircraft, aircraft_path, flight",
    ),
    ({"name": "t", "flight": {"speed": 70}}, "flight.speed: unknown field (allowed: altitude_m"),
    (
        {"name": "t", "atmosphere": {"turbulence": {"model": "karman"}}},
        "atmosphere.turbulence.model: must be one of 'von_karman'",
    ),
    (
        {"name": "t", "analysis": {"spectral": {"window": "hann"}}},
        "analysis.spectral.window: must be one of",
    ),
    (
        {"name": "t", "analysis": {"counting": {"n_levels": 10}}},
        "analysis.counting.n_levels: must be odd",
    ),
    (
        {"name": "t", "analysis": {"slope_band_hz": [10, 1]}},
        "analysis.slope_band_hz: must be [low, high]",
    ),
    (
        {"name": "t", "analysis": {"slope_band_hz": [1, 80]}},
        "analysis.slope_band_hz: upper edge must be <= Nyquist",
    ),
    ({"name": "t", "seed": -1}, "seed: must be >= 0"),
    ({"name": "t", "seed": 1.5}, "seed: must be a whole number"),
    ({"name": "t", "outputs": {"figures": "maybe"}}, "outputs.figures: must be true or false"),
    ({"name": "bad/name"}, "name: must be 1-100 letters"),
    ({}, "name: required field is missing"),
    ({"name": "t", "flight": [1, 2]}, "flight: must be a mapping"),
    (
        {"name": "t", "flight": {"altitude_m": 500, "ground_elevation_m": 495}},
        "flight.altitude_m: must be at least 10 m above ground_elevation_m",
    ),
]


@pytest.mark.parametrize(("data", "expected"), BAD_INPUTS)
def test_bad_field_gives_one_line_naming_it(data, expected):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data)
    assert any(line.startswith(expected) for line in info.value.problems), info.value.problems
    assert all("\n" not in line for line in info.value.problems)


def test_defaults_resolved_and_written_back():
    scenario = parse_scenario(MINIMAL)
    resolved = yaml.safe_load(scenario.to_yaml())
    assert resolved["flight"] == {
        "altitude_m": 580.0,
        "tas_mps": 75.0,
        "engine_rpm": 2750.0,
        "ground_elevation_m": 0.0,
    }
    assert resolved["analysis"]["spectral"] == {
        "lags": 100,
        "window": "W2",
        "confidence": 0.95,
        "shift": "auto",
        "prewhiten": "auto",
        "figure_band_hz": None,
    }
    assert resolved["analysis"]["reconstruction_correction"] == "auto"
    # resolving writes the implicit linear-distortion handling out
    assert scenario.resolved().analysis.reconstruction_correction == "none"
    full = parse_scenario({**MINIMAL, "analysis": {"reconstruction": "full"}}).resolved()
    assert full.analysis.reconstruction_correction == "invert_linear"
    assert full.resolved() == full
    # the written-back file is itself a valid scenario describing the same run
    assert parse_scenario(resolved).content_hash() == scenario.content_hash()


def test_hash_changes_with_content():
    assert (
        parse_scenario({"name": "t", "seed": 1}).content_hash()
        != parse_scenario({"name": "t", "seed": 2}).content_hash()
    )


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        (None, "no such file"),
        ("", "file is empty"),
        ("   \n# only a comment\n", "file is empty"),
        ("name: [unclosed", "bad YAML at line"),
        ("- a\n- b\n", "must be a mapping"),
        ("just a string", "must be a mapping"),
        ("name: t\nflight: {tas_mps: !!python/object:os.system 'echo hi'}\n", "bad YAML"),
    ],
)
def test_file_problems(tmp_path, content, expected):
    path = tmp_path / "s.yaml"
    if content is not None:
        path.write_text(content)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert expected in info.value.problems[0]


def test_directory_is_not_a_scenario(tmp_path):
    with pytest.raises(ScenarioError, match="is a directory"):
        load_scenario(tmp_path)


JSON_VALUES = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(10**6), 10**6)
    | st.floats(allow_nan=True)
    | st.text(max_size=8),
    lambda children: (
        st.lists(children, max_size=3) | st.dictionaries(st.text(max_size=6), children, max_size=3)
    ),
    max_leaves=8,
)
FIELDS = st.sampled_from(
    [
        "name",
        "aircraft",
        "flight",
        "duration_s",
        "seed",
        "atmosphere",
        "instruments",
        "analysis",
        "outputs",
        "sample_rate_hz",
        "zzz",
    ]
)


@settings(max_examples=300, suppress_health_check=[HealthCheck.too_slow], deadline=None)
@given(st.dictionaries(FIELDS, JSON_VALUES, max_size=6) | JSON_VALUES)
@example(data={"name": {"\n": math.inf}})  # a key holding a newline once broke the one line
def test_junk_never_raises_anything_but_scenario_error(data):
    try:
        scenario = parse_scenario(data)
    except ScenarioError as exc:
        assert exc.problems and all(
            isinstance(p, str) and "\n" not in p and ": " in p for p in exc.problems
        )
    else:
        assert isinstance(scenario, Scenario)


@settings(max_examples=100, deadline=None)
@given(st.text(max_size=60))
def test_junk_yaml_text(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("junk") / "s.yaml"
    path.write_text(text, encoding="utf-8")
    try:
        load_scenario(path)
    except ScenarioError as exc:
        assert exc.problems


def _gustpipe(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "pipeline.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


def test_cli_validate_ok_and_errors(tmp_path):
    good = tmp_path / "good.yaml"
    good.write_text("name: good\n")
    out = _gustpipe("validate", str(good))
    assert out.returncode == 0 and out.stdout.strip() == "ok"
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nflight: {tas_mps: 10, altitude_m: -5}\n")
    out = _gustpipe("validate", str(bad))
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 2
    assert any("flight.tas_mps: must be >= 30" in line for line in lines)
    assert any("flight.altitude_m: must be >= 0" in line for line in lines)
    assert "Traceback" not in out.stderr


def test_cli_schema_is_json():
    out = _gustpipe("schema")
    assert out.returncode == 0
    schema = json.loads(out.stdout)
    assert "flight" in schema["properties"]


@pytest.mark.parametrize(
    "content", ["name: x\nflight: {tas_mps: 5}\n", "", "name: [", "name: x\nbogus: 1\n"]
)
def test_cli_run_bad_input_exit_2_and_no_folder(tmp_path, content):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(content)
    out = _gustpipe("run", str(scenario), "--out", str(tmp_path / "runs" / "x"), cwd=tmp_path)
    assert out.returncode == 2
    assert len(out.stderr.strip().splitlines()) == 1
    assert "Traceback" not in out.stderr
    assert not (tmp_path / "runs").exists() or not any((tmp_path / "runs").iterdir())


def test_cli_unknown_option_exit_2():
    out = _gustpipe("run", "--frobnicate")
    assert out.returncode == 2
