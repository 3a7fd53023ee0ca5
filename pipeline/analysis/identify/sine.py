"""(c) The sine method: gain and phase of each sinusoidal test by least-squares harmonic fits.

TR-238 read gain and phase off the records of 20 sinusoidal tests. Here input and output of each
record are fitted with an offset, a drift and a few harmonics; the response is the ratio of the
fundamentals, the higher harmonics give the distortion. A command held over each step of a
simulator (a staircase) lags the sine it samples by half a step: ``input_hold_s`` refers the
response to the held command the plant actually receives.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from pipeline.analysis.identify import _checks
from pipeline.analysis.identify.model import TransferModel, _bode_axes, _model_label

__all__ = ["TR238_FREQUENCIES_HZ", "SineResponse", "sine_response"]

#: TR-238 §5: the 20 frequencies of the sinusoidal tests [Hz].
TR238_FREQUENCIES_HZ = (
    0.01, 0.03, 0.06, 0.08, 0.10, 0.12, 0.15, 0.20, 0.28, 0.40,
    0.56, 0.80, 1.13, 1.60, 2.26, 3.24, 4.52, 6.40, 9.05, 12.80,
)  # fmt: skip


def _harmonic_fit(
    x: np.ndarray, t_s: np.ndarray, f_hz: float, harmonics: int
) -> tuple[np.ndarray, float]:
    """Complex amplitudes X_h of x ≈ c₀ + c₁t + Σ Im(X_h e^{j2πhft}), h = 1 … harmonics, and
    the standard error of X₁'s real and imaginary parts (RMS of the two) from the residual."""
    omega = 2.0 * np.pi * f_hz
    columns = [np.ones_like(t_s), t_s - t_s.mean()]
    for h in range(1, harmonics + 1):
        columns += [np.sin(h * omega * t_s), np.cos(h * omega * t_s)]
    design = np.column_stack(columns)
    coefficients, *_ = np.linalg.lstsq(design, x, rcond=None)
    sines, cosines = coefficients[2::2], coefficients[3::2]
    residual = x - design @ coefficients
    dof = x.size - design.shape[1]
    variance = float(residual @ residual) / dof if dof > 0 else math.nan
    inverse = np.linalg.pinv(design.T @ design)
    fundamental_se = math.sqrt(max(variance * 0.5 * (inverse[2, 2] + inverse[3, 3]), 0.0))
    return sines + 1j * cosines, fundamental_se


@dataclass(frozen=True)
class SineResponse:
    """Gain and phase read off sinusoidal tests, one frequency each (TR-238 §5).

    Attributes
    ----------
    f_hz : numpy.ndarray
        Test frequencies [Hz].
    response : numpy.ndarray
        Complex ratio of the output's fundamental to the input's [output per input unit].
    input_amplitude : numpy.ndarray
        Amplitude of the input's fundamental (of the held input, if a hold was given)
        [input unit].
    output_amplitude : numpy.ndarray
        Amplitude of the output's fundamental [output unit].
    distortion : numpy.ndarray
        Output harmonics 2 … h relative to its fundamental, RMS [-]: 0 for a linear plant.
    rel_se : numpy.ndarray
        Standard error of the response's real and imaginary parts relative to its magnitude,
        from the output fit's residual (noise, and what the harmonics leave) [-]; the input is
        taken as exact.
    """

    f_hz: np.ndarray
    response: np.ndarray
    input_amplitude: np.ndarray
    output_amplitude: np.ndarray
    distortion: np.ndarray
    rel_se: np.ndarray | None = None

    @property
    def gain(self) -> np.ndarray:
        """|H| [output per input unit]."""
        return np.abs(self.response)

    @property
    def phase_rad(self) -> np.ndarray:
        """Unwrapped phase of H, starting in (−π, π] [rad]."""
        return np.unwrap(np.angle(self.response))

    def to_pandas(self) -> pd.DataFrame:
        """One row per frequency."""
        return pd.DataFrame(
            {
                "f_hz": self.f_hz,
                "gain": self.gain,
                "phase_rad": self.phase_rad,
                "response_re": self.response.real,
                "response_im": self.response.imag,
                "input_amplitude": self.input_amplitude,
                "output_amplitude": self.output_amplitude,
                "distortion": self.distortion,
                "rel_se": self.rel_se if self.rel_se is not None else np.nan,
            }
        )

    def plot(self, model: TransferModel | None = None):
        """Bode diagram of the points, with a model's curve if given.

        Parameters
        ----------
        model : TransferModel, optional
            Model drawn through the points.
        """
        figure, (ax_gain, ax_phase) = _bode_axes()
        ax_gain.loglog(self.f_hz, self.gain, "o", label="sine tests")
        ax_phase.semilogx(self.f_hz, np.degrees(self.phase_rad), "o")
        if model is not None:
            f_dense = np.geomspace(self.f_hz.min(), self.f_hz.max(), 200)
            curve = model.frequency_response(f_dense)
            ax_gain.loglog(f_dense, np.abs(curve), "-", label=_model_label(model))
            ax_phase.semilogx(f_dense, np.degrees(np.unwrap(np.angle(curve))), "-")
        ax_gain.legend(fontsize="small")
        return figure


