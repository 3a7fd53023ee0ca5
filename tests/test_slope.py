"""Spectral-slope estimators on exact power-law records synthesised in the sampled domain.

The records are Gaussian with one-sided density G(f) = f^n (f ≥ 0.1 Hz; flat below) for the
*sampled* process: Fourier amplitudes on a periodic grid twice the record length, inverse FFT,
first half kept. No aliasing enters (the spectrum is defined up to Nyquist), and the record is
not periodic, so leakage is as in real data.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.optimize
import scipy.stats

from pipeline.analysis import slope

DT_S = 0.01
TRUE_SLOPE = -5.0 / 3.0


def power_law_records(rng, count, n_samples, exponent=TRUE_SLOPE, f_c_hz=0.1, factor=2):
    """Records of one-sided density f^exponent (f ≥ f_c), variance-exact FFT synthesis."""
    n_grid = factor * n_samples
    f_hz = np.fft.rfftfreq(n_grid, DT_S)
    psd = np.where(f_hz >= f_c_hz, np.maximum(f_hz, f_c_hz) ** exponent, f_c_hz**exponent)
    psd[0] = 0.0
    # E|Z_k|² = G(f_k) N / (2Δt) gives var x = Σ G Δf for irfft's normalisation.
    scale = np.sqrt(psd * n_grid / (4 * DT_S))
    records = np.empty((count, n_samples))
    for index in range(count):
        z = rng.standard_normal(f_hz.size) + 1j * rng.standard_normal(f_hz.size)
        records[index] = np.fft.irfft(z * scale, n_grid)[:n_samples]
    return records


@pytest.fixture(scope="module")
def long_records():
    """Whittle fits of 1000 records of 300 s, and the first 200 records themselves.

    1000 records: coverage SE 0.7 %, so 93–97 % is ±2.9 SE around 95 %. Records are made in
    blocks so that only 200 of them (48 MB) are kept.
    """
    rng = np.random.default_rng(100)
    fits, kept = [], []
    for _ in range(10):
        block = power_law_records(rng, 100, 30_000)
        fits += [slope.fit(record, DT_S) for record in block]
        if len(kept) < 200:
            kept.extend(block)
    return fits, np.array(kept)


def test_whittle_mean_and_coverage_on_exact_records(long_records):
    fits, _ = long_records
    slopes = np.array([item.slope for item in fits])
    stderrs = np.array([item.stderr for item in fits])
    covered = np.mean([item.ci95[0] <= TRUE_SLOPE <= item.ci95[1] for item in fits])
    # Issue acceptance: mean within 0.01 (measured bias +0.001, SE of the mean 0.0008).
    assert abs(slopes.mean() - TRUE_SLOPE) < 0.01, slopes.mean()
    assert 0.93 <= covered <= 0.97, covered
    # The interval is honest: mean stderr equals the scatter (±6 %: SE of an sd from 1000).
    assert stderrs.mean() == pytest.approx(slopes.std(ddof=1), rel=0.06)
    assert all(item.prewhitened and not item.warnings for item in fits[:5])
    assert fits[0].band_hz == (0.5, 10.0) and fits[0].n_frequencies == 2850


def test_tr89_loglog_is_biased_and_flagged(long_records):
    _, records = long_records
    tr89 = [slope.fit(record, DT_S, method="loglog") for record in records]
    slopes = np.array([item.slope for item in tr89])
    bias = slopes.mean() - TRUE_SLOPE
    standard_error = slopes.std(ddof=1) / np.sqrt(slopes.size)
    # Least squares on the unwhitened lag-window (h = 100, W2) spectrum: measured bias −0.11,
    # about 9 SE; its textbook interval covers the truth in only ~40 % of records.
    assert bias < -0.05 and abs(bias) > 4 * standard_error, (bias, standard_error)
    covered = np.mean([item.ci95[0] <= TRUE_SLOPE <= item.ci95[1] for item in tr89])
    assert covered < 0.8, covered
    assert all(any("biased" in note for note in item.warnings) for item in tr89)
    assert not tr89[0].prewhitened and tr89[0].n_frequencies == 20
    raw = slope.fit(records[0], DT_S, method="loglog", lags=None)
    assert any("biased" in note for note in raw.warnings)
    unwhitened = slope.fit(records[0], DT_S, prewhiten=False)
    assert any("leakage" in note for note in unwhitened.warnings)


def test_whittle_is_the_likelihood_maximum():
    record = power_law_records(np.random.default_rng(101), 1, 6000)[0]
    result = slope.fit(record, DT_S, band_hz=(0.5, 10.0))
    # Independent: periodogram of the differences, model c f^n 4 sin²(πfΔt), both parameters
    # free, Nelder–Mead; numerical Hessian for the standard error.
    diff = np.diff(record)
    f_hz = np.fft.rfftfreq(diff.size, DT_S)
    ordinates = 2 * DT_S / diff.size * np.abs(np.fft.rfft(diff)) ** 2
    inside = (f_hz >= 0.5) & (f_hz <= 10.0)
    f_hz, ordinates = f_hz[inside], ordinates[inside]
    transfer = 4 * np.sin(np.pi * f_hz * DT_S) ** 2

    def negative_log_likelihood(params):
        log_c, n = params
        model = np.exp(log_c) * f_hz**n * transfer
        return np.sum(np.log(model) + ordinates / model)

    start = np.array([np.log(result.coefficient) + 0.3, result.slope + 0.2])
    best = scipy.optimize.minimize(
        negative_log_likelihood,
        start,
        method="Nelder-Mead",
        options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 20000},
    )
    assert result.slope == pytest.approx(best.x[1], abs=1e-6)
    assert np.log(result.coefficient) == pytest.approx(best.x[0], abs=1e-6)
    step = 1e-4
    hessian = np.empty((2, 2))
    for i in range(2):
        for j in range(2):
            e_i, e_j = np.eye(2)[i] * step, np.eye(2)[j] * step
            hessian[i, j] = (
                negative_log_likelihood(best.x + e_i + e_j)
                - negative_log_likelihood(best.x + e_i - e_j)
                - negative_log_likelihood(best.x - e_i + e_j)
                + negative_log_likelihood(best.x - e_i - e_j)
            ) / (4 * step**2)
    assert result.stderr == pytest.approx(np.sqrt(np.linalg.inv(hessian)[1, 1]), rel=1e-3)
    assert result.ci95 == pytest.approx(
        (result.slope - 1.959964 * result.stderr, result.slope + 1.959964 * result.stderr)
    )


@pytest.mark.parametrize("exponent", [-1.0, -2.5])
def test_whittle_other_exponents(exponent):
    records = power_law_records(np.random.default_rng(102), 60, 6000, exponent=exponent)
    slopes = np.array([slope.fit(record, DT_S).slope for record in records])
    standard_error = slopes.std(ddof=1) / np.sqrt(slopes.size)
    assert abs(slopes.mean() - exponent) < 4 * standard_error + 0.005  # 4 SE + small-J bias


def test_spatial_frequency_form():
    record = power_law_records(np.random.default_rng(103), 1, 3000)[0]
    tas_mps = 75.0
    in_f = slope.fit(record, DT_S, tas_mps=tas_mps)
    assert in_f.band_radpm == pytest.approx((2 * np.pi * 0.5 / tas_mps, 2 * np.pi * 10 / tas_mps))
    # Φ(Ω) dΩ = G(f) df with f = u_T Ω / 2π.
    omega = np.array([0.1, 0.5])
    f_hz = tas_mps * omega / (2 * np.pi)
    phi = in_f.coefficient_omega * omega**in_f.slope
    np.testing.assert_allclose(phi, in_f.model(f_hz) * tas_mps / (2 * np.pi), rtol=1e-12)
    in_omega = slope.fit(record, DT_S, tas_mps=tas_mps, band_radpm=in_f.band_radpm)
    assert in_omega.slope == pytest.approx(in_f.slope, abs=1e-12)
    assert in_omega.band_hz == pytest.approx(in_f.band_hz)
    frame = in_f.to_pandas()
    np.testing.assert_allclose(frame["omega_radpm"], 2 * np.pi * frame["f_hz"] / tas_mps)
    with pytest.raises(ValueError, match="tas_mps"):
        slope.fit(record, DT_S, band_radpm=(0.04, 0.9))


def test_ensemble_of_eight_short_records():
    # TR-89's case: eight 15-s records. 250 ensembles → coverage SE 1.4 %; measured 94 %.
    records = power_law_records(np.random.default_rng(104), 2000, 1500)
    for method in ("ivw", "t"):
        ensembles = [
            slope.combine([slope.fit(r, DT_S) for r in records[8 * j : 8 * j + 8]], method=method)
            for j in range(250)
        ]
        covered = np.mean([e.ci95[0] <= TRUE_SLOPE <= e.ci95[1] for e in ensembles])
        assert 0.90 <= covered <= 0.99, (method, covered)  # ±3 SE around 95 %
        means = np.array([e.slope for e in ensembles])
        assert abs(means.mean() - TRUE_SLOPE) < 0.01
    single = slope.fit(records[0], DT_S)
    assert 0.09 < single.stderr < 0.15  # the notes: 0.12–0.15 for a 15-s record
    wrapped = slope.fit_ensemble(list(records[:8]), DT_S)
    direct = slope.combine([slope.fit(r, DT_S) for r in records[:8]])
    assert wrapped.slope == pytest.approx(direct.slope) and wrapped.n_records == 8


def test_combine_formulas_and_heterogeneity():
    template = slope.fit(power_law_records(np.random.default_rng(105), 1, 1500)[0], DT_S)

    def fake(value, stderr):
        return slope.SlopeFit(
            **{**template.__dict__, "slope": value, "stderr": stderr, "warnings": ()}
        )

    fits = [fake(-1.6, 0.1), fake(-1.8, 0.2), fake(-1.7, 0.1)]
    weights = np.array([100.0, 25.0, 100.0])
    values = np.array([-1.6, -1.8, -1.7])
    ivw = slope.combine(fits)
    assert ivw.slope == pytest.approx(np.sum(weights * values) / weights.sum())
    assert ivw.stderr == pytest.approx(1 / np.sqrt(weights.sum()))
    t_based = slope.combine(fits, method="t")
    assert t_based.slope == pytest.approx(values.mean())
    half = scipy.stats.t.ppf(0.975, 2) * values.std(ddof=1) / np.sqrt(3)
    assert t_based.ci95 == pytest.approx((values.mean() - half, values.mean() + half))
    spread = slope.combine([fake(-1.0, 0.01), fake(-2.0, 0.01)])
    assert spread.heterogeneity_p < 1e-6 and any("Cochran" in n for n in spread.warnings)
    json.dumps(ivw.to_dict())
    json.dumps(template.to_dict())


def test_plot_and_tables():
    record = power_law_records(np.random.default_rng(106), 1, 3000)[0]
    result = slope.fit(record, DT_S, tas_mps=75.0)
    figure = result.plot()
    ax = figure.get_axes()[0]
    assert "[Hz]" in ax.get_xlabel() and "(m/s)²/Hz" in ax.get_ylabel()
    assert "rad/m" in ax.child_axes[0].get_xlabel()
    frame = result.to_pandas()
    assert {"f_hz", "psd", "model"} <= set(frame.columns)
    assert frame.attrs["slope"] == result.slope
    with pytest.raises(AttributeError):
        result.slope = 0.0


def test_unknown_keywords_and_bad_values_are_rejected():
    x = np.random.default_rng(0).standard_normal(3000)
    with pytest.raises(TypeError):
        slope.fit(x, DT_S, band=(1, 2))
    with pytest.raises(TypeError):
        slope.combine([], how="ivw")
    for kwargs, name in [
        (dict(method="ols"), "method"),
        (dict(band_hz=(0.0, 10.0)), "band_hz"),
        (dict(band_hz=(1.0, 80.0)), "band_hz"),
        (dict(band_hz=(5.0, 1.0)), "band_hz"),
        (dict(tas_mps=-1.0), "tas_mps"),
        (dict(prewhiten="yes"), "prewhiten"),
        (dict(method="loglog", lags=1), "lags"),
    ]:
        with pytest.raises(ValueError, match=name):
            slope.fit(x, DT_S, **kwargs)
    with pytest.raises(ValueError, match="dt_s"):
        slope.fit(x, 0.0)
    with pytest.raises(ValueError, match="constant"):  # calm air: log of zero ordinates
        slope.fit(np.full(3000, 0.25), DT_S)
    with pytest.raises(ValueError, match="method"):
        slope.combine([slope.fit(x, DT_S), slope.fit(x, DT_S)], method="median")
    with pytest.raises(ValueError, match="fits"):
        slope.combine([slope.fit(x, DT_S)])
