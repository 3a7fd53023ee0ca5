"""Gust reconstruction: eq. (1) against a known truth, error signatures, the TR-89 error budget."""

from __future__ import annotations

import dataclasses
import inspect
import json
import re

import numpy as np
import pandas as pd
import pytest
from _synthetic_truth import synthetic_truth
from matplotlib.figure import Figure
from scipy import signal

from pipeline import instruments, reconstruct
from pipeline.instruments import EFFECT_FIELDS, IDEAL, TR89, HighpassSpec, measure
from pipeline.reconstruct import (
    TR89_HIGHPASS,
    apply_highpass,
    error_budget,
    reconstruct_eq1,
    reconstruct_full,
    reference_vane_gust,
    vane_to_wing_delay_s,
)

FS_HZ = 100.0
TAS_MPS = 75.0
ARM_M = 4.46
WING_AC_M = -0.17


@pytest.fixture(scope="module")
def truth() -> pd.DataFrame:
    return synthetic_truth(duration_s=60.0, sigma_w_mps=1.0, wing_ac_m=WING_AC_M, seed=21)


@pytest.fixture(scope="module")
def ideal_record(truth) -> pd.DataFrame:
    return measure(truth, IDEAL, FS_HZ, seed=0)


def sampled_truth_gust(truth, fs_hz=FS_HZ):
    gust = reference_vane_gust(truth, fs_hz, kind="sampled")
    return gust - gust.mean()


def band(values, fs_hz=FS_HZ, low_hz=0.1, high_hz=20.0):
    sos = signal.butter(4, [low_hz, high_hz], btype="bandpass", fs=fs_hz, output="sos")
    return signal.sosfiltfilt(sos, values)


def band_error_ratio(estimate, truth_gust, fs_hz=FS_HZ, trim_s=0.0):
    # trim_s drops the record ends before band-passing: a non-causal deconvolution is unreliable
    # within ~0.1 s of them, and the 0.1 Hz band edge would smear that over seconds
    keep = slice(int(trim_s * fs_hz), len(estimate) - int(trim_s * fs_hz))
    reference = band(truth_gust[keep], fs_hz)
    return np.std(band(estimate[keep], fs_hz) - reference) / np.std(reference)


def test_ideal_instruments_recover_the_vane_gust_within_2_percent(truth, ideal_record):
    gust = sampled_truth_gust(truth)
    eq1 = reconstruct_eq1(ideal_record, TAS_MPS, ARM_M, 0.0, None)
    full = reconstruct_full(ideal_record, TAS_MPS, ARM_M, 0.0, None, gravity_correction=False)
    assert band_error_ratio(eq1, gust) < 0.02
    assert band_error_ratio(full, gust) < 0.02


def test_lever_arm_term_and_acceleration_sign_are_needed(truth, ideal_record):
    gust = sampled_truth_gust(truth)
    right = band_error_ratio(reconstruct_eq1(ideal_record, TAS_MPS, ARM_M, 0.0, None), gust)
    no_arm = band_error_ratio(reconstruct_eq1(ideal_record, TAS_MPS, 0.0, 0.0, None), gust)
    flipped = ideal_record.assign(accel_up_mps2=-ideal_record["accel_up_mps2"])
    wrong_sign = band_error_ratio(reconstruct_eq1(flipped, TAS_MPS, ARM_M, 0.0, None), gust)
    # the synthetic pitch response makes l·θ̇ worth ~6 % of σ_w and ḣ ~50 %: both far above the
    # < 0.1 % of the right equation
    assert no_arm > 0.03 and no_arm > 20 * right
    assert wrong_sign > 0.3 and wrong_sign > 100 * right


