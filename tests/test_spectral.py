"""Akaike (TR-89 Appendix A) and Welch cross-spectral estimators against independent truth.

Truth used here: a literal, loop-by-loop transcription of Appendix A (raw spectra, smoothing
with reflection, undoing the shift) kept in this file; the exact discrete frequency response of
a bilinear-discretised 2nd-order system (scipy.signal.freqz); exact sampling distributions
(F, Beta) and seeded Monte Carlo with tolerances stated at each assertion.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
import scipy.signal
import scipy.stats
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.analysis import spectral

DT_S = 0.01
FS_HZ = 1.0 / DT_S


# ---------------------------------------------------------------------------------------------
# literal Appendix A (independent reference)
# ---------------------------------------------------------------------------------------------


def _corr(u, v, lag):
    """C_uv(l) = (1/M) Σ_n u(n + l) v(n), written out."""
    m = len(u)
    total = 0.0
    for n in range(max(0, -lag), min(m, m - lag)):
        total += u[n + lag] * v[n]
    return total / m


def appendix_a(x, y, dt_s, h, coefficients, k):
    """Two-sided P̂_xx, P̂_yy, Ĉ, Ŝ exactly as printed (steps 1–4, errata fixed)."""
    x = np.asarray(x, float) - np.mean(x)
    y = np.asarray(y, float) - np.mean(y)
    c_xx = [_corr(x, x, lag) for lag in range(h + 1)]
    c_yy = [_corr(y, y, lag) for lag in range(h + 1)]
    c_plus = [0.5 * (_corr(y, x, k + lag) + _corr(y, x, k - lag)) for lag in range(h + 1)]
    c_minus = [0.5 * (_corr(y, x, k + lag) - _corr(y, x, k - lag)) for lag in range(h + 1)]

    def raw_cos(c):
        out = []
        for r in range(h + 1):
            s = c[0] + (-1) ** r * c[h]
            for lag in range(1, h):
                s += 2 * c[lag] * np.cos(np.pi * r * lag / h)
            out.append(dt_s * s)
        return out

    def raw_sin(c):
        out = []
        for r in range(h + 1):
            s = 0.0
            for lag in range(1, h):
                s += c[lag] * np.sin(np.pi * r * lag / h)
            out.append(-dt_s * 2 * s)
        return out

    def smooth(raw, sign):
        order = len(coefficients) - 1
        out = np.zeros(h + 1)
        for r in range(h + 1):
            for n in range(-order, order + 1):
                j, s = r - n, 1.0
                if j < 0:  # P̄(−r) = P̄(r); quad-spectrum changes sign
                    j, s = -j, sign
                if j > h:  # P̄(h + r) = P̄(h − r)
                    j, s = 2 * h - j, sign
                out[r] += coefficients[abs(n)] * s * raw[j]
        return out

    p_xx = smooth(raw_cos(c_xx), 1.0)
    p_yy = smooth(raw_cos(c_yy), 1.0)
    co_k = smooth(raw_cos(c_plus), 1.0)
    quad_k = smooth(raw_sin(c_minus), -1.0)
    theta = np.pi * np.arange(h + 1) * k / h
    co = np.cos(theta) * co_k + np.sin(theta) * quad_k
    quad = np.cos(theta) * quad_k - np.sin(theta) * co_k
    return p_xx, p_yy, co, quad


def one_sided(n):
    factor = np.full(n, 2.0)
    factor[0] = factor[-1] = 1.0
    return factor


def second_order(fn_hz=3.0, zeta=0.3):
    wn = 2 * np.pi * fn_hz
    return scipy.signal.bilinear([wn**2], [1.0, 2 * zeta * wn, wn**2], fs=FS_HZ)


def system_records(rng, count, n_samples, noise_std, settle=500):
    """White input through the 2nd-order system in steady state, plus white output noise."""
    b, a = second_order()
    x = rng.standard_normal((count, n_samples + settle))
    y = scipy.signal.lfilter(b, a, x, axis=1)[:, settle:]
    x = x[:, settle:]
    return x, y + noise_std * rng.standard_normal(y.shape)


# ---------------------------------------------------------------------------------------------
# the estimator is Appendix A
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("window", ["W1", "W2", "W3", "TR238"])
@pytest.mark.parametrize("shift", [0, 3, -2])
def test_akaike_equals_literal_appendix_a(window, shift):
    rng = np.random.default_rng(2)
    m, h = 300, 20
    x = rng.standard_normal(m)
    y = np.roll(x, 3) + 0.5 * rng.standard_normal(m)
    p_xx, p_yy, co, quad = appendix_a(x, y, DT_S, h, spectral.WINDOWS[window], shift)
    result = spectral.akaike(x, y, DT_S, lags=h, window=window, shift=shift, prewhiten=False)
    factor = one_sided(h + 1)
    scale = np.max(np.abs(p_xx))
    # Where the printed estimate is a positive semidefinite spectral matrix the result is it;
    # elsewhere (negative window lobes) the row is flagged and holds the literal Parzen estimate.
    admissible = (p_xx > 0) & (p_yy > 0) & ((co**2 + quad**2) <= p_xx * p_yy)
    assert np.all(result.valid <= admissible)  # every inadmissible row is flagged …
    near_singular = admissible & ~result.valid  # … and a few admissible ones, near-singular
    assert all("near-singular" in result.invalid_reason[i] for i in np.flatnonzero(near_singular))
    v = result.valid
    # Same arithmetic in another order: agreement to rounding (1e-12 of the spectrum's scale).
    np.testing.assert_allclose((result.p_xx / factor)[v], p_xx[v], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose((result.p_yy / factor)[v], p_yy[v], rtol=0, atol=1e-12 * scale)
    cross = (co + 1j * quad)[v]
    np.testing.assert_allclose((result.p_yx / factor)[v], cross, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(result.gain[v], np.hypot(co, quad)[v] / p_xx[v], rtol=1e-10)
    wrapped = np.angle(np.exp(1j * (result.phase_rad - np.arctan2(quad, co))))
    np.testing.assert_allclose(wrapped[v], 0.0, atol=1e-10)
    coherency = (co**2 + quad**2) / (p_xx * p_yy)
    np.testing.assert_allclose(result.coherency[v], coherency[v], rtol=1e-10)
    np.testing.assert_allclose(result.io_ratio[v], np.sqrt(p_yy / p_xx)[v], rtol=1e-10)
    assert result.shift == shift
    _check_parzen_substitutes(result, x, y, h, window, shift)


def parzen_literal(x, y, dt_s, big_h, k, f_hz):
    """Two-sided Parzen estimate written out: Δt Σ_l w(l) C(k + l) e^{−2πif(k + l)Δt}."""
    x = np.asarray(x, float) - np.mean(x)
    y = np.asarray(y, float) - np.mean(y)
    out = {"xx": [], "yy": [], "yx": []}
    for f in f_hz:
        sums = dict.fromkeys(out, 0.0)
        for lag in range(-big_h, big_h + 1):
            u = abs(lag) / big_h
            w = 1 - 6 * u**2 + 6 * u**3 if u <= 0.5 else 2 * (1 - u) ** 3
            sums["xx"] += w * _corr(x, x, lag) * np.cos(2 * np.pi * f * lag * dt_s)
            sums["yy"] += w * _corr(y, y, lag) * np.cos(2 * np.pi * f * lag * dt_s)
            sums["yx"] += w * _corr(y, x, k + lag) * np.exp(-2j * np.pi * f * (k + lag) * dt_s)
        for key in out:
            out[key].append(dt_s * sums[key])
    return {key: np.array(value) for key, value in out.items()}


def _check_parzen_substitutes(result, x, y, h, window, k):
    """Invalid rows hold the Parzen estimate of equal Σw² (≈ 0.539 H), PSD by construction."""
    invalid = np.flatnonzero(~result.valid)
    if invalid.size == 0:
        return
    weights = spectral.lag_window(window, h)
    square = weights[0] ** 2 + 2 * np.sum(weights[1:h] ** 2) + weights[h] ** 2 / 2
    big_h = int(round(square / (151 / 280)))
    assert all(f"{big_h} lags" in result.invalid_reason[i] for i in invalid)
    literal = parzen_literal(x, y, DT_S, big_h, k, result.f_hz[invalid])
    factor = one_sided(h + 1)[invalid]
    np.testing.assert_allclose(result.p_xx[invalid], factor * literal["xx"], rtol=1e-9)
    np.testing.assert_allclose(result.p_yy[invalid], factor * literal["yy"], rtol=1e-9)
    np.testing.assert_allclose(result.p_yx[invalid], factor * literal["yx"], rtol=1e-9, atol=1e-15)
    assert np.all(result.p_xx[invalid] > 0) and np.all(result.p_yy[invalid] > 0)
    assert np.all(result.coherency[invalid] <= 1.0)


@settings(max_examples=25, deadline=None)
@given(
    m=st.integers(60, 160),
    h=st.integers(3, 12),
    shift=st.integers(-3, 3),
    window=st.sampled_from(sorted(spectral.WINDOWS)),
    seed=st.integers(0, 2**31),
)
def test_akaike_equals_literal_property(m, h, shift, window, seed):
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(m)
    y = rng.standard_normal(m) + np.roll(x, 1)
    p_xx, p_yy, co, quad = appendix_a(x, y, DT_S, h, spectral.WINDOWS[window], shift)
    result = spectral.akaike(x, y, DT_S, lags=h, window=window, shift=shift, prewhiten=False)
    factor = one_sided(h + 1)
    scale = np.max(np.abs(p_xx))
    v = result.valid
    assert np.all(v <= ((p_xx > 0) & (p_yy > 0) & (co**2 + quad**2 <= p_xx * p_yy)))
    np.testing.assert_allclose((result.p_xx / factor)[v], p_xx[v], atol=1e-12 * scale)
    np.testing.assert_allclose((result.p_yx / factor)[v], (co + 1j * quad)[v], atol=1e-12 * scale)
    # whatever the window did, nothing impossible is stored
    assert np.all(result.p_xx > 0) and np.all(result.p_yy > 0)
    assert np.all((result.coherency >= 0) & (result.coherency <= 1))


def test_prewhitened_equals_literal_on_differences_recoloured():
    rng = np.random.default_rng(4)
    m, h = 400, 25
    x = np.cumsum(rng.standard_normal(m))  # red input: prewhitening is meant for this
    y = np.roll(x, 2) + rng.standard_normal(m)
    dx, dy = np.diff(x), np.diff(y)
    p_xx, p_yy, co, quad = appendix_a(dx, dy, DT_S, h, spectral.WINDOWS["W2"], 2)
    result = spectral.akaike(x, y, DT_S, lags=h, shift=2, prewhiten="difference")
    f_hz = np.arange(h + 1) / (2 * h * DT_S)
    colour = 4 * np.sin(np.pi * f_hz[1:] * DT_S) ** 2  # f = 0 is not recoloured: NaN there
    factor = one_sided(h + 1)[1:]
    assert result.prewhitened and result.n_samples == m - 1
    assert [p.filter for p in result.prewhitening] == ["first difference"] * 2
    assert np.isnan(result.p_xx[0]) and np.isnan(result.p_yy[0])
    assert not result.valid[0] and "zero" in result.invalid_reason[0]
    v = result.valid[1:]
    assert v.mean() > 0.8
    np.testing.assert_allclose(result.p_xx[1:][v], (factor * p_xx[1:] / colour)[v], rtol=1e-9)
    np.testing.assert_allclose(result.p_yy[1:][v], (factor * p_yy[1:] / colour)[v], rtol=1e-9)
    cross = factor * (co + 1j * quad)[1:] / colour
    np.testing.assert_allclose(result.p_yx[1:][v], cross[v], rtol=1e-9, atol=1e-12)
    # Gain, phase and coherency need no recolouring (the colour cancels), also at f = 0.
    v = np.r_[True, v]
    np.testing.assert_allclose(result.gain[v], (np.hypot(co, quad) / p_xx)[v], rtol=1e-9)
    coherency = (co**2 + quad**2) / (p_xx * p_yy)
    np.testing.assert_allclose(result.coherency[v], coherency[v], rtol=1e-9)


def test_pad_factor_is_the_trigonometric_interpolation():
    rng = np.random.default_rng(5)
    m, h, k, pad = 500, 30, 4, 5
    x = rng.standard_normal(m)
    y = np.roll(x, 4) + rng.standard_normal(m)
    coarse = spectral.akaike(x, y, DT_S, lags=h, shift=k, prewhiten=False)
    fine = spectral.akaike(x, y, DT_S, lags=h, shift=k, prewhiten=False, pad_factor=pad)
    assert fine.f_hz.size == h * pad + 1
    np.testing.assert_allclose(np.diff(fine.f_hz), 1 / (2 * h * pad * DT_S))
    np.testing.assert_allclose(fine.p_yx[::pad], coarse.p_yx, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(fine.p_xx[::pad], coarse.p_xx, rtol=1e-10)
    # Off the grid: direct sum Δt Σ_l w(l) C(l) e^{−2πif lΔt}, lag h carrying only C⁺(h)cos.
    weights = spectral.lag_window("W2", h)
    xc, yc = x - x.mean(), y - y.mean()
    f = fine.f_hz[7]
    lag = np.arange(-h, h + 1)
    c_yx = np.array([_corr(yc, xc, k + v) for v in lag])
    w = weights[np.abs(lag)].astype(complex)
    terms = w * c_yx * np.exp(-2j * np.pi * f * lag * DT_S)
    even_h = 0.5 * (c_yx[0] + c_yx[-1]) * weights[h] * np.cos(2 * np.pi * f * h * DT_S)
    direct = DT_S * (terms[1:-1].sum() + even_h) * np.exp(-2j * np.pi * f * k * DT_S)
    np.testing.assert_allclose(fine.p_yx[7] / 2, direct, rtol=1e-10)


def test_lag_window_values():
    # w(l) = a0 + 2 Σ a_n cos(πnl/h): sums to 1 at l = 0 and is small at l = h.
    for name, coefficients in spectral.WINDOWS.items():
        weights = spectral.lag_window(name, 100)
        assert weights[0] == pytest.approx(coefficients[0] + 2 * sum(coefficients[1:]))
        assert weights[0] == pytest.approx(1.0, abs=1e-3)
        assert abs(weights[-1]) < 0.05


def test_correlations_exposed_for_impulse_response():
    rng = np.random.default_rng(6)
    x = rng.standard_normal(2000)
    y = np.roll(x, 7)
    result = spectral.akaike(x, y, DT_S, lags=50, shift=0, extra_lags=10, prewhiten=False)
    assert result.correlation_lags[0] == -60 and result.correlation_lags[-1] == 60
    xc, yc = x - x.mean(), y - y.mean()
    for lag in (-60, -3, 0, 7, 60):
        index = lag + 60
        assert result.c_yx[index] == pytest.approx(_corr(yc, xc, lag), abs=1e-12)
    assert result.correlation_lags[np.argmax(result.c_yx)] == 7


# ---------------------------------------------------------------------------------------------
# degrees of freedom, coverage, null distribution
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("window", ["W1", "W2", "W3"])
def test_degrees_of_freedom_match_white_noise_variance(window):
    rng = np.random.default_rng(10)
    count, m, h = 400, 1500, 100
    x = rng.standard_normal((count, m))
    estimates = np.array(
        [spectral.akaike(row, row, DT_S, lags=h, window=window, shift=0).p_xx for row in x]
    )
    result = spectral.akaike(x[0], x[0], DT_S, lags=h, window=window, shift=0)
    interior = slice(5, -5)
    measured = estimates.mean(0) ** 2 / estimates.var(0, ddof=1)
    used = result.n_dof
    # n_eff from 400 records, averaged over ~90 frequencies: relative SE ≈ 1.5 %; the issue's
    # acceptance is 5 %.
    ratio = measured[interior].mean() / used[interior].mean()
    assert abs(ratio - 1) < 0.05, ratio
    # At f = 0 and Nyquist the estimate is real: half the degrees of freedom, also measured.
    edge_ratio = measured[[0, -1]].mean() / used[[0, -1]].mean()
    assert abs(edge_ratio - 1) < 0.1, edge_ratio  # 2 frequencies only: relative SE ≈ 5 %
    assert used[0] == pytest.approx(used[50] / 2, rel=0.03)
    # The printed rule round(M/(h·2Σa²)) is close but not the measured value.
    printed = spectral.akaike(x[0], x[0], DT_S, lags=h, window=window, shift=0, dof="tr89")
    coefficients = np.array(spectral.WINDOWS[window])
    expected = round(m / (h * 2 * (coefficients[0] ** 2 + 2 * np.sum(coefficients[1:] ** 2))))
    assert np.all(printed.n_dof == expected)


def _coverage(x, y, h, window="W2", shift="auto"):
    """Fraction of (record, frequency) pairs with the truth inside Goodman's disc."""
    b, a = second_order()
    hits, defined = [], []
    for row_x, row_y in zip(x, y, strict=True):
        result = spectral.akaike(row_x, row_y, DT_S, lags=h, window=window, shift=shift)
        _, truth = scipy.signal.freqz(b, a, worN=result.f_hz, fs=FS_HZ)
        estimate = result.frequency_response
        inside = np.abs(truth - estimate) <= result.rel_error * np.abs(estimate)
        hits.append(inside)
        defined.append(np.isfinite(result.rel_error))
    return result.f_hz, np.array(hits), np.array(defined), truth


