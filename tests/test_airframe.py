"""Airframe elements (issue 7), each against an independent result: the model file's own
coefficients, a discrete-vortex lifting line, the exact Sears function, a brute-force mass
integral, the frozen-field delay, and the linear reference's structure. No long flights here
(see test_airframe_flight.py)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
from scipy import signal, special

from pipeline import airframe as af
from pipeline.atmosphere import lateral_coherency
from pipeline.data import aircraft_root
from pipeline.experiments.gust import airframe_data, flight_stage, gust_stage
from pipeline.flight import GUST_HOOK_PROPERTIES, STATIONS, GustInput
from pipeline.scenario import parse_scenario

TAS = 75.0
DT = 0.005
STATION = STATIONS["queenair_b65"]


def _functions() -> dict[str, float]:
    root = ET.parse(aircraft_root() / "queenair_b65" / "queenair_b65.xml").getroot()
    out = {}
    for function in root.iter("function"):
        value = function.find("product/value")
        if value is not None:
            out[function.get("name").removeprefix("aero/coefficient/")] = float(value.text)
    return out


# -- the data mirror the JSBSim model --------------------------------------------------------
def test_data_mirror_the_model_file():
    coefficients = _functions()
    data = af.QUEEN_AIR
    assert coefficients["CLgust_wing"] == data.wing_lift_slope_per_rad
    assert coefficients["CLgust_tail"] == data.tail_lift_slope_per_rad
    # the whole-airplane slope is the wing's and the tail's share together
    assert coefficients["CLalpha"] == pytest.approx(
        data.wing_lift_slope_per_rad + data.tail_lift_slope_per_rad
    )
    assert coefficients["Clp"] == data.roll_damping_per_rad
    assert coefficients["Clgust"] == 1.0
    # moments: lift at the tail and at the wing AC, arms from the stations
    assert coefficients["Cmgust_tail"] == pytest.approx(
        data.tail_lift_slope_per_rad * data.tail_m / data.chord_m, abs=0.01
    )
    assert coefficients["Cmgust_wing"] == pytest.approx(
        data.wing_lift_slope_per_rad * data.wing_ac_m / data.chord_m, abs=0.01
    )
    assert coefficients["CLgust_adot"] == coefficients["CLadot"]
    assert coefficients["Cmgust_adot"] == coefficients["Cmadot"]
    assert set(af.HOOK_NAMES) == set(GUST_HOOK_PROPERTIES)
    from_stations = airframe_data(STATION)
    assert (from_stations.vane_m, from_stations.wing_ac_m, from_stations.tail_m) == (
        data.vane_m,
        data.wing_ac_m,
        data.tail_m,
    )
    assert af.WingPlanform().mean_aerodynamic_chord_m == pytest.approx(data.chord_m, rel=0.02)


# -- planform and spanwise weights -----------------------------------------------------------
def _discrete_vortex_loading(planform, angle, n_panels=400):
    """Independent lifting line: horseshoe vortices on n panels, Γ_i = ½ V c a₀ (α − w/V)."""
    edges = np.linspace(-planform.semispan_m, planform.semispan_m, n_panels + 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    chord = planform.chord_m(centres)
    # downwash at centre i per unit Γ_j (V = 1): trailing legs at the two edges of panel j
    influence = (
        1.0 / (centres[:, None] - edges[None, :-1]) - 1.0 / (centres[:, None] - edges[None, 1:])
    ) / (4.0 * np.pi)
    slope = af.planform.SECTION_LIFT_SLOPE_PER_RAD
    system = np.diag(2.0 / (slope * chord)) + influence
    gamma = np.linalg.solve(system, angle(centres))
    return edges, 2.0 * gamma  # loading c c_l = 2Γ/V


def test_lifting_line_weights_match_a_discrete_vortex_solution():
    planform = af.WingPlanform()
    strips = -planform.semispan_m + (np.arange(8) + 0.5) * planform.span_m / 8
    edges, loading = _discrete_vortex_loading(planform, np.ones_like)
    strip_of_panel = np.minimum((np.arange(loading.size) * 8) // loading.size, 7)
    widths = np.diff(edges)
    reference = np.bincount(strip_of_panel, weights=loading * widths) / np.sum(loading * widths)
    # 400 panels resolve the loading to about 0.3 % at the tip strips
    np.testing.assert_allclose(af.lift_weights(planform, strips), reference, rtol=5e-3)
    lift_slope = np.sum(loading * widths) / planform.area_m2
    glauert = af.planform.span_loading(planform, np.ones_like).lift_coefficient
    assert glauert == pytest.approx(lift_slope, rel=5e-3)
    # the model's wing share 4.76 is what this wing gives with a₀ = 0.95·2π
    assert glauert == pytest.approx(af.QUEEN_AIR.wing_lift_slope_per_rad, rel=0.02)
    # mode-shape weights too (by reciprocity the loading of a φ-shaped twist)
    mode = af.BendingMode()
    _, modal_loading = _discrete_vortex_loading(planform, mode.shape)
    modal_reference = np.bincount(strip_of_panel, weights=modal_loading * widths) / np.sum(
        loading * widths
    )
    np.testing.assert_allclose(mode.strip_weights(strips), modal_reference, atol=2e-3)
    # Schrenk's approximation, an independent estimate of the uniform loading
    schrenk = np.array(
        [
            np.trapezoid(
                planform.schrenk_loading_m(y := np.linspace(edges_a, edges_a + 13.98 / 8, 2001)), y
            )
            for edges_a in -6.99 + np.arange(8) * 13.98 / 8
        ]
    )
    np.testing.assert_allclose(
        af.lift_weights(planform, strips), schrenk / schrenk.sum(), atol=3e-3
    )


def test_roll_weights_reproduce_roll_damping_and_sign():
    planform = af.WingPlanform()
    strips = -planform.semispan_m + (np.arange(32) + 0.5) * planform.span_m / 32
    beta = af.roll_weights(planform, strips, -0.5)
    # a linear gust w = p·y rolls the airplane as a roll rate p: C_l = C_lp p b / 2V
    p_radps = 0.1
    rolling = np.sum(beta * p_radps * strips) / TAS
    # 32 strips: midpoint rule on a smooth loading, 0.1 % from the continuum
    assert rolling == pytest.approx(-0.5 * p_radps * planform.span_m / (2.0 * TAS), rel=2e-3)
    # an updraft on the right wing only rolls the airplane left (negative C_l)
    right_updraft = np.where(strips > 0.0, 1.0, 0.0)
    assert np.sum(beta * right_updraft) < 0.0
    assert np.sum(beta) == pytest.approx(0.0, abs=1e-12)


def test_strip_layout_is_checked():
    planform = af.WingPlanform()
    with pytest.raises(ValueError, match="equal strips"):
        af.lift_weights(planform, [-3.0, 3.0])
    with pytest.raises(ValueError, match="taper_ratio"):
        af.WingPlanform(taper_ratio=1.5)


# -- unsteady lift -----------------------------------------------------------------------------
def test_sears_function_two_exact_forms_agree():
    k = np.geomspace(1e-3, 3.0, 50)
    h0, h1 = special.hankel2(0, k), special.hankel2(1, k)
    theodorsen = h1 / (h1 + 1j * h0)
    bessel_form = (special.j0(k) - 1j * special.j1(k)) * theodorsen + 1j * special.j1(k)
    np.testing.assert_allclose(af.sears_function(k, "mid_chord"), bessel_form, rtol=1e-10)
    assert af.sears_function(0.0)[()] == 1.0
    # the figures: |S| ≈ 0.8 / 0.7 / 0.6 at 1, 2, 4 Hz, 75 m/s, c = 1.9 m
    magnitude = np.abs(af.sears_function(af.reduced_frequency([1.0, 2.0, 4.0], TAS, 1.9)))
    np.testing.assert_allclose(magnitude, [0.867, 0.763, 0.624], atol=1e-3)


@pytest.mark.parametrize("f_hz", [1.0, 2.0, 4.0])
def test_kussner_filter_attenuation_matches_exact_sears(f_hz):
    """Sinusoidal gust at the leading edge through the realised discrete filter."""
    t_s = np.arange(int(20.0 / DT)) * DT
    gust = np.sin(2.0 * np.pi * f_hz * t_s)
    lagged = af.kussner_filter(gust, DT, TAS, 1.9)
    late = t_s > 10.0  # the slowest exponential (0.5 s) has long decayed
    basis = np.column_stack([np.sin(2 * np.pi * f_hz * t_s), np.cos(2 * np.pi * f_hz * t_s)])[late]
    sine, cosine = np.linalg.lstsq(basis, lagged[late], rcond=None)[0]
    realised = sine + 1j * cosine
    exact = af.sears_function(af.reduced_frequency(f_hz, TAS, 1.9), "leading_edge")
    # the fit of the four exponentials is within 0.7 % of Sears up to k = 1.2
    assert abs(realised) == pytest.approx(abs(exact), rel=0.008)
    assert np.angle(realised / exact) == pytest.approx(0.0, abs=0.008)


def test_kussner_function_is_a_lift_build_up():
    s = np.linspace(0.0, 200.0, 2001)
    psi = af.kussner_function(s)
    assert psi[0] == 0.0
    assert np.all(np.diff(psi) > 0.0)
    assert psi[-1] == pytest.approx(1.0, abs=1e-2)
    # steady gain 1 and the continuous response equals the exponential sum's transform
    assert af.kussner_response(0.0)[()] == pytest.approx(1.0)


def test_unsteady_lift_in_the_gust_stage_is_sears_at_the_quarter_chord():
    """The wing's lift gust against the AC gust of a random frozen field (a 1-D field)."""
    scenario = _scenario(120.0, strips=1, unsteady_lift=True)
    gusts = gust_stage(scenario, STATION)
    lift_gust = gusts.airframe_gusts.wing_gust_mps
    f_hz, cross = signal.csd(gusts.wing_centreline_mps, lift_gust, fs=1 / DT, nperseg=4096)
    _, auto = signal.welch(gusts.wing_centreline_mps, fs=1 / DT, nperseg=4096)
    for target in (1.0, 2.0, 4.0):
        index = int(np.argmin(np.abs(f_hz - target)))
        # scipy's csd(x, y) is conj(X)·Y, so the ratio is the response from x to y
        measured = cross[index] / auto[index]
        exact = af.sears_function(af.reduced_frequency(f_hz[index], TAS, 1.9), "quarter_chord")
        # a deterministic filter of the sampled field: only the fit error of the exponentials
        assert abs(measured) == pytest.approx(abs(exact), rel=0.01)
        assert np.angle(measured / exact) == pytest.approx(0.0, abs=0.01)
    hook = gusts.airframe_gusts.hooks["wing_alpha_correction_rad"]
    np.testing.assert_allclose(hook, (lift_gust - gusts.wing_mps) / TAS)


