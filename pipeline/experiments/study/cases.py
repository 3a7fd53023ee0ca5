"""One case of a study: flown or read back, and what the study keeps of it.

:func:`run_case` flies a scenario and writes its run folder (the function worker processes run);
:func:`case_from_run_folder` reads a finished one back, and :func:`reusable_run_folder` says when
a rerun may do so. A :class:`CaseResult` holds only valid spectral estimates
(:func:`valid_spectra`). The study's tables of the cases are here too: slopes, Table 3
(:data:`TABLE3_COMPARISON`, calibrated columns labelled), dead band, 15 s segments, and the
inputs of the homogeneity test (:func:`case_frf_homogeneity`).
"""

from __future__ import annotations

import math
import time
import traceback
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import scipy.fft
import scipy.linalg
import scipy.optimize
import scipy.stats

from pipeline.experiments.study.statistics import (
    SEGMENT_S,
    FrfHomogeneity,
    RecordSigma,
    expected_whittle_slope,
    frf_homogeneity,
    gaussianity,
    record_sigma_statistics,
    response_variance,
    whittle_slope_stderr,
)
from pipeline.published import (
    TR89_TABLE3_MPS,
)

#: Band of the frequency-response homogeneity test [Hz]: the 0.5 Hz ordinate (r = 1, next to the
#: reflected end of the smoothing window, on the steep gust spectrum and the high-pass skirt)
#: scatters up to 1.9 × Goodman's prediction between seeds (docs/tr89.md), so it is left out.
FRF_TEST_BAND_HZ = (1.0, 4.0)


_SEGMENTS_MIN = 4  # a record is "long" when it holds at least this many segments


