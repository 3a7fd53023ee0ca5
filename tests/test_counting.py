"""Counting meter: ASTM E1049-85 worked examples, API contract, σ estimators, predictions."""

from __future__ import annotations

import inspect
import math
import re

import numpy as np
import pandas as pd
import pytest
import scipy.special
import scipy.stats
from matplotlib.figure import Figure

from pipeline.analysis import _counting_fit, counting

# --------------------------------------------------------------------------------------------
# ASTM E1049-85 (reapproved 2017), §5.1.1 level-crossing and §5.2.1 peak-counting examples
# --------------------------------------------------------------------------------------------

# The standard's level-crossing example history (turning points, unit levels, reference 0) and
# its count table.
ASTM_LEVEL_HISTORY = [
    -0.8, 1.3, 0.7, 3.4, 0.7, 2.5, -1.4, -0.5, -2.3, -2.2, -2.6, -2.4, -3.3, 1.5, 0.6, 3.4, -0.5
]  # fmt: skip
ASTM_LEVEL_COUNTS = {3: 2, 2: 3, 1: 5, 0: 2, -1: 2, -2: 1, -3: 1}

# The standard's peak-counting example history and its table (peaks above the reference, valleys
# below it, counted by value).
ASTM_PEAK_HISTORY = [
    0.0, 1.5, 0.5, 3.5, 0.5, 2.5, -1.5, -0.5, -2.5, -2.0, -2.7, -2.5, -3.5, 1.5, 0.5, 3.5, -0.5
]  # fmt: skip
ASTM_PEAKS = {3.5: 2, 2.5: 1, 1.5: 2}
ASTM_VALLEYS = {-1.5: 1, -2.5: 1, -2.7: 1, -3.5: 1}


def astm_level_crossings(history):
    """ASTM's scheme with the TR-89 meter.

    ASTM counts positive-slope crossings of levels at or above the reference and negative-slope
    crossings of levels below it; the meter counts negative-slope passages at every level. A
    positive-slope crossing of x at level L is a negative-slope crossing of −x at −L, so the levels
    ≥ 0 are read from the meter run on −x. ASTM counts a level the history just reaches; the
    meter's tie rule needs strictly beyond, which no sample of the example violates.
    """
    history = np.asarray(history, dtype=float)
    down = counting.count(history, 1.0, 1.0)  # unit levels −5 … 5, D = 0
    up = counting.count(-history, 1.0, 1.0)
    table = {}
    for level, n_down in zip(down.levels, down.level_crossings, strict=True):
        if level < 0:
            table[int(level)] = int(n_down)
    for level, n_up in zip(-up.levels, up.level_crossings, strict=True):
        if level >= 0:
            table[int(round(level))] = int(n_up)
    return {k: v for k, v in table.items() if v}


def densify(history, levels):
    """The same history with every crossed level and the midpoints inserted as samples."""
    samples = [history[0]]
    for a, b in zip(history[:-1], history[1:], strict=True):
        lo, hi = sorted((a, b))
        inside = [v for v in levels if lo <= v <= hi] + [0.5 * (a + b)]
        samples.extend(sorted(inside, reverse=b < a))
        samples.append(b)
    return np.array(samples)


def test_astm_level_crossing_example():
    assert astm_level_crossings(ASTM_LEVEL_HISTORY) == ASTM_LEVEL_COUNTS


def test_astm_level_crossing_example_with_samples_on_the_levels():
    """Samples exactly on a level cross nothing (tie rule); the counts stay the standard's."""
    dense = densify(ASTM_LEVEL_HISTORY, range(-5, 6))
    assert np.isin(np.arange(-3, 4), dense).all()
    assert astm_level_crossings(dense) == ASTM_LEVEL_COUNTS


def test_meter_levels_count_negative_slope_at_every_level():
    """The meter's own reading of the example: down-crossings at all levels, up − down ≤ 1."""
    history = np.asarray(ASTM_LEVEL_HISTORY)
    down = counting.count(history, 1.0, 1.0).level_crossings
    up = counting.count(-history, 1.0, 1.0).level_crossings[::-1]
    np.testing.assert_array_equal(down, [0, 0, 1, 1, 2, 2, 5, 3, 2, 0, 0])
    assert np.all(np.abs(up - down) <= 1)


