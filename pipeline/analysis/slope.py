"""Spectral slope n of a power law P(f) = c f^n fitted over a band, with a 95 % interval.

Two estimators:

``"whittle"`` (default)
    Whittle (frequency-domain Gaussian) likelihood of the periodogram of the *first differences*
    at the Fourier frequencies inside the band, with the model c f^n |1 − e^{−2πifΔt}|². The
    differencing transfer function 4 sin²(πfΔt) is part of the model, so no recolouring of
    data is needed and the slope refers to the undifferenced record. Differencing turns a
    −5/3 spectrum nearly flat (+1/3), which removes the leakage that biases periodogram fits
    of steep spectra. c is profiled out; the interval is n̂ ± 1.96 se with se from the observed
    Fisher information of (log c, n). Periodogram ordinates are taken as independent
    exponentials (Gaussian data).

``"loglog"``
    TR-89 style: ordinary least squares of log P on log f of a lag-window spectrum (Akaike,
    h = ``lags``, window W2, no prewhitening by default) or of the raw periodogram
    (``lags=None``), with the textbook t-interval from the residual scatter. That interval
    ignores leakage and the correlation of neighbouring smoothed estimates: the method is
    biased for steep spectra and is kept for comparison only; its results carry a warning.

Densities are one-sided per Hz. With ``tas_mps`` the fit is also expressed against spatial
frequency Ω = 2πf/u_T [rad/m]: the slope is the same, the band converts, and the coefficient
of Φ(Ω) = c_Ω Ω^n is c (u_T/2π)^{n+1}.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
import scipy.fft
import scipy.stats

from pipeline.analysis import spectral

__all__ = ["EnsembleSlope", "SlopeFit", "combine", "fit", "fit_ensemble"]

_Z95 = float(scipy.stats.norm.ppf(0.975))
_LOGLOG_WARNING = (
    "log-log least squares (TR-89 style): biased for steep spectra, and its interval ignores "
    "leakage and the correlation of neighbouring estimates; for comparison only"
)
_UNWHITENED_WARNING = (
    "Whittle fit of an unwhitened periodogram: leakage of a steep spectrum biases the slope"
)


@dataclass(frozen=True)
class SlopeFit:
    """Power-law fit P(f) = c f^n of one record over a band.

    Attributes
    ----------
    slope : float
        Exponent n [-].
    ci95 : tuple of float
        95 % interval of n [-].
    stderr : float
        Standard error of n [-].
    band_hz : tuple of float
        Band of the fit [Hz].
    method : str
        ``"whittle"`` or ``"loglog"``.
    n_frequencies : int
        Number of spectral ordinates in the band [-].
    coefficient : float
        c of the one-sided density G(f) = c f^n, i.e. G at 1 Hz [(x unit)²/Hz].
    prewhitened : bool
        Whether the spectrum was estimated from first differences.
    tas_mps : float or None
        True airspeed for the Ω form [m/s].
    band_radpm : tuple of float or None
        Band in spatial frequency, 2π band_hz / u_T [rad/m].
    coefficient_omega : float or None
        c_Ω of Φ(Ω) = c_Ω Ω^n (one-sided per rad/m) [(x unit)²/(rad/m)].
    f_hz : numpy.ndarray
        Frequencies of the fitted ordinates [Hz].
    psd : numpy.ndarray
        Fitted ordinates as one-sided densities of the undifferenced record (periodogram
        recoloured by 1/(4 sin²(πfΔt)) if differenced) [(x unit)²/Hz].
    warnings : tuple of str
        Caveats of the method or the data.
    """

    slope: float
    ci95: tuple[float, float]
    stderr: float
    band_hz: tuple[float, float]
    method: str
    n_frequencies: int
    coefficient: float
    prewhitened: bool
    tas_mps: float | None
    band_radpm: tuple[float, float] | None
    coefficient_omega: float | None
    f_hz: np.ndarray
    psd: np.ndarray
    warnings: tuple[str, ...]

    def model(self, f_hz) -> np.ndarray:
        """Fitted density c f^n at the given frequencies.

        Parameters
        ----------
        f_hz : array_like
            Frequencies [Hz].

        Returns
        -------
        numpy.ndarray
            One-sided density [(x unit)²/Hz].
        """
        return self.coefficient * np.asarray(f_hz, dtype=float) ** self.slope

    def to_dict(self) -> dict:
        """Scalars for ``summary.json`` (no arrays)."""
        return {
            "slope": self.slope,
            "ci95": list(self.ci95),
            "stderr": self.stderr,
            "band_hz": list(self.band_hz),
            "method": self.method,
            "n_frequencies": self.n_frequencies,
            "coefficient": self.coefficient,
            "prewhitened": self.prewhitened,
            "tas_mps": self.tas_mps,
            "band_radpm": None if self.band_radpm is None else list(self.band_radpm),
            "coefficient_omega": self.coefficient_omega,
            "warnings": list(self.warnings),
        }

    def to_pandas(self) -> pd.DataFrame:
        """Fitted ordinates and model, one row per frequency (``f_hz, psd, model``; ``omega_radpm``
        and ``psd_omega`` too when ``tas_mps`` is set), settings in ``attrs``."""
        columns = {"f_hz": self.f_hz, "psd": self.psd, "model": self.model(self.f_hz)}
        if self.tas_mps is not None:
            columns["omega_radpm"] = 2.0 * np.pi * self.f_hz / self.tas_mps
            columns["psd_omega"] = self.psd * self.tas_mps / (2.0 * np.pi)
        frame = pd.DataFrame(columns)
        frame.attrs.update(self.to_dict())
        return frame

    def plot(self, unit: str = "m/s"):
        """Log-log plot of the fitted ordinates with the fitted power law.

        Parameters
        ----------
        unit : str, optional
            Unit of the record for the axis label.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from matplotlib.figure import Figure

        figure = Figure(figsize=(6.0, 4.5), layout="constrained")
        ax = figure.subplots()
        ax.loglog(self.f_hz, self.psd, ".", ms=2, alpha=0.5, label="spectrum")
        lo, hi = self.ci95
        ax.loglog(
            self.f_hz,
            self.model(self.f_hz),
            "k-",
            label=f"n = {self.slope:.3f} [{lo:.3f}, {hi:.3f}] ({self.method})",
        )
        ax.set_xlabel("f [Hz]")
        ax.set_ylabel(f"P [({unit})²/Hz]")
        if self.tas_mps is not None:
            speed = self.tas_mps
            top = ax.secondary_xaxis(
                "top",
                functions=(
                    lambda f: 2.0 * np.pi * np.asarray(f) / speed,
                    lambda omega: np.asarray(omega) * speed / (2.0 * np.pi),
                ),
            )
            top.set_xlabel("Ω [rad/m]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize="small")
        return figure


@dataclass(frozen=True)
class EnsembleSlope:
    """Mean slope of several records with its 95 % interval.

    Attributes
    ----------
    slope : float
        Combined slope [-].
    ci95 : tuple of float
        95 % interval [-].
    stderr : float
        Standard error of the combined slope [-].
    method : str
        ``"ivw"`` (inverse-variance weighted, normal interval) or ``"t"`` (plain mean, Student t
        interval from the scatter between records).
    n_records : int
        Number of records [-].
    slopes : tuple of float
        Per-record slopes [-].
    stderrs : tuple of float
        Per-record standard errors [-].
    heterogeneity_p : float
        p-value of Cochran's Q test that all records share one slope [-].
    band_hz : tuple of float
        Common band [Hz].
    warnings : tuple of str
        Caveats.
    """

    slope: float
    ci95: tuple[float, float]
    stderr: float
    method: str
    n_records: int
    slopes: tuple[float, ...]
    stderrs: tuple[float, ...]
    heterogeneity_p: float
    band_hz: tuple[float, float]
    warnings: tuple[str, ...]

    def to_dict(self) -> dict:
        """Scalars and per-record slopes for ``summary.json``."""
        return {
            "slope": self.slope,
            "ci95": list(self.ci95),
            "stderr": self.stderr,
            "method": self.method,
            "n_records": self.n_records,
            "slopes": list(self.slopes),
            "stderrs": list(self.stderrs),
            "heterogeneity_p": self.heterogeneity_p,
            "band_hz": list(self.band_hz),
            "warnings": list(self.warnings),
        }

    def to_pandas(self) -> pd.DataFrame:
        """One row per record: ``slope``, ``stderr``."""
        frame = pd.DataFrame({"slope": self.slopes, "stderr": self.stderrs})
        frame.attrs.update(self.to_dict())
        return frame


def fit(
    x,
    dt_s: float,
    band_hz: tuple[float, float] = (0.5, 10.0),
    method: str = "whittle",
    tas_mps: float | None = None,
    band_radpm: tuple[float, float] | None = None,
    prewhiten: bool | None = None,
    lags: int | None = 100,
) -> SlopeFit:
    """Fit P(f) = c f^n to the spectrum of one record over a band.

    Parameters
    ----------
    x : array_like
        Record, 1-D, uniformly sampled [x unit].
    dt_s : float
        Sampling interval [s].
    band_hz : (float, float), optional
        Band of the fit [Hz]; 0 < lo < hi ≤ Nyquist.
    method : {"whittle", "loglog"}, optional
        Estimator (see the module docstring).
    tas_mps : float, optional
        True airspeed for the Ω (rad/m) form of the result [m/s].
    band_radpm : (float, float), optional
        Band in spatial frequency instead of ``band_hz`` (needs ``tas_mps``) [rad/m].
    prewhiten : bool, optional
        Use first differences (default True for "whittle", False for "loglog", as TR-89 did).
    lags : int or None, optional
        "loglog" only: lags h of the Akaike W2 spectrum that is fitted; None fits the raw
        periodogram [-].

    Returns
    -------
    SlopeFit
        Slope, 95 % interval, coefficient and the fitted ordinates.
    """
    data = np.asarray(x, dtype=float)
    if data.ndim != 1 or data.size < 16:
        raise ValueError(f"x must be a 1-D array of at least 16 samples, got shape {data.shape}")
    if not np.all(np.isfinite(data)):
        raise ValueError("x must be finite (no NaN or inf)")
    if np.ptp(data) == 0.0:  # calm air, a dead channel: a spectrum of zeros has no slope
        raise ValueError("x is constant: a record without fluctuation has no spectral slope")
    dt_s = spectral._positive_float(dt_s, "dt_s")
    if method not in ("whittle", "loglog"):
        raise ValueError(f"method must be 'whittle' or 'loglog', got {method!r}")
    if tas_mps is not None:
        tas_mps = spectral._positive_float(tas_mps, "tas_mps")
    nyquist = 0.5 / dt_s
    if band_radpm is not None:
        if tas_mps is None:
            raise ValueError("band_radpm needs tas_mps (to convert Ω to f)")
        lo_o, hi_o = spectral._band_pair(band_radpm, math.inf, "band_radpm")
        band = (lo_o * tas_mps / (2 * np.pi), hi_o * tas_mps / (2 * np.pi))
    else:
        band = spectral._band_pair(band_hz, nyquist, "band_hz")
    if band[0] <= 0 or band[1] > nyquist * (1 + 1e-12):
        raise ValueError(f"band_hz must satisfy 0 < lo < hi ≤ Nyquist = {nyquist:g} Hz, got {band}")
    if prewhiten not in (None, True, False):
        raise ValueError(f"prewhiten must be True, False or None, got {prewhiten!r}")
    if prewhiten is None:
        prewhiten = method == "whittle"
    if lags is not None:
        lags = spectral._int_at_least(lags, "lags", 2)

    warnings: list[str] = []
    if method == "whittle":
        f_hz, ordinates, colour = _periodogram(data, dt_s, prewhiten, band)
        if f_hz.size < 3:
            raise ValueError(f"band_hz {band} holds fewer than 3 Fourier frequencies")
        slope, log_c, stderr = _whittle(np.log(f_hz), ordinates / colour, colour)
        if not prewhiten:
            warnings.append(_UNWHITENED_WARNING)
        psd = ordinates / colour
    else:
        warnings.append(_LOGLOG_WARNING)
        if lags is None:
            f_hz, ordinates, colour = _periodogram(data, dt_s, prewhiten, band)
            psd = ordinates / colour
        else:
            estimate = spectral.akaike(
                data,
                data,
                dt_s,
                lags=lags,
                window="W2",
                shift=0,
                prewhiten="difference" if prewhiten else False,
            )
            inside = (estimate.f_hz >= band[0]) & (estimate.f_hz <= band[1])
            f_hz = estimate.f_hz[inside]
            psd = estimate.p_xx[inside]
        if f_hz.size < 3:
            raise ValueError(f"band_hz {band} holds fewer than 3 spectral estimates")
        if np.any(~(psd > 0)):
            warnings.append("non-positive spectral estimates in the band were dropped")
        keep = psd > 0
        slope, log_c, stderr, t_quantile = _loglog(np.log(f_hz[keep]), np.log(psd[keep]))
    coefficient = float(np.exp(log_c))
    if method == "loglog":
        half = t_quantile * stderr
    else:
        half = _Z95 * stderr
    ci95 = (float(slope - half), float(slope + half))
    band_radpm_out = None
    coefficient_omega = None
    if tas_mps is not None:
        band_radpm_out = (2 * np.pi * band[0] / tas_mps, 2 * np.pi * band[1] / tas_mps)
        coefficient_omega = float(coefficient * (tas_mps / (2 * np.pi)) ** (slope + 1.0))
    return SlopeFit(
        slope=float(slope),
        ci95=ci95,
        stderr=float(stderr),
        band_hz=(float(band[0]), float(band[1])),
        method=method,
        n_frequencies=int(f_hz.size),
        coefficient=coefficient,
        prewhitened=bool(prewhiten),
        tas_mps=tas_mps,
        band_radpm=band_radpm_out,
        coefficient_omega=coefficient_omega,
        f_hz=spectral._readonly(f_hz),
        psd=spectral._readonly(psd),
        warnings=tuple(warnings),
    )


def _periodogram(data, dt_s, prewhiten, band):
    """One-sided periodogram (of first differences if prewhiten) at Fourier frequencies in band.

    Returns the frequencies, the ordinates of the series that was transformed, and the
    transfer function applied to it (4 sin²(πfΔt) when differenced, else 1).
    """
    series = np.diff(data) if prewhiten else data - data.mean()
    n_used = series.size
    coefficients = scipy.fft.rfft(series)
    f_all = np.arange(coefficients.size) / (n_used * dt_s)
    inside = (f_all >= band[0]) & (f_all <= band[1]) & (f_all > 0)
    # Exclude the Nyquist ordinate: it is real (χ²₁), not exponential.
    if n_used % 2 == 0:
        inside[-1] = False
    f_hz = f_all[inside]
    ordinates = 2.0 * dt_s / n_used * np.abs(coefficients[inside]) ** 2
    colour = 4.0 * np.sin(np.pi * f_hz * dt_s) ** 2 if prewhiten else np.ones_like(f_hz)
    return f_hz, ordinates, colour


def _whittle(log_f, psd, colour):
    """Whittle fit of log P = log c + n log f; returns (n, log c, se(n)).

    ``psd * colour`` are the periodogram ordinates I_j of the transformed series, whose model is
    c f^n · colour, so the likelihood −Σ[log(c f^n colour) + I/(c f^n colour)] depends on the data
    only through psd = I / colour (the colour term of log S is a constant).
    """
    centre = log_f.mean()
    centred = log_f - centre
    # Profile likelihood in n is convex: F(n) = J log Σ psd e^{−n L} + n Σ L. Newton from OLS.
    log_psd = np.log(psd)
    slope = float(np.polyfit(centred, log_psd, 1)[0])
    n_points = log_f.size

    def objective(n):
        exponent = log_psd - n * centred
        peak = exponent.max()
        return n_points * (peak + math.log(np.exp(exponent - peak).sum()))  # Σ L_centred = 0

    value = objective(slope)
    for _ in range(100):
        exponent = log_psd - slope * centred
        weight = np.exp(exponent - exponent.max())
        weight /= weight.sum()
        mean_l = np.sum(weight * centred)
        gradient = -n_points * mean_l
        curvature = n_points * (np.sum(weight * centred**2) - mean_l**2)
        step = -gradient / curvature
        new_slope, new_value = slope + step, objective(slope + step)
        while new_value > value + 1e-12 * abs(value) and abs(step) > 1e-14:
            step *= 0.5
            new_slope, new_value = slope + step, objective(slope + step)
        slope, value = new_slope, new_value
        if abs(step) < 1e-12:
            break
    ratio_mean = np.mean(psd * np.exp(-slope * centred))
    log_c = math.log(ratio_mean) - slope * centre
    # Observed information of (log c, n) at the optimum: [[Σq, ΣqL], [ΣqL, ΣqL²]], q = I/S.
    q = psd * np.exp(-slope * centred) / ratio_mean
    info = np.array([[q.sum(), np.sum(q * centred)], [np.sum(q * centred), np.sum(q * centred**2)]])
    stderr = math.sqrt(np.linalg.inv(info)[1, 1])
    return slope, log_c, stderr


def _loglog(log_f, log_psd):
    """OLS of log P on log f; returns (n, log c, se, t quantile for 95 %)."""
    result = scipy.stats.linregress(log_f, log_psd)
    dof = log_f.size - 2
    quantile = float(scipy.stats.t.ppf(0.975, dof))
    return result.slope, result.intercept, result.stderr, quantile


def combine(fits: Sequence[SlopeFit], method: str = "ivw") -> EnsembleSlope:
    """Combine per-record slope fits into a mean slope with a 95 % interval.

    ``"ivw"``: weights 1/se_i², mean Σw n_i / Σw, se = (Σw)^{−1/2}, normal interval; it trusts the
    per-record standard errors and a common true slope (Cochran's Q p-value is reported and a
    warning is added when p < 0.05). ``"t"``: plain mean, se = s/√K from the scatter between the
    K records, Student-t interval with K − 1 degrees of freedom; it needs no per-record errors.

    Parameters
    ----------
    fits : sequence of SlopeFit
        At least two fits over the same band.
    method : {"ivw", "t"}, optional
        Combination rule.

    Returns
    -------
    EnsembleSlope
    """
    fits = list(fits)
    if len(fits) < 2 or not all(isinstance(item, SlopeFit) for item in fits):
        raise ValueError("fits must be a sequence of at least two SlopeFit results")
    if method not in ("ivw", "t"):
        raise ValueError(f"method must be 'ivw' or 't', got {method!r}")
    bands = {item.band_hz for item in fits}
    warnings: list[str] = []
    if len(bands) > 1:
        warnings.append("records were fitted over different bands")
    slopes = np.array([item.slope for item in fits])
    stderrs = np.array([item.stderr for item in fits])
    count = slopes.size
    weights = 1.0 / stderrs**2
    weighted_mean = float(np.sum(weights * slopes) / np.sum(weights))
    q_statistic = float(np.sum(weights * (slopes - weighted_mean) ** 2))
    heterogeneity_p = float(scipy.stats.chi2.sf(q_statistic, count - 1))
    if method == "ivw":
        slope = weighted_mean
        stderr = float(1.0 / math.sqrt(np.sum(weights)))
        half = _Z95 * stderr
        if heterogeneity_p < 0.05:
            warnings.append(
                f"records disagree beyond their errors (Cochran's Q p = {heterogeneity_p:.3g}): "
                "the ivw interval is too narrow; use method='t'"
            )
    else:
        slope = float(slopes.mean())
        stderr = float(slopes.std(ddof=1) / math.sqrt(count))
        half = float(scipy.stats.t.ppf(0.975, count - 1)) * stderr
    for item in fits:
        for note in item.warnings:
            if note not in warnings:
                warnings.append(note)
    return EnsembleSlope(
        slope=slope,
        ci95=(slope - half, slope + half),
        stderr=stderr,
        method=method,
        n_records=int(count),
        slopes=tuple(float(v) for v in slopes),
        stderrs=tuple(float(v) for v in stderrs),
        heterogeneity_p=heterogeneity_p,
        band_hz=fits[0].band_hz,
        warnings=tuple(warnings),
    )


def fit_ensemble(
    records,
    dt_s: float,
    band_hz: tuple[float, float] = (0.5, 10.0),
    method: str = "whittle",
    combine_method: str = "ivw",
    tas_mps: float | Sequence[float] | None = None,
) -> EnsembleSlope:
    """Fit every record with :func:`fit` and :func:`combine` the slopes.

    Parameters
    ----------
    records : sequence of array_like
        Records (lengths may differ) [x unit].
    dt_s : float
        Sampling interval shared by the records [s].
    band_hz : (float, float), optional
        Band of the fits [Hz].
    method : {"whittle", "loglog"}, optional
        Per-record estimator.
    combine_method : {"ivw", "t"}, optional
        Combination rule (see :func:`combine`).
    tas_mps : float or sequence of float, optional
        True airspeed(s), one per record or one for all [m/s].

    Returns
    -------
    EnsembleSlope
    """
    records = list(records)
    if len(records) < 2:
        raise ValueError("records must hold at least two records")
    if tas_mps is None or np.ndim(tas_mps) == 0:
        speeds = [tas_mps] * len(records)
    else:
        speeds = list(tas_mps)
        if len(speeds) != len(records):
            raise ValueError(
                f"tas_mps must be one value or {len(records)} values, got {len(speeds)}"
            )
    fits = [
        fit(record, dt_s, band_hz=band_hz, method=method, tas_mps=speed)
        for record, speed in zip(records, speeds, strict=True)
    ]
    return combine(fits, method=combine_method)
