"""What records of TR-89's length should show, and the study's statistical tests.

- the calibration of a scenario's gust intensity against a σ measured on a short high-passed
  record: :func:`record_variance_fraction`, :func:`calibrated_sigma_w_mps`,
  :func:`record_sigma_statistics`;
- the expected slope of a record and its scatter: :func:`expected_whittle_slope`,
  :func:`whittle_slope_stderr`, and the observed scatter against it (:func:`slope_scatter`);
- Goodman's variances of a response estimate and the homogeneity of responses between groups
  (heights): :func:`response_variance`, :func:`frf_homogeneity`;
- the Gaussianity of records with Bartlett's variances: :func:`gaussianity`.

docs/tr89.md explains them; tests/test_study.py and tests/test_study_criteria.py check them
against Monte Carlo.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
import scipy.fft
import scipy.linalg
import scipy.optimize
import scipy.stats
from scipy import integrate

#: Length of the segments long records are cut into (TR-89's record length) [s].
SEGMENT_S = 15.0


_MATRIX_LIMIT = 4000  # exact quadratic-form variance up to this many samples


def highpass_power_gain(f_hz, order: int, corner_hz: float) -> np.ndarray:
    """|H(f)|² of an analog Butterworth high-pass.

    Parameters
    ----------
    f_hz : array_like
        Frequency [Hz].
    order : int
        Filter order [-].
    corner_hz : float
        −3 dB corner [Hz].

    Returns
    -------
    numpy.ndarray
        (f/f_c)^{2n} / (1 + (f/f_c)^{2n}) [-].
    """
    ratio = (np.asarray(f_hz, dtype=float) / corner_hz) ** (2 * order)
    return ratio / (1.0 + ratio)


def _check_highpass(highpass_order, highpass_corner_hz) -> tuple[int, float] | None:
    if highpass_corner_hz is None:
        return None
    if not (isinstance(highpass_order, int | np.integer) and 1 <= highpass_order <= 8):
        raise ValueError(f"highpass_order must be an integer 1-8, got {highpass_order!r}")
    if not (np.isfinite(highpass_corner_hz) and highpass_corner_hz > 0):
        raise ValueError(f"highpass_corner_hz must be > 0 or None, got {highpass_corner_hz!r}")
    return int(highpass_order), float(highpass_corner_hz)


def _positive(value, name: str) -> float:
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return value


def record_variance_fraction(
    model: str,
    tas_mps: float,
    scale_length_m: float,
    duration_s: float,
    highpass_order: int = 2,
    highpass_corner_hz: float | None = 0.1,
    slope: float | None = None,
) -> float:
    """Expected variance of one high-passed, mean-removed record as a fraction of the process's.

    E[s²]/σ² = ∫₀^∞ S(f)/σ² · |H_hp(f)|² · (1 − sinc²(fT)) df, with S the one-sided temporal
    spectrum of the frozen field at airspeed V (:func:`pipeline.atmosphere.psd_hz`), H_hp the
    drift high-pass and 1 − sinc²(fT) what removing the mean of a record of length T leaves
    (Var of the record mean is ∫ S sinc²(fT) df). A von Kármán process puts most of its variance
    at wavelengths longer than a 15 s record or the 0.1 Hz high-pass can hold, so TR-89's σ of
    15 s records is well below the process σ.

    Parameters
    ----------
    model : str
        ``"von_karman"``, ``"dryden"`` or ``"power_law"`` [-].
    tas_mps : float
        True airspeed V [m/s].
    scale_length_m : float
        Scale length L_w (MIL-F-8785C convention) [m].
    duration_s : float
        Record length T [s].
    highpass_order : int, optional
        Butterworth order of the drift high-pass [-].
    highpass_corner_hz : float or None, optional
        Its corner [Hz]; None for no high-pass (mean removal only).
    slope : float, optional
        Slope of the ``power_law`` model [-].

    Returns
    -------
    float
        E[s²]/σ² [-].
    """
    from pipeline.atmosphere import psd_hz

    tas_mps = _positive(tas_mps, "tas_mps")
    scale_length_m = _positive(scale_length_m, "scale_length_m")
    duration_s = _positive(duration_s, "duration_s")
    highpass = _check_highpass(highpass_order, highpass_corner_hz)

    def integrand(log_f):
        f = math.exp(log_f)
        value = float(psd_hz(model, f, tas_mps, 1.0, scale_length_m, slope=slope))
        if highpass is not None:
            value *= float(highpass_power_gain(f, *highpass))
        return value * (1.0 - float(np.sinc(f * duration_s)) ** 2) * f

    # log-spaced pieces keep quad on the smooth parts; the spectrum is negligible past 1e5 Hz
    edges = np.log([1e-8, 1e-5, 1e-4, 1e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0, 3.0, 10.0, 100.0, 1e3, 1e5])
    return float(
        sum(
            integrate.quad(integrand, lo, hi, limit=400, epsabs=0.0, epsrel=1e-7)[0]
            for lo, hi in zip(edges[:-1], edges[1:], strict=True)
        )
    )


def calibrated_sigma_w_mps(
    target_sigma_mps: float,
    model: str,
    tas_mps: float,
    scale_length_m: float,
    duration_s: float = SEGMENT_S,
    highpass_order: int = 2,
    highpass_corner_hz: float | None = 0.1,
) -> float:
    """Process σ_w whose expected measured σ on a high-passed record is ``target_sigma_mps``.

    σ_w = σ_target / sqrt(E[s²]/σ²) with the fraction of :func:`record_variance_fraction`
    (the root of the expected variance, not the mean of s; they differ by < 1 % for 15 s).

    Parameters
    ----------
    target_sigma_mps : float
        σ measured on the record, e.g. TR-89 Table 3 [m/s].
    model : str
        Turbulence model [-].
    tas_mps : float
        True airspeed [m/s].
    scale_length_m : float
        Scale length L_w [m].
    duration_s : float, optional
        Record length [s].
    highpass_order : int, optional
        Drift high-pass order [-].
    highpass_corner_hz : float or None, optional
        Drift high-pass corner [Hz].

    Returns
    -------
    float
        Process σ_w [m/s].
    """
    target = _positive(target_sigma_mps, "target_sigma_mps")
    fraction = record_variance_fraction(
        model, tas_mps, scale_length_m, duration_s, highpass_order, highpass_corner_hz
    )
    return target / math.sqrt(fraction)


@dataclass(frozen=True)
class RecordSigma:
    """Distribution of the σ measured on one sampled, high-passed, mean-removed record.

    Attributes
    ----------
    expected_mps : float
        sqrt(E[s²]) [m/s].
    sd_mps : float
        Standard deviation of s between records (delta method from Var s²) [m/s].
    variance_fraction : float
        E[s²]/σ_w² [-].
    n_samples : int
        Samples per record [-].
    exact : bool
        True when Var s² is the exact Gaussian quadratic-form value (records up to 4000
        samples); else the mean-removal term of Var s² is neglected (long records).
    """

    expected_mps: float
    sd_mps: float
    variance_fraction: float
    n_samples: int
    exact: bool

    def to_dict(self) -> dict:
        """Plain dict for JSON."""
        return {
            "expected_mps": self.expected_mps,
            "sd_mps": self.sd_mps,
            "variance_fraction": self.variance_fraction,
            "n_samples": self.n_samples,
            "exact": self.exact,
        }


def _folded_psd(
    model, f_hz, tas_mps, sigma_mps, scale_m, sample_rate_hz, band_limit_hz, grid_dx_m=None
):
    """One-sided PSD of the sampled field on [0, fs/2]: images of |f − m·fs| below the limit,
    each through the spline interpolation's power response of a field on a grid of ``grid_dx_m``."""
    from pipeline.atmosphere import interpolation_gain, psd_hz

    folded = np.zeros_like(f_hz)
    n_images = int(math.ceil(band_limit_hz / sample_rate_hz)) + 1
    for m in range(n_images + 1):
        for image in (m * sample_rate_hz + f_hz, (m + 1) * sample_rate_hz - f_hz):
            keep = image < band_limit_hz
            if np.any(keep):
                values = psd_hz(model, image[keep], tas_mps, sigma_mps, scale_m)
                if grid_dx_m is not None:
                    omega = np.minimum(2.0 * np.pi * image[keep] / tas_mps, np.pi / grid_dx_m)
                    values = values * interpolation_gain(omega, grid_dx_m) ** 2
                folded[keep] += values
    return folded