# -- bending mode ----------------------------------------------------------------------------
def test_bending_mode_mass_model_brute_force():
    mode = af.BendingMode()
    semispan = mode.planform.semispan_m
    y = np.linspace(-semispan, semispan, 200_001)
    line = mode.wing_structure_mass_kg * mode.planform.chord_m(y) / mode.planform.area_m2
    psi = af.cantilever_shape(np.abs(y) / semispan)
    points = [
        (mode.engine_mass_kg, mode.engine_y_m),
        (mode.engine_mass_kg, -mode.engine_y_m),
        (mode.fuel_mass_kg, mode.fuel_y_m),
        (mode.fuel_mass_kg, -mode.fuel_y_m),
    ]
    moment = np.trapezoid(line * psi, y) + sum(
        m * af.cantilever_shape(abs(s) / semispan) for m, s in points
    )
    z_f = -moment / mode.airplane_mass_kg
    assert mode.fuselage_displacement == pytest.approx(z_f, rel=1e-6)
    phi = psi + z_f
    generalised = (
        np.trapezoid(line * phi**2, y)
        + sum(m * (af.cantilever_shape(abs(s) / semispan) + z_f) ** 2 for m, s in points)
        + mode.fuselage_mass_kg * z_f**2
    )
    assert mode.generalised_mass_kg == pytest.approx(generalised, rel=1e-6)
    assert mode.momentum_residual_kg == pytest.approx(0.0, abs=1e-9)
    # the uniform cantilever's first mode: tip 1, root 0, ψ'' = β⁴ψ satisfied at mid-span
    assert af.cantilever_shape(1.0)[()] == pytest.approx(1.0)
    eta = np.linspace(0.4, 0.6, 5)
    step = 1e-3
    fourth = (
        af.cantilever_shape(eta + 2 * step)
        - 4 * af.cantilever_shape(eta + step)
        + 6 * af.cantilever_shape(eta)
        - 4 * af.cantilever_shape(eta - step)
        + af.cantilever_shape(eta - 2 * step)
    ) / step**4
    np.testing.assert_allclose(
        fourth, af.bending.CANTILEVER_BETA**4 * af.cantilever_shape(eta), rtol=1e-3
    )