def peak_table(result):
    """Counts of the peaks distribution keyed by band centre (finite bands)."""
    frame = result.to_pandas()
    rows = frame[(frame["distribution"] == "peaks") & (frame["count"] > 0)]
    centre = 0.5 * (rows["level_lo"] + rows["level_hi"])
    return {round(float(c), 2): int(n) for c, n in zip(centre, rows["count"], strict=True)}


def test_astm_peak_counting_example_with_levels_fine_enough_for_every_reversal():
    """Meter peaks are level-quantised: with Δw = 0.1 offset by 0.05 every reversal of the example
    crosses a level and each band holds one value, so the peaks distribution (maxima above the
    centre, minima below) is the standard's peak count."""
    result = counting.count(ASTM_PEAK_HISTORY, 1.0, 0.1, n_levels=81, centre=0.05)
    assert peak_table(result) == {**ASTM_PEAKS, **ASTM_VALLEYS}


def test_astm_peak_counting_example_with_unit_levels():
    """With unit levels the meter sees the peaks above the reference exactly as the standard
    (one per unit band) but merges the valleys −2.5, −2.7 and −3.5: the peaks between them
    (−2.0, −2.5) rise through no level, so the signal never comes back up through −2 or −3
    before reaching −4 < −3.5 < −3. Hence one minimum in (−4, −3] and none in (−3, −2]."""
    result = counting.count(ASTM_PEAK_HISTORY, 1.0, 1.0)
    table = peak_table(result)
    assert {k: v for k, v in table.items() if k > 0} == {1.5: 2, 2.5: 1, 3.5: 2}
    assert {k: v for k, v in table.items() if k < 0} == {-1.5: 1, -3.5: 1}


def test_zero_crossing_extremes_of_astm_history():
    """Largest peak / smallest valley between successive crossings of the centre (ASTM's
    mean-crossing peak counting). The centre level sits at 0.05, so the first sample (0.0) is
    below it and the first rise is an upward crossing: two closed positive excursions (largest
    peak 3.5 both times) and one closed negative one (−3.5); the final fall to −0.5 is not closed
    by the end of the record and is not counted."""
    result = counting.count(ASTM_PEAK_HISTORY, 1.0, 0.1, n_levels=81, centre=0.05)
    frame = result.to_pandas()
    rows = frame[(frame["distribution"] == "zero_crossing_extremes") & (frame["count"] > 0)]
    centre = np.round(0.5 * (rows["level_lo"] + rows["level_hi"]).to_numpy(), 2)
    assert dict(zip(centre, rows["count"], strict=True)) == {-3.5: 1, 3.5: 2}


def test_amplitudes_of_a_triangle_wave():
    """Six rises 0.5 → 4.5, each through levels 1 … 4; five falls back. Five maxima in [4, 5),
    five minima in (0, 1]; amplitudes pair consecutive extremes, so four of each, all of 4."""
    wave = np.tile([0.5, 4.5], 6)
    result = counting.count(wave, 1.0, 1.0)
    assert result.maxima[9] == 5 and result.maxima.sum() == 5
    assert result.minima[6] == 5 and result.minima.sum() == 5
    assert result.amplitude_pos[3] == 4 and result.amplitude_pos.sum() == 4
    assert result.amplitude_neg[3] == 4 and result.amplitude_neg.sum() == 4


def test_deadband_suppresses_wiggles_inside_the_pair():
    """A wiggle of 0.3 about level 1: counted without a dead band, not with D = 0.4 centred."""
    signal = np.array([0.0, 1.1, 0.9, 1.1, 0.9, 1.1, 0.0])
    plain = counting.count(signal, 1.0, 1.0)
    banded = counting.count(signal, 1.0, 1.0, deadband=0.4)
    assert plain.level_crossings[6] == 3 and plain.maxima[6] == 3
    assert banded.level_crossings[6] == 0 and banded.maxima[6] == 0
    # "above": pair [1, 1.4]; the signal never exceeds 1.4, so nothing registers at level 1.
    above = counting.count(signal, 1.0, 1.0, deadband=0.4, deadband_position="above")
    assert above.level_crossings[6] == 0
    # "below": pair [0.6, 1]: up through both, down through the upper slicer: one maximum. The
    # later wiggles never leave the pair downward, so no new maximum; one downward passage.
    below = counting.count(signal, 1.0, 1.0, deadband=0.4, deadband_position="below")
    assert below.level_crossings[6] == 1 and below.maxima[6] == 1


