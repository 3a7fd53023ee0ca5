"""Coverage of the cross-spectral error bounds over synthetic linear systems with a known response.

A setting is a bilinear-discretised second-order resonance H(f) (natural frequency f_n, damping
ζ) driven by white or gust-like (f^−5/3) input x, observed with output noise, estimated by
:func:`pipeline.analysis.spectral.akaike` with h lags and one of Akaike's windows. The truth is
the exact discrete H(f) (``scipy.signal.freqz``).

Output noise ``"shaped"``: y = H·(x + c·n) with n independent of x and of x's spectrum, so the
coherency is the setting's value 1/(1 + c²) at every frequency. ``"white"``: y = H·x + σ·n with
white n; the coherency then varies with frequency (high at the resonance).

The estimator is told the band of interest, 0.5–20 Hz (its dynamic-range rule for prewhitening
looks there, as the pipeline's looks at the analysis band). Coverage is counted over all
interior frequencies 0 < f < Nyquist whose true coherency is at least 0.5 and where the bound is
defined (R < 1 for Goodman, R_total < 1 for the total bound):
the fraction of those (record, frequency) pairs with |Â − A| ≤ bound·|Â|. The defined fractions
are reported beside. Records are independent; frequencies within a record are not, so the
standard error comes from the per-record coverages.

Usable outside the tests (``benchmarks/error_bound_coverage.py``) with ``tests/`` on the path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal

from pipeline.analysis import spectral

DT_S = 0.01
SETTLE = 3000  # samples discarded so the filter is in steady state
MIN_TRUE_COHERENCY = 0.5
BAND_HZ = (0.5, 20.0)  # band of interest: 1/6 … 7 × the 3 Hz resonance
COUNT_BAND_HZ = None  # counted: every interior frequency (0 < f < Nyquist)


@dataclass(frozen=True)
class Setting:
    """One cell of the coverage grid."""

    coherency: float | None  # shaped noise: the coherency at every frequency
    damping: float
    lags: int
    window: str = "W2"
    natural_frequency_hz: float = 3.0
    n_samples: int = 1500
    input: str = "white"  # "white" or "gust" (f^−5/3)
    noise_std: float | None = None  # white output noise of this rms instead of shaped noise

    def label(self) -> str:
        noise = (
            f"γ²={self.coherency:g}" if self.noise_std is None else f"white σ_n={self.noise_std:g}"
        )
        return (
            f"{noise} ζ={self.damping:g} h={self.lags} {self.window} "
            f"{self.input} M={self.n_samples}"
        )


def system(setting: Setting):
    wn = 2.0 * np.pi * setting.natural_frequency_hz
    return scipy.signal.bilinear([wn**2], [1.0, 2.0 * setting.damping * wn, wn**2], fs=1 / DT_S)


def _inputs(rng, setting: Setting, count: int) -> np.ndarray:
    n = setting.n_samples + SETTLE
    if setting.input == "white":
        return rng.standard_normal((count, n))
    # exact f^−5/3 spectrum above 0.1 Hz (flat below) by Fourier synthesis on a 4× longer grid
    n_long = 4 * n
    f = np.fft.rfftfreq(n_long, DT_S)
    psd = np.maximum(f, 0.1) ** (-5.0 / 3.0)
    psd[0] = 0.0
    shape = (count, f.size)
    amplitude = (rng.standard_normal(shape) + 1j * rng.standard_normal(shape)) * np.sqrt(psd)
    records = np.fft.irfft(amplitude, n_long, axis=1)[:, :n]
    return records / records.std(axis=1, keepdims=True)


def records(setting: Setting, count: int, seed: int):
    """(x, y) arrays of shape (count, M) for a setting, and the exact response function."""
    rng = np.random.default_rng(seed)
    b, a = system(setting)
    x = _inputs(rng, setting, count)
    if setting.noise_std is None:
        c = np.sqrt(1.0 / setting.coherency - 1.0)
        y = scipy.signal.lfilter(b, a, x + c * _inputs(rng, setting, count), axis=1)
    else:
        y = scipy.signal.lfilter(b, a, x, axis=1)
        y = y + setting.noise_std * rng.standard_normal(y.shape)

    def response(f_hz):
        return scipy.signal.freqz(b, a, worN=f_hz, fs=1 / DT_S)[1]

    return x[:, SETTLE:], y[:, SETTLE:], response


@dataclass(frozen=True)
class Coverage:
    """Coverage of Goodman's R and of the total bound in one setting."""

    setting: Setting
    n_records: int
    goodman: float
    goodman_se: float
    goodman_defined: float
    total: float
    total_se: float
    total_defined: float

    def row(self) -> str:
        return (
            f"{self.setting.label():44s} total {self.total:6.1%} ± {self.total_se:4.1%} "
            f"(defined {self.total_defined:4.0%})   Goodman {self.goodman:6.1%} ± "
            f"{self.goodman_se:4.1%} (defined {self.goodman_defined:4.0%})"
        )


def _fraction(hits: list[np.ndarray]) -> tuple[float, float]:
    total = np.concatenate(hits)
    per_record = np.array([h.mean() for h in hits if h.size])
    se = per_record.std(ddof=1) / np.sqrt(per_record.size) if per_record.size > 1 else np.nan
    return float(total.mean()), float(se)


def coverage(setting: Setting, n_records: int = 300, seed: int = 1) -> Coverage:
    """Coverage of R and R_total at the setting's confidence 0.95 over ``n_records`` records."""
    x, y, response = records(setting, n_records, seed)
    goodman_hits, total_hits, goodman_defined, total_defined = [], [], [], []
    for row_x, row_y in zip(x, y, strict=True):
        result = spectral.akaike(
            row_x, row_y, DT_S, lags=setting.lags, window=setting.window, band_hz=BAND_HZ
        )
        in_band = np.ones(result.f_hz.size, bool)
        in_band[[0, -1]] = False
        if COUNT_BAND_HZ is not None:
            in_band &= (result.f_hz >= COUNT_BAND_HZ[0]) & (result.f_hz <= COUNT_BAND_HZ[1])
        truth = response(result.f_hz)
        estimate = result.frequency_response
        if setting.noise_std is None:
            true_coherency = np.full(truth.size, setting.coherency)
        else:
            power = np.abs(truth) ** 2
            true_coherency = power / (power + setting.noise_std**2)
        counted = true_coherency >= MIN_TRUE_COHERENCY
        counted &= in_band
        error = np.abs(estimate - truth)
        for bound, hits, defined in (
            (result.rel_error, goodman_hits, goodman_defined),
            (result.rel_error_total, total_hits, total_defined),
        ):
            ok = counted & np.isfinite(bound)
            hits.append(error[ok] <= bound[ok] * np.abs(estimate[ok]))
            defined.append(ok.sum() / max(counted.sum(), 1))
    goodman, goodman_se = _fraction(goodman_hits)
    total, total_se = _fraction(total_hits)
    return Coverage(
        setting,
        n_records,
        goodman,
        goodman_se,
        float(np.mean(goodman_defined)),
        total,
        total_se,
        float(np.mean(total_defined)),
    )
