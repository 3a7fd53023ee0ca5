"""gustpipe run: the run folder contract, atomic writing, exit codes, reproducibility."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pipeline.experiments.gust import run_scenario
from pipeline.outputs.runfolder import write_run_folder
from pipeline.scenario import load_scenario, parse_scenario

REPO = Path(__file__).resolve().parent.parent
EXAMPLE = REPO / "scenarios" / "examples" / "one_minus_cosine.yaml"


def _gustpipe(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "pipeline.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=600,
    )


def test_run_writes_contract_files(tmp_path):
    out = _gustpipe("run", str(EXAMPLE), "--out", str(tmp_path / "run"))
    assert out.returncode == 0, out.stderr
    run = tmp_path / "run"
    for name in ("scenario.yaml", "timeseries.parquet", "summary.json"):
        assert (run / name).is_file()
    series = pd.read_parquet(run / "timeseries.parquet")
    scenario = load_scenario(run / "scenario.yaml")  # the written-back scenario is valid
    assert len(series) == round(scenario.duration_s * scenario.sample_rate_hz)
    assert series["t_s"].iloc[1] - series["t_s"].iloc[0] == pytest.approx(0.01)
    for column in ("t_s", "w_gust_true_mps", "w_gust_vane_true_mps", "tas_mps", "altitude_m"):
        assert column in series
    summary = json.loads((run / "summary.json").read_text())
    assert summary["trim"]["converged"] is True
    assert summary["seed"] == 1
    assert summary["versions"]["jsbsim"] == "1.3.3"
    assert set(summary["wall_time_s"]) >= {"atmosphere", "flight"}
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left


def test_same_scenario_bit_identical_timeseries(tmp_path):
    scenario = load_scenario(EXAMPLE)
    first = write_run_folder(run_scenario(scenario), tmp_path / "a")
    second = write_run_folder(run_scenario(scenario), tmp_path / "b")
    assert (first / "timeseries.parquet").read_bytes() == (
        second / "timeseries.parquet"
    ).read_bytes()


def test_failed_run_exit_1_and_no_folder(tmp_path):
    scenario = tmp_path / "s.yaml"
    scenario.write_text(
        "name: too-fast\nflight: {altitude_m: 6000, tas_mps: 150}\nduration_s: 2\n"
        "analysis: {spectral: {lags: 20}}\n"
    )
    out = _gustpipe("run", str(scenario), "--out", str(tmp_path / "runs" / "too-fast"))
    assert out.returncode == 1
    assert "trim failed" in out.stderr
    assert "Traceback" not in out.stderr
    assert not (tmp_path / "runs" / "too-fast").exists()
    assert not list((tmp_path / "runs").glob(".*"))


def test_rerun_replaces_existing_folder(tmp_path):
    scenario = parse_scenario(
        {
            "name": "calm",
            "duration_s": 2.0,
            "settle_s": 0.0,
            "analysis": {"spectral": {"lags": 20}, "error_budget": {"enabled": False}},
            "outputs": {"figures": False, "recording": False},
        }
    )
    target = tmp_path / "calm"
    write_run_folder(run_scenario(scenario), target)
    (target / "stale.txt").write_text("from an older run")
    write_run_folder(run_scenario(scenario), target)
    assert not (target / "stale.txt").exists()
    assert (target / "summary.json").is_file()


def test_write_failure_leaves_nothing(tmp_path, monkeypatch):
    scenario = parse_scenario(
        {
            "name": "calm",
            "duration_s": 2.0,
            "settle_s": 0.0,
            "analysis": {"spectral": {"lags": 20}, "error_budget": {"enabled": False}},
            "outputs": {"figures": False, "recording": False},
        }
    )
    result = run_scenario(scenario)

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr("pipeline.outputs.runfolder.write_parquet", broken)
    with pytest.raises(OSError):
        write_run_folder(result, tmp_path / "calm")
    assert list(tmp_path.iterdir()) == []


def test_write_parquet_round_trips_every_column_kind_and_is_reproducible(tmp_path):
    from pipeline.outputs.runfolder import write_parquet

    rng = np.random.default_rng(3)
    frame = pd.DataFrame(
        {
            "distribution": ["maxima", "minima", "maxima", "peaks"] * 25,
            "counter": pd.array([1, None, 3, 4] * 25, dtype="Int64"),
            "gust_mps": rng.standard_normal(100),
            "with_nan": np.where(np.arange(100) % 7 == 0, np.nan, 1.5),
        }
    )
    write_parquet(frame, tmp_path / "a.parquet")
    write_parquet(frame, tmp_path / "b.parquet")
    assert (tmp_path / "a.parquet").read_bytes() == (tmp_path / "b.parquet").read_bytes()
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "a.parquet"), frame)
    import pyarrow.parquet as pq

    # dictionary pages for the text column only (floats are all distinct: no use)
    column_chunks = pq.ParquetFile(tmp_path / "a.parquet").metadata.row_group(0)
    encodings = {
        column_chunks.column(j).path_in_schema: column_chunks.column(j).encodings
        for j in range(column_chunks.num_columns)
    }
    assert any("DICTIONARY" in e for e in encodings["distribution"])
    assert not any("DICTIONARY" in e for e in encodings["gust_mps"])