def test_bending_simulation_static_and_free_response():
    mode = af.BendingMode(frequency_hz=6.5, damping_ratio=0.03)
    force = np.full(2000, 1000.0)
    response = af.simulate_bending(mode, force, DT)
    # starts in static equilibrium and stays there
    np.testing.assert_allclose(response.modal_m, 1000.0 / mode.stiffness_npm, rtol=1e-9)
    np.testing.assert_allclose(response.accel_up_mps2, 0.0, atol=1e-9)
    # step change: the free oscillation has the damped frequency and the logarithmic decrement
    force[100:] = 0.0
    free = af.simulate_bending(mode, force, DT).modal_m[100:]
    peaks = signal.find_peaks(free)[0]
    period_s = np.mean(np.diff(peaks)) * DT
    damped_hz = 6.5 * np.sqrt(1.0 - 0.03**2)
    assert 1.0 / period_s == pytest.approx(damped_hz, rel=5e-3)
    decrement = np.log(free[peaks[0]] / free[peaks[5]]) / 5.0
    assert decrement / (2.0 * np.pi) == pytest.approx(0.03, rel=0.02)


# -- gust hooks ------------------------------------------------------------------------------
ALL_ON = af.AirframeElements(penetration=True, unsteady_lift=True, bending_mode=True).at_flight_condition(
    1.1582, TAS
)