def sine_response(
    records: Sequence[tuple[np.ndarray, np.ndarray, float]],
    dt_s: float,
    harmonics: int = 3,
    input_hold_s: float | None = None,
) -> SineResponse:
    """Gain and phase of each sinusoidal record by least-squares harmonic fits.

    Input and output of each record are fitted with an offset, a linear drift and the first
    ``harmonics`` harmonics of the test frequency; the response is the ratio of the
    fundamentals. Give each record an integer number of cycles after the transient.

    Parameters
    ----------
    records : sequence of (u, y, f_hz)
        Input [input unit], output [output unit] and test frequency [Hz] of each test.
    dt_s : float
        Sampling interval [s].
    harmonics : int, optional
        Harmonics fitted (≥ 1); the 2nd … give the distortion [-].
    input_hold_s : float, optional
        The plant received the input held constant over this interval from each of its values
        (a simulator's step) [s]: the held staircase's fundamental, the recorded one times
        e^{−jπfh}·sinc(fh), is the response's reference. None: the recorded input itself.

    Returns
    -------
    SineResponse
        Sorted by frequency.
    """
    dt_s = _checks.positive(dt_s, "dt_s")
    hold_s = 0.0 if input_hold_s is None else _checks.positive(input_hold_s, "input_hold_s")
    harmonics = int(harmonics)
    if harmonics < 1:
        raise ValueError(f"harmonics must be >= 1, got {harmonics}")
    rows = []
    for u, y, f_hz in records:
        u, y = _checks.record(u, "u"), _checks.record(y, "y")
        if u.size != y.size:
            raise ValueError("records: input and output of a record must have the same length")
        f_hz = _checks.positive(f_hz, "f_hz")
        if u.size * dt_s * f_hz < 1.0 - 1e-9:
            raise ValueError(f"records: a record at {f_hz:g} Hz is shorter than one cycle")
        t_s = np.arange(u.size) * dt_s
        u_h, _ = _harmonic_fit(u, t_s, f_hz, harmonics)
        y_h, y_se = _harmonic_fit(y, t_s, f_hz, harmonics)
        if abs(u_h[0]) == 0:
            raise ValueError(f"records: the input at {f_hz:g} Hz has no fundamental")
        # the zero-order hold's response at f: a delay of half the hold and a sinc
        u_held = u_h[0] * np.exp(-1j * np.pi * f_hz * hold_s) * np.sinc(f_hz * hold_s)
        distortion = (
            float(np.sqrt(np.sum(np.abs(y_h[1:]) ** 2)) / abs(y_h[0])) if abs(y_h[0]) else math.nan
        )
        rel_se = y_se / abs(y_h[0]) if abs(y_h[0]) else math.inf
        rows.append((f_hz, y_h[0] / u_held, abs(u_held), abs(y_h[0]), distortion, rel_se))
    rows.sort(key=lambda r: r[0])
    columns = list(zip(*rows, strict=True)) if rows else [()] * 6
    return SineResponse(
        f_hz=np.array(columns[0], dtype=float),
        response=np.array(columns[1], dtype=complex),
        input_amplitude=np.array(columns[2], dtype=float),
        output_amplitude=np.array(columns[3], dtype=float),
        distortion=np.array(columns[4], dtype=float),
        rel_se=np.array(columns[5], dtype=float),
    )
