"""Unsteady gust lift: the exact Sears function and a Küssner-type rational filter.

Sears function
--------------
A thin 2-D aerofoil of semichord b = c/2 in a sinusoidal vertical gust convected with the flow at
speed V, reduced frequency k = ωb/V = π f c / V. Its lift, relative to the quasi-steady lift of the
gust angle at a reference station, is the Sears function. Referred to the gust at mid-chord,

    S(k) = 2 / (π k [H₀⁽²⁾(k) − i H₁⁽²⁾(k)])  =  [J₀(k) − i J₁(k)] C(k) + i J₁(k),

with C(k) Theodorsen's function (Sears 1941; Bisplinghoff, Ashley & Halfman 1955, §5-7). Referred
to the gust at a station x_r semichords aft of mid-chord it is S(k)·e^{i k x_r}: leading edge
x_r = −1, quarter chord (the aerodynamic centre, where the quasi-steady model applies the gust)
x_r = −½. Magnitudes at V = 75 m/s, c = 1.9 m: 0.867, 0.763, 0.624 at 1, 2, 4 Hz.

Küssner filter
--------------
The lift build-up after a sharp-edged gust front reaches the leading edge is Küssner's function,
approximated here by four exponentials in the distance travelled s = V t / b (semichords),

    ψ(s) = 1 − Σ_i A_i e^{−β_i s},   Σ A_i = 1,

whose frequency response (gust at the leading edge in, lift over quasi-steady lift out) is
K(ik) = Σ_i A_i β_i / (β_i + ik). The coefficients (:data:`KUSSNER_AMPLITUDES`,
:data:`KUSSNER_EXPONENTS`) are our own least-squares fit of K to the exact Sears function referred
to the leading edge, with uniform relative weight over 10⁻³ ≤ k ≤ 2: |K/S − 1| < 0.7 % for
k ≤ 1.2 (15 Hz at 75 m/s) and < 1.7 % for k ≤ 2. (The classical two-term Sears–Sparks form
1 − ½e^{−0.13s} − ½e^{−s} is 4 % off at k = 0.08.) Because the gust history is known in advance
(a frozen field, an open-loop input), the filter is fed the gust at the leading-edge station and
needs no non-causal advance.

Each exponential is a first-order lag ẋ_i = (β_i V/b)(w − x_i), discretised exactly for an input
that is linear between samples (first-order hold), so the filter is exact for the sampled
gust history up to the hold; :func:`kussner_filter_response` gives the realised discrete response.
"""

from __future__ import annotations

import numpy as np
from scipy import signal, special

from pipeline.airframe import _checks

#: Amplitudes A_i of the four-exponential Küssner approximation (sum 1) [-].
KUSSNER_AMPLITUDES = (0.0937, 0.4013, 0.3110, 0.1940)
#: Exponents β_i of the Küssner approximation, per semichord travelled [-].
KUSSNER_EXPONENTS = (0.02751, 0.1713, 0.6993, 6.581)

#: Reference stations of the Sears function, in semichords aft of mid-chord.
SEARS_REFERENCES = {"mid_chord": 0.0, "quarter_chord": -0.5, "leading_edge": -1.0}


def reduced_frequency(f_hz, tas_mps: float, chord_m: float) -> np.ndarray:
    """Reduced frequency k = ω b / V = π f c / V.

    Parameters
    ----------
    f_hz : array_like
        Frequency f ≥ 0 [Hz].
    tas_mps : float
        True airspeed V [m/s].
    chord_m : float
        Chord c (twice the semichord b) [m].

    Returns
    -------
    numpy.ndarray
        k [-].
    """
    f = _checks.finite_array("f_hz", f_hz)
    if np.any(f < 0.0):
        raise ValueError("f_hz must be >= 0")
    return np.pi * f * _checks.positive("chord_m", chord_m) / _checks.positive("tas_mps", tas_mps)


def sears_function(k, reference: str = "quarter_chord") -> np.ndarray:
    """Exact Sears function from Hankel functions (module notes).

    Parameters
    ----------
    k : array_like
        Reduced frequency ω b / V ≥ 0 [-]; S(0) = 1.
    reference : {"quarter_chord", "leading_edge", "mid_chord"}
        Chordwise station whose gust the lift is referred to [-].

    Returns
    -------
    numpy.ndarray
        Complex S(k) [-].
    """
    if reference not in SEARS_REFERENCES:
        raise ValueError(
            f"reference must be one of {', '.join(map(repr, SEARS_REFERENCES))}; got {reference!r}"
        )
    k = _checks.finite_array("k", k)
    if np.any(k < 0.0):
        raise ValueError("k must be >= 0")
    positive = np.where(k > 0.0, k, 1.0)
    mid = 2.0 / (
        np.pi * positive * (special.hankel2(0, positive) - 1j * special.hankel2(1, positive))
    )
    mid = np.where(k > 0.0, mid, 1.0 + 0.0j)
    return mid * np.exp(1j * k * SEARS_REFERENCES[reference])


