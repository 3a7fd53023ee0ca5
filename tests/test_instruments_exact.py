"""The default measurement path (exact discrete chains, computed vibration) against the fine-grid
simulation it replaces (issue 18), on a real flight-stage truth.

The fine grid discretises each analog chain by the bilinear transform, whose error falls as
1/F² (the warping at f is ≈ (πf/F)²/3); the exact path is its limit F → ∞. So every comparison
here checks both a bound at the default 4 kHz and the 1/F² convergence between 4 and 8 kHz,
which a wrong propagator, start-up state, delay or vibration phase would break (its error would
not shrink with the fine grid).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest
from _synthetic_truth import synthetic_truth
from scipy import signal

from pipeline import instruments
from pipeline.data import default_scenario
from pipeline.experiments import gust as gust_experiment
from pipeline.flight import STATIONS
from pipeline.instruments import IDEAL, TR89, measure
from pipeline.reconstruct import error_budget
from pipeline.scenario import load_scenario, parse_scenario

FS_HZ = 100.0
CHANNELS = ("alpha_vane_rad", "q_radps", "accel_up_mps2")


@pytest.fixture(scope="module")
def flight():
    """The default scenario flown for 40 s (5 s settling before): a real flight-stage truth."""
    data = load_scenario(default_scenario()).to_dict()
    data["duration_s"] = 40.0
    scenario = parse_scenario(data).resolved()
    stations = STATIONS[scenario.aircraft]
    _, truth = gust_experiment.flight_stage(
        scenario, gust_experiment.gust_stage(scenario, stations)
    )
    return scenario, stations, truth


def _paths(truth, spec, seed, rate_hz):
    exact = measure(truth, spec, FS_HZ, seed, internal_rate_hz=rate_hz)  # same noise grid
    fine = measure(truth, spec, FS_HZ, seed, internal_rate_hz=rate_hz, analog="fine_grid")
    return exact, fine


def _max_difference(spec, truth, column, rate_hz, seed=3):
    exact, fine = _paths(truth, spec, seed, rate_hz)
    return float(np.max(np.abs(exact[column] - fine[column])))


# TR-89 with channel delays, no quantiser (a code flip would hide the comparison)
DELAYED = dataclasses.replace(
    TR89, quantisation_bits=None, alpha_delay_s=0.0123, q_delay_s=-0.0071, accel_delay_s=0.003
)


@pytest.mark.parametrize(
    ("column", "relative_bound"),
    [
        # vane and gyro: the bilinear phase error of the 20–25 Hz sensor × 20 Hz low-pass on
        # gust content, ≈ f·∂∠H/∂f·(πf/F)²/3 ≈ 1e-4 of the channel at 20 Hz; measured 1.4e-4 and
        # 3e-5 of the rms at 4 kHz
        ("alpha_vane_rad", 5e-4),
        ("q_radps", 2e-4),
        # accelerometer: the same plus the vibration lines, whose 4th-order low-pass attenuation
        # the warping lowers by ≈ 4·(πf/F)²/3 (0.9 % at 103 Hz); measured 2.5e-4 of the rms
        ("accel_up_mps2", 1e-3),
    ],
)
def test_exact_path_is_the_limit_of_the_fine_grid_on_a_flight(flight, column, relative_bound):
    _, _, truth = flight
    at_4k = _max_difference(DELAYED, truth, column, 4000.0)
    at_8k = _max_difference(DELAYED, truth, column, 8000.0)
    assert at_4k <= relative_bound * np.std(measure(truth, DELAYED, FS_HZ, 3)[column])
    # halving the fine step quarters the difference: the bilinear and the delay's linear
    # interpolation are both second order (measured ratios 3.7–4.7); an error of the exact path
    # would not shrink (ratio ≈ 1)
    assert 3.0 <= at_4k / at_8k <= 5.5


def _bilinear_error(frequency_hz: float, rate_hz: float, *zpks) -> float:
    """|H_bilinear − H_analog| of a chain at one frequency: how far the fine grid's
    discretisation puts a line [-]."""
    analog, discrete = 1.0 + 0j, 1.0 + 0j
    for zpk in zpks:
        analog *= instruments.analog_response(zpk, [frequency_hz])[0]
        sos = signal.zpk2sos(*signal.bilinear_zpk(*zpk, fs=rate_hz))
        discrete *= signal.sosfreqz(sos, worN=[2.0 * np.pi * frequency_hz / rate_hz])[1][0]
    return abs(discrete - analog)


def test_vibration_and_its_start_up_are_computed_as_the_fine_grid_simulates_them(flight):
    _, _, truth = flight
    spec = IDEAL.with_effects(on=["vibration", "accel_dynamics", "lowpass"])
    still = spec.with_effects(off=["vibration"])
    column = "accel_up_mps2"

    def vibration(rate_hz):
        (exact, fine), (exact_still, fine_still) = (
            _paths(truth, s, 4, rate_hz) for s in (spec, still)
        )
        return (exact - exact_still)[column].to_numpy(), (fine - fine_still)[column].to_numpy()

    exact, fine = vibration(4000.0)
    difference = np.abs(exact - fine)
    # what the tape holds of the lines: the 0.5 m/s² line at 45.8 Hz through the low-pass
    # (−28.8 dB) and the 30 Hz accelerometer (0.40), 0.0072 m/s² amplitude = 0.0051 rms; the
    # 103.1 Hz line (−56.9 dB) adds 1e-7 of power
    assert 0.0045 < np.std(exact[100:]) < 0.0055
    # after the start-up the paths differ by what the bilinear transform does to each line
    # (its |H_bilinear − H_analog|, computed here independently: 2.07e-5 m/s², 0.3 % of the
    # amplitude; measured 2.08e-5)
    shaft_hz, blade_hz = spec.vibration_frequencies_hz(float(truth["engine_rpm"].iloc[0]))
    zpks = (spec.accel_zpk(), spec.lowpass_zpk())
    bound = spec.vibration_shaft_amplitude_mps2 * _bilinear_error(shaft_hz, 4000.0, *zpks)
    bound += spec.vibration_blade_amplitude_mps2 * _bilinear_error(blade_hz, 4000.0, *zpks)
    assert np.max(difference[30:]) < 1.1 * bound
    # the start-up transient (filters started in the steady state of the first input, the
    # line's sin φ as if constant) is in both: over the first 0.3 s the difference is the same
    # bilinear error on the transient (measured 9e-5 m/s², 1.3 % of the amplitude; without the
    # transient the start differs by 0.45 m/s²)
    assert np.max(difference[:30]) < 0.03 * np.std(exact[100:]) * np.sqrt(2.0)
    exact_8k, fine_8k = vibration(8000.0)
    assert 3.0 <= np.max(difference) / np.max(np.abs(exact_8k - fine_8k)) <= 5.5


def test_a_changing_engine_speed_is_followed_to_second_order():
    # ±250 rpm every 5 s (df/dt up to 12 Hz/s on the blade line): the quasi-steady line plus the
    # first chirp correction; what is left does not shrink with the fine grid and is the
    # approximation's own error, measured 2e-6 m/s² (0.03 % of the recorded vibration). Without
    # the chirp correction it is 8e-5 m/s² (1.3 %).
    truth = synthetic_truth(duration_s=20.0, sigma_w_mps=1.0, seed=18)
    truth = truth.assign(engine_rpm=2750.0 + 250.0 * np.sin(2.0 * np.pi * truth["t_s"] / 5.0))
    spec = IDEAL.with_effects(on=["vibration", "accel_dynamics", "lowpass"])
    exact, fine = _paths(truth, spec, 3, 16000.0)
    vibration = exact["accel_up_mps2"] - measure(truth, IDEAL, FS_HZ, 3)["accel_up_mps2"]
    difference = np.abs(exact["accel_up_mps2"] - fine["accel_up_mps2"])
    assert np.max(difference) < 0.003 * np.std(vibration)


def test_the_pointwise_nonlinear_inputs_splined_at_the_truth_samples(flight):
    # the exact path splines arctan(w_rel/u_rel) and cos θ cos φ from their values at the truth
    # samples; the fine path takes them of the splined truth. Between samples (mid-points,
    # where they differ most) the two differ by O(h⁴) of the signals' curvature: measured
    # 1.4e-7 rad (rms 1e-8, of a 7.7e-3 rad flow angle) and 6e-9 m/s² in g·tilt
    _, _, truth = flight
    prepared = instruments._prepare_truth(truth, FS_HZ, TR89, None)
    vane_tilt = prepared.inputs(TR89.vane_arm_m)[:2]
    t_knots = prepared.t_truth
    half_step = np.full(len(t_knots) - 1, 0.5 * (t_knots[1] - t_knots[0]))
    columns = instruments._spline_columns(prepared, t_knots[:-1] + half_step)
    arctan_of_spline = instruments.vane_flow_angle_rad(columns, TR89.vane_arm_m)
    tilt_of_spline = np.cos(columns["theta_true_rad"]) * np.cos(columns["phi_rad"])
    assert np.max(np.abs(instruments._horner(vane_tilt[0], half_step) - arctan_of_spline)) < 1e-6
    assert np.max(np.abs(instruments._horner(vane_tilt[1], half_step) - tilt_of_spline)) < 1e-8
    # at the truth samples themselves the two are the same numbers
    at_knots = instruments._spline_columns(prepared, t_knots[:-1])
    np.testing.assert_allclose(
        vane_tilt[0][:, 3], instruments.vane_flow_angle_rad(at_knots, TR89.vane_arm_m), atol=1e-15
    )


def test_downstream_results_differ_by_far_less_than_their_standard_errors(flight):
    scenario, stations, truth = flight
    spec = scenario.instruments.resolve()  # tr89 as run, quantiser included
    seed = gust_experiment.seed_sequence(scenario.seed, "instruments")
    results = {}
    for analog in instruments.ANALOG_PATHS:
        tape = measure(truth, spec, FS_HZ, seed, analog=analog)
        tape = gust_experiment.reconstruction_stage(
            tape, spec, scenario.flight.tas_mps, scenario.analysis
        )
        tape = tape[tape["t_s"] >= -1e-9].reset_index(drop=True)
        analysis = gust_experiment.record_analysis(
            scenario.analysis, tape, FS_HZ, scenario.flight.tas_mps,
            stations.vane_m - stations.wing_ac_m,
        )  # fmt: skip
        results[analog] = (tape["w_gust_est_mps"].to_numpy(), analysis)
    (gust, exact), (gust_fine, fine) = results["exact"], results["fine_grid"]
    # σ_w: the standard error of an rms is at least σ/√(2N) (N independent samples; the
    # record's correlation only makes it larger); measured difference 1.5e-3 of that bound
    sigma = np.std(gust)
    assert abs(sigma - np.std(gust_fine)) < 0.02 * sigma / np.sqrt(2.0 * len(gust))
    # response-function gain at a few frequencies, against its own relative standard error
    # (measured ≤ 0.005 standard errors over 0.5–8 Hz)
    cross, cross_fine = exact["cross"], fine["cross"]
    for frequency_hz in (0.5, 1.0, 2.0, 5.0, 8.0):
        i = int(np.argmin(np.abs(cross.f_hz - frequency_hz)))
        standard_error = cross.gain[i] * cross.gain_rel_se[i]
        assert abs(cross.gain[i] - cross_fine.gain[i]) < 0.05 * standard_error
    # the spectral slope (measured 0.0015 standard errors)
    assert abs(exact["slope"].slope - fine["slope"].slope) < 0.05 * exact["slope"].stderr


def test_exact_path_is_bit_identical_for_the_same_seed_and_its_streams_independent(flight):
    _, _, truth = flight
    first = measure(truth, DELAYED, FS_HZ, np.random.SeedSequence(7))
    again = measure(truth, DELAYED, FS_HZ, 7)
    pd.testing.assert_frame_equal(first, again, check_exact=True)
    quiet = measure(truth, DELAYED.with_effects(off=["accel_noise"]), FS_HZ, 7)
    assert quiet["alpha_vane_rad"].equals(first["alpha_vane_rad"])
    assert not quiet["accel_up_mps2"].equals(first["accel_up_mps2"])


def test_without_a_delay_both_paths_record_the_same_noise():
    truth = synthetic_truth(duration_s=10.0, sigma_w_mps=1.0, seed=5)
    noise_only = IDEAL.with_effects(on=["vane_noise", "gyro_noise", "accel_noise", "lowpass"])
    quiet = IDEAL.with_effects(on=["lowpass"])
    exact = measure(truth, noise_only, FS_HZ, 2)
    fine = measure(truth, noise_only, FS_HZ, 2, analog="fine_grid")
    for column in CHANNELS:
        noise = exact[column] - measure(truth, quiet, FS_HZ, 2)[column]
        fine_noise = fine[column] - measure(truth, quiet, FS_HZ, 2, analog="fine_grid")[column]
        # the same draws through the same discrete low-pass: rounding only
        np.testing.assert_allclose(noise, fine_noise, rtol=0.0, atol=1e-9 * np.std(noise))


def test_propagation_matches_the_step_by_step_recursion():
    chain = instruments._LinearChain.of(TR89.vane_zpk(), TR89.lowpass_zpk())
    transition, forcing = chain.propagators(1.0 / 200.0)
    coefficients = np.random.default_rng(1).standard_normal((1003, 4))  # not a block multiple
    x0 = chain.steady_state(0.3)
    expected = [x0]
    for row in coefficients:
        expected.append(transition @ expected[-1] + forcing @ row)
    states = instruments._propagate(transition, forcing, x0, coefficients)
    np.testing.assert_allclose(states, np.array(expected), rtol=0.0, atol=1e-12)


def test_propagators_are_the_exact_response_to_a_polynomial_input():
    # a second-order section driven by u = σ³ from rest, against the convolution integral
    # ∫ h(σ − s)·s³ ds evaluated by a fine trapezoid (independent of the matrix exponential)
    chain = instruments._LinearChain.of(TR89.gyro_zpk())
    step_s = 0.01
    transition, forcing = chain.propagators(step_s)
    s = np.linspace(0.0, step_s, 20001)
    # impulse response of the states: e^{A(h − s)}·B, by the eigen-decomposition
    values, vectors = np.linalg.eig(chain.a)
    modal_input = np.linalg.solve(vectors, chain.b)[:, None]
    kernel = (vectors @ (np.exp(np.outer(values, step_s - s)) * modal_input)).real
    # trapezoid error h²/12·max|f''| over 20 000 panels: ~1e-9 relative
    expected = np.trapezoid(kernel * s**3, s, axis=1)
    np.testing.assert_allclose(forcing[:, 0], expected, rtol=1e-6)
    modal = vectors @ np.diag(np.exp(values * step_s)) @ np.linalg.inv(vectors)
    np.testing.assert_allclose(transition, modal.real, atol=1e-12)


def test_error_budget_measures_on_the_path_it_is_given(flight):
    _, _, truth = flight
    seed = np.random.SeedSequence(18, spawn_key=(1,))
    spec = TR89
    kwargs = dict(effects=False, evaluate_from_s=0.0)
    exact = error_budget(truth, spec, FS_HZ, seed, 75.0, **kwargs)
    tape = measure(truth, spec, FS_HZ, seed)
    assert error_budget(truth, spec, FS_HZ, seed, 75.0, measured=tape, **kwargs).to_dict() == (
        exact.to_dict()
    )
    fine = error_budget(truth, spec, FS_HZ, seed, 75.0, analog="fine_grid", **kwargs)
    # the two paths' tapes differ by ≤ 1 quantiser step here and there: the budget's rms error
    # moves by far less than its own size
    assert fine.rms_error_mps == pytest.approx(exact.rms_error_mps, rel=1e-3)
    with pytest.raises(ValueError, match="analog"):
        error_budget(truth, spec, FS_HZ, seed, 75.0, analog="bilinear", **kwargs)