def record_sigma_statistics(
    model: str,
    tas_mps: float,
    sigma_w_mps: float,
    scale_length_m: float,
    duration_s: float,
    sample_rate_hz: float = 100.0,
    highpass_order: int = 2,
    highpass_corner_hz: float | None = 0.1,
    band_limit_hz: float | None = None,
    grid_dx_m: float | None = None,
) -> RecordSigma:
    """Expected σ of one sampled record and its scatter between records (Gaussian theory).

    The autocovariance R_k of the high-passed, sampled process follows from the folded spectrum
    (aliasing of everything up to ``band_limit_hz``) by a cosine transform; with A = I − 11ᵀ/N
    the mean removal, s² = xᵀAx/N has E[s²] = tr(AC)/N and Var s² = 2 tr((AC)²)/N² for a
    Gaussian record of covariance C.

    Parameters
    ----------
    model : str
        Turbulence model [-].
    tas_mps : float
        True airspeed [m/s].
    sigma_w_mps : float
        Process σ_w [m/s].
    scale_length_m : float
        Scale length L_w [m].
    duration_s : float
        Record length [s].
    sample_rate_hz : float, optional
        Recorder rate [Hz].
    highpass_order : int, optional
        Drift high-pass order [-].
    highpass_corner_hz : float or None, optional
        Drift high-pass corner [Hz]; None for mean removal only.
    band_limit_hz : float, optional
        Highest frequency the field holds (the simulation's Nyquist frequency); default twice
        the recorder's Nyquist [Hz].
    grid_dx_m : float, optional
        Grid step of the synthesised field (the run's V/sim_rate_hz): applies the spline
        interpolation's power response (:func:`pipeline.atmosphere.interpolation_gain`) [m].

    Returns
    -------
    RecordSigma
    """
    tas_mps = _positive(tas_mps, "tas_mps")
    sigma_w_mps = _positive(sigma_w_mps, "sigma_w_mps")
    duration_s = _positive(duration_s, "duration_s")
    fs = _positive(sample_rate_hz, "sample_rate_hz")
    limit = fs if band_limit_hz is None else _positive(band_limit_hz, "band_limit_hz")
    highpass = _check_highpass(highpass_order, highpass_corner_hz)
    n_samples = int(round(duration_s * fs))
    if n_samples < 4:
        raise ValueError(f"duration_s must hold at least 4 samples, got {duration_s!r}")
    # grid fine enough for the 0.1 Hz corner and the 1/T structure of the mean removal
    n_grid = 1 << max(17, int(math.ceil(math.log2(16 * n_samples))))
    f_hz = np.arange(n_grid + 1) * (0.5 * fs / n_grid)
    spectrum = _folded_psd(
        model, f_hz, tas_mps, sigma_w_mps, scale_length_m, fs, limit, _grid(grid_dx_m)
    )
    if highpass is not None:
        spectrum = spectrum * highpass_power_gain(f_hz, *highpass)
    # trapezoid rule of R_k = ∫ S cos(2π f k Δt) df on the grid is a type-I DCT
    covariance = 0.5 * (f_hz[1] - f_hz[0]) * scipy.fft.dct(spectrum, type=1)[:n_samples]
    lags = np.arange(n_samples)
    weights = np.where(lags == 0, 1.0, 2.0) * (n_samples - lags)
    exact = n_samples <= _MATRIX_LIMIT
    if exact:
        matrix = scipy.linalg.toeplitz(covariance)
        centred = matrix - matrix.mean(axis=0, keepdims=True)
        expected = float(np.trace(centred)) / n_samples
        variance = 2.0 * float(np.sum(centred * centred.T)) / n_samples**2
    else:
        expected = float(covariance[0] - np.sum(weights * covariance) / n_samples**2)
        variance = 2.0 * float(np.sum(weights * covariance**2)) / n_samples**2
    return RecordSigma(
        expected_mps=math.sqrt(expected),
        sd_mps=math.sqrt(variance) / (2.0 * math.sqrt(expected)),
        variance_fraction=expected / sigma_w_mps**2,
        n_samples=n_samples,
        exact=exact,
    )


