"""Instrument models: geometry, dynamics, noise, vibration through the low-pass, config."""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest
from _synthetic_truth import synthetic_truth
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError
from scipy import signal

from pipeline import instruments
from pipeline.instruments import (
    EFFECT_FIELDS,
    IDEAL,
    MEASURED_COLUMNS,
    STANDARD_GRAVITY_MPS2,
    TR89,
    InstrumentsConfig,
    InstrumentSpec,
    measure,
    preset,
)

FS_HZ = 100.0
BESSEL = dataclasses.replace(TR89, lowpass_kind="bessel", lowpass_order=6, lowpass_corner_hz=15.0)


@pytest.fixture(scope="module")
def truth() -> pd.DataFrame:
    return synthetic_truth(duration_s=60.0, sigma_w_mps=1.0, roll_rms_rad=0.02, seed=11)


def only(effect: str, **changes) -> InstrumentSpec:
    """Ideal instruments with one TR-89 effect switched on."""
    return dataclasses.replace(IDEAL.with_effects(on=[effect]), **changes)


def vane_angle_brute_force(truth: pd.DataFrame, arm_m: float) -> np.ndarray:
    # the local flow at the boom tip written out component by component (body axes, z down)
    rows = truth.to_dict("list")
    out = []
    for u, w, q, th, ph, wg in zip(
        rows["u_body_mps"],
        rows["w_body_mps"],
        rows["q_true_radps"],
        rows["theta_true_rad"],
        rows["phi_rad"],
        rows["w_gust_vane_true_mps"],
        strict=True,
    ):
        gust_body = np.array([-np.sin(th), np.sin(ph) * np.cos(th), np.cos(ph) * np.cos(th)]) * (
            -wg
        )  # NED (0, 0, −w_g) into body axes
        tip_velocity = np.array([u, 0.0, w]) + np.cross([0.0, q, 0.0], [arm_m, 0.0, 0.0])
        relative = tip_velocity - gust_body
        out.append(np.arctan2(relative[2], relative[0]))
    return np.array(out)


def test_ideal_preset_records_the_truth_at_the_sample_instants(truth):
    measured = measure(truth, IDEAL, FS_HZ, seed=0)
    every = 2  # the synthetic truth is at 200 Hz, so record instants are every other truth row
    assert list(measured.columns) == list(MEASURED_COLUMNS)
    np.testing.assert_allclose(measured["t_s"], truth["t_s"].to_numpy()[::every], atol=1e-12)
    expected_alpha = vane_angle_brute_force(truth.iloc[::every], IDEAL.vane_arm_m)
    np.testing.assert_allclose(measured["alpha_vane_rad"], expected_alpha, atol=1e-12)
    np.testing.assert_allclose(measured["q_radps"], truth["q_true_radps"][::every], atol=1e-12)
    np.testing.assert_allclose(
        measured["accel_up_mps2"], truth["accel_up_true_mps2"][::every], atol=1e-12
    )


def test_updraft_and_nose_down_rate_raise_the_vane_angle(truth):
    calm = truth.assign(w_gust_vane_true_mps=0.0, q_true_radps=0.0)
    base = measure(calm, IDEAL, FS_HZ, 0)["alpha_vane_rad"].to_numpy()
    updraft = measure(calm.assign(w_gust_vane_true_mps=1.0), IDEAL, FS_HZ, 0)
    nose_down = measure(calm.assign(q_true_radps=-0.1), IDEAL, FS_HZ, 0)
    # small-angle expectations: Δα ≈ w_g/U and Δα ≈ −q·l/U
    np.testing.assert_allclose(updraft["alpha_vane_rad"] - base, 1.0 / 75.0, rtol=0.01)
    np.testing.assert_allclose(nose_down["alpha_vane_rad"] - base, 0.1 * 4.46 / 75.0, rtol=0.01)


def test_upwash_scales_the_whole_vane_angle(truth):
    plain = measure(truth, IDEAL, FS_HZ, 0)["alpha_vane_rad"]
    upwash = measure(truth, only("upwash"), FS_HZ, 0)["alpha_vane_rad"]
    np.testing.assert_allclose(upwash, (1.0 + TR89.vane_upwash_factor) * plain, rtol=1e-12)


def test_gravity_projection_scale_and_bias_are_exact(truth):
    measured = measure(truth, only("accel_gravity"), FS_HZ, 0)
    rows = truth.iloc[::2]
    tilt = np.cos(rows["theta_true_rad"]) * np.cos(rows["phi_rad"])
    expected = rows["accel_up_true_mps2"] + STANDARD_GRAVITY_MPS2 * (tilt - tilt.iloc[0])
    np.testing.assert_allclose(measured["accel_up_mps2"], expected, atol=1e-12)

    spec = IDEAL.with_effects(on=["gyro_scale", "gyro_bias", "accel_scale", "accel_bias"])
    measured = measure(truth, spec, FS_HZ, 0)
    np.testing.assert_allclose(
        measured["q_radps"], 1.01 * rows["q_true_radps"] + TR89.gyro_bias_radps, atol=1e-12
    )
    np.testing.assert_allclose(
        measured["accel_up_mps2"],
        1.01 * rows["accel_up_true_mps2"] + TR89.accel_bias_mps2,
        atol=1e-12,
    )