def theodorsen_function(k) -> np.ndarray:
    """Theodorsen's function C(k) = H₁⁽²⁾(k) / (H₁⁽²⁾(k) + i H₀⁽²⁾(k)) (Hankel functions).

    The circulatory lift of a harmonically oscillating thin aerofoil over its quasi-steady value;
    for a plunging section the part in phase with the plunge velocity (the aerodynamic damping)
    is Re C(k): 1 at k = 0, 0.60 at k = 0.5, → ½ as k → ∞ (Bisplinghoff, Ashley & Halfman 1955,
    §5-6).

    Parameters
    ----------
    k : array_like
        Reduced frequency ω b / V ≥ 0 [-]; C(0) = 1.

    Returns
    -------
    numpy.ndarray
        Complex C(k) [-].
    """
    k = _checks.finite_array("k", k)
    if np.any(k < 0.0):
        raise ValueError("k must be >= 0")
    positive = np.where(k > 0.0, k, 1.0)
    h1 = special.hankel2(1, positive)
    value = h1 / (h1 + 1j * special.hankel2(0, positive))
    return np.where(k > 0.0, value, 1.0 + 0.0j)


def kussner_function(semichords) -> np.ndarray:
    """Approximate Küssner function ψ(s) = 1 − Σ A_i e^{−β_i s} (lift build-up, 0 → 1).

    Parameters
    ----------
    semichords : array_like
        Distance s ≥ 0 travelled since the gust front met the leading edge, in semichords [-].

    Returns
    -------
    numpy.ndarray
        ψ(s) [-].
    """
    s = _checks.finite_array("semichords", semichords)
    if np.any(s < 0.0):
        raise ValueError("semichords must be >= 0")
    decay = sum(
        a * np.exp(-beta * s) for a, beta in zip(KUSSNER_AMPLITUDES, KUSSNER_EXPONENTS, strict=True)
    )
    return 1.0 - decay


def kussner_response(k) -> np.ndarray:
    """Continuous frequency response K(ik) = Σ A_i β_i/(β_i + ik), gust at the leading edge.

    Parameters
    ----------
    k : array_like
        Reduced frequency ω b / V ≥ 0 [-].

    Returns
    -------
    numpy.ndarray
        Complex K [-]; compare with ``sears_function(k, "leading_edge")``.
    """
    k = _checks.finite_array("k", k)
    return sum(
        a * beta / (beta + 1j * k)
        for a, beta in zip(KUSSNER_AMPLITUDES, KUSSNER_EXPONENTS, strict=True)
    )


def _lag_coefficients(dt_s: float, tas_mps: float, chord_m: float):
    """First-order-hold coefficients (b0, b1, e) of each exponential lag."""
    dt = _checks.positive("dt_s", dt_s)
    rate = 2.0 * _checks.positive("tas_mps", tas_mps) / _checks.positive("chord_m", chord_m)
    out = []
    for beta in KUSSNER_EXPONENTS:
        a_dt = beta * rate * dt
        decay = np.exp(-a_dt)
        gain = -np.expm1(-a_dt) / a_dt  # (1 − e)/(a dt), accurate for small a dt
        out.append((1.0 - gain, gain - decay, decay))
    return out


def kussner_filter(gust_le_mps, dt_s: float, tas_mps: float, chord_m: float) -> np.ndarray:
    """Lagged (unsteady) gust: the Küssner filter applied to a gust history at the leading edge.

    The output is the gust velocity whose quasi-steady lift equals the unsteady lift; it starts in
    the steady state of the first sample.

    Parameters
    ----------
    gust_le_mps : array_like
        Gust at the leading-edge station, one row per time step (axis 0 is time; further axes,
        e.g. spanwise strips, are filtered independently) [m/s].
    dt_s : float
        Time step [s].
    tas_mps : float
        True airspeed V [m/s].
    chord_m : float
        Chord c [m].

    Returns
    -------
    numpy.ndarray
        Filtered gust, same shape [m/s].
    """
    gust = _checks.finite_array("gust_le_mps", gust_le_mps)
    if gust.ndim < 1 or gust.shape[0] < 1:
        raise ValueError("gust_le_mps must hold at least one time step")
    out = np.zeros_like(gust)
    first = gust[:1]
    for amplitude, (b0, b1, decay) in zip(
        KUSSNER_AMPLITUDES, _lag_coefficients(dt_s, tas_mps, chord_m), strict=True
    ):
        numerator, denominator = np.array([b0, b1]), np.array([1.0, -decay])
        initial = signal.lfilter_zi(numerator, denominator).reshape((1,) + (1,) * (gust.ndim - 1))
        lagged, _ = signal.lfilter(numerator, denominator, gust, axis=0, zi=initial * first)
        out += amplitude * lagged
    return out


def kussner_filter_response(f_hz, dt_s: float, tas_mps: float, chord_m: float) -> np.ndarray:
    """Frequency response of the discrete filter of :func:`kussner_filter`.

    Parameters
    ----------
    f_hz : array_like
        Frequency, below the Nyquist frequency 1/(2 dt_s) [Hz].
    dt_s : float
        Time step [s].
    tas_mps : float
        True airspeed V [m/s].
    chord_m : float
        Chord c [m].

    Returns
    -------
    numpy.ndarray
        Complex response H(e^{iωΔt}) relative to the gust at the leading edge [-].
    """
    f = _checks.finite_array("f_hz", f_hz)
    z_inverse = np.exp(-2j * np.pi * f * _checks.positive("dt_s", dt_s))
    response = np.zeros(f.shape, dtype=complex)
    for amplitude, (b0, b1, decay) in zip(
        KUSSNER_AMPLITUDES, _lag_coefficients(dt_s, tas_mps, chord_m), strict=True
    ):
        response += amplitude * (b0 + b1 * z_inverse) / (1.0 - decay * z_inverse)
    return response