def test_uniform_steady_gust_needs_no_hook():
    """A uniform, steady gust is exactly what JSBSim applies: nothing is counted twice."""
    steady = np.full(400, 1.3)
    strips = -6.99 + (np.arange(8) + 0.5) * 13.98 / 8
    gusts = af.airframe_gusts(
        np.tile(steady[:, None], (1, 8)),
        steady,
        DT,
        TAS,
        ALL_ON,
        wing_le_mps=np.tile(steady[:, None], (1, 8)),
        strip_y_m=strips,
    )
    np.testing.assert_allclose(gusts.base_gust_mps, 1.3)
    for name, values in gusts.hooks.items():
        np.testing.assert_allclose(values, 0.0, atol=1e-12, err_msg=name)
    assert gusts.modal_gust_mps[0] == pytest.approx(
        1.3 * af.BendingMode().lift_participation, rel=1e-3
    )


def test_penetration_hooks_are_the_decomposition():
    rng = np.random.default_rng(7)
    wing = signal.lfilter([0.05], [1.0, -0.95], rng.standard_normal(2000))
    tail = np.roll(wing, 14)
    elements = af.AirframeElements(penetration=True)
    gusts = af.airframe_gusts(wing, tail, DT, TAS, elements)
    assert set(gusts.hooks) == {"tail_alpha_correction_rad", "alphadot_rad_s"}
    # the model's tail coefficient 0.72 has (1 − dε/dα) = 0.55 folded in
    np.testing.assert_allclose(
        gusts.hooks["tail_alpha_correction_rad"] * 0.72, 0.72 / 0.55 * (tail - wing) / TAS
    )
    np.testing.assert_allclose(
        gusts.hooks["alphadot_rad_s"][1:-1], (wing[2:] - wing[:-2]) / (2 * DT * TAS)
    )
    assert af.airframe_gusts(wing, tail, DT, TAS, af.AirframeElements()).hooks == {}