def test_gain_phase_and_coverage_second_order_system():
    # 3 Hz, ζ = 0.3: half-power bandwidth B ≈ 2ζf = 1.8 Hz; h = 100 at 100 Hz gives hΔt = 1 s
    # within 1/B … 2/B (note 2), M = 15 h (note 3), auto k within the notes' limits (note 5).
    rng = np.random.default_rng(20)
    noise_std = 1.0
    lags = 100
    x, y = system_records(rng, 600, 1500, noise_std)
    f_hz, hits, defined, truth = _coverage(x, y, lags)
    true_coherency = np.abs(truth) ** 2 / (np.abs(truth) ** 2 + noise_std**2)
    band = true_coherency >= 0.5  # where the notes' method is meant to be used (0–3.5 Hz)
    coverage = hits[:, band][defined[:, band]].mean()
    undefined = 1 - defined[:, band].mean()
    # Measured 94.4 ± 0.2 % over 3000 records (the shift's kernel mismatch costs ~0.6 %);
    # with 600 records the binomial SE is ≈ 0.5 %: the acceptance band 93–97 % is ≥ 2.5 SE.
    assert 0.93 <= coverage <= 0.97, coverage
    assert undefined < 0.03
    # Gain and phase of the record-mean estimate match the exact discrete H(f): lag-window bias
    # at the resonance is ≤ 4 % (measured 3.4 %); the mean's random error is < 1 %.
    results = [
        spectral.akaike(a, b, DT_S, lags=lags) for a, b in zip(x[:100], y[:100], strict=True)
    ]
    mean_response = np.mean([r.frequency_response for r in results], axis=0)
    np.testing.assert_allclose(np.abs(mean_response[band]), np.abs(truth[band]), rtol=0.05)
    np.testing.assert_allclose(np.angle(mean_response[band] / truth[band]), 0, atol=0.05)
    # Too few lags (h = 25: hΔt = 0.25 s ≪ 1/B) violates note 2: bias, coverage collapses.
    f_few, hits_few, defined_few, truth_few = _coverage(x[:300], y[:300], 25)
    coherency_few = np.abs(truth_few) ** 2 / (np.abs(truth_few) ** 2 + noise_std**2)
    band_few = coherency_few >= 0.5
    coverage_few = hits_few[:, band_few][defined_few[:, band_few]].mean()
    assert coverage_few < 0.8, coverage_few  # measured 0.38