def _grid(grid_dx_m):
    return None if grid_dx_m is None else _positive(grid_dx_m, "grid_dx_m")


def _whittle_frequencies(duration_s, sample_rate_hz, band_hz) -> np.ndarray:
    """Fourier frequencies of the differenced record inside the band (as slope.fit uses)."""
    n_used = int(round(duration_s * sample_rate_hz)) - 1
    f_all = np.arange(n_used // 2 + 1) * sample_rate_hz / n_used
    inside = (f_all >= band_hz[0]) & (f_all <= band_hz[1]) & (f_all > 0)
    if n_used % 2 == 0:
        inside[-1] = False
    return f_all[inside]


def whittle_slope_stderr(
    duration_s: float, sample_rate_hz: float = 100.0, band_hz: tuple[float, float] = (0.5, 10.0)
) -> float:
    """Expected standard error of a Whittle slope fit of one record (its Cramér–Rao bound).

    With periodogram ordinates independent exponentials around the model, the information of n
    is Σ (ln f_j − mean ln f)² over the fitted Fourier frequencies, so se = 1/sqrt of it.

    Parameters
    ----------
    duration_s : float
        Record length [s].
    sample_rate_hz : float, optional
        Sample rate [Hz].
    band_hz : (float, float), optional
        Band of the fit [Hz].

    Returns
    -------
    float
        se of the slope [-] (0.12 for 15 s at 100 Hz over 0.5–10 Hz).
    """
    f_hz = _whittle_frequencies(
        _positive(duration_s, "duration_s"), _positive(sample_rate_hz, "sample_rate_hz"), band_hz
    )
    if f_hz.size < 3:
        raise ValueError(f"band_hz {band_hz} holds fewer than 3 Fourier frequencies")
    log_f = np.log(f_hz)
    return float(1.0 / math.sqrt(np.sum((log_f - log_f.mean()) ** 2)))


def expected_whittle_slope(
    model: str,
    tas_mps: float,
    scale_length_m: float,
    duration_s: float,
    sample_rate_hz: float = 100.0,
    band_hz: tuple[float, float] = (0.5, 10.0),
    band_limit_hz: float | None = None,
    grid_dx_m: float | None = None,
) -> float:
    """Slope a Whittle fit converges to on the sampled field (the "pseudo-true" slope).

    Minimises the expected Whittle criterion Σ [ln(c f^n) + S(f)/(c f^n)] over the fitted
    Fourier frequencies, S the folded (aliased) spectrum of the sampled field. Shows what the
    von Kármán shape (slightly flatter than −5/3 near L_wΩ ≈ 5) and aliasing do to the slope,
    before any instrument.

    Parameters
    ----------
    model : str
        Turbulence model [-].
    tas_mps : float
        True airspeed [m/s].
    scale_length_m : float
        Scale length [m].
    duration_s : float
        Record length [s].
    sample_rate_hz : float, optional
        Sample rate [Hz].
    band_hz : (float, float), optional
        Band of the fit [Hz].
    band_limit_hz : float, optional
        Highest frequency the field holds; default the sample rate (twice the Nyquist) [Hz].
    grid_dx_m : float, optional
        Grid step of the synthesised field, for its interpolation response [m].

    Returns
    -------
    float
        Slope [-].
    """
    fs = _positive(sample_rate_hz, "sample_rate_hz")
    limit = fs if band_limit_hz is None else _positive(band_limit_hz, "band_limit_hz")
    f_hz = _whittle_frequencies(_positive(duration_s, "duration_s"), fs, band_hz)
    spectrum = _folded_psd(
        model, f_hz, _positive(tas_mps, "tas_mps"), 1.0, scale_length_m, fs, limit, _grid(grid_dx_m)
    )
    log_f = np.log(f_hz)

    def criterion(n):
        model_shape = np.exp(n * log_f)
        level = np.mean(spectrum / model_shape)
        return float(np.sum(np.log(level * model_shape) + spectrum / (level * model_shape)))

    return float(scipy.optimize.minimize_scalar(criterion, bounds=(-4.0, 0.0), method="bounded").x)


def response_variance(gain, coherency, n_dof, rel_error=None) -> np.ndarray:
    """Variance per real component of an estimated frequency response Â (Goodman).

    Goodman's region |A − Â| ≤ R|Â| with R² = F(δ; 2, 2(n − 1))(1/γ̂² − 1)/(n − 1) says
    (n − 1)|A − Â|²/(|Â|²(1/γ̂² − 1)) ~ F(2, 2(n − 1)) ≈ χ²₂/2, i.e. each of the real and
    imaginary parts of Â − A has variance v = |Â|²(1/γ̂² − 1)/(2(n − 1)).

    Parameters
    ----------
    gain : array_like
        |Â| [output unit / input unit].
    coherency : array_like
        γ̂² [-]; NaN or ≤ 0 gives an infinite variance (no information).
    n_dof : float or array_like
        Equivalent degrees of freedom n of the spectra (> 1) [-].
    rel_error : array_like, optional
        Goodman's R of the same estimate; where it is undefined (NaN: γ̂² at or below the
        no-coherence threshold, γ̂² ≥ 1 — possible with the W2 window's negative side lobes —
        or R ≥ 1) the estimate carries no usable bound and v is infinite.

    Returns
    -------
    numpy.ndarray
        v [(output unit / input unit)²].
    """
    gain = np.asarray(gain, dtype=float)
    gamma2 = np.asarray(coherency, dtype=float)
    n_dof = np.asarray(n_dof, dtype=float)
    if np.any(n_dof <= 1):
        raise ValueError("n_dof must be > 1")
    with np.errstate(divide="ignore", invalid="ignore"):
        gamma2 = np.clip(gamma2, 0.0, 1.0 - 1e-9)
        variance = gain**2 * (1.0 / gamma2 - 1.0) / (2.0 * (n_dof - 1.0))
    usable = np.isfinite(variance) & (gamma2 > 0)
    if rel_error is not None:
        usable &= np.isfinite(np.asarray(rel_error, dtype=float))
    return np.where(usable, variance, np.inf)


@dataclass(frozen=True)
class FrfHomogeneity:
    """Do the frequency responses of several groups (heights) agree within their bounds?

    Attributes
    ----------
    f_hz : numpy.ndarray
        Frequencies tested [Hz].
    groups : tuple of str
        Group labels (e.g. ``"180 m"``), in order.
    group_response : numpy.ndarray
        Inverse-variance mean Â per group and frequency, shape (groups, f) (complex).
    group_variance : numpy.ndarray
        Its variance per real component [(unit)²].
    chi2_between : numpy.ndarray
        Q = Σ_g |Â_g − Ā|²/v_g per frequency, ≈ χ² with 2(G − 1) degrees of freedom under H0 [-].
    dof_between : numpy.ndarray
        2(G − 1) per frequency, G the groups with a usable estimate there [-].
    p_between : numpy.ndarray
        p-values of Q per frequency (F reference, see :func:`frf_homogeneity`) [-].
    p_between_adjusted : float
        Bonferroni-adjusted smallest p over the frequencies tested (conservative for the
        correlated neighbouring estimates of a smoothed spectrum) [-].
    chi2_within : numpy.ndarray
        The same statistic between the records of each group, summed over groups [-].
    dof_within : numpy.ndarray
        Its degrees of freedom per frequency [-].
    p_within_adjusted : float
        Bonferroni-adjusted smallest p of the within-group test [-].
    pairs_tested : int
        Pairs of records from different groups times frequencies where both R are defined [-].
    pairs_overlapping : int
        Of those, pairs whose Goodman discs overlap, |Â_i − Â_j| ≤ R_i|Â_i| + R_j|Â_j| [-].
    max_gain_spread : float
        Largest (max − min)/mean of the group gains over the frequencies [-].
    normalisation : str
        ``"none"`` or ``"rho_v"`` (responses divided by the air density times TAS of their case).
    level : float
        Significance level of :attr:`agree` [-].
    """

    f_hz: np.ndarray
    groups: tuple[str, ...]
    group_response: np.ndarray
    group_variance: np.ndarray
    chi2_between: np.ndarray
    dof_between: np.ndarray
    p_between: np.ndarray
    p_between_adjusted: float
    chi2_within: np.ndarray
    dof_within: np.ndarray
    p_within_adjusted: float
    pairs_tested: int
    pairs_overlapping: int
    max_gain_spread: float
    normalisation: str
    level: float = 0.05

    @property
    def agree(self) -> bool:
        """True when the between-group test does not reject at :attr:`level` (Bonferroni)."""
        return bool(np.isfinite(self.p_between_adjusted) and self.p_between_adjusted > self.level)

    def to_dict(self) -> dict:
        """Scalars for JSON."""
        return {
            "groups": list(self.groups),
            "f_hz": self.f_hz.tolist(),
            "dof_between": self.dof_between.tolist(),
            "p_between": self.p_between.tolist(),
            "p_between_adjusted": self.p_between_adjusted,
            "dof_within": self.dof_within.tolist(),
            "p_within_adjusted": self.p_within_adjusted,
            "pairs_tested": self.pairs_tested,
            "pairs_overlapping": self.pairs_overlapping,
            "max_gain_spread": self.max_gain_spread,
            "normalisation": self.normalisation,
            "agree": self.agree,
        }

    def to_pandas(self) -> pd.DataFrame:
        """One row per frequency: the test statistics and each group's gain and phase."""
        columns: dict[str, Any] = {
            "f_hz": self.f_hz,
            "chi2_between": self.chi2_between,
            "dof_between": self.dof_between,
            "p_between": self.p_between,
            "chi2_within": self.chi2_within,
            "dof_within": self.dof_within,
        }
        for index, label in enumerate(self.groups):
            key = label.replace(" ", "")
            columns[f"gain_{key}"] = np.abs(self.group_response[index])
            columns[f"phase_rad_{key}"] = np.angle(self.group_response[index])
            columns[f"gain_sd_{key}"] = np.sqrt(self.group_variance[index])
        frame = pd.DataFrame(columns)
        frame.attrs.update(self.to_dict())
        return frame

    def plot(self):
        """Group gains with ±2 sd bars and the per-frequency p-values.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from pipeline.outputs.study_figures import frf_homogeneity_figure

        return frf_homogeneity_figure(self)


def frf_homogeneity(
    responses: Sequence[np.ndarray],
    variances: Sequence[np.ndarray],
    rel_errors: Sequence[np.ndarray],
    labels: Sequence[str],
    f_hz: np.ndarray,
    n_dof: float | None = None,
    level: float = 0.05,
    normalisation: str = "none",
) -> FrfHomogeneity:
    """Test that records grouped by label (height) share one frequency response.

    Records of a group are combined by inverse-variance weighting; the groups' means are
    compared with Q = Σ_g |Â_g − Ā|²/v_g at each frequency (v of :func:`response_variance`).
    With known variances Q ~ χ²_{2(G−1)}; the v are estimated from γ̂² and |Â| with 2(n − 1)
    degrees of freedom, which makes the tails heavier, so Q/(2(G − 1)) is referred to
    F(2(G − 1), 2(n − 1)) (as Goodman's region itself uses F(2, 2(n − 1))). The records inside
    each group are tested the same way (a check that the variance model holds). The pairwise
    overlap of Goodman discs of records from different groups is counted as the plainer, weaker
    criterion.

    Parameters
    ----------
    responses : sequence of numpy.ndarray
        Complex Â per record at ``f_hz`` [output unit / input unit].
    variances : sequence of numpy.ndarray
        v per record (:func:`response_variance`) [(unit)²].
    rel_errors : sequence of numpy.ndarray
        Goodman's R per record (NaN where undefined) [-].
    labels : sequence of str
        Group of each record.
    f_hz : numpy.ndarray
        Frequencies [Hz].
    n_dof : float, optional
        Degrees of freedom n of the spectra behind the variances (the smallest of the records);
        None refers Q to χ² (variances taken as known) [-].
    level : float, optional
        Significance level of the verdict [-].
    normalisation : str, optional
        Label stored with the result (the caller normalises) [-].

    Returns
    -------
    FrfHomogeneity
    """
    if not (len(responses) == len(variances) == len(rel_errors) == len(labels)):
        raise ValueError("responses, variances, rel_errors and labels must have one entry each")
    if len(responses) < 2:
        raise ValueError("frf_homogeneity needs at least two records")
    f_hz = np.asarray(f_hz, dtype=float)
    response = np.array([np.asarray(r, dtype=complex) for r in responses])
    variance = np.array([np.asarray(v, dtype=float) for v in variances])
    rel_error = np.array([np.asarray(r, dtype=float) for r in rel_errors])
    if response.shape != variance.shape or response.shape[1] != f_hz.size:
        raise ValueError("responses and variances must all have one value per frequency")
    groups = tuple(dict.fromkeys(labels))
    member = np.array([groups.index(label) for label in labels])
    valid = np.isfinite(variance) & np.isfinite(response)
    weight_all = np.where(valid, 1.0 / np.where(valid, variance, 1.0), 0.0)
    response_all = np.where(valid, response, 0.0)
    group_response = np.full((len(groups), f_hz.size), np.nan, dtype=complex)
    group_variance = np.full((len(groups), f_hz.size), np.inf)
    chi2_within = np.zeros(f_hz.size)
    dof_within = np.zeros(f_hz.size, dtype=int)
    for index in range(len(groups)):
        weight = weight_all[member == index]
        total = weight.sum(axis=0)
        present = total > 0
        mean = (weight * response_all[member == index]).sum(axis=0) / np.where(present, total, 1.0)
        group_response[index, present] = mean[present]
        group_variance[index, present] = 1.0 / total[present]
        deviation = np.abs(response_all[member == index] - mean) ** 2
        chi2_within += np.where(present, (weight * deviation).sum(axis=0), 0.0)
        dof_within += 2 * np.maximum(valid[member == index].sum(axis=0) - 1, 0)
    present = np.isfinite(group_variance)
    weight = np.where(present, 1.0 / np.where(present, group_variance, 1.0), 0.0)
    response_g = np.where(present, group_response, 0.0)
    grand = (weight * response_g).sum(axis=0) / np.maximum(weight.sum(axis=0), 1e-300)
    chi2_between = (weight * np.abs(response_g - grand) ** 2).sum(axis=0)
    dof_between = 2 * np.maximum(present.sum(axis=0) - 1, 0)

    def p_value(statistic, dof):
        dof_safe = np.maximum(dof, 1)
        if n_dof is None:
            p = scipy.stats.chi2.sf(statistic, dof_safe)
        else:
            p = scipy.stats.f.sf(statistic / dof_safe, dof_safe, 2.0 * (float(n_dof) - 1.0))
        return np.where(dof > 0, p, np.nan)

    def adjusted(p):
        tested = np.isfinite(p)
        return float(min(1.0, tested.sum() * np.min(p[tested]))) if np.any(tested) else math.nan

    p_between = p_value(chi2_between, dof_between)
    p_between_adjusted = adjusted(p_between)
    p_within_adjusted = adjusted(p_value(chi2_within, dof_within))
    tested = overlapping = 0
    for i in range(len(labels)):
        for j in range(i + 1, len(labels)):
            if member[i] == member[j]:
                continue
            defined = np.isfinite(rel_error[i]) & np.isfinite(rel_error[j])
            radius = rel_error[i] * np.abs(response[i]) + rel_error[j] * np.abs(response[j])
            distance = np.abs(response[i] - response[j])
            tested += int(np.sum(defined))
            overlapping += int(np.sum(defined & (distance <= radius)))
    gains = np.abs(group_response)
    with warnings.catch_warnings():  # a frequency without any usable estimate is all-NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        spread_f = (np.nanmax(gains, axis=0) - np.nanmin(gains, axis=0)) / np.nanmean(gains, axis=0)
    spread = float(np.nanmax(spread_f)) if np.any(np.isfinite(spread_f)) else math.nan
    return FrfHomogeneity(
        f_hz=f_hz,
        groups=groups,
        group_response=group_response,
        group_variance=group_variance,
        chi2_between=chi2_between,
        dof_between=dof_between,
        p_between=np.asarray(p_between, dtype=float),
        p_between_adjusted=p_between_adjusted,
        chi2_within=chi2_within,
        dof_within=dof_within,
        p_within_adjusted=p_within_adjusted,
        pairs_tested=tested,
        pairs_overlapping=overlapping,
        max_gain_spread=spread,
        normalisation=normalisation,
        level=level,
    )


@dataclass(frozen=True)
class SlopeScatter:
    """Is the scatter of the per-case slopes what records of this length give?

    Attributes
    ----------
    n_records : int
        Cases [-].
    observed_sd : float
        Sample standard deviation of the slopes [-].
    expected_se : float
        Root-mean-square expected standard error (:func:`whittle_slope_stderr`) [-].
    reported_se : float
        Root-mean-square of the fits' own standard errors [-].
    cochran_p : float
        p of Cochran's Q (all slopes share one value, with their own errors) [-].
    sd_ratio_interval : (float, float)
        95 % interval of observed_sd/expected_se under H0, sqrt(χ²_{K−1}/(K − 1)) quantiles [-].
    mean_chain_shift : float
        Mean of slope(reconstructed) − slope(true vane gust) [-].
    chain_shift_se : float
        Its standard error from the case-to-case scatter [-].
    """

    n_records: int
    observed_sd: float
    expected_se: float
    reported_se: float
    cochran_p: float
    sd_ratio_interval: tuple[float, float]
    mean_chain_shift: float
    chain_shift_se: float

    @property
    def consistent(self) -> bool:
        """observed_sd/expected_se inside its 95 % interval."""
        ratio = self.observed_sd / self.expected_se
        return bool(self.sd_ratio_interval[0] <= ratio <= self.sd_ratio_interval[1])

    def to_dict(self) -> dict:
        """Plain dict for JSON."""
        return {
            "n_records": self.n_records,
            "observed_sd": self.observed_sd,
            "expected_se": self.expected_se,
            "reported_se": self.reported_se,
            "cochran_p": self.cochran_p,
            "sd_ratio": self.observed_sd / self.expected_se,
            "sd_ratio_interval": list(self.sd_ratio_interval),
            "consistent": self.consistent,
            "mean_chain_shift": self.mean_chain_shift,
            "chain_shift_se": self.chain_shift_se,
        }


def slope_scatter(table: pd.DataFrame, ensemble) -> SlopeScatter:
    """Scatter of the slopes of :func:`slope_table` against what the record length predicts.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`slope_table` output, at least two rows.
    ensemble : pipeline.analysis.slope.EnsembleSlope
        The combined slope (for Cochran's Q).
    """
    count = len(table)
    if count < 2:
        raise ValueError("slope_scatter needs at least two slopes")
    dof = count - 1
    shift = table["chain_shift"].to_numpy(dtype=float)
    return SlopeScatter(
        n_records=count,
        observed_sd=float(table["slope"].std(ddof=1)),
        expected_se=float(np.sqrt(np.mean(table["expected_stderr"] ** 2))),
        reported_se=float(np.sqrt(np.mean(table["stderr"] ** 2))),
        cochran_p=float(ensemble.heterogeneity_p),
        sd_ratio_interval=(
            float(math.sqrt(scipy.stats.chi2.ppf(0.025, dof) / dof)),
            float(math.sqrt(scipy.stats.chi2.ppf(0.975, dof) / dof)),
        ),
        mean_chain_shift=float(np.nanmean(shift)),
        chain_shift_se=float(np.nanstd(shift, ddof=1) / math.sqrt(np.sum(np.isfinite(shift)))),
    )


def gaussianity(records: Sequence[np.ndarray]) -> dict[str, float]:
    """Pooled skewness and excess kurtosis of records against a Gaussian's, with standard errors.

    For a Gaussian sequence of N samples with autocorrelation ρ_k, Bartlett's large-sample
    variances are Var g₁ ≈ (6/N) Σ_k ρ_k³ and Var g₂ ≈ (24/N) Σ_k ρ_k⁴ (sums over all lags), and
    the mean-removed kurtosis is biased by about −(6/N) Σ_k ρ_k². The sums are taken over
    |k| < N/10 of each record's own (biased) autocorrelation; for 15 s von Kármán records the
    variances come out 15–50 % above the Monte Carlo ones (conservative).

    Parameters
    ----------
    records : sequence of numpy.ndarray
        One or more records [signal units].

    Returns
    -------
    dict
        ``skewness``, ``skewness_se``, ``skewness_z``, ``excess_kurtosis``,
        ``kurtosis_bias``, ``kurtosis_se``, ``kurtosis_z`` [-] (pooled: means over records,
        standard errors of the means).
    """
    skew, kurt, var_skew, var_kurt, bias = [], [], [], [], []
    for record in records:
        x = np.asarray(record, dtype=float)
        x = x - x.mean()
        n = x.size
        if n < 20 or not np.any(x):
            continue
        spectrum = np.fft.rfft(x, 2 * n)
        acf = np.fft.irfft(spectrum * np.conj(spectrum))[: max(2, n // 10)]
        rho = acf / acf[0]
        sums = [1.0 + 2.0 * float(np.sum(rho[1:] ** p)) for p in (2, 3, 4)]
        skew.append(float(scipy.stats.skew(x)))
        kurt.append(float(scipy.stats.kurtosis(x)))
        var_skew.append(6.0 * sums[1] / n)
        var_kurt.append(24.0 * sums[2] / n)
        bias.append(-6.0 * sums[0] / n)
    if not skew:
        return dict.fromkeys(("skewness", "skewness_se", "skewness_z", "excess_kurtosis",
                              "kurtosis_bias", "kurtosis_se", "kurtosis_z"), math.nan)  # fmt: skip
    count = len(skew)
    skewness, kurtosis, kurtosis_bias = np.mean(skew), np.mean(kurt), np.mean(bias)
    skew_se = math.sqrt(np.mean(var_skew) / count)
    kurt_se = math.sqrt(np.mean(var_kurt) / count)
    return {
        "skewness": float(skewness),
        "skewness_se": skew_se,
        "skewness_z": float(skewness / skew_se),
        "excess_kurtosis": float(kurtosis),
        "kurtosis_bias": float(kurtosis_bias),
        "kurtosis_se": kurt_se,
        "kurtosis_z": float((kurtosis - kurtosis_bias) / kurt_se),
    }