def test_bad_arguments_are_rejected():
    wing = np.zeros(10)
    with pytest.raises(ValueError, match="wing_le_mps"):
        af.airframe_gusts(wing, wing, DT, TAS, af.AirframeElements(unsteady_lift=True))
    with pytest.raises(ValueError, match="strip_y_m"):
        af.airframe_gusts(np.zeros((10, 4)), wing, DT, TAS, af.AirframeElements())
    with pytest.raises(ValueError, match="bending_damping_ratio"):
        af.AirframeElements(bending_damping_ratio=1.5)
    with pytest.raises(TypeError):
        af.airframe_gusts(wing, wing, DT, TAS, af.AirframeElements(), spanwise=True)


# -- the gust stage --------------------------------------------------------------------------
def _scenario(duration_s, strips=1, seed=1, instruments=None, **airframe):
    data = {
        "name": "airframe",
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
        "analysis": {"error_budget": {"enabled": False}},
        "outputs": {"figures": False, "recording": False},
    }
    if instruments is not None:
        data["instruments"] = instruments
    return parse_scenario(data).resolved()


def test_tail_gust_lags_the_wing_gust_by_the_transit_time():
    gusts = gust_stage(_scenario(120.0, penetration=True), STATION)
    wing = gusts.wing_mps - gusts.wing_mps.mean()
    tail = gusts.tail_mps - gusts.tail_mps.mean()
    lags = np.arange(0, 40)
    correlation = np.array([np.dot(wing[: wing.size - k], tail[k:]) for k in lags])
    peak = int(np.argmax(correlation))
    # parabolic interpolation of the peak: sub-step lag
    left, centre, right = correlation[peak - 1 : peak + 2]
    refined = peak + 0.5 * (left - right) / (left - 2 * centre + right)
    transit_s = (STATION.wing_ac_m - STATION.tail_m) / TAS  # 5.33 m at 75 m/s: 14.2 steps
    # a frozen field sampled 14.2 steps apart: the correlation peak is smooth, the parabola
    # through three samples finds it to a few hundredths of a step
    assert refined * DT == pytest.approx(transit_s, abs=0.1 * DT)
    hook = gusts.airframe_gusts.hooks["tail_alpha_correction_rad"]
    np.testing.assert_allclose(hook, (gusts.tail_mps - gusts.wing_mps) / (0.55 * TAS))


def test_spanwise_base_gust_is_the_lift_weighted_span_mean():
    gusts = gust_stage(_scenario(30.0, strips=8), STATION)
    assert len(gusts.strip_y_m) == 8
    inputs = gusts.airframe_gusts
    assert set(inputs.hooks) == {"roll_moment_coefficient"}
    weights = af.lift_weights(af.WingPlanform(), gusts.strip_y_m)
    np.testing.assert_allclose(inputs.lift_weights, weights)
    # lift-weighted mean: less variance than the centreline, more than the plain mean
    assert np.std(gusts.wing_mps) < np.std(gusts.wing_centreline_mps)