def test_independent_noise_coherency_null_distribution():
    rng = np.random.default_rng(30)
    count, m, h = 400, 1500, 100
    x = rng.standard_normal((count, m))
    y = rng.standard_normal((count, m))
    coherency, exceed, inverse_n = [], [], []
    for row_x, row_y in zip(x, y, strict=True):
        result = spectral.akaike(row_x, row_y, DT_S, lags=h, window="W2", shift=0)
        interior = slice(1, -1)
        coherency.append(result.coherency[interior])
        exceed.append(result.coherency[interior] > result.coherency_threshold[interior])
        inverse_n.append(1 / result.n_dof[interior])
    coherency, exceed = np.array(coherency), np.array(exceed)
    expected = np.mean(inverse_n)
    # Records are independent; frequencies within a record are not: SE from per-record means.
    per_record = coherency.mean(1)
    standard_error = per_record.std(ddof=1) / np.sqrt(count)
    assert abs(per_record.mean() - expected) < 4 * standard_error, (per_record.mean(), expected)
    rate = exceed.mean(1)
    rate_se = rate.std(ddof=1) / np.sqrt(count)
    assert abs(rate.mean() - 0.05) < 4 * rate_se, rate.mean()
    # The threshold is F/(F + n − 1) with F the 95 % point of F(2, 2(n − 1)).
    n = result.n_dof[10]
    quantile = scipy.stats.f.ppf(0.95, 2, 2 * (n - 1))
    assert result.coherency_threshold[10] == pytest.approx(quantile / (quantile + n - 1))