# --------------------------------------------------------------------------------------------
# result table
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def gaussian_result():
    rng = np.random.default_rng(1)
    x = np.convolve(rng.standard_normal(20000), np.ones(10) / math.sqrt(10), mode="valid")
    return counting.count(x, 0.01, 0.5)


def test_table_rows_columns_and_counters(gaussian_result):
    frame = gaussian_result.to_pandas()
    assert list(frame.columns) == [
        "distribution", "level_lo", "level_hi", "counter", "count", "rate_per_s",
        "band_count", "normalized", "w_over_sigma", "sigma_used",
    ]  # fmt: skip
    sizes = frame.groupby("distribution", sort=False).size()
    assert dict(sizes) == {
        "time_above": 12, "level_crossing": 11, "maxima": 11, "minima": 11, "peaks": 12,
        "zero_crossing_extremes": 12, "amplitude_pos": 11, "amplitude_neg": 11,
    }  # fmt: skip
    time = frame[frame["distribution"] == "time_above"]
    # Levels No. 1 … 6 below (counters 0 … 5, No. 0 does not exist), No. 6 … 11 above.
    assert time["counter"].isna().sum() == 1 and time["counter"].dropna().tolist() == [
        1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11
    ]  # fmt: skip
    peaks = frame[frame["distribution"] == "peaks"]
    assert peaks["counter"].isna().tolist() == [False] * 5 + [True] + [False] * 6
    zc = frame[frame["distribution"] == "zero_crossing_extremes"]
    assert zc["counter"].dropna().tolist() == [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]


def test_counts_rates_and_normalisation(gaussian_result):
    result = gaussian_result
    frame = result.to_pandas()
    time = frame[frame["distribution"] == "time_above"]
    above = time[np.isinf(time["level_hi"])]
    np.testing.assert_allclose(above["count"], result.samples_above[5:] * result.dt_s)
    np.testing.assert_allclose(above["rate_per_s"], result.samples_above[5:] / result.n_samples)
    # The band times partition the record (no sample sits exactly on a level here).
    assert time["band_count"].sum() == pytest.approx(result.n_samples * result.dt_s)
    crossing = frame[frame["distribution"] == "level_crossing"]
    np.testing.assert_allclose(
        crossing["rate_per_s"], result.level_crossings / ((result.n_samples - 1) * 0.01)
    )
    for name, rows in frame.groupby("distribution"):
        # Σ N·σ/(ΣN·Δw) · Δw/σ = 1 for every distribution.
        total = (rows["normalized"] * result.level_width / rows["sigma_used"]).sum()
        assert total == pytest.approx(1.0), name
    record = result.to_pandas(sigma="record")
    assert np.allclose(record["sigma_used"], result.sigma_record)
    fixed = result.to_pandas(sigma=2.0)
    np.testing.assert_allclose(
        fixed["w_over_sigma"] * 2.0, record["w_over_sigma"] * result.sigma_record
    )


def test_sigma_keys_and_values(gaussian_result):
    sigmas = gaussian_result.sigma()
    assert list(sigmas) == [*counting.DISTRIBUTIONS, "amplitude", "amplitude_rise"]
    assert sigmas["amplitude_rise"] == 2.0 * sigmas["amplitude"]  # E[a²] = 2σ² against E[h²] = 8σ²
    assert all(math.isfinite(v) and v > 0 for v in sigmas.values())
    # A short Gaussian record: time-above and crossings agree with the sample σ to a few %.
    assert sigmas["time_above"] == pytest.approx(gaussian_result.sigma_record, rel=0.05)
    locations = gaussian_result.location()
    assert math.isnan(locations["amplitude"]) and abs(locations["time_above"]) < 0.1


def test_sigma_is_nan_with_too_few_occupied_bands():
    result = counting.count([0.1, 0.2, 0.1, 0.2], 1.0, 1.0)
    sigmas = result.sigma()
    assert math.isnan(sigmas["level_crossing"]) and math.isnan(sigmas["time_above"])


