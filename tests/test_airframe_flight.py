"""Airframe elements through the whole JSBSim flight (issue 7 acceptance).

- JSBSim with the gust hooks and the bending post-processing against the linear reference, by
  sinusoidal gusts (deterministic, no estimator involved);
- the pipeline's response estimate on a long record against the reference within R(f);
- the bending mode's frequency and damping from the simulated acceleration spectrum;
- coherency of reconstructed gust and measured acceleration with TR-89 instruments, all
  elements on and all off.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import optimize, signal

from pipeline import airframe as af
from pipeline.analysis import spectral
from pipeline.experiments.gust import (
    GustHistory,
    airframe_data,
    airframe_elements,
    flight_stage,
    reference_stage,
    run_scenario,
    step_times_s,
)
from pipeline.flight import STATIONS
from pipeline.scenario import parse_scenario

TAS = 75.0
DT = 0.005
STATION = STATIONS["queenair_b65"]
ALL_ON = {"penetration": True, "unsteady_lift": True, "bending_mode": True}


def _scenario(duration_s, strips=1, seed=1, instruments=None, lags=100, **airframe):
    data = {
        "name": "airframe-flight",
        "duration_s": duration_s,
        "settle_s": 5.0,
        "seed": seed,
        "atmosphere": {
            "turbulence": {
                "model": "von_karman",
                "sigma_w_mps": 1.0,
                "scale_length_m": 500.0,
                "spanwise_strips": strips,
            }
        },
        "airframe": airframe,
        "instruments": instruments or {"preset": "tr89"},
        "analysis": {"spectral": {"lags": lags}, "error_budget": {"enabled": False}},
        "outputs": {"figures": False, "recording": False},
    }
    return parse_scenario(data).resolved()


# -- deterministic: sinusoidal gusts ---------------------------------------------------------
@pytest.mark.parametrize("elements", [{}, ALL_ON], ids=["rigid", "all-on"])
def test_flight_matches_the_discrete_reference_for_sinusoidal_gusts(elements):
    scenario = parse_scenario(
        {"name": "sine", "duration_s": 12.0, "settle_s": 0.0, "airframe": elements}
    ).resolved()
    data = airframe_data(STATION)
    t_s = step_times_s(scenario)
    frequencies = (1.0, 3.0, 6.5, 9.0)
    amplitude = 0.3
    ratios = []
    for f_hz in frequencies:

        def gust(offset_m, f_hz=f_hz):
            # a frozen sinusoidal field: the station offset ahead of the CG leads in time
            return amplitude * np.sin(2 * np.pi * f_hz * (t_s + offset_m / TAS))

        element_set = airframe_elements(scenario, STATION)  # the bending damping derived
        inputs = af.airframe_gusts(
            gust(data.wing_ac_m),
            gust(data.tail_m),
            DT,
            TAS,
            element_set,
            data,
            wing_le_mps=gust(data.wing_le_m),
        )
        history = GustHistory(
            t_s=t_s,
            wing_mps=inputs.base_gust_mps,
            wing_centreline_mps=gust(data.wing_ac_m),
            vane_mps=gust(data.vane_m),
            tail_mps=gust(data.tail_m),
            airframe_gusts=inputs,
            elements=element_set,
        )
        _, truth = flight_stage(scenario, history)
        late = t_s > 6.0  # short period, bending and Küssner transients have decayed
        basis = np.column_stack(
            [np.sin(2 * np.pi * f_hz * t_s), np.cos(2 * np.pi * f_hz * t_s), np.ones_like(t_s)]
        )[late]
        sine, cosine, _ = np.linalg.lstsq(
            basis, truth["accel_up_true_mps2"].to_numpy()[late], rcond=None
        )[0]
        simulated = (sine + 1j * cosine) / (
            amplitude * np.exp(2j * np.pi * f_hz * data.vane_m / TAS)
        )
        reference = reference_stage(scenario, STATION, history, np.array([f_hz])).response[0]
        ratios.append(simulated / reference)
    # the reference steps the rigid body as JSBSim does: measured agreement 0.04 % in gain and
    # 0.0003 rad (the continuous model is up to 2 % off); 0.5 % leaves room for the
    # nonlinearity of a 0.3 m/s gust and the central-difference linearisation
    np.testing.assert_allclose(np.abs(ratios), 1.0, atol=0.005)
    np.testing.assert_allclose(np.angle(ratios), 0.0, atol=0.005)


# -- long record, ideal sensors with the anti-alias low-pass ---------------------------------
@pytest.fixture(scope="module")
def long_run():
    """600 s, every element on, 8 strips; ideal sensors but TR-89's 20 Hz low-pass so that the
    100 Hz record holds no aliased gust (the field carries content up to the 100 Hz step rate)."""
    scenario = _scenario(
        600.0,
        strips=8,
        instruments={"preset": "ideal", "lowpass_corner_hz": 20.0},
        **ALL_ON,
    )
    return scenario, run_scenario(scenario)


def test_estimated_response_matches_the_reference_within_r(long_run):
    scenario, result = long_run
    series = result.timeseries
    # h = 400 (4 s): Appendix A wants hΔt of 1-2 / B for the bending peak's B = 2ζf = 0.39 Hz
    cross = spectral.akaike(
        series["w_gust_est_mps"].to_numpy(), series["accel_up_mps2"].to_numpy(), 0.01, lags=400
    )
    from pipeline.experiments.gust import gust_stage

    reference = reference_stage(scenario, STATION, gust_stage(scenario, STATION), cross.f_hz)
    comparison = af.compare_response(reference, cross, band_hz=(0.45, 10.0))
    ratio = comparison.relative_difference / comparison.rel_error
    # R is Goodman's 95 % region for random error only. Where coherency is highest (0.97-0.99 at
    # 0.5-2.5 Hz, R = 1.3-3 %) the estimator's own lag-window bias (about 1 %, found by applying
    # it to the exact reference output) and eq. (1)'s reconstruction error (0.5-0.8 %) are of
    # the size of R, so fewer than 95 % of the frequencies fall inside: seeds 1-4 give 80, 95,
    # 95 and 92 % inside, and no frequency further out than 1.4, 1.5, 1.4, 1.6 R.
    assert comparison.n_defined >= 70
    assert comparison.fraction_inside >= 0.75
    assert np.nanmax(ratio) < 2.0
    # and the spectra table carries the same reference (phase with the vane→wing delay removed)
    table = result.tables["spectra"]
    assert {"gain_reference", "phase_reference_rad", "coherency_reference"} <= set(table.columns)


def test_bending_frequency_and_damping_from_the_acceleration_spectrum(long_run):
    scenario, result = long_run
    series = result.timeseries
    elastic = series["accel_up_true_mps2"] - series["accel_up_rigid_true_mps2"]
    f_hz, psd = signal.welch(elastic.to_numpy(), fs=100.0, nperseg=4096)
    band = (f_hz > 4.0) & (f_hz < 9.5)

    def model(params, f):
        level, slope, natural, damping = params
        shape = f**4 / ((natural**2 - f**2) ** 2 + (2 * damping * natural * f) ** 2)
        return level + slope * np.log(f) + np.log(shape)

    fit = optimize.least_squares(
        lambda p: model(p, f_hz[band]) - np.log(psd[band]), x0=[0.0, -2.0, 6.0, 0.1]
    )
    natural_hz, damping = fit.x[2], abs(fit.x[3])
    # the mode's force spectrum is smooth over the peak (turbulence × Sears × span weighting), a
    # power law locally; Welch at 0.024 Hz resolution resolves the 0.94 Hz half-power width
    assert natural_hz == pytest.approx(scenario.airframe.bending_frequency_hz, rel=0.02)
    bending = result.summary["airframe"]["bending"]
    assert bending["damping_source"] == "derived"  # the scenario leaves it 'auto'
    assert damping == pytest.approx(bending["damping_ratio"], rel=0.20)


# -- coherency with TR-89 instruments --------------------------------------------------------
def _coherency(result):
    table = result.tables["spectra"]
    return table["f_hz"].to_numpy(), table["coherency"].to_numpy()


def test_coherency_all_elements_on_tr89_instruments():
    result = run_scenario(_scenario(600.0, strips=8, **ALL_ON))
    f_hz, coherency = _coherency(result)
    low = (f_hz >= 0.5) & (f_hz < 4.0)
    high = (f_hz > 6.0) & (f_hz <= 10.0)
    # linear reference 0.96 at 2 Hz, 0.88 at 3 Hz, 0.82 at 3.5 Hz (0.72 at 4 Hz); the estimate's
    # standard error at 600 s, h = 100 is about 0.01 there, so the margin at 3.5 Hz is small:
    # seeds 1-4 give 0.804, 0.807, 0.816, 0.825 (and 0.07-0.12 at 6.5 Hz)
    assert np.all(coherency[low] > 0.8)
    assert np.min(coherency[high]) < 0.5


def test_coherency_all_elements_off_tr89_instruments():
    result = run_scenario(_scenario(120.0, strips=1))
    f_hz, coherency = _coherency(result)
    band = (f_hz >= 0.5) & (f_hz <= 10.0)
    # uniform gust, rigid, quasi-steady: only the instruments limit it (0.94 at 1 Hz from
    # eq. (1) and the accelerometer's gravity term near the short period, > 0.99 elsewhere)
    assert np.all(coherency[band] > 0.9)