def test_goodman_formula_and_undefined_region():
    n = np.array([10.0, 10.0, 10.0, 10.0])
    coherency = np.array([0.9, 0.5, 0.2, 1.0])
    threshold, rel_error = spectral.goodman(coherency, n, 0.95)
    quantile = scipy.stats.f.ppf(0.95, 2, 18)
    expected = np.sqrt(quantile / 9 * (1 / coherency[:2] - 1))
    np.testing.assert_allclose(rel_error[:2], expected)
    assert np.isnan(rel_error[2]) and np.isnan(rel_error[3])  # below threshold; γ² = 1
    # R = 1 exactly at the threshold.
    _, at_threshold = spectral.goodman(threshold[:1] * (1 + 1e-9), n[:1], 0.95)
    assert at_threshold[0] == pytest.approx(1.0, abs=1e-6)


# ---------------------------------------------------------------------------------------------
# pure delay and shift
# ---------------------------------------------------------------------------------------------


def test_pure_delay_phase_shift_and_lag_window_attenuation():
    rng = np.random.default_rng(40)
    m, h, d, count = 8000, 100, 30, 40
    gains_k0, gains_kd, phase_error, auto_shifts = [], [], [], []
    for _ in range(count):
        source = rng.standard_normal(m + d)
        x, y = source[d:], source[:m]  # y(n) = x(n − d)
        at_zero = spectral.akaike(x, y, DT_S, lags=h, shift=0)
        at_d = spectral.akaike(x, y, DT_S, lags=h, shift=d)
        auto = spectral.akaike(x, y, DT_S, lags=h)
        # W2's attenuation at the delay, where W2's own estimate is stored (a substituted
        # Parzen row attenuates by Parzen's w(30))
        gains_k0.append(at_zero.gain[1:-1][at_zero.valid[1:-1]])
        gains_kd.append(at_d.gain[1:-1])
        expected_phase = -2 * np.pi * at_d.f_hz * d * DT_S
        phase_error.append(np.angle(np.exp(1j * (at_d.phase_rad - expected_phase))))
        auto_shifts.append(auto.shift)
    # Phase −2πfdΔt (wrapped) at every frequency.
    assert np.max(np.abs(phase_error)) < 0.05
    # k = d: only the biased correlation's (1 − d/M) remains: bias < 1 %.
    assert abs(np.mean(gains_kd) - 1) < 0.01
    # k = 0: the lag window's value at the delay, computed here by applying the printed
    # smoothing with reflection to the exact raw cross spectrum of a unit delay e^{−iπrd/h}.
    coefficients = spectral.WINDOWS["W2"]
    raw = np.exp(-1j * np.pi * np.arange(-3, h + 4) * d / h)  # periodic: reflection is built in
    r = 50 + 3
    smoothed = sum(
        coefficients[abs(n)] * raw[r - n] for n in range(-len(coefficients) + 1, len(coefficients))
    )
    attenuation = abs(smoothed) * (1 - d / m)
    assert attenuation < 0.96  # a visible effect, ≫ the tolerance below
    # Mean over 40 records × 99 frequencies: SE 2e-4; |Â| of a noisy ratio is biased up by
    # O(h/M) ≈ 0.2 %: tolerance 0.5 %.
    gains_k0 = np.concatenate(gains_k0)
    assert abs(np.mean(gains_k0) - attenuation) < 0.005, (np.mean(gains_k0), attenuation)
    assert set(auto_shifts) == {d}


