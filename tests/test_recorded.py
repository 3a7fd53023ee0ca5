"""Recorded flight data (issue 16): the round trip simulated run → ``gustpipe export`` (CSV in
degrees, g and knots) → ``experiment: recorded`` gives the run's numbers back; every kind of bad
data is one line and exit 2 with nothing written; the shipped example runs."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st
from rerun.chunk import RrdReader

from pipeline import cli, data
from pipeline.experiments.gust import run_scenario
from pipeline.experiments.recorded import parse_recorded_scenario, run_recorded
from pipeline.flight_record import (
    ACCEL_UNITS,
    ANGLE_UNITS,
    RATE_UNITS,
    SPEED_UNITS,
    DataConfig,
    RecordError,
    read_record,
)
from pipeline.outputs.recording import read_entity_counts, read_panel_titles
from pipeline.outputs.runfolder import write_run_folder
from pipeline.scenario import parse_scenario

# a cheap TR-89 case: rigid airframe, 1-D field, no figures (the analysis is the default's)
SIMULATED = {
    "name": "roundtrip",
    "flight": {"altitude_m": 580, "tas_mps": 75.0, "engine_rpm": 2750, "ground_elevation_m": 250},
    "duration_s": 15.0,
    "settle_s": 5.0,
    "seed": 16,
    "atmosphere": {"turbulence": {"model": "von_karman", "sigma_w_mps": 1.088}},
    "instruments": {"preset": "tr89"},
    "analysis": {"reconstruction": "eq1", "error_budget": {"enabled": False}},
    "outputs": {"figures": False, "recording": False},
}
# the numbers the issue asks back, and the tolerance: degrees, g and knots are multiplications
# by constants, written with Python's shortest round-trip repr, so each sample comes back within
# an ulp or two; through the estimator that stays below 1e-11 (measured 8e-12 at worst, the phase)
COMPARED = ("gain", "phase_rad", "coherency", "rel_error", "rel_error_total", "p_ww", "p_aa")
RELATIVE = 1e-9


@pytest.fixture(scope="module")
def round_trip(tmp_path_factory):
    work = tmp_path_factory.mktemp("roundtrip")
    run_dir = write_run_folder(run_scenario(parse_scenario(SIMULATED)), work / "run")
    out = work / "export" / "flight.csv"
    out.parent.mkdir()
    assert cli.main(["export", str(run_dir), "--format", "csv", "--units", "deg-g-kt",
                     "--out", str(out)]) == 0  # fmt: skip
    recorded_dir = work / "recorded"
    assert cli.main(["run", str(out.with_suffix(".yaml")), "--out", str(recorded_dir)]) == 0
    return run_dir, out, recorded_dir


def _relative(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert np.array_equal(np.isnan(a), np.isnan(b))
    finite = np.isfinite(a)
    return float(np.max(np.abs(a[finite] - b[finite]) / np.maximum(np.abs(a[finite]), 1e-300)))


def _same(a, b):
    """Equal structures: text, counts and flags exactly, real numbers to :data:`RELATIVE`."""
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for key in a:
            _same(a[key], b[key])
    elif isinstance(a, list):
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            _same(x, y)
    elif isinstance(a, float):
        assert math.isclose(a, b, rel_tol=RELATIVE, abs_tol=1e-300), (a, b)
    else:
        assert a == b


def test_export_writes_only_the_tape_in_the_units_asked(round_trip):
    run_dir, out, _ = round_trip
    text = out.read_text()
    assert text.startswith("# SIMULATED DATA, not a flight")
    table = pd.read_csv(out, comment="#")
    assert list(table.columns) == ["time_s", "alpha_vane_deg", "pitch_rate_degps", "accel_up_g",
                                   "tas_kt"]  # fmt: skip
    tape = pd.read_parquet(run_dir / "tape.parquet")
    assert len(table) == len(tape) == 2000  # settling (5 s) and record (15 s) at 100 Hz
    assert table["time_s"].iloc[0] == -5.0
    np.testing.assert_allclose(np.deg2rad(table["alpha_vane_deg"]), tape["alpha_vane_rad"],
                               rtol=1e-15)  # fmt: skip
    np.testing.assert_allclose(table["accel_up_g"] * 9.80665, tape["accel_up_mps2"], rtol=1e-15)
    np.testing.assert_allclose(table["tas_kt"], 75.0 * 3600 / 1852, rtol=1e-15)
    scenario = yaml.safe_load(out.with_suffix(".yaml").read_text())
    assert scenario["experiment"] == "recorded"
    assert scenario["data"]["segment_s"] == [0.0, 15.0]
    assert scenario["geometry"] == {"vane_arm_m": 4.46, "vane_to_wing_m": 4.63,
                                    "vane_upwash_factor": 0.1}  # fmt: skip


def test_round_trip_gives_the_simulated_numbers(round_trip):
    run_dir, _, recorded_dir = round_trip
    simulated = pd.read_parquet(run_dir / "spectra.parquet")
    recorded = pd.read_parquet(recorded_dir / "spectra.parquet")
    np.testing.assert_array_equal(simulated["f_hz"], recorded["f_hz"])
    np.testing.assert_array_equal(simulated["valid"], recorded["valid"])
    for column in COMPARED:
        assert _relative(simulated[column], recorded[column]) < RELATIVE, column
    # the truth's reference columns stay with the simulated run
    assert "gain_reference" in simulated and "gain_reference" not in recorded
    pd.testing.assert_frame_equal(
        pd.read_parquet(run_dir / "counts.parquet"),
        pd.read_parquet(recorded_dir / "counts.parquet"),
    )
    a = json.loads((run_dir / "summary.json").read_text())
    b = json.loads((recorded_dir / "summary.json").read_text())
    for key in ("slope", "stderr", "coefficient"):
        assert math.isclose(a["slope"][key], b["slope"][key], rel_tol=RELATIVE), key
    assert a["counting"] == b["counting"]
    # the same prewhitening plan (filters, orders, reasons), its numbers to the same tolerance
    _same(a["spectral"]["prewhitening"], b["spectral"]["prewhitening"])
    _same(a["spectral"]["invalid"], b["spectral"]["invalid"])
    assert math.isclose(a["gust"]["sigma_w_est_mps"], b["gust"]["sigma_w_est_mps"], rel_tol=1e-12)
    # the timeseries holds the measured channels in SI and the gust, over the analysed record
    sim_ts = pd.read_parquet(run_dir / "timeseries.parquet")
    rec_ts = pd.read_parquet(recorded_dir / "timeseries.parquet")
    assert not [c for c in rec_ts.columns if "true" in c or c.endswith("_ref_mps")]
    difference = np.abs(sim_ts["w_gust_est_mps"] - rec_ts["w_gust_est_mps"]).max()
    assert difference < 1e-12 * sim_ts["w_gust_est_mps"].std()
    assert _relative(sim_ts["t_s"][1:], rec_ts["t_s"][1:]) < 1e-12


def test_control_a_wrong_geometry_breaks_the_round_trip(round_trip):
    # the comparison above can fail: the vane arm 10 cm off moves gain and phase well beyond 1e-9
    _, out, recorded_dir = round_trip
    document = yaml.safe_load(out.with_suffix(".yaml").read_text())
    document["geometry"]["vane_arm_m"] += 0.1
    result = run_recorded(parse_recorded_scenario(document, base_dir=out.parent))
    recorded = pd.read_parquet(recorded_dir / "spectra.parquet")
    assert _relative(recorded["gain"], result.tables["spectra"]["gain"]) > 1e-4


# -- bad data ---------------------------------------------------------------------------------
def _write_flight(folder: Path, n: int = 2000, fs: float = 100.0, **changes) -> Path:
    """A plausible recorded flight (deg, deg/s, g, kt) with a body-z accelerometer."""
    rng = np.random.default_rng(3)
    t = np.arange(n) / fs
    table = pd.DataFrame(
        {
            "t": t,
            "AOA": 2.5 + np.cumsum(rng.normal(0, 0.05, n)) * 0.1,
            "Q": rng.normal(0, 0.5, n),
            "AZ": -1.0 + rng.normal(0, 0.05, n),
            "TAS": 146.0 + rng.normal(0, 0.2, n),
        }
    )
    for column, edit in changes.items():
        table[column] = edit(table[column].to_numpy().copy())
    path = folder / "flight.csv"
    table.to_csv(path, index=False)
    return path


def _scenario(folder: Path, **data_changes) -> Path:
    document = {
        "experiment": "recorded",
        "name": "my-flight",
        "data": {
            "file": "flight.csv",
            "time": {"column": "t", "unit": "s"},
            "channels": {
                "alpha_vane": {"column": "AOA", "unit": "deg"},
                "pitch_rate": {"column": "Q", "unit": "deg/s"},
                "accel_up": {"column": "AZ", "unit": "g", "sign": -1, "zero": "one_g"},
                "tas": {"column": "TAS", "unit": "kt"},
            },
            "segment_s": [2.0, 17.0],
            **data_changes,
        },
        "geometry": {"vane_arm_m": 4.46, "vane_to_wing_m": 4.63},
        "outputs": {"figures": False, "recording": False},
    }
    path = folder / "my_flight.yaml"
    path.write_text(yaml.safe_dump(document))
    return path


def _refused(capsys, tmp_path, scenario: Path, *needles: str) -> str:
    out = tmp_path / "runs" / "out"
    assert cli.main(["run", str(scenario), "--out", str(out)]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    assert not (tmp_path / "runs").exists()  # nothing written, not even the parent
    assert cli.main(["validate", str(scenario)]) == cli.EXIT_BAD_INPUT  # validate says the same
    assert capsys.readouterr().err.strip() == lines[0]
    return lines[0]


def test_control_the_good_flight_runs(tmp_path, capsys):
    _write_flight(tmp_path)
    out = tmp_path / "runs" / "out"
    assert cli.main(["run", str(_scenario(tmp_path)), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["data"]["segment_s"] == [2.0, 17.0]
    assert summary["data"]["accel_zero_removed_mps2"] == 9.80665
    timeseries = pd.read_parquet(out / "timeseries.parquet")
    assert len(timeseries) == 1500 and timeseries["t_s"].iloc[0] == 2.0
    # body-z sensor flipped and 1 g removed: an increment about zero
    assert abs(timeseries["accel_up_mps2"].mean()) < 0.05
    assert json.loads((out / ".gustpipe-output").read_text())["experiment"] == "recorded"


@pytest.mark.parametrize(
    "changes, data_changes, needles",
    [
        ({}, {"file": "nowhere.csv"}, ["data.file", "nowhere.csv", "no such file"]),
        ({}, {"file": "flight.txt"}, ["data.file", "unknown format"]),
        (
            {},
            {
                "channels": {
                    "alpha_vane": {"column": "AOA_DEG", "unit": "deg"},
                    "pitch_rate": {"column": "Q", "unit": "deg/s"},
                    "accel_up": {"column": "AZ", "unit": "g"},
                    "tas": {"column": "TAS", "unit": "kt"},
                }
            },
            ["data.channels.alpha_vane.column", "'AOA_DEG'", "columns: 't', 'AOA'"],
        ),
        (
            {},
            {
                "channels": {
                    "alpha_vane": {"column": "AOA", "unit": "grad"},
                    "pitch_rate": {"column": "Q", "unit": "deg/s"},
                    "accel_up": {"column": "AZ", "unit": "g"},
                    "tas": {"column": "TAS", "unit": "kt"},
                }
            },
            ["data.channels.alpha_vane.unit", "'rad'", "'deg'"],
        ),
        ({}, {"time": {"column": "t", "unit": "min"}}, ["data.time.unit"]),
        (
            {"t": lambda t: np.concatenate([t[:500], t[501:502], t[500:501], t[502:]])},
            {},
            ["data.time.column", "not increasing", "'t'"],
        ),
        (
            {"t": lambda t: np.concatenate([t[:500], t[499:500], t[501:]])},
            {},
            ["data.time.column", "duplicated time stamp", "'t'"],
        ),
        (
            {"t": lambda t: t + np.where(np.arange(t.size) >= 700, 0.002, 0.0)},
            {},
            ["data.time.column", "uneven sampling", "timing_tolerance"],
        ),
        (
            {
                "Q": lambda q: np.where(
                    (np.arange(q.size) >= 300) & (np.arange(q.size) < 303), np.nan, q
                )
            },
            {},
            ["data.channels.pitch_rate.column", "'Q'", "3 NaN", "bridge_gaps_s"],
        ),
        ({}, {"segment_s": [2.0, 25.0]}, ["data.segment_s", "outside the record"]),
        ({}, {"segment_s": [2.0, 3.0]}, ["analysis.spectral.lags", "too short"]),
        (
            {"AOA": lambda a: np.deg2rad(a) * 0 + 35.0},
            {},
            ["data.channels.alpha_vane.unit", "'AOA'", "is the unit right"],
        ),
    ],
    ids=[
        "missing-file",
        "format",
        "missing-column",
        "unknown-unit",
        "time-unit",
        "non-monotonic",
        "duplicated",
        "uneven",
        "nan-gap",
        "segment-outside",
        "too-short",
        "implausible-angle",
    ],  # fmt: skip
)
def test_bad_data_is_one_line_exit_2_nothing_written(
    tmp_path, capsys, changes, data_changes, needles
):
    _write_flight(tmp_path, **changes)
    _refused(capsys, tmp_path, _scenario(tmp_path, **data_changes), *needles)


def test_a_value_that_is_not_a_number_is_named(tmp_path, capsys):
    path = _write_flight(tmp_path)
    lines = path.read_text().splitlines()
    cells = lines[41].split(",")
    cells[2] = "n/a?"
    lines[41] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")
    _refused(capsys, tmp_path, _scenario(tmp_path), "data.channels.pitch_rate.column",
             "not a number", "data row 41", "'n/a?'")  # fmt: skip


def test_nan_gaps_bridged_only_when_asked_and_reported(tmp_path):
    gap = (np.arange(2000) >= 300) & (np.arange(2000) < 303)
    _write_flight(tmp_path, Q=lambda q: np.where(gap, np.nan, q))
    document = yaml.safe_load(_scenario(tmp_path, bridge_gaps_s=0.03).read_text())
    record = read_record(parse_recorded_scenario(document, tmp_path).data)
    assert record.provenance["bridged"] == {
        "pitch_rate": {"samples": 3, "gaps": 1, "longest_s": 0.03}
    }
    q = record.tape["q_radps"].to_numpy()
    np.testing.assert_allclose(q[300:303], np.interp([300, 301, 302], [299, 303], q[[299, 303]]))
    with pytest.raises(RecordError, match="longer than data.bridge_gaps_s = 0.02"):
        read_record(DataConfig.model_validate({**document["data"], "bridge_gaps_s": 0.02}),
                    tmp_path)  # fmt: skip


def test_sample_rate_instead_of_a_time_column_and_a_constant_airspeed(tmp_path):
    _write_flight(tmp_path)
    document = yaml.safe_load(_scenario(tmp_path).read_text())
    del document["data"]["time"]
    document["data"]["sample_rate_hz"] = 50.0
    document["data"]["segment_s"] = None
    document["data"]["channels"].pop("tas")
    document["data"]["channels"]["tas_mps"] = 80.0
    scenario = parse_recorded_scenario(document, tmp_path)
    record = read_record(scenario.data)
    assert record.sample_rate_hz == 50.0 and record.tas_mps == 80.0
    assert record.tape["t_s"].iloc[-1] == 1999 / 50.0
    document["data"]["channels"]["tas"] = {"column": "TAS", "unit": "kt"}
    with pytest.raises(ValueError, match="tas: give a tas channel or a constant tas_mps"):
        parse_recorded_scenario(document, tmp_path)


def test_what_needs_the_truth_or_the_sensor_model_is_refused(tmp_path):
    _write_flight(tmp_path)
    document = yaml.safe_load(_scenario(tmp_path).read_text())
    for analysis, needle in (
        ({"error_budget": {"enabled": True}}, "analysis.error_budget.enabled: a recorded run"),
        ({"reconstruction_correction": "invert_linear"}, "analysis.reconstruction_correction"),
        ({"vane_to_wing_m": 4.0}, "geometry.vane_to_wing_m"),
    ):
        with pytest.raises(ValueError, match=needle):
            parse_recorded_scenario({**document, "analysis": analysis}, tmp_path)
    with pytest.raises(ValueError, match="unknown field"):
        parse_recorded_scenario({**document, "instruments": {"preset": "tr89"}}, tmp_path)


@given(
    angle=st.sampled_from(sorted(ANGLE_UNITS)),
    rate=st.sampled_from(sorted(RATE_UNITS)),
    accel=st.sampled_from(sorted(ACCEL_UNITS)),
    speed=st.sampled_from(sorted(SPEED_UNITS)),
    sign=st.sampled_from([1, -1]),
    scale=st.floats(0.1, 10.0),
)
def test_the_reader_converts_every_unit_to_si(tmp_path_factory, angle, rate, accel, speed, sign,
                                              scale):  # fmt: skip
    folder = tmp_path_factory.mktemp("units")
    si = {"alpha": 0.02 * scale * np.sin(np.arange(64)), "q": 0.05 * scale * np.cos(np.arange(64)),
          "a": 0.3 * scale * np.sin(0.3 * np.arange(64)), "v": np.full(64, 30.0 + 10.0 * scale)}  # fmt: skip
    pd.DataFrame({"t": np.arange(64) / 100.0, "A": si["alpha"] / ANGLE_UNITS[angle],
                  "Q": si["q"] / RATE_UNITS[rate], "Z": sign * si["a"] / ACCEL_UNITS[accel],
                  "V": si["v"] / SPEED_UNITS[speed]}).to_csv(folder / "f.csv", index=False)  # fmt: skip
    config = DataConfig.model_validate({
        "file": str(folder / "f.csv"), "time": {"column": "t"},
        "channels": {"alpha_vane": {"column": "A", "unit": angle},
                     "pitch_rate": {"column": "Q", "unit": rate},
                     "accel_up": {"column": "Z", "unit": accel, "sign": sign, "zero": "none"},
                     "tas": {"column": "V", "unit": speed}}})  # fmt: skip
    tape = read_record(config).tape
    for column, values in (("alpha_vane_rad", si["alpha"]), ("q_radps", si["q"]),
                           ("accel_up_mps2", si["a"]), ("tas_mps", si["v"])):  # fmt: skip
        np.testing.assert_allclose(tape[column], values, rtol=1e-12, atol=1e-15)


# -- export refusals --------------------------------------------------------------------------
def test_export_refuses_what_it_cannot_or_must_not_write(round_trip, tmp_path, capsys):
    run_dir, out, _ = round_trip
    for argv, needle in (
        (["export", str(tmp_path)], "not a gustpipe run folder"),
        (["export", str(run_dir), "--out", str(out)], "exists; nothing written"),
        (
            ["export", str(run_dir), "--format", "parquet", "--out", str(tmp_path / "x.csv")],
            "must end in .parquet",
        ),  # fmt: skip
    ):
        assert cli.main(argv) == cli.EXIT_BAD_INPUT
        err = capsys.readouterr().err.strip()
        assert needle in err and len(err.splitlines()) == 1, err
    older = tmp_path / "older"  # a run folder written before runs kept their tape
    shutil.copytree(run_dir, older)
    (older / "tape.parquet").unlink()
    assert cli.main(["export", str(older), "--out", str(tmp_path / "x.csv")]) == 2
    assert "no tape.parquet" in capsys.readouterr().err
    shutil.rmtree(older)
    with pytest.raises(SystemExit) as stopped:  # argparse's usage errors are exit 2 too
        cli.main(["export", str(run_dir), "--format", "hdf5"])
    assert stopped.value.code == cli.EXIT_BAD_INPUT
    assert "invalid choice: 'hdf5'" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


# -- the shipped example ----------------------------------------------------------------------
def test_the_shipped_example_runs_with_figures_and_recording(tmp_path, monkeypatch):
    (example,) = [s for s in data.shipped_scenarios() if s.kind == "recorded"]
    assert example.companions == ("tr89_580m_minute.csv",)
    csv = example.path.parent / example.companions[0]
    assert csv.read_text().startswith("# SIMULATED DATA, not a flight")
    monkeypatch.chdir(tmp_path)  # the relative data.file is the scenario's, not the cwd's
    assert cli.main(["run", str(example.path)]) == 0
    run = tmp_path / "runs" / example.name
    summary = json.loads((run / "summary.json").read_text())
    assert summary["data"]["rows"] == 6000 and summary["data"]["sample_rate_hz"] == 100.0
    assert summary["data"]["record_s"] == [-5.0, 55.0]
    assert -1.8 < summary["slope"]["slope"] < -1.3  # a 55 s von Kármán record (f^-5/3 in band)
    assert {p.name for p in (run / "figures").iterdir()} == {
        "fig5_response.png", "counting_distributions.png", "deadband_study.png",
        "time_history.png"}  # fmt: skip
    counts = read_entity_counts(run / "recording.rrd")
    assert counts["/gust/reconstructed_mps"] == 5500
    measured = ("alpha_vane_rad", "q_radps", "accel_up_mps2", "accel_up_hp_mps2")
    assert {f"/measured/{c}" for c in measured} <= set(counts)
    # the record's airspeed is a measurement, and nothing is filed as a truth
    assert counts["/measured/tas_mps"] == 5500
    assert not [entity for entity in counts if entity.startswith("/truth/")], counts
    titles = read_panel_titles(run / "recording.rrd", shown_only=True)
    assert "True airspeed [m/s]" in titles
    index = []  # the reconstructed gust is on the file's own clock: 0 … 54.99 s
    for chunk in RrdReader(str(run / "recording.rrd")).stream():
        if chunk.entity_path == "/gust/reconstructed_mps" and not chunk.is_static:
            batch = chunk.to_record_batch()
            index.append(np.asarray(batch.column("sim_time").cast("int64")))
    index = np.sort(np.concatenate(index)) * 1e-9
    assert len(index) == 5500 and index[0] == 0.0 and abs(index[-1] - 54.99) < 1e-9
    # copied out, the data file lands beside the scenario and the copy runs where it lands
    assert cli.main(["scenarios", "copy", example.name, str(tmp_path / "mine")]) == 0
    assert sorted(p.name for p in (tmp_path / "mine").iterdir()) == [
        "tr89_580m_minute.csv", "tr89_580m_minute.yaml"]  # fmt: skip
    assert cli.main(["validate", str(tmp_path / "mine" / "tr89_580m_minute.yaml")]) == 0
