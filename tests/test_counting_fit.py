"""The counting meter's σ fits, made cheap (issue 18), against the formulation they replace.

``rice_fit`` evaluates log Σ exp by hand instead of ``scipy.special.logsumexp`` and
``grouped_normal_fit`` evaluates the recorded range in the same call as the bands; the reference
objectives below are the previous ones, written out, minimised by the same Nelder-Mead.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.optimize
import scipy.special

from pipeline.analysis import _counting_fit as fit
from pipeline.analysis import counting


def _reference_minimise(objective, mean0, sigma0):
    result = scipy.optimize.minimize(
        lambda p: objective(p[0], math.exp(p[1])),
        x0=np.array([mean0, math.log(sigma0)]),
        method="Nelder-Mead",
        options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 4000},
    )
    return float(result.x[0]), float(math.exp(result.x[1]))


def _reference_rice(levels, counts, scale):
    mean0, sigma0 = fit._moments(levels, counts)
    weights = counts / counts.sum()

    def objective(mean, sigma):
        log_g = -0.5 * ((levels - mean) / sigma) ** 2
        return float(scipy.special.logsumexp(log_g) - (weights * log_g).sum())

    return _reference_minimise(objective, mean0, max(sigma0, 0.25 * scale))


@pytest.mark.parametrize("seed", range(6))
def test_rice_fit_equals_the_logsumexp_formulation(seed):
    rng = np.random.default_rng(seed)
    scale = 0.5
    levels = scale * np.arange(-5, 6, dtype=float)
    sigma, mean = rng.uniform(0.4, 1.6), rng.uniform(-0.3, 0.3)
    counts = rng.poisson(400.0 * np.exp(-0.5 * ((levels - mean) / sigma) ** 2)).astype(float)
    got = fit.rice_fit(levels, counts, scale)
    want = _reference_rice(levels, counts, scale)
    # both stop where Nelder-Mead's simplex is within xatol/fatol; the objectives differ by
    # rounding (~1e-16), which moves the stopping point by ~1e-8 of σ at most — six orders
    # below the fit's statistical error (σ/√(2N) ≈ 1e-2 here)
    assert got[1] == pytest.approx(want[1], rel=1e-7)
    assert got[0] == pytest.approx(want[0], abs=1e-7)


def _reference_grouped(band_lo, band_hi, weights, scale, truncation):
    used = weights > 0
    band_lo, band_hi, weights = band_lo[used], band_hi[used], weights[used]
    centres = np.where(
        np.isfinite(band_lo) & np.isfinite(band_hi),
        0.5 * (band_lo + band_hi),
        np.where(np.isfinite(band_lo), band_lo + 0.5 * scale, band_hi - 0.5 * scale),
    )
    mean0, sigma0 = fit._moments(centres, weights)
    weights = weights / weights.sum()

    def objective(mean, sigma):
        log_p = fit._log_interval_probability((band_lo - mean) / sigma, (band_hi - mean) / sigma)
        log_range = fit._log_interval_probability(
            np.array([(truncation[0] - mean) / sigma]), np.array([(truncation[1] - mean) / sigma])
        )[0]
        value = -(weights * log_p).sum() + log_range
        return float(value) if np.isfinite(value) else math.inf

    return _reference_minimise(objective, mean0, max(sigma0, 0.25 * scale))


@pytest.mark.parametrize("truncation", [(-math.inf, math.inf), (-1.25, math.inf), (-math.inf, 1.0)])
def test_grouped_normal_fit_is_bit_identical_to_two_calls(truncation):
    rng = np.random.default_rng(7)
    scale = 0.5
    edges = scale * np.arange(-6, 7, dtype=float)
    band_lo = np.concatenate(([-math.inf], edges))
    band_hi = np.concatenate((edges, [math.inf]))
    sample = rng.normal(0.1, 0.9, 3000)
    sample = sample[(sample > truncation[0]) & (sample < truncation[1])]
    weights = np.histogram(sample, np.concatenate(([-1e9], edges, [1e9])))[0].astype(float)
    got = fit.grouped_normal_fit(band_lo, band_hi, weights, scale, truncation)
    # the same elementwise arithmetic on the same numbers: equal to the last bit
    assert got == _reference_grouped(band_lo, band_hi, weights, scale, truncation)


@pytest.fixture(scope="module")
def counts():
    rng = np.random.default_rng(11)
    # a Gauss-Markov record, long enough that every distribution has occupied bands
    x = np.zeros(20000)
    for k in range(1, x.size):
        x[k] = 0.95 * x[k - 1] + 0.3 * rng.standard_normal()
    return counting.count(x, 0.01, 0.25, n_levels=11)


def test_table_and_figure_take_the_sigma_already_fitted(counts):
    sigmas = counts.sigma()
    own = counts.to_pandas()
    given = counts.to_pandas(sigma=sigmas)
    assert own.equals(given)
    assert counts.plot(sigma=sigmas) is not None


@pytest.mark.parametrize(
    "bad", [{"time_above": 1.0}, {**dict.fromkeys(counting._SIGMA_KEYS, 1.0), "extra": 1.0}]
)
def test_a_sigma_mapping_must_hold_exactly_the_sigma_keys(counts, bad):
    with pytest.raises(ValueError, match="sigma: a mapping must hold exactly the keys"):
        counts.to_pandas(sigma=bad)