def test_plots_are_figures_with_units(gaussian_result):
    figure = gaussian_result.plot()
    assert isinstance(figure, Figure)
    # all seven distributions of Appendix B (amplitude in its two signs), 2 × 4, no empty slot
    assert len(figure.axes) == 8 and all(ax.get_visible() for ax in figure.axes)
    assert all("[-]" in ax.get_xlabel() and "[-]" in ax.get_ylabel() for ax in figure.axes)
    figs_6_10 = gaussian_result.plot(distributions=counting.FIGURE_DISTRIBUTIONS, sigma="record")
    assert len([ax for ax in figs_6_10.axes if ax.get_visible()]) == 5
    with pytest.raises(ValueError, match="distributions"):
        gaussian_result.plot(distributions=["bogus"])


# --------------------------------------------------------------------------------------------
# options
# --------------------------------------------------------------------------------------------


def test_meter_insensitivity_and_full_scale():
    x = np.sin(np.linspace(0, 20, 500))
    default = counting.count(x, 0.01, 0.2, meter_insensitivity=True)
    # 6 mV of ±1 V: 0.003 · 2 · full scale, full scale = outermost level = 5 · 0.2.
    assert default.deadband == pytest.approx(0.006 * 1.0)
    given = counting.count(x, 0.01, 0.2, meter_insensitivity=True, full_scale=2.0)
    assert given.deadband == pytest.approx(0.012)
    explicit = counting.count(x, 0.01, 0.2, deadband=0.05, meter_insensitivity=True)
    assert explicit.deadband == 0.05
    np.testing.assert_allclose(default.slicer_hi - default.slicer_lo, 0.006)


def test_levels_in_units_of_sigma():
    x = 3.0 * np.sin(np.linspace(0, 30, 1000))
    scaled = counting.count(x, 0.01, 0.5, deadband=0.2, centre=0.1, level_units="sigma")
    sigma = float(np.std(x))
    plain = counting.count(x, 0.01, 0.5 * sigma, deadband=0.2 * sigma, centre=0.1 * sigma)
    np.testing.assert_allclose(scaled.levels, plain.levels)
    np.testing.assert_array_equal(scaled.maxima, plain.maxima)
    assert scaled.level_width == pytest.approx(0.5 * sigma)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"x": [1.0]}, "x"),
        ({"x": [[1.0, 2.0]]}, "x"),
        ({"x": [1.0, np.nan]}, "x"),
        ({"dt_s": 0.0}, "dt_s"),
        ({"dt_s": "fast"}, "dt_s"),
        ({"level_width": -1.0}, "level_width"),
        ({"n_levels": 10}, "n_levels"),
        ({"n_levels": 0}, "n_levels"),
        ({"n_levels": 11.0}, "n_levels"),
        ({"deadband": -0.1}, "deadband"),
        ({"deadband_position": "center"}, "deadband_position"),
        ({"centre": np.inf}, "centre"),
        ({"level_units": "m/s"}, "level_units"),
        ({"meter_insensitivity": 1}, "meter_insensitivity"),
        ({"full_scale": 0.0}, "full_scale"),
    ],
)
def test_bad_arguments_name_the_argument(kwargs, name):
    arguments = {"x": [0.0, 1.0, 0.0], "dt_s": 0.01, "level_width": 0.5, **kwargs}
    with pytest.raises(ValueError, match=rf"^{name}: ") as error:
        counting.count(**arguments)
    assert "\n" not in str(error.value)


def test_constant_records_and_bad_spectra_are_rejected():
    flat = np.zeros(10)
    with pytest.raises(ValueError, match="^level_units: "):
        counting.count(flat, 0.01, 0.5, level_units="sigma")
    with pytest.raises(ValueError, match="^x: "):
        counting.deadband_study(flat, 0.01, 0.5)
    with pytest.raises(ValueError, match="^x: "):
        counting.lag_one_correlation(flat)
    with pytest.raises(ValueError, match="^f_hz, psd: "):
        counting.rice_crossing_rate_per_s([0.0], [0.0, 1.0], [1.0])
    with pytest.raises(ValueError, match="^psd: "):
        counting.rice_crossing_rate_per_s([0.0], [0.0, 1.0], [0.0, 0.0])