@pytest.mark.parametrize(
    ("effect", "column", "zpk"),
    [
        ("vane_dynamics", "alpha_vane_rad", TR89.vane_zpk),
        ("gyro_dynamics", "q_radps", TR89.gyro_zpk),
        ("accel_dynamics", "accel_up_mps2", TR89.accel_zpk),
        ("lowpass", "accel_up_mps2", TR89.lowpass_zpk),
        ("bessel", "q_radps", BESSEL.lowpass_zpk),
    ],
)
@pytest.mark.parametrize("analog", instruments.ANALOG_PATHS)
def test_analog_dynamics_match_the_analytic_response(truth, effect, column, zpk, analog):
    # record at the truth rate (200 Hz) so no aliasing blurs the transfer estimate
    fs_hz = 200.0
    plain = measure(truth, IDEAL, fs_hz, 0)[column].to_numpy()
    spec = IDEAL.with_effects(on=["lowpass"], source=BESSEL) if effect == "bessel" else only(effect)
    shaped = measure(truth, spec, fs_hz, 0, analog=analog)[column].to_numpy()
    f_hz, cross = signal.csd(plain, shaped, fs=fs_hz, nperseg=2000)
    _, auto = signal.welch(plain, fs=fs_hz, nperseg=2000)
    band = (f_hz >= 0.5) & (f_hz <= 40.0)
    estimate = cross[band] / auto[band]
    # independent analytic response: numerator/denominator polynomials evaluated directly
    zeros, poles, gain = zpk()
    s = 2j * np.pi * f_hz[band]
    analytic = gain * np.prod(s[:, None] - zeros, axis=1) / np.prod(s[:, None] - poles, axis=1)
    # noise-free linear system: only the cubic interpolation of the 200 Hz truth (and on the
    # fine-grid path the 4 kHz bilinear warping) separate the two (< 1 % and < 0.01 rad here)
    np.testing.assert_allclose(np.abs(estimate), np.abs(analytic), rtol=0.01)
    np.testing.assert_allclose(np.angle(estimate / analytic), 0.0, atol=0.01)


@pytest.mark.parametrize(
    ("effect", "column", "asd"),
    [
        ("vane_noise", "alpha_vane_rad", "vane_noise_asd_rad_rthz"),
        ("gyro_noise", "q_radps", "gyro_noise_asd_radps_rthz"),
        ("accel_noise", "accel_up_mps2", "accel_noise_asd_mps2_rthz"),
    ],
)
def test_noise_is_white_to_nyquist_with_the_given_density(truth, effect, column, asd):
    density = getattr(TR89, asd)
    clean = measure(truth, IDEAL, FS_HZ, 3)[column].to_numpy()
    noise = measure(truth, only(effect), FS_HZ, 3)[column].to_numpy() - clean
    # white to Nyquist sampled at 2·Nyquist: independent samples, variance = density²·fs/2.
    # The sample variance of n = 6000 Gaussians has relative standard error √(2/n) = 1.8 %;
    # allow 4 standard errors.
    expected_variance = density**2 * FS_HZ / 2.0
    assert np.var(noise) == pytest.approx(expected_variance, rel=4.0 * np.sqrt(2.0 / len(noise)))
    # flat: low and high halves of the band carry the same power (each ±2.6 % se; 4 se of the
    # difference is 15 %)
    f_hz, psd = signal.welch(noise, fs=FS_HZ, nperseg=200)
    low = psd[(f_hz > 1.0) & (f_hz < 24.0)].mean()
    high = psd[(f_hz > 26.0) & (f_hz < 49.0)].mean()
    assert high / low == pytest.approx(1.0, abs=0.15)