# -- the linear reference --------------------------------------------------------------------
class _Linear:
    """A small stand-in for LongitudinalModel (short period only, per rad and m/s)."""

    tas_mps = TAS
    state_matrix = np.array(
        [
            [-0.05, 0.1, -2.7, -9.8],
            [-0.2, -1.75, 71.8, -0.4],
            [0.01, -0.22, -5.3, 0.0],
            [0, 0, 1, 0],
        ]
    )
    gust_column = np.array([0.12, -1.74, -0.22, 0.0])
    hook_columns = {
        "wing_alpha_correction_rad": np.array([4.4, -113.0, -2.5, 0.0]),
        "tail_alpha_correction_rad": np.array([0.86, -17.1, -20.1, 0.0]),
        "alphadot_rad_s": np.array([0.19, -0.75, -1.12, 0.0]),
        "roll_moment_coefficient": np.zeros(4),
    }


def test_reference_spanwise_only_is_the_coherency_weighted_uniform_response():
    f_hz = np.linspace(0.5, 10.0, 20)
    strips = -6.99 + (np.arange(8) + 0.5) * 13.98 / 8
    elements = af.AirframeElements()
    spanwise = af.reference_response(
        f_hz, _Linear(), 0.04, 3260.0, DT, elements, strip_y_m=strips, scale_length_m=500.0
    )
    uniform = af.reference_response(f_hz, _Linear(), 0.04, 3260.0, DT, elements)
    np.testing.assert_allclose(uniform.coherency, 1.0)
    weights = af.lift_weights(af.WingPlanform(), strips)
    gamma = lateral_coherency("von_karman", 2 * np.pi * f_hz[:, None] / TAS, np.abs(strips), 500.0)
    np.testing.assert_allclose(spanwise.response, uniform.response * (gamma @ weights), rtol=1e-10)
    np.testing.assert_allclose(spanwise.uniform_response, uniform.response, rtol=1e-10)
    # the coherency is what the spanwise cross-spectral matrix leaves coherent with the centreline
    between = lateral_coherency(
        "von_karman", 2 * np.pi * f_hz[:, None, None] / TAS, np.abs(strips[:, None] - strips), 500.0
    )
    expected = (gamma @ weights) ** 2 / np.einsum("i,fij,j->f", weights, between, weights)
    np.testing.assert_allclose(spanwise.coherency, expected, rtol=1e-9)


def test_reference_discrete_stepping_is_close_to_continuous():
    f_hz = np.linspace(0.5, 10.0, 20)
    continuous = af.reference_response(f_hz, _Linear(), 0.04, 3260.0, DT, ALL_ON)
    discrete = af.reference_response(
        f_hz, _Linear(), 0.04, 3260.0, DT, ALL_ON, stepping=af.RigidStepping()
    )
    # Euler steps of the pitch rate lag half a step: a few percent at most below 10 Hz
    np.testing.assert_allclose(discrete.response, continuous.response, rtol=0.05)
    assert not np.allclose(discrete.response, continuous.response, rtol=1e-4)
    assert af.RigidStepping.from_jsbsim(3, 1, 1) == af.RigidStepping()
    with pytest.raises(ValueError, match="integrator code"):
        af.RigidStepping.from_jsbsim(3, 8, 1)


# -- wiring in the flight stage --------------------------------------------------------------
def test_elements_off_fly_the_stock_model_and_on_record_their_columns():
    scenario = _scenario(10.0)
    gusts = gust_stage(scenario, STATION)
    assert gusts.airframe_gusts.hooks == {}
    _, truth = flight_stage(scenario, gusts)
    from pipeline.flight import Airplane, FlightCondition

    airplane = Airplane("queenair_b65", FlightCondition(580.0, TAS), sim_rate_hz=200.0)
    airplane.trim()
    stock = airplane.fly(GustInput(gusts.wing_mps), start_time_s=float(gusts.t_s[0]))
    np.testing.assert_array_equal(truth["accel_up_true_mps2"], stock["accel_up_true_mps2"])

    on = _scenario(10.0, strips=4, penetration=True, unsteady_lift=True, bending_mode=True)
    _, truth_on = flight_stage(on, gust_stage(on, STATION))
    for column in (
        "accel_up_rigid_true_mps2",
        "w_body_rigid_mps",
        "bending_modal_m",
        "w_gust_wing_lift_true_mps",
        "gust_hook_roll_moment_coefficient",
    ):
        assert column in truth_on.columns
    elastic = truth_on["accel_up_true_mps2"] - truth_on["accel_up_rigid_true_mps2"]
    mode = af.BendingMode()
    # the elastic acceleration is z_f q̈ of the recorded modal coordinate; the double central
    # difference of q misses the gust-driven content near the step Nyquist, a few percent rms
    q_ddot = np.gradient(np.gradient(truth_on["bending_modal_m"].to_numpy(), DT), DT)
    difference = elastic.to_numpy()[50:-50] - mode.fuselage_displacement * q_ddot[50:-50]
    assert np.std(difference) < 0.1 * np.std(elastic)


