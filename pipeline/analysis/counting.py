"""TR-89's counting meter (Ono Sokki TES-11) on a sampled record, and the analyses made with it.

The meter (TR-89 Appendix B) compares the signal with a grid of levels and counts seven kinds of
event per level or band. :func:`count` emulates it on a sampled record and returns a
:class:`CountResult` with the counts, counts per second, the normalised distributions of TR-89
Figs. 6–10 and σ estimated from each distribution (Table 3). :func:`deadband_study` repeats the
count for a range of dead bands (Figs. 11–14). :func:`predict_counts` and friends give the
expected counts of a Gaussian signal, exact for sampled data where that is possible.

Level grid
----------
``n_levels`` (odd, 11 on the TES-11) levels No. 1 … No. n; No. c = (n + 1)/2 is the centre
(No. 6 of 11) at ``centre`` (0 by default); level No. i is at ``centre + (i − c)·Δw``. Bands are the
intervals between neighbouring levels; the two outermost bands are open ([x_n, ∞) and
(−∞, x_1]). With ``level_units="sigma"`` the level width, dead band, centre and full scale are
given in units of the record's standard deviation.

Dead band (double slicers)
--------------------------
Each level has a pair of slicers [a_i, b_i]: [x_i − D/2, x_i + D/2] for
``deadband_position="centred"``, [x_i, x_i + D] for ``"above"``, [x_i − D, x_i] for ``"below"``.
The pair is passed upward when the signal, having last been below a_i, is next above b_i (it went
up through both slicers in succession); downward in mirror image. Between passages the level's
state (high/low) does not change, so the pair is a hysteresis (Schmitt trigger). With D = 0 both
slicers sit on the level and a passage is an ordinary crossing. With D = 0 and
``meter_insensitivity=True`` the meter's own insensitivity of 6 mV in ±1 V (0.3 % of the 2 V
full range) is used as the dead band: D = 0.003·2·``full_scale``, where ``full_scale`` is the
signal value that maps to the meter's 1 V input (default: the outermost level, (n − 1)/2·Δw).

Crossings on sampled data
-------------------------
Only samples are compared with slicers; nothing is interpolated. Slicer s is crossed between
samples k and k + 1 when x_k − s and x_{k+1} − s have opposite signs; a run of samples exactly on
the slicer is skipped (tie rule: a sample equal to a slicer crosses nothing and holds the state;
the crossing happens at the next sample strictly on the other side). A step that jumps over several
slicers crosses them all at that sample, in the order of the signal's motion. Before the record
first leaves a level's pair its state is undefined, and leaving it then is not a passage.
Consequently inserting samples between two samples that lie on the same side of every slicer, or
along a monotone path between them, changes no event count.

The seven counts (Appendix B)
-----------------------------
1. ``time_above``: seconds with the signal above x_i (levels No. c … n) or below x_i (No. 1 … c;
   the centre level is reported both ways). Each sample stands for Δt; a sample exactly on the level
   counts in neither. The dead band does not apply (Appendix B describes none for this count). The
   meter's counter numbering (time below level No. i on counter No. i − 1) is in column
   ``counter``; the time below level No. 1 has no counter on the TES-11 and is reported anyway.
2. ``level_crossing``: passages of each level's pair with negative slope (with a dead band: down
   through both slicers in succession).
3. ``maxima``: in band [x_i, x_{i+1}): the pair of level i passed upward at t1, then the signal
   below the upper slicer b_i at the first later sample t2, and level i + 1 not registered (its
   pair not passed upward) in [t1, t2). With D = 0: up through x_i and back down through x_i
   without reaching x_{i+1}. The band above the top level is open. A new maximum at level i needs
   a new upward passage of its pair, so small wiggles inside the dead band count once.
4. ``minima``: the mirror image, in band (x_{i−1}, x_i], with the lower slicer a_i and level i − 1.
5. ``peaks``: maxima in the bands above the centre level and minima in the bands below it, on one
   set of counters (the band just below the centre has no counter on the TES-11; reported anyway).
6. ``zero_crossing_extremes``: between an upward passage of the centre pair and the next downward
   one, the largest of the maxima (3) completed in that interval (t1 < t ≤ t2) is counted in its
   band; between a downward and the next upward passage, the smallest minimum. Excursions that are
   not closed by the end of the record are not counted.
7. ``amplitude_pos``: from one maximum (the sample it completes) to the next, the number of pairs
   passed upward (with a dead band, both slicers) is that rise's amplitude in levels; counts per
   amplitude 1 … n. ``amplitude_neg``: the mirror image between minima with downward passages.
   The first maximum (minimum) of the record has no predecessor and gives no amplitude.

Counts and rates
----------------
``count`` is the number of events (seconds for ``time_above``); ``rate_per_s`` is the count
divided by the record span (n − 1)·Δt (for ``time_above``: the fraction of samples). The
normalised form of Figs. 6–10 is N·σ/(ΣN·Δw) against w/σ, with N the count in a band (for
``time_above``: the time in the band between the level and the next level outward), ΣN the sum
over the distribution's bands, w the band centre (the level itself for ``level_crossing``; for the
open end bands the point Δw/2 beyond the last level; for amplitudes A·Δw). The σ used is stated in
column ``sigma_used``: by default each distribution's own σ (Table 3), as the report compares
shapes; ``"record"`` uses the record's standard deviation.

σ from each distribution (:meth:`CountResult.sigma`)
--------------------------------------------------
- ``time_above``: maximum likelihood of a normal law (μ, σ) from the band occupation times
  (grouped data, open end bands included exactly; no Sheppard correction needed).
- ``level_crossing``: Rice's law N(x) = N0·exp(−(x − μ)²/2σ²) fitted to the counts at the levels
  by Poisson quasi-likelihood (N0, μ, σ free). Unlike the second moment of the counts it does not
  shrink when the grid ends inside the distribution (±2.5σ at Δw = 0.5σ).
- ``maxima``, ``minima``, ``peaks``, ``zero_crossing_extremes``: σ of the normal law (μ, σ)
  fitted by maximum likelihood to the band counts, treated as grouped observations of the
  extremes; for maxima the likelihood is truncated to [x_1, ∞), the range the meter can record (a
  maximum needs an upward crossing of some level), for minima to (−∞, x_n]. Why this definition:
  TR-89 plots each normalised distribution against the unit Gaussian and prints one σ per
  distribution, so the σ is that of the Gaussian the histogram matches. For a broad-band signal
  (spectral width ε near 1, as the −5/3 gust) meter peaks spread like the signal and this σ is
  close to the signal's σ, as Table 3 found; for a narrow-band signal it is the spread of a
  Rayleigh-like peak distribution, which is not the signal's σ, and the plot shows that. μ is free
  because level-quantised maxima sit about Δw/2 above the crossings that form them. The
  alternative, σ implied by eq. (7) (peaks above x ≈ crossings of x), holds only above ≈ 2σ where a
  15 s record has few counts.
- ``amplitude_pos``, ``amplitude_neg``, ``amplitude`` (both pooled): the narrow-band range law,
  E[h²] = 8σ² for a Rayleigh-distributed rise h, with h = A·Δw: σ = Δw·sqrt(ΣN·A²/(8ΣN)). Exact
  for a narrow-band Gaussian with fine levels; low for broad-band signals, whose rises are small.
- ``amplitude_rise``: TR-89's convention. Appendix B calls the number of levels passed between
  two maxima the excursion's amplitude (振幅), so the rise A·Δw is taken as a Rayleigh amplitude,
  E[a²] = 2σ²: σ = Δw·sqrt(ΣN·A²/(2ΣN)), twice the range law. For a narrow-band Gaussian it
  gives 2σ; for the broad-band −5/3 gust, whose rises are about half a narrow-band one's, it is
  close to σ, as Table 3's amplitude column is (docs/tr89.md explains the choice).
A σ is NaN when fewer than three bands (levels) are occupied (amplitudes: when there are none).

Gaussian predictions
--------------------
- :func:`sampled_crossing_rate_per_s`: for any stationary Gaussian sequence the probability of a
  downward crossing of level x between consecutive samples is P(y_k > h, y_{k+1} < h) =
  2·T(h, sqrt((1 − ρ1)/(1 + ρ1))), h = (x − μ)/σ, T Owen's function, ρ1 the lag-one correlation
  (at h = 0: arccos(ρ1)/2π per sample). Exact for D = 0.
- :func:`rice_crossing_rate_per_s`: the continuous-time Rice rate ν0·exp(−h²/2), ν0 =
  sqrt(m2/m0) from a one-sided PSD (what eqs. 6 and 8 of TR-89 mean; the OCR's 1/√(2π) is wrong).
- :func:`predict_counts`: expected time above, level crossings, maxima, minima and peaks with any
  dead band, exact for a Gauss–Markov (AR(1)) sequence with the given ρ1 (Nyström solution of the
  meter's path patterns, no Monte Carlo). Time above is exact for any Gaussian, level crossings
  with D = 0 too. For other spectra the maxima (and dead-band crossings) are the Gauss–Markov
  approximation with the same ρ1 (which reproduces the D = 0 crossing rate exactly but not the
  fine structure of the path); the result says which rows are exact. Zero-crossing extremes and
  amplitudes are not predicted.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pandas as pd
import scipy.special

from pipeline.analysis import _counting_fit as fit
from pipeline.analysis._counting_markov import GaussMarkov
from pipeline.analysis._counting_meter import run_meter

__all__ = [
    "DEADBAND_POSITIONS",
    "DISTRIBUTIONS",
    "FIGURE_DISTRIBUTIONS",
    "CountPrediction",
    "CountResult",
    "DeadbandStudy",
    "count",
    "deadband_study",
    "lag_one_correlation",
    "lag_one_correlation_from_psd",
    "predict_counts",
    "predict_counts_from_psd",
    "predict_counts_from_signal",
    "rice_crossing_rate_per_s",
    "sampled_crossing_rate_per_s",
]

#: Distributions in the order of Appendix B (amplitude split into its two signs).
DISTRIBUTIONS: tuple[str, ...] = (
    "time_above",
    "level_crossing",
    "maxima",
    "minima",
    "peaks",
    "zero_crossing_extremes",
    "amplitude_pos",
    "amplitude_neg",
)
#: The distributions of TR-89 Figs. 6–10, in figure order.
FIGURE_DISTRIBUTIONS: tuple[str, ...] = (
    "time_above",
    "level_crossing",
    "maxima",
    "minima",
    "zero_crossing_extremes",
)
DEADBAND_POSITIONS: tuple[str, ...] = ("centred", "above", "below")
_DISTRIBUTION_WORDS = {
    "time_above": "Time above level",
    "level_crossing": "Level crossings",
    "maxima": "Maxima",
    "minima": "Minima",
    "peaks": "Maxima above, minima below centre",
    "zero_crossing_extremes": "Zero-crossing maxima",
    "amplitude_pos": "Amplitude, rises (+)",
    "amplitude_neg": "Amplitude, falls (−)",
}
_LEVEL_UNITS = ("signal", "sigma")
_INSENSITIVITY_FRACTION = 0.003  # 6 mV of the meter's 2 V (±1 V) range
_SIGMA_KEYS = (*DISTRIBUTIONS, "amplitude", "amplitude_rise")
_COLUMNS = (
    "distribution",
    "level_lo",
    "level_hi",
    "counter",
    "count",
    "rate_per_s",
    "band_count",
    "normalized",
    "w_over_sigma",
    "sigma_used",
)


# --------------------------------------------------------------------------------------------
# argument checks
# --------------------------------------------------------------------------------------------


def _record(x) -> np.ndarray:
    values = np.asarray(x, dtype=float)
    if values.ndim != 1 or values.size < 2:
        raise ValueError("x: expected a 1-D record of at least 2 samples")
    if not np.all(np.isfinite(values)):
        raise ValueError("x: all samples must be finite (no NaN or inf)")
    return values


def _positive(value, name: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a positive finite number, got {value!r}") from None
    if not (math.isfinite(number) and number > 0):
        raise ValueError(f"{name}: expected a positive finite number, got {value!r}")
    return number


def _non_negative(value, name: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a finite number ≥ 0, got {value!r}") from None
    if not (math.isfinite(number) and number >= 0):
        raise ValueError(f"{name}: expected a finite number ≥ 0, got {value!r}")
    return number


def _finite(value, name: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a finite number, got {value!r}") from None
    if not math.isfinite(number):
        raise ValueError(f"{name}: expected a finite number, got {value!r}")
    return number


def _choice(value, name: str, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        raise ValueError(f"{name}: expected one of {', '.join(allowed)}, got {value!r}")
    return value


def _n_levels(value) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ValueError(f"n_levels: expected an odd integer ≥ 1, got {value!r}")
    if value % 2 == 0:
        raise ValueError(f"n_levels: expected an odd integer ≥ 1 (a centre level), got {value!r}")
    return int(value)


def _flag(value, name: str) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise ValueError(f"{name}: expected True or False, got {value!r}")
    return bool(value)


def _grid(
    level_width: float, n_levels: int, centre: float, deadband: float, position: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    middle = (n_levels - 1) // 2
    levels = centre + (np.arange(n_levels) - middle) * level_width
    if position == "centred":
        return levels, levels - 0.5 * deadband, levels + 0.5 * deadband
    if position == "above":
        return levels, levels.copy(), levels + deadband
    return levels, levels - deadband, levels.copy()


def _ratio_or_nan(counts: np.ndarray, reference: float) -> np.ndarray:
    # no reference counts (a record without crossings): the ratio is undefined, not 0/0's warning
    counts = np.asarray(counts, dtype=float)
    if reference == 0:
        return np.full(counts.shape, np.nan)
    return counts / reference


def _readonly(values) -> np.ndarray:
    array = np.array(values)
    array.setflags(write=False)
    return array


# --------------------------------------------------------------------------------------------
# band tables shared by measured and predicted counts
# --------------------------------------------------------------------------------------------


def _band_rows(levels: np.ndarray, level_width: float) -> dict[str, dict[str, np.ndarray]]:
    """Per distribution: level_lo, level_hi, counter (0 = none), index into the per-level arrays,
    and the kind of array ('above', 'below', 'max', 'min', 'amp') each row reads."""
    n = levels.size
    c = (n - 1) // 2
    idx = np.arange(n)
    up_hi = np.append(levels[1:], np.inf)
    down_lo = np.insert(levels[:-1], 0, -np.inf)
    above_side = idx[c:]
    below_side = idx[: c + 1]
    rows: dict[str, dict[str, np.ndarray]] = {}
    rows["time_above"] = {
        "level_lo": np.concatenate([np.full(below_side.size, -np.inf), levels[above_side]]),
        "level_hi": np.concatenate([levels[below_side], np.full(above_side.size, np.inf)]),
        "band_lo": np.concatenate([down_lo[below_side], levels[above_side]]),
        "band_hi": np.concatenate([levels[below_side], up_hi[above_side]]),
        "counter": np.concatenate([below_side, above_side + 1]),
        "index": np.concatenate([below_side, above_side]),
        "kind": np.array(["below"] * below_side.size + ["above"] * above_side.size),
        "w": np.concatenate(
            [levels[below_side] - 0.5 * level_width, levels[above_side] + 0.5 * level_width]
        ),
    }
    rows["level_crossing"] = {
        "level_lo": levels.copy(),
        "level_hi": levels.copy(),
        "band_lo": levels.copy(),
        "band_hi": levels.copy(),
        "counter": idx + 1,
        "index": idx,
        "kind": np.array(["crossing"] * n),
        "w": levels.copy(),
    }
    rows["maxima"] = {
        "level_lo": levels.copy(),
        "level_hi": up_hi,
        "band_lo": levels.copy(),
        "band_hi": up_hi,
        "counter": idx + 1,
        "index": idx,
        "kind": np.array(["max"] * n),
        "w": levels + 0.5 * level_width,
    }
    rows["minima"] = {
        "level_lo": down_lo,
        "level_hi": levels.copy(),
        "band_lo": down_lo,
        "band_hi": levels.copy(),
        "counter": idx + 1,
        "index": idx,
        "kind": np.array(["min"] * n),
        "w": levels - 0.5 * level_width,
    }

    def split(min_counter: np.ndarray, kind_min: str, kind_max: str) -> dict[str, np.ndarray]:
        return {
            "level_lo": np.concatenate([down_lo[below_side], levels[above_side]]),
            "level_hi": np.concatenate([levels[below_side], up_hi[above_side]]),
            "band_lo": np.concatenate([down_lo[below_side], levels[above_side]]),
            "band_hi": np.concatenate([levels[below_side], up_hi[above_side]]),
            "counter": np.concatenate([min_counter, above_side + 1]),
            "index": np.concatenate([below_side, above_side]),
            "kind": np.array([kind_min] * below_side.size + [kind_max] * above_side.size),
            "w": np.concatenate(
                [levels[below_side] - 0.5 * level_width, levels[above_side] + 0.5 * level_width]
            ),
        }

    # Peaks: minima below the centre on counters No. 1 … c − 1; the band just below the centre
    # has no counter (counter No. c holds the maxima above it).
    peak_counters = below_side + 1
    peak_counters[-1] = 0
    rows["peaks"] = split(peak_counters, "min", "max")
    # Zero-crossing minima between x_{i−1} and x_i go on counter No. i − 1.
    rows["zero_crossing_extremes"] = split(below_side.copy(), "zc_min", "zc_max")
    amplitude = (idx + 1) * level_width
    for name, kind in (("amplitude_pos", "amp_pos"), ("amplitude_neg", "amp_neg")):
        rows[name] = {
            "level_lo": amplitude.copy(),
            "level_hi": amplitude.copy(),
            "band_lo": amplitude - 0.5 * level_width,
            "band_hi": amplitude + 0.5 * level_width,
            "counter": idx + 1,
            "index": idx,
            "kind": np.array([kind] * n),
            "w": amplitude.copy(),
        }
    return rows


def _sigma_argument(sigma) -> str | float | dict[str, float]:
    if isinstance(sigma, str):
        return _choice(sigma, "sigma", ("own", "record"))
    if isinstance(sigma, Mapping):
        # what sigma() returned: the own σ, computed once by a caller that needs them elsewhere
        missing = [key for key in _SIGMA_KEYS if key not in sigma]
        if missing or len(sigma) != len(_SIGMA_KEYS):
            raise ValueError(
                "sigma: a mapping must hold exactly the keys of CountResult.sigma() "
                f"({', '.join(_SIGMA_KEYS)})"
            )
        return {key: float(sigma[key]) for key in _SIGMA_KEYS}
    return _positive(sigma, "sigma")


# --------------------------------------------------------------------------------------------
# the meter
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class CountResult:
    """Counts of the emulated TES-11 meter on one record.

    Signal units are those of ``x`` (m/s for a gust). Per-level arrays have one entry per level
    No. 1 … n (index i − 1).

    Attributes
    ----------
    levels : numpy.ndarray
        Level values x_i [signal units].
    slicer_lo, slicer_hi : numpy.ndarray
        Lower and upper slicer of each level's pair [signal units].
    level_width : float
        Level spacing Δw [signal units].
    deadband : float
        Dead band D actually used (including the meter insensitivity if chosen) [signal units].
    deadband_position : str
        Where the pair lies: ``"centred"``, ``"above"`` or ``"below"`` the level.
    dt_s : float
        Sample interval [s].
    n_samples : int
        Number of samples in the record.
    sigma_record, mean_record : float
        Standard deviation and mean of the record [signal units].
    samples_above, samples_below : numpy.ndarray
        Samples strictly above / below each level.
    level_crossings : numpy.ndarray
        Downward passages of each level's pair.
    maxima, minima : numpy.ndarray
        Maxima in the band above each level, minima in the band below each level.
    zero_crossing_maxima, zero_crossing_minima : numpy.ndarray
        Largest maximum per positive excursion (band above level i, i ≥ centre) and smallest
        minimum per negative excursion (band below level i, i ≤ centre); zero elsewhere.
    amplitude_pos, amplitude_neg : numpy.ndarray
        Number of rises (falls) of amplitude A = 1 … n levels (index A − 1).
    """

    levels: np.ndarray
    slicer_lo: np.ndarray
    slicer_hi: np.ndarray
    level_width: float
    deadband: float
    deadband_position: str
    dt_s: float
    n_samples: int
    sigma_record: float
    mean_record: float
    samples_above: np.ndarray
    samples_below: np.ndarray
    level_crossings: np.ndarray
    maxima: np.ndarray
    minima: np.ndarray
    zero_crossing_maxima: np.ndarray
    zero_crossing_minima: np.ndarray
    amplitude_pos: np.ndarray
    amplitude_neg: np.ndarray

    @property
    def centre_index(self) -> int:
        """Index of the centre level (No. c = index + 1)."""
        return (self.levels.size - 1) // 2

    @property
    def duration_s(self) -> float:
        """Record span (n − 1)·Δt, the denominator of event rates [s]."""
        return (self.n_samples - 1) * self.dt_s

    @property
    def time_above_s(self) -> np.ndarray:
        """Time above each level, Δt per sample [s]."""
        return self.samples_above * self.dt_s

    @property
    def time_below_s(self) -> np.ndarray:
        """Time below each level, Δt per sample [s]."""
        return self.samples_below * self.dt_s

    def _values(self, kind: str) -> np.ndarray:
        return {
            "above": self.samples_above,
            "below": self.samples_below,
            "crossing": self.level_crossings,
            "max": self.maxima,
            "min": self.minima,
            "zc_max": self.zero_crossing_maxima,
            "zc_min": self.zero_crossing_minima,
            "amp_pos": self.amplitude_pos,
            "amp_neg": self.amplitude_neg,
        }[kind]

    def _table(self, name: str) -> dict[str, np.ndarray]:
        rows = _band_rows(self.levels, self.level_width)[name]
        counts = np.array(
            [self._values(k)[i] for k, i in zip(rows["kind"], rows["index"], strict=True)],
            dtype=float,
        )
        if name == "time_above":
            # Time in the band between the level and the next level outward.
            c = self.centre_index
            above = self.samples_above.astype(float)
            below = self.samples_below.astype(float)
            band_above = above[c:] - np.append(above[c + 1 :], 0.0)
            band_below = below[: c + 1] - np.insert(below[:c], 0, 0.0)
            band = np.concatenate([band_below, band_above]) * self.dt_s
            count_value = counts * self.dt_s
            rate = counts / self.n_samples
        else:
            band = counts
            count_value = counts
            rate = counts / self.duration_s
        return {**rows, "count": count_value, "rate_per_s": rate, "band_count": band}

    def sigma(self) -> dict[str, float]:
        """σ estimated from each distribution (TR-89 Table 3) [signal units].

        Returns
        -------
        dict
            Keys: the eight :data:`DISTRIBUTIONS`, ``"amplitude"`` (rises and falls pooled, range
            law) and ``"amplitude_rise"`` (pooled, each rise taken as an amplitude: TR-89).
            Estimators are defined in the module docstring; NaN when fewer than three bands
            (levels) are occupied, or for amplitudes when there are none.
        """
        return {key: self._fit(key)[1] for key in _SIGMA_KEYS}

    def location(self) -> dict[str, float]:
        """Mean μ of the normal law fitted with each σ of :meth:`sigma` [signal units].

        Returns
        -------
        dict
            Same keys as :meth:`sigma`; NaN for the amplitude distributions (no location).
        """
        return {key: self._fit(key)[0] for key in _SIGMA_KEYS}

    def _fit(self, name: str) -> tuple[float, float]:
        scale = self.level_width
        if name in ("amplitude_pos", "amplitude_neg", "amplitude", "amplitude_rise"):
            counts = (
                self.amplitude_pos + self.amplitude_neg
                if name in ("amplitude", "amplitude_rise")
                else self._values("amp_pos" if name == "amplitude_pos" else "amp_neg")
            )
            amplitude = np.arange(1, counts.size + 1) * scale
            if name == "amplitude_rise":
                return math.nan, fit.rayleigh_amplitude_sigma(amplitude, counts)
            return math.nan, fit.rayleigh_range_sigma(amplitude, counts)
        if name == "level_crossing":
            return fit.rice_fit(self.levels, self.level_crossings, scale)
        table = self._table(name)
        truncation = (-math.inf, math.inf)
        if name == "maxima":
            truncation = (float(self.levels[0]), math.inf)
        elif name == "minima":
            truncation = (-math.inf, float(self.levels[-1]))
        return fit.grouped_normal_fit(
            table["band_lo"], table["band_hi"], table["band_count"], scale, truncation
        )

    def to_pandas(self, sigma="own") -> pd.DataFrame:
        """One row per (distribution, band).

        Parameters
        ----------
        sigma : {"own", "record"} or float or mapping, optional
            σ of the normalisation N·σ/(ΣN·Δw) and of w/σ: each distribution's own σ from
            :meth:`sigma` (default, as TR-89 Figs. 6–10), the record's standard deviation, a
            given value, or the mapping :meth:`sigma` returned (the own σ without fitting them
            again) [signal units].

        Returns
        -------
        pandas.DataFrame
            Columns ``distribution``, ``level_lo``, ``level_hi`` (band or, for
            ``time_above``, the half line above/below the level; for ``level_crossing`` both the
            level; for amplitudes both A·Δw) [signal units], ``counter`` (TES-11 counter No.,
            <NA> where the meter has none), ``count`` (events; seconds for ``time_above``),
            ``rate_per_s`` (per second of record; fraction of time for ``time_above``) [1/s],
            ``band_count`` (N of the normalisation), ``normalized`` [-], ``w_over_sigma`` [-],
            ``sigma_used`` [signal units].
        """
        choice = _sigma_argument(sigma)
        own = choice if isinstance(choice, dict) else self.sigma() if choice == "own" else None
        frames = []
        for name in DISTRIBUTIONS:
            table = self._table(name)
            if own is not None:
                used = own["amplitude" if name.startswith("amplitude") else name]
            elif choice == "record":
                used = self.sigma_record
            else:
                used = choice
            band = table["band_count"]
            total = band.sum()
            with np.errstate(invalid="ignore", divide="ignore"):
                normalized = band * used / (total * self.level_width)
            frames.append(
                pd.DataFrame(
                    {
                        "distribution": name,
                        "level_lo": table["level_lo"],
                        "level_hi": table["level_hi"],
                        "counter": pd.array(
                            np.where(table["counter"] > 0, table["counter"], -1), dtype="Int64"
                        ),
                        "count": table["count"],
                        "rate_per_s": table["rate_per_s"],
                        "band_count": band,
                        "normalized": normalized,
                        "w_over_sigma": table["w"] / used,
                        "sigma_used": used,
                    }
                )
            )
        frame = pd.concat(frames, ignore_index=True)
        frame.loc[frame["counter"] < 0, "counter"] = pd.NA
        frame["distribution"] = frame["distribution"].astype("string")
        return frame[list(_COLUMNS)]

    def plot(self, distributions=DISTRIBUTIONS, sigma="own", unit: str = "m/s"):
        """TR-89 Figs. 6–10 and Appendix B: normalised distributions against w/σ with the
        Gaussian curve (the Rayleigh range density for amplitudes).

        Parameters
        ----------
        distributions : sequence of str, optional
            Which of :data:`DISTRIBUTIONS` to draw, one panel each (default: all seven of
            Appendix B, the amplitude in its two signs: eight panels, 2 × 4; Figs. 6–10 alone are
            :data:`FIGURE_DISTRIBUTIONS`).
        sigma : {"own", "record"} or float or mapping, optional
            σ of the normalisation, as in :meth:`to_pandas` [signal units].
        unit : str, optional
            Unit of the signal for the titles (``"m/s"`` for gusts).

        Returns
        -------
        matplotlib.figure.Figure
            Markers N·σ/(ΣN·Δw) [-] against w/σ [-]; the curve is the unit normal density
            φ(w/σ) (for amplitudes the Rayleigh range density (u/4)·exp(−u²/8)).
        """
        from matplotlib.figure import Figure

        names = list(distributions)
        for name in names:
            _choice(name, "distributions", DISTRIBUTIONS)
        if not names:
            raise ValueError("distributions: expected at least one of " + ", ".join(DISTRIBUTIONS))
        frame = self.to_pandas(sigma=sigma)
        # a grid without empty slots where the count allows it (8 → 2 × 4, 6 → 2 × 3, …)
        n_cols = next((c for c in (4, 3, 2) if len(names) % c == 0 and len(names) > c), None)
        n_cols = n_cols or min(4, len(names))
        n_rows = math.ceil(len(names) / n_cols)
        figure = Figure(figsize=(4.2 * n_cols, 3.4 * n_rows), layout="constrained")
        axes = np.atleast_1d(figure.subplots(n_rows, n_cols, squeeze=False)).ravel()
        u = np.linspace(-4.0, 4.0, 401)
        for ax, name in zip(axes, names, strict=False):
            rows = frame[frame["distribution"] == name]
            used = float(rows["sigma_used"].iloc[0])
            if name.startswith("amplitude"):
                finite = rows["w_over_sigma"].to_numpy(dtype=float)
                finite = finite[np.isfinite(finite)]
                ua = np.linspace(0.0, max(6.0, float(finite.max(initial=0.0))), 301)
                ax.plot(ua, ua / 4.0 * np.exp(-(ua**2) / 8.0), color="0.4", label="Rayleigh range")
            else:
                ax.plot(
                    u, np.exp(-0.5 * u**2) / math.sqrt(2 * math.pi), color="0.4", label="Gaussian"
                )
            ax.plot(rows["w_over_sigma"], rows["normalized"], "o", color="C0", label="meter")
            ax.set_title(f"{_DISTRIBUTION_WORDS.get(name, name)}, σ = {used:.3g} {unit}")
            ax.set_xlabel("amplitude A·Δw/σ [-]" if name.startswith("amplitude") else "w/σ [-]")
            ax.set_ylabel("N·σ/(ΣN·Δw) [-]")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize="small")
        for ax in axes[len(names) :]:
            ax.set_visible(False)
        figure.suptitle(
            f"Counting-meter distributions of a {self.duration_s:.4g} s record: level width "
            f"Δw = {self.level_width:.3g} {unit}, dead band D = {self.deadband:.3g} {unit} "
            f"({self.deadband_position}), σ fitted to each distribution"
        )
        return figure


def _resolve_grid(
    x: np.ndarray,
    level_width,
    n_levels,
    deadband,
    deadband_position,
    centre,
    level_units,
    meter_insensitivity,
    full_scale,
):
    n_levels = _n_levels(n_levels)
    level_width = _positive(level_width, "level_width")
    deadband = _non_negative(deadband, "deadband")
    deadband_position = _choice(deadband_position, "deadband_position", DEADBAND_POSITIONS)
    centre = _finite(centre, "centre")
    level_units = _choice(level_units, "level_units", _LEVEL_UNITS)
    meter_insensitivity = _flag(meter_insensitivity, "meter_insensitivity")
    if full_scale is not None:
        full_scale = _positive(full_scale, "full_scale")
    if level_units == "sigma":
        sigma = float(np.std(x))
        if not sigma > 0:
            raise ValueError("level_units: 'sigma' needs a record with non-zero spread")
        level_width *= sigma
        deadband *= sigma
        centre *= sigma
        if full_scale is not None:
            full_scale *= sigma
    if meter_insensitivity and deadband == 0.0:
        if full_scale is None:
            full_scale = max((n_levels - 1) // 2, 1) * level_width
        deadband = _INSENSITIVITY_FRACTION * 2.0 * full_scale
    return level_width, n_levels, deadband, deadband_position, centre


def count(
    x,
    dt_s: float,
    level_width: float,
    n_levels: int = 11,
    deadband: float = 0.0,
    deadband_position: str = "centred",
    centre: float = 0.0,
    level_units: str = "signal",
    meter_insensitivity: bool = False,
    full_scale: float | None = None,
) -> CountResult:
    """Run the TES-11 counting meter over a sampled record (all seven counts, TR-89 App. B).

    Parameters
    ----------
    x : array_like
        The record, 1-D, finite [signal units: m/s for a gust; any unit works].
    dt_s : float
        Sample interval [s].
    level_width : float
        Level spacing Δw [signal units, or σ with ``level_units="sigma"``].
    n_levels : int, optional
        Number of levels, odd (11 on the TES-11); the middle one is the centre level [-].
    deadband : float, optional
        Width D of each level's slicer pair [signal units, or σ]; 0 for none.
    deadband_position : {"centred", "above", "below"}, optional
        Pair [x − D/2, x + D/2], [x, x + D] or [x − D, x] around level x.
    centre : float, optional
        Value of the centre level No. c [signal units, or σ].
    level_units : {"signal", "sigma"}, optional
        Units of ``level_width``, ``deadband``, ``centre`` and ``full_scale``: signal units or
        multiples of the record's standard deviation.
    meter_insensitivity : bool, optional
        With ``deadband=0``, use the meter's insensitivity (0.3 % of its 2 V range) as the dead
        band, D = 0.006·``full_scale``; ignored when ``deadband > 0``.
    full_scale : float, optional
        Signal value mapped to the meter's 1 V input [signal units, or σ]; default the outermost
        level, (n_levels − 1)/2·Δw. Used only with ``meter_insensitivity``.

    Returns
    -------
    CountResult
        Counts, rates, normalised distributions (``to_pandas``), σ per distribution (``sigma``)
        and Figs. 6–10 (``plot``).

    Raises
    ------
    ValueError
        For a record that is not 1-D and finite, or an argument outside its allowed values.
    """
    values = _record(x)
    dt_s = _positive(dt_s, "dt_s")
    level_width, n_levels, deadband, deadband_position, centre = _resolve_grid(
        values,
        level_width,
        n_levels,
        deadband,
        deadband_position,
        centre,
        level_units,
        meter_insensitivity,
        full_scale,
    )
    levels, slicer_lo, slicer_hi = _grid(level_width, n_levels, centre, deadband, deadband_position)
    counts = run_meter(values, levels, slicer_lo, slicer_hi)
    return CountResult(
        levels=_readonly(levels),
        slicer_lo=_readonly(slicer_lo),
        slicer_hi=_readonly(slicer_hi),
        level_width=level_width,
        deadband=deadband,
        deadband_position=deadband_position,
        dt_s=dt_s,
        n_samples=int(values.size),
        sigma_record=float(np.std(values)),
        mean_record=float(np.mean(values)),
        samples_above=_readonly(counts.samples_above),
        samples_below=_readonly(counts.samples_below),
        level_crossings=_readonly(counts.level_crossings),
        maxima=_readonly(counts.maxima),
        minima=_readonly(counts.minima),
        zero_crossing_maxima=_readonly(counts.zero_crossing_maxima),
        zero_crossing_minima=_readonly(counts.zero_crossing_minima),
        amplitude_pos=_readonly(counts.amplitude_pos),
        amplitude_neg=_readonly(counts.amplitude_neg),
    )


# --------------------------------------------------------------------------------------------
# dead-band study (Figs. 11–14)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class DeadbandStudy:
    """Effect of the dead band on level crossings and maxima (TR-89 Figs. 11–14).

    (S) is the count without a dead band, (D) with dead band D. D is scaled by σ(S), the record's
    standard deviation.

    Attributes
    ----------
    deadband_over_sigma : numpy.ndarray
        D/σ(S) [-].
    deadband : numpy.ndarray
        D [signal units].
    sigma_reference : float
        σ(S), the record's standard deviation [signal units].
    level_width : float
        Δw [signal units].
    deadband_position : str
        ``"centred"``, ``"above"`` or ``"below"``.
    n_co : numpy.ndarray
        Downward passages of the centre level, N_co(D).
    sum_np : numpy.ndarray
        Total maxima over all bands, ΣN_p(D).
    sigma_c, sigma_p : numpy.ndarray
        σ from the level-crossing and the maxima distributions [signal units].
    n_co_s, sum_np_s, sigma_c_s, sigma_p_s : float
        The same without a dead band.
    """

    deadband_over_sigma: np.ndarray
    deadband: np.ndarray
    sigma_reference: float
    level_width: float
    deadband_position: str
    n_co: np.ndarray
    sum_np: np.ndarray
    sigma_c: np.ndarray
    sigma_p: np.ndarray
    n_co_s: float
    sum_np_s: float
    sigma_c_s: float
    sigma_p_s: float

    @property
    def n_co_ratio(self) -> np.ndarray:
        """N_co(D)/N_co(S) (Fig. 11) [-]."""
        return _ratio_or_nan(self.n_co, self.n_co_s)

    @property
    def sum_np_ratio(self) -> np.ndarray:
        """ΣN_p(D)/ΣN_p(S) (Fig. 12) [-]."""
        return _ratio_or_nan(self.sum_np, self.sum_np_s)

    @property
    def sigma_c_ratio(self) -> np.ndarray:
        """σ_c(D)/σ_c(S) (Fig. 13) [-]."""
        return self.sigma_c / self.sigma_c_s

    @property
    def sigma_p_ratio(self) -> np.ndarray:
        """σ_p(D)/σ_p(S) (Fig. 14) [-]."""
        return self.sigma_p / self.sigma_p_s

    def to_pandas(self) -> pd.DataFrame:
        """One row per dead band.

        Returns
        -------
        pandas.DataFrame
            ``deadband_over_sigma`` [-], ``deadband`` [signal units], ``n_co``, ``sum_np``,
            ``sigma_c``, ``sigma_p`` [signal units] and the four ratios to the values without a
            dead band [-].
        """
        with np.errstate(invalid="ignore", divide="ignore"):
            return pd.DataFrame(
                {
                    "deadband_over_sigma": self.deadband_over_sigma,
                    "deadband": self.deadband,
                    "n_co": self.n_co,
                    "sum_np": self.sum_np,
                    "sigma_c": self.sigma_c,
                    "sigma_p": self.sigma_p,
                    "n_co_ratio": self.n_co_ratio,
                    "sum_np_ratio": self.sum_np_ratio,
                    "sigma_c_ratio": self.sigma_c_ratio,
                    "sigma_p_ratio": self.sigma_p_ratio,
                }
            )

    def plot(self, unit: str = "m/s"):
        """TR-89 Figs. 11–14: the four ratios against D/σ(S).

        Parameters
        ----------
        unit : str, optional
            Unit of the signal for the title (``"m/s"`` for gusts).

        Returns
        -------
        matplotlib.figure.Figure
            Four panels, ratios [-] against D/σ(S) [-].
        """
        from matplotlib.figure import Figure

        figure = Figure(figsize=(9.0, 7.0), layout="constrained")
        axes = figure.subplots(2, 2, sharex=True).ravel()
        panels = (
            (self.n_co_ratio, "$N_{co(D)}/N_{co(S)}$ [-]", "Fig. 11: zero-level crossings"),
            (self.sum_np_ratio, "$ΣN_{p(D)}/ΣN_{p(S)}$ [-]", "Fig. 12: total maxima"),
            (self.sigma_c_ratio, "$σ_{c(D)}/σ_{c(S)}$ [-]", "Fig. 13: σ from level crossings"),
            (self.sigma_p_ratio, "$σ_{p(D)}/σ_{p(S)}$ [-]", "Fig. 14: σ from maxima"),
        )
        for ax, (values, label, title) in zip(axes, panels, strict=True):
            ax.plot(self.deadband_over_sigma, values, "o-", color="C0")
            ax.set_ylabel(label)
            ax.set_title(title)
            ax.grid(True, alpha=0.3)
        for ax in axes[2:]:
            ax.set_xlabel("$D/σ_{(S)}$ [-]")
        for ax in axes[:2]:
            ax.set_ylim(bottom=0.0)
        figure.suptitle(
            f"dead band {self.deadband_position}, Δw = {self.level_width:.3g} {unit}, "
            f"σ(S) = {self.sigma_reference:.3g} {unit}"
        )
        return figure


def deadband_study(
    x,
    dt_s: float,
    level_width: float,
    deadband_over_sigma=None,
    n_levels: int = 11,
    deadband_position: str = "centred",
    centre: float = 0.0,
    level_units: str = "signal",
) -> DeadbandStudy:
    """Counts and σ against the dead band, D/σ from 0 to 1 (TR-89 Figs. 11–14).

    Parameters
    ----------
    x : array_like
        The record, 1-D, finite [signal units].
    dt_s : float
        Sample interval [s].
    level_width : float
        Level spacing Δw [signal units, or σ with ``level_units="sigma"``].
    deadband_over_sigma : array_like, optional
        Dead bands D/σ(S) to evaluate [-], each ≥ 0; default 0, 0.1, …, 1.
    n_levels : int, optional
        Number of levels, odd [-].
    deadband_position : {"centred", "above", "below"}, optional
        Where each level's slicer pair lies, as in :func:`count`.
    centre : float, optional
        Value of the centre level [signal units, or σ].
    level_units : {"signal", "sigma"}, optional
        Units of ``level_width`` and ``centre``.

    Returns
    -------
    DeadbandStudy
        N_co, ΣN_p, σ_c, σ_p and their ratios to the values without a dead band.
    """
    values = _record(x)
    if deadband_over_sigma is None:
        deadband_over_sigma = np.linspace(0.0, 1.0, 11)
    ratios = np.atleast_1d(np.asarray(deadband_over_sigma, dtype=float))
    if ratios.ndim != 1 or ratios.size == 0 or not np.all(np.isfinite(ratios) & (ratios >= 0)):
        raise ValueError("deadband_over_sigma: expected a 1-D sequence of finite numbers ≥ 0")
    sigma_reference = float(np.std(values))
    if not sigma_reference > 0:
        raise ValueError("x: the dead-band study needs a record with non-zero spread")

    def run(deadband: float) -> tuple[float, float, float, float]:
        result = count(
            values,
            dt_s,
            level_width,
            n_levels=n_levels,
            deadband=deadband,
            deadband_position=deadband_position,
            centre=centre,
            level_units=level_units,
        )
        # the two σ the study reports (sigma() would fit all ten distributions)
        return (
            float(result.level_crossings[result.centre_index]),
            float(result.maxima.sum()),
            result._fit("level_crossing")[1],
            result._fit("maxima")[1],
        )

    # level_units applies to level_width and centre; D is always in units of σ(S).
    scale = 1.0 if level_units == "sigma" else sigma_reference
    reference = run(0.0)
    rows = np.array([reference if ratio == 0.0 else run(ratio * scale) for ratio in ratios])
    return DeadbandStudy(
        deadband_over_sigma=_readonly(ratios),
        deadband=_readonly(ratios * sigma_reference),
        sigma_reference=sigma_reference,
        level_width=float(level_width) * (sigma_reference if level_units == "sigma" else 1.0),
        deadband_position=deadband_position,
        n_co=_readonly(rows[:, 0]),
        sum_np=_readonly(rows[:, 1]),
        sigma_c=_readonly(rows[:, 2]),
        sigma_p=_readonly(rows[:, 3]),
        n_co_s=reference[0],
        sum_np_s=reference[1],
        sigma_c_s=reference[2],
        sigma_p_s=reference[3],
    )


# --------------------------------------------------------------------------------------------
# Gaussian predictions
# --------------------------------------------------------------------------------------------


def lag_one_correlation(x) -> float:
    """Lag-one autocorrelation ρ1 of a record, about its mean.

    Parameters
    ----------
    x : array_like
        The record, 1-D, finite [signal units].

    Returns
    -------
    float
        ρ1 = Σ (x_k − x̄)(x_{k+1} − x̄) / Σ (x_k − x̄)² [-].
    """
    values = _record(x)
    centred = values - values.mean()
    power = float(centred @ centred)
    if not power > 0:
        raise ValueError("x: lag-one correlation needs a record with non-zero spread")
    return float(centred[1:] @ centred[:-1]) / power


def _psd_arrays(f_hz, psd) -> tuple[np.ndarray, np.ndarray]:
    f_hz = np.asarray(f_hz, dtype=float)
    psd = np.asarray(psd, dtype=float)
    if f_hz.ndim != 1 or f_hz.size < 2 or psd.shape != f_hz.shape:
        raise ValueError("f_hz, psd: expected two 1-D arrays of the same length ≥ 2")
    if not (np.all(np.isfinite(f_hz)) and np.all(np.diff(f_hz) > 0) and f_hz[0] >= 0):
        raise ValueError("f_hz: expected finite, increasing, non-negative frequencies")
    if not (np.all(np.isfinite(psd)) and np.all(psd >= 0) and psd.any()):
        raise ValueError("psd: expected finite, non-negative densities, not all zero")
    return f_hz, psd


def lag_one_correlation_from_psd(f_hz, psd, dt_s: float) -> float:
    """Lag-one correlation of a process sampled at Δt, from its one-sided PSD.

    Parameters
    ----------
    f_hz : array_like
        Frequencies, increasing, ≥ 0 [Hz].
    psd : array_like
        One-sided power spectral density G(f) [(signal units)²/Hz].
    dt_s : float
        Sample interval [s].

    Returns
    -------
    float
        ρ1 = ∫ G(f) cos(2πfΔt) df / ∫ G(f) df (trapezoidal rule) [-]. Aliasing does not change
        it, so the PSD may be that of the continuous process or of the sampled one.
    """
    f_hz, psd = _psd_arrays(f_hz, psd)
    dt_s = _positive(dt_s, "dt_s")
    return float(
        np.trapezoid(psd * np.cos(2 * np.pi * f_hz * dt_s), f_hz) / np.trapezoid(psd, f_hz)
    )


def rice_crossing_rate_per_s(levels, f_hz, psd, mean: float = 0.0) -> np.ndarray:
    """Rice's crossing rate of levels (one direction) for a continuous Gaussian process.

    Parameters
    ----------
    levels : array_like
        Levels x [signal units].
    f_hz : array_like
        Frequencies, increasing, ≥ 0 [Hz].
    psd : array_like
        One-sided power spectral density G(f) [(signal units)²/Hz].
    mean : float, optional
        Mean of the process [signal units].

    Returns
    -------
    numpy.ndarray
        N(x) = ν0 exp(−(x − μ)²/2σ²), ν0 = sqrt(m2/m0), m_k = ∫ f^k G df [1/s]; ν0 equals
        (1/2π)·σ_ẋ/σ of TR-89 eqs. (6), (8).
    """
    f_hz, psd = _psd_arrays(f_hz, psd)
    mean = _finite(mean, "mean")
    m0 = np.trapezoid(psd, f_hz)
    m2 = np.trapezoid(f_hz**2 * psd, f_hz)
    levels = np.asarray(levels, dtype=float)
    return math.sqrt(m2 / m0) * np.exp(-0.5 * (levels - mean) ** 2 / m0)


def sampled_crossing_rate_per_s(
    levels, sigma: float, rho1: float, dt_s: float, mean: float = 0.0
) -> np.ndarray:
    """Exact crossing rate (one direction) of a stationary Gaussian sequence between samples.

    Parameters
    ----------
    levels : array_like
        Levels x [signal units].
    sigma : float
        Standard deviation of the sequence [signal units].
    rho1 : float
        Lag-one correlation, −1 < ρ1 < 1 [-].
    dt_s : float
        Sample interval [s].
    mean : float, optional
        Mean of the sequence [signal units].

    Returns
    -------
    numpy.ndarray
        P(x_k > x, x_{k+1} < x)/Δt = 2·T(h, sqrt((1 − ρ1)/(1 + ρ1)))/Δt, h = (x − μ)/σ [1/s];
        at h = 0 this is arccos(ρ1)/(2πΔt).
    """
    sigma = _positive(sigma, "sigma")
    rho1 = _finite(rho1, "rho1")
    if not -1.0 < rho1 < 1.0:
        raise ValueError(f"rho1: expected −1 < rho1 < 1, got {rho1!r}")
    dt_s = _positive(dt_s, "dt_s")
    mean = _finite(mean, "mean")
    h = (np.asarray(levels, dtype=float) - mean) / sigma
    ratio = math.sqrt((1.0 - rho1) / (1.0 + rho1))
    return 2.0 * scipy.special.owens_t(h, ratio) / dt_s


@dataclass(frozen=True, eq=False)
class CountPrediction:
    """Expected meter counts of a stationary Gaussian sequence (see :func:`predict_counts`).

    Attributes
    ----------
    levels, slicer_lo, slicer_hi : numpy.ndarray
        Levels and slicer pairs, as in :class:`CountResult` [signal units].
    level_width, deadband : float
        Δw and D [signal units].
    deadband_position : str
        ``"centred"``, ``"above"`` or ``"below"``.
    sigma, mean : float
        Standard deviation and mean of the sequence [signal units].
    rho1 : float
        Lag-one correlation [-].
    dt_s : float
        Sample interval [s].
    fraction_above, fraction_below : numpy.ndarray
        Expected fraction of samples above / below each level [-].
    level_crossing_per_s, maxima_per_s, minima_per_s : numpy.ndarray
        Expected rates per level (band) [1/s].
    """

    levels: np.ndarray
    slicer_lo: np.ndarray
    slicer_hi: np.ndarray
    level_width: float
    deadband: float
    deadband_position: str
    sigma: float
    mean: float
    rho1: float
    dt_s: float
    fraction_above: np.ndarray
    fraction_below: np.ndarray
    level_crossing_per_s: np.ndarray
    maxima_per_s: np.ndarray
    minima_per_s: np.ndarray

    def to_pandas(self) -> pd.DataFrame:
        """One row per (distribution, band) for the predicted distributions.

        Returns
        -------
        pandas.DataFrame
            Columns ``distribution`` (``time_above``, ``level_crossing``, ``maxima``,
            ``minima``, ``peaks``), ``level_lo``, ``level_hi`` [signal units], ``counter``,
            ``rate_per_s`` (fraction of time for ``time_above``) [1/s] and ``exact``: True where
            the value is exact for any stationary Gaussian sequence, False where it is exact only
            for a Gauss–Markov (AR(1)) sequence.
        """
        tables = _band_rows(self.levels, self.level_width)
        values = {
            "above": self.fraction_above,
            "below": self.fraction_below,
            "crossing": self.level_crossing_per_s,
            "max": self.maxima_per_s,
            "min": self.minima_per_s,
        }
        frames = []
        for name in ("time_above", "level_crossing", "maxima", "minima", "peaks"):
            table = tables[name]
            rate = np.array(
                [values[k][i] for k, i in zip(table["kind"], table["index"], strict=True)]
            )
            exact = name == "time_above" or (name == "level_crossing" and self.deadband == 0.0)
            frames.append(
                pd.DataFrame(
                    {
                        "distribution": name,
                        "level_lo": table["level_lo"],
                        "level_hi": table["level_hi"],
                        "counter": pd.array(
                            np.where(table["counter"] > 0, table["counter"], -1), dtype="Int64"
                        ),
                        "rate_per_s": rate,
                        "exact": exact,
                    }
                )
            )
        frame = pd.concat(frames, ignore_index=True)
        frame.loc[frame["counter"] < 0, "counter"] = pd.NA
        frame["distribution"] = frame["distribution"].astype("string")
        return frame


def predict_counts(
    sigma: float,
    rho1: float,
    dt_s: float,
    level_width: float,
    n_levels: int = 11,
    deadband: float = 0.0,
    deadband_position: str = "centred",
    centre: float = 0.0,
    mean: float = 0.0,
) -> CountPrediction:
    """Expected meter counts of a stationary Gaussian sequence, exact for sampled AR(1) data.

    Parameters
    ----------
    sigma : float
        Standard deviation of the sequence [signal units].
    rho1 : float
        Lag-one correlation, 0 < ρ1 < 1 [-].
    dt_s : float
        Sample interval [s].
    level_width : float
        Level spacing Δw [signal units].
    n_levels : int, optional
        Number of levels, odd [-].
    deadband : float, optional
        Width D of each slicer pair [signal units].
    deadband_position : {"centred", "above", "below"}, optional
        Where each pair lies, as in :func:`count`.
    centre : float, optional
        Value of the centre level [signal units].
    mean : float, optional
        Mean of the sequence [signal units].

    Returns
    -------
    CountPrediction
        Fractions of time above/below each level (exact for any Gaussian), down-crossing rates
        (exact for any Gaussian when D = 0, via :func:`sampled_crossing_rate_per_s`), maxima and
        minima rates per band (exact for a Gauss–Markov sequence x_{k+1} = ρ1·x_k + noise; the
        Gauss–Markov approximation with the same ρ1 otherwise).
    """
    sigma = _positive(sigma, "sigma")
    rho1 = _finite(rho1, "rho1")
    if not 0.0 < rho1 < 1.0:
        raise ValueError(f"rho1: expected 0 < rho1 < 1, got {rho1!r}")
    dt_s = _positive(dt_s, "dt_s")
    mean = _finite(mean, "mean")
    n_levels = _n_levels(n_levels)
    level_width = _positive(level_width, "level_width")
    deadband = _non_negative(deadband, "deadband")
    deadband_position = _choice(deadband_position, "deadband_position", DEADBAND_POSITIONS)
    centre = _finite(centre, "centre")
    levels, slicer_lo, slicer_hi = _grid(level_width, n_levels, centre, deadband, deadband_position)

    h = (levels - mean) / sigma
    lo = (slicer_lo - mean) / sigma
    hi = (slicer_hi - mean) / sigma
    chain = GaussMarkov(rho1)
    if deadband == 0.0:
        crossings = sampled_crossing_rate_per_s(levels, sigma, rho1, dt_s, mean) * dt_s
    else:
        crossings = np.array([chain.crossings_per_step(a, b) for a, b in zip(lo, hi, strict=True)])
    upper_next = np.append(hi[1:], np.inf)
    maxima = np.array(
        [chain.maxima_per_step(a, b, bn) for a, b, bn in zip(lo, hi, upper_next, strict=True)]
    )
    # Minima are maxima of −y: pair [−b, −a], next level's slicer −a_{i−1}.
    lower_next = np.insert(lo[:-1], 0, -np.inf)
    minima = np.array(
        [chain.maxima_per_step(-b, -a, -an) for a, b, an in zip(lo, hi, lower_next, strict=True)]
    )
    return CountPrediction(
        levels=_readonly(levels),
        slicer_lo=_readonly(slicer_lo),
        slicer_hi=_readonly(slicer_hi),
        level_width=level_width,
        deadband=deadband,
        deadband_position=deadband_position,
        sigma=sigma,
        mean=mean,
        rho1=rho1,
        dt_s=dt_s,
        fraction_above=_readonly(scipy.special.ndtr(-h)),
        fraction_below=_readonly(scipy.special.ndtr(h)),
        level_crossing_per_s=_readonly(crossings / dt_s),
        maxima_per_s=_readonly(maxima / dt_s),
        minima_per_s=_readonly(minima / dt_s),
    )


def predict_counts_from_signal(
    x,
    dt_s: float,
    level_width: float,
    n_levels: int = 11,
    deadband: float = 0.0,
    deadband_position: str = "centred",
    centre: float = 0.0,
) -> CountPrediction:
    """:func:`predict_counts` with σ, mean and ρ1 taken from the record itself.

    Parameters
    ----------
    x : array_like
        The record, 1-D, finite [signal units].
    dt_s : float
        Sample interval [s].
    level_width : float
        Level spacing Δw [signal units].
    n_levels : int, optional
        Number of levels, odd [-].
    deadband : float, optional
        Width D of each slicer pair [signal units].
    deadband_position : {"centred", "above", "below"}, optional
        Where each pair lies.
    centre : float, optional
        Value of the centre level [signal units].

    Returns
    -------
    CountPrediction
        Expected counts of a Gaussian sequence with the record's σ, mean and lag-one correlation.
    """
    values = _record(x)
    return predict_counts(
        float(np.std(values)),
        lag_one_correlation(values),
        dt_s,
        level_width,
        n_levels=n_levels,
        deadband=deadband,
        deadband_position=deadband_position,
        centre=centre,
        mean=float(np.mean(values)),
    )


def predict_counts_from_psd(
    f_hz,
    psd,
    dt_s: float,
    level_width: float,
    n_levels: int = 11,
    deadband: float = 0.0,
    deadband_position: str = "centred",
    centre: float = 0.0,
    mean: float = 0.0,
) -> CountPrediction:
    """:func:`predict_counts` with σ² = ∫G df and ρ1 from a one-sided PSD.

    Parameters
    ----------
    f_hz : array_like
        Frequencies, increasing, ≥ 0 [Hz].
    psd : array_like
        One-sided power spectral density G(f) [(signal units)²/Hz].
    dt_s : float
        Sample interval of the record the meter sees [s].
    level_width : float
        Level spacing Δw [signal units].
    n_levels : int, optional
        Number of levels, odd [-].
    deadband : float, optional
        Width D of each slicer pair [signal units].
    deadband_position : {"centred", "above", "below"}, optional
        Where each pair lies.
    centre : float, optional
        Value of the centre level [signal units].
    mean : float, optional
        Mean of the process [signal units].

    Returns
    -------
    CountPrediction
        Expected counts of the sampled Gaussian process with that spectrum.
    """
    f_hz, psd = _psd_arrays(f_hz, psd)
    return predict_counts(
        math.sqrt(float(np.trapezoid(psd, f_hz))),
        lag_one_correlation_from_psd(f_hz, psd, dt_s),
        dt_s,
        level_width,
        n_levels=n_levels,
        deadband=deadband,
        deadband_position=deadband_position,
        centre=centre,
        mean=mean,
    )