def test_same_seed_is_bit_identical_and_noise_streams_are_independent(truth):
    first = measure(truth, TR89, FS_HZ, seed=5)
    again = measure(truth, TR89, FS_HZ, seed=np.random.SeedSequence(5))
    pd.testing.assert_frame_equal(first, again, check_exact=True)
    sequence = np.random.SeedSequence(9)
    assert measure(truth, TR89, FS_HZ, sequence).equals(measure(truth, TR89, FS_HZ, sequence))
    from_generator = measure(truth, TR89, FS_HZ, np.random.default_rng(4))
    assert from_generator.equals(measure(truth, TR89, FS_HZ, np.random.default_rng(4)))
    assert not first["alpha_vane_rad"].equals(measure(truth, TR89, FS_HZ, 6)["alpha_vane_rad"])
    # switching the gyro noise off leaves the vane noise realisation untouched
    quiet_gyro = measure(truth, TR89.with_effects(off=["gyro_noise"]), FS_HZ, seed=5)
    assert quiet_gyro["alpha_vane_rad"].equals(first["alpha_vane_rad"])
    assert not quiet_gyro["q_radps"].equals(first["q_radps"])


def _line_amplitudes(record: np.ndarray, frequencies_hz, fs_hz: float) -> np.ndarray:
    # least-squares fit of sinusoids at known frequencies (no leakage assumptions needed)
    t = np.arange(len(record)) / fs_hz
    basis = np.column_stack(
        [fn(2 * np.pi * f * t) for f in frequencies_hz for fn in (np.cos, np.sin)]
    )
    coefficients, *_ = np.linalg.lstsq(basis, record, rcond=None)
    return np.hypot(coefficients[0::2], coefficients[1::2])


@pytest.mark.parametrize(
    ("analog", "rtol"),
    # exact: the lines are computed through the analog |H| itself, so only rounding is left;
    # fine grid: the bilinear warping at the internal rate (≈ 2 % at 103 Hz) plus fit error
    [("exact", 1e-9), ("fine_grid", 0.03)],
)
def test_lowpass_removes_the_engine_vibration_lines(truth, analog, rtol):
    shaft_hz, blade_hz = TR89.vibration_frequencies_hz(2750.0)
    assert shaft_hz == pytest.approx(45.833, abs=1e-3)
    # the model's propeller turns 0.75 times the engine (gearratio 4/3) with three blades
    assert blade_hz == pytest.approx(2750.0 / 60.0 * 0.75 * 3, abs=1e-9)
    # where the lines land after 100 Hz sampling: 45.8 Hz stays, 103.1 Hz folds to 3.1 Hz
    aliases_hz = [abs(f - FS_HZ * round(f / FS_HZ)) for f in (shaft_hz, blade_hz)]
    assert aliases_hz[1] == pytest.approx(3.125, abs=1e-9)

    def vibration_only(spec):
        shaken = measure(truth, spec, FS_HZ, 0, analog=analog)["accel_up_mps2"].to_numpy()
        still = measure(truth, spec.with_effects(off=["vibration"]), FS_HZ, 0, analog=analog)
        return (shaken - still["accel_up_mps2"].to_numpy())[100:]  # skip the filter start

    open_path = vibration_only(only("vibration"))
    filtered = vibration_only(only("vibration").with_effects(on=["lowpass"]))
    amplitudes = np.array(
        [TR89.vibration_shaft_amplitude_mps2, TR89.vibration_blade_amplitude_mps2]
    )
    open_amplitudes = _line_amplitudes(open_path, aliases_hz, FS_HZ)
    filtered_amplitudes = _line_amplitudes(filtered, aliases_hz, FS_HZ)
    # without a filter the lines are recorded whole, at their aliases
    np.testing.assert_allclose(open_amplitudes, amplitudes, rtol=1e-3)
    # independent analytic |H|² of the 4th-order 20 Hz Butterworth: 1/(1 + (f/fc)^8)
    attenuation = 1.0 / (1.0 + (np.array([shaft_hz, blade_hz]) / TR89.lowpass_corner_hz) ** 8)
    measured_power_ratio = (filtered_amplitudes / open_amplitudes) ** 2
    np.testing.assert_allclose(measured_power_ratio, attenuation, rtol=rtol)
    assert 10 * np.log10(measured_power_ratio[1]) < -50.0
    # and the recorded vibration power is all in those two aliased lines (to 3 %: the 59 s
    # record holds no whole number of beats of the two lines, measured 5e-4 exact)
    assert np.mean(filtered**2) == pytest.approx(
        0.5 * np.sum(amplitudes**2 * attenuation), rel=0.03
    )


@settings(max_examples=60, deadline=None)
@given(
    values=st.lists(st.floats(-2.0, 2.0), min_size=1, max_size=50),
    bits=st.integers(2, 16),
    full_scale=st.floats(0.1, 1.5),
)
def test_quantiser_rounds_to_the_nearest_code_and_saturates(values, bits, full_scale):
    values = np.array(values)
    out = instruments._quantise(values, bits, full_scale)
    step = 2.0 * full_scale / 2**bits
    codes = out / step
    np.testing.assert_allclose(codes, np.round(codes), atol=1e-9)
    inside = (values >= -full_scale) & (values <= full_scale - step)
    assert np.all(np.abs(out - values)[inside] <= step / 2 + 1e-12)
    assert np.all(out >= -full_scale - 1e-12) and np.all(out <= full_scale - step + 1e-12)