@pytest.mark.parametrize(
    ("field", "bias", "slope"),
    [
        ("accel_bias_mps2", 0.05, 0.05),  # accelerometer bias b → +b·t
        ("gyro_bias_radps", 1.0e-3, -TAS_MPS * 1.0e-3),  # gyro bias ε → −U·ε·t
    ],
)
def test_bias_gives_its_ramp_before_the_highpass(truth, field, bias, slope):
    measured = measure(truth, dataclasses.replace(IDEAL, **{field: bias}), FS_HZ, 0)
    t_s = measured["t_s"].to_numpy()
    error = reconstruct_eq1(measured, TAS_MPS, ARM_M, 0.0, None) - sampled_truth_gust(truth)
    fitted_slope, intercept = np.polyfit(t_s, error, 1)
    # the ideal reconstruction's own error is ~1e-3 m/s, so the 60 s ramp (3–4.5 m/s) is clean
    assert fitted_slope == pytest.approx(slope, rel=0.005)
    assert np.std(error - (fitted_slope * t_s + intercept)) < 0.003
    # TR-89's 2nd-order high-pass turns the ramp into a decaying transient: gone after ~5 time
    # constants
    filtered = reconstruct_eq1(measured, TAS_MPS, ARM_M, 0.0, TR89_HIGHPASS)
    reference = apply_highpass(sampled_truth_gust(truth), TR89_HIGHPASS, FS_HZ)
    late = t_s > 30.0
    assert np.sqrt(np.mean((filtered - reference)[late] ** 2)) < 0.003


def test_time_misalignment_gives_2_one_minus_cos_error_spectrum():
    # recorded at the truth rate (200 Hz): at 100 Hz the aliased part of the vane signal would
    # add its own 2(1 − cos 2π(fs − f)τ)·S(fs − f) term
    fs_hz, delay_s = 200.0, 0.0043  # not a multiple of the sample or internal step
    truth = synthetic_truth(duration_s=60.0, sigma_w_mps=1.0, seed=22)
    aligned = measure(truth, IDEAL, fs_hz, 0)
    late_vane = measure(truth, dataclasses.replace(IDEAL, alpha_delay_s=delay_s), fs_hz, 0)
    error = reconstruct_eq1(late_vane, TAS_MPS, ARM_M, 0.0, None) - sampled_truth_gust(truth, fs_hz)
    vane_term = TAS_MPS * aligned["alpha_vane_rad"].to_numpy()
    f_hz, error_psd = signal.welch(error, fs=fs_hz, nperseg=1000)
    _, vane_psd = signal.welch(vane_term - vane_term.mean(), fs=fs_hz, nperseg=1000)
    predicted = 2.0 * (1.0 - np.cos(2.0 * np.pi * f_hz * delay_s)) * vane_psd
    # above 5 Hz the delay error dwarfs the ideal reconstruction's own (cross terms < 2 %)
    for low, high in ((5.0, 10.0), (10.0, 20.0), (20.0, 40.0), (40.0, 80.0)):
        in_band = (f_hz >= low) & (f_hz < high)
        ratio = error_psd[in_band].mean() / predicted[in_band].mean()
        assert ratio == pytest.approx(1.0, abs=0.02)


def _peak_lag_s(leading, lagging, fs_hz):
    correlation = signal.correlate(band(lagging), band(leading), mode="full")
    lags = signal.correlation_lags(len(lagging), len(leading))
    peak = int(np.argmax(correlation))
    before, at, after = correlation[peak - 1 : peak + 2]
    offset = 0.5 * (before - after) / (before - 2.0 * at + after)  # parabolic refinement
    return (lags[peak] + offset) / fs_hz


def test_vane_leads_the_wing_by_the_distance_over_airspeed(truth, ideal_record):
    estimate = reconstruct_eq1(ideal_record, TAS_MPS, ARM_M, 0.0, None)
    t_s = ideal_record["t_s"].to_numpy()
    wing = np.interp(t_s, truth["t_s"], truth["w_gust_true_mps"])
    expected = vane_to_wing_delay_s(ARM_M - WING_AC_M, TAS_MPS)
    assert expected == pytest.approx(4.63 / 75.0)
    # parabolic peak interpolation is good to ~0.05 sample (0.5 ms) on this broadband signal
    assert _peak_lag_s(estimate, wing, FS_HZ) == pytest.approx(expected, abs=1.0e-3)
    assert _peak_lag_s(estimate, sampled_truth_gust(truth), FS_HZ) == pytest.approx(0.0, abs=5e-4)