def test_aerodynamic_damping_estimate_matches_a_discrete_vortex_integral():
    mode = af.BendingMode()
    planform = mode.planform
    edges, uniform = _discrete_vortex_loading(planform, np.ones_like)
    _, own = _discrete_vortex_loading(planform, mode.shape)
    centres, widths = 0.5 * (edges[1:] + edges[:-1]), np.diff(edges)
    ratio = np.sum(mode.shape(centres) * own * widths) / np.sum(uniform * widths)
    q_bar, slope = 0.5 * 1.158 * TAS**2, 4.76
    expected = (
        q_bar
        * planform.area_m2
        * slope
        * ratio
        / TAS
        / (2.0 * mode.generalised_mass_kg * 2.0 * np.pi * mode.frequency_hz)
    )
    # 400 horseshoes against 60 Glauert terms: both converge to 0.5 %
    assert mode.aerodynamic_damping_ratio(q_bar, TAS, slope) == pytest.approx(expected, rel=0.01)


def test_results_tabulate_and_plot():
    from matplotlib.figure import Figure

    planform = af.WingPlanform()
    table = planform.to_pandas(4001)
    # the lifting-line loading integrates to C_Lα S (trapezoid error at the √ tips: 0.1 %)
    assert np.trapezoid(table["loading_m"], table["y_m"]) == pytest.approx(
        af.span_loading(planform, np.ones_like).lift_coefficient * planform.area_m2, rel=2e-3
    )
    mode = af.BendingMode()
    assert mode.to_pandas().attrs["generalised_mass_kg"] == mode.generalised_mass_kg
    response = af.simulate_bending(mode, np.sin(np.arange(400) * 0.2), DT)
    assert list(response.to_pandas().columns)[:2] == ["t_s", "modal_m"]
    steps = np.linspace(0.0, 1.0, 200)
    gusts = af.airframe_gusts(steps, steps, DT, TAS, ALL_ON, wing_le_mps=steps)
    assert {"hook_tail_alpha_correction_rad", "modal_gust_mps"} <= set(gusts.to_pandas().columns)
    f_hz = np.linspace(0.5, 10.0, 20)
    reference = af.reference_response(f_hz, _Linear(), 0.04, 3260.0, DT, ALL_ON)
    shifted = reference.remove_delay(0.05)
    np.testing.assert_allclose(
        shifted.response, reference.response * np.exp(2j * np.pi * f_hz * 0.05)
    )
    assert shifted.delay_s == 0.05 and "coherency" in shifted.to_pandas()
    rng = np.random.default_rng(3)
    gust = rng.standard_normal(6000)
    from pipeline.analysis import spectral

    cross = spectral.akaike(gust, 1.8 * gust + 0.1 * rng.standard_normal(6000), 0.01, lags=100)
    flat = af.reference_response(
        cross.f_hz[cross.f_hz < 50.0], _Linear(), 0.04, 3260.0, 0.01 / 2, af.AirframeElements()
    )
    comparison = af.compare_response(flat, cross, band_hz=(0.0, 10.0))
    assert comparison.n_defined > 0 and comparison.to_pandas().shape[0] == comparison.f_hz.size
    for figure in (
        planform.plot(),
        mode.plot(),
        response.plot(),
        gusts.plot(),
        reference.plot(),
        comparison.plot(),
    ):
        assert isinstance(figure, Figure)