def test_time_properties_and_full_scale_in_sigma_units():
    x = 2.0 * np.sin(np.linspace(0, 30, 1000))
    result = counting.count(
        x, 0.02, 0.5, level_units="sigma", meter_insensitivity=True, full_scale=3.0
    )
    assert result.deadband == pytest.approx(0.006 * 3.0 * np.std(x))
    np.testing.assert_allclose(result.time_above_s, result.samples_above * 0.02)
    np.testing.assert_allclose(result.time_below_s, result.samples_below * 0.02)
    assert result.duration_s == pytest.approx(999 * 0.02)


def test_prediction_arguments_are_checked():
    with pytest.raises(ValueError, match="^rho1: "):
        counting.predict_counts(1.0, 1.0, 0.01, 0.5)
    with pytest.raises(ValueError, match="^rho1: "):
        counting.sampled_crossing_rate_per_s([0.0], 1.0, -1.0, 0.01)
    with pytest.raises(ValueError, match="^f_hz: "):
        counting.lag_one_correlation_from_psd([1.0, 0.5], [1.0, 1.0], 0.01)
    with pytest.raises(ValueError, match="^deadband_over_sigma: "):
        counting.deadband_study([0.0, 1.0, -1.0], 0.01, 0.5, deadband_over_sigma=[-0.1])


# --------------------------------------------------------------------------------------------
# every public callable: parameters documented (with units), unknown keywords rejected
# --------------------------------------------------------------------------------------------


def public_callables():
    for name in counting.__all__:
        item = getattr(counting, name)
        if inspect.isfunction(item):
            yield name, item
        elif inspect.isclass(item):
            for method_name, method in vars(item).items():
                if inspect.isfunction(method) and not method_name.startswith("_"):
                    yield f"{name}.{method_name}", method


def documented_parameters(doc: str) -> dict[str, str]:
    section = re.search(r"^Parameters\n-+\n(.*?)(?=^[A-Z][a-z]+\n-+\n|\Z)", doc, re.S | re.M)
    entries: dict[str, str] = {}
    if not section:
        return entries
    current: list[str] = []
    for line in section.group(1).splitlines():
        match = re.match(r"^(\w[\w, ]*) :", line)
        if match:
            current = [n.strip() for n in match.group(1).split(",")]
            for n in current:
                entries[n] = line
        else:
            for n in current:
                entries[n] += line
    return entries


@pytest.mark.parametrize(("name", "function"), list(public_callables()))
def test_every_parameter_is_documented_with_a_unit(name, function):
    doc = inspect.getdoc(function)
    assert doc, name
    entries = documented_parameters(doc)
    for parameter in inspect.signature(function).parameters.values():
        if parameter.name == "self":
            continue
        assert parameter.name in entries, (name, parameter.name)
        text = entries[parameter.name]
        choice = "{" in text or "bool" in text or "str" in text or "sequence of str" in text
        assert choice or re.search(r"\[[^\]]+\]", text), (name, parameter.name, text)
    for attribute in getattr(function, "__dataclass_fields__", {}):
        assert attribute in doc


def test_dataclass_attributes_are_documented():
    for cls in (counting.CountResult, counting.DeadbandStudy, counting.CountPrediction):
        doc = inspect.getdoc(cls)
        for field in cls.__dataclass_fields__:
            assert re.search(rf"\b{field}\b", doc), (cls.__name__, field)


X = np.sin(np.linspace(0.0, 40.0, 400))


@pytest.mark.parametrize(
    "call",
    [
        lambda **kw: counting.count(X, 0.01, 0.5, **kw),
        lambda **kw: counting.deadband_study(X, 0.01, 0.5, deadband_over_sigma=[0.1], **kw),
        lambda **kw: counting.predict_counts(1.0, 0.9, 0.01, 0.5, n_levels=3, **kw),
        lambda **kw: counting.predict_counts_from_signal(X, 0.01, 0.5, n_levels=3, **kw),
        lambda **kw: counting.predict_counts_from_psd([0, 1, 2], [1, 1, 0], 0.01, 0.5, **kw),
        lambda **kw: counting.sampled_crossing_rate_per_s([0.0], 1.0, 0.5, 0.01, **kw),
        lambda **kw: counting.rice_crossing_rate_per_s([0.0], [0, 1, 2], [1, 1, 0], **kw),
        lambda **kw: counting.lag_one_correlation(X, **kw),
        lambda **kw: counting.lag_one_correlation_from_psd([0, 1, 2], [1, 1, 0], 0.01, **kw),
        lambda **kw: counting.count(X, 0.01, 0.5).to_pandas(**kw),
        lambda **kw: counting.count(X, 0.01, 0.5).plot(**kw),
        lambda **kw: counting.count(X, 0.01, 0.5).sigma(**kw),
    ],
)
def test_unknown_keywords_are_rejected(call):
    call()  # valid without the extra keyword
    with pytest.raises(TypeError):
        call(bogus_option=1)