def test_vane_to_wing_delay_rejects_bad_input():
    with pytest.raises(ValueError, match="tas_mps"):
        vane_to_wing_delay_s(4.6, 0.0)
    with pytest.raises(ValueError, match="distance_m"):
        vane_to_wing_delay_s(float("nan"), 75.0)


def test_upwash_is_divided_out_with_the_calibrated_factor(truth):
    gust = sampled_truth_gust(truth)
    measured = measure(truth, IDEAL.with_effects(on=["upwash"]), FS_HZ, 0)
    epsilon = TR89.vane_upwash_factor
    for method in (reconstruct_eq1, reconstruct_full):
        calibrated = method(measured, TAS_MPS, ARM_M, epsilon, None)
        uncalibrated = method(measured, TAS_MPS, ARM_M, 0.0, None)
        assert band_error_ratio(calibrated, gust) < 0.005
        # forgetting ε scales the vane term U·α by 1.1: ~ε of the gust
        assert band_error_ratio(uncalibrated, gust) > 0.5 * epsilon


def test_full_variant_undoes_vane_dynamics_delay_and_gravity(truth):
    # at the truth rate: at 100 Hz the vane would fold its attenuated 50–100 Hz content into the
    # band, which no inverse at the folded frequency can restore
    fs_hz = 200.0
    gust = sampled_truth_gust(truth, fs_hz)
    dynamic_vane = dataclasses.replace(
        IDEAL.with_effects(on=["vane_dynamics"]), alpha_delay_s=0.0043
    )
    measured = measure(truth, dynamic_vane, fs_hz, 0)
    eq1 = band_error_ratio(reconstruct_eq1(measured, TAS_MPS, ARM_M, 0.0, None), gust, fs_hz)
    full = band_error_ratio(
        reconstruct_full(
            measured, TAS_MPS, ARM_M, 0.0, None, gravity_correction=False, compensate=dynamic_vane
        ),
        gust,
        fs_hz,
        trim_s=1.0,
    )
    assert full < 0.01 and eq1 > 0.1
    # gravity: a wandering attitude makes the accelerometer's g·Δcos θ term visible
    wandering = synthetic_truth(duration_s=60.0, slow_pitch_rms_rad=0.03, seed=23)
    gust = sampled_truth_gust(wandering)
    measured = measure(wandering, IDEAL.with_effects(on=["accel_gravity"]), FS_HZ, 0)
    eq1 = band_error_ratio(reconstruct_eq1(measured, TAS_MPS, ARM_M, 0.0, None), gust)
    full = band_error_ratio(reconstruct_full(measured, TAS_MPS, ARM_M, 0.0, None), gust)
    assert full < 0.5 * eq1


def test_apply_highpass_matches_the_analog_butterworth():
    fs_hz, t_s = 100.0, np.arange(6000) / 100.0
    corner = TR89_HIGHPASS.corner_hz
    for frequency_hz in (0.05, 0.1, 0.5):
        tone = np.sin(2 * np.pi * frequency_hz * t_s)
        out = apply_highpass(tone, TR89_HIGHPASS, fs_hz)
        settled = t_s > 40.0
        gain = np.sqrt(2.0 * np.mean(out[settled] ** 2))
        # 2nd-order Butterworth |H| = r²/√(1 + r⁴), r = f/fc
        ratio = frequency_hz / corner
        assert gain == pytest.approx(ratio**2 / np.sqrt(1 + ratio**4), rel=0.02)
        zero_phase = apply_highpass(
            tone, dataclasses.replace(TR89_HIGHPASS, zero_phase=True), fs_hz
        )
        middle = (t_s > 20.0) & (t_s < 40.0)
        fitted = np.polyfit(tone[middle], zero_phase[middle], 1)[0]  # in phase: a pure gain
        assert fitted == pytest.approx(ratio**4 / (1 + ratio**4), rel=0.03)
    # steady-state start: a constant (3 m/s) gives zero, to rounding (the sections amplify 1e-16)
    assert np.allclose(apply_highpass(np.full(500, 3.0), TR89_HIGHPASS, fs_hz), 0.0, atol=1e-9)
    assert apply_highpass(np.arange(10.0), None, fs_hz).mean() == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("sigma_w_mps", [0.6, 1.1])