def test_theodorsen_function_against_its_bessel_form_and_limits():
    # C = F + iG from the Bessel functions of the first and second kind (Bisplinghoff et al.)
    k = np.geomspace(1e-3, 20.0, 60)
    j0, j1, y0, y1 = special.j0(k), special.j1(k), special.y0(k), special.y1(k)
    denominator = (j1 + y0) ** 2 + (y1 - j0) ** 2
    real = (j1 * (j1 + y0) + y1 * (y1 - j0)) / denominator
    imaginary = -(y1 * y0 + j1 * j0) / denominator
    np.testing.assert_allclose(af.theodorsen_function(k), real + 1j * imaginary, rtol=1e-10)
    assert af.theodorsen_function(0.0)[()] == 1.0
    assert af.theodorsen_function(1e4)[()].real == pytest.approx(0.5, abs=1e-4)
    # the tabulated C(0.5) = 0.598 − 0.151i
    assert af.theodorsen_function(0.5)[()] == pytest.approx(0.5979 - 0.1507j, abs=2e-4)
    with pytest.raises(ValueError, match="k must be >= 0"):
        af.theodorsen_function(-1.0)


def test_derived_bending_damping_is_structural_plus_unsteady_aerodynamic():
    mode = af.BendingMode()
    density, chord = 1.1582, af.QUEEN_AIR.chord_m
    derived = af.derive_bending_damping(mode, density, TAS, chord, 4.76, unsteady=True)
    quasi = mode.aerodynamic_damping_ratio(0.5 * density * TAS**2, TAS, 4.76)
    k = np.pi * mode.frequency_hz * chord / TAS
    assert derived.reduced_frequency == pytest.approx(k, rel=1e-12)
    assert derived.unsteady_factor == pytest.approx(af.theodorsen_function(k)[()].real, rel=1e-12)
    assert derived.total == pytest.approx(af.STRUCTURAL_DAMPING_RATIO + quasi * derived.unsteady_factor)
    # the figures: quasi-steady ≈ 0.11, Re C(k) ≈ 0.59, total ≈ 0.07-0.08 at 580 m, 75 m/s
    assert 0.10 < quasi < 0.12 and 0.58 < derived.unsteady_factor < 0.61
    assert 0.065 < derived.total < 0.08
    # the BendingMode default is this derivation (rounded)
    assert mode.damping_ratio == pytest.approx(derived.total, abs=5e-4)
    # the half-power width resolves at TR-89's h = 100, Δf = 1/(2hΔt) = 0.5 Hz
    assert derived.half_power_width_hz >= 0.5
    # quasi-steady aerodynamic damping scales with q̄/V ∝ ρV; without unsteady lift Re C → 1
    steady = af.derive_bending_damping(mode, density / 2.0, TAS, chord, 4.76, unsteady=False)
    assert steady.unsteady_factor == 1.0
    assert steady.aerodynamic == pytest.approx(quasi / 2.0, rel=1e-12)
    with pytest.raises(ValueError, match="structural"):
        af.derive_bending_damping(mode, density, TAS, chord, structural=1.5)


def test_elements_derive_their_damping_unless_given():
    derived = af.AirframeElements(bending_mode=True, unsteady_lift=True)
    with pytest.raises(ValueError, match="at_flight_condition"):
        derived.mode()
    resolved = derived.at_flight_condition(1.1582, TAS)
    assert resolved.damping_source == "derived"
    assert resolved.mode().damping_ratio == resolved.damping.total
    assert resolved.at_flight_condition(1.0, TAS).bending_damping_ratio < resolved.bending_damping_ratio
    given = af.AirframeElements(bending_mode=True, bending_damping_ratio=0.03).at_flight_condition(
        1.1582, TAS
    )
    assert given.damping_source == "scenario" and given.mode().damping_ratio == 0.03
    assert given.to_dict()["bending_damping"]["total"] > 0.1  # quasi-steady beside the override