def test_shift_limits_and_warnings():
    rng = np.random.default_rng(41)
    m = 3000
    source = rng.standard_normal(m + 60)
    x, y = source[60:], source[:m]  # 60-sample delay: beyond 0.30 h for h = 100
    auto = spectral.akaike(x, y, DT_S, lags=100)
    assert auto.shift == 30  # clipped to 0.30 h
    assert any("clipped" in note for note in auto.warnings)
    explicit = spectral.akaike(x, y, DT_S, lags=100, shift=60)
    assert any("outside the notes' limits" in note for note in explicit.warnings)
    mismatch = spectral.akaike(x, y, DT_S, lags=100, shift=0)
    assert any("exceeds" in note and "hΔt" in note for note in mismatch.warnings)
    with pytest.raises(ValueError, match="extra_lags"):
        spectral.akaike(x, y, DT_S, lags=100, shift=20, extra_lags=10)
    short = spectral.akaike(x[:400], y[:400], DT_S, lags=100, shift=0)
    assert any("5h" in note for note in short.warnings)


# ---------------------------------------------------------------------------------------------
# prewhitening and dynamic range
# ---------------------------------------------------------------------------------------------


def _red_record(rng, m, exponent=-5 / 3, f_c_hz=0.1):
    """Exact sampled power-law record by FFT synthesis on a 4× longer periodic grid."""
    n = 4 * m
    f = np.fft.rfftfreq(n, DT_S)
    psd = np.where(f >= f_c_hz, np.maximum(f, f_c_hz) ** exponent, f_c_hz**exponent)
    psd[0] = 0.0
    coefficients = (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size)) * np.sqrt(
        psd * n / (4 * DT_S)
    )
    return np.fft.irfft(coefficients, n)[:m], lambda freq: freq**exponent


