"""The test cell's measuring chain: first-order instrument lags and white noise per channel.

TR-238 §5.1, §6: the speed is a 60-pulse-per-revolution train through a D/A converter whose
response is a first-order lag of 0.044 s (measured, so known to the experimenter); the turbine
temperatures are read by sheathed chromel–alumel thermocouples, first-order lags whose time
constant could not be measured and was chosen afterwards (1.14 / 0.75 / 0.70 s at 9 500 /
10 500 / 11 500 rpm) so that the corrected responses are lead–lag with the known T_E. Thrust
(load cell) and pressures (strain-gauge transducers on very short pipes) respond fast enough
to count as instant.

A :class:`Channel` is one such instrument: a lag (constant, or tabulated against the operating
speed and interpolated linearly, the end values held beyond the table) and white noise added to
each recorded sample after the lag. The noise levels are not TR-238's (it gives none): they are
this model's assumptions, kept in ``data/jr100h.json`` beside TR-238's lags.

The lag is applied at the simulation rate, exactly for an input that is linear between
simulation steps (:func:`lag_filter`), before the record is sampled.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from scipy.signal import lfilter

from pipeline.turbojet.cycle import _engine_file

__all__ = ["Channel", "MeasuringChain", "lag_filter", "tr238_measuring_chain"]


def lag_filter(
    x, lag_s: float, dt_s: float, initial: float | None = None, x_after=None
) -> np.ndarray:
    """A first-order lag 1/(1 + T s) on a signal that is linear over each sample interval.

    Over [t_k, t_{k+1}) the input runs linearly from its right limit x⁺_k (``x_after``; a quasi-
    steady output jumps there when the fuel does) to its left limit x_{k+1}:
    y_{k+1} = φ y_k + (1 − φ) x⁺_k + (1 − (T/Δt)(1 − φ)) (x_{k+1} − x⁺_k), φ = e^{−Δt/T},
    exact for that input.

    Parameters
    ----------
    x : array_like
        Input at t_k = kΔt, k = 0 … n (left limits) [unit].
    lag_s : float
        Time constant T [s], ≥ 0 (0: no lag, the input returned).
    dt_s : float
        Sample interval Δt [s], > 0.
    initial : float, optional
        Output at t₀ [unit]; default x₀ (steady state).
    x_after : array_like, optional
        Right limits x⁺_k, k = 0 … n − 1 [unit]; default ``x[:-1]`` (a continuous input).

    Returns
    -------
    numpy.ndarray
        The lagged signal at t₀ … t_n [unit].
    """
    x = np.asarray(x, dtype=float)
    if not (math.isfinite(lag_s) and lag_s >= 0):
        raise ValueError(f"lag_s: must be >= 0, got {lag_s}")
    if not dt_s > 0:
        raise ValueError(f"dt_s: must be > 0, got {dt_s}")
    after = x[:-1] if x_after is None else np.asarray(x_after, dtype=float)
    if x.size and after.size != x.size - 1:
        raise ValueError(f"x_after: must have {x.size - 1} values, got {after.size}")
    if x.size == 0 or lag_s == 0:
        return x.copy()
    y0 = float(x[0]) if initial is None else float(initial)
    phi = math.exp(-dt_s / lag_s)
    ramp = 1.0 - (lag_s / dt_s) * (1.0 - phi)  # weight of the interval's end value
    drive = ramp * x[1:] + (1.0 - phi - ramp) * after
    out = np.empty_like(x)
    out[0] = y0
    if drive.size:
        out[1:], _ = lfilter([1.0], [1.0, -phi], drive, zi=[phi * y0])
    return out


@dataclass(frozen=True)
class Channel:
    """One measured output: its instrument's first-order lag and white noise.

    Parameters
    ----------
    lag_s : float or Mapping[float, float]
        Time constant [s], or a table {operating speed [rpm]: time constant [s]} interpolated
        linearly (end values held outside).
    lag_known : bool
        Whether the experimenter knows the lag (TR-238: the speed converter's, measured) or
        must estimate it from the records (the thermocouples').
    noise_std : float
        Standard deviation of the white noise added to each recorded sample [output unit].
    description : str
        What the instrument is.
    """

    lag_s: float | Mapping[float, float] = 0.0
    lag_known: bool = True
    noise_std: float = 0.0
    description: str = ""

    def __post_init__(self) -> None:
        lags = self.lag_s.values() if isinstance(self.lag_s, Mapping) else [self.lag_s]
        if not all(math.isfinite(v) and v >= 0 for v in lags) or not lags:
            raise ValueError(f"lag_s: must be >= 0 (or a table of such), got {self.lag_s}")
        if not (math.isfinite(self.noise_std) and self.noise_std >= 0):
            raise ValueError(f"noise_std: must be >= 0, got {self.noise_std}")

    def lag_at(self, speed_rpm: float) -> float:
        """The instrument's time constant at an operating speed [s].

        Parameters
        ----------
        speed_rpm : float
            Operating speed [rpm].
        """
        if not isinstance(self.lag_s, Mapping):
            return float(self.lag_s)
        speeds = np.array(sorted(self.lag_s), dtype=float)
        values = np.array([self.lag_s[s] for s in sorted(self.lag_s)], dtype=float)
        return float(np.interp(speed_rpm, speeds, values))


@dataclass(frozen=True)
class MeasuringChain:
    """The instruments of a test cell, by output name (outputs not listed are read exactly).

    Parameters
    ----------
    channels : Mapping[str, Channel]
        Per output.
    """

    channels: Mapping[str, Channel] = field(default_factory=dict)

    def describe(self, speed_rpm: float) -> dict[str, dict]:
        """Per output: ``lag_s`` at the operating speed, ``lag_known``, ``noise_std``,
        ``description`` (the plant's ``instruments`` member).

        Parameters
        ----------
        speed_rpm : float
            Operating speed [rpm].
        """
        return {
            name: {
                "lag_s": channel.lag_at(speed_rpm),
                "lag_known": channel.lag_known,
                "noise_std": channel.noise_std,
                "description": channel.description,
            }
            for name, channel in self.channels.items()
        }

    def scaled(self, noise_scale: float) -> MeasuringChain:
        """The same chain with every noise level multiplied by ``noise_scale`` (0: none).

        Parameters
        ----------
        noise_scale : float
            Factor on the noise standard deviations [-], ≥ 0.
        """
        if not (math.isfinite(noise_scale) and noise_scale >= 0):
            raise ValueError(f"noise_scale: must be >= 0, got {noise_scale}")
        return MeasuringChain(
            {
                name: Channel(c.lag_s, c.lag_known, c.noise_std * noise_scale, c.description)
                for name, c in self.channels.items()
            }
        )

    def without_lags(self) -> MeasuringChain:
        """The same chain with every lag removed (noise kept)."""
        return MeasuringChain(
            {
                name: Channel(0.0, True, c.noise_std, c.description)
                for name, c in self.channels.items()
            }
        )


def tr238_measuring_chain(path=None) -> MeasuringChain:
    """TR-238's instruments: the speed converter's and thermocouples' lags, assumed noise.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        Another engine file of the same form; None: the shipped JR100H.

    Returns
    -------
    MeasuringChain
        ``speed_rpm`` (0.044 s, known), ``t4_k`` and ``t5_k`` (thermocouples, by speed,
        unknown to the experimenter), and noise on every output.
    """
    data = _engine_file(path)["instruments"]
    noise = {name: float(v) for name, v in data.get("noise_std", {}).items()}
    thermocouple = {float(k): float(v) for k, v in data["thermocouple_lag_s"].items()}
    channels = {
        "speed_rpm": Channel(
            float(data["speed_pickup_lag_s"]),
            True,
            noise.pop("speed_rpm", 0.0),
            "60-pulse/rev train through a D/A converter (TR-238: first-order, 0.044 s, measured)",
        ),
    }
    for name in ("t4_k", "t5_k"):
        channels[name] = Channel(
            thermocouple,
            False,
            noise.pop(name, 0.0),
            "sheathed CA thermocouple (TR-238: first-order, lag found by the correction)",
        )
    for name, level in noise.items():
        channels[name] = Channel(0.0, True, level, "fast transducer (no lag)")
    return MeasuringChain(channels)
