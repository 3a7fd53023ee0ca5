"""TR-89's findings 1–7 as the study judges them.

:data:`CLAIMS` holds each claim with its pre-registered criteria (:class:`Criterion`, decisive
or not); :func:`verdict` decides from the criteria alone. Each :class:`Finding` carries what
was measured for every criterion, its basis — ``by_construction`` (:class:`BasisItem`: the
inputs that make part of it true regardless of the pipeline) and ``emergent`` (what could have
come out otherwise) — and the numbers. docs/tr89.md lists the criteria, word for word.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from pipeline.experiments.study.cases import (
    FRF_TEST_BAND_HZ,
    CaseResult,
    _band_rows,
    invalid_frequencies,
)
from pipeline.published import (
    TR89_SLOPE_RANGE,
)

#: The meteorological (Kolmogorov) slope and the one "then in use".
KOLMOGOROV_SLOPE = -5.0 / 3.0


OLD_SLOPE = -2.0


#: Bands of the findings [Hz]: finding 3 below 4 Hz, finding 4 above 6 Hz.
LOW_BAND_HZ = (0.5, 4.0)


HIGH_BAND_HZ = (6.0, 10.0)


BENDING_BAND_HZ = (5.5, 7.5)


_STATUS = ("reproduced", "partly reproduced", "not reproduced", "not evaluated")


@dataclass(frozen=True)
class Criterion:
    """One pre-registered test of a finding: written before any run, decided by numbers only.

    Attributes
    ----------
    key : str
        Identifier in ``study.json``.
    text : str
        The test in words, with its threshold.
    decisive : bool
        Failing it makes the finding "not reproduced" (else "partly reproduced").
    """

    key: str
    text: str
    decisive: bool = False


@dataclass(frozen=True)
class Claim:
    """A TR-89 finding as the study tests it: the claim and its pre-registered criteria.

    Attributes
    ----------
    number : int
        1–7.
    claim : str
        What TR-89 found.
    criteria : tuple of Criterion
        The tests the verdict is decided by (:func:`verdict`).
    """

    number: int
    claim: str
    criteria: tuple[Criterion, ...]

    def criterion(self, key: str) -> Criterion:
        """The criterion with this key.

        Parameters
        ----------
        key : str
            :attr:`Criterion.key`.
        """
        for criterion in self.criteria:
            if criterion.key == key:
                return criterion
        raise KeyError(key)


#: TR-89's findings 1–7 and the criteria each is judged by (docs/tr89.md, "Criteria"). The
#: verdict is :func:`verdict` of these and nothing else. Thresholds are set by the sampling
#: distribution of the statistic under the claim (15 s records of a Gaussian von Kármán field,
#: independent of the study's seeds: ``benchmarks/tr89_criteria_null.py``), so that a true claim
#: fails a criterion rarely (the false-failure rate is measured over seeds:
#: ``benchmarks/tr89_seed_robustness.py``).
CLAIMS: dict[int, Claim] = {
    1: Claim(
        1,
        "Gust PSD P_ww ∝ f^n with n = −1.6 … −1.8 over 0.5–10 Hz, 8-case mean −1.7, close to −5/3 "
        "(not −2); σ = 0.59 … 1.08 m/s depending on height.",
        (
            Criterion(
                "kolmogorov_inside",
                "−5/3 lies inside the 95 % interval of the inverse-variance mean slope",
                decisive=True,
            ),
            Criterion("minus_two_excluded", "−2 lies outside that interval"),
            Criterion(
                "scatter_consistent",
                "the sd of the case slopes over their expected standard error lies inside its "
                "95 % range under sampling alone",
            ),
        ),
    ),
    2: Claim(
        2,
        "P_aa has the same shape at every height, with a peak at 6–7 Hz (wing first bending).",
        (
            Criterion(
                "peak_in_every_case",
                "in every case the largest P_aa in 5.5–7.5 Hz is at least 2 × the geometric mean "
                "of its flanks (4–5 and 8.5–9.5 Hz)",
                decisive=True,
            ),
            Criterion(
                "same_shape",
                "the rms spread of the normalised ln P_aa between heights is at most 2 × what "
                "sampling alone gives",
            ),
        ),
    ),
    3: Claim(
        3,
        "Gain and phase do not depend on gust intensity or height below 4 Hz; the phase lags about "
        "π/2 at 6–7 Hz relative to 0.5 Hz.",
        (
            Criterion(
                "within_bounds_below_4hz",
                "over 1–4 Hz the 95 % Goodman regions of records from different heights overlap in "
                "at least 90 % of pairs × frequencies (TR-89's standard: no difference beyond the "
                "error bounds; identical airplanes overlap in 98–99 %)",
                decisive=True,
            ),
            Criterion(
                "homogeneous_below_4hz",
                "the stricter test: the complex responses of the heights agree over 1–4 Hz, "
                "Bonferroni-adjusted p of the between-heights test (Goodman variances, F reference) "
                "> 0.05",
            ),
            Criterion(
                "phase_lag_quarter_cycle",
                "the case-mean phase lag at the P_aa peak relative to 0.5 Hz lies within π/4 … 3π/4",
            ),
        ),
    ),
    4: Claim(
        4,
        "Above 6 Hz coherency falls sharply, R(f) grows, gain and phase scatter, and the gain "
        "peak at 6–7 Hz is far below sqrt(P_aa/P_ww); below 4 Hz coherency is high.",
        (
            Criterion(
                "coherency_falls",
                "in every case the mean γ² over 6–10 Hz is at least 0.2 below its mean over 0.5–4 Hz",
                decisive=True,
            ),
            Criterion(
                "r_grows",
                "in every case the median R over 6–10 Hz is at least twice that over 0.5–4 Hz "
                "(undefined R counted as 1)",
            ),
            Criterion(
                "gain_below_io",
                "at the 6–7 Hz peak of sqrt(P_aa/P_ww) the gain is at most 0.8 of it (case mean)",
            ),
            Criterion("coherent_below_4hz", "the case-mean γ² over 0.5–4 Hz is at least 0.8"),
        ),
    ),
    5: Claim(
        5,
        "Time-above-level and level-crossing distributions agree in shape and σ; the 15 s gust "
        "records are close to Gaussian.",
        (
            Criterion(
                "sigma_agree",
                "σ(level crossing)/σ(time above) lies within ±15 % in every case and within ±5 % "
                "on average (sd of one 15 s ratio for a Gaussian field: 0.048)",
            ),
            Criterion(
                "gaussian",
                "the records' pooled skewness and bias-corrected excess kurtosis lie within 3 "
                "standard errors of a Gaussian record's (Bartlett's variances from each record's "
                "own autocorrelation)",
                decisive=True,
            ),
        ),
    ),
    6: Claim(
        6,
        "Peak distributions agree with the gust distribution; peaks above a level ≈ level "
        "crossings above 1.5–2 σ (eq. 7); the zero-crossing-maximum distribution deviates and "
        "scatters between heights.",
        (
            Criterion(
                "peaks_agree",
                "the case means of σ(maxima)/σ(time above) and σ(minima)/σ(time above) lie within "
                "±15 % of 1",
                decisive=True,
            ),
            Criterion(
                "eq7_holds",
                "peaks beyond the levels ≥ 1.5 σ over the crossings of those levels, pooled over "
                "the cases, lies within 0.75 … 1.33",
            ),
            Criterion(
                "zero_crossing_deviates",
                "the rms deviation of σ(zero-crossing extremes)/σ(time above) from 1 is at least "
                "1.5 × that of the maxima (TR-89: 0.171 against 0.076)",
            ),
        ),
    ),
    7: Claim(
        7,
        "A dead band up to D ≈ 0.4 σ barely changes σ from level crossings and peaks, but the "
        "counts fall with D, both in the same way (Figs. 11–14).",
        (
            Criterion(
                "sigma_stable",
                "the case-mean σ_c and σ_p stay within 10 % of their no-dead-band values up to "
                "D = 0.4 σ",
            ),
            Criterion(
                "counts_fall",
                "both count ratios N_co(D)/N_co(S) and ΣN_p(D)/ΣN_p(S) are below 0.75 at D = 0.4 σ "
                "(TR-89: the counts are 'greatly affected')",
                decisive=True,
            ),
            Criterion(
                "alike",
                "the two count ratios differ by at most 0.15 on average over D = 0 … 1 σ",
            ),
        ),
    ),
}


@dataclass(frozen=True)
class CriterionResult:
    """A criterion of :data:`CLAIMS` with what the study measured for it.

    Attributes
    ----------
    criterion : Criterion
    passed : bool or None
        None when it could not be measured (e.g. no valid estimate at the peak).
    measured : str
        The numbers it was decided by, in words.
    """

    criterion: Criterion
    passed: bool | None
    measured: str

    def to_dict(self) -> dict:
        """Plain dict for JSON."""
        return {
            "key": self.criterion.key,
            "text": self.criterion.text,
            "decisive": self.criterion.decisive,
            "passed": self.passed,
            "measured": self.measured,
        }


def verdict(results: Sequence[CriterionResult]) -> str:
    """The verdict of a finding from its criteria alone.

    A decisive criterion failed → "not reproduced"; a decisive criterion not measurable →
    "not evaluated"; every criterion passed → "reproduced"; else "partly reproduced".

    Parameters
    ----------
    results : sequence of CriterionResult
    """
    if not results:
        return "not evaluated"
    if any(r.criterion.decisive and r.passed is False for r in results):
        return "not reproduced"
    if any(r.criterion.decisive and r.passed is None for r in results):
        return "not evaluated"
    if all(r.passed is True for r in results):
        return "reproduced"
    return "partly reproduced"


@dataclass(frozen=True)
class BasisItem:
    """A scenario input (or calibration) that makes part of a finding true by construction.

    Attributes
    ----------
    input : str
        The scenario key (``atmosphere.turbulence.model``) or ``calibration``.
    value : str
        Its value over the cases.
    effect : str
        What it makes true, and what the study measured of it.
    """

    input: str
    value: str
    effect: str

    def to_dict(self) -> dict:
        """Plain dict for JSON."""
        return {"input": self.input, "value": self.value, "effect": self.effect}


@dataclass(frozen=True)
class Finding:
    """One TR-89 finding, its verdict, the criteria behind it and its basis.

    Attributes
    ----------
    number : int
        1–7, as in the digest of TR-89's section 4.
    claim : str
        What TR-89 found.
    status : str
        ``"reproduced"``, ``"partly reproduced"``, ``"not reproduced"`` or ``"not evaluated"``:
        :func:`verdict` of :attr:`criteria`.
    evidence : str
        The simulation's numbers, in words.
    numbers : dict
        The same numbers for machines.
    criteria : tuple of CriterionResult
        The pre-registered criteria of :data:`CLAIMS` with what was measured.
    by_construction : tuple of BasisItem
        Inputs that make (part of) the finding true regardless of the pipeline.
    emergent : tuple of str
        What the pipeline measured that could have come out otherwise.
    """

    number: int
    claim: str
    status: str
    evidence: str
    numbers: dict = field(default_factory=dict)
    criteria: tuple[CriterionResult, ...] = ()
    by_construction: tuple[BasisItem, ...] = ()
    emergent: tuple[str, ...] = ()

    def __post_init__(self):
        if self.status not in _STATUS:
            raise ValueError(f"status must be one of {_STATUS}, got {self.status!r}")

    def to_dict(self) -> dict:
        """Plain dict for JSON."""
        return {
            "number": self.number,
            "claim": self.claim,
            "status": self.status,
            "criteria": [c.to_dict() for c in self.criteria],
            "by_construction": [b.to_dict() for b in self.by_construction],
            "emergent": list(self.emergent),
            "evidence": self.evidence,
            "numbers": self.numbers,
        }


def _judged(
    number: int,
    measured: dict[str, tuple[bool | None, str]],
    evidence: str,
    numbers: dict,
    basis: tuple[list[BasisItem], list[str]],
) -> Finding:
    claim = CLAIMS[number]
    results = tuple(
        CriterionResult(c, *measured.get(c.key, (None, "not measured"))) for c in claim.criteria
    )
    return Finding(
        number,
        claim.claim,
        verdict(results),
        evidence,
        numbers,
        results,
        tuple(basis[0]),
        tuple(basis[1]),
    )


def _not_evaluated(number: int, why: str) -> Finding:
    claim = CLAIMS[number]
    results = tuple(CriterionResult(c, None, why) for c in claim.criteria)
    return Finding(number, claim.claim, "not evaluated", why, criteria=results)


def _span(values, digits: int = 2, unit: str = "") -> str:
    """ "a … b" of finite values ("a" when they are equal), with an optional unit."""
    values = np.asarray([v for v in values if v is not None], dtype=float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return "–"
    lo, hi = f"{values.min():.{digits}f}", f"{values.max():.{digits}f}"
    text = lo if lo == hi else f"{lo} … {hi}"
    return f"{text} {unit}".rstrip()


def _nested(mapping: dict, dotted: str):
    value: Any = mapping
    for part in dotted.split("."):
        if not isinstance(value, dict) or part not in value:
            return None
        value = value[part]
    return value


def _input_text(value) -> str:
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_input_text(v)}" for k, v in value.items()) + "}"
    return str(value)


def input_values(cases: Sequence[CaseResult], dotted: str) -> str:
    """One scenario key over the cases: ``"von_karman (8 of 8)"`` or each value with its count.

    Parameters
    ----------
    cases : sequence of CaseResult
    dotted : str
        Key in the resolved scenario, e.g. ``"atmosphere.turbulence.model"``.
    """
    counts: dict[str, int] = {}
    for case in cases:
        text = _input_text(_nested(case.inputs, dotted))
        counts[text] = counts.get(text, 0) + 1
    if len(counts) == 1:
        (text,) = counts
        return f"{text} ({len(cases)} of {len(cases)})"
    return ", ".join(f"{text} ({n})" for text, n in counts.items())


def _slope_basis(cases, table, scatter) -> tuple[list[BasisItem], list[str]]:
    models = {c.turbulence.get("model") for c in cases}
    tails = {"von_karman": "−5/3", "dryden": "−2", "power_law": "its `slope`"}
    expected = table["expected_slope"] if "expected_slope" in table else []
    by_construction = [
        BasisItem(
            "atmosphere.turbulence.model",
            input_values(cases, "atmosphere.turbulence.model"),
            "the field's spectrum falls as f^"
            + "/".join(tails.get(m, "?") for m in sorted(m for m in models if m))
            + " above L_wΩ ≈ 1, so the slope in the band is the model's: the sampled field's "
            f"pseudo-true slope is {_span(expected, 3)}, the same fit of the true vane gust "
            f"gives {np.nanmean(table['slope_truth_vane']):.3f} on average",
        )
    ]
    emergent = [
        "that the gust reconstructed by eq. (1) from the simulated vane, gyro and accelerometer "
        "(their dynamics, noise and the drift high-pass) keeps the input's slope: chain shift "
        f"{scatter.mean_chain_shift:+.3f} ± {scatter.chain_shift_se:.3f}",
        f"the scatter of the {scatter.n_records} record slopes (sd {scatter.observed_sd:.3f} "
        f"against {scatter.expected_se:.3f} expected)",
    ]
    return by_construction, emergent


def _finding_1(table, ensemble, ensemble_t, scatter, cases) -> Finding:
    if ensemble is None:
        return _not_evaluated(1, "fewer than two cases ran")
    lo, hi = ensemble.ci95
    contains = bool(lo <= KOLMOGOROV_SLOPE <= hi)
    rejects_old = bool(not (lo <= OLD_SLOPE <= hi))
    sigmas = [c.sigma_mps.get("time_above", math.nan) for c in cases if c.ok]
    in_range = int(
        np.sum((table["slope"] >= TR89_SLOPE_RANGE[0]) & (table["slope"] <= TR89_SLOPE_RANGE[1]))
    )
    ratio = scatter.observed_sd / scatter.expected_se
    interval = f"[{lo:.3f}, {hi:.3f}]"
    measured = {
        "kolmogorov_inside": (contains, f"mean {ensemble.slope:.3f} {interval}"),
        "minus_two_excluded": (rejects_old, f"mean {ensemble.slope:.3f} {interval}"),
        "scatter_consistent": (
            scatter.consistent,
            f"sd ratio {ratio:.2f}, 95 % range {scatter.sd_ratio_interval[0]:.2f}–"
            f"{scatter.sd_ratio_interval[1]:.2f}",
        ),
    }
    evidence = (
        f"{len(table)} slopes from {table['slope'].min():.2f} to {table['slope'].max():.2f} "
        f"({in_range} inside TR-89's −1.8 … −1.6); inverse-variance mean {ensemble.slope:.3f} "
        f"{interval} (95 %), plain mean {ensemble_t.slope:.3f} "
        f"[{ensemble_t.ci95[0]:.3f}, {ensemble_t.ci95[1]:.3f}] (t); "
        f"−5/3 {'inside' if contains else 'outside'}, −2 {'excluded' if rejects_old else 'inside'}. "
        f"Scatter: sd {scatter.observed_sd:.3f} against {scatter.expected_se:.3f} expected for "
        f"records of this length (ratio {ratio:.2f}, 95 % range "
        f"{scatter.sd_ratio_interval[0]:.2f}–{scatter.sd_ratio_interval[1]:.2f}; Cochran "
        f"p = {scatter.cochran_p:.2f}). The true vane gust gives "
        f"{np.nanmean(table['slope_truth_vane']):.3f} on average; the measurement chain shifts "
        f"the slope by {scatter.mean_chain_shift:+.3f} ± {scatter.chain_shift_se:.3f}. σ (time "
        f"above level) {_span(sigmas)} m/s (TR-89 0.58 … 1.02)."
    )
    numbers = {
        "mean_slope": ensemble.slope,
        "mean_ci95": [lo, hi],
        "mean_slope_t": ensemble_t.slope,
        "mean_ci95_t": list(ensemble_t.ci95),
        "contains_kolmogorov": contains,
        "excludes_minus_2": rejects_old,
        "slope_min": float(table["slope"].min()),
        "slope_max": float(table["slope"].max()),
        "in_tr89_range": in_range,
        "scatter": scatter.to_dict(),
        "sigma_time_above_range_mps": (
            [float(np.nanmin(sigmas)), float(np.nanmax(sigmas))] if sigmas else [math.nan] * 2
        ),
    }
    return _judged(1, measured, evidence, numbers, _slope_basis(cases, table, scatter))


def _paa_peak(spectra: pd.DataFrame) -> tuple[float, float]:
    """Frequency of the largest P_aa in the bending band and its prominence over the flanks."""
    # a power that is not positive is no estimate (W2's negative side lobes, until the spectral
    # stage marks it invalid itself)
    band = _band_rows(spectra, BENDING_BAND_HZ)
    band = band[band["p_aa"] > 0]
    below = _band_rows(spectra, (4.0, 5.0))["p_aa"]
    above = _band_rows(spectra, (8.5, 9.5))["p_aa"]
    below, above = below[below > 0], above[above > 0]
    if band.empty or below.empty or above.empty:
        return math.nan, math.nan
    peak = band.loc[band["p_aa"].idxmax()]
    flank = math.sqrt(float(below.mean()) * float(above.mean()))
    return float(peak["f_hz"]), float(peak["p_aa"]) / flank


def _bending_basis(cases, frequencies, prominence, spread, expected):
    by_construction = [
        BasisItem(
            "airframe.bending_mode",
            input_values(cases, "airframe.bending_mode"),
            "the wing's first bending mode exists in the simulation because the scenario "
            "switches it on",
        )
    ]
    bent = [c for c in cases if c.bending]  # the runs' summary.json airframe.bending
    if bent:
        damping = [c.bending.get("damping_ratio", math.nan) for c in bent]
        widths = [c.bending.get("half_power_width_hz", math.nan) for c in bent]
        by_construction += [
            BasisItem(
                "airframe.bending_frequency_hz",
                input_values(cases, "airframe.bending_frequency_hz"),
                f"the peak's frequency is an input (found at {_span(frequencies, 1, 'Hz')})",
            ),
            BasisItem(
                "airframe.bending_damping_ratio",
                input_values(cases, "airframe.bending_damping_ratio") + f" → {_span(damping, 3)}",
                f"sets the peak's half-power width ({_span(widths, 2, 'Hz')}); derived, not "
                "typed in, when 'auto' (structural + the model's aerodynamic damping)",
            ),
        ]
    emergent = [
        "how far the modal peak stands over P_aa's flanks after the rigid response, the "
        f"spanwise gust and the instruments ({_span(prominence, 1)} ×)",
        "the similarity of the P_aa shapes between heights with different σ_w and L_w (spread "
        f"{spread:.2f} against {expected:.2f} from sampling)",
    ]
    return by_construction, emergent


def _finding_2(cases) -> Finding:
    usable = [c for c in cases if c.ok and c.spectra is not None]
    if len(usable) < 2:
        return _not_evaluated(2, "fewer than two cases ran")
    peaks = {c.name: _paa_peak(c.spectra) for c in usable}
    shapes: dict[str, list[np.ndarray]] = {}
    for case in usable:
        p_aa = _band_rows(case.spectra, (0.5, 10.0))["p_aa"].to_numpy(dtype=float)
        log_p = np.log(np.where(p_aa > 0, p_aa, np.nan))
        shapes.setdefault(case.height_label, []).append(log_p - np.nanmean(log_p))
    with warnings.catch_warnings():  # a frequency with no valid P_aa in a group is NaN there
        warnings.simplefilter("ignore", RuntimeWarning)
        group_means = np.array([np.nanmean(v, axis=0) for v in shapes.values()])
        spread = float(np.sqrt(np.nanmean((group_means - np.nanmean(group_means, axis=0)) ** 2)))
    n_groups = len(group_means)
    per_group = np.mean([len(v) for v in shapes.values()])
    n_dof = float(np.median([c.n_dof for c in usable]))
    # var ln P̂ ≈ 1/n for P̂ ~ P χ²_{2n}/2n; a group mean of k records, G groups about their mean
    expected = math.sqrt((n_groups - 1) / n_groups / (per_group * n_dof)) if n_groups > 1 else 0
    frequencies = np.array([p[0] for p in peaks.values()])
    prominence = np.array([p[1] for p in peaks.values()])
    measurable = bool(np.all(np.isfinite(prominence)))
    has_peak = bool(
        np.all(prominence >= 2.0) and np.all((frequencies >= 5.5) & (frequencies <= 7.5))
    )
    same_shape = bool(n_groups > 1 and spread <= 2.0 * expected)
    invalid = {c.name: invalid_frequencies(c.spectra_raw, BENDING_BAND_HZ) for c in usable}
    flagged = sorted(name for name, f in invalid.items() if f)
    evidence = (
        f"Largest P_aa in {BENDING_BAND_HZ[0]}–{BENDING_BAND_HZ[1]} Hz at "
        f"{_span(frequencies, 1, 'Hz')}, {_span(prominence, 1)} × the flanks (4–5 and "
        f"8.5–9.5 Hz; a peak needs ≥ 2 in every case). Shape: rms spread of ln P_aa between the "
        f"{n_groups} heights (each normalised over 0.5–10 Hz) {spread:.2f} against {expected:.2f} "
        f"from sampling alone."
    )
    if flagged:
        evidence += (
            " Not validly estimated in the bending band (spectral stage): "
            + "; ".join(
                f"{name} at {', '.join(f'{f:g}' for f in invalid[name])} Hz" for name in flagged
            )
            + "."
        )
    measured = {
        "peak_in_every_case": (
            has_peak if measurable else None,
            f"peaks at {_span(frequencies, 1, 'Hz')}, {_span(prominence, 1)} × the flanks",
        ),
        "same_shape": (same_shape, f"spread {spread:.2f} against {expected:.2f}"),
    }
    numbers = {
        "peak_hz": {k: v[0] for k, v in peaks.items()},
        "peak_prominence": {k: v[1] for k, v in peaks.items()},
        "shape_spread": spread,
        "shape_spread_expected": expected,
        "has_peak": has_peak,
        "same_shape": same_shape,
        "invalid_in_bending_band_hz": invalid,
        "bending_damping_ratio": {
            c.name: c.bending.get("damping_ratio") for c in usable if c.bending
        },
    }
    basis = _bending_basis(usable, frequencies, prominence, spread, expected)
    return _judged(2, measured, evidence, numbers, basis)


def phase_lag_rad(spectra: pd.DataFrame, f_hz: float, column: str = "phase_rad") -> float:
    """Phase at 0.5 Hz minus the phase at ``f_hz``, unwrapped from 0.5 Hz upwards [rad].

    Parameters
    ----------
    spectra : pandas.DataFrame
        A run's ``spectra.parquet``.
    f_hz : float
        Frequency of the lag (e.g. the bending peak) [Hz].
    column : str, optional
        ``"phase_rad"`` (estimate) or ``"phase_reference_rad"`` (the run's linear reference).
    """
    if column not in spectra or not np.isfinite(f_hz):
        return math.nan
    rows = _band_rows(spectra, (0.5, f_hz))
    phase = rows[column].to_numpy(dtype=float)
    if rows.empty or not np.all(np.isfinite(phase)):
        return math.nan
    unwrapped = np.unwrap(phase)
    return float(unwrapped[0] - unwrapped[-1])


def reference_gain_spread(cases, band_hz=FRF_TEST_BAND_HZ) -> float:
    """Largest (max − min)/mean between heights of the runs' linear reference gains in a band.

    The reference (``gain_reference`` in ``spectra.parquet``, written by the run stage when it
    linearises the airframe) is the exact response of the simulated airplane, so this is the
    height dependence the physics has, free of estimation error. NaN without references.

    Parameters
    ----------
    cases : sequence of CaseResult
    band_hz : (float, float), optional
        Band [Hz].
    """
    gains: dict[str, np.ndarray] = {}
    for case in cases:
        if case.ok and case.spectra is not None and "gain_reference" in case.spectra:
            gains[case.height_label] = _band_rows(case.spectra, band_hz)[
                "gain_reference"
            ].to_numpy()
    if len(gains) < 2 or len({g.size for g in gains.values()}) != 1:
        return math.nan
    stack = np.array(list(gains.values()))
    return float(np.nanmax((stack.max(axis=0) - stack.min(axis=0)) / stack.mean(axis=0)))


def _response_basis(cases, frf, reference_spread, mean_lag, reference_lags):
    by_construction = [
        BasisItem(
            "aircraft",
            input_values(cases, "aircraft"),
            "one airframe model (mass, aerodynamics, bending mode) at every height; only the "
            "air density, the airspeed and the gust field change, so the responses differ by "
            "that physics alone"
            + (
                f" (the linear references by up to {100 * reference_spread:.1f} % in gain over "
                f"{FRF_TEST_BAND_HZ[0]:g}–{FRF_TEST_BAND_HZ[1]:g} Hz)"
                if np.isfinite(reference_spread)
                else ""
            ),
        ),
        BasisItem(
            "flight.tas_mps",
            input_values(cases, "flight.tas_mps"),
            "the airspeed of each height (TR-89's true airspeeds)",
        ),
    ]
    emergent = [
        "whether 15 s Akaike estimates tell the heights apart (Bonferroni p = "
        f"{frf.p_between_adjusted:.3g})",
        f"the phase lag at the P_aa peak ({mean_lag:.2f} rad; linear reference "
        f"{np.nanmean(reference_lags) if np.any(np.isfinite(reference_lags)) else math.nan:.2f} "
        "rad): a property of the airframe model, not an input",
    ]
    return by_construction, emergent


def _finding_3(cases, frf, frf_normalised) -> Finding:
    if frf is None:
        return _not_evaluated(3, "fewer than two heights ran")
    usable = [c for c in cases if c.ok and c.spectra is not None]
    peaks = [_paa_peak(c.spectra)[0] for c in usable]
    lags = np.array([phase_lag_rad(c.spectra, f) for c, f in zip(usable, peaks, strict=True)])
    reference_lags = np.array(
        [
            phase_lag_rad(c.spectra, f, "phase_reference_rad")
            for c, f in zip(usable, peaks, strict=True)
        ]
    )
    with warnings.catch_warnings():  # every lag undefined (no valid estimate at the peak)
        warnings.simplefilter("ignore", RuntimeWarning)
        mean_lag = float(np.nanmean(lags))
    lag_ok = bool(math.pi / 4 <= mean_lag <= 3 * math.pi / 4) if np.isfinite(mean_lag) else None
    reference_spread = reference_gain_spread(usable)
    evidence = (
        f"Below 4 Hz ({frf.f_hz[0]:g}–{frf.f_hz[-1]:g} Hz, {frf.f_hz.size} frequencies, "
        f"{len(frf.groups)} heights): homogeneity of the complex response with Goodman's "
        f"variances (F reference), Bonferroni p = {frf.p_between_adjusted:.3g} "
        f"({'agree' if frf.agree else 'differ'} at 5 %); the two records of a height against "
        f"each other p = {frf.p_within_adjusted:.3g}; Goodman discs of records at different "
        f"heights overlap in {frf.pairs_overlapping} of {frf.pairs_tested} pairs × frequencies; "
        f"largest estimated gain spread between heights {100 * frf.max_gain_spread:.1f} %."
    )
    if np.isfinite(reference_spread):
        evidence += (
            f" The airframe's linear reference responses differ by at most "
            f"{100 * reference_spread:.1f} % in gain between the heights there."
        )
    if frf_normalised is not None:
        evidence += f" Divided by ρV (the quasi-steady scaling): p = {frf_normalised.p_between_adjusted:.3g}."
    evidence += (
        f" Phase lag at the 6–7 Hz P_aa peak relative to 0.5 Hz: {mean_lag:.2f} rad mean "
        f"({_span(lags)}; TR-89 ≈ π/2 = 1.57)"
    )
    if np.any(np.isfinite(reference_lags)):
        evidence += f", linear reference {np.nanmean(reference_lags):.2f} rad"
    evidence += "."
    overlap = frf.pairs_overlapping / frf.pairs_tested if frf.pairs_tested else math.nan
    measured = {
        "within_bounds_below_4hz": (
            bool(overlap >= 0.9) if np.isfinite(overlap) else None,
            f"{frf.pairs_overlapping} of {frf.pairs_tested} overlap ({100 * overlap:.0f} %)",
        ),
        "homogeneous_below_4hz": (
            frf.agree if np.isfinite(frf.p_between_adjusted) else None,
            f"p = {frf.p_between_adjusted:.3g}",
        ),
        "phase_lag_quarter_cycle": (lag_ok, f"mean lag {mean_lag:.2f} rad ({_span(lags)})"),
    }
    numbers = {
        "homogeneity": frf.to_dict(),
        "homogeneity_rho_v": frf_normalised.to_dict() if frf_normalised is not None else None,
        "reference_gain_spread": reference_spread,
        "phase_lag_rad": lags.tolist(),
        "phase_lag_reference_rad": reference_lags.tolist(),
        "phase_lag_mean_rad": mean_lag,
        "peak_hz": peaks,
    }
    basis = _response_basis(usable, frf, reference_spread, mean_lag, reference_lags)
    return _judged(3, measured, evidence, numbers, basis)


def coherency_bands(spectra: pd.DataFrame) -> dict[str, float]:
    """Coherency, R and gain/io-ratio summaries of one case in the low and high bands.

    Parameters
    ----------
    spectra : pandas.DataFrame
        A run's ``spectra.parquet`` (invalid estimates already NaN, :func:`valid_spectra`).

    Returns
    -------
    dict
        ``coherency_low``, ``coherency_high`` (means over 0.5–4 and 6–10 Hz) [-],
        ``rel_error_low``, ``rel_error_high`` (medians, undefined R counted as 1) [-],
        ``gain_over_io_at_peak`` (|Â|/sqrt(P_aa/P_ww) where the latter peaks in 5.5–7.5 Hz) [-],
        ``coherency_reference_low``, ``coherency_reference_high`` (the linear reference's, when
        the run has one) [-].
    """
    low, high = _band_rows(spectra, LOW_BAND_HZ), _band_rows(spectra, HIGH_BAND_HZ)
    bending = _band_rows(spectra, BENDING_BAND_HZ).dropna(subset=["io_ratio", "gain"])
    peak = bending.loc[bending["io_ratio"].idxmax()] if not bending.empty else None
    out = {
        "coherency_low": float(low["coherency"].mean()),
        "coherency_high": float(high["coherency"].mean()),
        "rel_error_low": float(low["rel_error"].fillna(1.0).median()),
        "rel_error_high": float(high["rel_error"].fillna(1.0).median()),
        "gain_over_io_at_peak": float(peak["gain"] / peak["io_ratio"])
        if peak is not None
        else math.nan,
    }
    if "coherency_reference" in spectra:
        out["coherency_reference_low"] = float(low["coherency_reference"].mean())
        out["coherency_reference_high"] = float(high["coherency_reference"].mean())
    return out


def _finding_4(cases) -> Finding:
    usable = [c for c in cases if c.ok and c.spectra is not None]
    if not usable:
        return _not_evaluated(4, "no case ran")
    bands = pd.DataFrame(
        [coherency_bands(c.spectra) for c in usable], index=[c.name for c in usable]
    )
    drop = bands["coherency_low"] - bands["coherency_high"]
    falls = bool(np.all(drop >= 0.2))
    grows = bool(np.all(bands["rel_error_high"] >= 2.0 * bands["rel_error_low"]))
    ratio = float(bands["gain_over_io_at_peak"].mean())
    below = bool(ratio <= 0.8) if np.isfinite(ratio) else None
    high_low = bool(bands["coherency_low"].mean() >= 0.8)
    evidence = (
        f"Mean γ² over 0.5–4 Hz {bands['coherency_low'].mean():.2f} "
        f"({_span(bands['coherency_low'])}), over 6–10 Hz {bands['coherency_high'].mean():.2f} "
        f"({_span(bands['coherency_high'])}); drop ≥ 0.2 in {int(np.sum(drop >= 0.2))} of "
        f"{len(bands)} cases. Median R {bands['rel_error_low'].mean():.2f} → "
        f"{bands['rel_error_high'].mean():.2f} (undefined R counted as 1). At the 6–7 Hz peak of "
        f"sqrt(P_aa/P_ww) the gain is {ratio:.2f} of it (= γ)."
    )
    if "coherency_reference_high" in bands:
        evidence += (
            f" The linear reference's coherency (the airframe and field alone, no estimation) is "
            f"{bands['coherency_reference_low'].mean():.2f} and "
            f"{bands['coherency_reference_high'].mean():.2f} in the two bands."
        )
    measured = {
        "coherency_falls": (falls, f"drop {_span(drop)}"),
        "r_grows": (
            grows,
            f"median R {_span(bands['rel_error_low'])} → {_span(bands['rel_error_high'])}",
        ),
        "gain_below_io": (below, f"gain / sqrt(P_aa/P_ww) {ratio:.2f}"),
        "coherent_below_4hz": (high_low, f"mean γ² {bands['coherency_low'].mean():.2f}"),
    }
    numbers = {"per_case": bands.to_dict(orient="index"), "falls": falls, "r_grows": grows,
               "gain_below_io": below, "coherency_high_below_4hz": high_low}  # fmt: skip
    by_construction = [
        BasisItem(
            "atmosphere.turbulence.spanwise_strips",
            input_values(usable, "atmosphere.turbulence.spanwise_strips"),
            "a 2-D isotropic field over the span: the gust the wing feels is partly not the one "
            "the vane measures, so the true coherency falls with frequency"
            + (
                f" (linear reference {bands['coherency_reference_low'].mean():.2f} over 0.5–4 Hz, "
                f"{bands['coherency_reference_high'].mean():.2f} over 6–10 Hz)"
                if "coherency_reference_high" in bands
                else ""
            ),
        ),
        BasisItem(
            "airframe.bending_mode",
            input_values(usable, "airframe.bending_mode"),
            "the mode is excited by the tip-weighted, least coherent part of the gust",
        ),
    ]
    emergent = [
        "the estimated coherency, R(f) and gain ratio of 15 s records (random and bias error of "
        f"the h = {int(usable[0].summary.get('spectral', {}).get('lags', 0) or 0)} estimate on top "
        "of the physics)"
    ]
    return _judged(4, measured, evidence, numbers, (by_construction, emergent))


def _finding_5(cases) -> Finding:
    usable = [c for c in cases if c.ok]
    if not usable:
        return _not_evaluated(5, "no case ran")
    ratio = np.array([c.sigma_mps["level_crossing"] / c.sigma_mps["time_above"] for c in usable])
    kurtosis = np.array([c.excess_kurtosis for c in usable])
    skewness = np.array([c.skewness for c in usable])
    pooled = {k: float(np.nanmean([c.gaussianity.get(k, math.nan) for c in usable]))
              for k in ("skewness", "excess_kurtosis", "kurtosis_bias")}  # fmt: skip
    # standard errors of the pooled means: per-record variances averaged, over the record count
    skew_se = math.sqrt(np.nanmean([c.gaussianity.get("skewness_se", math.nan) ** 2
                                    for c in usable]) / len(usable))  # fmt: skip
    kurt_se = math.sqrt(np.nanmean([c.gaussianity.get("kurtosis_se", math.nan) ** 2
                                    for c in usable]) / len(usable))  # fmt: skip
    z_skew = pooled["skewness"] / skew_se
    z_kurt = (pooled["excess_kurtosis"] - pooled["kurtosis_bias"]) / kurt_se
    finite = ratio[np.isfinite(ratio)]  # a σ needs three occupied bands
    agree = (
        bool(np.all(np.abs(finite - 1.0) <= 0.15) and abs(np.mean(finite) - 1.0) <= 0.05)
        if finite.size >= max(1, len(ratio) / 2)
        else None
    )
    gaussian = (
        bool(abs(z_skew) <= 3.0 and abs(z_kurt) <= 3.0)
        if np.isfinite(z_skew) and np.isfinite(z_kurt)
        else None
    )
    mean_ratio = float(np.mean(finite)) if finite.size else math.nan
    largest = float(np.max(np.abs(finite - 1))) if finite.size else math.nan
    evidence = (
        f"σ(level crossing)/σ(time above level) {_span(ratio, 3)}, mean {mean_ratio:.3f} "
        f"({finite.size} of {ratio.size} cases with both σ; largest deviation "
        f"{100 * largest:.1f} %; TR-89 Table 3: "
        f"0.90 … 1.06). Records: skewness {_span(skewness)}, excess kurtosis {_span(kurtosis)}; "
        f"pooled over the {len(usable)} records skewness {pooled['skewness']:+.2f} ± "
        f"{skew_se:.2f} (z = {z_skew:+.1f}), excess kurtosis {pooled['excess_kurtosis']:+.2f} "
        f"against {pooled['kurtosis_bias']:+.2f} expected of a Gaussian record of this length, "
        f"± {kurt_se:.2f} (z = {z_kurt:+.1f})."
    )
    measured = {
        "sigma_agree": (
            agree,
            f"ratios {_span(ratio, 3)}, mean {mean_ratio:.3f} ({finite.size} of {ratio.size})",
        ),
        "gaussian": (gaussian, f"z(skewness) {z_skew:+.1f}, z(kurtosis) {z_kurt:+.1f}"),
    }
    numbers = {"sigma_ratio": dict(zip([c.name for c in usable], ratio.tolist(), strict=True)),
               "skewness": skewness.tolist(), "excess_kurtosis": kurtosis.tolist(),
               "pooled": {**pooled, "skewness_se": skew_se, "kurtosis_se": kurt_se,
                          "skewness_z": z_skew, "kurtosis_z": z_kurt},
               "within_limits": agree}  # fmt: skip
    patchy = input_values(usable, "atmosphere.turbulence.patchy")
    by_construction = [
        BasisItem(
            "atmosphere.turbulence",
            input_values(usable, "atmosphere.turbulence.model") + "; patchy: " + patchy,
            "the synthesised field is a linear filter of Gaussian noise: the gust is Gaussian "
            "by construction unless patches modulate its σ; the record statistics test what the "
            "15 s record and the instruments leave of that",
        ),
        BasisItem(
            "calibration",
            "atmosphere.turbulence.sigma_w_mps "
            + input_values(usable, "atmosphere.turbulence.sigma_w_mps"),
            "σ_w was chosen so that a 15 s record's expected σ equals the mean of Table 3's "
            "time-above and level-crossing σ: agreement of those two columns with TR-89's values "
            "is the calibration, not a finding",
        ),
    ]
    emergent = [
        "that the meter emulation's level-crossing σ (Rice's law fitted to the crossings of "
        f"levels {input_values(usable, 'analysis.counting.level_width_mps')} m/s apart on the "
        f"sampled record) agrees with its time-above σ (ratios {_span(ratio, 3)})"
    ]
    return _judged(5, measured, evidence, numbers, (by_construction, emergent))


def peak_crossing_ratio(counts: pd.DataFrame, sigma_mps: float, from_sigma: float = 1.5):
    """Eq. (7): peaks beyond each level against the crossings of that level, for |x| ≥ 1.5σ.

    Parameters
    ----------
    counts : pandas.DataFrame
        A run's ``counts.parquet``.
    sigma_mps : float
        σ of the record [m/s].
    from_sigma : float, optional
        Lowest |level|/σ used [-].

    Returns
    -------
    (float, float)
        Σ peaks beyond the levels and Σ crossings of the levels (maxima above +x with
        crossings of +x, minima below −x with crossings of −x).
    """
    crossings = counts[counts["distribution"] == "level_crossing"]
    maxima = counts[counts["distribution"] == "maxima"]
    minima = counts[counts["distribution"] == "minima"]
    peaks = crossed = 0.0
    for level, crossing in zip(crossings["level_lo_mps"], crossings["count"], strict=True):
        if level >= from_sigma * sigma_mps:
            peaks += float(maxima.loc[maxima["level_lo_mps"] >= level - 1e-9, "count"].sum())
            crossed += float(crossing)
        elif level <= -from_sigma * sigma_mps:
            peaks += float(minima.loc[minima["level_hi_mps"] <= level + 1e-9, "count"].sum())
            crossed += float(crossing)
    return peaks, crossed


def _finding_6(cases) -> Finding:
    usable = [c for c in cases if c.ok and c.counts is not None]
    if len(usable) < 2:
        return _not_evaluated(6, "fewer than two cases ran")
    base = np.array([c.sigma_mps["time_above"] for c in usable])
    maxima = np.array([c.sigma_mps["maxima"] for c in usable]) / base
    minima = np.array([c.sigma_mps["minima"] for c in usable]) / base
    zero = np.array([c.sigma_mps["zero_crossing_extremes"] for c in usable]) / base
    pooled = np.sum([peak_crossing_ratio(c.counts, c.sigma_mps["time_above"]) for c in usable], 0)
    eq7 = pooled[0] / pooled[1] if pooled[1] > 0 else math.nan
    with warnings.catch_warnings():  # too few occupied bands leave NaN σ
        warnings.simplefilter("ignore", RuntimeWarning)
        mean_max, mean_min = float(np.nanmean(maxima)), float(np.nanmean(minima))
        rms_zero = float(np.sqrt(np.nanmean((zero - 1.0) ** 2)))
        rms_maxima = float(np.sqrt(np.nanmean((maxima - 1.0) ** 2)))
    measurable = min(np.isfinite(maxima).sum(), np.isfinite(minima).sum()) >= len(usable) / 2
    peaks_agree = (
        bool(abs(mean_max - 1) <= 0.15 and abs(mean_min - 1) <= 0.15) if measurable else None
    )
    eq7_holds = bool(0.75 <= eq7 <= 1.33) if np.isfinite(eq7) else None
    # "deviates strongly and scatters": rms deviation from 1 (bias and scatter together) at least
    # 1.5 × that of the maxima (TR-89's Table 3: 0.171 against 0.076)
    zero_worse = bool(rms_zero >= 1.5 * rms_maxima) if np.isfinite(rms_zero * rms_maxima) else None
    evidence = (
        f"σ/σ(time above): maxima {mean_max:.2f} ± {np.nanstd(maxima):.2f}, minima "
        f"{mean_min:.2f} ± {np.nanstd(minima):.2f}, zero-crossing extremes "
        f"{np.nanmean(zero):.2f} ± {np.nanstd(zero):.2f} (mean ± sd over cases; TR-89: maxima "
        f"1.00 ± 0.08, zero-crossing max 1.00 ± 0.19); rms deviation from 1: zero-crossing "
        f"{rms_zero:.3f} against maxima {rms_maxima:.3f} (TR-89 0.171 against 0.076; 'deviates "
        f"strongly' needs ≥ 1.5 ×). Eq. (7) pooled over levels ≥ 1.5 σ: "
        f"{pooled[0]:.0f} peaks beyond against {pooled[1]:.0f} crossings (ratio {eq7:.2f})."
    )
    measured = {
        "peaks_agree": (peaks_agree, f"maxima {mean_max:.2f}, minima {mean_min:.2f}"),
        "eq7_holds": (eq7_holds, f"{pooled[0]:.0f} peaks / {pooled[1]:.0f} crossings = {eq7:.2f}"),
        "zero_crossing_deviates": (
            zero_worse,
            f"{rms_zero:.3f} against {rms_maxima:.3f} ({rms_zero / rms_maxima:.2f} ×)",
        ),
    }
    numbers = {"maxima_ratio": maxima.tolist(), "minima_ratio": minima.tolist(),
               "zero_crossing_ratio": zero.tolist(), "rms_deviation_zero_crossing": rms_zero,
               "rms_deviation_maxima": rms_maxima, "eq7_peaks": pooled[0],
               "eq7_crossings": pooled[1], "eq7_ratio": eq7}  # fmt: skip
    by_construction = [
        BasisItem(
            "atmosphere.turbulence.model",
            input_values(usable, "atmosphere.turbulence.model"),
            "a Gaussian, broad-band field: for such a process the maxima spread about as the "
            "signal does (Rice), so part of the agreement follows from the input spectrum",
        )
    ]
    emergent = [
        "the meter emulation's maxima, minima and zero-crossing-extreme σ and the eq. (7) counts "
        "on the reconstructed gust (instrument filters and noise shape its fine structure)"
    ]
    return _judged(6, measured, evidence, numbers, (by_construction, emergent))


def _finding_7(table: pd.DataFrame, cases=()) -> Finding:
    if table.empty:
        return _not_evaluated(7, "no case ran")
    mean = table.groupby("deadband_over_sigma")[
        ["n_co_ratio", "sum_np_ratio", "sigma_c_ratio", "sigma_p_ratio"]
    ].mean()
    small = mean[mean.index <= 0.4 + 1e-9]
    with warnings.catch_warnings():  # a record too short for any σ leaves only NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        deviation = np.abs(small[["sigma_c_ratio", "sigma_p_ratio"]].to_numpy() - 1)
        sigma_dev = float(np.nanmax(deviation)) if np.any(np.isfinite(deviation)) else math.nan
        same_way = float(np.nanmean(np.abs(mean["n_co_ratio"] - mean["sum_np_ratio"])))
    at = mean.loc[mean.index[np.argmin(np.abs(mean.index - 0.4))]]
    stable = bool(sigma_dev <= 0.10) if np.isfinite(sigma_dev) else None
    counts_at = np.array([at["n_co_ratio"], at["sum_np_ratio"]], dtype=float)
    falls = bool(np.all(counts_at < 0.75)) if np.all(np.isfinite(counts_at)) else None
    alike = bool(same_way <= 0.15) if np.isfinite(same_way) else None
    evidence = (
        f"Case means up to D = 0.4 σ: σ_c and σ_p within {100 * sigma_dev:.1f} % of their "
        f"values without dead band. At D = 0.4 σ: N_co(D)/N_co(S) = {at['n_co_ratio']:.2f}, "
        f"ΣN_p(D)/ΣN_p(S) = {at['sum_np_ratio']:.2f}; the two count ratios differ by "
        f"{same_way:.2f} on average over D = 0 … {mean.index.max():g} σ."
    )
    measured = {
        "sigma_stable": (stable, f"largest deviation {100 * sigma_dev:.1f} %"),
        "counts_fall": (
            falls,
            f"N_co {at['n_co_ratio']:.2f}, ΣN_p {at['sum_np_ratio']:.2f} at D = 0.4 σ",
        ),
        "alike": (alike, f"mean difference {same_way:.2f}"),
    }
    numbers = {"sigma_deviation_to_0_4": sigma_dev, "n_co_ratio_0_4": float(at["n_co_ratio"]),
               "sum_np_ratio_0_4": float(at["sum_np_ratio"]), "count_ratio_difference": same_way,
               "mean_curves": mean.reset_index().to_dict(orient="list")}  # fmt: skip
    emergent = [
        "everything: the dead band acts in the meter emulation on the reconstructed gust; no "
        "input sets how σ or the counts respond to it (the gust's spectrum sets how many small "
        "wiggles a dead band removes)"
    ]
    return _judged(7, measured, evidence, numbers, ([], emergent))
