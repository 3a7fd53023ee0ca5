"""Issue 14 on the real pipeline: no impossible value in any output of the eight TR-89 cases, the
bending peak present in every P_aa, processing disclosed, `full` processes the acceleration as
it processes the gust (phase against the linear reference), figures like with like.

The TR-89 cases run as shipped (15 s records, the report's analysis); figures and recordings are
off except for the one case whose figures are checked. The bending mode is tested at the
shipped damping (``auto``: derived, ζ = 0.070–0.075 over the eight cases) and at ζ = 0.03 (the
structural-only value the first round typed in: a sharper peak).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from pipeline.analysis import spectral
from pipeline.experiments import gust as gust_experiment
from pipeline.flight import STATIONS, Stations
from pipeline.reconstruct import apply_highpass
from pipeline.scenario import load_scenario, parse_scenario

ROOT = Path(__file__).resolve().parent.parent
CASES = sorted((ROOT / "scenarios" / "tr89").glob("*.yaml"))
BENDING_BAND_HZ = (5.5, 7.5)


def _run(path, *, figures=False, damping=None, **changes):
    data = load_scenario(path).to_dict()
    data["outputs"] = {"figures": figures, "recording": False}
    if damping is not None:
        data["airframe"] = {**data["airframe"], "bending_damping_ratio": damping}
    data.update(changes)
    return gust_experiment.run_scenario(parse_scenario(data))


@pytest.fixture(scope="module")
def tr89_runs():
    runs = {path.stem: _run(path) for path in CASES}
    for name in ("180m_b", "1520m_a"):
        runs[f"{name} ζ=0.03"] = _run(ROOT / "scenarios" / "tr89" / f"{name}.yaml", damping=0.03)
    return runs


def _admissible(table, where):
    valid = table["valid"].to_numpy(dtype=bool)
    reason = table["invalid_reason"].to_numpy()
    assert np.all((reason == "") == valid), where
    p_ww, p_aa = table["p_ww"].to_numpy(), table["p_aa"].to_numpy()
    coherency = table["coherency"].to_numpy()
    stored = np.isfinite(p_ww) | np.isfinite(p_aa) | np.isfinite(coherency)
    # nothing impossible, valid or not: densities positive, 0 ≤ γ² ≤ 1, bounds ≥ 0
    assert np.all(p_ww[np.isfinite(p_ww)] > 0) and np.all(p_aa[np.isfinite(p_aa)] > 0), where
    finite = coherency[np.isfinite(coherency)]
    assert np.all((finite >= 0) & (finite <= 1)), where
    r, total = table["rel_error"].to_numpy(), table["rel_error_total"].to_numpy()
    assert np.all(r[np.isfinite(r)] >= 0) and np.all(r[np.isfinite(r)] < 1), where
    both = np.isfinite(r) & np.isfinite(total)
    assert np.all(total[both] >= r[both] - 1e-12) and np.all(total[both] < 1), where
    assert np.all(np.isfinite(total) <= np.isfinite(r)), where  # total only where R is defined
    # every valid row holds an estimate (NaN only where the row says why)
    assert np.all(np.isfinite(p_aa[valid]) & np.isfinite(p_ww[valid])), where
    assert stored.all(), where


def test_no_impossible_value_in_any_tr89_output(tr89_runs):
    for name, run in tr89_runs.items():
        _admissible(run.tables["spectra"], name)
        summary = run.summary
        json.dumps(summary, allow_nan=False)  # summary.json holds no NaN or inf
        spectral_summary = summary["spectral"]
        for channel in ("gust", "acceleration"):
            done = spectral_summary["prewhitening"][channel]
            assert done["filter"] and done["reason"], name
            # measured on a positive-window pilot: finite, never "inf"
            for key in ("dynamic_range_before", "dynamic_range_after"):
                assert done[key] is not None and math.isfinite(done[key]) and done[key] >= 1
            assert done["dynamic_range_after"] <= 100.0 or "no order" in done["reason"], name
        assert not any("inf" in w for w in spectral_summary["warnings"]), name
        invalid = spectral_summary["invalid"]
        assert invalid["count"] == int((~run.tables["spectra"]["valid"]).sum()), name
        for budget_key in ("linear_distortion", "residual"):
            assert summary["error_budget"][budget_key]["rms_mps"] >= 0


def test_bending_peak_is_finite_in_every_case(tr89_runs):
    for name, run in tr89_runs.items():
        table = run.tables["spectra"]
        f_hz, p_aa = table["f_hz"].to_numpy(), table["p_aa"].to_numpy()
        inside = (f_hz >= BENDING_BAND_HZ[0]) & (f_hz <= BENDING_BAND_HZ[1])
        index = np.flatnonzero(inside)[np.argmax(p_aa[inside])]
        peak = p_aa[index]
        assert np.isfinite(peak) and peak > 0, name
        assert peak > p_aa[index - 1] and peak > p_aa[index + 1], name  # a local maximum
        flanks = ((f_hz >= 4.0) & (f_hz <= 5.0)) | ((f_hz >= 8.5) & (f_hz <= 9.5))
        # the mode stands out of its flanks: measured 1.6–3.2× the larger flank at the derived
        # ζ ≈ 0.07 (15 s records: the flanks scatter by their n ≈ 14 degrees of freedom),
        # 5.6–8.2× at ζ = 0.03
        assert peak > (1.2 if "ζ=0.03" not in name else 4.0) * np.max(p_aa[flanks]), name


def test_control_the_unprotected_window_would_store_impossible_values(tr89_runs):
    # what the issue saw: the raw W2 estimate of the same records goes negative and above 1
    run = tr89_runs["180m_b"]
    series = run.timeseries
    plain = spectral.akaike(
        series["w_gust_est_mps"].to_numpy(),
        series["accel_up_hp_mps2"].to_numpy(),
        0.01,
        lags=100,
        prewhiten=False,
    )
    assert np.count_nonzero(~plain.valid) > 0
    assert any("Parzen" in reason for reason in plain.invalid_reason)


def test_figures_are_like_with_like_and_over_the_analysis_band():
    run = _run(CASES[[p.stem for p in CASES].index("180m_b")], figures=True)
    fig5 = run.figures["fig5_response"]
    axes = fig5.get_axes()
    band = run.scenario.analysis.slope_band_hz
    lo, hi = axes[0].get_xlim()
    assert lo >= 0.9 * band[0] and hi <= 1.1 * band[1]  # the analysis band, not 50 Hz
    for ax in axes:
        for line in ax.get_lines():
            y = np.asarray(line.get_ydata(), dtype=float)
            if ax.get_yscale() == "log":
                assert np.all(~np.isfinite(y) | (y > 0))
    coherency_axis = next(ax for ax in axes if "coherency" in ax.get_ylabel())
    for line in coherency_axis.get_lines():
        y = np.asarray(line.get_ydata(), dtype=float)
        assert np.all(~np.isfinite(y) | ((y >= 0) & (y <= 1)))
    # the invalid points are drawn hollow and named in the legend
    gain_axis = next(ax for ax in axes if ax.get_ylabel().startswith("gain"))
    assert any("valid = False" in t.get_text() for t in gain_axis.get_legend().get_texts())
    # time history: estimate against the truth through the same processing
    history = run.figures["time_history"]
    labels = [line.get_label() for ax in history.get_axes() for line in ax.get_lines()]
    assert any("same processing" in label for label in labels)
    series = run.timeseries
    estimate, same = series["w_gust_est_mps"], series["w_gust_vane_ref_mps"]
    raw = series["w_gust_vane_true_mps"]
    like, unlike = np.corrcoef(estimate, same)[0, 1], np.corrcoef(estimate, raw)[0, 1]
    assert like > 0.85 and like > unlike + 0.1, (like, unlike)  # 180 m b: 0.88 vs 0.73
    # the effects panel: absent when the scenario computes no effects (TR-89 cases)
    budget_axes = run.figures["error_budget"].get_axes()
    assert not any("Instrument effects" in ax.get_title() for ax in budget_axes)
    for ax in [*budget_axes, *history.get_axes()]:
        if ax.get_ylabel():
            assert "[" in ax.get_ylabel() and "]" in ax.get_ylabel(), ax.get_ylabel()
    # the counting figure: all seven distributions, 2 × 4, no empty grid slot
    counting_axes = run.figures["counting_distributions"].get_axes()
    assert len(counting_axes) == 8 and all(
        ax.get_visible() and ax.has_data() for ax in counting_axes
    )


def test_full_reconstruction_processes_the_acceleration_as_the_gust():
    # 240 s of 580 m flight; the gust uniform along the span so that coherency ≈ 1 and the phase
    # test sees the processing, not random error (σ_φ ≈ 0.01 rad at h = 200, n ≈ 110)
    path = ROOT / "scenarios" / "tr89" / "580m_a.yaml"
    data = load_scenario(path).to_dict()
    data["duration_s"] = 240.0
    data["atmosphere"]["turbulence"]["spanwise_strips"] = 1
    data["analysis"]["reconstruction"] = "full"
    data["analysis"]["spectral"]["lags"] = 200
    data["analysis"]["error_budget"] = {"enabled": False, "effects": False}
    data["outputs"] = {"figures": False, "recording": False}
    scenario = parse_scenario(data)
    run = gust_experiment.run_scenario(scenario)
    assert run.scenario.analysis.reconstruction_correction == "invert_linear"  # resolved
    series = run.timeseries
    delay_s = run.summary["spectral"]["vane_to_wing_delay_s"]
    stations = STATIONS.get(scenario.aircraft, Stations())
    resolved = scenario.resolved()

    def phase_error(accel):
        cross = spectral.akaike(
            series["w_gust_est_mps"].to_numpy(), accel, 0.01, lags=200
        ).remove_delay(delay_s)
        f_hz = cross.f_hz
        band = (f_hz >= 0.25 - 1e-9) & (f_hz <= 4.0 + 1e-9)
        reference = gust_experiment.reference_stage(
            resolved, stations, gust_experiment.gust_stage(resolved, stations), f_hz[band]
        ).remove_delay(delay_s)
        return f_hz[band], np.angle(np.exp(1j * (cross.phase_rad[band] - reference.phase_rad)))

    f_hz, error = phase_error(series["accel_up_hp_mps2"].to_numpy())
    assert np.max(np.abs(error)) <= 0.05, dict(zip(f_hz.round(2), error.round(3), strict=True))
    # control: the acceleration as it was processed before (causal high-pass, low-pass delay
    # kept) against the same gust: +0.46 / +0.26 / −0.28 / −0.68 rad at 0.25 / 0.5 / 2 / 4 Hz
    spec = scenario.instruments.resolve()
    causal = apply_highpass(series["accel_up_mps2"].to_numpy(), spec.highpass, 100.0)
    _, old_error = phase_error(causal)
    assert np.max(np.abs(old_error)) > 0.2