# --------------------------------------------------------------------------------------------
# σ estimators on exact inputs
# --------------------------------------------------------------------------------------------


def test_grouped_normal_fit_recovers_exact_parameters():
    edges = np.array([-np.inf, *np.arange(-2.5, 2.6, 0.5), np.inf])
    probability = np.diff(scipy.stats.norm.cdf(edges, loc=0.2, scale=0.8))
    mean, sigma = _counting_fit.grouped_normal_fit(edges[:-1], edges[1:], probability, 0.5)
    assert mean == pytest.approx(0.2, abs=1e-6) and sigma == pytest.approx(0.8, rel=1e-6)
    # Truncated to the upper part of the grid (as for maxima).
    keep = edges[:-1] >= -1.0
    truncated = probability[keep] / probability[keep].sum()
    mean, sigma = _counting_fit.grouped_normal_fit(
        edges[:-1][keep], edges[1:][keep], truncated, 0.5, truncation=(-1.0, np.inf)
    )
    assert mean == pytest.approx(0.2, abs=1e-6) and sigma == pytest.approx(0.8, rel=1e-6)


def test_rice_fit_recovers_exact_parameters_on_a_short_grid():
    levels = np.arange(-2.5, 2.6, 0.5)
    counts = 1000.0 * np.exp(-0.5 * ((levels + 0.1) / 1.3) ** 2)
    mean, sigma = _counting_fit.rice_fit(levels, counts, 0.5)
    assert mean == pytest.approx(-0.1, abs=1e-6) and sigma == pytest.approx(1.3, rel=1e-6)
    # The second moment of the counts would be biased low by the ±1.9σ grid.
    moment = math.sqrt((counts * (levels + 0.1) ** 2).sum() / counts.sum())
    assert moment < 0.95 * 1.3


def test_rayleigh_range_sigma():
    assert _counting_fit.rayleigh_range_sigma([2.0], [7]) == pytest.approx(2.0 / math.sqrt(8))


# --------------------------------------------------------------------------------------------
# predictions: closed forms and internal consistency
# --------------------------------------------------------------------------------------------


def test_sampled_zero_crossing_rate_is_arccos_formula():
    rate = counting.sampled_crossing_rate_per_s([0.3], 2.0, 0.9, 0.01, mean=0.3)
    assert rate[0] == pytest.approx(math.acos(0.9) / (2 * math.pi * 0.01), rel=1e-12)


def test_sampled_rate_tends_to_rice_for_fine_sampling():
    f_hz = np.linspace(0.0, 20.0, 20001)
    psd = np.exp(-0.5 * (f_hz / 1.5) ** 2)  # smooth process, ν0 = 1.5 Hz
    levels = np.array([-1.0, 0.0, 2.0])
    sigma = math.sqrt(np.trapezoid(psd, f_hz))
    rho1 = counting.lag_one_correlation_from_psd(f_hz, psd, 0.001)
    sampled = counting.sampled_crossing_rate_per_s(levels, sigma, rho1, 0.001)
    rice = counting.rice_crossing_rate_per_s(levels, f_hz, psd)
    np.testing.assert_allclose(sampled, rice, rtol=2e-3)
    assert rice[1] == pytest.approx(1.5, rel=1e-3)