def test_auto_prewhitening_on_steep_spectrum():
    rng = np.random.default_rng(50)
    m = 6000
    x, truth = _red_record(rng, m)
    y = np.roll(x, 5) + 0.01 * rng.standard_normal(m)
    auto = spectral.akaike(x, y, DT_S, lags=100)
    plain = spectral.akaike(x, y, DT_S, lags=100, prewhiten=False)
    assert auto.prewhitened and not plain.prewhitened
    assert plain.dynamic_range > 1e3 and auto.dynamic_range < 1e2
    assert any("without prewhitening" in note for note in plain.warnings)
    # the filter is an AR fit (Burg), the pilot range before and after is reported
    assert all(p.filter.startswith("AR(1)") for p in auto.prewhitening)
    assert all(
        p.dynamic_range_before > 1e3 > 1e2 > p.dynamic_range_after for p in auto.prewhitening
    )
    # Against the exact spectrum (one-sided density f^{−5/3}) over 1–45 Hz: the prewhitened
    # estimate is within its sampling error (n ≈ 28 → 19 % rms per point, so a factor 1.8 is
    # > 3 sd in log over 89 points).
    band = (auto.f_hz >= 1) & (auto.f_hz <= 45)
    ratio_white = auto.p_xx[band] / truth(auto.f_hz[band])
    assert np.all(np.abs(np.log(ratio_white)) < np.log(1.8))
    assert abs(np.mean(np.log(ratio_white))) < 0.1  # 89 points, per-point sd ≈ 0.19
    assert auto.valid.all()
    # Unwhitened, W2's negative side weight a_±2 times the huge P̄ near f = 0 makes the matrix
    # indefinite at a third of the frequencies: flagged, and Parzen's positive estimate stored.
    assert np.count_nonzero(~plain.valid) > 20
    assert np.all(plain.p_xx > 0) and np.all(plain.p_yy > 0)
    assert any("negative" in note for note in plain.warnings)
    ratio_plain = plain.p_xx[band] / truth(plain.f_hz[band])
    assert np.all(np.abs(np.log(ratio_plain)) < np.log(1.8))
    # White noise: no prewhitening.
    white = spectral.akaike(rng.standard_normal(m), rng.standard_normal(m), DT_S, lags=100)
    assert not white.prewhitened


def test_parzen_spectral_window_is_non_negative():
    # the property the substitute relies on: its sampled spectral window never goes negative,
    # while Akaike's W2 has negative side lobes
    big_h = 197
    theta = np.linspace(0, np.pi, 4001)
    lag = np.arange(1, big_h + 1)
    parzen = spectral.lag_window_parzen(big_h)
    window = parzen[0] + 2 * np.cos(np.outer(theta, lag)) @ parzen[1:]
    assert window.min() > -1e-12 * window.max()
    w2 = spectral.lag_window("W2", 100)
    lag = np.arange(1, 100)
    akaike_window = (
        w2[0] + 2 * np.cos(np.outer(theta, lag)) @ w2[1:100] + w2[100] * np.cos(100 * theta)
    )
    assert akaike_window.min() < -0.01 * akaike_window.max()


def _resonant_pair(rng, m=1500, zeta=0.02):
    """Gust-like input and a lightly damped 6.5 Hz output: W2 goes negative beside the peak."""
    x, _ = _red_record(rng, m)
    wn = 2 * np.pi * 6.5
    b, a = scipy.signal.bilinear([wn**2], [1.0, 2 * zeta * wn, wn**2], fs=FS_HZ)
    return x, scipy.signal.lfilter(b, a, x) + 0.3 * x + 1e-3 * rng.standard_normal(m)


def test_prewhitening_never_fails_and_is_disclosed():
    rng = np.random.default_rng(51)
    for _ in range(5):
        x, y = _resonant_pair(rng)
        plain = spectral.akaike(x, y, DT_S, lags=100, prewhiten=False, band_hz=(0.5, 10.0))
        auto = spectral.akaike(x, y, DT_S, lags=100, band_hz=(0.5, 10.0))
        # the pilot is a positive window: ranges are finite numbers, before and after
        for plan in (plain.prewhitening, auto.prewhitening):
            for channel in plan:
                assert np.isfinite(channel.dynamic_range_before)
                assert np.isfinite(channel.dynamic_range_after)
        for channel in auto.prewhitening:
            if channel.dynamic_range_before > 100:
                assert channel.filter.startswith("AR(") and "Burg" in channel.filter
                assert channel.dynamic_range_after <= 100 or "no order" in channel.reason
                # Burg's filter is minimum phase: recolouring 1/|a(f)|² is finite everywhere
                assert np.all(np.abs(np.roots(channel.coefficients)) < 1)
            else:
                assert channel.filter == "none" and "≤ 10²" in channel.reason
        assert not any("inf" in note for note in auto.warnings)
        assert np.all(auto.p_xx > 0) and np.all(auto.p_yy > 0)
        assert np.all((auto.coherency >= 0) & (auto.coherency <= 1))
        assert auto.metadata["prewhitening"]["y"]["reason"]
    forced = spectral.akaike(x, y, DT_S, lags=100, prewhiten="ar")
    assert all(p.order >= 1 for p in forced.prewhitening)
    # gain and phase are recoloured by a_x/a_y: the same response as unwhitened, within R
    white_input = rng.standard_normal(6000)
    out = np.roll(white_input, 3) + 0.1 * rng.standard_normal(6000)
    a = spectral.akaike(white_input, out, DT_S, lags=100, prewhiten=False)
    b = spectral.akaike(white_input, out, DT_S, lags=100, prewhiten="ar")
    both = np.isfinite(a.rel_error) & np.isfinite(b.rel_error)
    distance = np.abs(a.frequency_response - b.frequency_response)[both]
    assert np.all(distance <= (a.rel_error * a.gain + b.rel_error * b.gain)[both])


