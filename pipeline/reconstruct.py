"""Gust reconstruction from the tape channels (TR-89 eq. 1), an improved variant, error budget.

TR-89 removed the airplane's motion from the vane angle with an analog computer,

    w_g(t) = u_T · {α(t) − ∫θ̇ dt} + l·θ̇(t) − ∫a dt,     a = −accel_up (positive down),

and high-passed the result (its Fig. 3) before A-D conversion, which removes the integrators'
unknown starting values and their drift. :func:`reconstruct_eq1` does exactly that on the sampled
tape channels; :func:`reconstruct_full` keeps the exact flow-angle geometry, removes gravity from
the accelerometer, undoes the known sensor dynamics, and handles drift with a zero-phase
(complementary) filter, so a user can see what eq. (1) costs. :func:`error_budget` compares either
against the true gust at the vane and splits the error by instrument effect.

The trim offset: α is the vane angle to the body axis, so in level trim α = α_trim = θ_trim and
U·(α − θ) = U·(α − α_trim − ∫θ̇ dt) with θ = θ_trim + ∫θ̇ dt. Only ∫θ̇ is available, so α_trim is
taken as the record mean of the vane angle (corrected for upwash) unless given; any constant left
over (the unknown θ at t = 0, the unknown climb rate at t = 0) is what the high-pass or the mean
removal takes out.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
from scipy import fft, integrate, interpolate, signal

if TYPE_CHECKING:
    from matplotlib.figure import Figure

# the private helpers let the error budget interpolate the truth once for its ~30 measurements
from pipeline.instruments import (
    IDEAL,
    STANDARD_GRAVITY_MPS2,
    TR89,
    HighpassSpec,
    InstrumentSpec,
    _measure_prepared,
    _prepare_truth,
    _truth_rate_hz,
    analog_response,
)

#: TR-89's drift filter (causal analog high-pass, Fig. 3 stand-in), used by :func:`reconstruct_eq1`.
TR89_HIGHPASS = TR89.highpass
#: The same filter run forward and backward, used by :func:`reconstruct_full`.
ZERO_PHASE_HIGHPASS = dataclasses.replace(TR89.highpass, zero_phase=True)
#: Vane arm of TR-89 eq. (1) [m].
VANE_ARM_M = 4.46

_MEASURED = ("t_s", "alpha_vane_rad", "q_radps", "accel_up_mps2")
_METHODS = ("eq1", "full")
#: Linear-distortion handling: ``none`` (the channels as recorded), ``invert_linear`` (each
#: channel divided by its known sensor dynamics, the low-pass phase and channel delays removed
#: before the reconstruction), ``auto`` (``none`` for eq1, ``invert_linear`` for full).
CORRECTIONS = ("auto", "none", "invert_linear")
_REFERENCES = ("bandlimited", "sampled", "recorder")
#: Largest gain of a sensor-dynamics inverse (soft cap, see ``_equaliser``).
MAX_COMPENSATION_GAIN = 2.0


def vane_to_wing_delay_s(distance_m: float, tas_mps: float) -> float:
    """Time by which the vane meets a frozen gust before the wing's aerodynamic centre.

    TR-89 corrects the cross-spectral phase by this delay, l'/(u_T/f) in radians/2π, with
    l' the vane-to-AC distance (≠ l of eq. 1).

    Parameters
    ----------
    distance_m : float
        Distance from the wing AC forward to the vane, l' [m].
    tas_mps : float
        True airspeed u_T [m/s].

    Returns
    -------
    float
        Delay l'/u_T [s]; the phase correction at frequency f is 2π·f·delay [rad].
    """
    if not (np.isfinite(distance_m) and abs(distance_m) <= 100.0):
        raise ValueError(f"distance_m must be finite with |distance_m| <= 100, got {distance_m!r}")
    if not (np.isfinite(tas_mps) and tas_mps > 0.0):
        raise ValueError(f"tas_mps must be > 0, got {tas_mps!r}")
    return float(distance_m) / float(tas_mps)


def apply_highpass(values, highpass: HighpassSpec | None, sample_rate_hz: float) -> np.ndarray:
    """Drift handling of a record: the TR-89 high-pass, its zero-phase variant, or mean removal.

    Use the same call on the recorded acceleration as on the gust so the two stay comparable in
    the analysis (TR-89 passed both through its Fig. 3 filter).

    Parameters
    ----------
    values : array_like
        Uniformly sampled record [any unit].
    highpass : HighpassSpec or None
        Causal: started in steady state on the first sample (a constant gives zero output), as the
        analog filter that was running before the record. Zero-phase: the linear trend is removed,
        then the filter runs forward and backward (odd extension at the ends). None: the record
        mean is removed.
    sample_rate_hz : float
        Sample rate [Hz].

    Returns
    -------
    numpy.ndarray
        Filtered record [same unit].
    """
    values = np.asarray(values, dtype=float)
    if values.ndim != 1 or len(values) < 4:
        raise ValueError("values must be a 1-D record of at least 4 samples")
    if not (np.isfinite(sample_rate_hz) and sample_rate_hz > 0.0):
        raise ValueError(f"sample_rate_hz must be > 0, got {sample_rate_hz!r}")
    if highpass is None:
        return values - values.mean()
    if not isinstance(highpass, HighpassSpec):
        raise ValueError("highpass must be a HighpassSpec or None")
    sos = highpass.sos(sample_rate_hz)
    if highpass.zero_phase:
        detrended = signal.detrend(values, type="linear")
        pad = min(len(values) - 1, int(3.0 * sample_rate_hz / highpass.corner_hz))
        return signal.sosfiltfilt(sos, detrended, padtype="odd", padlen=pad)
    filtered, _ = signal.sosfilt(sos, values, zi=signal.sosfilt_zi(sos) * values[0])
    return filtered


def _channels(measured):
    if not isinstance(measured, pd.DataFrame):
        raise ValueError("measured must be a pandas DataFrame")
    missing = [c for c in _MEASURED if c not in measured.columns]
    if missing:
        raise ValueError(f"measured lacks column(s) {missing}")
    t_s = measured["t_s"].to_numpy(dtype=float)
    rate_hz = _truth_rate_hz(t_s, "measured['t_s']")
    arrays = [measured[c].to_numpy(dtype=float) for c in _MEASURED[1:]]
    if not all(np.all(np.isfinite(a)) for a in arrays):
        raise ValueError("measured holds non-finite values")
    return rate_hz, *arrays


def _check_common(tas_mps, lever_arm_m, upwash_factor):
    if not (np.isfinite(tas_mps) and 10.0 <= tas_mps <= 400.0):
        raise ValueError(f"tas_mps must be in [10, 400], got {tas_mps!r}")
    if not (np.isfinite(lever_arm_m) and abs(lever_arm_m) <= 20.0):
        raise ValueError(
            f"lever_arm_m must be finite with |lever_arm_m| <= 20, got {lever_arm_m!r}"
        )
    if not (np.isfinite(upwash_factor) and -0.5 <= upwash_factor <= 1.0):
        raise ValueError(f"upwash_factor must be in [-0.5, 1], got {upwash_factor!r}")


def _check_angle(name, value):
    if value is not None and not (np.isfinite(value) and abs(value) < 0.5):
        raise ValueError(f"{name} must be None or a finite angle with |{name}| < 0.5 rad")


def reconstruct_eq1(
    measured: pd.DataFrame,
    tas_mps: float,
    lever_arm_m: float = VANE_ARM_M,
    upwash_factor: float = TR89.vane_upwash_factor,
    highpass: HighpassSpec | None = TR89_HIGHPASS,
    *,
    alpha_trim_rad: float | None = None,
    compensate: InstrumentSpec | None = None,
) -> np.ndarray:
    """Vertical gust at the vane by TR-89 eq. (1), with TR-89's drift handling.

    w = U·(α/(1+ε) − α_trim − ∫q dt) + l·q + ∫accel_up dt, integrals by the trapezoidal rule from
    zero at the first sample, then :func:`apply_highpass`. Small angles, θ̇ ≈ q, the accelerometer
    taken as the earth-vertical kinematic acceleration: exactly the analog computer's equation.

    Parameters
    ----------
    measured : pandas.DataFrame
        Tape channels from :func:`pipeline.instruments.measure` (``t_s`` [s],
        ``alpha_vane_rad`` [rad], ``q_radps`` [rad/s], ``accel_up_mps2`` [m/s²]).
    tas_mps : float
        True airspeed u_T, constant (the trim value or the record mean) [m/s].
    lever_arm_m : float
        Vane ahead of the CG, l [m].
    upwash_factor : float
        Calibrated upwash ε; the vane angle is divided by (1 + ε). Pass the spec's
        ``vane_upwash_factor`` (0 for the ideal preset) [-].
    highpass : HighpassSpec or None
        Drift filter applied to the reconstructed gust (the spec's ``highpass``); None removes the
        mean only.
    alpha_trim_rad : float or None
        Trim angle of attack at the vane (upwash removed); None: the record mean [rad].
    compensate : InstrumentSpec or None
        Calibration whose known linear distortion (sensor dynamics, low-pass phase, channel
        delays) is removed from the channels first (:func:`equalise_channels`); None: none.

    Returns
    -------
    numpy.ndarray
        Reconstructed vertical gust at the vane, positive up, one value per row [m/s].
    """
    if compensate is not None and not isinstance(compensate, InstrumentSpec):
        raise ValueError("compensate must be an InstrumentSpec or None")
    if compensate is not None:
        measured = equalise_channels(measured, compensate)
    rate_hz, alpha_vane, q, accel_up = _channels(measured)
    _check_common(tas_mps, lever_arm_m, upwash_factor)
    _check_angle("alpha_trim_rad", alpha_trim_rad)
    alpha = alpha_vane / (1.0 + upwash_factor)
    alpha_trim = float(np.mean(alpha)) if alpha_trim_rad is None else alpha_trim_rad
    dt_s = 1.0 / rate_hz
    pitch_change = integrate.cumulative_trapezoid(q, dx=dt_s, initial=0.0)
    climb_rate = integrate.cumulative_trapezoid(accel_up, dx=dt_s, initial=0.0)  # −∫a dt
    gust = tas_mps * (alpha - alpha_trim - pitch_change) + lever_arm_m * q + climb_rate
    return apply_highpass(gust, highpass, rate_hz)


def _equaliser(spec: InstrumentSpec, channel: str, frequency_hz, rate_hz: float, max_gain: float):
    # inverse of the channel's own sensor dynamics, the low-pass's phase only, and the known
    # channel delay: what an offline analyst with the calibration would undo. The gain correction
    # 1/|H| is soft-limited to max_gain by a smooth p-norm minimum (p = 16: within 0.2 % where
    # 1/|H| < 0.8·max_gain, 1e-6 at |H| = 1), so the equaliser has no corner in frequency and a short response.
    sensor_zpk, delay_s = {
        "alpha": (spec.vane_zpk(), spec.alpha_delay_s),
        "q": (spec.gyro_zpk(), spec.q_delay_s),
        "accel": (spec.accel_zpk(), spec.accel_delay_s),
    }[channel]
    sensor = analog_response(sensor_zpk, frequency_hz)
    gain = (np.abs(sensor) ** 16 + max_gain**-16.0) ** (-1.0 / 16.0)
    lowpass_phase = np.angle(analog_response(spec.lowpass_zpk(), frequency_hz))
    phase = -np.angle(sensor) - lowpass_phase + 2.0 * np.pi * frequency_hz * delay_s
    # fade the correction out between 0.8 and 1.0 × Nyquist: a real signal's spectrum must be
    # real at Nyquist, and a jump there would give the equaliser 1/t tails across the record
    nyquist_hz = rate_hz / 2.0
    fade = np.clip((nyquist_hz - frequency_hz) / (0.2 * nyquist_hz), 0.0, 1.0)
    weight = np.sin(0.5 * np.pi * fade) ** 2
    return 1.0 + weight * (gain * np.exp(1j * phase) - 1.0)


def _frequency_filter(values, rate_hz, response_of, pad_s=2.0):
    # FFT filtering of the mean-free record, odd-reflected at both ends (value and slope continue,
    # so no kink for the differentiating inverses) up to a fast length; the circular wrap-around
    # falls in the padding
    n = len(values)
    mean = float(np.mean(values))
    pad = min(n - 1, int(round(pad_s * rate_hz)))
    length = fft.next_fast_len(n + 2 * pad, real=True)
    extended = np.pad(values - mean, (pad, length - n - pad), mode="reflect", reflect_type="odd")
    frequency_hz = fft.rfftfreq(length, 1.0 / rate_hz)
    response = response_of(frequency_hz)
    filtered = fft.irfft(fft.rfft(extended) * response, length)[pad : pad + n]
    return filtered + mean * response[0].real


def equalise_channels(
    measured: pd.DataFrame, spec: InstrumentSpec, max_gain: float = MAX_COMPENSATION_GAIN
) -> pd.DataFrame:
    """The tape channels with the known linear distortion of the measurement chain removed.

    Each channel is divided by its own 2nd-order sensor response (gain softly capped at
    ``max_gain``), the anti-vibration low-pass's phase is removed (its gain kept: inverting it
    would amplify noise above the corner) and known channel delays are undone, in the frequency
    domain (odd-reflected ends; the correction fades out between 0.8 and 1 × Nyquist).

    Parameters
    ----------
    measured : pandas.DataFrame
        Tape channels from :func:`pipeline.instruments.measure`.
    spec : InstrumentSpec
        The calibration (the spec that recorded ``measured``).
    max_gain : float
        Largest gain allowed to a sensor-dynamics inverse, 1 … 100 [-].

    Returns
    -------
    pandas.DataFrame
        Copy of ``measured`` with ``alpha_vane_rad``, ``q_radps`` and ``accel_up_mps2`` equalised.
    """
    if not isinstance(spec, InstrumentSpec):
        raise ValueError("spec must be an InstrumentSpec")
    if not (np.isfinite(max_gain) and 1.0 <= max_gain <= 100.0):
        raise ValueError(f"max_gain must be in [1, 100], got {max_gain}")
    rate_hz, *channels = _channels(measured)
    out = measured.copy()
    for column, channel, values in zip(
        _MEASURED[1:], ("alpha", "q", "accel"), channels, strict=True
    ):
        out[column] = _frequency_filter(
            values,
            rate_hz,
            lambda f, ch=channel: _equaliser(spec, ch, f, rate_hz, max_gain),
        )
    return out


def reconstruct_full(
    measured: pd.DataFrame,
    tas_mps: float,
    lever_arm_m: float = VANE_ARM_M,
    upwash_factor: float = TR89.vane_upwash_factor,
    highpass: HighpassSpec | None = ZERO_PHASE_HIGHPASS,
    *,
    alpha_trim_rad: float | None = None,
    theta_trim_rad: float | None = None,
    gravity_correction: bool = True,
    compensate: InstrumentSpec | None = None,
    max_compensation_gain: float = 2.0,
) -> np.ndarray:
    """Vertical gust at the vane without eq. (1)'s simplifications.

    1. Optional equalisation with the known calibration (``compensate``): each channel is divided
       by its own 2nd-order sensor response (gain softly capped at ``max_compensation_gain``), the
       anti-vibration low-pass's phase is removed (its gain kept) and known channel delays are
       undone, in the frequency domain.
    2. Attitude θ = θ_trim + ∫q dt (mean-centred), α = α_vane/(1+ε).
    3. Accelerometer: the specific-force term g·(cos θ − cos θ_trim) is removed
       (``gravity_correction``), then the body −z acceleration is projected to the vertical
       (÷ cos θ) and integrated to the inertial climb rate ḣ.
    4. Exact vane geometry (wings level, no horizontal gust):
       w = U·sin(α − θ) + ḣ + l·q·cos α / cos(α − θ).
    5. Drift: ``highpass`` (default zero-phase, after linear detrending). Zero-phase high-passing
       U(α − θ) + ḣ is the same as complementary filtering: ḣ from the integrated acceleration
       above the corner, the attitude-based U(θ − α) below it; bias ramps (accelerometer b·t,
       gyro U·ε·t) are removed exactly by the detrend.

    Parameters
    ----------
    measured : pandas.DataFrame
        Tape channels from :func:`pipeline.instruments.measure`.
    tas_mps : float
        True airspeed U [m/s].
    lever_arm_m : float
        Vane ahead of the CG [m].
    upwash_factor : float
        Calibrated upwash ε [-].
    highpass : HighpassSpec or None
        Drift filter of the result (see :func:`apply_highpass`).
    alpha_trim_rad : float or None
        Trim angle of attack (upwash removed); None: record mean of the vane angle [rad].
    theta_trim_rad : float or None
        Trim pitch attitude; None: equal to ``alpha_trim_rad`` (level flight) [rad].
    gravity_correction : bool
        Remove the gravity projection the accelerometer senses (True when it reads specific
        force, i.e. the spec's ``accel_senses_gravity``) [-].
    compensate : InstrumentSpec or None
        Calibration used for step 1; None skips it.
    max_compensation_gain : float
        Largest gain allowed to a sensor-dynamics inverse, ≥ 1 [-].

    Returns
    -------
    numpy.ndarray
        Reconstructed vertical gust at the vane, positive up [m/s].
    """
    rate_hz, alpha_vane, q, accel_up = _channels(measured)
    _check_common(tas_mps, lever_arm_m, upwash_factor)
    _check_angle("alpha_trim_rad", alpha_trim_rad)
    _check_angle("theta_trim_rad", theta_trim_rad)
    if not isinstance(gravity_correction, bool):
        raise ValueError(f"gravity_correction must be True or False, got {gravity_correction!r}")
    if compensate is not None and not isinstance(compensate, InstrumentSpec):
        raise ValueError("compensate must be an InstrumentSpec or None")
    if not (np.isfinite(max_compensation_gain) and 1.0 <= max_compensation_gain <= 100.0):
        raise ValueError(f"max_compensation_gain must be in [1, 100], got {max_compensation_gain}")
    if compensate is not None:
        _, alpha_vane, q, accel_up = _channels(
            equalise_channels(measured, compensate, max_compensation_gain)
        )
    alpha = alpha_vane / (1.0 + upwash_factor)
    alpha_trim = float(np.mean(alpha)) if alpha_trim_rad is None else alpha_trim_rad
    theta_trim = alpha_trim if theta_trim_rad is None else theta_trim_rad
    dt_s = 1.0 / rate_hz
    theta = _attitude(q, dt_s, theta_trim)
    if gravity_correction:
        accel_up = _without_gravity(accel_up, theta, theta_trim)
    climb_rate = integrate.cumulative_trapezoid(accel_up / np.cos(theta), dx=dt_s, initial=0.0)
    # vane angle relative to the trim flow: the body angle α − α_trim + θ_trim in level trim
    flow = alpha - alpha_trim + theta_trim
    gust = (
        tas_mps * np.sin(flow - theta)
        + climb_rate
        + lever_arm_m * q * np.cos(flow) / np.cos(flow - theta)
    )
    return apply_highpass(gust, highpass, rate_hz)


def _attitude(q, dt_s, theta_trim):
    """θ = θ_trim + ∫q dt, the integral mean-centred (its start is unknown)."""
    pitch_change = integrate.cumulative_trapezoid(q, dx=dt_s, initial=0.0)
    return theta_trim + pitch_change - pitch_change.mean()


def _without_gravity(accel_up, theta, theta_trim):
    """The accelerometer less the gravity term g·(cos θ − cos θ_trim) it senses."""
    return accel_up - STANDARD_GRAVITY_MPS2 * (np.cos(theta) - np.cos(theta_trim))


def _processing_highpass(spec: InstrumentSpec, method: str) -> HighpassSpec | None:
    highpass = spec.highpass
    if method == "full" and highpass is not None:
        return dataclasses.replace(highpass, zero_phase=True)
    return highpass


def resolve_correction(method: str, correction: str) -> str:
    """The linear-distortion handling ``auto`` stands for: ``none`` for eq1, ``invert_linear``
    for full.

    Parameters
    ----------
    method : {'eq1', 'full'}
        Reconstruction [-].
    correction : {'auto', 'none', 'invert_linear'}
        Requested handling (:data:`CORRECTIONS`) [-].
    """
    _check_method(method)
    if correction not in CORRECTIONS:
        raise ValueError(f"correction must be one of {CORRECTIONS}, got {correction!r}")
    if correction == "auto":
        return "invert_linear" if method == "full" else "none"
    return correction


def _reconstruct_with(measured, tas_mps, spec: InstrumentSpec, method, highpass, correction):
    calibration = spec if correction == "invert_linear" else None
    if method == "eq1":
        return reconstruct_eq1(
            measured,
            tas_mps,
            spec.vane_arm_m,
            spec.vane_upwash_factor,
            highpass,
            compensate=calibration,
        )
    return reconstruct_full(
        measured,
        tas_mps,
        spec.vane_arm_m,
        spec.vane_upwash_factor,
        highpass,
        gravity_correction=spec.accel_senses_gravity,
        compensate=calibration,
    )


def _check_method(method):
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, got {method!r}")


def reconstruct(
    measured: pd.DataFrame,
    tas_mps: float,
    spec: InstrumentSpec,
    *,
    method: str = "eq1",
    correction: str = "auto",
) -> np.ndarray:
    """Reconstruct the vane gust with every calibration and filter taken from ``spec``.

    The integrator's one call: ``method='eq1'`` is :func:`reconstruct_eq1` with the spec's arm,
    upwash and (causal) high-pass; ``'full'`` is :func:`reconstruct_full` with the zero-phase
    version of that high-pass and gravity correction when the accelerometer senses it. With
    ``correction='invert_linear'`` the channels' known linear distortion is removed first
    (:func:`equalise_channels`).

    Parameters
    ----------
    measured : pandas.DataFrame
        Tape channels from :func:`pipeline.instruments.measure`.
    tas_mps : float
        True airspeed [m/s].
    spec : InstrumentSpec
        The instrumentation that recorded ``measured``.
    method : {'eq1', 'full'}
        Reconstruction [-].
    correction : {'auto', 'none', 'invert_linear'}
        Linear-distortion handling (:func:`resolve_correction`) [-].

    Returns
    -------
    numpy.ndarray
        ``w_gust_est_mps``, one value per row of ``measured`` [m/s].
    """
    if not isinstance(spec, InstrumentSpec):
        raise ValueError("spec must be an InstrumentSpec")
    correction = resolve_correction(method, correction)
    return _reconstruct_with(
        measured, tas_mps, spec, method, _processing_highpass(spec, method), correction
    )


def analysis_acceleration(
    measured: pd.DataFrame, spec: InstrumentSpec, *, method: str = "eq1", correction: str = "auto"
) -> np.ndarray:
    """The CG acceleration for the response analysis, processed exactly as the gust is.

    The same drift filter as :func:`reconstruct` gives the gust (causal for eq1, zero-phase for
    full); with ``invert_linear`` the accelerometer's own dynamics, the low-pass phase and its
    channel delay are removed as they are from the accelerometer channel inside the
    reconstruction; for full, the gravity term g·(cos θ − cos θ_trim) the accelerometer senses
    is removed as well (θ = θ_trim + ∫q dt, as in :func:`reconstruct_full`). So gust and
    acceleration carry the same filter, and it cancels from the response A = P_yx / P_xx.

    Parameters
    ----------
    measured : pandas.DataFrame
        Tape channels from :func:`pipeline.instruments.measure`.
    spec : InstrumentSpec
        The instrumentation that recorded ``measured``.
    method : {'eq1', 'full'}
        Reconstruction the gust was made with [-].
    correction : {'auto', 'none', 'invert_linear'}
        Linear-distortion handling, as for the gust [-].

    Returns
    -------
    numpy.ndarray
        Acceleration along body −z, increment from trim, one value per row [m/s²].
    """
    if not isinstance(spec, InstrumentSpec):
        raise ValueError("spec must be an InstrumentSpec")
    correction = resolve_correction(method, correction)
    if correction == "invert_linear":
        measured = equalise_channels(measured, spec)
    rate_hz, alpha_vane, q, accel_up = _channels(measured)
    if method == "full" and spec.accel_senses_gravity:
        alpha = alpha_vane / (1.0 + spec.vane_upwash_factor)
        theta_trim = float(np.mean(alpha))
        theta = _attitude(q, 1.0 / rate_hz, theta_trim)
        accel_up = _without_gravity(accel_up, theta, theta_trim)
    return apply_highpass(accel_up, _processing_highpass(spec, method), rate_hz)


def processed_truth(
    truth: pd.DataFrame,
    spec: InstrumentSpec,
    sample_rate_hz: float,
    *,
    method: str = "eq1",
    column: str = "w_gust_vane_true_mps",
) -> np.ndarray:
    """A truth channel band-limited at the recorder's Nyquist frequency, sampled at the record
    instants and passed through the reconstruction's drift filter: like with like.

    Parameters
    ----------
    truth : pandas.DataFrame
        Flight-stage truth with ``t_s`` and ``column``.
    spec : InstrumentSpec
        The instrumentation (its high-pass; zero-phase for full) [-].
    sample_rate_hz : float
        Recorder rate [Hz].
    method : {'eq1', 'full'}
        Reconstruction whose processing is copied [-].
    column : str
        Truth column, e.g. ``w_gust_vane_true_mps`` or ``accel_up_true_mps2`` [-].

    Returns
    -------
    numpy.ndarray
        One value per recorder instant [unit of ``column``].
    """
    _check_method(method)
    sampled = _reference_signal(truth, column, sample_rate_hz, "bandlimited", None)
    return apply_highpass(sampled, _processing_highpass(spec, method), sample_rate_hz)


def reference_vane_gust(
    truth: pd.DataFrame,
    sample_rate_hz: float,
    *,
    kind: str = "bandlimited",
    spec: InstrumentSpec | None = None,
) -> np.ndarray:
    """True vertical gust at the vane at the recorder instants, for fair comparisons.

    Parameters
    ----------
    truth : pandas.DataFrame
        Flight-stage truth with ``t_s`` and ``w_gust_vane_true_mps``.
    sample_rate_hz : float
        Recorder rate; the instants are t₀ + k/rate as in :func:`pipeline.instruments.measure`
        [Hz].
    kind : {'bandlimited', 'sampled', 'recorder'}
        'sampled': the truth interpolated at the instants (it keeps whatever the truth holds above
        the recorder's Nyquist frequency, aliased). 'bandlimited': first an ideal zero-phase cut at
        the Nyquist frequency, so the reference is the gust a perfect anti-aliased recorder would
        hold. 'recorder': the truth through the spec's anti-vibration low-pass (causal, as every
        channel passes it), to isolate the errors that are not common to all channels.
    spec : InstrumentSpec or None
        Needed for 'recorder'.

    Returns
    -------
    numpy.ndarray
        Gust at the vane, positive up, one value per recorder instant [m/s].
    """
    if kind not in _REFERENCES:
        raise ValueError(f"kind must be one of {_REFERENCES}, got {kind!r}")
    if kind == "recorder" and not isinstance(spec, InstrumentSpec):
        raise ValueError("spec must be an InstrumentSpec when kind='recorder'")
    return _reference_signal(truth, "w_gust_vane_true_mps", sample_rate_hz, kind, spec)


def _reference_signal(truth, column, sample_rate_hz, kind, spec):
    for name in ("t_s", column):
        if name not in truth.columns:
            raise ValueError(f"truth lacks column {name!r}")
    if not (np.isfinite(sample_rate_hz) and sample_rate_hz > 0.0):
        raise ValueError(f"sample_rate_hz must be > 0, got {sample_rate_hz!r}")
    t_truth = truth["t_s"].to_numpy(dtype=float)
    truth_rate_hz = _truth_rate_hz(t_truth, "truth['t_s']")
    values = truth[column].to_numpy(dtype=float)
    nyquist_hz = sample_rate_hz / 2.0
    if kind == "bandlimited":
        values = _frequency_filter(values, truth_rate_hz, lambda f: (f <= nyquist_hz).astype(float))
    elif kind == "recorder":
        lowpass = spec.lowpass_zpk()
        values = _frequency_filter(values, truth_rate_hz, lambda f: analog_response(lowpass, f))
    duration_s = t_truth[-1] - t_truth[0]
    n_record = int(np.floor(duration_s * sample_rate_hz + 1e-6)) + 1
    t_record = t_truth[0] + np.arange(n_record) / sample_rate_hz
    return interpolate.CubicSpline(t_truth, values)(t_record)


@dataclass(frozen=True)
class EffectContribution:
    """Reconstruction error with one instrument effect switched on alone, or off alone.

    Attributes
    ----------
    effect : str
        Effect name (:data:`pipeline.instruments.EFFECT_FIELDS`).
    rms_error_alone_mps : float
        rms error with only this effect on (the rest ideal) [m/s].
    rms_error_without_mps : float
        rms error with everything of the spec except this effect [m/s].
    added_alone_mps : float
        What the effect adds to the ideal chain's error, in quadrature:
        sign(Δ)·√|alone² − ideal²|; negative if it reduces the error [m/s].
    removed_without_mps : float
        What removing it takes from the full error, in quadrature:
        sign(Δ)·√|all² − without²| [m/s].
    """

    effect: str
    rms_error_alone_mps: float
    rms_error_without_mps: float
    added_alone_mps: float
    removed_without_mps: float

    def to_dict(self) -> dict:
        """Plain dict for summary.json."""
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class ErrorBudget:
    """How well a reconstruction recovers the true vane gust, split into what a known linear
    filter explains and what it cannot, and which instrument effect costs what.

    The error e = estimate − reference splits at each frequency into the linear distortion of
    the measurement chain, (L − 1)·reference with L(f) = P_{est,ref} / P_{ref,ref} the chain's
    transfer function from the true gust to the estimate (gain and phase, invertible), and the
    residual, uncorrelated with the reference (noise, quantisation, aliasing, nonlinearity):
    P_ee = |L − 1|² P_rr + P_res exactly for Welch estimates on the same segments, so the two
    rms values add in power to the total.

    Attributes
    ----------
    method, reference : str
        Reconstruction method and reference kind (see :func:`error_budget`).
    correction : str
        Linear-distortion handling of the reconstruction, ``none`` or ``invert_linear``.
    sample_rate_hz, tas_mps : float
        Recorder rate [Hz] and airspeed used [m/s].
    highpass : HighpassSpec or None
        Drift filter applied alike to the estimate and the reference.
    sigma_w_mps : float
        Standard deviation of the reference gust [m/s].
    rms_error_mps : float
        rms of estimate − reference, in the time domain [m/s].
    rms_error_ideal_mps : float
        Same with every effect off (eq. 1 and sampling alone) [m/s].
    rms_linear_mps, rms_residual_mps : float
        rms of the linear-distortion part and of the residual, from their spectra; they add in
        power to ``rms_spectral_mps`` [m/s].
    rms_spectral_mps : float
        √∫P_ee df, the spectral total (Welch's taper makes it differ from ``rms_error_mps`` by
        a few per cent) [m/s].
    band_hz : tuple of float
        Band of the coherence summary and of the in-band rms values [Hz].
    rms_linear_in_band_mps, rms_residual_in_band_mps : float
        The same two parts over ``band_hz`` only [m/s].
    coherence_min_in_band : float
        Smallest coherence (squared) between reference and estimate in ``band_hz``; NaN where
        it is undefined (calm air: the reference is zero) [-].
    coherence_min_at_hz : float
        Where it occurs; NaN with it [Hz].
    error_crosses_gust_hz, residual_crosses_gust_hz : float
        Lowest frequency above ``band_hz[0]`` where the total error's (the residual's) PSD reaches
        the gust's; NaN if it never does below Nyquist [Hz].
    inverted : dict or None
        With ``correction = none``: the same budget's rms values after ``invert_linear``
        (``rms_error_mps``, ``rms_linear_mps``, ``rms_residual_mps``), what the inversion leaves.
    t_s, w_gust_est_mps, w_gust_ref_mps : numpy.ndarray
        The compared records [s], [m/s], [m/s].
    f_hz : numpy.ndarray
        Welch frequencies [Hz].
    error_psd, gust_psd : numpy.ndarray
        One-sided PSD of the error and of the reference gust [(m/s)²/Hz].
    linear_psd, residual_psd : numpy.ndarray
        The two parts of ``error_psd`` [(m/s)²/Hz].
    chain_response : numpy.ndarray
        L(f), complex, true vane gust → estimate [-].
    coherence : numpy.ndarray
        Magnitude-squared coherence between reference and estimate [-].
    effects : tuple of EffectContribution
        Per-effect contributions (empty if not computed).
    """

    method: str
    reference: str
    correction: str
    sample_rate_hz: float
    tas_mps: float
    highpass: HighpassSpec | None
    sigma_w_mps: float
    rms_error_mps: float
    rms_error_ideal_mps: float
    rms_linear_mps: float
    rms_residual_mps: float
    rms_spectral_mps: float
    band_hz: tuple[float, float]
    rms_linear_in_band_mps: float
    rms_residual_in_band_mps: float
    coherence_min_in_band: float
    coherence_min_at_hz: float
    error_crosses_gust_hz: float
    residual_crosses_gust_hz: float
    inverted: dict | None
    t_s: np.ndarray
    w_gust_est_mps: np.ndarray
    w_gust_ref_mps: np.ndarray
    f_hz: np.ndarray
    error_psd: np.ndarray
    gust_psd: np.ndarray
    linear_psd: np.ndarray
    residual_psd: np.ndarray
    chain_response: np.ndarray
    coherence: np.ndarray
    effects: tuple[EffectContribution, ...] = ()

    @property
    def rms_error_ratio(self) -> float:
        """rms error / σ_w [-] (NaN in calm air, where σ_w = 0)."""
        return self.rms_error_mps / self.sigma_w_mps if self.sigma_w_mps > 0 else float("nan")

    def to_dict(self, include_spectra: bool = False) -> dict:
        """JSON-ready summary (for summary.json; NaN as None).

        Parameters
        ----------
        include_spectra : bool
            Also list the spectra (:meth:`to_pandas` columns) [-].
        """
        out = {
            "method": self.method,
            "reference": self.reference,
            "correction": self.correction,
            "sample_rate_hz": float(self.sample_rate_hz),
            "tas_mps": float(self.tas_mps),
            "highpass": None if self.highpass is None else self.highpass.to_dict(),
            "sigma_w_mps": float(self.sigma_w_mps),
            "rms_error_mps": float(self.rms_error_mps),
            "rms_error_ratio": float(self.rms_error_ratio),
            "rms_error_ideal_mps": float(self.rms_error_ideal_mps),
            "linear_distortion": {
                "rms_mps": float(self.rms_linear_mps),
                "rms_in_band_mps": float(self.rms_linear_in_band_mps),
                "what": "the chain's linear transfer function L(f) − 1 (vane and sensor dynamics, "
                "low-pass gain and delay): known, removable with reconstruction_correction: "
                "invert_linear",
            },
            "residual": {
                "rms_mps": float(self.rms_residual_mps),
                "rms_in_band_mps": float(self.rms_residual_in_band_mps),
                "what": "uncorrelated with the true gust: noise, quantisation, aliasing, "
                "nonlinearity",
            },
            "rms_spectral_mps": float(self.rms_spectral_mps),
            "band_hz": [float(b) for b in self.band_hz],
            "coherence_min_in_band": float(self.coherence_min_in_band),
            "coherence_min_at_hz": float(self.coherence_min_at_hz),
            "error_crosses_gust_hz": _none_if_nan(self.error_crosses_gust_hz),
            "residual_crosses_gust_hz": _none_if_nan(self.residual_crosses_gust_hz),
            "inverted": self.inverted,
            "effects": [e.to_dict() for e in self.effects],
        }
        if include_spectra:
            table = self.to_pandas()
            out["spectra"] = {k: v.tolist() for k, v in table.items()}
        return out

    def to_pandas(self) -> pd.DataFrame:
        """Spectra table: ``f_hz``, ``error_psd``, ``gust_psd``, ``coherence``, ``linear_psd``,
        ``residual_psd``, ``chain_gain``, ``chain_phase_rad``."""
        return pd.DataFrame(
            {
                "f_hz": self.f_hz,
                "error_psd": self.error_psd,
                "gust_psd": self.gust_psd,
                "coherence": self.coherence,
                "linear_psd": self.linear_psd,
                "residual_psd": self.residual_psd,
                "chain_gain": np.abs(self.chain_response),
                "chain_phase_rad": np.angle(self.chain_response),
            }
        )

    def effects_to_pandas(self) -> pd.DataFrame:
        """Effects table, one row per effect."""
        columns = [f.name for f in dataclasses.fields(EffectContribution)]
        return pd.DataFrame([e.to_dict() for e in self.effects], columns=columns)

    def plot(self) -> Figure:
        """Time histories, the error's two parts against the gust spectrum, the chain's transfer
        function, coherence, and (when computed) the per-effect errors; returns the Figure."""
        with_effects = bool(self.effects)
        from matplotlib.figure import Figure  # only a run with figures draws

        figure = Figure(figsize=(15.0 if with_effects else 11.5, 8.5), layout="constrained")
        mosaic = [["time", "spectra", "effects"], ["chain", "coherence", "effects"]]
        if not with_effects:
            mosaic = [row[:2] for row in mosaic]
        axes = figure.subplot_mosaic(mosaic)
        what = f"{self.method}" + (
            ", linear distortion inverted" if self.correction == "invert_linear" else ""
        )
        ax = axes["time"]
        ax.plot(self.t_s, self.w_gust_ref_mps, label="true vane gust, same drift filter", lw=0.9)
        ax.plot(self.t_s, self.w_gust_est_mps, label=f"reconstructed ({what})", lw=0.8)
        ax.plot(
            self.t_s, self.w_gust_est_mps - self.w_gust_ref_mps, label="error", lw=0.7, color="C3"
        )
        ax.set(xlabel="time t [s]", ylabel="vertical gust at the vane w_g [m/s]")
        ax.set_title(
            f"rms error {self.rms_error_mps:.3f} m/s = {self.rms_error_ratio:.0%} of σ_w "
            f"{self.sigma_w_mps:.2f} m/s",
            fontsize="medium",
        )
        ax.legend(fontsize="small", loc="upper right")
        ax = axes["spectra"]
        positive = self.f_hz > 0
        f_hz = self.f_hz[positive]
        ax.loglog(f_hz, self.gust_psd[positive], label="true vane gust", color="C0")
        ax.loglog(f_hz, self.error_psd[positive], label="total error", color="C3")
        ax.loglog(
            f_hz,
            self.linear_psd[positive],
            label=f"linear distortion |L − 1|²P_ww, {self.rms_linear_mps:.3f} m/s rms",
            color="C1",
            ls="--",
        )
        ax.loglog(
            f_hz,
            self.residual_psd[positive],
            label=f"residual (noise, aliasing, nonlinear), {self.rms_residual_mps:.3f} m/s rms",
            color="C2",
            ls="--",
        )
        ax.axvspan(*self.band_hz, alpha=0.08, color="k", label="analysis band")
        ax.set(xlabel="frequency f [Hz]", ylabel="one-sided PSD [(m/s)²/Hz]")
        ax.set_title("Error spectrum, split", fontsize="medium")
        ax.legend(fontsize="x-small", loc="lower left")
        ax = axes["chain"]
        ax.semilogx(f_hz, np.abs(self.chain_response[positive]), color="C1", label="gain |L|")
        ax.axhline(1.0, color="0.5", lw=0.7)
        ax.set(xlabel="frequency f [Hz]", ylabel="gain |L| [-]")
        phase_axis = ax.twinx()
        phase = np.unwrap(np.angle(self.chain_response[positive]))
        phase_axis.semilogx(f_hz, phase, color="C4", label="phase ∠L (unwrapped)")
        phase_axis.set_ylabel("phase ∠L [rad]")
        in_band = (f_hz >= self.band_hz[0]) & (f_hz <= self.band_hz[1])
        if np.count_nonzero(in_band) >= 2:  # the chain's lag in the band, as an equivalent delay
            slope = np.polyfit(2.0 * np.pi * f_hz[in_band], phase[in_band], 1)[0]
            phase_axis.text(
                0.98,
                0.95,
                f"equivalent delay in band {-slope * 1e3:.1f} ms",
                transform=ax.transAxes,
                ha="right",
                va="top",
                fontsize="small",
            )
        ax.axvspan(*self.band_hz, alpha=0.08, color="k")
        lines = ax.get_lines()[:1] + phase_axis.get_lines()
        ax.legend(lines, [line.get_label() for line in lines], fontsize="small", loc="lower left")
        ax.set_title("Measurement chain, true gust → estimate: L(f)", fontsize="medium")
        ax = axes["coherence"]
        ax.semilogx(f_hz, self.coherence[positive])
        ax.axvspan(*self.band_hz, alpha=0.08, color="k")
        ax.axhline(0.95, ls="--", lw=0.8, color="0.4")
        ax.set(xlabel="frequency f [Hz]", ylabel="coherence γ² [-]", ylim=(0.0, 1.02))
        ax.set_title(
            f"Coherence, true vs reconstructed (min {self.coherence_min_in_band:.3f} in band)",
            fontsize="medium",
        )
        if with_effects:
            ax = axes["effects"]
            names = [e.effect for e in self.effects]
            position = np.arange(len(names))
            ax.barh(
                position - 0.2,
                [e.added_alone_mps for e in self.effects],
                0.4,
                label="added alone to the ideal chain",
            )
            ax.barh(
                position + 0.2,
                [e.removed_without_mps for e in self.effects],
                0.4,
                label="removed from the full chain",
            )
            ax.axvline(self.rms_error_mps, ls="--", lw=0.8, label="all effects")
            ax.axvline(self.rms_error_ideal_mps, ls=":", lw=0.8, label="ideal chain")
            ax.set_yticks(position, names, fontsize="small")
            ax.legend(fontsize="small")
            ax.set(xlabel="rms error, in quadrature [m/s]")
            ax.set_title("Instrument effects", fontsize="medium")
        figure.suptitle(
            f"Gust reconstruction error budget: {what}, reference {self.reference} (true vane gust "
            "through the same processing)"
        )
        return figure


def _none_if_nan(value):
    value = float(value)
    return value if np.isfinite(value) else None


def _first_crossing_hz(f_hz, part, gust, low_hz):
    above = (f_hz >= low_hz) & (part >= gust)
    return float(f_hz[np.argmax(above)]) if np.any(above) else float("nan")


def _in_quadrature(larger_mps: float, smaller_mps: float) -> float:
    difference = larger_mps**2 - smaller_mps**2
    return float(np.sign(difference) * np.sqrt(abs(difference)))


def _split(estimate, ref, sample_rate_hz, nperseg):
    """Welch spectra of the error and its linear-distortion / residual split (same segments),
    and the coherence of reference and estimate from the same spectra (what
    :func:`scipy.signal.coherence` computes, bit for bit: its Welch and CSD calls are these)."""
    options = dict(fs=sample_rate_hz, nperseg=nperseg)
    f_hz, gust_psd = signal.welch(ref, **options)
    _, estimate_psd = signal.welch(estimate, **options)
    _, cross = signal.csd(ref, estimate, **options)  # conj(R)·E: the transfer ref → estimate
    _, error_psd = signal.welch(estimate - ref, **options)
    with np.errstate(invalid="ignore", divide="ignore"):
        chain = np.where(gust_psd > 0, cross / gust_psd, 1.0)
        residual = np.where(
            gust_psd > 0, estimate_psd - np.abs(cross) ** 2 / gust_psd, estimate_psd
        )
    linear = np.abs(chain - 1.0) ** 2 * gust_psd
    residual = np.maximum(residual, 0.0)  # rounding only: Cauchy–Schwarz holds for Welch
    if np.ptp(ref) > 0.0 and np.ptp(estimate) > 0.0:
        coherence = np.abs(cross) ** 2 / gust_psd / estimate_psd
    else:  # calm air or a dead channel: coherence is 0/0, undefined rather than a number
        coherence = np.full(f_hz.shape, np.nan)
    return f_hz, gust_psd, error_psd, linear, residual, chain, coherence


def _rms(psd, f_hz, band=None):
    step = f_hz[1] - f_hz[0]
    weights = np.ones_like(f_hz)
    if band is not None:
        weights = ((f_hz >= band[0]) & (f_hz <= band[1])).astype(float)
    return float(np.sqrt(np.sum(psd * weights) * step))


def _check_run_tape(measured, fine, t0_s: float, sample_rate_hz: float) -> None:
    if not isinstance(measured, pd.DataFrame) or any(c not in measured for c in _MEASURED):
        raise ValueError(f"measured must be a DataFrame with columns {list(_MEASURED)}")
    expected_s = t0_s + np.arange(len(fine.record_index)) / sample_rate_hz
    t_s = measured["t_s"].to_numpy(dtype=float)
    if len(t_s) != len(expected_s) or not np.allclose(t_s, expected_s, rtol=0.0, atol=1e-9):
        raise ValueError("measured must hold the recorder instants of the whole truth")


def error_budget(
    truth: pd.DataFrame,
    spec: InstrumentSpec,
    sample_rate_hz: float,
    seed,
    tas_mps: float,
    *,
    method: str = "eq1",
    reference: str = "bandlimited",
    band_hz: tuple[float, float] = (0.5, 10.0),
    nperseg: int | None = None,
    effects: bool = True,
    internal_rate_hz: float | None = None,
    evaluate_from_s: float | None = None,
    correction: str = "auto",
    measured: pd.DataFrame | None = None,
    analog: str = "exact",
) -> ErrorBudget:
    """Reconstructed vs true vane gust: linear distortion and residual, and every effect's part.

    Every run measures the same truth with the same seed (each noise source has its own stream)
    and reconstructs with the same processing: the drift filter of ``spec`` (zero-phase for
    'full'), calibration (upwash, dynamics, gravity) taken from the run's own spec. The reference
    (:func:`reference_vane_gust`) passes through the identical drift filter, so the comparison
    measures what the instruments and eq. (1) do, not the filter. The error is split into the
    chain's linear distortion and the residual (:class:`ErrorBudget`); with ``correction`` none
    the budget also measures what ``invert_linear`` would leave (``inverted``).

    Parameters
    ----------
    truth : pandas.DataFrame
        Flight-stage truth (see :func:`pipeline.instruments.measure`).
    spec : InstrumentSpec
        Instrumentation under study.
    sample_rate_hz : float
        Recorder rate [Hz].
    seed : int or numpy.random.SeedSequence or numpy.random.Generator
        Seed of the instrument noise.
    tas_mps : float
        True airspeed used by the reconstruction [m/s].
    method : {'eq1', 'full'}
        Reconstruction [-].
    reference : {'bandlimited', 'sampled', 'recorder'}
        Reference kind (see :func:`reference_vane_gust`) [-].
    band_hz : tuple of float
        Band of the coherence summary and the in-band rms values [Hz].
    nperseg : int or None
        Welch/coherence segment length; None: 5 s of record (0.2 Hz resolution), at most the
        record [samples].
    effects : bool
        Also run every effect of ``spec`` alone and every effect removed alone [-].
    internal_rate_hz : float or None
        Fine-grid rate passed to the measurement [Hz].
    evaluate_from_s : float or None
        Compare only recorder samples at or after this time [s] (the pipeline passes 0 so that a
        settling flight and the filters' start-up are left out); None: the whole record.
    correction : {'auto', 'none', 'invert_linear'}
        Linear-distortion handling of the reconstruction (:func:`resolve_correction`) [-].
    measured : pandas.DataFrame or None
        The tape channels the run already recorded, ``measure(truth, spec, sample_rate_hz, seed,
        internal_rate_hz=internal_rate_hz, analog=analog)``: the budget then does not measure
        ``spec`` again (the result is bit-identical). None: measured here.
    analog : {'exact', 'fine_grid'}
        How every measurement of the budget computes the analog chains
        (:func:`pipeline.instruments.measure`); the run's own tape must come from the same [-].

    Returns
    -------
    ErrorBudget
    """
    if not isinstance(spec, InstrumentSpec):
        raise ValueError("spec must be an InstrumentSpec")
    _check_method(method)
    correction = resolve_correction(method, correction)
    if reference not in _REFERENCES:
        raise ValueError(f"reference must be one of {_REFERENCES}, got {reference!r}")
    if not (len(band_hz) == 2 and 0.0 <= band_hz[0] < band_hz[1] <= sample_rate_hz / 2.0):
        raise ValueError(
            f"band_hz must be (low, high) with 0 <= low < high <= Nyquist, got {band_hz}"
        )
    if not isinstance(effects, bool):
        raise ValueError(f"effects must be True or False, got {effects!r}")
    fine = _prepare_truth(truth, sample_rate_hz, spec, internal_rate_hz, analog)
    n_record = len(fine.record_index)
    if nperseg is None:
        nperseg = min(n_record, int(round(5.0 * sample_rate_hz)))
    if not (isinstance(nperseg, int) and 8 <= nperseg <= n_record):
        raise ValueError(f"nperseg must be an int in [8, {n_record}], got {nperseg!r}")
    highpass = _processing_highpass(spec, method)
    ref = apply_highpass(
        reference_vane_gust(truth, sample_rate_hz, kind=reference, spec=spec),
        highpass,
        sample_rate_hz,
    )

    # one measurement per distinct spec (the spec itself also runs with invert_linear)
    tapes: dict[InstrumentSpec, pd.DataFrame] = {}
    if measured is not None:
        _check_run_tape(measured, fine, float(truth["t_s"].iloc[0]), sample_rate_hz)
        tapes[spec] = measured

    def run(run_spec, run_correction=correction):
        if run_spec not in tapes:
            tapes[run_spec] = _measure_prepared(fine, run_spec, seed, sample_rate_hz)
        tape = tapes[run_spec]
        estimate = _reconstruct_with(tape, tas_mps, run_spec, method, highpass, run_correction)
        return tape, estimate[keep]

    # recorder instants, as measure() stamps them: the first truth time plus k / fs
    times_s = float(truth["t_s"].iloc[0]) + np.arange(n_record) / sample_rate_hz
    keep = np.ones(n_record, bool) if evaluate_from_s is None else times_s >= evaluate_from_s - 1e-9
    if np.count_nonzero(keep) < 8:
        raise ValueError(f"evaluate_from_s {evaluate_from_s} leaves fewer than 8 samples")
    ref = ref[keep]
    n_record = int(np.count_nonzero(keep))
    if nperseg > n_record:
        nperseg = n_record

    def rms(estimate):
        return float(np.sqrt(np.mean((estimate - ref) ** 2)))

    measured, estimate = run(spec)
    full_rms, ideal_rms = rms(estimate), rms(run(IDEAL)[1])
    contributions = []
    if effects:
        for name in spec.effects_on():
            if name == "highpass":  # processing, common to every run
                continue
            alone = IDEAL.with_effects(on=[name], source=spec)
            without = spec.with_effects(off=[name])
            alone_rms, without_rms = rms(run(alone)[1]), rms(run(without)[1])
            contributions.append(
                EffectContribution(
                    name,
                    alone_rms,
                    without_rms,
                    _in_quadrature(alone_rms, ideal_rms),
                    _in_quadrature(full_rms, without_rms),
                )
            )
    f_hz, gust_psd, error_psd, linear_psd, residual_psd, chain, coherence = _split(
        estimate, ref, sample_rate_hz, nperseg
    )
    in_band = (f_hz >= band_hz[0]) & (f_hz <= band_hz[1])
    if not np.any(in_band):
        raise ValueError(f"band_hz {band_hz} holds no Welch frequency; use a longer nperseg")
    worst = np.flatnonzero(in_band)[np.argmin(np.nan_to_num(coherence[in_band], nan=np.inf))]
    inverted = None
    if correction == "none":
        inverse_estimate = run(spec, "invert_linear")[1]
        _, _, _, inverse_linear, inverse_residual, _, _ = _split(
            inverse_estimate, ref, sample_rate_hz, nperseg
        )
        inverted = {
            "rms_error_mps": rms(inverse_estimate),
            "rms_linear_mps": _rms(inverse_linear, f_hz),
            "rms_residual_mps": _rms(inverse_residual, f_hz),
            "rms_linear_in_band_mps": _rms(inverse_linear, f_hz, band_hz),
            "rms_residual_in_band_mps": _rms(inverse_residual, f_hz, band_hz),
        }
    return ErrorBudget(
        method=method,
        reference=reference,
        correction=correction,
        sample_rate_hz=float(sample_rate_hz),
        tas_mps=float(tas_mps),
        highpass=highpass,
        sigma_w_mps=float(np.std(ref)),
        rms_error_mps=full_rms,
        rms_error_ideal_mps=ideal_rms,
        rms_linear_mps=_rms(linear_psd, f_hz),
        rms_residual_mps=_rms(residual_psd, f_hz),
        rms_spectral_mps=_rms(error_psd, f_hz),
        band_hz=(float(band_hz[0]), float(band_hz[1])),
        rms_linear_in_band_mps=_rms(linear_psd, f_hz, band_hz),
        rms_residual_in_band_mps=_rms(residual_psd, f_hz, band_hz),
        coherence_min_in_band=float(coherence[worst]),
        coherence_min_at_hz=float(f_hz[worst]) if np.isfinite(coherence[worst]) else np.nan,
        error_crosses_gust_hz=_first_crossing_hz(f_hz, error_psd, gust_psd, band_hz[0]),
        residual_crosses_gust_hz=_first_crossing_hz(f_hz, residual_psd, gust_psd, band_hz[0]),
        inverted=inverted,
        t_s=measured["t_s"].to_numpy()[keep],
        w_gust_est_mps=estimate,
        w_gust_ref_mps=ref,
        f_hz=f_hz,
        error_psd=error_psd,
        gust_psd=gust_psd,
        linear_psd=linear_psd,
        residual_psd=residual_psd,
        chain_response=chain,
        coherence=coherence,
        effects=tuple(contributions),
    )
