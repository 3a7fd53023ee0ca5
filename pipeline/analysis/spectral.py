"""Cross-spectral analysis: Akaike's lag-window method (TR-89 Appendix A) and a Welch cross-check.

Both estimators take an input ``x`` (e.g. the gust) and an output ``y`` (e.g. the CG acceleration)
sampled at ``dt_s`` and return a :class:`CrossSpectrum`: one-sided auto and cross spectral
densities per Hz, the frequency response A = P_yx / P_xx (gain and phase), the coherency, and
Goodman's joint confidence region for gain and phase (the relative error R(f) of TR-89).

Conventions
-----------
- Correlation R_yx(τ) = E[y(t + τ) x(t)], cross spectrum P_yx(f) = ∫ e^{−2πifτ} R_yx(τ) dτ, so a
  pure delay d (y(t) = x(t − d)) has phase −2πfd.
- Appendix A's formulas give two-sided densities (P̄ = Δt Σ …). They are converted once, at the
  boundary of this module, to one-sided densities per Hz: doubled for 0 < f < Nyquist, unchanged at
  f = 0 and at the Nyquist frequency (the convention of ``scipy.signal.welch``).

Errata of the printed Appendix A that are fixed here (see ``atmosphere_and_analysis.md`` §3):
A = P̂_yx / P̂_xx (not P̂_yy / P̂_xx); γ² = 1 − P_nn / P_yy; R is Goodman's region and is undefined
(NaN) where γ̂² is at or below the no-coherence threshold F / (F + n − 1); the equivalent number of
degrees of freedom n is computed for the window actually used (``dof="exact"``) instead of the
printed rounding rule (still available as ``dof="tr89"``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
import scipy.fft
import scipy.signal
import scipy.stats

__all__ = [
    "WINDOWS",
    "CrossSpectrum",
    "Prewhitening",
    "akaike",
    "goodman",
    "lag_window",
    "lag_window_parzen",
    "welch",
    "welch_dof",
]

#: Akaike's smoothing windows {a_0, a_±1, a_±2, a_±3} over neighbouring frequency points
#: (TR-89 Appendix A, W1–W3) and TR-238's window {0.64, 0.24, −0.06}.
WINDOWS: dict[str, tuple[float, ...]] = {
    "W1": (0.5132, 0.2434),
    "W2": (0.6398, 0.2401, -0.0600),
    "W3": (0.7029, 0.2228, -0.0891, 0.0149),
    "TR238": (0.64, 0.24, -0.06),
}

# Appendix A note on k: final |k| ≤ 0.15 h / 0.30 h / 0.40 h for W1 / W2 / W3; keep
# |kΔt − T_f| within 15 / 30 / 45 % of hΔt. TR-238's window is W2 rounded, so it gets W2's limits.
_SHIFT_LIMIT_FRACTION = {"W1": 0.15, "W2": 0.30, "W3": 0.40, "TR238": 0.30}
_TRACKING_FRACTION = {"W1": 0.15, "W2": 0.30, "W3": 0.45, "TR238": 0.30}
_SHIFT_RECORD_FRACTION = 0.05  # kΔt ≤ 5 % of MΔt
_RANGE_PREWHITEN = 1.0e2  # note 7: keep the in-band dynamic range within 10² …
_RANGE_LIMIT = 1.0e3  # … and 10³ at most
_AR_MAX_ORDER = 16  # highest order of the prewhitening filter
_SEPARATE_GAIN = 1.0  # separate AR filters must leave less incoherence than the common one
_PARZEN_SQUARE_INTEGRAL = 151.0 / 280.0  # ∫ w(u)² du over [−1, 1] for Parzen: Σ w² ≈ 0.539 H
_COHERENCY_ROUNDING = 1e-9  # γ² up to 1 + this is rounding, not inadmissible
_NEAR_SINGULAR_FACTOR = 5.0  # Akaike's 1 − γ̂² below 1/5 of Parzen's: lobes cancelled power …
_NEAR_SINGULAR_FLOOR = 0.05  # … where Parzen's γ̂² ≤ 0.95 (noise-free data are not suspect)
# Characteristic exponent q of each window's lag window, 1 − w(l) = O((l/h)^q): Σ_n a_n n^j
# vanishes for j = 2 (W2, TR238: 2a_1 + 8a_2 = 2e-4) and j = 2, 4 (W3), so the smoothing bias
# falls as h^−q; the bias of 2h lags is then 2^−q of that of h lags.
_BIAS_EXPONENT = {"W1": 2, "W2": 4, "W3": 6, "TR238": 4}
_BIAS_FINE = 2  # the bias statistic is formed on the 2h grid …
_BIAS_NEIGHBOURS = 3  # … and averaged over ±3 of its points (±1.5 points of the h grid)
_BIAS_MARGIN = 0.25  # a step counts as bias only beyond 1.25 × its noise (positive-part over-cover)
_BIAS_UNRESOLVED = 0.8  # bias falling by less than this per doubling of h: not resolved
_BIAS_SIGNIFICANT = 1.0  # a first step above this many noise units: its decay is measured


# --------------------------------------------------------------------------------------------
# result object
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CrossSpectrum:
    """Auto and cross spectra of an input/output pair with the frequency response and its errors.

    All densities are one-sided per Hz: ``p_xx`` in (x units)²/Hz, ``p_yy`` in (y units)²/Hz,
    ``p_yx`` in (x units)(y units)/Hz. Arrays are indexed by frequency ``f_hz``.

    Attributes
    ----------
    f_hz : numpy.ndarray
        Frequencies [Hz].
    p_xx, p_yy : numpy.ndarray
        One-sided auto spectral densities of input and output [(unit)²/Hz].
    p_yx : numpy.ndarray
        One-sided cross spectral density, complex, P_yx = C + iS [(x unit)(y unit)/Hz].
    gain : numpy.ndarray
        |A(f)| = |P_yx| / P_xx [(y unit)/(x unit)].
    phase_rad : numpy.ndarray
        Phase of A(f) in (−π, π] [rad]; a pure delay d gives −2πfd.
    coherency : numpy.ndarray
        γ̂² = |P_yx|² / (P_xx P_yy) [-].
    coherency_threshold : numpy.ndarray
        δ-level threshold of γ̂² for "no coherence", F / (F + n − 1) [-].
    rel_error : numpy.ndarray
        Goodman's R(f): with probability ``confidence`` the true A lies in the disc
        |A − Â| ≤ R |Â|, hence |A| within |Â|(1 ± R) and φ within φ̂ ± asin R [-].
        NaN where undefined (γ̂² ≤ threshold, γ̂² ≥ 1 or R ≥ 1).
    rel_error_total : numpy.ndarray
        Bound on the total error: with probability ``confidence`` |A − Â| ≤ R_total |Â|,
        counting the lag window's resolution bias (estimated from the data, ``docs/analysis.md``)
        as well as the random error; ≥ ``rel_error``. NaN where R is, where the bias could not be
        estimated and where R_total ≥ 1. Welch: NaN (not estimated) [-].
    rel_bias : numpy.ndarray
        Estimated resolution bias of Â relative to |Â|, the part of ``rel_error_total`` that R
        lacks (0 where none is detected) [-].
    gain_rel_se : numpy.ndarray
        Bendat–Piersol normalised random error of the gain, sqrt((1 − γ²) / (2 n γ²)) [-].
    io_ratio : numpy.ndarray
        sqrt(P_yy / P_xx) = |Â| / γ̂ [(y unit)/(x unit)].
    n_dof : numpy.ndarray
        Equivalent number of degrees of freedom n used for R(f) at each frequency [-]
        (P̂ ~ P χ²_{2n} / 2n; half of the real χ² degrees of freedom).
    valid : numpy.ndarray
        True where the row is the requested estimator's own, physically admissible estimate
        (P_xx > 0, P_yy > 0, γ² ≤ 1). False where it is not: the row then holds the estimate of a
        positive (Parzen) window of equal bandwidth, or NaN, as ``invalid_reason`` says [-].
    invalid_reason : tuple of str
        Per frequency, why ``valid`` is False and what was stored instead ('' where valid).
    method : str
        ``"akaike"`` or ``"welch"``.
    dt_s : float
        Sampling interval [s].
    n_samples : int
        Number of samples M used by the estimator (M − 1 after prewhitening) [-].
    confidence : float
        Confidence level δ of ``rel_error`` and ``coherency_threshold`` [-].
    window : str
        Smoothing window (Akaike) or data taper (Welch).
    lags : int or None
        Number of correlation lags h (Akaike).
    shift : int
        Lag shift k applied to the output before smoothing (Akaike) [samples].
    shift_s : float
        k Δt [s].
    extra_lags : int
        H of Appendix A: the cross-correlation was computed for lags −h − H … h + H [samples].
    pad_factor : int
        Frequency step is 1 / (2 h Δt · pad_factor) (Akaike) [-].
    prewhitened : bool
        Whether any channel was prewhitened before smoothing (and the spectra recoloured).
    prewhitening : tuple of Prewhitening
        The filter of the input and of the output channel, and why (``Prewhitening``).
    dynamic_range : float
        Largest in-band max/min of the pilot spectra of what the smoothing window saw
        (after prewhitening, if any) [-].
    band_hz : tuple of float
        Band used for the dynamic-range check [Hz].
    segment_s : float or None
        Welch segment length [s].
    overlap : float or None
        Welch segment overlap fraction [-].
    n_segments : int or None
        Number of Welch segments [-].
    correlation_lags : numpy.ndarray
        Lags of ``c_yx`` [samples] (Akaike; empty for Welch).
    c_yx : numpy.ndarray
        Biased cross-correlation C_yx(l) = (1/M) Σ y(n + l) x(n) of the mean-removed, unwhitened
        data [(x unit)(y unit)].
    c_xx, c_yy : numpy.ndarray
        Biased auto-correlations for lags 0 … h [(unit)²].
    warnings : tuple of str
        Violations of Appendix A's rules and other caveats, one sentence each.
    """

    f_hz: np.ndarray
    p_xx: np.ndarray
    p_yy: np.ndarray
    p_yx: np.ndarray
    gain: np.ndarray
    phase_rad: np.ndarray
    coherency: np.ndarray
    coherency_threshold: np.ndarray
    rel_error: np.ndarray
    rel_error_total: np.ndarray
    rel_bias: np.ndarray
    gain_rel_se: np.ndarray
    io_ratio: np.ndarray
    n_dof: np.ndarray
    valid: np.ndarray
    invalid_reason: tuple[str, ...]
    method: str
    dt_s: float
    n_samples: int
    confidence: float
    window: str
    lags: int | None
    shift: int
    shift_s: float
    extra_lags: int
    pad_factor: int
    prewhitened: bool
    prewhitening: tuple
    dynamic_range: float
    band_hz: tuple[float, float]
    segment_s: float | None
    overlap: float | None
    n_segments: int | None
    correlation_lags: np.ndarray
    c_yx: np.ndarray
    c_xx: np.ndarray
    c_yy: np.ndarray
    warnings: tuple[str, ...]

    # ---- derived quantities ------------------------------------------------------------

    @property
    def gain_lo(self) -> np.ndarray:
        """Lower gain bound |Â|(1 − R) [(y unit)/(x unit)]."""
        return self.gain * (1.0 - self.rel_error)

    @property
    def gain_hi(self) -> np.ndarray:
        """Upper gain bound |Â|(1 + R) [(y unit)/(x unit)]."""
        return self.gain * (1.0 + self.rel_error)

    @property
    def phase_halfwidth_rad(self) -> np.ndarray:
        """Half-width asin(R) of the phase interval [rad]."""
        return np.arcsin(self.rel_error)

    @property
    def phase_halfwidth_total_rad(self) -> np.ndarray:
        """Half-width asin(R_total) of the phase interval of the total bound [rad]."""
        return np.arcsin(self.rel_error_total)

    @property
    def frequency_response(self) -> np.ndarray:
        """Complex frequency response Â = P_yx / P_xx [(y unit)/(x unit)]."""
        return self.gain * np.exp(1j * self.phase_rad)

    @property
    def n_dof_interior(self) -> float:
        """Degrees of freedom n away from f = 0 and the Nyquist frequency [-]."""
        if self.n_dof.size < 3:
            return float(np.median(self.n_dof))
        return float(np.median(self.n_dof[1:-1]))

    @property
    def metadata(self) -> dict:
        """Scalar settings and warnings of the estimate, JSON-serialisable."""
        return {
            "method": self.method,
            "dt_s": self.dt_s,
            "n_samples": self.n_samples,
            "n_dof": self.n_dof_interior,
            "confidence": self.confidence,
            "window": self.window,
            "lags": self.lags,
            "shift": self.shift,
            "shift_s": self.shift_s,
            "extra_lags": self.extra_lags,
            "pad_factor": self.pad_factor,
            "prewhitened": self.prewhitened,
            "prewhitening": {p.channel: p.to_dict() for p in self.prewhitening},
            "dynamic_range": _finite_or_none(self.dynamic_range),
            "n_invalid": int(np.count_nonzero(~self.valid)),
            "band_hz": list(self.band_hz),
            "segment_s": self.segment_s,
            "overlap": self.overlap,
            "n_segments": self.n_segments,
            "warnings": list(self.warnings),
        }

    # ---- transformations ---------------------------------------------------------------

    def remove_delay(self, delay_s: float) -> CrossSpectrum:
        """Return a copy with a pure delay removed from the phase.

        The cross spectrum is multiplied by e^{+2πif·delay}, so a response that contains the
        delay (phase −2πf·delay) loses it. TR-89 removed the vane→wing delay l'/u_T this way.

        Parameters
        ----------
        delay_s : float
            Delay to remove [s]; positive when the output lags the input.

        Returns
        -------
        CrossSpectrum
            Same estimate with ``p_yx`` and ``phase_rad`` rotated.
        """
        delay_s = _finite_float(delay_s, "delay_s")
        rotation = np.exp(2j * np.pi * self.f_hz * delay_s)
        p_yx = _readonly(self.p_yx * rotation)
        phase = _readonly(np.angle(p_yx))
        note = f"phase: a pure delay of {delay_s:.6g} s was removed"
        return dataclasses.replace(
            self, p_yx=p_yx, phase_rad=phase, warnings=(*self.warnings, note)
        )

    def to_pandas(self) -> pd.DataFrame:
        """One row per frequency; settings and warnings in ``DataFrame.attrs``.

        Returns
        -------
        pandas.DataFrame
            Columns ``f_hz, p_xx, p_yy, p_yx_re, p_yx_im, gain, gain_lo, gain_hi, phase_rad,
            phase_lo_rad, phase_hi_rad, coherency, coherency_threshold, rel_error,
            rel_error_total, rel_bias, gain_rel_se, io_ratio, n_dof, valid, invalid_reason``
            (densities one-sided per Hz).
        """
        half = self.phase_halfwidth_rad
        frame = pd.DataFrame(
            {
                "f_hz": self.f_hz,
                "p_xx": self.p_xx,
                "p_yy": self.p_yy,
                "p_yx_re": self.p_yx.real,
                "p_yx_im": self.p_yx.imag,
                "gain": self.gain,
                "gain_lo": self.gain_lo,
                "gain_hi": self.gain_hi,
                "phase_rad": self.phase_rad,
                "phase_lo_rad": self.phase_rad - half,
                "phase_hi_rad": self.phase_rad + half,
                "coherency": self.coherency,
                "coherency_threshold": self.coherency_threshold,
                "rel_error": self.rel_error,
                "rel_error_total": self.rel_error_total,
                "rel_bias": self.rel_bias,
                "gain_rel_se": self.gain_rel_se,
                "io_ratio": self.io_ratio,
                "n_dof": self.n_dof,
                "valid": self.valid,
                "invalid_reason": list(self.invalid_reason),
            }
        )
        frame.attrs.update(self.metadata)
        return frame

    def to_spectra_table(self, tas_mps: float, delay_s: float = 0.0) -> pd.DataFrame:
        """The run folder's ``spectra.parquet`` table (design.md), gust in, acceleration out.

        Parameters
        ----------
        tas_mps : float
            True airspeed used to convert f to spatial frequency Ω = 2πf / u_T [m/s].
        delay_s : float, optional
            Pure delay removed from the phase first (e.g. the vane→wing delay) [s].

        Returns
        -------
        pandas.DataFrame
            Columns ``f_hz, omega_radpm, p_ww, p_aa, gain, phase_rad, coherency, rel_error,
            io_ratio, rel_error_total, valid, invalid_reason``; ``p_ww`` and ``p_aa`` are
            one-sided per Hz; ``invalid_reason`` is '' where ``valid``.
        """
        tas_mps = _positive_float(tas_mps, "tas_mps")
        spectrum = self.remove_delay(delay_s) if delay_s else self
        frame = pd.DataFrame(
            {
                "f_hz": spectrum.f_hz,
                "omega_radpm": 2.0 * np.pi * spectrum.f_hz / tas_mps,
                "p_ww": spectrum.p_xx,
                "p_aa": spectrum.p_yy,
                "gain": spectrum.gain,
                "phase_rad": spectrum.phase_rad,
                "coherency": spectrum.coherency,
                "rel_error": spectrum.rel_error,
                "io_ratio": spectrum.io_ratio,
                "rel_error_total": spectrum.rel_error_total,
                "valid": spectrum.valid,
                "invalid_reason": list(spectrum.invalid_reason),
            }
        )
        frame.attrs.update(spectrum.metadata)
        frame.attrs["tas_mps"] = tas_mps
        return frame

    def plot(
        self,
        tas_mps: float | None = None,
        delay_s: float | None = None,
        x_name: str = "gust $w_g$",
        x_unit: str = "m/s",
        y_name: str = "acceleration $a$",
        y_unit: str = "m/s²",
        band_hz: tuple[float, float] | None = None,
    ):
        """TR-89 Fig. 5 panel set: P_xx, P_yy (with Ω axes), gain, phase, coherency, error bounds.

        Gain and phase carry two regions: Goodman's random-error region R (darker) and the total
        bound R_total (lighter, counting the resolution bias). Frequencies where the requested
        window's estimate was not admissible (``valid`` False) are drawn as hollow markers.

        Parameters
        ----------
        tas_mps : float, optional
            True airspeed; when given, the spectra get a second axis Ω = 2πf/u_T [m/s].
        delay_s : float, optional
            Pure delay removed from the phase before plotting (TR-89: vane→wing) [s].
        x_name, y_name : str, optional
            Names of input and output for the axis labels.
        x_unit, y_unit : str, optional
            Units of input and output for the axis labels.
        band_hz : (float, float), optional
            Frequency range drawn; default every frequency above 0 [Hz].

        Returns
        -------
        matplotlib.figure.Figure
            Six panels against frequency [Hz]; log-log for densities, gain and bounds.
        """
        from matplotlib.figure import Figure
        from matplotlib.lines import Line2D

        spectrum = self.remove_delay(delay_s) if delay_s else self
        shown = spectrum.f_hz > 0
        if band_hz is not None:
            lo, hi = _band_pair(band_hz, math.inf, "band_hz")
            shown &= (spectrum.f_hz >= lo - 1e-9) & (spectrum.f_hz <= hi + 1e-9)
        if not np.any(shown):
            raise ValueError(f"band_hz {band_hz} holds no frequency of the estimate")
        f_hz = spectrum.f_hz[shown]
        invalid = ~np.asarray(spectrum.valid)[shown]

        def column(values):
            return np.asarray(values, dtype=float)[shown]

        def masked_positive(values):
            values = column(values)
            return np.where(values > 0, values, np.nan)

        def hollow(ax, values, color):
            if np.any(invalid):
                ax.plot(f_hz[invalid], values[invalid], "o", mfc="white", mec=color, ms=5, zorder=3)

        figure = Figure(figsize=(11.0, 11.5), layout="constrained")
        axes = figure.subplots(3, 2, sharex=True)
        ax_xx, ax_yy, ax_gain, ax_phase, ax_coh, ax_r = axes.ravel()
        figure.suptitle(self._title_in_words())

        for ax, values, name, unit, color in (
            (ax_xx, spectrum.p_xx, x_name, x_unit, "C0"),
            (ax_yy, spectrum.p_yy, y_name, y_unit, "C1"),
        ):
            values = masked_positive(values)
            ax.loglog(f_hz, values, color=color)
            hollow(ax, values, color)
            ax.set_ylabel(f"PSD of {name} [({unit})²/Hz]")
            ax.set_title(f"Power spectral density, {name} (one-sided)", fontsize="medium")
            if tas_mps is not None:
                speed = _positive_float(tas_mps, "tas_mps")
                top = ax.secondary_xaxis(
                    "top",
                    functions=(
                        lambda f, v=speed: 2.0 * np.pi * np.asarray(f) / v,
                        lambda omega, v=speed: np.asarray(omega) * v / (2.0 * np.pi),
                    ),
                )
                top.set_xlabel("spatial frequency Ω = 2πf/u_T [rad/m]")
                _readable_log_ticks(top, 2.0 * np.pi * f_hz / speed)

        gain_unit = f"({y_unit})/({x_unit})"
        gain = masked_positive(spectrum.gain)
        for rel, alpha, label in (
            (spectrum.rel_error_total, 0.15, "total bound |Â|(1 ± R_total)"),
            (spectrum.rel_error, 0.35, "random error |Â|(1 ± R), Goodman"),
        ):
            rel = column(rel)
            ax_gain.fill_between(
                f_hz,
                gain * (1 - rel),
                gain * (1 + rel),
                color="C2",
                alpha=alpha,
                lw=0,
                label=label,
            )
        ax_gain.loglog(f_hz, gain, color="C2", label="|Â|")
        hollow(ax_gain, gain, "C2")
        ax_gain.loglog(
            f_hz,
            masked_positive(spectrum.io_ratio),
            color="k",
            ls="--",
            lw=0.9,
            label="√(P_yy/P_xx) = |Â|/γ̂",
        )
        ax_gain.set_ylabel(f"gain |A| [{gain_unit}]")
        ax_gain.set_title("Frequency response: gain", fontsize="medium")

        phase = column(spectrum.phase_rad)
        for half, alpha in (
            (spectrum.phase_halfwidth_total_rad, 0.15),
            (spectrum.phase_halfwidth_rad, 0.35),
        ):
            half = column(half)
            ax_phase.fill_between(f_hz, phase - half, phase + half, color="C3", alpha=alpha, lw=0)
        ax_phase.plot(f_hz, phase, color="C3")
        hollow(ax_phase, phase, "C3")
        ax_phase.set_xscale("log")
        ax_phase.set_ylabel("phase φ [rad]")
        title = "Frequency response: phase"
        if delay_s:
            title += f" (vane→wing delay {delay_s:.4g} s removed)"
        ax_phase.set_title(title, fontsize="medium")

        coherency = column(spectrum.coherency)
        ax_coh.plot(f_hz, coherency, color="C4", label="γ̂²")
        hollow(ax_coh, coherency, "C4")
        ax_coh.plot(
            f_hz,
            column(spectrum.coherency_threshold),
            color="k",
            ls=":",
            label=f"no-coherence threshold (δ = {spectrum.confidence:g})",
        )
        ax_coh.set_xscale("log")
        ax_coh.set_ylim(0.0, 1.05)
        ax_coh.set_ylabel("coherency γ² [-]")
        ax_coh.set_title("Coherency", fontsize="medium")
        ax_coh.legend(loc="lower left", fontsize="small")

        ax_r.loglog(
            f_hz, masked_positive(spectrum.rel_error), color="C5", label="R (random, Goodman)"
        )
        ax_r.loglog(
            f_hz,
            masked_positive(spectrum.rel_error_total),
            color="C5",
            ls="--",
            label="R_total (random + resolution bias)",
        )
        ax_r.loglog(
            f_hz,
            masked_positive(spectrum.rel_bias),
            color="0.5",
            ls=":",
            lw=0.9,
            label="estimated bias |b̂|/|Â|",
        )
        ax_r.set_ylabel("relative error bound [-]")
        ax_r.set_title(f"Error bounds at δ = {spectrum.confidence:g}", fontsize="medium")
        ax_r.legend(loc="upper left", fontsize="small")

        handles, labels = ax_gain.get_legend_handles_labels()
        if np.any(invalid):
            handles.append(Line2D([], [], ls="", marker="o", mfc="white", mec="k", ms=5))
            labels.append(f"{spectrum.window} not admissible: Parzen substitute (valid = False)")
        ax_gain.legend(handles, labels, loc="lower left", fontsize="x-small")
        for ax in (ax_coh, ax_r):  # bottom row; the columns share their f axis
            ax.set_xlabel("frequency f [Hz]")
        for ax in axes.ravel():
            ax.grid(True, which="both", alpha=0.3)
        if band_hz is not None:
            ax_xx.set_xlim(f_hz[0] * 0.95, f_hz[-1] * 1.05)
        return figure

    def _title_in_words(self) -> str:
        if self.lags is not None:
            words = (
                f"Akaike cross-spectrum (TR-89 Appendix A): window {self.window}, "
                f"h = {self.lags} lags ({self.lags * self.dt_s:.3g} s), "
                f"shift k = {self.shift} ({self.shift_s:.3g} s)"
            )
        else:
            words = (
                f"Welch cross-spectrum: {self.window} taper, {self.n_segments} segments of "
                f"{self.segment_s:.3g} s"
            )
        words += (
            f"\nn = {self.n_dof_interior:.1f} degrees of freedom from "
            f"M = {self.n_samples} samples ({self.n_samples * self.dt_s:.4g} s), "
            f"confidence δ = {self.confidence:g}"
        )
        names = {"x": "input", "y": "output"}
        filters = [
            f"{names.get(p.channel, p.channel)} {p.filter}" for p in self.prewhitening if p.order
        ]
        words += "\nprewhitening: " + ("; ".join(filters) if filters else "none")
        n_invalid = int(np.count_nonzero(~np.asarray(self.valid)))
        if n_invalid:
            words += f"; {n_invalid} frequencies with a positive-window substitute"
        return words


# --------------------------------------------------------------------------------------------
# Akaike / Blackman–Tukey estimator
# --------------------------------------------------------------------------------------------


def lag_window(window: str, lags: int) -> np.ndarray:
    """Lag window equivalent to smoothing the raw spectra with Akaike's {a_n}.

    Smoothing P̄(r) with {a_n} (reflected at the ends) equals multiplying the correlations by
    w(l) = a_0 + 2 Σ_n a_n cos(π n l / h), l = 0 … h.

    Parameters
    ----------
    window : str
        One of ``"W1"``, ``"W2"``, ``"W3"``, ``"TR238"``.
    lags : int
        Number of lags h [-].

    Returns
    -------
    numpy.ndarray
        w(0 … h) [-]; w(0) = Σ a_n = 1 for the tabulated windows.
    """
    coefficients = _window_coefficients(window)
    lags = _int_at_least(lags, "lags", 2)
    lag = np.arange(lags + 1)
    weights = np.full(lags + 1, coefficients[0], dtype=float)
    for order, a_n in enumerate(coefficients[1:], start=1):
        weights += 2.0 * a_n * np.cos(np.pi * order * lag / lags)
    return weights


def akaike(
    x,
    y,
    dt_s: float,
    lags: int = 100,
    window: str = "W2",
    shift: int | str = "auto",
    confidence: float = 0.95,
    extra_lags: int | None = None,
    pad_factor: int = 1,
    prewhiten: bool | str = "auto",
    band_hz: tuple[float, float] | None = None,
    dof: str = "exact",
) -> CrossSpectrum:
    """Akaike's cross-spectral estimate (TR-89 Appendix A, Blackman–Tukey form), errata fixed.

    Steps: remove means; prewhiten each channel if its spectrum is steep (below); biased
    correlations C_ab(l) = (1/M) Σ a(n + l) b(n) by FFT; raw spectra at f_r = r / (2hΔt) with the
    output shifted by k lags; smoothing with {a_n} reflected at the ends (computed exactly as the
    equivalent lag window, see :func:`lag_window`); undo the shift; where the smoothed 2 × 2
    spectral matrix is not positive semidefinite (Akaike's windows have negative side lobes),
    the estimate of a Parzen window of equal bandwidth replaces it and the frequency is marked
    (``valid``); recolour; A = P̂_yx / P̂_xx, γ̂², Goodman's R(f) and the total error bound
    ``rel_error_total`` (random error and the lag window's resolution bias, ``docs/analysis.md``).

    Parameters
    ----------
    x : array_like
        Input record, 1-D [x unit].
    y : array_like
        Output record, same length as ``x`` [y unit].
    dt_s : float
        Sampling interval Δt [s].
    lags : int, optional
        Number of correlation lags h; the frequency step is 1/(2hΔt) [-].
    window : {"W2", "W1", "W3", "TR238"}, optional
        Smoothing window over neighbouring frequency points (``WINDOWS``).
    shift : int or "auto", optional
        Lag shift k of the output [samples]. ``"auto"`` estimates the group delay T_f from the
        phase slope of a first pass with k = 0 (coherency-weighted mean of −Δφ/(2πΔf) over
        neighbouring frequencies whose coherency exceeds the null threshold) and takes
        k = round(T_f/Δt), clipped to |k| ≤ 0.15h / 0.30h / 0.40h (W1 / W2, TR238 / W3), to
        |k|Δt ≤ 5 % of MΔt and to ``extra_lags``.
    confidence : float, optional
        Confidence level δ of R(f), of the total bound and of the coherency threshold,
        0 < δ < 1 [-].
    extra_lags : int, optional
        H of Appendix A: the cross-correlation is computed for lags −h − H … h + H, which bounds
        the shift to |k| ≤ H. Default: just enough for the shift (for ``"auto"``, the notes'
        limit) [samples].
    pad_factor : int, optional
        Zero padding as in TR-238: spectra are evaluated at f = r / (2hΔt · pad_factor). The
        window stays defined on the 1/(2hΔt) grid (the padded estimate is its trigonometric
        interpolation), so values at the unpadded frequencies are unchanged [-].
    prewhiten : {"auto", "ar", "difference", False}, optional
        Filter applied to each channel before the correlations, undone on the spectra
        afterwards (densities ÷ |a(f)|², the response × a_x(f)/a_y(f); coherency is unchanged).
        ``"auto"``: a channel whose in-band dynamic range, measured on a Parzen pilot estimate
        (non-negative by construction, so the range is always finite), exceeds 10² (Appendix A
        note 7) is whitened by the autoregressive filter of least order p ≤ 16 fitted by Burg's
        method whose whitened pilot range is ≤ 10² (the least range if none is); the other
        channel is left alone. ``"ar"``: the same AR filter for every channel, whatever its
        range. ``"difference"``: first differences of both channels (densities at f = 0 then
        undefined). ``False``: none. Burg's filters are minimum phase, so recolouring is finite
        at every frequency. What was done is in ``prewhitening``.
    band_hz : (float, float), optional
        Band of interest for the dynamic-range rule [Hz]. Default: all frequencies except 0
        and Nyquist.
    dof : {"exact", "tr89"}, optional
        Degrees of freedom n for R(f). ``"exact"``: n(f) = E[P̂]² / var P̂ for white noise with
        this lag window, biased correlations and record length (checked by simulation; at
        f = 0 and Nyquist, where the estimates are real, R uses the real-valued form
        F(δ; 1, ν − 1)/(ν − 1) with ν = 2n). ``"tr89"``: the printed n = round(M/(h·2Σa_n²))
        at every frequency.

    Returns
    -------
    CrossSpectrum
        One-sided densities and the frequency response at f_r, r = 0 … h·pad_factor.

    Raises
    ------
    ValueError
        On a bad argument (the message names it and the allowed values).

    Notes
    -----
    Checked by simulation (tests/test_spectral.py): the measured n_eff of P̂ over white noise
    equals ``n_dof`` within 0.3 % for W1–W3, while the printed rule is 1.5–2 % low before
    rounding (W3 at M = 1500, h = 100: 12 vs 12.57). Goodman's disc covers the exact H(f) of a
    3 Hz, ζ = 0.3 system in ≈ 94.5 % of (record, frequency) pairs at δ = 0.95 with h = 100,
    M = 1500, large output noise and the auto shift; with little noise the lag window's bias
    exceeds R and only ``rel_error_total`` keeps its confidence (``docs/analysis.md``,
    ``benchmarks/error_bound_coverage.py``).
    """
    x_data, y_data = _paired_records(x, y)
    dt_s = _positive_float(dt_s, "dt_s")
    coefficients = _window_coefficients(window)
    n_total = x_data.size
    lags = _int_at_least(lags, "lags", 2)
    if lags > n_total // 2 - 2:
        raise ValueError(
            f"lags must be ≤ M/2 − 2 = {n_total // 2 - 2} for M = {n_total}, got {lags}"
        )
    confidence = _probability(confidence, "confidence")
    pad_factor = _int_at_least(pad_factor, "pad_factor", 1)
    if isinstance(prewhiten, bool) and prewhiten:
        raise ValueError(
            "prewhiten must be 'auto', 'ar', 'difference' or False, got True (say which filter)"
        )
    if prewhiten not in (False, "auto", "ar", "difference"):
        raise ValueError(
            f"prewhiten must be 'auto', 'ar', 'difference' or False, got {prewhiten!r}"
        )
    if dof not in ("exact", "tr89"):
        raise ValueError(f"dof must be 'exact' or 'tr89', got {dof!r}")
    if extra_lags is not None:
        extra_lags = _int_at_least(extra_lags, "extra_lags", 0)
    n_freq = lags * pad_factor + 1
    period = lags * pad_factor  # f_r = r / (2 · period · Δt)
    f_hz = np.arange(n_freq) / (2.0 * period * dt_s)
    band = _band(band_hz, f_hz, dt_s)

    limit_fraction = _SHIFT_LIMIT_FRACTION[window]
    shift_limit = min(
        int(math.floor(limit_fraction * lags)), int(math.floor(_SHIFT_RECORD_FRACTION * n_total))
    )
    if shift == "auto":
        max_shift = shift_limit if extra_lags is None else min(shift_limit, extra_lags)
    elif isinstance(shift, (int, np.integer)) and not isinstance(shift, bool):
        shift = int(shift)
        if extra_lags is not None and abs(shift) > extra_lags:
            raise ValueError(f"shift must satisfy |shift| ≤ extra_lags = {extra_lags}, got {shift}")
        max_shift = abs(shift)
    else:
        raise ValueError(f"shift must be an integer number of samples or 'auto', got {shift!r}")
    if extra_lags is None:
        extra_lags = max_shift
    if lags + extra_lags + 2 > n_total - 2:
        raise ValueError(
            f"extra_lags must be ≤ M − h − 4 = {n_total - lags - 4} for M = {n_total}, "
            f"got {extra_lags}"
        )

    warnings: list[str] = []
    if n_total < 5 * lags:
        warnings.append(f"record shorter than 5h: M = {n_total} < {5 * lags} (Appendix A note 3)")

    x_data = x_data - x_data.mean()
    y_data = y_data - y_data.mean()
    weights = lag_window(window, lags)
    # the Parzen window of equal variance: pilot for the dynamic range, substitute where the
    # smoothed spectral matrix is not positive semidefinite
    parzen_lags = _parzen_lags(weights, lags, n_total - max_shift - _AR_MAX_ORDER - 4)
    # lags available to the resolution-bias estimate (2h, 4h where the record allows)
    reference_lags = min(4 * lags, n_total - max_shift - _AR_MAX_ORDER - 4)
    raw_lags = max(lags + extra_lags + 1, parzen_lags + max_shift + 1, reference_lags + max_shift)
    raw_lags = min(raw_lags + _AR_MAX_ORDER + 1, n_total - 1)
    raw = _raw_correlation_sums(x_data, y_data, raw_lags)
    plan = _prewhitening_plan(
        prewhiten,
        (x_data, y_data),
        (raw["xx"] / n_total, raw["yy"] / n_total),
        parzen_lags,
        period,
        n_freq,
        band[2],
        dt_s,
    )
    order = max(p.order for p in plan)
    x_white = _whiten(x_data, plan[0].coefficients, order)
    y_white = _whiten(y_data, plan[1].coefficients, order)
    n_used = x_white.size
    max_lag = min(raw_lags, n_used - 1)
    white = _raw_correlation_sums(x_white, y_white, max_lag)
    corr = {key: value / n_used for key, value in white.items()}
    lag0 = max_lag  # index of lag 0 in the cross-correlation array
    parzen = lag_window_parzen(parzen_lags)
    plan = tuple(  # the range the window sees, measured on the filtered records themselves
        dataclasses.replace(
            channel,
            dynamic_range_after=_pilot_range(corr[key], parzen, period, n_freq, band[2], dt_s),
        )
        for channel, key in zip(plan, ("xx", "yy"), strict=True)
    )
    for channel in plan:
        if channel.dynamic_range_after > _RANGE_LIMIT:
            done = "without prewhitening" if channel.order == 0 else f"even after {channel.filter}"
            warnings.append(
                f"{channel.channel}: in-band dynamic range {channel.dynamic_range_after:.3g} "
                f"> 10³ {done} (Appendix A note 7): leakage biases the weak end"
            )

    p_xx2 = _auto_spectrum(corr["xx"], lags, pad_factor, weights, dt_s)
    p_yy2 = _auto_spectrum(corr["yy"], lags, pad_factor, weights, dt_s)
    n_dof = _akaike_dof(weights, coefficients, lags, pad_factor, n_used, dof)

    def cross_pass(k: int):
        p_yx2 = _cross_spectrum(corr["yx"], lag0, k, lags, pad_factor, weights, dt_s)
        return _response(p_xx2, p_yy2, p_yx2, n_dof, confidence, dof == "exact")

    if shift == "auto":
        first = cross_pass(0)
        delay_s = _group_delay_s(first, f_hz)
        if delay_s is None:
            k_final = 0
            warnings.append("auto shift: no neighbouring coherent frequencies, k = 0 kept")
        else:
            k_wanted = int(np.rint(delay_s / dt_s))
            k_final = int(np.clip(k_wanted, -max_shift, max_shift))
            if k_final != k_wanted:
                warnings.append(
                    f"auto shift: group delay {delay_s:.4g} s asks for k = {k_wanted}, clipped to "
                    f"{k_final} (limits |k| ≤ {limit_fraction:g}h and kΔt ≤ 5 % of MΔt)"
                )
        final = first if k_final == 0 else cross_pass(k_final)
    else:
        k_final = shift
        if abs(k_final) > shift_limit:
            warnings.append(
                f"shift k = {k_final} outside the notes' limits |k| ≤ {shift_limit} "
                f"({limit_fraction:g}h and kΔt ≤ 5 % of MΔt)"
            )
        final = cross_pass(k_final)

    delay_s = _group_delay_s(final, f_hz)
    tracking = _TRACKING_FRACTION[window]
    if delay_s is not None and abs(k_final * dt_s - delay_s) > tracking * lags * dt_s:
        warnings.append(
            f"|kΔt − T_f| = {abs(k_final * dt_s - delay_s):.4g} s exceeds {tracking:.0%} of hΔt: "
            "gain biased low by more than 5 % (Appendix A note 5)"
        )

    # -- physically admissible estimates: a positive window where Akaike's is not -------------
    # The Parzen window of equal variance is positive semidefinite by construction. Where
    # Akaike's matrix is not (P ≤ 0, γ̂² > 1), or is near-singular because its negative lobes
    # cancel power (its 1 − γ̂² below 1/5 of Parzen's where Parzen's γ̂² ≤ 0.95: the
    # low-frequency points where R collapsed on the TR-89 records, rare on the synthetic grid),
    # the Parzen estimate is stored instead.
    p_yx2 = final[0]
    sp_xx = _parzen_spectrum(corr["xx"], 0, 0, parzen, period, n_freq, dt_s, auto=True)
    sp_yy = _parzen_spectrum(corr["yy"], 0, 0, parzen, period, n_freq, dt_s, auto=True)
    sp_yx = _parzen_spectrum(corr["yx"], lag0, k_final, parzen, period, n_freq, dt_s)
    inadmissible = _inadmissible(p_xx2, p_yy2, p_yx2)
    with np.errstate(invalid="ignore", divide="ignore"):
        incoherence = 1.0 - np.abs(p_yx2) ** 2 / (p_xx2 * p_yy2)
        incoherence_parzen = 1.0 - np.abs(sp_yx) ** 2 / (sp_xx * sp_yy)
        cancelled = (
            (inadmissible == "")
            & (incoherence_parzen > _NEAR_SINGULAR_FLOOR)
            & (incoherence < incoherence_parzen / _NEAR_SINGULAR_FACTOR)
        )
    substituted = (inadmissible != "") | cancelled
    reasons = np.full(n_freq, "", dtype=object)
    n_dof = n_dof.copy()
    if np.any(substituted):
        p_xx2, p_yy2, p_yx2 = (
            np.where(substituted, new, old)
            for new, old in ((sp_xx, p_xx2), (sp_yy, p_yy2), (sp_yx, p_yx2))
        )
        parzen_dof = _white_noise_dof(_halve_last(parzen), period, n_freq, n_used)
        n_dof[substituted] = parzen_dof[substituted]
        still = _inadmissible(p_xx2, p_yy2, p_yx2)
        substitute = f"Parzen window, {parzen_lags} lags, equal bandwidth, substituted"
        for index in np.flatnonzero(substituted):
            if still[index] not in ("", "coherency>1"):  # Parzen's γ² ≤ 1 up to rounding
                reasons[index] = f"no power ({still[index]}): no estimate"
            elif cancelled[index]:
                ratio = incoherence_parzen[index] / incoherence[index]
                reasons[index] = (
                    f"{window} spectral matrix near-singular (its 1 − γ² is 1/{ratio:.0f} of a "
                    f"positive window's: negative side lobes cancel power); {substitute}"
                )
            else:
                reasons[index] = (
                    f"{window} spectral matrix not positive semidefinite ({inadmissible[index]}); "
                    f"{substitute}"
                )
        warnings.append(
            f"{window} estimate not positive semidefinite or near-singular at "
            f"{int(substituted.sum())} of {n_freq} frequencies (negative side lobes of the "
            "window): Parzen estimate of equal bandwidth substituted there (valid = False)"
        )
    p_yx2, gain_w, phase_w, coherency, threshold, rel_error, gain_se = _response(
        p_xx2, p_yy2, p_yx2, n_dof, confidence, dof == "exact"
    )

    # -- total error bound: random error plus the resolution bias, estimated from 2h lags ------
    total, rel_bias = _total_bound(
        corr,
        lag0,
        k_final,
        window,
        lags,
        reference_lags,
        pad_factor,
        dt_s,
        n_used,
        coherency,
        rel_error,
        n_dof,
        confidence,
        dof == "exact",
    )
    # the bias estimate is the requested window's; a substitute's is not estimated
    total = np.where(substituted, np.nan, total)
    rel_bias = np.where(substituted, np.nan, rel_bias)
    if reference_lags < 2 * lags:
        warnings.append(
            f"record too short for 2h = {2 * lags} lags: no resolution-bias estimate, "
            "rel_error_total undefined"
        )

    undefined = int(np.count_nonzero(~np.isfinite(rel_error)))
    if undefined:
        warnings.append(
            f"R undefined (coherency at or below the null threshold, or ≥ 1) at {undefined} of "
            f"{rel_error.size} frequencies"
        )

    # -- recolour --------------------------------------------------------------------------
    filter_x = _filter_response(plan[0].coefficients, f_hz, dt_s)
    filter_y = _filter_response(plan[1].coefficients, f_hz, dt_s)
    same_filter = plan[0].coefficients == plan[1].coefficients
    ratio = np.ones(n_freq, complex) if same_filter else filter_x / filter_y
    with np.errstate(divide="ignore", invalid="ignore"):
        colour_x = np.where(np.abs(filter_x) > 0, 1.0 / np.abs(filter_x) ** 2, np.nan)
        colour_y = np.where(np.abs(filter_y) > 0, 1.0 / np.abs(filter_y) ** 2, np.nan)
        colour_yx = np.where(
            np.abs(filter_x * filter_y) > 0, 1.0 / (filter_y * np.conj(filter_x)), np.nan
        )
        io_ratio = np.sqrt(np.where(p_xx2 > 0, p_yy2 / p_xx2, np.nan)) * np.abs(ratio)
    zero_filter = ~np.isfinite(colour_x) | ~np.isfinite(colour_y)
    for index in np.flatnonzero(zero_filter):
        reasons[index] = "prewhitening filter is zero here: densities undefined"
    response = gain_w * np.abs(ratio) * np.exp(1j * (phase_w + np.angle(ratio)))
    valid = reasons == ""
    one_sided = _one_sided_factor(n_freq)
    lag_axis = np.arange(-lags - extra_lags, lags + extra_lags + 1)
    raw_lag0 = raw_lags
    cross_raw = raw["yx"][raw_lag0 - lags - extra_lags : raw_lag0 + lags + extra_lags + 1]
    return CrossSpectrum(
        f_hz=_readonly(f_hz),
        p_xx=_readonly(p_xx2 * colour_x * one_sided),
        p_yy=_readonly(p_yy2 * colour_y * one_sided),
        p_yx=_readonly(p_yx2 * colour_yx * one_sided),
        gain=_readonly(np.abs(response)),
        phase_rad=_readonly(np.angle(response)),
        coherency=_readonly(coherency),
        coherency_threshold=_readonly(threshold),
        rel_error=_readonly(rel_error),
        rel_error_total=_readonly(total),
        rel_bias=_readonly(rel_bias),
        gain_rel_se=_readonly(gain_se),
        io_ratio=_readonly(io_ratio),
        n_dof=_readonly(n_dof),
        valid=_readonly(valid),
        invalid_reason=tuple(str(reason) for reason in reasons),
        method="akaike",
        dt_s=dt_s,
        n_samples=int(n_used),
        confidence=confidence,
        window=window,
        lags=lags,
        shift=int(k_final),
        shift_s=float(k_final * dt_s),
        extra_lags=int(extra_lags),
        pad_factor=pad_factor,
        prewhitened=any(p.order > 0 for p in plan),
        prewhitening=plan,
        dynamic_range=float(max(p.dynamic_range_after for p in plan)),
        band_hz=(float(band[0]), float(band[1])),
        segment_s=None,
        overlap=None,
        n_segments=None,
        correlation_lags=_readonly(lag_axis),
        c_yx=_readonly(cross_raw / n_total),
        c_xx=_readonly(raw["xx"][: lags + 1] / n_total),
        c_yy=_readonly(raw["yy"][: lags + 1] / n_total),
        warnings=tuple(warnings),
    )


# ---- prewhitening ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Prewhitening:
    """The filter one channel passed through before smoothing, and why.

    The whitened series is a_0 v(n) + a_1 v(n − 1) + … + a_p v(n − p) (a_0 = 1); its spectra are
    divided by |a(f)|² afterwards, a(f) = Σ a_i e^{−2πifiΔt}.

    Attributes
    ----------
    channel : str
        ``"x"`` (input) or ``"y"`` (output).
    filter : str
        In words: ``"none"``, ``"AR(3), Burg"`` or ``"first difference"``.
    coefficients : tuple of float
        a_0 … a_p [-].
    reason : str
        Why this filter (the rule and the numbers it saw).
    dynamic_range_before : float
        In-band max/min of the channel's Parzen pilot spectrum [-].
    dynamic_range_after : float
        The same for the filtered channel, the one Akaike's window smooths [-].
    """

    channel: str
    filter: str
    coefficients: tuple[float, ...]
    reason: str
    dynamic_range_before: float
    dynamic_range_after: float

    @property
    def order(self) -> int:
        """Filter order p [-]."""
        return len(self.coefficients) - 1

    def to_dict(self) -> dict:
        """JSON-ready summary (infinite ranges as None)."""
        return {
            "filter": self.filter,
            "order": self.order,
            "coefficients": [float(c) for c in self.coefficients],
            "reason": self.reason,
            "dynamic_range_before": _finite_or_none(self.dynamic_range_before),
            "dynamic_range_after": _finite_or_none(self.dynamic_range_after),
        }


def _readable_log_ticks(axis, values):
    """Labels 1, 2, 5 × 10^k only, so a secondary log axis stays legible."""
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values) & (values > 0)]
    if values.size == 0:
        return
    decades = np.arange(np.floor(np.log10(values.min())), np.ceil(np.log10(values.max())) + 1)
    ticks = [m * 10.0**d for d in decades for m in (1.0, 2.0, 5.0)]
    axis.xaxis.set_major_locator(FixedLocator(ticks))
    formatter = ScalarFormatter()
    formatter.set_scientific(False)
    axis.xaxis.set_major_formatter(formatter)
    axis.xaxis.set_minor_formatter(NullFormatter())


def _finite_or_none(value):
    value = float(value)
    return value if math.isfinite(value) else None


def _burg_filters(values, max_order):
    """Prediction-error filters of orders 0 … max_order by Burg's method.

    Every reflection coefficient satisfies |κ| ≤ 1 (Cauchy–Schwarz), so each filter is minimum
    phase: no zero outside the unit circle, none on it unless |κ| = 1, where the recursion stops.
    """
    forward = np.array(values[1:], dtype=float)
    backward = np.array(values[:-1], dtype=float)
    filters = [np.ones(1)]
    current = np.ones(1)
    power = [float(np.mean(np.square(values)))]
    for _ in range(max_order):
        energy = forward @ forward + backward @ backward
        if not energy > 0.0 or forward.size < 2:
            break
        reflection = -2.0 * (forward @ backward) / energy
        if abs(reflection) >= 1.0 - 1e-9:
            break
        extended = np.append(current, 0.0)
        current = extended + reflection * extended[::-1]
        forward, backward = (
            (forward + reflection * backward)[1:],
            (backward + reflection * forward)[:-1],
        )
        filters.append(current)
        power.append(power[-1] * (1.0 - reflection**2))
    return filters, np.array(power)


def _autocorrelation(values, max_lag):
    """Biased autocorrelation (1/M) Σ v(n + l) v(n), l = 0 … max_lag, by FFT."""
    n_fft = scipy.fft.next_fast_len(values.size + max_lag + 1, real=True)
    spectrum = scipy.fft.rfft(values, n_fft)
    return scipy.fft.irfft(spectrum.real**2 + spectrum.imag**2, n_fft)[: max_lag + 1] / values.size


def _pilot_range(c_one_sided, parzen, period, n_freq, in_band, dt_s):
    """In-band max/min of the Parzen-window spectrum of an autocorrelation (∞ if no power)."""
    spectrum = _parzen_spectrum(c_one_sided, 0, 0, parzen, period, n_freq, dt_s, auto=True)
    values = spectrum[in_band]
    if values.size == 0:
        return 1.0
    low = values.min()
    return float(values.max() / low) if low > 0 else math.inf


def _prewhitening_plan(mode, records, autocorrelations, parzen_lags, period, n_freq, in_band, dt_s):
    """One :class:`Prewhitening` per channel (x, y) for ``mode``.

    Two AR plans compete. *Separate*: each channel whose pilot range exceeds 10² gets its own
    least-order Burg filter. *Common*: the filter of the channel with the larger range goes on
    both, and the other gets a further filter of its own only if its range still exceeds 10².
    Whitening changes the response the window smooths to A_w = A·a_y/a_x: a common filter
    leaves it A, separate filters can flatten a resonance (a_y ≈ 1/H) or add a shape of their
    own (a filter on one channel only). Smoothing a response that varies within the window
    lowers the coherency of a positive-window estimate, so the plan with the higher mean in-band
    Parzen-pilot coherency is the one with less resolution bias; it is chosen (on a tie, the
    common one).
    """
    parzen = lag_window_parzen(parzen_lags)

    def pilot(values, coefficients):
        correlation = _autocorrelation(
            _whiten(values, coefficients, len(coefficients) - 1), parzen_lags
        )
        return _pilot_range(correlation, parzen, period, n_freq, in_band, dt_s)

    before = [_pilot_range(c, parzen, period, n_freq, in_band, dt_s) for c in autocorrelations]
    names = ("x", "y")
    if mode is False:
        return tuple(
            Prewhitening(n, "none", (1.0,), "prewhitening off", r, r)
            for n, r in zip(names, before, strict=True)
        )
    if mode == "difference":
        return tuple(
            Prewhitening(
                n,
                "first difference",
                (1.0, -1.0),
                "first differences requested",
                r,
                pilot(v, (1.0, -1.0)),
            )
            for n, v, r in zip(names, records, before, strict=True)
        )
    largest = max(before)
    if mode == "auto" and largest <= _RANGE_PREWHITEN:
        return tuple(
            Prewhitening(
                n,
                "none",
                (1.0,),
                f"pilot in-band dynamic range {r:.3g} ≤ 10² (Appendix A note 7)",
                r,
                r,
            )
            for n, r in zip(names, before, strict=True)
        )
    if not math.isfinite(min(before)):
        return tuple(
            Prewhitening(n, "none", (1.0,), "no power in the band: nothing to whiten", r, r)
            for n, r in zip(names, before, strict=True)
        )
    why = (
        f"pilot in-band dynamic range {largest:.3g} ({names[int(np.argmax(before))]}) > 10² "
        "(Appendix A note 7)"
        if mode == "auto"
        else "AR prewhitening requested"
    )
    # separate filters
    separate = []
    for name, values, r in zip(names, records, before, strict=True):
        if mode == "auto" and r <= _RANGE_PREWHITEN:
            separate.append(Prewhitening(name, "none", (1.0,), f"range {r:.3g} ≤ 10²", r, r))
            continue
        coefficients, after, how = _least_whitening(values, (1.0,), pilot)
        text = f"AR({len(coefficients) - 1}), Burg, of its own"
        separate.append(Prewhitening(name, text, coefficients, how, r, after))
    # a common filter
    lead = int(np.argmax(before))
    other = 1 - lead
    common_filter, common_range, common_how = _least_whitening(records[lead], (1.0,), pilot)
    p = len(common_filter) - 1
    other_filter, other_range = common_filter, pilot(records[other], common_filter)
    other_text, other_how = f"AR({p}) of the {names[lead]} channel", f"leaves {other_range:.3g}"
    if other_range > _RANGE_PREWHITEN:
        other_filter, other_range, own_how = _least_whitening(records[other], common_filter, pilot)
        other_text += f", then AR({len(other_filter) - len(common_filter)}), Burg, of its own"
        other_how += f" > 10²; {own_how}"
    common = [None, None]
    common[lead] = Prewhitening(
        names[lead],
        f"AR({p}), Burg, on both channels",
        common_filter,
        common_how,
        before[lead],
        common_range,
    )
    common[other] = Prewhitening(
        names[other], other_text, other_filter, other_how, before[other], other_range
    )
    scores = [
        _pilot_coherency(records, plan, parzen, period, n_freq, in_band, dt_s)
        for plan in (separate, common)
    ]
    # the common filter adds no shape of its own: separate filters only if they leave less
    # incoherence (1 − γ̂²)
    separate_wins = 1.0 - scores[0] < _SEPARATE_GAIN * (1.0 - scores[1])
    chosen, rejected = (
        (separate, "a common filter") if separate_wins else (common, "separate filters")
    )
    score, other_score = (scores[1], scores[0]) if chosen is common else (scores[0], scores[1])
    note = (
        f"; chosen over {rejected}: mean in-band pilot coherency {score:.3f} vs {other_score:.3f}"
    )
    return tuple(
        dataclasses.replace(channel, reason=f"{why}; {channel.reason}{note}") for channel in chosen
    )


def _pilot_coherency(records, plan, parzen, period, n_freq, in_band, dt_s):
    """Mean in-band coherency of the Parzen estimate of the records filtered by ``plan``."""
    drop = max(p.order for p in plan)
    x = _whiten(records[0], plan[0].coefficients, drop)
    y = _whiten(records[1], plan[1].coefficients, drop)
    lags = parzen.size - 1
    sums = _raw_correlation_sums(x, y, lags)
    p_xx = _parzen_spectrum(sums["xx"], 0, 0, parzen, period, n_freq, dt_s, auto=True)
    p_yy = _parzen_spectrum(sums["yy"], 0, 0, parzen, period, n_freq, dt_s, auto=True)
    p_yx = _parzen_spectrum(sums["yx"], lags, 0, parzen, period, n_freq, dt_s)
    with np.errstate(invalid="ignore", divide="ignore"):
        coherency = np.abs(p_yx) ** 2 / (p_xx * p_yy)
    values = coherency[in_band]
    values = values[np.isfinite(values)]
    return float(values.mean()) if values.size else 0.0


def _least_whitening(values, first, pilot):
    """The Burg filter of least order (≤ 16) that brings ``values`` passed through ``first`` to a
    pilot range ≤ 10², cascaded with ``first``; the least range if none does."""
    prefiltered = _whiten(values, first, len(first) - 1) if len(first) > 1 else values
    max_order = max(1, min(_AR_MAX_ORDER, values.size // 20))
    filters, _ = _burg_filters(prefiltered, max_order)
    candidates = [np.convolve(first, a) for a in filters[1:]]
    if not candidates:
        return tuple(first), pilot(values, first), "Burg recursion degenerate (a pure line?)"
    ranges = []
    for coefficients in candidates:  # measured on the filtered record itself
        ranges.append(pilot(values, coefficients))
        if ranges[-1] <= _RANGE_PREWHITEN:
            break
    if ranges[-1] <= _RANGE_PREWHITEN:
        chosen = len(ranges) - 1
        how = f"least AR order reaching ≤ 10²: {chosen + 1}"
    else:
        chosen = int(np.argmin(ranges))
        how = f"no AR order ≤ {len(candidates)} reaches 10²; least range at order {chosen + 1}"
    return tuple(float(c) for c in candidates[chosen]), ranges[chosen], how


def _whiten(values, coefficients, drop):
    """Filtered record without its first ``drop`` samples (they need data before the record)."""
    filtered = scipy.signal.lfilter(np.asarray(coefficients), [1.0], values)[drop:]
    return filtered - filtered.mean()


def _filter_response(coefficients, f_hz, dt_s):
    """a(f) = Σ a_i e^{−2πifiΔt}."""
    a = np.asarray(coefficients, dtype=float)
    phasor = np.exp(-2j * np.pi * np.outer(f_hz, np.arange(a.size)) * dt_s)
    return phasor @ a


# ---- positive window: Parzen --------------------------------------------------------------


def lag_window_parzen(lags: int) -> np.ndarray:
    """Parzen lag window w(l), l = 0 … H: 1 − 6u² + 6u³ (u ≤ ½), 2(1 − u)³ (u ≤ 1), u = l/H.

    Its spectral window is ∝ sinc⁴ and stays non-negative when sampled (the sampled window's
    transform is a sum of shifted copies of a non-negative function), so a smoothed 2 × 2
    spectral matrix is positive semidefinite by construction (Priestley 1981, §6.2.3).

    Parameters
    ----------
    lags : int
        Truncation point H [-].

    Returns
    -------
    numpy.ndarray
        w(0 … H) [-]; w(0) = 1, w(H) = 0.
    """
    lags = _int_at_least(lags, "lags", 2)
    u = np.arange(lags + 1) / lags
    return np.where(u <= 0.5, 1.0 - 6.0 * u**2 + 6.0 * u**3, 2.0 * (1.0 - u) ** 3)


def _parzen_lags(weights, lags, most):
    """Truncation point of the Parzen window with the variance of Akaike's window: Σ w² equal."""
    akaike_square = weights[0] ** 2 + 2.0 * np.sum(weights[1:lags] ** 2) + weights[lags] ** 2 / 2
    return int(max(4, min(most, round(akaike_square / _PARZEN_SQUARE_INTEGRAL))))


def _lag_sum(values, lag_values, period, n_freq, dt_s):
    """Δt Σ_m v_m e^{−iπ r m / period}, r = 0 … n_freq − 1, for integer lags m of any span."""
    span = int(lag_values.max() - lag_values.min() + 1)
    multiple = max(1, math.ceil(span / (2 * period)))
    n_fft = 2 * period * multiple
    sequence = np.zeros(n_fft, dtype=complex)
    np.add.at(sequence, lag_values % n_fft, values)
    return dt_s * scipy.fft.fft(sequence)[: (n_freq - 1) * multiple + 1 : multiple]


def _parzen_spectrum(corr, lag0, shift, parzen, period, n_freq, dt_s, auto=False):
    """Two-sided Parzen estimate: Δt Σ_l w(l) C(k + l) e^{−2πif(k + l)Δt} (shift undone)."""
    lags = parzen.size - 1
    offset = np.arange(-lags, lags + 1)
    weights = parzen[np.abs(offset)]
    if auto:
        values = weights * corr[np.abs(offset)]
        return _lag_sum(values, offset, period, n_freq, dt_s).real
    values = weights * corr[lag0 + shift + offset]
    spectrum = _lag_sum(values, shift + offset, period, n_freq, dt_s)
    spectrum[[0, -1]] = spectrum[[0, -1]].real
    return spectrum


def _inadmissible(p_xx, p_yy, p_yx):
    """Per frequency, which condition of a positive semidefinite spectral matrix fails ('' if none)."""
    out = np.full(p_xx.shape, "", dtype=object)
    with np.errstate(invalid="ignore", divide="ignore"):
        coherency = np.abs(p_yx) ** 2 / (p_xx * p_yy)
    bad_coherency = (p_xx > 0) & (p_yy > 0) & ~(coherency <= 1.0 + _COHERENCY_ROUNDING)
    for mask, text in (
        (~(p_xx > 0), "P_xx ≤ 0"),
        (~(p_yy > 0), "P_yy ≤ 0"),
        (bad_coherency, "coherency>1"),
    ):
        for index in np.flatnonzero(mask):
            out[index] = text if not out[index] else f"{out[index]}, {text}"
    return out


def _neighbourhood_mean(values, half):
    """Mean of the finite values within ±half positions (NaN where there are none)."""
    finite = np.isfinite(values)
    padded = np.concatenate(([0.0], np.cumsum(np.where(finite, values, 0.0))))
    counted = np.concatenate(([0], np.cumsum(finite)))
    index = np.arange(values.size)
    lo = np.clip(index - half, 0, values.size)
    hi = np.clip(index + half + 1, 0, values.size)
    count = counted[hi] - counted[lo]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, (padded[hi] - padded[lo]) / count, np.nan)


def _halve_last(weights):
    halved = np.array(weights, dtype=float)
    halved[-1] *= 0.5
    return halved


# ---- the total error bound -----------------------------------------------------------------


def _total_bound(
    corr,
    lag0,
    shift,
    window,
    lags,
    available_lags,
    pad_factor,
    dt_s,
    n_used,
    coherency,
    rel_error,
    n_dof,
    confidence,
    real_edges,
):
    """rel_error_total and the estimated relative bias |b̂|/|Â| (docs/analysis.md §2).

    d = Â_h − Â_2h (same window, shift and whitening) estimates b_h − b_2h, the resolution bias
    of Â_h less that of Â_2h. Its size relative to its noise, z̄ = Σ n_d |d Ŝ_xx|² / Σ det Ŝ
    over the 2J + 1 nearest points of the 2h grid, gives |b_h − b_2h|² = max(0, z̄ − 1) E|η|².
    The bias then falls by ρ per doubling of h: ρ = 2^−q asymptotically (q the window's
    exponent), or as measured by the next step Â_2h − Â_4h where the record allows it and both
    steps are significant; |b_h| = |b_h − b_2h| / (1 − ρ). The bound is Goodman's with the F
    quantile replaced by the non-central one, non-centrality λ = ν n |b̂|² / (|Â|²(1/γ̂² − 1)).
    Where ρ ≥ 0.8 the bias is not resolved by doubling h and the bound is undefined.
    """
    n_freq = coherency.size
    nothing = np.full(n_freq, np.nan)
    if available_lags < 2 * lags:
        return nothing, nothing
    fine = _BIAS_FINE
    period = lags * pad_factor * fine
    n_fine = period + 1
    half = _BIAS_NEIGHBOURS * pad_factor

    def matrix(n_lags):
        return _window_matrix(corr, lag0, shift, window, n_lags, period, n_fine, dt_s)

    estimate_h, estimate_2h = matrix(lags), matrix(2 * lags)
    z_first, n_first = _difference_statistic(
        estimate_h, estimate_2h, window, lags, 2 * lags, period, n_fine, n_used, half
    )
    n_h = np.interp(np.arange(n_fine) / fine, np.arange(n_freq), n_dof)
    first = np.maximum(z_first * (n_h - 1.0) / n_h - 1.0 - _BIAS_MARGIN, 0.0)
    ratio = np.full(n_fine, 2.0 ** (-_BIAS_EXPONENT[window]))
    if 4 * lags <= min(available_lags, n_used // 3):
        estimate_4h = matrix(4 * lags)
        z_second, n_second = _difference_statistic(
            estimate_2h, estimate_4h, window, 2 * lags, 4 * lags, period, n_fine, n_used, half
        )
        n_2h = _white_noise_dof(_halve_last(lag_window(window, 2 * lags)), period, n_fine, n_used)
        second = np.maximum(z_second * (n_2h - 1.0) / n_2h - 1.0, 0.0)
        # where the first step shows a bias, the second measures how fast it falls
        biased = first > _BIAS_SIGNIFICANT
        with np.errstate(invalid="ignore", divide="ignore"):
            measured = np.sqrt((second / n_second) / (first / n_first))
        ratio = np.where(biased & np.isfinite(measured), np.maximum(ratio, measured), ratio)
    resolved = ratio < _BIAS_UNRESOLVED
    excess = np.where(resolved, first / (1.0 - np.minimum(ratio, 0.99)) ** 2, np.nan)[::fine]
    n_first = n_first[::fine]
    with np.errstate(invalid="ignore", divide="ignore"):
        rel_bias = np.sqrt(excess * (1.0 / coherency - 1.0) / n_first)
    numerator = np.full(n_freq, 2.0)
    if real_edges and n_freq >= 2:
        numerator[[0, -1]] = 1.0
    noncentrality = numerator * n_dof * excess / n_first
    defined = np.isfinite(rel_error) & np.isfinite(noncentrality)
    _, total = goodman(
        coherency, n_dof, confidence, real_edges, noncentrality=np.where(defined, noncentrality, 0)
    )
    return np.where(defined, total, np.nan), np.where(defined, rel_bias, np.nan)


def _window_matrix(corr, lag0, shift, window, n_lags, period, n_points, dt_s):
    """Two-sided (xx, yy, yx) of Akaike's window with n_lags lags at f_r = r / (2 period Δt)."""
    weights = _halve_last(lag_window(window, n_lags))
    offset = np.arange(-n_lags, n_lags + 1)
    taper = weights[np.abs(offset)]
    xx = _lag_sum(taper * corr["xx"][np.abs(offset)], offset, period, n_points, dt_s).real
    yy = _lag_sum(taper * corr["yy"][np.abs(offset)], offset, period, n_points, dt_s).real
    yx = _lag_sum(taper * corr["yx"][lag0 + shift + offset], shift + offset, period, n_points, dt_s)
    return xx, yy, yx


def _difference_statistic(coarse, finer, window, lags_coarse, lags_finer, period, n, n_used, half):
    """z̄ of the step coarse → finer lags (uncorrected) and the difference window's n_d.

    d·Ŝ_xx = Ŝ_yx − Â_finer Ŝ_xx and det Ŝ = Ŝ_xx Ŝ_yy − |Ŝ_yx|² = Ŝ_xx Ŝ_nn divide by no noisy
    Ŝ_xx, so a near-singular matrix (W2's lobes at few degrees of freedom) cannot blow the
    statistic up; z̄ is the ratio of their local sums, Σ n_d |d Ŝ_xx|² / Σ det Ŝ.
    """
    c_xx, c_yy, c_yx = coarse
    f_xx, _, f_yx = finer
    effective = np.zeros(lags_finer + 1)
    effective[: lags_coarse + 1] = _halve_last(lag_window(window, lags_coarse))
    n_difference = _white_noise_dof(
        _halve_last(lag_window(window, lags_finer)) - effective, period, n, n_used
    )
    with np.errstate(invalid="ignore", divide="ignore"):
        numerator = np.abs(c_yx - c_xx * f_yx / f_xx) ** 2 * n_difference
    determinant = c_xx * c_yy - np.abs(c_yx) ** 2
    ok = (f_xx > 0) & np.isfinite(numerator) & np.isfinite(determinant)
    numerator_sum = _neighbourhood_mean(np.where(ok, numerator, np.nan), half)
    determinant_sum = _neighbourhood_mean(np.where(ok, determinant, np.nan), half)
    with np.errstate(invalid="ignore", divide="ignore"):
        z = np.where(determinant_sum > 0, numerator_sum / determinant_sum, np.nan)
    return z, n_difference


def _raw_correlation_sums(x_data, y_data, max_lag):
    """S_ab(l) = Σ a(n + l) b(n) by one zero-padded FFT per record.

    ``xx`` and ``yy`` hold lags 0 … max_lag; ``yx`` holds lags −max_lag … max_lag.
    """
    n_total = x_data.size
    n_fft = scipy.fft.next_fast_len(n_total + max_lag + 1, real=True)
    spec_x = scipy.fft.rfft(x_data, n_fft)
    spec_y = scipy.fft.rfft(y_data, n_fft)
    s_xx = scipy.fft.irfft(spec_x.real**2 + spec_x.imag**2, n_fft)
    s_yy = scipy.fft.irfft(spec_y.real**2 + spec_y.imag**2, n_fft)
    s_yx = scipy.fft.irfft(spec_y * np.conj(spec_x), n_fft)
    cross = np.concatenate((s_yx[n_fft - max_lag :], s_yx[: max_lag + 1]))
    return {"xx": s_xx[: max_lag + 1], "yy": s_yy[: max_lag + 1], "yx": cross}


def _auto_spectrum(c_aa, lags, pad_factor, weights, dt_s):
    """Two-sided smoothed auto spectrum at r = 0 … h·pad_factor from C(0 … h)."""
    n_fft = 2 * lags * pad_factor
    sequence = np.zeros(n_fft)
    weighted = weights * c_aa[: lags + 1]
    sequence[:lags] = weighted[:lags]
    sequence[n_fft - lags + 1 :] = weighted[1:lags][::-1]
    # Lag ±h enters the printed sums once, as (−1)^r C(h): half at +h and half at −h.
    if pad_factor == 1:
        sequence[lags] = weighted[lags]
    else:
        sequence[lags] = sequence[n_fft - lags] = 0.5 * weighted[lags]
    return dt_s * scipy.fft.rfft(sequence).real[: lags * pad_factor + 1]


def _cross_spectrum(c_yx, lag0, shift, lags, pad_factor, weights, dt_s):
    """Two-sided smoothed cross spectrum with shift k, shift undone, at r = 0 … h·pad_factor."""
    n_fft = 2 * lags * pad_factor
    lag = np.arange(-lags, lags + 1)
    shifted = c_yx[lag0 + shift + lag]  # g(l) = C_yx(k + l)
    positive = weights * shifted[lags:]  # l = 0 … h
    negative = weights * shifted[lags::-1]  # l = 0 … −h
    sequence = np.zeros(n_fft, dtype=complex)
    sequence[:lags] = positive[:lags]
    sequence[n_fft - lags + 1 :] = negative[1:lags][::-1]
    # Appendix A keeps only the even part C⁺_k(h) at lag h (its sine term vanishes on f_r).
    even_h = 0.5 * (positive[lags] + negative[lags])
    if pad_factor == 1:
        sequence[lags] = even_h
    else:
        sequence[lags] = sequence[n_fft - lags] = 0.5 * even_h
    r = np.arange(lags * pad_factor + 1)
    shifted_spectrum = dt_s * scipy.fft.fft(sequence)[: r.size]
    spectrum = shifted_spectrum * np.exp(-1j * np.pi * r * shift / (lags * pad_factor))
    # Appendix A: the quad-spectrum vanishes at f = 0 and Nyquist; drop the rounding residue.
    spectrum[[0, -1]] = spectrum[[0, -1]].real
    return spectrum


def _akaike_dof(weights, coefficients, lags, pad_factor, n_used, dof):
    """Equivalent degrees of freedom n at each frequency (see ``akaike`` for the definition)."""
    n_freq = lags * pad_factor + 1
    if dof == "tr89":
        printed = n_used / (
            lags * 2.0 * (coefficients[0] ** 2 + 2 * sum(a * a for a in coefficients[1:]))
        )
        return np.full(n_freq, float(max(round(printed), 2)))
    return _white_noise_dof(_halve_last(weights), lags * pad_factor, n_freq, n_used)


def _white_noise_dof(weights, period, n_freq, n_used, halve=False):
    """n(f) = P² / var P̂ over white Gaussian noise for lag weights v_0 … v_H (any H).

    C(l) are uncorrelated across l ≥ 0, var C(0) = 2σ⁴/M, var C(l) = (M − l)σ⁴/M². With
    P̂ = Δt[v_0 C(0) + 2 Σ v_l C(l) cos θl]: var P̂ / P² = [2M v_0² + 4 Σ v_l² (M − l) cos² θl] / M²,
    evaluated at θ_r = π r / period, r = 0 … n_freq − 1. ``weights`` are per side (Akaike's lag h
    already halved unless ``halve``).
    """
    v = _halve_last(weights) if halve else np.asarray(weights, dtype=float)
    lag = np.arange(1, v.size)
    q = v[1:] ** 2 * (n_used - lag)
    base = 2.0 * n_used * v[0] ** 2 + 2.0 * q.sum()
    # Σ q_l cos(2θ_r l): a DFT of length ``period``.
    binned = np.bincount(lag % period, weights=q, minlength=period)
    oscillating = scipy.fft.fft(binned).real
    r = np.arange(n_freq) % period
    variance_ratio = (base + 2.0 * oscillating[r]) / n_used**2
    return 1.0 / variance_ratio


def _response(p_xx, p_yy, p_yx, n_dof, confidence, real_edges):
    """Gain, phase, coherency, threshold and Goodman's R from two-sided smoothed spectra."""
    with np.errstate(invalid="ignore", divide="ignore"):
        valid = (p_xx > 0) & (p_yy > 0)
        magnitude = np.abs(p_yx)
        gain = np.where(p_xx > 0, magnitude / p_xx, np.nan)
        coherency = np.where(valid, magnitude**2 / (p_xx * p_yy), np.nan)
    phase = np.angle(p_yx)
    threshold, rel_error = goodman(coherency, n_dof, confidence, real_edges)
    with np.errstate(invalid="ignore", divide="ignore"):
        gain_se = np.sqrt((1.0 - coherency) / (2.0 * n_dof * coherency))
        gain_se = np.where((coherency > 0) & (coherency < 1), gain_se, np.nan)
    return p_yx, gain, phase, coherency, threshold, rel_error, gain_se


def goodman(coherency, n_dof, confidence, real_edges=False, noncentrality=None):
    """Coherency threshold and Goodman's relative error R for n degrees of freedom.

    R² = F(δ; 2, 2(n − 1)) / (n − 1) · (1/γ̂² − 1); threshold F / (F + n − 1), where R = 1. With a
    ``noncentrality`` λ the F quantile is the non-central one, F'(δ; 2, 2(n − 1), λ): the bound of
    an estimate whose error has a known bias, λ = 2n|b|² / (|A|²(1/γ² − 1)) (``docs/analysis.md``).

    Parameters
    ----------
    coherency : array_like
        Estimated coherency γ̂² [-].
    n_dof : array_like
        Degrees of freedom n at each frequency [-].
    confidence : float
        Confidence level δ [-].
    real_edges : bool, optional
        Treat the first and last frequency as real-valued estimates (f = 0 and Nyquist) and use
        F(δ; 1, ν − 1)/(ν − 1) with ν = 2n there.
    noncentrality : array_like or None, optional
        Non-centrality λ ≥ 0 of the error statistic per frequency; None: 0 (Goodman's R) [-].

    Returns
    -------
    threshold : numpy.ndarray
        Null threshold of γ̂² [-].
    rel_error : numpy.ndarray
        R, NaN where γ̂² ≤ threshold, γ̂² ≥ 1, R ≥ 1 or not finite [-].
    """
    coherency = np.asarray(coherency, dtype=float)
    n_dof = np.broadcast_to(np.asarray(n_dof, dtype=float), coherency.shape).copy()
    numerator_dof = np.full(coherency.shape, 2.0)
    denominator_dof = 2.0 * (n_dof - 1.0)
    if real_edges and coherency.size >= 2:
        for index in (0, -1):
            numerator_dof[index] = 1.0
            denominator_dof[index] = 2.0 * n_dof[index] - 1.0
    central = scipy.stats.f.ppf(confidence, numerator_dof, denominator_dof)
    threshold_scale = central / denominator_dof * numerator_dof
    threshold = threshold_scale / (threshold_scale + 1.0)
    quantile = central
    if noncentrality is not None:
        lam = np.broadcast_to(np.asarray(noncentrality, dtype=float), coherency.shape)
        shifted = np.isfinite(lam) & (lam > 0)
        if np.any(shifted):
            quantile = central.copy()
            quantile[shifted] = scipy.stats.ncf.ppf(
                confidence, numerator_dof[shifted], denominator_dof[shifted], lam[shifted]
            )
    scale = quantile / denominator_dof * numerator_dof  # F/(n − 1) complex, F/(ν − 1) real
    with np.errstate(invalid="ignore", divide="ignore"):
        r_squared = scale * (1.0 / coherency - 1.0)
        ok = np.isfinite(coherency) & (coherency > threshold) & (coherency < 1.0) & (r_squared < 1)
        rel_error = np.where(ok, np.sqrt(np.where(ok, r_squared, 0.0)), np.nan)
    return threshold, rel_error


def _group_delay_s(response, f_hz):
    """Coherency-weighted mean group delay −(1/2π) dφ/df over neighbouring coherent points."""
    p_yx, _, _, coherency, threshold, _, _ = response
    significant = np.isfinite(coherency) & (coherency > threshold) & (coherency < 1)
    significant[0] = significant[-1] = False  # real-valued edges carry no phase slope
    pairs = significant[:-1] & significant[1:]
    if not np.any(pairs):
        return None
    with np.errstate(divide="ignore", invalid="ignore"):
        precision = coherency / (1.0 - coherency)  # ∝ 1 / var(φ̂)
    step_phase = np.angle(p_yx[1:] * np.conj(p_yx[:-1]))
    weight = np.minimum(precision[:-1], precision[1:])[pairs]
    delta_f = np.diff(f_hz)[pairs]
    return float(-np.sum(weight * step_phase[pairs]) / (2.0 * np.pi * np.sum(weight * delta_f)))


def _dynamic_range(spectrum, band):
    """max/min of a spectrum inside the band (∞ if it is not positive there)."""
    values = spectrum[band[2]]
    if values.size == 0:
        return 1.0
    low = values.min()
    if not np.isfinite(low) or low <= 0:
        return math.inf
    return float(values.max() / low)


def _band(band_hz, f_hz, dt_s):
    """(lo, hi, mask) of the dynamic-range band; interior frequencies by default."""
    nyquist = 0.5 / dt_s
    if band_hz is None:
        lo, hi = f_hz[1], f_hz[-2] if f_hz.size > 2 else f_hz[-1]
    else:
        lo, hi = _band_pair(band_hz, nyquist, "band_hz")
    mask = (f_hz >= lo) & (f_hz <= hi) & (f_hz > 0) & (f_hz < nyquist)
    return lo, hi, mask


def _one_sided_factor(n_freq):
    factor = np.full(n_freq, 2.0)
    factor[0] = factor[-1] = 1.0
    return factor


# --------------------------------------------------------------------------------------------
# Welch / H1 cross-check
# --------------------------------------------------------------------------------------------


def welch_dof(n_samples: int, segment: int, overlap_samples: int, window: str = "hann") -> float:
    """Effective number of independent averages of a Welch estimate (Welch 1967).

    n_eff = K / [1 + 2 Σ_{j=1}^{K−1} (1 − j/K) ρ(jD)²] with K segments, step D and
    ρ(s) = Σ_n w(n) w(n + s) / Σ_n w(n)², valid away from f = 0 and Nyquist for a smooth
    spectrum. Non-overlapped segments give n_eff = K.

    Parameters
    ----------
    n_samples : int
        Record length [samples].
    segment : int
        Segment length [samples].
    overlap_samples : int
        Overlap between consecutive segments [samples].
    window : str, optional
        Data taper, any name accepted by ``scipy.signal.get_window``.

    Returns
    -------
    float
        n_eff [-].
    """
    n_samples = _int_at_least(n_samples, "n_samples", 2)
    segment = _int_at_least(segment, "segment", 2)
    if not 0 <= overlap_samples < segment:
        raise ValueError(f"overlap_samples must be in [0, segment), got {overlap_samples}")
    step = segment - overlap_samples
    n_segments = (n_samples - segment) // step + 1
    if n_segments < 1:
        raise ValueError(f"segment must be ≤ n_samples = {n_samples}, got {segment}")
    taper = scipy.signal.get_window(window, segment)
    energy = np.sum(taper**2)
    total = 1.0
    for j in range(1, n_segments):
        offset = j * step
        if offset >= segment:
            break
        rho = np.sum(taper[: segment - offset] * taper[offset:]) / energy
        total += 2.0 * (1.0 - j / n_segments) * rho**2
    return n_segments / total


def welch(
    x,
    y,
    dt_s: float,
    segment_s: float = 2.0,
    overlap: float = 0.5,
    window: str = "hann",
    confidence: float = 0.95,
) -> CrossSpectrum:
    """H1 estimate A = P_yx / P_xx from Welch-averaged spectra (scipy.signal) with error bounds.

    Densities from ``scipy.signal.welch`` / ``csd`` (one-sided per Hz, constant detrend per
    segment). The Bendat–Piersol random errors use the effective number of averages n_eff
    of :func:`welch_dof` (Welch 1967 overlap correction): R(f) is Goodman's region with n = n_eff
    (the real-valued form at Nyquist; none at f = 0, which the per-segment mean removal biases),
    ``gain_rel_se`` = sqrt((1 − γ²)/(2 n_eff γ²)).

    Parameters
    ----------
    x : array_like
        Input record, 1-D [x unit].
    y : array_like
        Output record, same length [y unit].
    dt_s : float
        Sampling interval [s].
    segment_s : float, optional
        Segment length; rounded to whole samples. Choose 2hΔt to share Akaike's grid [s].
    overlap : float, optional
        Fractional overlap of consecutive segments, 0 ≤ overlap < 1 [-].
    window : str, optional
        Data taper name for ``scipy.signal.get_window``.
    confidence : float, optional
        Confidence level δ of R(f) and of the coherency threshold [-].

    Returns
    -------
    CrossSpectrum
        One-sided spectra at the segment's Fourier frequencies.
    """
    x_data, y_data = _paired_records(x, y)
    dt_s = _positive_float(dt_s, "dt_s")
    segment_s = _positive_float(segment_s, "segment_s")
    overlap = _finite_float(overlap, "overlap")
    if not 0.0 <= overlap < 1.0:
        raise ValueError(f"overlap must be in [0, 1), got {overlap}")
    confidence = _probability(confidence, "confidence")
    if not isinstance(window, str):
        raise ValueError(f"window must be a scipy.signal window name, got {window!r}")
    try:
        scipy.signal.get_window(window, 8)
    except (ValueError, TypeError) as error:
        raise ValueError(f"window must be a scipy.signal window name, got {window!r}") from error
    segment = int(round(segment_s / dt_s))
    if not 4 <= segment <= x_data.size:
        raise ValueError(
            f"segment_s must give 4 … {x_data.size} samples at dt_s = {dt_s}, got {segment_s}"
        )
    overlap_samples = int(round(overlap * segment))
    if overlap_samples >= segment:
        overlap_samples = segment - 1
    fs_hz = 1.0 / dt_s
    options = dict(
        fs=fs_hz, window=window, nperseg=segment, noverlap=overlap_samples, detrend="constant"
    )
    f_hz, p_xx = scipy.signal.welch(x_data, **options)
    _, p_yy = scipy.signal.welch(y_data, **options)
    _, p_yx = scipy.signal.csd(x_data, y_data, **options)  # conj(X)·Y: our P_yx
    step = segment - overlap_samples
    n_segments = (x_data.size - segment) // step + 1
    n_eff = welch_dof(x_data.size, segment, overlap_samples, window)
    n_dof = np.full(f_hz.size, n_eff)
    nyquist_included = segment % 2 == 0
    _, gain, phase, coherency, threshold, rel_error, gain_se = _response(
        p_xx, p_yy, p_yx, n_dof, confidence, real_edges=False
    )
    # The per-segment mean removal biases the f = 0 bin: no error bound there. The Nyquist bin
    # (even segments) is real-valued: Goodman's real form.
    rel_error[0] = np.nan
    if nyquist_included:
        edge_threshold, edge_error = goodman(coherency[[0, -1]], n_dof[[0, -1]], confidence, True)
        threshold[-1] = edge_threshold[1]
        rel_error[-1] = edge_error[1]
    warnings: list[str] = []
    if n_eff < 5:
        warnings.append(f"few effective averages (n_eff = {n_eff:.2f}): bounds are wide")
    undefined = int(np.count_nonzero(~np.isfinite(rel_error[1:])))
    if undefined:
        warnings.append(
            f"R undefined (coherency at or below the null threshold, or ≥ 1) at {undefined} of "
            f"{rel_error.size} frequencies"
        )
    band = (float(f_hz[1]), float(f_hz[-2])) if f_hz.size > 2 else (0.0, float(f_hz[-1]))
    mask = (f_hz >= band[0]) & (f_hz <= band[1])
    ranges = [_dynamic_range(p_xx, (0, 0, mask)), _dynamic_range(p_yy, (0, 0, mask))]
    used_range = max(ranges)
    with np.errstate(invalid="ignore", divide="ignore"):
        io_ratio = np.sqrt(np.where(p_xx > 0, p_yy / p_xx, np.nan))
    empty = np.zeros(0)
    # averaged periodograms are positive semidefinite: only a channel without power fails
    failed = _inadmissible(p_xx, p_yy, p_yx)
    reasons = tuple(f"no power ({text}): no estimate" if text else "" for text in failed)
    plan = tuple(
        Prewhitening(name, "none", (1.0,), "Welch: no prewhitening", value, value)
        for name, value in zip(("x", "y"), ranges, strict=True)
    )
    missing = np.full(f_hz.size, np.nan)
    return CrossSpectrum(
        f_hz=_readonly(f_hz),
        p_xx=_readonly(p_xx),
        p_yy=_readonly(p_yy),
        p_yx=_readonly(p_yx),
        gain=_readonly(gain),
        phase_rad=_readonly(phase),
        coherency=_readonly(coherency),
        coherency_threshold=_readonly(threshold),
        rel_error=_readonly(rel_error),
        rel_error_total=_readonly(missing),
        rel_bias=_readonly(missing),
        gain_rel_se=_readonly(gain_se),
        io_ratio=_readonly(io_ratio),
        n_dof=_readonly(n_dof),
        valid=_readonly(np.array([not r for r in reasons])),
        invalid_reason=reasons,
        method="welch",
        dt_s=dt_s,
        n_samples=int(x_data.size),
        confidence=confidence,
        window=window,
        lags=None,
        shift=0,
        shift_s=0.0,
        extra_lags=0,
        pad_factor=1,
        prewhitened=False,
        prewhitening=plan,
        dynamic_range=float(used_range),
        band_hz=band,
        segment_s=float(segment * dt_s),
        overlap=float(overlap_samples / segment),
        n_segments=int(n_segments),
        correlation_lags=_readonly(empty),
        c_yx=_readonly(empty),
        c_xx=_readonly(empty),
        c_yy=_readonly(empty),
        warnings=tuple(warnings),
    )


# --------------------------------------------------------------------------------------------
# argument checking
# --------------------------------------------------------------------------------------------


def _readonly(values):
    array = np.array(values, copy=True)
    array.setflags(write=False)
    return array


def _paired_records(x, y):
    x_data = np.asarray(x, dtype=float)
    y_data = np.asarray(y, dtype=float)
    if x_data.ndim != 1:
        raise ValueError(f"x must be a 1-D array, got shape {x_data.shape}")
    if y_data.shape != x_data.shape:
        raise ValueError(f"y must have the shape of x {x_data.shape}, got {y_data.shape}")
    if x_data.size < 16:
        raise ValueError(f"x must have at least 16 samples, got {x_data.size}")
    if not (np.all(np.isfinite(x_data)) and np.all(np.isfinite(y_data))):
        raise ValueError("x and y must be finite (no NaN or inf)")
    return x_data, y_data


def _finite_float(value, name):
    try:
        number = float(value)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be a finite number, got {value!r}") from error
    if not math.isfinite(number):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return number


def _positive_float(value, name):
    number = _finite_float(value, name)
    if number <= 0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    return number


def _probability(value, name):
    number = _finite_float(value, name)
    if not 0.0 < number < 1.0:
        raise ValueError(f"{name} must be in (0, 1), got {value!r}")
    return number


def _int_at_least(value, name, minimum):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer ≥ {minimum}, got {value!r}")
    if value < minimum:
        raise ValueError(f"{name} must be an integer ≥ {minimum}, got {value!r}")
    return int(value)


def _window_coefficients(window):
    if not isinstance(window, str) or window not in WINDOWS:
        raise ValueError(f"window must be one of {sorted(WINDOWS)}, got {window!r}")
    return WINDOWS[window]


def _band_pair(band, nyquist, name):
    try:
        lo, hi = (float(band[0]), float(band[1]))
        if len(band) != 2:
            raise ValueError
    except (TypeError, ValueError, IndexError) as error:
        raise ValueError(
            f"{name} must be a pair (lo, hi) with 0 ≤ lo < hi, got {band!r}"
        ) from error
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi):
        raise ValueError(f"{name} must be a pair (lo, hi) with 0 ≤ lo < hi, got {band!r}")
    if lo >= nyquist:
        raise ValueError(
            f"{name} must start below the Nyquist frequency {nyquist:g} Hz, got {band!r}"
        )
    return lo, hi