def test_tr89_coherence_with_the_true_vane_gust(sigma_w_mps):
    # L = 762 m (TR-89's 1520 m case) puts the least power per σ_w at 10 Hz of the TR-89 heights
    truth = synthetic_truth(duration_s=60.0, sigma_w_mps=sigma_w_mps, scale_length_m=762.0, seed=24)
    budget = error_budget(truth, TR89, FS_HZ, 0, TAS_MPS, effects=False)
    assert budget.band_hz == (0.5, 10.0)
    # estimate standard error of γ² ≈ √2·γ(1 − γ²)/√n_seg ≈ 0.003 at γ² = 0.99 with 23
    # segments: 0.95 is far below
    assert budget.coherence_min_in_band > 0.95


def test_tr89_error_budget_reports_every_effect(truth):
    budget = error_budget(truth, TR89, FS_HZ, 0, TAS_MPS)
    names = [e.effect for e in budget.effects]
    assert set(names) == set(TR89.effects_on()) - {"highpass"}
    assert set(names) <= set(EFFECT_FIELDS)
    assert budget.highpass == TR89_HIGHPASS
    summary = json.loads(json.dumps(budget.to_dict(include_spectra=True)))
    assert summary["rms_error_mps"] == pytest.approx(budget.rms_error_mps)
    assert summary["rms_error_ratio"] == pytest.approx(budget.rms_error_mps / budget.sigma_w_mps)
    assert len(summary["spectra"]["f_hz"]) == len(budget.f_hz)
    assert list(budget.to_pandas().columns)[:4] == ["f_hz", "error_psd", "gust_psd", "coherence"]
    assert len(budget.effects_to_pandas()) == len(names)
    figure = budget.plot()
    assert isinstance(figure, Figure)
    # effects computed: the effects panel is there and filled
    effects_axis = next(ax for ax in figure.get_axes() if ax.get_title() == "Instrument effects")
    assert len(effects_axis.patches) == 2 * len(names)
    # the error spectrum integrates to the error variance (Welch is normalised per Hz)
    error = budget.w_gust_est_mps - budget.w_gust_ref_mps
    assert np.trapezoid(budget.error_psd, budget.f_hz) == pytest.approx(np.var(error), rel=0.1)
    # the un-filtered dynamics (vane, low-pass) dominate eq. (1)'s rms error; the full variant,
    # with the calibration, removes most of it
    by_name = {e.effect: e for e in budget.effects}
    assert by_name["lowpass"].rms_error_alone_mps > 2 * budget.rms_error_ideal_mps
    assert by_name["vane_dynamics"].rms_error_alone_mps > 2 * budget.rms_error_ideal_mps
    full = error_budget(truth, TR89, FS_HZ, 0, TAS_MPS, method="full", effects=False)
    assert full.rms_error_mps < 0.5 * budget.rms_error_mps