def test_noncentral_goodman_bound_covers_a_known_bias():
    # an unbiased estimate (flat system, k = 0) of a response shifted by a known b: the central
    # R undercovers A' = A − b, the non-central bound with λ = 2n|b|²/(|A|²(1/γ² − 1)) (true
    # quantities) covers it at δ. 300 records × 97 frequencies, binomial SE from records ≈ 0.4 %.
    rng = np.random.default_rng(52)
    c = 0.3
    coherency = 1 / (1 + c * c)
    counts = {0.0: [], 0.5: [], 2.0: []}
    central_at_two = []
    for _ in range(300):
        x = rng.standard_normal(1500)
        y = x + c * rng.standard_normal(1500)
        result = spectral.akaike(x, y, DT_S, lags=100, shift=0, prewhiten=False)
        inner = slice(2, -2)
        n = result.n_dof[inner]
        sigma = np.sqrt((1 / coherency - 1) / n)  # E|Â − A|² / |A|², |A| = 1
        for ratio, hits in counts.items():
            b = ratio * sigma
            lam = 2 * n * b**2 / (1 / coherency - 1)
            _, bound = spectral.goodman(
                result.coherency[inner], n, 0.95, noncentrality=np.full(n.size, lam[0])
            )
            error = np.abs(result.frequency_response[inner] - (1 - b))
            ok = np.isfinite(bound)
            hits.append(np.mean(error[ok] <= bound[ok] * result.gain[inner][ok]))
            if ratio == 2.0:
                plain = result.rel_error[inner]
                central_at_two.append(np.mean(error[ok] <= plain[ok] * result.gain[inner][ok]))
    for ratio, hits in counts.items():
        mean, se = np.mean(hits), np.std(hits, ddof=1) / np.sqrt(len(hits))
        assert abs(mean - 0.95) < max(4 * se, 0.01), (ratio, mean, se)
    assert np.mean(central_at_two) < 0.75  # R alone misses a bias of 2σ


def test_total_bound_is_goodmans_widened_and_defined_where_r_is():
    rng = np.random.default_rng(53)
    x, y = system_records(rng, 1, 1500, 0.05)
    result = spectral.akaike(x[0], y[0], DT_S, lags=100)
    both = np.isfinite(result.rel_error_total)
    assert both.any() and np.all(np.isfinite(result.rel_error[both]))
    assert np.all(result.rel_error_total[both] >= result.rel_error[both])
    assert np.all(result.rel_bias[both] >= 0)
    frame = result.to_pandas()
    assert {"rel_error_total", "rel_bias", "valid", "invalid_reason"} <= set(frame.columns)
    # too few lags for the resonance: the bias estimate widens the bound where R is too narrow
    few = spectral.akaike(x[0], y[0], DT_S, lags=25)
    widened = np.nanmax(few.rel_error_total / few.rel_error)
    assert widened > 1.5


# ---------------------------------------------------------------------------------------------
# Welch cross-check
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("overlap", [0.0, 0.5])
def test_welch_effective_averages(overlap):
    rng = np.random.default_rng(60)
    count, m = 250, 1500
    x = rng.standard_normal((count, m))
    estimates = np.array(
        [spectral.welch(row, row, DT_S, segment_s=1.0, overlap=overlap).p_xx for row in x]
    )
    result = spectral.welch(x[0], x[0], DT_S, segment_s=1.0, overlap=overlap)
    measured = estimates.mean(0) ** 2 / estimates.var(0, ddof=1)
    ratio = measured[3:-3].mean() / result.n_dof[10]
    assert abs(ratio - 1) < 0.05, ratio  # relative SE ≈ 2 % (250 records × ~44 bins)
    if overlap == 0.0:
        assert result.n_dof[10] == result.n_segments == 15
    # One-sided densities as scipy gives them: white noise of variance 1 → 2Δt per Hz.
    assert estimates[:, 3:-3].mean() == pytest.approx(2 * DT_S, rel=0.01)


def test_akaike_and_welch_agree_within_combined_bounds():
    rng = np.random.default_rng(70)
    x, y = system_records(rng, 20, 6000, 0.5)
    fractions = []
    for row_x, row_y in zip(x, y, strict=True):
        akaike = spectral.akaike(row_x, row_y, DT_S, lags=100)
        welch = spectral.welch(row_x, row_y, DT_S, segment_s=2 * 100 * DT_S)
        np.testing.assert_allclose(akaike.f_hz, welch.f_hz)  # 2hΔt segments: same grid
        both = np.isfinite(akaike.rel_error) & np.isfinite(welch.rel_error)
        distance = np.abs(akaike.frequency_response - welch.frequency_response)
        bound = akaike.rel_error * akaike.gain + welch.rel_error * welch.gain
        fractions.append(np.mean(distance[both] <= bound[both]))
        # Auto spectra agree within the two estimates' combined random error (3 sd in log).
        inner = (akaike.f_hz > 0) & (akaike.f_hz < 20)
        log_ratio = np.log(akaike.p_xx[inner] / welch.p_xx[inner])
        sd = np.sqrt(1 / akaike.n_dof[inner] + 1 / welch.n_dof[inner])
        assert np.mean(np.abs(log_ratio) <= 3 * sd) > 0.95
    # If both regions cover the truth (each ≥ 95 %), the centres are within the summed radii,
    # so per frequency ≥ 90 %; measured 100 % (the two estimates share the data).
    assert np.mean(fractions) >= 0.9


