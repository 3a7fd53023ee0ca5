"""One scenario, end to end: the stages in order, as plain functions of data and config.

No stage reads or writes files; :mod:`pipeline.outputs.runfolder` writes the result. The order is
the design's one-way flow::

    gust history (atmosphere) -> flight (JSBSim) -> instruments -> reconstruction -> analysis
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from pipeline import airframe, atmosphere
from pipeline import reconstruct as reconstruct_module
from pipeline.analysis import counting, slope, spectral
from pipeline.flight import (
    STATIONS,
    Airplane,
    FlightCondition,
    GustInput,
    Stations,
    TrimResult,
)
from pipeline.instruments import InstrumentSpec, measure
from pipeline.interrupts import raise_if_interrupted
from pipeline.reconstruct import (
    analysis_acceleration,
    processed_truth,
    reconstruct,
    vane_to_wing_delay_s,
)
from pipeline.results import RunResult, versions
from pipeline.scenario import AnalysisConfig, Scenario

#: Columns of ``tape.parquet``: what the instrumented airplane records, from the tape's start.
TAPE_COLUMNS = ("t_s", "alpha_vane_rad", "q_radps", "accel_up_mps2")

#: What a run imports on first use (the flight, the instruments' filters, the writers): a worker
#: pool loads them once before its workers start (:func:`pipeline.interrupts.worker_pool`).
RUN_MODULES = (
    "jsbsim",
    "scipy.optimize",
    "scipy.interpolate",
    "scipy.signal",
    "pipeline.experiments.gust",
    "pipeline.outputs.runfolder",
    "pyarrow.pandas_compat",  # these two: loaded by the first Parquet write
    "pyarrow.vendored.version",
)

#: Independent random streams per stage, derived from the scenario seed (stable across versions).
SEED_STREAMS = {"turbulence": 0, "instruments": 1}


def seed_sequence(seed: int, stream: str) -> np.random.SeedSequence:
    """The seed sequence of one stage's random stream.

    Parameters
    ----------
    seed : int
        Scenario seed [-].
    stream : str
        Stage name, one of :data:`SEED_STREAMS`.
    """
    return np.random.SeedSequence(seed, spawn_key=(SEED_STREAMS[stream],))


class StageError(RuntimeError):
    """A stage could not compute its result from valid input (e.g. an analysis on a record too
    short for it); the CLI reports it and exits 1."""


@dataclass(frozen=True)
class GustHistory:
    """Vertical gust at each airplane station, one value per simulation step [m/s].

    ``wing_mps`` is the gust JSBSim applies at the CG (the lift-weighted span mean over the strips
    of a 2-D field at the wing AC, else the centreline at the wing AC); ``wing_centreline_mps`` the
    centreline value at the wing AC; ``tail_mps`` the centreline at the tail station.
    ``airframe_gusts`` holds the gust hooks and the bending input of the airframe elements
    (:func:`pipeline.airframe.airframe_gusts`); ``elements`` the switches used.
    """

    t_s: np.ndarray
    wing_mps: np.ndarray
    wing_centreline_mps: np.ndarray
    vane_mps: np.ndarray
    tail_mps: np.ndarray
    airframe_gusts: airframe.AirframeGusts | None = None
    elements: airframe.AirframeElements = field(default_factory=airframe.AirframeElements)
    strip_y_m: tuple = ()


def step_times_s(scenario: Scenario) -> np.ndarray:
    """Simulation step times, from −settle_s to the end of the record [s].

    Parameters
    ----------
    scenario : Scenario
        The scenario (rates, settling time, duration) [-].
    """
    dt_s = 1.0 / scenario.sim_rate_hz
    every = recorder_decimation(scenario)
    # whole recorder samples, so that the recorder instants fall on t = 0, 1/fs, 2/fs, ...
    n_settle = int(round(scenario.settle_s * scenario.sample_rate_hz)) * every
    n_record = int(round(scenario.duration_s * scenario.sample_rate_hz)) * every
    return (np.arange(-n_settle, n_record) * dt_s).astype(float)


def airframe_elements(
    scenario: Scenario, stations: Stations | None = None
) -> airframe.AirframeElements:
    """The airframe elements a scenario switches on (its ``airframe:`` section), with the
    bending damping derived at the scenario's flight condition (ISA density at its altitude,
    its TAS) unless the scenario gives a number.

    Parameters
    ----------
    scenario : Scenario
        The scenario [-].
    stations : Stations, optional
        Stations of the flight model (its span); default the Queen Air's [m].
    """
    from pipeline.turbojet.gas import GAS_CONSTANT_JPKGK, InletConditions

    config = scenario.airframe
    elements = airframe.AirframeElements(
        penetration=config.penetration,
        unsteady_lift=config.unsteady_lift,
        bending_mode=config.bending_mode,
        bending_frequency_hz=config.bending_frequency_hz,
        bending_damping_ratio=(
            None if config.bending_damping_ratio == "auto" else config.bending_damping_ratio
        ),
        bending_structural_damping_ratio=config.bending_structural_damping_ratio,
    )
    # JSBSim's standard atmosphere is the ISA below 11 km (trim density agrees to 1e-5)
    air = InletConditions.isa(scenario.flight.altitude_m)
    density = air.p0_pa / (GAS_CONSTANT_JPKGK * air.t2_k)
    data = airframe.QUEEN_AIR if stations is None else airframe_data(stations)
    return elements.at_flight_condition(density, scenario.flight.tas_mps, data)


def airframe_data(stations: Stations) -> airframe.AirframeData:
    """Airframe data (Queen Air aerodynamics and masses) at the flight model's stations.

    Parameters
    ----------
    stations : Stations
        Along-track stations and span of the flight model [m].
    """
    return airframe.AirframeData(
        planform=airframe.WingPlanform(span_m=stations.span_m),
        vane_m=stations.vane_m,
        wing_ac_m=stations.wing_ac_m,
        tail_m=stations.tail_m,
    )


def _spanwise_strips(scenario: Scenario) -> int:
    turbulence = scenario.atmosphere.turbulence
    if turbulence is None or turbulence.model == "none":
        return 1
    return turbulence.spanwise_strips


def gust_stage(scenario: Scenario, stations: Stations) -> GustHistory:
    """Vertical gust at the wing AC, vane and tail for every simulation step, and the airframe
    elements' inputs (base gust, gust hooks, bending input) computed from it.

    The frozen field moves with the air; the airplane's CG advances along it at the trim airspeed
    (Taylor's hypothesis), each station at its own offset, so the vane sees any feature
    (vane − wing)/V earlier than the wing. Continuous turbulence and a discrete gust add; the
    discrete gust is uniform over the span. With unsteady lift the wing's leading-edge station is
    sampled too (the Küssner filter's input); with spanwise strips, every strip.

    Parameters
    ----------
    scenario : Scenario
        The resolved scenario [-].
    stations : Stations
        Along-track stations and span of the flight model [m].
    """
    t_s = step_times_s(scenario)
    tas = scenario.flight.tas_mps
    dt_s = 1.0 / scenario.sim_rate_hz
    elements = airframe_elements(scenario, stations)
    data = airframe_data(stations)
    offsets = {"wing": stations.wing_ac_m, "vane": stations.vane_m, "tail": stations.tail_m}
    if elements.unsteady_lift:
        offsets["wing_le"] = data.wing_le_m
    elapsed_s = t_s - t_s[0]
    gusts = {name: np.zeros_like(t_s) for name in offsets}
    strips_ac = strips_le = None
    strip_y_m: tuple = ()
    turbulence = scenario.atmosphere.turbulence
    n_strips = _spanwise_strips(scenario)
    if turbulence is not None and turbulence.model != "none":
        layout = atmosphere.track_layout(float(elapsed_s[-1]) + dt_s, tas, offsets)
        patchy = turbulence.patchy
        field = atmosphere.synthesize(
            turbulence.model,
            turbulence.sigma_w_mps,
            turbulence.scale_length_m,
            layout.length_m,
            # one grid step per simulation step: the field is band-limited to the step rate
            tas * dt_s,
            seed_sequence(scenario.seed, "turbulence"),
            span_m=stations.span_m if n_strips > 1 else None,
            n_strips=n_strips,
            slope=turbulence.slope if turbulence.model == "power_law" else None,
            patch_length_m=patchy.patch_length_m if patchy else None,
            patch_log_sigma_sd=patchy.sigma_log_spread if patchy else 0.5,
        )
        cg_m = layout.cg_start_m + tas * elapsed_s
        sampled = atmosphere.station_gusts(
            field, cg_m, offsets, strip_station="wing" if n_strips > 1 else None
        )
        for name in offsets:
            gusts[name] = gusts[name] + sampled.gust_mps[name]
        if n_strips > 1:
            strip_y_m = tuple(sampled.strip_y_m)
            strips_ac = sampled.strip_gust_mps
            if elements.unsteady_lift:
                strips_le = field.sample_strips(cg_m + offsets["wing_le"])
    gust = scenario.atmosphere.discrete_gust
    if gust is not None:
        x_cg_m = tas * elapsed_s
        # distance into the gust measured from where the wing's AC meets it at start_s
        x_start_m = tas * (gust.start_s - t_s[0]) + stations.wing_ac_m
        discrete = {
            name: atmosphere.one_minus_cosine(
                x_cg_m + offset - x_start_m, gust.gradient_m, gust.amplitude_mps
            )
            for name, offset in offsets.items()
        }
        for name in offsets:
            gusts[name] = gusts[name] + discrete[name]
        if strips_ac is not None:
            strips_ac = strips_ac + discrete["wing"][:, None]
        if strips_le is not None:
            strips_le = strips_le + discrete["wing_le"][:, None]
    inputs = airframe.airframe_gusts(
        strips_ac if strips_ac is not None else gusts["wing"],
        gusts["tail"],
        dt_s,
        tas,
        elements,
        data,
        wing_le_mps=(strips_le if strips_le is not None else gusts.get("wing_le")),
        strip_y_m=strip_y_m if strips_ac is not None else None,
    )
    return GustHistory(
        t_s=t_s,
        wing_mps=inputs.base_gust_mps,
        wing_centreline_mps=gusts["wing"],
        vane_mps=gusts["vane"],
        tail_mps=gusts["tail"],
        airframe_gusts=inputs,
        elements=elements,
        strip_y_m=strip_y_m,
    )


def flight_stage(
    scenario: Scenario, gusts: GustHistory, times: dict[str, float] | None = None
) -> tuple[TrimResult, pd.DataFrame]:
    """Trim and fly; the truth at the simulation rate (settling included) with the station gusts.

    The gust hooks of the airframe elements are written every step. With the bending mode the
    truth is post-processed (one-way coupling, :mod:`pipeline.airframe.bending`): the fuselage's
    elastic acceleration is added to ``accel_up_true_mps2`` and its elastic body-axis velocity
    to ``w_body_mps`` (what the accelerometer and the vane see); the rigid values stay in
    ``accel_up_rigid_true_mps2`` and ``w_body_rigid_mps``, the modal coordinate (tip deflection
    relative to the fuselage) in ``bending_modal_m``.

    Parameters
    ----------
    scenario : Scenario
        The resolved scenario [-].
    gusts : GustHistory
        Output of :func:`gust_stage` [-].
    times : dict, optional
        Gets ``trim``, the wall time of the set-up and trim [s].
    """
    started = time.perf_counter()
    condition = FlightCondition(
        altitude_m=scenario.flight.altitude_m,
        tas_mps=scenario.flight.tas_mps,
        engine_rpm=scenario.flight.engine_rpm,
    )
    airplane = Airplane(
        scenario.aircraft,
        condition,
        sim_rate_hz=scenario.sim_rate_hz,
        aircraft_root=scenario.aircraft_root(),
    )
    trim = airplane.trim()
    if times is not None:
        times["trim"] = round(time.perf_counter() - started, 4)
    inputs = gusts.airframe_gusts
    hooks = dict(inputs.hooks) if inputs is not None else {}
    truth = airplane.fly(
        GustInput(w_wing_up_mps=gusts.wing_mps, hooks=hooks), start_time_s=float(gusts.t_s[0])
    )
    truth["t_s"] = gusts.t_s  # exact step times (no accumulated float drift)
    truth["w_gust_true_mps"] = gusts.wing_mps
    if gusts.strip_y_m:
        truth["w_gust_wing_centreline_true_mps"] = gusts.wing_centreline_mps
    truth["w_gust_vane_true_mps"] = gusts.vane_mps
    truth["w_gust_tail_true_mps"] = gusts.tail_mps
    if inputs is not None and gusts.elements.unsteady_lift:
        truth["w_gust_wing_lift_true_mps"] = inputs.wing_gust_mps
    for name, values in hooks.items():
        truth[f"gust_hook_{name}"] = values
    if inputs is not None and gusts.elements.bending_mode:
        mode = gusts.elements.mode()
        tas = scenario.flight.tas_mps
        alpha_motion = (
            np.arctan2(truth["w_body_mps"].to_numpy(), truth["u_body_mps"].to_numpy())
            - trim.alpha_rad
        )
        force = airframe.modal_force_n(
            mode,
            alpha_motion,
            inputs.modal_gust_mps,
            0.5 * trim.air_density_kgpm3 * tas * tas,
            tas,
            airframe.QUEEN_AIR.wing_lift_slope_per_rad,
        )
        bending = airframe.simulate_bending(mode, force, 1.0 / scenario.sim_rate_hz)
        truth["accel_up_rigid_true_mps2"] = truth["accel_up_true_mps2"].to_numpy()
        truth["accel_up_true_mps2"] = truth["accel_up_rigid_true_mps2"] + bending.accel_up_mps2
        truth["w_body_rigid_mps"] = truth["w_body_mps"].to_numpy()
        truth["w_body_mps"] = truth["w_body_rigid_mps"] + bending.w_body_mps
        truth["bending_modal_m"] = bending.modal_m
    return trim, truth


def reference_stage(
    scenario: Scenario,
    stations: Stations,
    gusts: GustHistory,
    f_hz: np.ndarray,
    *,
    trim: TrimResult | None = None,
) -> airframe.ReferenceResponse:
    """The linear reference response (vane gust → CG acceleration) of the complete airframe.

    A second instance of the airplane is trimmed and linearised, so the flight itself is
    untouched; given the flown airplane's trim, the second instance takes its solution instead of
    searching again (:meth:`pipeline.flight.Airplane.trim`, ``known``; the linear model then
    agrees with a solved one to ~1e-7, tests/test_reference_trim.py).

    Parameters
    ----------
    scenario : Scenario
        The resolved scenario [-].
    stations : Stations
        Stations of the flight model [m].
    gusts : GustHistory
        Output of :func:`gust_stage` (elements and strips) [-].
    f_hz : numpy.ndarray
        Frequencies, e.g. those of the spectral estimate [Hz].
    trim : TrimResult, optional
        The flown airplane's trim at the same condition; None: solve it again [-].
    """
    condition = FlightCondition(
        altitude_m=scenario.flight.altitude_m,
        tas_mps=scenario.flight.tas_mps,
        engine_rpm=scenario.flight.engine_rpm,
    )
    airplane = Airplane(
        scenario.aircraft,
        condition,
        sim_rate_hz=scenario.sim_rate_hz,
        aircraft_root=scenario.aircraft_root(),
    )
    trim = airplane.trim(known=trim)
    longitudinal = airplane.linearise_longitudinal()
    # step the reference as JSBSim steps the flight (its integrators; α̇ one frame late)
    stepping = airframe.RigidStepping.from_jsbsim(**airplane.integrator_codes())
    turbulence = scenario.atmosphere.turbulence
    spanwise = bool(gusts.strip_y_m)
    return airframe.reference_response(
        f_hz,
        longitudinal,
        trim.alpha_rad,
        0.5 * trim.air_density_kgpm3 * scenario.flight.tas_mps**2,
        1.0 / scenario.sim_rate_hz,
        gusts.elements,
        airframe_data(stations),
        strip_y_m=gusts.strip_y_m if spanwise else None,
        turbulence_model=turbulence.model if spanwise else "von_karman",
        scale_length_m=turbulence.scale_length_m if spanwise else None,
        stepping=stepping,
    )


def recorder_decimation(scenario: Scenario) -> int:
    """Simulation steps per recorder sample (the scenario guarantees an integer).

    Parameters
    ----------
    scenario : Scenario
        The scenario (simulation and recorder rates) [-].
    """
    return int(round(scenario.sim_rate_hz / scenario.sample_rate_hz))


def record_stage(scenario: Scenario, truth: pd.DataFrame) -> pd.DataFrame:
    """The truth at the recorder instants of the analysed record (t ≥ 0, settling dropped).

    Parameters
    ----------
    scenario : Scenario
        The scenario (rates) [-].
    truth : pandas.DataFrame
        Flight-stage truth at the simulation rate [-].
    """
    every = recorder_decimation(scenario)
    start = int(np.searchsorted(truth["t_s"].to_numpy(), -1e-9))
    return truth.iloc[start::every].reset_index(drop=True)


def reconstruction_stage(
    tape: pd.DataFrame, spec: InstrumentSpec, tas_mps: float, analysis: AnalysisConfig
) -> pd.DataFrame:
    """The gust (eq. 1 or the full variant) and the analysed acceleration from the tape channels.

    The one reconstruction of every TR-89 run, simulated or recorded
    (:mod:`pipeline.experiments.recorded`): run over the whole tape, so that the drift filter has
    started up before the analysed segment.

    Parameters
    ----------
    tape : pandas.DataFrame
        ``t_s``, ``alpha_vane_rad``, ``q_radps``, ``accel_up_mps2`` at the recorder rate [SI].
    spec : InstrumentSpec
        The instrumentation: arm, upwash, gravity sensing, drift filter (and, for
        ``invert_linear``, the sensor dynamics) [-].
    tas_mps : float
        True airspeed of eq. (1) [m/s].
    analysis : AnalysisConfig
        The scenario's analysis section (reconstruction and correction) [-].

    Returns
    -------
    pandas.DataFrame
        ``tape`` with ``w_gust_est_mps`` [m/s] and ``accel_up_hp_mps2`` [m/s²] added.
    """
    method = analysis.reconstruction
    correction = analysis.reconstruction_correction
    tape["w_gust_est_mps"] = reconstruct(tape, tas_mps, spec, method=method, correction=correction)
    # TR-89 high-passed the acceleration with the gust before A-D: the acceleration gets exactly
    # the gust's processing (drift filter, and for full or invert_linear the same equalisation)
    tape["accel_up_hp_mps2"] = analysis_acceleration(
        tape, spec, method=method, correction=correction
    )
    return tape


def measurement_stage(scenario: Scenario, truth: pd.DataFrame):
    """Instruments and reconstruction over the whole flight (settling included, so the filters
    have started up by t = 0); returns the spec and the recorder-rate frame of measured channels,
    ``w_gust_est_mps`` and the high-passed acceleration the analysis uses.

    Parameters
    ----------
    scenario : Scenario
        The resolved scenario [-].
    truth : pandas.DataFrame
        Flight-stage truth at the simulation rate [-].
    """
    spec = scenario.instruments.resolve()
    fs = scenario.sample_rate_hz
    method = scenario.analysis.reconstruction
    measured = measure(truth, spec, fs, seed_sequence(scenario.seed, "instruments"))
    measured = reconstruction_stage(measured, spec, scenario.flight.tas_mps, scenario.analysis)
    # the truth through the same processing, for figures that compare like with like
    for column, truth_column in (
        ("w_gust_vane_ref_mps", "w_gust_vane_true_mps"),
        ("accel_up_ref_mps2", "accel_up_true_mps2"),
    ):
        measured[column] = processed_truth(truth, spec, fs, method=method, column=truth_column)
    return spec, measured


def analysis_stage(scenario: Scenario, record: pd.DataFrame, stations: Stations) -> dict[str, Any]:
    """Spectral analysis, spectral slope and counting meter on the measured, reconstructed record.

    Parameters
    ----------
    scenario : Scenario
        The resolved scenario [-].
    record : pandas.DataFrame
        Recorder-rate measured record with ``w_gust_est_mps`` and ``accel_up_hp_mps2`` [-].
    stations : Stations
        Stations of the flight model, for the vane→wing delay [m].
    """
    a = scenario.analysis
    distance_m = (
        a.vane_to_wing_m if a.vane_to_wing_m is not None else stations.vane_m - stations.wing_ac_m
    )
    return record_analysis(a, record, scenario.sample_rate_hz, scenario.flight.tas_mps, distance_m)


def record_analysis(
    a: AnalysisConfig,
    record: pd.DataFrame,
    sample_rate_hz: float,
    tas: float,
    distance_m: float,
) -> dict[str, Any]:
    """Spectra, slope and counting meter of an analysed record: the one analysis of every TR-89
    run, simulated (:func:`analysis_stage`) or recorded (:mod:`pipeline.experiments.recorded`).

    Parameters
    ----------
    a : AnalysisConfig
        The scenario's analysis section [-].
    record : pandas.DataFrame
        The analysed record with ``w_gust_est_mps`` and ``accel_up_hp_mps2`` [SI].
    sample_rate_hz : float
        Recorder rate [Hz].
    tas : float
        True airspeed [m/s].
    distance_m : float
        Vane to wing-AC distance l' for the phase correction [m].
    """
    dt_s = 1.0 / sample_rate_hz
    gust = record["w_gust_est_mps"].to_numpy()
    accel = record["accel_up_hp_mps2"].to_numpy()
    delay_s = vane_to_wing_delay_s(distance_m, tas)
    cross = spectral.akaike(
        gust,
        accel,
        dt_s,
        lags=a.spectral.lags,
        window=a.spectral.window,
        shift=a.spectral.shift,
        confidence=a.spectral.confidence,
        band_hz=a.slope_band_hz,
        prewhiten=False if a.spectral.prewhiten == "none" else a.spectral.prewhiten,
    )
    spectra = cross.to_spectra_table(tas, delay_s=delay_s)
    slope_fit = slope.fit(gust, dt_s, band_hz=a.slope_band_hz, method=a.slope_method, tas_mps=tas)
    c = a.counting
    counts = counting.count(
        gust,
        dt_s,
        c.level_width_mps,
        n_levels=c.n_levels,
        deadband=c.deadband_mps,
        deadband_position=c.deadband_position,
    )
    return {
        "cross": cross,
        "spectra": spectra,
        "slope": slope_fit,
        "counts": counts,
        "counts_sigma": counts.sigma(),  # fitted once: the summary, table and figure share them
        "gust_mps": gust,  # the analysed gust, for the dead-band study's figure
        "dt_s": dt_s,
        "vane_to_wing_delay_s": delay_s,
        "vane_to_wing_m": distance_m,
    }


def _reference_columns(
    scenario: Scenario, stations: Stations, gusts: GustHistory, analysis, trim: TrimResult
):
    """Add the linear reference (``gain_reference``, ``phase_reference_rad`` with the same
    vane→wing delay removed as ``phase_rad``, ``coherency_reference``) to the spectra table."""
    spectra = analysis["spectra"]
    f_hz = spectra["f_hz"].to_numpy()
    below = f_hz < 0.5 * scenario.sim_rate_hz  # the reference's discrete filters end there
    reference = reference_stage(scenario, stations, gusts, f_hz[below], trim=trim)
    reference = reference.remove_delay(analysis["vane_to_wing_delay_s"])
    for column, values in (
        ("gain_reference", reference.gain),
        ("phase_reference_rad", reference.phase_rad),
        ("coherency_reference", reference.coherency),
    ):
        full = np.full(f_hz.size, np.nan)
        full[below] = values
        spectra[column] = full
    return reference


def _airframe_summary(gusts: GustHistory, reference) -> dict[str, Any]:
    summary: dict[str, Any] = {
        **gusts.elements.to_dict(),
        "spanwise_strips": max(1, len(gusts.strip_y_m)),
        "hooks": sorted(gusts.airframe_gusts.hooks) if gusts.airframe_gusts is not None else [],
    }
    if gusts.elements.bending_mode:
        mode = gusts.elements.mode()
        summary["bending"] = {
            "fuselage_displacement": mode.fuselage_displacement,
            "generalised_mass_kg": mode.generalised_mass_kg,
            "lift_participation": mode.lift_participation,
            "damping_ratio": mode.damping_ratio,
            "damping_source": gusts.elements.damping_source,
            "half_power_width_hz": 2.0 * mode.damping_ratio * mode.frequency_hz,
        }
    summary["reference_peak_gain"] = float(np.max(reference.gain)) if reference.gain.size else None
    return summary


def _spectral_disclosure(cross) -> dict[str, Any]:
    """What the estimator did beyond the scenario's words: prewhitening, substituted windows."""
    names = {"x": "gust", "y": "acceleration"}
    invalid = ~cross.valid
    return {
        "prewhitening": {names[p.channel]: p.to_dict() for p in cross.prewhitening}
        | {"band_hz": list(cross.band_hz), "rule": "Appendix A note 7: in-band range ≤ 10²"},
        "invalid": {
            "count": int(np.count_nonzero(invalid)),
            "f_hz": [float(f) for f in cross.f_hz[invalid]],
            "reasons": sorted({r for r in cross.invalid_reason if r}),
        },
        "bounds": {
            "rel_error": "Goodman's random-error bound (TR-89's R)",
            "rel_error_total": "random error and the lag window's resolution bias "
            "(docs/analysis.md)",
        },
    }


def _method_words(analysis) -> str:
    words = {"eq1": "eq. (1)", "full": "full (nonlinear) reconstruction"}[analysis.reconstruction]
    if analysis.reconstruction_correction == "invert_linear":
        words += ", linear distortion inverted"
    return words


def _finite_or_none(value):
    value = float(value)
    return value if np.isfinite(value) else None


def counts_table(counts, sigma="own") -> pd.DataFrame:
    """``counts.parquet``: the meter's table with the contract's unit-suffixed level columns.

    Parameters
    ----------
    counts : pipeline.analysis.counting.CountResult
        Result of :func:`pipeline.analysis.counting.count` [-].
    sigma : {"own", "record"} or float or mapping
        σ of the normalisation, as in ``CountResult.to_pandas`` (the mapping ``counts.sigma()``
        returned spares fitting them again) [m/s].
    """
    table = counts.to_pandas(sigma=sigma).rename(
        columns={"level_lo": "level_lo_mps", "level_hi": "level_hi_mps"}
    )
    for column in table.columns:  # nullable counter numbers as plain floats for Parquet readers
        if str(table[column].dtype) in ("Int64", "Int32"):
            table[column] = table[column].astype("float64")
    return table


def analysis_summary(a: AnalysisConfig, analysis: dict[str, Any]) -> dict[str, Any]:
    """The ``slope``, ``spectral`` and ``counting`` sections of ``summary.json``, shared by the
    simulated and the recorded run.

    Parameters
    ----------
    a : AnalysisConfig
        The scenario's analysis section [-].
    analysis : dict
        Output of :func:`record_analysis` [-].
    """
    return {
        "slope": analysis["slope"].to_dict(),
        "spectral": {
            "lags": a.spectral.lags,
            "window": a.spectral.window,
            "confidence": a.spectral.confidence,
            "shift": analysis["cross"].metadata.get("shift"),
            "n_dof": analysis["cross"].metadata.get("n_dof"),
            "vane_to_wing_m": analysis["vane_to_wing_m"],
            "vane_to_wing_delay_s": analysis["vane_to_wing_delay_s"],
            **_spectral_disclosure(analysis["cross"]),
            "warnings": list(analysis["cross"].warnings),
        },
        "counting": {
            "level_width_mps": a.counting.level_width_mps,
            "deadband_mps": a.counting.deadband_mps,
            "sigma_mps": {k: _finite_or_none(v) for k, v in analysis["counts_sigma"].items()},
        },
    }


def analysis_tables(analysis: dict[str, Any]) -> dict[str, pd.DataFrame]:
    """``spectra.parquet`` and ``counts.parquet`` of an analysed record.

    Parameters
    ----------
    analysis : dict
        Output of :func:`record_analysis` [-].
    """
    return {
        "spectra": analysis["spectra"],
        "counts": counts_table(analysis["counts"], sigma=analysis["counts_sigma"]),
    }


def analysis_figures(
    a: AnalysisConfig, analysis: dict[str, Any], tas_mps: float, timeseries: pd.DataFrame
) -> dict:
    """Fig. 5 (response, coherency, phase with bounds), counting distributions, dead-band study,
    and the time history of the reconstruction (against the truth where the record has one).

    Parameters
    ----------
    a : AnalysisConfig
        The scenario's analysis section [-].
    analysis : dict
        Output of :func:`record_analysis` [-].
    tas_mps : float
        True airspeed [m/s].
    timeseries : pandas.DataFrame
        The run's ``timeseries.parquet`` content [SI units of its columns].
    """
    from pipeline.outputs.figures import time_history_figure  # matplotlib: only to draw

    return {
        "fig5_response": analysis["cross"].plot(
            tas_mps=tas_mps,
            delay_s=analysis["vane_to_wing_delay_s"],
            band_hz=a.spectral.figure_band_hz or a.slope_band_hz,
            x_name="gust $w_g$",
            y_name="CG acceleration $a$",
        ),
        "counting_distributions": analysis["counts"].plot(sigma=analysis["counts_sigma"]),
        # TR-89 Figs. 11-14: 22 σ fits that only this figure shows, so made where it is drawn
        "deadband_study": counting.deadband_study(
            analysis["gust_mps"],
            analysis["dt_s"],
            a.counting.level_width_mps,
            n_levels=a.counting.n_levels,
            deadband_position=a.counting.deadband_position,
        ).plot(),
        "time_history": time_history_figure(timeseries, method=_method_words(a)),
    }


def _timed(times: dict[str, float], name: str, func: Callable, *args):
    raise_if_interrupted()  # a Ctrl-C swallowed by a library's import stops the run here
    started = time.perf_counter()
    try:
        out = func(*args)
    except ValueError as exc:  # invalid combinations the scenario checks could not foresee
        raise StageError(f"{name} stage: {exc}") from exc
    times[name] = round(time.perf_counter() - started, 4)
    return out


def run_scenario(scenario: Scenario) -> RunResult:
    """Run every stage of one scenario.

    Parameters
    ----------
    scenario : Scenario
        Validated scenario (it is resolved first: every implicit value made explicit).

    Returns
    -------
    RunResult
        Timeseries at the recorder rate, summary, tables and figures.

    Raises
    ------
    pipeline.flight.FlightError
        Trim failure or divergence (the CLI exits 1).
    """
    started_s = time.perf_counter()
    scenario = scenario.resolved()
    times: dict[str, float] = {}
    stations = STATIONS.get(scenario.aircraft, Stations())
    gusts = _timed(times, "atmosphere", gust_stage, scenario, stations)
    trim, truth = _timed(times, "flight", flight_stage, scenario, gusts, times)
    times["flight"] = round(times["flight"] - times["trim"], 4)  # the flying, trim apart
    spec, measured = _timed(times, "instruments", measurement_stage, scenario, truth)
    tape = measured  # the whole flight's tape: the error budget reuses it
    recorder_tape = measured[list(TAPE_COLUMNS)].copy()  # tape.parquet: what export writes out
    start = int(np.searchsorted(measured["t_s"].to_numpy(), -1e-9))
    measured = measured.iloc[start:].reset_index(drop=True)
    timeseries = record_stage(scenario, truth)
    if len(timeseries) != len(measured) or not np.allclose(
        timeseries["t_s"], measured["t_s"], atol=1e-9
    ):
        raise RuntimeError("recorder instants of truth and instruments differ")  # a bug, not input
    for column in (
        "alpha_vane_rad",
        "q_radps",
        "accel_up_mps2",
        "w_gust_est_mps",
        "accel_up_hp_mps2",
        "w_gust_vane_ref_mps",
        "accel_up_ref_mps2",
    ):
        timeseries[column] = measured[column].to_numpy()
    record = measured
    analysis = _timed(times, "analysis", analysis_stage, scenario, record, stations)
    reference = _timed(
        times, "reference", _reference_columns, scenario, stations, gusts, analysis, trim
    )
    budget = None
    if scenario.analysis.error_budget.enabled:
        effects = scenario.analysis.error_budget.effects
        if effects is None:
            effects = scenario.duration_s <= 120.0
        budget = _timed(
            times,
            "error_budget",
            lambda: reconstruct_module.error_budget(
                truth,
                spec,
                scenario.sample_rate_hz,
                seed_sequence(scenario.seed, "instruments"),
                scenario.flight.tas_mps,
                method=scenario.analysis.reconstruction,
                band_hz=scenario.analysis.slope_band_hz,
                effects=effects,
                evaluate_from_s=0.0,
                correction=scenario.analysis.reconstruction_correction,
                measured=tape,
            ),
        )
    started = time.perf_counter()  # the summary's and tables' σ fits are analysis too
    summary = {
        "scenario": scenario.name,
        "scenario_hash": scenario.content_hash(),
        "seed": scenario.seed,
        "trim": trim.to_dict(),
        "gust": {
            "sigma_w_true_mps": float(np.std(timeseries["w_gust_true_mps"])),
            "sigma_w_vane_true_mps": float(np.std(timeseries["w_gust_vane_true_mps"])),
            "sigma_w_est_mps": float(np.std(timeseries["w_gust_est_mps"])),
            "peak_w_true_mps": float(np.max(np.abs(timeseries["w_gust_true_mps"]))),
        },
        "response": {
            "peak_accel_up_true_mps2": float(np.max(timeseries["accel_up_true_mps2"])),
            "min_accel_up_true_mps2": float(np.min(timeseries["accel_up_true_mps2"])),
            "altitude_change_m": float(
                timeseries["altitude_m"].iloc[-1] - scenario.flight.altitude_m
            ),
        },
        **analysis_summary(scenario.analysis, analysis),
        "stations_m": {
            "vane": stations.vane_m,
            "wing_ac": stations.wing_ac_m,
            "tail": stations.tail_m,
        },
        "airframe": _airframe_summary(gusts, reference),
        "versions": versions(),
        "wall_time_s": times,
    }
    if budget is not None:
        summary["error_budget"] = budget.to_dict()
    tables = analysis_tables(analysis)
    times["analysis"] = round(times["analysis"] + time.perf_counter() - started, 4)
    figures = {}
    if scenario.outputs.figures:
        started = time.perf_counter()
        figures = analysis_figures(scenario.analysis, analysis, scenario.flight.tas_mps, timeseries)
        if budget is not None:
            figures["error_budget"] = budget.plot()
        times["figures"] = round(time.perf_counter() - started, 4)
    return RunResult(
        scenario=scenario,
        trim=trim,
        timeseries=timeseries,
        summary=summary,
        tables=tables,
        figures=figures,
        started_s=started_s,
        tape=recorder_tape,
    )
