"""(d) The random-signal method: correlations, impulse response, frequency response, model fit.

TR-238's preferred method: a binary random signal on the throttle, correlation functions and
spectra by Akaike's estimator (:func:`pipeline.analysis.spectral.akaike`) with the report's
window {0.64, 0.24, −0.06} and Table 7's constants, the impulse response from the Wiener–Hopf
equation, and a model fitted to the frequency response. The model's response is passed through
the *same* estimator (same record, lag window and padding), so that smoothing and leakage bias
both sides of the fit equally.

Where the estimate means something (:attr:`RandomSignalResult.valid`): the input has power
there (within 10 dB of its low-frequency level) and the coherency is meaningful — above its
δ-level threshold and not above 1 by more than TR-238's window can make it for an exact linear
system (its negative weight lets smoothed spectra give γ̂² a few per cent above 1; far above 1
the output's spectrum is leakage from lower frequencies). :attr:`RandomSignalResult.measured_band_hz`
is the contiguous band from the lowest frequency up to where that stops holding.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd
import scipy.fft
import scipy.linalg

from pipeline.analysis import spectral
from pipeline.analysis.identify import _checks
from pipeline.analysis.identify.discrete import simulate
from pipeline.analysis.identify.fit import (
    ModelFit,
    _advance_span,
    _fit_complex,
    _Parametrisation,
    select_structure,
)
from pipeline.analysis.identify.model import _model_label

__all__ = ["TR238_TABLE7", "RandomSignalResult", "random_signal_analysis"]

#: TR-238 Table 7: random-signal constants per output group (sampling Δ [s], samples n,
#: correlation lags m, frequency points k as a multiple of m).
TR238_TABLE7 = {
    "slow": {"sample_interval_s": 0.0395, "samples": 2048, "lags": 256, "points_per_lag": 5},
    "fast": {"sample_interval_s": 0.0159, "samples": 2048, "lags": 256, "points_per_lag": 12},
}

#: γ̂² may exceed 1 by this much before it counts as leakage (TR-238's window has a −0.06 weight).
_COHERENCY_ROUNDING = 0.1
#: The input has power where its spectrum is within 10 dB of its low-frequency level.
_INPUT_POWER_FLOOR = 0.1
#: Consecutive invalid frequencies that end the measured band (single outliers do not).
_BAND_BREAK = 3


class _LagWindowCross:
    """The Akaike estimator's smoothed cross spectrum P̂_yx for any output y of a fixed input.

    The lag window, lag-±h convention and zero padding are
    :func:`pipeline.analysis.spectral.akaike`'s own (no shift); the input's transform is kept,
    so each model output costs one FFT.
    """

    def __init__(self, x: np.ndarray, dt_s: float, lags: int, pad_factor: int):
        self.n = x.size
        self.lags = lags
        self.pad = pad_factor
        self.dt_s = dt_s
        self.n_fft = scipy.fft.next_fast_len(self.n + lags + 1, real=True)
        self.x_conj = np.conj(scipy.fft.rfft(x - x.mean(), self.n_fft))
        self.weights = spectral.lag_window("TR238", lags)

    def cross(self, y: np.ndarray) -> np.ndarray:
        h = self.lags
        spectrum_y = scipy.fft.rfft(y - y.mean(), self.n_fft)
        sums = scipy.fft.irfft(spectrum_y * self.x_conj, self.n_fft) / self.n
        c_yx = np.concatenate((sums[self.n_fft - h :], sums[: h + 1]))  # lags −h … h
        return spectral._cross_spectrum(c_yx, h, 0, h, self.pad, self.weights, self.dt_s)


def _validity(spectrum: spectral.CrossSpectrum) -> tuple[np.ndarray, np.ndarray]:
    """Per frequency: whether the estimate is meaningful, and why not."""
    f_hz = spectrum.f_hz
    positive = f_hz > 0
    low = positive & (f_hz <= 0.25 * f_hz.max())
    reference = float(np.median(spectrum.p_xx[low if np.any(low) else positive]))
    coherency = spectrum.coherency
    reason = np.full(f_hz.size, "", dtype=object)
    finite = np.isfinite(coherency)
    reason[~positive] = "zero frequency"
    reason[positive & ~finite] = "coherency undefined (negative smoothed spectrum)"
    incoherent = positive & finite & (coherency <= spectrum.coherency_threshold)
    reason[incoherent] = "incoherent"
    leakage = positive & finite & (coherency > 1.0 + _COHERENCY_ROUNDING)
    reason[leakage] = "coherency above 1 (window leakage)"
    reason[positive & (spectrum.p_xx < _INPUT_POWER_FLOOR * reference)] = "no input power"
    return reason == "", reason


def _measured_band(f_hz: np.ndarray, valid: np.ndarray) -> tuple[float, float] | None:
    """From the first valid frequency up to before the first run of invalid ones."""
    index = np.flatnonzero(valid)
    if index.size == 0:
        return None
    start = last = int(index[0])
    misses = 0
    for i in range(start + 1, f_hz.size):
        if valid[i]:
            last, misses = i, 0
        else:
            misses += 1
            if misses >= _BAND_BREAK:
                break
    return float(f_hz[start]), float(f_hz[last])


@dataclass(frozen=True)
class RandomSignalResult:
    """Correlations, impulse response and frequency response from a random-signal test.

    Attributes
    ----------
    spectrum : spectral.CrossSpectrum
        Akaike estimate (TR-238 window and constants): gain, phase, coherency, R(f).
    lag_s : numpy.ndarray
        Lags 0 … m−1 of the impulse response [s].
    impulse_response : numpy.ndarray
        h(τ) per unit input and second from the Wiener–Hopf equation
        C_yx(l) = Σ_j h_j C_xx(l − j) [output unit per input unit per s].
    dead_time_impulse_s : float
        Lag before the impulse response first exceeds 10 % of its peak, less one sample (the
        sampled response of an undelayed lag starts one sample late) [s].
    fit : ModelFit or None
        Model fitted to the frequency response (None if not requested, or if fewer than three
        frequencies in the band are coherent: the output does not follow the input).
    fit_band_hz : tuple of float
        Frequencies used by the fit [Hz].
    valid : numpy.ndarray
        Per frequency of ``spectrum``: the estimate is meaningful (input power, coherency
        above its threshold and not above 1 beyond the window's rounding) [-].
    validity : numpy.ndarray
        Per frequency, why not ("" where valid).
    measured_band_hz : tuple of float or None
        The contiguous band of valid estimates from the lowest frequency [Hz]; None if none.
    """

    spectrum: spectral.CrossSpectrum
    lag_s: np.ndarray
    impulse_response: np.ndarray
    dead_time_impulse_s: float
    fit: ModelFit | None
    fit_band_hz: tuple[float, float]
    valid: np.ndarray
    validity: np.ndarray
    measured_band_hz: tuple[float, float] | None

    @property
    def in_band(self) -> np.ndarray:
        """Per frequency: inside :attr:`measured_band_hz` [-]."""
        f_hz = self.spectrum.f_hz
        if self.measured_band_hz is None:
            return np.zeros(f_hz.size, dtype=bool)
        lo, hi = self.measured_band_hz
        return (f_hz >= lo) & (f_hz <= hi)

    def to_pandas(self) -> pd.DataFrame:
        """The spectrum's table (one row per frequency) with ``valid``, ``validity``, ``in_band``."""
        table = self.spectrum.to_pandas()
        table["valid"] = self.valid
        table["validity"] = self.validity.astype(str)
        table["in_band"] = self.in_band
        return table

    def to_control(self, pade_order: int | None = None, name: str | None = None):
        """The fitted model as a python-control ``TransferFunction``.

        Parameters
        ----------
        pade_order : int, optional
            Include the dead time as a Padé approximant of this order; None: attribute
            ``delay_s``.
        name : str, optional
            System name.
        """
        if self.fit is None:
            raise ValueError("no model was fitted to this random-signal test")
        return self.fit.to_control(pade_order=pade_order, name=name)

    def impulse_table(self) -> pd.DataFrame:
        """Impulse response, one row per lag."""
        return pd.DataFrame({"lag_s": self.lag_s, "impulse_response": self.impulse_response})

    def draw(
        self,
        ax_gain,
        ax_phase,
        color="C0",
        label: str | None = None,
        remove_hold=True,
        correction=None,
    ):
        """Draw the estimate on Bode axes: solid in the measured band, faint gain outside.

        The phase is unwrapped within the measured band and drawn only there.

        Parameters
        ----------
        ax_gain, ax_phase : matplotlib.axes.Axes
            Gain (log-log) and phase (semilog, degrees) axes.
        color : str, optional
            Line colour.
        label : str, optional
            Legend label of the solid gain line.
        remove_hold : bool, optional
            Add π f Δ to the phase: the sampled record's zero-order hold delays by Δ/2, which a
            continuous curve does not have.
        correction : array_like, optional
            Complex factor per frequency of ``spectrum`` applied before drawing (e.g. an
            instrument's lag divided out: 1 + j2πfT) [-].
        """
        f_hz, gain = self.spectrum.f_hz, self.spectrum.gain
        phase_all = self.spectrum.phase_rad
        if correction is not None:
            correction = np.asarray(correction, dtype=complex)
            gain = gain * np.abs(correction)
            phase_all = phase_all + np.angle(correction)
        positive = f_hz > 0
        ax_gain.loglog(f_hz[positive], gain[positive], color=color, alpha=0.2, lw=0.6)
        band = self.in_band & positive
        if not np.any(band):
            return
        ax_gain.loglog(f_hz[band], gain[band], color=color, lw=1.2, label=label)
        phase = phase_all[band]
        if remove_hold:
            phase = phase + np.pi * f_hz[band] * self.spectrum.dt_s
        ax_phase.semilogx(f_hz[band], np.degrees(np.unwrap(phase)), color=color, lw=1.2)

    def plot(self, gain_unit: str = "-"):
        """Impulse response, gain and phase with the fitted model.

        Parameters
        ----------
        gain_unit : str, optional
            Unit of the gain, e.g. ``"rpm/throttle"``.
        """
        from matplotlib.figure import Figure

        figure = Figure(figsize=(8.0, 8.0), layout="constrained")
        ax_h, ax_gain, ax_phase = figure.subplots(3, 1)
        ax_h.plot(self.lag_s, self.impulse_response, color="C0")
        ax_h.set_xlabel("lag [s]")
        ax_h.set_ylabel(f"h(τ) [{gain_unit}/s]")
        self.draw(ax_gain, ax_phase, "C1", "Akaike, TR238 window (measured band)", False)
        if self.fit is not None and self.measured_band_hz is not None:
            f_hz = self.spectrum.f_hz[self.in_band & (self.spectrum.f_hz > 0)]
            curve = self.fit.model.frequency_response(f_hz, self.spectrum.dt_s)
            ax_gain.loglog(f_hz, np.abs(curve), "k--", label=_model_label(self.fit.model))
            ax_phase.semilogx(f_hz, np.degrees(np.unwrap(np.angle(curve))), "k--")
        ax_gain.set_ylabel(f"gain [{gain_unit}]")
        ax_phase.set_ylabel("phase [deg]")
        ax_phase.set_xlabel("f [Hz]")
        ax_gain.legend(fontsize="small")
        for ax in (ax_h, ax_gain, ax_phase):
            ax.grid(True, which="both", alpha=0.3)
        return figure


def random_signal_analysis(
    u,
    y,
    dt_s: float,
    lags: int = 256,
    pad_factor: int = 3,
    structure: str | tuple[str, str] | None = "lag",
    hold: str = "zoh",
    confidence: float = 0.95,
    max_dead_time_s: float | None = None,
    fit_band_hz: tuple[float, float] | None = None,
    fixed: Mapping[str, float] | None = None,
    advance_search_s: float | None = None,
) -> RandomSignalResult:
    """TR-238's random-signal method: correlations, impulse response, FRF, model fit.

    The frequency response is Akaike's estimate (:func:`pipeline.analysis.spectral.akaike`)
    with TR-238's window {0.64, 0.24, −0.06}, no lag shift and no prewhitening, zero-padded by
    ``pad_factor`` (Table 7: k = 5m → 3, k = 12m → 6, rounded up). The model is fitted to it as
    the exact discrete-time response of the sampled input (``hold``), weighted by the inverse
    of the gain's relative standard error.

    Parameters
    ----------
    u, y : array_like
        Input (a random binary signal) and output records [input unit], [output unit].
    dt_s : float
        Sampling interval Δ [s].
    lags : int, optional
        Correlation lags m [-].
    pad_factor : int, optional
        Zero padding of the spectra [-].
    structure : str or (str, str) or None, optional
        Structure to fit, a (simple, rich) pair to choose between, or None for no fit.
    hold : {"zoh", "foh"}, optional
        Input reconstruction assumed by the fitted discrete-time response.
    confidence : float, optional
        Confidence level of the spectral estimate [-].
    max_dead_time_s : float, optional
        Dead-time bound [s]; default 10 samples.
    fit_band_hz : (float, float), optional
        Frequency band of the fit [Hz]; default from the first non-zero frequency to where the
        gain is 40 dB below its low-frequency value, at most 0.4/Δ.
    fixed : Mapping[str, float], optional
        Parameters held at given values (as in
        :func:`pipeline.analysis.identify.fit.fit_time_response`).
    advance_search_s : float, optional
        When the fitted dead time is 0: how far ahead of the input the output is looked for
        (:attr:`ModelFit.advance_s`; at most one sample) [s]. Default one sample; 0: no look.

    Returns
    -------
    RandomSignalResult
    """
    u, y = _checks.record(u, "u"), _checks.record(y, "y")
    dt_s = _checks.positive(dt_s, "dt_s")
    hold = _checks.hold(hold)
    spectrum = spectral.akaike(
        u,
        y,
        dt_s,
        lags=lags,
        window="TR238",
        shift=0,
        confidence=confidence,
        pad_factor=pad_factor,
        prewhiten=False,
    )
    lag0 = int(np.flatnonzero(spectrum.correlation_lags == 0)[0])
    m = int(lags)
    c_yx = spectrum.c_yx[lag0 : lag0 + m]
    impulse = scipy.linalg.solve_toeplitz(spectrum.c_xx[:m], c_yx) / dt_s
    peak = np.max(np.abs(impulse))
    first = int(np.argmax(np.abs(impulse) > 0.1 * peak)) if peak > 0 else 0
    dead_impulse = max(first - 1, 0) * dt_s
    f_hz = spectrum.f_hz
    if fit_band_hz is not None:
        lo, hi = fit_band_hz
    else:
        # TR-238's band: down 40 dB from the low-frequency gain (0.01 … 12.8 Hz for T_E ≈ 1 s),
        # and below 0.4/Δ
        lo, hi = f_hz[1], 0.4 / dt_s
        below = np.flatnonzero((f_hz > lo) & (spectrum.gain < 0.01 * spectrum.gain[1]))
        if below.size:
            hi = min(hi, float(f_hz[below[0]]))
    coherent = np.isfinite(spectrum.coherency) & (spectrum.coherency > spectrum.coherency_threshold)
    use = (f_hz >= lo) & (f_hz <= hi) & (f_hz > 0) & coherent & (spectrum.gain > 0)
    fit = None
    if structure is not None and np.count_nonzero(use) >= 3:
        estimator = _LagWindowCross(u, dt_s, m, int(pad_factor))
        measured = estimator.cross(y)[use]
        # the output one sample later, for the advance check (a held input: zero-order hold)
        delayed = estimator.cross(np.concatenate(([y[0]], y[:-1])))[use]
        search = _advance_span(advance_search_s, dt_s, hold)
        # relative standard error of the gain; capped so that noise-free records weigh evenly
        rel_se = np.maximum(np.nan_to_num(spectrum.gain_rel_se[use], nan=1.0), 1e-3)
        # equal weight per octave, as on TR-238's logarithmic Bode plots (the estimate's
        # frequencies are evenly spaced, so most of them lie in the top octave)
        rel_se = rel_se * np.sqrt(f_hz[use] / f_hz[use].min())
        max_dead = (
            10 * dt_s
            if max_dead_time_s is None
            else _checks.non_negative(max_dead_time_s, "max_dead_time_s")
        )

        # neighbouring points of the padded, smoothed estimate are correlated: one independent
        # estimate per equivalent bandwidth n/(NΔ) (P̂ ~ P χ²_2n / 2n)
        spacing_hz = float(f_hz[1] - f_hz[0])
        bandwidth_hz = spectrum.n_dof_interior / (u.size * dt_s)
        points_per_independent = max(1.0, bandwidth_hz / spacing_hz)

        def fit_one(name):
            param = _Parametrisation(name, (0.0, max_dead), fixed or {})
            feedthrough = param.has_lead and not param.has_second
            return _fit_complex(
                param,
                lambda model: estimator.cross(simulate(model, u, dt_s, hold))[use],
                measured,
                1.0 / rel_se,
                float(f_hz[use].min()),
                float(f_hz[use].max()),
                snap_dead_s=dt_s if (hold == "zoh" and feedthrough) else None,
                advance=(delayed, dt_s, search),
                points_per_independent=points_per_independent,
                robust=True,  # the weights are not inverse standard errors (per octave)
            )

        if isinstance(structure, str):
            fit = fit_one(structure)
        else:
            fit = select_structure(
                {c: fit_one(c) for c in structure}, *structure, resolution_s=0.5 * dt_s
            )
    valid, validity = _validity(spectrum)
    return RandomSignalResult(
        spectrum=spectrum,
        lag_s=np.arange(m) * dt_s,
        impulse_response=impulse,
        dead_time_impulse_s=float(dead_impulse),
        fit=fit,
        fit_band_hz=(float(lo), float(hi)),
        valid=valid,
        validity=validity,
        measured_band_hz=_measured_band(f_hz, valid),
    )