def test_tr89_quantisation_step_on_the_record(truth):
    measured = measure(truth, only("quantisation"), FS_HZ, 0)
    step = 2.0 * TR89.alpha_full_scale_rad / 2**TR89.quantisation_bits
    codes = measured["alpha_vane_rad"] / step
    np.testing.assert_allclose(codes, np.round(codes), atol=1e-9)


def test_record_instants_follow_the_first_truth_time():
    shifted = synthetic_truth(duration_s=10.0, rate_hz=100.0, start_s=-5.0, seed=1)
    measured = measure(shifted, TR89, 100.0, 0)  # truth exactly at the recorder rate is accepted
    np.testing.assert_allclose(measured["t_s"], -5.0 + np.arange(1000) / 100.0, atol=1e-12)


def test_measure_rejects_bad_input(truth):
    with pytest.raises(TypeError):
        measure(truth, TR89, FS_HZ, 0, oversampling=10)
    with pytest.raises(ValueError, match="lacks column"):
        measure(truth.drop(columns="engine_rpm"), TR89, FS_HZ, 0)
    with pytest.raises(ValueError, match="sample_rate_hz"):
        measure(truth, TR89, 400.0, 0)
    jittered = truth.assign(t_s=truth["t_s"] + np.where(np.arange(len(truth)) == 7, 1e-3, 0.0))
    with pytest.raises(ValueError, match="uniformly"):
        measure(jittered, TR89, FS_HZ, 0)
    for seed in (True, -1, 1.5, "1"):
        with pytest.raises(ValueError, match="seed"):
            measure(truth, TR89, FS_HZ, seed)
    with pytest.raises(ValueError, match="internal_rate_hz"):
        measure(truth, TR89, FS_HZ, 0, internal_rate_hz=4050.0)
    with pytest.raises(ValueError, match="spec"):
        measure(truth, {"preset": "tr89"}, FS_HZ, 0)


# ----------------------------------------------------------------------------- configuration


def test_presets_resolve_to_the_module_specs():
    assert InstrumentsConfig().resolve() == TR89
    assert InstrumentsConfig(preset="ideal").resolve() == IDEAL
    assert preset("tr89") is TR89
    assert IDEAL.effects_on() == ()
    assert set(TR89.effects_on()) == set(EFFECT_FIELDS) - {"channel_delay"}
    with pytest.raises(ValueError, match="preset"):
        preset("perfect")


def test_enable_disable_and_overrides():
    config = InstrumentsConfig(
        preset="tr89", disable=["lowpass", "vibration"], vane_natural_frequency_hz=15.0
    )
    spec = config.resolve()
    assert spec.lowpass_corner_hz is None
    assert spec.vibration_blade_amplitude_mps2 == 0.0
    assert spec.vane_natural_frequency_hz == 15.0
    assert spec.gyro_bias_radps == TR89.gyro_bias_radps
    spec = InstrumentsConfig(preset="ideal", enable=["gyro_bias"], gyro_bias_radps=1e-3).resolve()
    assert spec.effects_on() == ("gyro_bias",) and spec.gyro_bias_radps == 1e-3
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.gyro_bias_radps = 0.0  # type: ignore[misc]


@pytest.mark.parametrize(
    "section",
    [
        {"preset": "tr89", "vane_dampng_ratio": 0.5},  # unknown key
        {"preset": "perfect"},
        {"disable": ["vane"]},
        {"enable": ["lowpass"], "disable": ["lowpass"]},
        {"disable": ["lowpass"], "lowpass_corner_hz": 15.0},
        {"vane_damping_ratio": 0.0},
        {"highpass_corner_hz": 10.0},
        {"quantisation_bits": 1},
        {"propeller_blade_count": 2.5},
        {"lowpass_kind": "chebyshev"},
        {"alpha_delay_s": 0.5},
    ],
)
def test_config_rejects(section):
    with pytest.raises(ValidationError):
        InstrumentsConfig(**section)


@pytest.mark.parametrize("name", sorted(instruments._LIMITS))
def test_config_and_spec_share_every_range(name):
    low, high, low_inclusive = instruments._LIMITS[name]
    integer = name in instruments._INT_FIELDS
    above = high + 1 if integer else high * 1.01 + 1e-3
    below = low - 1 if integer else (low if not low_inclusive else low - abs(low) * 0.01 - 1e-3)
    for bad in (above, below):
        with pytest.raises(ValidationError):
            InstrumentsConfig(**{name: bad})
        with pytest.raises(ValueError, match=name):
            InstrumentSpec(**{name: bad})
    InstrumentsConfig(**{name: high})  # the upper end itself is allowed