@dataclass(frozen=True)
class CaseResult:
    """What the study keeps of one case: its numbers, tables and where its run folder is.

    Attributes
    ----------
    name, source : str
        Scenario name and file.
    status : str
        ``"ok"`` or ``"failed"``.
    wall_time_s : float
        Run and run-folder writing on the worker [s].
    error, error_type : str or None
        One-line message and exception class of a failed case.
    run_dir : str or None
        The run folder.
    altitude_m, ground_elevation_m, tas_mps : float
        Flight condition [m, m, m/s].
    seed : int
        Scenario seed.
    duration_s, sample_rate_hz, sim_rate_hz : float
        Record length [s], recorder and simulation rates [Hz].
    turbulence : dict
        Resolved model, ``sigma_w_mps``, ``scale_length_m``, ``spanwise_strips``.
    airframe : dict
        The scenario's airframe-fidelity switches.
    highpass : dict or None
        The drift high-pass of the instruments (``order``, ``corner_hz``), None without one.
    air_density_kgpm3 : float
        Trim air density [kg/m³].
    slope_fit, truth_slope_fit : SlopeFit or None
        Slope of the reconstructed gust, and of the true gust at the vane (same estimator).
    expected_slope, expected_slope_stderr : float
        :func:`expected_whittle_slope` and :func:`whittle_slope_stderr` for the case [-].
    sigma_mps : dict
        σ from each counting distribution [m/s].
    sigma_record_mps : float
        Standard deviation of the reconstructed gust record [m/s].
    expected_sigma : RecordSigma or None
        :func:`record_sigma_statistics` for the case.
    skewness, excess_kurtosis : float
        Of the reconstructed gust record [-].
    spectra : pandas.DataFrame or None
        The run's ``spectra.parquet`` with every estimate the spectral stage marked invalid set to
        NaN (:func:`valid_spectra`): what the study's tables and findings use.
    spectra_raw : pandas.DataFrame or None
        The run's ``spectra.parquet`` as written (with its ``valid`` column, if any).
    n_dof : float
        Degrees of freedom of the spectra (interior) [-].
    confidence : float
        δ of R(f) [-].
    counts, deadband : pandas.DataFrame or None
        The run's ``counts.parquet`` and its dead-band study (Figs. 11–14).
    segments : pandas.DataFrame or None
        Per 15 s segment of a long record: slope, its se, σ of the segment, σ from time above
        level and from level crossings.
    summary : dict
        The run's ``summary.json`` content.
    inputs : dict
        The resolved scenario (every input, defaults filled in).
    scenario_hash : str
        Its content hash (:meth:`pipeline.scenario.Scenario.content_hash`).
    bending : dict
        The run's ``summary.json`` ``airframe.bending`` (damping used, its source, ...); empty
        without the mode.
    gaussianity : dict
        :func:`gaussianity` of the reconstructed gust record.
    reused : bool
        The case's run folder was reused from an earlier study run, not flown again.
    """

    name: str
    source: str
    status: str
    wall_time_s: float
    error: str | None = None
    error_type: str | None = None
    run_dir: str | None = None
    altitude_m: float = math.nan
    ground_elevation_m: float = math.nan
    tas_mps: float = math.nan
    seed: int = 0
    duration_s: float = math.nan
    sample_rate_hz: float = math.nan
    sim_rate_hz: float = math.nan
    turbulence: dict = field(default_factory=dict)
    airframe: dict = field(default_factory=dict)
    highpass: dict | None = None
    air_density_kgpm3: float = math.nan
    slope_fit: Any = None
    truth_slope_fit: Any = None
    expected_slope: float = math.nan
    expected_slope_stderr: float = math.nan
    sigma_mps: dict = field(default_factory=dict)
    sigma_record_mps: float = math.nan
    expected_sigma: RecordSigma | None = None
    skewness: float = math.nan
    excess_kurtosis: float = math.nan
    spectra: pd.DataFrame | None = None
    n_dof: float = math.nan
    confidence: float = math.nan
    counts: pd.DataFrame | None = None
    deadband: pd.DataFrame | None = None
    segments: pd.DataFrame | None = None
    summary: dict = field(default_factory=dict)
    spectra_raw: pd.DataFrame | None = None
    inputs: dict = field(default_factory=dict)
    scenario_hash: str = ""
    bending: dict = field(default_factory=dict)
    gaussianity: dict = field(default_factory=dict)
    reused: bool = False

    @property
    def ok(self) -> bool:
        """Whether the case ran."""
        return self.status == "ok"

    @property
    def invalid_hz(self) -> list[float]:
        """Frequencies whose estimates the spectral stage marked invalid [Hz]."""
        return invalid_frequencies(self.spectra_raw)

    @property
    def height_label(self) -> str:
        """``"580 m"``: the group of the case."""
        return f"{self.altitude_m:g} m"


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _segment_table(gust, dt_s, band_hz, method, tas_mps, level_width, n_levels, segment_s):
    from pipeline.analysis import counting, slope

    per_segment = int(round(segment_s / dt_s))
    rows = []
    for index in range(gust.size // per_segment):
        piece = gust[index * per_segment : (index + 1) * per_segment]
        fitted = slope.fit(piece, dt_s, band_hz=band_hz, method=method, tas_mps=tas_mps)
        sigmas = counting.count(piece, dt_s, level_width, n_levels=n_levels).sigma()
        rows.append(
            {
                "segment": index,
                "start_s": index * segment_s,
                "slope": fitted.slope,
                "stderr": fitted.stderr,
                "sigma_record_mps": float(np.std(piece)),
                "sigma_time_above_mps": sigmas["time_above"],
                "sigma_level_crossing_mps": sigmas["level_crossing"],
            }
        )
    return pd.DataFrame(rows)


def run_case(
    scenario_data: dict[str, Any], source: str, runs_dir: str, segment_s: float = SEGMENT_S
) -> CaseResult:
    """Run one scenario, write its run folder, and extract what the study needs.

    Takes plain data (a worker process builds the airplane itself). Any exception becomes a
    ``"failed"`` result with its one-line message; nothing is half written (the run folder is
    installed atomically by :func:`pipeline.outputs.runfolder.write_run_folder`).

    Parameters
    ----------
    scenario_data : dict
        Scenario mapping (validated again here).
    source : str
        Scenario file, for the report.
    runs_dir : str
        Folder that receives the run folder ``<runs_dir>/<name>/``.
    segment_s : float, optional
        Segment length for long records [s].

    Returns
    -------
    CaseResult
    """
    started = time.perf_counter()
    name = str(scenario_data.get("name", Path(source).stem))
    try:
        return _run_case(scenario_data, source, Path(runs_dir), segment_s, started)
    except Exception as exc:  # a failed case is a result of the study, not its crash
        return CaseResult(
            name=name,
            source=source,
            status="failed",
            wall_time_s=time.perf_counter() - started,
            error=_one_line(exc),
            error_type=type(exc).__name__,
            summary={"traceback": traceback.format_exc()},
        )


def _run_case(scenario_data, source, runs_dir, segment_s, started) -> CaseResult:
    from pipeline.experiments.gust import run_scenario
    from pipeline.outputs.runfolder import json_ready, write_run_folder
    from pipeline.scenario import parse_scenario

    scenario = parse_scenario(scenario_data).resolved()
    result = run_scenario(scenario)
    run_dir = write_run_folder(result, runs_dir / scenario.name)
    return _case_from_run(
        scenario,
        result.timeseries,
        json_ready(result.summary),
        result.tables["spectra"],
        result.tables["counts"],
        source,
        str(run_dir),
        time.perf_counter() - started,
        segment_s,
    )


#: Files a finished run folder holds (a study reuses it only then).
RUN_FOLDER_FILES = ("scenario.yaml", "summary.json", "timeseries.parquet", "spectra.parquet",
                    "counts.parquet")  # fmt: skip


def reusable_run_folder(run_dir, scenario_hash: str) -> bool:
    """Whether a run folder is a finished run of this resolved scenario by these versions.

    True when every file of :data:`RUN_FOLDER_FILES` is there, ``summary.json``'s
    ``scenario_hash`` equals ``scenario_hash`` (the content hash of the resolved scenario, as
    sweeps compare it) and its ``versions`` are the ones running now (another gustpipe, JSBSim
    or numerical library could give other numbers).

    Parameters
    ----------
    run_dir : str or pathlib.Path
        The case's run folder.
    scenario_hash : str
        :meth:`pipeline.scenario.Scenario.content_hash` of the case's resolved scenario.
    """
    import json

    from pipeline.results import versions

    run_dir = Path(run_dir)
    if not all((run_dir / name).is_file() for name in RUN_FOLDER_FILES):
        return False
    try:
        summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return (
        isinstance(summary, dict)
        and summary.get("scenario_hash") == scenario_hash
        and summary.get("versions") == versions()
    )


def case_from_run_folder(
    run_dir, source: str | None = None, segment_s: float = SEGMENT_S
) -> CaseResult:
    """Rebuild a study case from a run folder on disk (to re-analyse a study without flying).

    Parameters
    ----------
    run_dir : str or pathlib.Path
        A run folder (``scenario.yaml``, ``timeseries.parquet``, ``spectra.parquet``,
        ``counts.parquet``, ``summary.json``).
    source : str, optional
        Scenario file to name in the report; default the run folder's ``scenario.yaml``.
    segment_s : float, optional
        Segment length for long records [s].

    Returns
    -------
    CaseResult
    """
    import json

    from pipeline.scenario import load_scenario

    run_dir = Path(run_dir)
    scenario = load_scenario(run_dir / "scenario.yaml").resolved()
    summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    wall = float(sum(v for v in summary.get("wall_time_s", {}).values() if v is not None))
    return _case_from_run(
        scenario,
        pd.read_parquet(run_dir / "timeseries.parquet"),
        summary,
        pd.read_parquet(run_dir / "spectra.parquet"),
        pd.read_parquet(run_dir / "counts.parquet"),
        source or str(run_dir / "scenario.yaml"),
        str(run_dir),
        wall,
        segment_s,
    )


def _case_from_run(
    scenario, timeseries, summary, spectra, counts, source, run_dir, wall_time_s, segment_s
) -> CaseResult:
    from pipeline.analysis import counting, slope

    fs = scenario.sample_rate_hz
    dt_s = 1.0 / fs
    analysis = scenario.analysis
    tas = scenario.flight.tas_mps
    gust = timeseries["w_gust_est_mps"].to_numpy(dtype=float)
    # the run's own fit, repeated on the same record (the summary keeps no arrays)
    slope_fit = slope.fit(
        gust, dt_s, band_hz=analysis.slope_band_hz, method=analysis.slope_method, tas_mps=tas
    )
    truth_vane = timeseries["w_gust_vane_true_mps"].to_numpy(dtype=float)
    truth_fit = None  # calm air: the true gust is zero and has no slope to compare with
    if np.ptp(truth_vane) > 0.0:
        truth_fit = slope.fit(
            truth_vane,
            dt_s,
            band_hz=analysis.slope_band_hz,
            method=analysis.slope_method,
            tas_mps=tas,
        )
    c = analysis.counting
    deadband = counting.deadband_study(
        gust, dt_s, c.level_width_mps, n_levels=c.n_levels, deadband_position=c.deadband_position
    ).to_pandas()
    turbulence = scenario.atmosphere.turbulence
    turbulence_info: dict[str, Any] = {"model": "none"}
    expected_sigma = None
    expected = math.nan
    highpass = scenario.instruments.resolve().highpass
    hp_order = highpass.order if highpass is not None else 2
    hp_corner = highpass.corner_hz if highpass is not None else None
    if turbulence is not None and turbulence.model != "none":
        turbulence_info = {
            "model": turbulence.model,
            "sigma_w_mps": turbulence.sigma_w_mps,
            "scale_length_m": turbulence.scale_length_m,
            "spanwise_strips": turbulence.spanwise_strips,
        }
        if turbulence.model in ("von_karman", "dryden"):
            expected_sigma = record_sigma_statistics(
                turbulence.model,
                tas,
                turbulence.sigma_w_mps,
                turbulence.scale_length_m,
                scenario.duration_s,
                fs,
                hp_order,
                hp_corner,
                band_limit_hz=scenario.sim_rate_hz / 2.0,
                grid_dx_m=tas / scenario.sim_rate_hz,
            )
            expected = expected_whittle_slope(
                turbulence.model,
                tas,
                turbulence.scale_length_m,
                scenario.duration_s,
                fs,
                analysis.slope_band_hz,
                band_limit_hz=scenario.sim_rate_hz / 2.0,
                grid_dx_m=tas / scenario.sim_rate_hz,
            )
    segments = None
    if scenario.duration_s >= _SEGMENTS_MIN * segment_s:
        segments = _segment_table(
            gust,
            dt_s,
            analysis.slope_band_hz,
            analysis.slope_method,
            tas,
            c.level_width_mps,
            c.n_levels,
            segment_s,
        )
    return CaseResult(
        name=scenario.name,
        source=source,
        status="ok",
        wall_time_s=wall_time_s,
        run_dir=run_dir,
        altitude_m=scenario.flight.altitude_m,
        ground_elevation_m=scenario.flight.ground_elevation_m,
        tas_mps=tas,
        seed=scenario.seed,
        duration_s=scenario.duration_s,
        sample_rate_hz=fs,
        sim_rate_hz=scenario.sim_rate_hz,
        turbulence=turbulence_info,
        airframe=scenario.airframe.model_dump(mode="json"),
        highpass=None if highpass is None else {"order": hp_order, "corner_hz": hp_corner},
        air_density_kgpm3=float(summary["trim"].get("air_density_kgpm3", math.nan)),
        slope_fit=slope_fit,
        truth_slope_fit=truth_fit,
        expected_slope=expected,
        expected_slope_stderr=whittle_slope_stderr(scenario.duration_s, fs, analysis.slope_band_hz),
        sigma_mps={
            k: (math.nan if v is None else v) for k, v in summary["counting"]["sigma_mps"].items()
        },
        sigma_record_mps=float(np.std(gust)),
        expected_sigma=expected_sigma,
        skewness=float(scipy.stats.skew(gust)),
        excess_kurtosis=float(scipy.stats.kurtosis(gust)),
        spectra=valid_spectra(spectra),
        spectra_raw=spectra,
        n_dof=float(summary["spectral"]["n_dof"]),
        confidence=float(summary["spectral"]["confidence"]),
        counts=counts,
        deadband=deadband,
        segments=segments,
        summary=summary,
        inputs=scenario.to_dict(),
        scenario_hash=scenario.content_hash(),
        bending=dict((summary.get("airframe") or {}).get("bending") or {}),
        gaussianity=gaussianity([gust]),
    )


def table3_row(altitude_m: float) -> int | None:
    """The Table 3 row of a height (1520 m is printed as 1500), or None if no row is within 100 m.

    Parameters
    ----------
    altitude_m : float
        Altitude above sea level [m].
    """
    rows = np.array(sorted(TR89_TABLE3_MPS))
    nearest = int(rows[np.argmin(np.abs(rows - altitude_m))])
    return nearest if abs(nearest - altitude_m) <= 100.0 else None


def slope_table(cases: Sequence[CaseResult]) -> pd.DataFrame:
    """One row per case that ran: slope n with its interval, the truth's, the expectations.

    Parameters
    ----------
    cases : sequence of CaseResult
    """
    rows = []
    for case in cases:
        if not case.ok or case.slope_fit is None:
            continue
        fitted, truth = case.slope_fit, case.truth_slope_fit
        rows.append(
            {
                "case": case.name,
                "altitude_m": case.altitude_m,
                "seed": case.seed,
                "duration_s": case.duration_s,
                "slope": fitted.slope,
                "ci95_lo": fitted.ci95[0],
                "ci95_hi": fitted.ci95[1],
                "stderr": fitted.stderr,
                "slope_truth_vane": truth.slope if truth is not None else math.nan,
                "stderr_truth_vane": truth.stderr if truth is not None else math.nan,
                "chain_shift": fitted.slope - truth.slope if truth is not None else math.nan,
                "expected_slope": case.expected_slope,
                "expected_stderr": case.expected_slope_stderr,
                "band_lo_hz": fitted.band_hz[0],
                "band_hi_hz": fitted.band_hz[1],
            }
        )
    return pd.DataFrame(rows)


#: Table 3's columns as the study compares them: (σ key of the counting meter, TR-89's column,
#: heading, basis). The time-above and level-crossing σ are calibrated (σ_w is chosen so that a
#: 15 s record's expected σ is the mean of TR-89's two values); the amplitude column is shown in
#: both conventions, TR-89's first (docs/tr89.md, "The amplitude convention").
TABLE3_COMPARISON: tuple[tuple[str, str, str, str], ...] = (
    ("time_above", "time_above", "time above level (I)", "calibrated"),
    ("level_crossing", "level_crossing", "level crossing", "calibrated"),
    ("maxima", "maxima", "maxima", "emergent"),
    ("minima", "minima", "minima", "emergent"),
    ("zero_crossing_extremes", "zero_crossing_extremes", "zero-crossing max", "emergent"),
    ("amplitude_rise", "amplitude", "amplitude (rise as amplitude, TR-89's)", "emergent"),
    ("amplitude", "amplitude", "amplitude (rise as range)", "other convention"),
)


def sigma_table(cases: Sequence[CaseResult]) -> pd.DataFrame:
    """σ per distribution per case in Table 3's terms, TR-89's value beside ours.

    Parameters
    ----------
    cases : sequence of CaseResult

    Returns
    -------
    pandas.DataFrame
        One row per (case, :data:`TABLE3_COMPARISON` entry): ``case, altitude_m,
        table3_height_m, distribution, heading, basis, sigma_mps, tr89_sigma_mps,
        expected_sigma_mps, expected_sd_mps, ratio_to_time_above``.
    """
    rows = []
    for case in cases:
        if not case.ok:
            continue
        row3 = table3_row(case.altitude_m)
        expected = case.expected_sigma
        for key, column, heading, basis in TABLE3_COMPARISON:
            value = case.sigma_mps.get(key, math.nan)
            rows.append(
                {
                    "case": case.name,
                    "altitude_m": case.altitude_m,
                    "table3_height_m": row3 if row3 is not None else math.nan,
                    "distribution": key,
                    "heading": heading,
                    "basis": basis,
                    "sigma_mps": value,
                    "tr89_sigma_mps": TR89_TABLE3_MPS[row3][column]
                    if row3 is not None
                    else math.nan,
                    "expected_sigma_mps": expected.expected_mps if expected else math.nan,
                    "expected_sd_mps": expected.sd_mps if expected else math.nan,
                    "ratio_to_time_above": value / case.sigma_mps.get("time_above", math.nan),
                }
            )
    return pd.DataFrame(rows)


def deadband_table(cases: Sequence[CaseResult]) -> pd.DataFrame:
    """The dead-band studies of every case, one row per (case, D/σ).

    Parameters
    ----------
    cases : sequence of CaseResult
    """
    frames = [
        case.deadband.assign(case=case.name, altitude_m=case.altitude_m)
        for case in cases
        if case.ok and case.deadband is not None
    ]
    if not frames:
        return pd.DataFrame()
    frame = pd.concat(frames, ignore_index=True)
    first = ["case", "altitude_m"]
    return frame[first + [c for c in frame.columns if c not in first]]


def segment_table(cases: Sequence[CaseResult]) -> pd.DataFrame:
    """15 s segments of the long records: one row per (case, segment).

    Parameters
    ----------
    cases : sequence of CaseResult
    """
    frames = [
        case.segments.assign(case=case.name, altitude_m=case.altitude_m)
        for case in cases
        if case.ok and case.segments is not None and len(case.segments)
    ]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def segment_summary(cases: Sequence[CaseResult]) -> pd.DataFrame:
    """Per long record: the scatter of its 15 s segments beside the full record's estimate.

    Parameters
    ----------
    cases : sequence of CaseResult

    Returns
    -------
    pandas.DataFrame
        ``case, altitude_m, duration_s, n_segments, slope_full, stderr_full, segment_slope_mean,
        segment_slope_sd, segment_expected_se, sigma_full_mps, segment_sigma_mean_mps,
        segment_sigma_sd_mps, segment_expected_sigma_mps, segment_expected_sigma_sd_mps``.
    """
    rows = []
    for case in cases:
        if not case.ok or case.segments is None or not len(case.segments):
            continue
        seg = case.segments
        expected = None
        if case.turbulence.get("model") in ("von_karman", "dryden"):
            highpass = case.highpass or {"order": 2, "corner_hz": None}
            expected = record_sigma_statistics(
                case.turbulence["model"],
                case.tas_mps,
                case.turbulence["sigma_w_mps"],
                case.turbulence["scale_length_m"],
                SEGMENT_S,
                case.sample_rate_hz,
                highpass["order"],
                highpass["corner_hz"],
                band_limit_hz=case.sim_rate_hz / 2.0,
                grid_dx_m=case.tas_mps / case.sim_rate_hz,
            )
        rows.append(
            {
                "case": case.name,
                "altitude_m": case.altitude_m,
                "duration_s": case.duration_s,
                "n_segments": len(seg),
                "slope_full": case.slope_fit.slope,
                "stderr_full": case.slope_fit.stderr,
                "segment_slope_mean": float(seg["slope"].mean()),
                "segment_slope_sd": float(seg["slope"].std(ddof=1)),
                "segment_expected_se": whittle_slope_stderr(
                    SEGMENT_S, case.sample_rate_hz, case.slope_fit.band_hz
                ),
                "sigma_full_mps": case.sigma_record_mps,
                "segment_sigma_mean_mps": float(seg["sigma_record_mps"].mean()),
                "segment_sigma_sd_mps": float(seg["sigma_record_mps"].std(ddof=1)),
                "segment_expected_sigma_mps": expected.expected_mps if expected else math.nan,
                "segment_expected_sigma_sd_mps": expected.sd_mps if expected else math.nan,
            }
        )
    return pd.DataFrame(rows)


def _band_rows(spectra: pd.DataFrame, band_hz) -> pd.DataFrame:
    f_hz = spectra["f_hz"]
    return spectra[(f_hz >= band_hz[0] - 1e-9) & (f_hz <= band_hz[1] + 1e-9)]


def case_frf_homogeneity(
    cases: Sequence[CaseResult],
    band_hz: tuple[float, float] = FRF_TEST_BAND_HZ,
    normalisation: str = "none",
    level: float = 0.05,
) -> FrfHomogeneity | None:
    """:func:`frf_homogeneity` of the cases grouped by height, from their spectra tables.

    Parameters
    ----------
    cases : sequence of CaseResult
        Cases that ran; only those on the first case's frequency grid are used.
    band_hz : (float, float), optional
        Band tested [Hz] (TR-89 finding 3: below 4 Hz; see :data:`FRF_TEST_BAND_HZ`).
    normalisation : {"none", "rho_v"}, optional
        ``"rho_v"`` divides each response by its case's air density × TAS (the quasi-steady
        scaling of the gust response), which removes the expected height dependence.
    level : float, optional
        Significance level [-].

    Returns
    -------
    FrfHomogeneity or None
        None with fewer than two groups.
    """
    if normalisation not in ("none", "rho_v"):
        raise ValueError(f"normalisation must be 'none' or 'rho_v', got {normalisation!r}")
    usable = [c for c in cases if c.ok and c.spectra is not None and np.isfinite(c.n_dof)]
    if not usable:
        return None
    usable.sort(key=lambda c: c.altitude_m)  # groups in height order
    grid = _band_rows(usable[0].spectra, band_hz)["f_hz"].to_numpy()
    responses, variances, rel_errors, labels = [], [], [], []
    for case in usable:
        rows = _band_rows(case.spectra, band_hz)
        if rows["f_hz"].size != grid.size or not np.allclose(rows["f_hz"], grid):
            continue
        gain = rows["gain"].to_numpy(dtype=float)
        scale = case.air_density_kgpm3 * case.tas_mps if normalisation == "rho_v" else 1.0
        responses.append(gain * np.exp(1j * rows["phase_rad"].to_numpy(dtype=float)) / scale)
        rel_error = rows["rel_error"].to_numpy(dtype=float)
        coherency = rows["coherency"].to_numpy(dtype=float)
        variances.append(response_variance(gain, coherency, case.n_dof, rel_error) / scale**2)
        rel_errors.append(rel_error)
        labels.append(case.height_label)
    if len(set(labels)) < 2:
        return None
    n_dof = min(c.n_dof for c in usable)
    return frf_homogeneity(
        responses,
        variances,
        rel_errors,
        labels,
        grid,
        n_dof=n_dof,
        level=level,
        normalisation=normalisation,
    )


_ESTIMATES = ("p_ww", "p_aa", "gain", "phase_rad", "coherency", "rel_error", "rel_error_total",
              "io_ratio")  # fmt: skip


def _valid_mask(spectra: pd.DataFrame) -> np.ndarray:
    """Per frequency: the spectral stage's ``valid`` column where it writes one; else the
    physical range (positive powers, coherency within [0, 1])."""
    if "valid" in spectra:
        return spectra["valid"].fillna(False).astype(bool).to_numpy()
    valid = np.ones(len(spectra), dtype=bool)
    for column in ("p_ww", "p_aa"):
        if column in spectra:
            valid &= ~(spectra[column].to_numpy(dtype=float) <= 0.0)
    if "coherency" in spectra:
        coherency = spectra["coherency"].to_numpy(dtype=float)
        valid &= ~((coherency > 1.0) | (coherency < 0.0))
    return valid


def valid_spectra(spectra: pd.DataFrame | None) -> pd.DataFrame | None:
    """The spectra table with every estimate that is not a valid one set to NaN.

    ``spectra.parquet`` may carry a boolean ``valid`` column (the spectral stage's verdict per
    frequency); without one a frequency is valid when its powers are positive and its coherency
    lies in [0, 1]. The study uses valid estimates only; the linear reference columns are never
    masked.

    Parameters
    ----------
    spectra : pandas.DataFrame or None
        A run's ``spectra.parquet``.
    """
    if spectra is None:
        return spectra
    valid = _valid_mask(spectra)
    if valid.all():
        return spectra
    out = spectra.copy()
    estimates = [c for c in _ESTIMATES if c in out]
    out.loc[~valid, estimates] = np.nan
    return out


def invalid_frequencies(spectra: pd.DataFrame | None, band_hz=None) -> list[float]:
    """Frequencies without a valid estimate (:func:`valid_spectra`), optionally in a band [Hz].

    Parameters
    ----------
    spectra : pandas.DataFrame or None
        A run's ``spectra.parquet``.
    band_hz : (float, float), optional
        Band [Hz].
    """
    if spectra is None or spectra.empty:
        return []
    valid = pd.Series(_valid_mask(spectra), index=spectra.index)
    rows = spectra if band_hz is None else _band_rows(spectra, band_hz)
    return [float(f) for f in rows.loc[~valid.loc[rows.index], "f_hz"]]