# ---------------------------------------------------------------------------------------------
# result object, tables, plots
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def example():
    rng = np.random.default_rng(80)
    x, y = system_records(rng, 1, 1500, 0.5)
    return spectral.akaike(x[0], y[0], DT_S, lags=100)


def test_to_pandas_columns_and_metadata(example):
    frame = example.to_pandas()
    for column in (
        "f_hz p_xx p_yy p_yx_re p_yx_im gain gain_lo gain_hi phase_rad coherency "
        "coherency_threshold rel_error io_ratio n_dof"
    ).split():
        assert column in frame.columns
    assert frame.attrs["lags"] == 100 and frame.attrs["window"] == "W2"
    assert frame.attrs["n_dof"] == pytest.approx(np.median(example.n_dof[1:-1]))
    assert isinstance(frame.attrs["warnings"], list)
    np.testing.assert_allclose(frame["gain_hi"] - frame["gain"], frame["gain"] * frame["rel_error"])
    with pytest.raises(AttributeError):
        example.lags = 5  # frozen


def test_spectra_table_and_delay_removal(example):
    table = example.to_spectra_table(75.0, delay_s=0.02)
    assert list(table.columns) == [
        "f_hz",
        "omega_radpm",
        "p_ww",
        "p_aa",
        "gain",
        "phase_rad",
        "coherency",
        "rel_error",
        "io_ratio",
        "rel_error_total",
        "valid",
        "invalid_reason",
    ]
    np.testing.assert_allclose(table["omega_radpm"], 2 * np.pi * example.f_hz / 75.0)
    np.testing.assert_allclose(table["p_ww"], example.p_xx)
    removed = example.remove_delay(0.02)
    expected = np.angle(np.exp(1j * (example.phase_rad + 2 * np.pi * example.f_hz * 0.02)))
    np.testing.assert_allclose(removed.phase_rad, expected, atol=1e-12)
    np.testing.assert_allclose(table["phase_rad"], expected, atol=1e-12)
    np.testing.assert_allclose(removed.gain, example.gain)


def test_plot_has_units_on_every_axis(example):
    figure = example.plot(tas_mps=75.0, delay_s=0.02)
    axes = figure.get_axes()
    axes = axes + [child for ax in axes for child in ax.child_axes]
    assert len(axes) == 8  # six panels and the Ω axes of the two spectra
    unit = re.compile(r"\[.+\]")
    for ax in axes:
        for label in (ax.get_xlabel(), ax.get_ylabel()):
            if label:
                assert unit.search(label), label
    labels = " ".join(ax.get_xlabel() + ax.get_ylabel() for ax in axes)
    assert "Ω = 2πf/u_T [rad/m]" in labels and "frequency f [Hz]" in labels
    # titles in words: window, lags, degrees of freedom, confidence, prewhitening
    title = figure.get_suptitle()
    for words in ("window W2", "h = 100 lags", "degrees of freedom", "confidence δ = 0.95"):
        assert words in title
    assert "prewhitening:" in title
    # over a band when asked (the pipeline passes the analysis band)
    banded = example.plot(tas_mps=75.0, band_hz=(0.5, 10.0))
    lo, hi = banded.get_axes()[0].get_xlim()
    assert lo >= 0.45 and hi <= 11.0
    assert "(m/s)²/Hz" in labels and "(m/s²)²/Hz" in labels
    assert axes[0].get_xscale() == "log" and axes[0].get_yscale() == "log"
    welch_figure = spectral.welch(np.arange(100.0) % 7, np.arange(100.0) % 5, DT_S, 0.2).plot()
    assert len(welch_figure.get_axes()) == 6


# ---------------------------------------------------------------------------------------------
# API hygiene
# ---------------------------------------------------------------------------------------------


def test_unknown_keywords_and_bad_values_are_rejected():
    x = np.random.default_rng(0).standard_normal(400)
    with pytest.raises(TypeError):
        spectral.akaike(x, x, DT_S, lag=10)
    with pytest.raises(TypeError):
        spectral.welch(x, x, DT_S, segment=10)
    bad = [
        dict(window="W4"),
        dict(lags=1),
        dict(lags=True),
        dict(shift="late"),
        dict(confidence=1.5),
        dict(pad_factor=0),
        dict(prewhiten="yes"),
        dict(prewhiten=True),
        dict(dof="printed"),
        dict(band_hz=(5.0, 1.0)),
    ]
    for kwargs in bad:
        name = next(iter(kwargs))
        with pytest.raises(ValueError, match=name):
            spectral.akaike(x, x, DT_S, **kwargs)
    with pytest.raises(ValueError, match="dt_s"):
        spectral.akaike(x, x, -1.0)
    with pytest.raises(ValueError, match="y"):
        spectral.akaike(x, x[:-1], DT_S)
    with pytest.raises(ValueError, match="overlap"):
        spectral.welch(x, x, DT_S, overlap=1.0)
    with pytest.raises(ValueError, match="window"):
        spectral.welch(x, x, DT_S, window="nonexistent")
