"""σ estimators for the counting-meter distributions (private; documented in the public module).

- :func:`grouped_normal_fit`: maximum likelihood of a normal law (μ, σ) from counts (or times)
  in bands, optionally truncated to the range the meter can record.
- :func:`rice_fit`: Poisson quasi-likelihood fit of Rice's law N(x) = N0 exp(−(x − μ)²/2σ²) to
  counts at levels.
- :func:`rayleigh_range_sigma`: σ from amplitudes with the narrow-band (Rayleigh) range law.
- :func:`rayleigh_amplitude_sigma`: σ from the same counts, each rise taken as an amplitude.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.optimize
import scipy.special

# A fit needs at least this many occupied bands / levels: with two, a normal law of vanishing
# width centred on the common edge fits any split, so σ is not identified.
MIN_OCCUPIED = 3


def _log_interval_probability(z_lo: np.ndarray, z_hi: np.ndarray) -> np.ndarray:
    """log(Φ(z_hi) − Φ(z_lo)) without cancellation in either tail."""
    flip = z_lo > 0.0
    lo = np.where(flip, -z_hi, z_lo)
    hi = np.where(flip, -z_lo, z_hi)
    log_hi = scipy.special.log_ndtr(hi)
    log_lo = scipy.special.log_ndtr(lo)
    with np.errstate(divide="ignore"):
        return log_hi + np.log1p(-np.exp(log_lo - log_hi))


def _moments(centres: np.ndarray, weights: np.ndarray) -> tuple[float, float]:
    total = weights.sum()
    mean = float((weights * centres).sum() / total)
    spread = float(np.sqrt((weights * (centres - mean) ** 2).sum() / total))
    return mean, spread


def _minimise(objective, mean0: float, sigma0: float) -> tuple[float, float]:
    result = scipy.optimize.minimize(
        lambda p: objective(p[0], math.exp(p[1])),
        x0=np.array([mean0, math.log(sigma0)]),
        method="Nelder-Mead",
        options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 4000},
    )
    mean, log_sigma = result.x
    if not (result.success and np.isfinite(result.fun)):
        return math.nan, math.nan
    return float(mean), float(math.exp(log_sigma))


def grouped_normal_fit(
    band_lo: np.ndarray,
    band_hi: np.ndarray,
    weights: np.ndarray,
    scale: float,
    truncation: tuple[float, float] = (-math.inf, math.inf),
) -> tuple[float, float]:
    """(μ, σ) of the normal law that maximises Σ w_b log P(band b | recorded range)."""
    band_lo = np.asarray(band_lo, dtype=float)
    band_hi = np.asarray(band_hi, dtype=float)
    weights = np.asarray(weights, dtype=float)
    used = weights > 0
    if np.count_nonzero(used) < MIN_OCCUPIED:
        return math.nan, math.nan
    band_lo, band_hi, weights = band_lo[used], band_hi[used], weights[used]
    # Open end bands get a nominal width of one band for the starting values only.
    centres = np.where(
        np.isfinite(band_lo) & np.isfinite(band_hi),
        0.5 * (band_lo + band_hi),
        np.where(np.isfinite(band_lo), band_lo + 0.5 * scale, band_hi - 0.5 * scale),
    )
    mean0, sigma0 = _moments(centres, weights)
    sigma0 = max(sigma0, 0.25 * scale)
    weights = weights / weights.sum()
    trunc_lo, trunc_hi = truncation

    # the recorded range rides as one more interval, so that each evaluation is one call
    edges_lo = np.append(band_lo, trunc_lo)
    edges_hi = np.append(band_hi, trunc_hi)

    def negative_log_likelihood(mean: float, sigma: float) -> float:
        log_p = _log_interval_probability((edges_lo - mean) / sigma, (edges_hi - mean) / sigma)
        value = -(weights * log_p[:-1]).sum() + log_p[-1]
        return float(value) if np.isfinite(value) else math.inf

    return _minimise(negative_log_likelihood, mean0, sigma0)


def rice_fit(levels: np.ndarray, counts: np.ndarray, scale: float) -> tuple[float, float]:
    """(μ, σ) of N0 exp(−(x − μ)²/2σ²) fitted to counts by Poisson quasi-likelihood."""
    levels = np.asarray(levels, dtype=float)
    counts = np.asarray(counts, dtype=float)
    if np.count_nonzero(counts > 0) < MIN_OCCUPIED:
        return math.nan, math.nan
    mean0, sigma0 = _moments(levels, counts)
    sigma0 = max(sigma0, 0.25 * scale)
    weights = counts / counts.sum()

    def negative_log_likelihood(mean: float, sigma: float) -> float:
        # N0 profiled out: N0 = ΣN / Σ g, g = exp(−(x − μ)²/2σ²).
        log_g = -0.5 * ((levels - mean) / sigma) ** 2
        # log Σ g by hand (largest term out): scipy.special.logsumexp's array-API dispatch costs
        # ten times this and the fit evaluates it ~170 times (tests/test_counting_fit.py)
        largest = float(log_g.max())
        value = largest + math.log(float(np.exp(log_g - largest).sum())) - (weights * log_g).sum()
        return float(value) if np.isfinite(value) else math.inf

    return _minimise(negative_log_likelihood, mean0, sigma0)


def rayleigh_amplitude_sigma(amplitude: np.ndarray, counts: np.ndarray) -> float:
    """σ = sqrt(Σ N a² / (2 Σ N)) with amplitudes a (E[a²] = 2σ² for a Rayleigh amplitude)."""
    return 2.0 * rayleigh_range_sigma(amplitude, counts)


def rayleigh_range_sigma(amplitude: np.ndarray, counts: np.ndarray) -> float:
    """σ = sqrt(Σ N h² / (8 Σ N)) with ranges h (E[h²] = 8σ² for a narrow-band Gaussian)."""
    counts = np.asarray(counts, dtype=float)
    total = counts.sum()
    if total <= 0:
        return math.nan
    return float(np.sqrt((counts * np.asarray(amplitude, dtype=float) ** 2).sum() / (8.0 * total)))