def test_error_budget_splits_linear_distortion_from_residual(truth):
    budget = error_budget(truth, TR89, FS_HZ, 0, TAS_MPS, effects=False)
    # the two parts add in power to the total, at every frequency and integrated
    np.testing.assert_allclose(
        budget.linear_psd + budget.residual_psd, budget.error_psd, rtol=1e-9, atol=1e-15
    )
    assert budget.rms_linear_mps**2 + budget.rms_residual_mps**2 == pytest.approx(
        budget.rms_spectral_mps**2, rel=1e-9
    )
    # Welch's taper: the spectral total is the time-domain rms within a few per cent
    assert budget.rms_spectral_mps == pytest.approx(budget.rms_error_mps, rel=0.1)
    # eq. (1) with the TR-89 chain: almost all of the error is the linear, known distortion
    # (vane lag, 20 Hz low-pass delay); the residual (noise, quantisation, aliasing) is small
    assert budget.rms_linear_mps > 5 * budget.rms_residual_mps
    # the chain's transfer function L: gain ≈ 1 in band, phase a lag growing with f
    in_band = (budget.f_hz >= 0.5) & (budget.f_hz <= 10.0)
    np.testing.assert_allclose(np.abs(budget.chain_response[in_band]), 1.0, atol=0.05)
    assert np.angle(budget.chain_response[budget.f_hz == 10.0][0]) < -0.5
    # controls: a pure linear filter is all linear; pure noise is all residual
    lowpass = error_budget(
        truth, IDEAL.with_effects(on=["lowpass"]), FS_HZ, 0, TAS_MPS, effects=False
    )
    assert lowpass.rms_residual_mps < 0.1 * lowpass.rms_linear_mps
    noisy = dataclasses.replace(IDEAL.with_effects(on=["vane_noise"]), vane_noise_asd_rad_rthz=2e-3)
    noise = error_budget(truth, noisy, FS_HZ, 0, TAS_MPS, effects=False)
    # (noise leaks into the estimated L by ≈ P_nn / n_segments: with 23 Welch averages the
    # "linear" part of pure noise is ≈ 1/√23 of the residual)
    assert noise.rms_residual_mps > 3 * noise.rms_linear_mps
    # the inversion: what invert_linear leaves is measured beside; in band it removes the
    # linear part nearly entirely and leaves the residual as it was
    inverted = budget.inverted
    assert inverted["rms_error_mps"] < 0.35 * budget.rms_error_mps
    assert inverted["rms_linear_in_band_mps"] < 0.1 * budget.rms_linear_in_band_mps
    assert inverted["rms_residual_in_band_mps"] == pytest.approx(
        budget.rms_residual_in_band_mps, rel=0.6
    )
    applied = error_budget(
        truth, TR89, FS_HZ, 0, TAS_MPS, effects=False, correction="invert_linear"
    )
    assert applied.rms_error_mps == pytest.approx(inverted["rms_error_mps"], rel=1e-9)
    assert applied.inverted is None and applied.correction == "invert_linear"
    summary = json.loads(json.dumps(budget.to_dict(), allow_nan=False))
    assert {"linear_distortion", "residual", "inverted"} <= set(summary)
    # no effects computed: no effects panel, and no empty grid slot
    figure = budget.plot()
    assert not any(ax.get_title() == "Instrument effects" for ax in figure.get_axes())
    assert all(ax.has_data() for ax in figure.get_axes())


def test_full_acceleration_gets_the_gusts_processing(truth):
    # the analysis acceleration of 'full' is the equalised accelerometer through the zero-phase
    # high-pass, as inside reconstruct_full; eq1 keeps the causal high-pass of the raw channel
    measured = measure(truth, TR89, FS_HZ, 0)
    eq1 = reconstruct.analysis_acceleration(measured, TR89, method="eq1")
    np.testing.assert_allclose(eq1, apply_highpass(measured["accel_up_mps2"], TR89.highpass, FS_HZ))
    full = reconstruct.analysis_acceleration(measured, TR89, method="full")
    true_accel = reconstruct.processed_truth(
        truth, TR89, FS_HZ, method="full", column="accel_up_true_mps2"
    )
    # equalised: the 30 Hz accelerometer's lag and the 20.8 ms low-pass delay are gone
    lag_of = {}
    for name, values in (("eq1", eq1), ("full", full)):
        reference = reconstruct.processed_truth(
            truth, TR89, FS_HZ, method=name, column="accel_up_true_mps2"
        )
        cross = signal.correlate(values - values.mean(), reference - reference.mean(), "full")
        lag_of[name] = np.argmax(cross) - (len(values) - 1)
    assert lag_of["eq1"] >= 2 and abs(lag_of["full"]) == 0
    assert np.std(full - true_accel) < 0.5 * np.std(eq1 - true_accel)


