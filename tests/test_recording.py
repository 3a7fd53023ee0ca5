"""The rerun recording of a run, read back from the .rrd: entity paths, sample counts, timelines,
values, the spectra drawn as static 2-D plots, and the saved layout (blueprint)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from rerun.chunk import RrdReader

from pipeline.outputs.recording import (
    GUST_COLUMNS,
    MEASURED_COLUMNS,
    POSE_RATE_HZ,
    _layout,
    entity_path,
    read_entity_counts,
    read_panel_titles,
    unit_of,
    write_recording,
)

REPO = Path(__file__).resolve().parent.parent

#: Panels the Overview must show without a click (issue 20), each title with its unit.
OVERVIEW = (
    "Gust at the vane w_g [m/s]",
    "Vane angle α_vane [rad]",
    "Pitch rate q [rad/s]",
    "CG acceleration a, recorded [m/s²]",
    "CG acceleration a, analysed [m/s²]",
    "P_ww, gust [(m/s)²/Hz]",
    "P_aa, acceleration [(m/s²)²/Hz]",
    "Gain |A| [(m/s²)/(m/s)]",
    "Phase φ [rad]",
    "Coherency γ² [-]",
    "Error bounds R, R_total [-]",
    "Airplane, path, gust along it [m]",
    "Altitude h [m]",
    "True airspeed [m/s]",
)


def _timeseries(n: int = 400, fs: float = 100.0) -> pd.DataFrame:
    rng = np.random.default_rng(5)
    t = np.arange(n) / fs
    columns = {"t_s": t}
    for name in ("altitude_m", "tas_mps", "theta_true_rad", "phi_rad", "q_true_radps",
                 "accel_up_true_mps2", "alpha_true_rad", "accel_up_hp_mps2", "accel_up_ref_mps2",
                 "w_gust_vane_ref_mps", "gust_hook_alphadot_rad_s", *GUST_COLUMNS,
                 *MEASURED_COLUMNS):  # fmt: skip
        columns[name] = rng.normal(size=n)
    columns["altitude_m"] = 580.0 + np.cumsum(rng.normal(size=n)) * 0.01
    columns["tas_mps"] = 75.0 + 0.1 * rng.normal(size=n)
    return pd.DataFrame(columns)


#: Rows of the synthetic spectra that test what is never drawn as an estimate.
NOT_VALID_ROW, NEGATIVE_ROW, ABOVE_ONE_ROW = 30, 35, 40


def _spectra(n: int = 51) -> pd.DataFrame:
    f_hz = np.arange(n) * 0.5
    rng = np.random.default_rng(7)
    data = {"f_hz": f_hz, "omega_radpm": 2 * np.pi * f_hz / 75.0}
    for name in ("p_ww", "p_aa", "gain", "io_ratio", "gain_reference"):
        data[name] = 10.0 ** rng.uniform(-3, 0, size=n)
    data["phase_rad"] = rng.uniform(-2.0, 2.0, size=n)
    data["coherency"] = rng.uniform(0.1, 0.9, size=n)
    data["rel_error"] = rng.uniform(0.05, 0.5, size=n)
    data["rel_error_total"] = data["rel_error"] * 1.3
    data["valid"] = np.ones(n, dtype=bool)
    data["valid"][NOT_VALID_ROW] = False  # a substitute value: plausible, but not an estimate
    data["p_ww"][NEGATIVE_ROW] = -1e-3  # outside the physical range: never drawn
    data["coherency"][ABOVE_ONE_ROW] = 1.2
    return pd.DataFrame(data)


def _static(path: Path, entity: str, column: str) -> list:
    """The last static value of one component column of an entity."""
    for chunk in RrdReader(str(path)).stream():
        if chunk.entity_path == entity and chunk.is_static:
            batch = chunk.to_record_batch()
            if column in batch.schema.names:
                return batch.column(column).to_pylist()[-1]
    raise KeyError(f"{entity} {column}")


def _scalars(path: Path, entity: str) -> tuple[np.ndarray, np.ndarray]:
    """(sim_time [ns], values) of one scalar entity, in time order, from every chunk."""
    index, values = [], []
    for chunk in RrdReader(str(path)).stream():
        if chunk.entity_path != entity or chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        names = batch.schema.names
        index.append(np.asarray(batch.column(names.index("sim_time")).cast("int64")))
        scalars = batch.column(names.index("Scalars:scalars")).to_pylist()
        values.append(np.array([v[0] for v in scalars], dtype=float))
    index, values = np.concatenate(index), np.concatenate(values)
    order = np.argsort(index)
    return index[order], values[order]


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    path = tmp_path_factory.mktemp("rrd") / "recording.rrd"
    timeseries, spectra = _timeseries(), _spectra()
    write_recording(path, timeseries, spectra, recording_id="test-recording",
                    recording_name="case-a")  # fmt: skip
    return path, timeseries, spectra


def test_every_channel_is_an_entity_with_one_row_per_sample(recording):
    path, timeseries, _ = recording
    counts = read_entity_counts(path)
    n = len(timeseries)
    for column in timeseries.columns.drop("t_s"):
        assert counts["/" + entity_path(column)] == n, column
    # truth, measured, gusts and the airframe's hooks each under their own root
    assert {f"/measured/{c}" for c in MEASURED_COLUMNS} <= set(counts)
    assert {"/gust/wing_true_mps", "/gust/vane_true_mps", "/gust/tail_true_mps",
            "/gust/reconstructed_mps", "/gust/vane_true_processed_mps"} <= set(counts)  # fmt: skip
    assert "/airframe/gust_hook_alphadot_rad_s" in counts
    # the reconstruction error against the truth processed alike is a series of its own
    np.testing.assert_allclose(
        _scalars(path, "/gust/reconstruction_error_mps")[1],
        timeseries["w_gust_est_mps"] - timeseries["w_gust_vane_ref_mps"],
        rtol=0, atol=1e-12,
    )  # fmt: skip
    # the airplane's pose and the path moving past it: POSE_RATE_HZ out of the 100 Hz record
    step = round(100.0 / POSE_RATE_HZ)
    assert counts["/world/airplane"] == counts["/world/track"] == len(range(0, n, step))


def test_time_series_are_on_sim_time_and_the_spectra_are_static(recording):
    path, timeseries, _ = recording
    timelines, static = {}, set()
    for chunk in RrdReader(str(path)).stream():
        if chunk.is_static:
            static.add(chunk.entity_path)
        else:
            timelines.setdefault(chunk.entity_path, set()).update(chunk.timeline_names)
    # one timeline for everything that varies: no panel waits for a timeline switch
    assert set().union(*timelines.values()) == {"sim_time"}
    assert not any(entity.startswith("/spectra") for entity in timelines)
    assert {"/spectra/p_ww/p_ww", "/spectra/gain/gain", "/spectra/coherency/coherency",
            "/spectra/phase/phase", "/world/airplane/shape"} <= static  # fmt: skip
    index, values = _scalars(path, "/gust/vane_true_mps")
    # rerun stores durations in integer nanoseconds (truncated): within 1 ns of t_s
    np.testing.assert_allclose(index, timeseries["t_s"].to_numpy() * 1e9, rtol=0, atol=1.0)
    np.testing.assert_array_equal(values, timeseries["w_gust_vane_true_mps"].to_numpy())


def _drawn(path: Path, entity: str) -> np.ndarray:
    """Every 2-D point an entity draws (line strips and isolated points)."""
    points = []
    for chunk in RrdReader(str(path)).stream():
        if chunk.is_static and chunk.entity_path in (entity, entity + "/isolated"):
            batch = chunk.to_record_batch()
            for column in ("LineStrips2D:strips", "Points2D:positions"):
                if column in batch.schema.names:
                    for row in batch.column(column).to_pylist():
                        for item in row:
                            points += item if column.startswith("Line") else [item]
    return np.asarray(points, dtype=float).reshape(-1, 2)


@pytest.mark.parametrize(
    ("plot", "column", "y_log"),
    [("p_ww", "p_ww", True), ("gain", "gain", True), ("coherency", "coherency", False)],
)
def test_spectra_plots_draw_the_valid_physical_values_on_log_frequency(
    recording, plot, column, y_log
):
    path, _, spectra = recording
    rows = spectra[spectra["f_hz"] > 0]
    values = rows[column].to_numpy()
    physical = (values > 0) & ((values <= 1) if column == "coherency" else True)
    expected = rows[rows["valid"].to_numpy() & physical]
    drawn = _drawn(path, f"/spectra/{plot}/{plot}")
    assert len(drawn) == len(expected)
    # scene x is affine in log10 f; scene y affine in log10 value (or the value), downward
    x = np.log10(expected["f_hz"].to_numpy())
    y = expected[column].to_numpy()
    y = np.log10(y) if y_log else y
    order = np.lexsort((drawn[:, 1], drawn[:, 0]))
    for scene, data, sign in ((drawn[order, 0], x, 1), (drawn[order, 1], y, -1)):
        data = data[np.lexsort((y, x))]
        slope, intercept = np.polyfit(data, scene, 1)
        assert np.sign(slope) == sign
        # float32 scene coordinates: ~1e-7 relative of a ~100-unit plot
        np.testing.assert_allclose(scene, slope * data + intercept, rtol=0, atol=1e-3)
    # the row that is not valid appears only as a 'not valid' marker, never on the estimate
    substitute = _drawn(path, f"/spectra/{plot}/{plot}_not_valid")
    assert len(substitute) == 1
    assert not np.isclose(drawn[:, 0], substitute[0, 0]).any()
    # the control: the synthetic data do hold an out-of-range value for P_ww and γ²
    assert len(expected) == len(rows) - (1 if column == "gain" else 2)


def test_the_overview_shows_one_quantity_per_panel_each_with_its_unit(recording):
    path, timeseries, _ = recording
    shown = read_panel_titles(path, shown_only=True)
    assert set(OVERVIEW) <= set(shown)
    every = read_panel_titles(path)
    assert len(every) == len(set(every))
    for title in every:
        assert re.search(r"\[[^\]]+\]$", title) or title.startswith("Notes"), title
    layout = _layout([*timeseries.columns, "gust/reconstruction_error_mps"])
    panels = [*layout.overview_left, *layout.overview_right, *layout.states,
              *layout.gust_field, *layout.other]  # fmt: skip
    for panel in panels:  # every line of a panel in the panel's unit
        units = {unit_of(series.entity) for series in panel.series}
        assert units == {panel.title.rsplit("[", 1)[1].rstrip("]")}, panel.title
    # the airframe's gust hooks are not in any Overview panel
    overview = {s.entity for p in (*layout.overview_left, *layout.overview_right) for s in p.series}
    assert not any(entity.startswith("airframe/") for entity in overview)
    assert "airframe/gust_hook_alphadot_rad_s" in {s.entity for p in layout.gust_field for s in p.series}  # fmt: skip


def test_an_older_run_without_processed_truth_says_so(tmp_path):
    timeseries = _timeseries().drop(columns=["w_gust_vane_ref_mps", "accel_up_ref_mps2"])
    path = tmp_path / "old.rrd"
    write_recording(path, timeseries)
    notes = _static(path, "/notes", "TextDocument:text")[0]
    assert "no `w_gust_vane_ref_mps`" in notes and "RAW true vane gust" in notes
    assert "/gust/reconstruction_error_mps" not in read_entity_counts(path)


def test_the_run_folder_recording_covers_the_run(tmp_path):
    from pipeline.experiments.gust import run_scenario
    from pipeline.outputs.runfolder import write_run_folder
    from pipeline.scenario import parse_scenario

    data = yaml.safe_load((REPO / "scenarios" / "tr89" / "580m_a.yaml").read_text())
    data.update(duration_s=3.0, outputs={"figures": False, "recording": True})
    data["analysis"]["error_budget"] = {"enabled": False}
    data["analysis"]["spectral"]["lags"] = 50
    result = run_scenario(parse_scenario(data))
    run = write_run_folder(result, tmp_path / "run")
    path = run / "recording.rrd"
    counts = read_entity_counts(path)
    timeseries = pd.read_parquet(run / "timeseries.parquet")
    assert len(timeseries) == 300
    missing = [c for c in timeseries.columns.drop("t_s") if counts.get("/" + entity_path(c)) != 300]
    assert not missing
    # the truth processed like the measurement, and the ideal vane from the run's instruments
    assert counts["/gust/vane_true_processed_mps"] == counts["/truth/accel_up_ref_mps2"] == 300
    assert counts["/truth/alpha_vane_ideal_rad"] == 300
    assert set(OVERVIEW) <= set(read_panel_titles(path, shown_only=True))
    assert _static(path, "/__properties", "RecordingInfo:name") == [result.scenario.name]
    # the airframe's extra truth (spanwise strips, bending) is in the recording too
    assert counts["/gust/w_gust_wing_centreline_true_mps"] == 300
    assert counts["/truth/bending_modal_m"] == 300