@pytest.mark.parametrize("rho1", [0.9, 0.999])
def test_markov_prediction_consistency(rho1):
    """Checks of the Nyström solution against closed forms and exact stationary identities; ρ1 =
    0.999 is a 100 Hz gust record (a narrow kernel, the banded solver)."""
    plain = counting.predict_counts(1.0, rho1, 0.01, 0.5)
    tiny = counting.predict_counts(1.0, rho1, 0.01, 0.5, deadband=1e-7)
    # The Nyström dead-band crossing rate tends to the closed form.
    np.testing.assert_allclose(tiny.level_crossing_per_s, plain.level_crossing_per_s, rtol=1e-5)
    # Stationary identity per band: maxima − minima = up-crossings below − up-crossings above.
    crossings = plain.level_crossing_per_s
    np.testing.assert_allclose(
        plain.maxima_per_s - np.append(plain.minima_per_s[1:], 0.0),
        crossings - np.append(crossings[1:], 0.0),
        rtol=1e-6,
        atol=1e-9,
    )
    # Every upward passage of the top pair ends a maximum in the open top band, for any D.
    banded = counting.predict_counts(1.0, rho1, 0.01, 0.5, deadband=0.3)
    assert banded.maxima_per_s[-1] == pytest.approx(banded.level_crossing_per_s[-1], rel=1e-6)
    assert banded.minima_per_s[0] == pytest.approx(banded.level_crossing_per_s[0], rel=1e-6)
    # Symmetry of a zero-mean process with centred pairs.
    np.testing.assert_allclose(banded.maxima_per_s, banded.minima_per_s[::-1], rtol=1e-9)
    np.testing.assert_allclose(plain.fraction_above, scipy.special.ndtr(-plain.levels))


def test_prediction_from_psd_and_from_signal():
    rho, dt_s = 0.8, 0.01
    f_hz = np.linspace(0.0, 50.0, 200001)
    # One-sided PSD of a unit-variance AR(1) sequence on [0, fs/2].
    psd = 2 * dt_s * (1 - rho**2) / np.abs(1 - rho * np.exp(-2j * np.pi * f_hz * dt_s)) ** 2
    from_psd = counting.predict_counts_from_psd(f_hz, psd, dt_s, 0.5, n_levels=5)
    direct = counting.predict_counts(1.0, rho, dt_s, 0.5, n_levels=5)
    assert from_psd.sigma == pytest.approx(1.0, rel=1e-6)
    assert from_psd.rho1 == pytest.approx(rho, rel=1e-6)
    np.testing.assert_allclose(from_psd.maxima_per_s, direct.maxima_per_s, rtol=1e-5)
    x = np.random.default_rng(0).standard_normal(1000)
    from_signal = counting.predict_counts_from_signal(x, dt_s, 0.5, n_levels=3)
    assert from_signal.sigma == pytest.approx(np.std(x))
    assert from_signal.rho1 == pytest.approx(counting.lag_one_correlation(x))
    table = from_signal.to_pandas()
    assert set(table["distribution"]) == {
        "time_above",
        "level_crossing",
        "maxima",
        "minima",
        "peaks",
    }
    assert table.loc[table["distribution"] == "level_crossing", "exact"].all()
    assert not table.loc[table["distribution"] == "maxima", "exact"].any()


# --------------------------------------------------------------------------------------------
# dead-band study
# --------------------------------------------------------------------------------------------


def test_deadband_study_structure_and_plot():
    rng = np.random.default_rng(2)
    x = np.cumsum(rng.standard_normal(5000)) * 0.05
    x -= x.mean()
    study = counting.deadband_study(x, 0.01, 0.5 * np.std(x))
    frame = study.to_pandas()
    assert len(frame) == 11 and frame["deadband_over_sigma"].iloc[-1] == 1.0
    assert frame.loc[0, "n_co_ratio"] == 1.0 and frame.loc[0, "sigma_c_ratio"] == 1.0
    np.testing.assert_allclose(frame["deadband"], frame["deadband_over_sigma"] * np.std(x))
    assert np.all(np.diff(frame["n_co"]) <= 0)  # nested pairs: never more passages
    figure = study.plot()
    assert isinstance(figure, Figure) and len(figure.axes) == 4
    assert all("[-]" in ax.get_ylabel() for ax in figure.axes)
    in_sigma = counting.deadband_study(x, 0.01, 0.5, level_units="sigma", deadband_over_sigma=[0.3])
    again = counting.deadband_study(x, 0.01, 0.5 * np.std(x), deadband_over_sigma=[0.3])
    assert in_sigma.n_co[0] == again.n_co[0] and in_sigma.sum_np[0] == again.sum_np[0]
    assert isinstance(frame, pd.DataFrame)