def test_a_filter_common_to_all_channels_cancels_against_the_recorder_reference(truth):
    # eq. (1) is linear, so the low-pass on every tape channel is the low-pass of the gust: the
    # 'recorder' reference (truth through the same analog filter) sees only eq. (1)'s own error
    lowpass_only = IDEAL.with_effects(on=["lowpass"])
    recorder = error_budget(
        truth, lowpass_only, FS_HZ, 0, TAS_MPS, reference="recorder", effects=False
    )
    bandlimited = error_budget(truth, lowpass_only, FS_HZ, 0, TAS_MPS, effects=False)
    assert recorder.rms_error_ratio < 0.01
    assert bandlimited.rms_error_ratio > 0.1  # its 20.8 ms delay and the cut above 20 Hz


def test_reconstruct_takes_everything_from_the_spec(truth):
    measured = measure(truth, TR89, FS_HZ, 1)
    np.testing.assert_array_equal(
        reconstruct.reconstruct(measured, TAS_MPS, TR89),
        reconstruct_eq1(measured, TAS_MPS, TR89.vane_arm_m, TR89.vane_upwash_factor, TR89_HIGHPASS),
    )
    with pytest.raises(ValueError, match="method"):
        reconstruct.reconstruct(measured, TAS_MPS, TR89, method="eq2")


def test_reconstruction_rejects_bad_input(ideal_record, truth):
    with pytest.raises(ValueError, match="tas_mps"):
        reconstruct_eq1(ideal_record, -75.0)
    with pytest.raises(ValueError, match="lacks column"):
        reconstruct_eq1(ideal_record.drop(columns="q_radps"), TAS_MPS)
    with pytest.raises(ValueError, match="upwash_factor"):
        reconstruct_full(ideal_record, TAS_MPS, upwash_factor=-1.0)
    with pytest.raises(ValueError, match="highpass"):
        reconstruct_eq1(ideal_record, TAS_MPS, highpass=0.1)
    with pytest.raises(ValueError, match="reference"):
        error_budget(truth, TR89, FS_HZ, 0, TAS_MPS, reference="exact")
    with pytest.raises(ValueError, match="kind"):
        reference_vane_gust(truth, FS_HZ, kind="recorder")  # needs the spec
    with pytest.raises(ValueError, match="order"):
        HighpassSpec(order=7)
    with pytest.raises(TypeError):
        reconstruct_eq1(ideal_record, TAS_MPS, lever_arm=4.46)


# ----------------------------------------------------------------------------- API hygiene

_MODULES = (instruments, reconstruct)


def _public_callables():
    for module in _MODULES:
        for name, obj in vars(module).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
                continue
            if inspect.isfunction(obj):
                yield f"{module.__name__}.{name}", obj
            elif inspect.isclass(obj):
                yield f"{module.__name__}.{name}", obj
                for method_name, method in vars(obj).items():
                    if inspect.isfunction(method) and not method_name.startswith("_"):
                        yield f"{module.__name__}.{name}.{method_name}", method


def _documented_names(doc: str) -> set[str]:
    names = set()
    for section in re.split(r"\n\s*(?=\w[\w ]*\n\s*-{3,})", doc):
        if re.match(r"\s*(Parameters|Attributes)\s*\n\s*-{3,}", section):
            for line in section.splitlines():
                match = re.match(r"^\s*([A-Za-z_][\w, ]*?)\s*:\s", line)
                if match:
                    names.update(n.strip() for n in match.group(1).split(","))
    return names


@pytest.mark.parametrize(("qualname", "obj"), list(_public_callables()), ids=lambda v: str(v))
def test_every_public_parameter_is_documented_and_no_kwargs_catch_all(qualname, obj):
    if inspect.isclass(obj):
        if dataclasses.is_dataclass(obj):
            expected = {f.name for f in dataclasses.fields(obj)}
            assert expected <= _documented_names(obj.__doc__ or ""), qualname
        return
    parameters = inspect.signature(obj).parameters
    assert not any(p.kind is p.VAR_KEYWORD for p in parameters.values()), qualname
    expected = {name for name in parameters if name != "self"}
    assert expected <= _documented_names(obj.__doc__ or ""), qualname
