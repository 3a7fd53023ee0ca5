"""TR-238's identification methods against independent truth.

References kept here: the analytic step and ramp responses of the model family, superposed over
the recorded input (brute force, no state-transition matrices); the quadratic formula for the
two-state torque balance; a hand-written slew-rate limiter.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.analysis import identify, spectral
from pipeline.analysis.identify import TransferModel
from pipeline.analysis.identify.random_signal import _LagWindowCross

DT = 0.01


# ---- brute-force references ------------------------------------------------------------------
def _coefficients(model: TransferModel):
    """G = K[1 − A e^{−t/T} − B e^{−t/T₂}] step response (D = K a when T₂ = 0)."""
    k, t1, a, t2 = model.gain, model.time_constant_s, model.lead, model.second_time_constant_s
    if t2 == 0:
        return k, [(1.0 - a, t1)]
    return k, [((t1 - a * t1) / (t1 - t2), t1), ((a * t1 - t2) / (t1 - t2), t2)]


def step_response(model: TransferModel, t):
    k, terms = _coefficients(model)
    t = np.asarray(t, dtype=float)
    out = np.ones_like(t)
    for weight, lag in terms:
        out -= weight * np.exp(-np.clip(t, 0, None) / lag)
    return np.where(t >= 0, k * out, 0.0)


def ramp_response(model: TransferModel, t):
    """∫₀ᵗ step response."""
    k, terms = _coefficients(model)
    t = np.clip(np.asarray(t, dtype=float), 0, None)
    out = t.copy()
    for weight, lag in terms:
        out -= weight * lag * (1.0 - np.exp(-t / lag))
    return k * out


def superpose(model: TransferModel, u, dt, hold):
    """Output deviation at the samples by superposing analytic responses (exact for the hold)."""
    u = np.asarray(u, dtype=float)
    t = np.arange(u.size) * dt
    lag = t[:, None] - t[None, :] - model.dead_time_s
    if hold == "zoh":
        jumps = np.diff(u, prepend=u[0])
        # a jump at t_k acts from t_k on: right-continuous at the sample instants
        response = np.where(lag >= -1e-12, step_response(model, np.maximum(lag, 0.0)), 0.0)
        return response @ jumps
    slopes = np.diff(u) / dt
    kinks = np.diff(np.concatenate(([0.0], slopes, [0.0])))
    return ramp_response(model, lag) @ kinks


MODELS = [
    TransferModel(1100.0, 0.25, 0.0, 0.0, 0.0, "lag"),
    TransferModel(1100.0, 0.25, 0.0, 0.0, 0.0234, "lag"),
    TransferModel(50.0, 0.3, 2.5, 0.0, 0.0317, "leadlag"),
    TransferModel(1.5, 0.3, 0.0, 0.1, 0.05, "lag2"),
    TransferModel(1.5, 0.3, 2.5, 0.07, 0.0317, "leadlag2"),
    TransferModel(1.5, 0.3, 0.0, 0.1, 0.0137, "lag2"),  # a dead time between samples
]


@pytest.mark.parametrize("model", MODELS, ids=lambda m: f"{m.structure}-{m.dead_time_s}")
@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_exact_discrete_simulation_matches_analytic_superposition(model, hold):
    rng = np.random.default_rng(3)
    u = np.cumsum(rng.normal(size=300)) * 0.01
    u[:3] = u[0]
    expected = superpose(model, u, DT, hold)
    got = identify.simulate(model, u, DT, hold)
    # both are exact: agreement to rounding
    assert np.max(np.abs(got - expected)) < 1e-9 * np.max(np.abs(expected))


@settings(max_examples=25, deadline=None)
@given(
    gain=st.floats(-100, 100).filter(lambda g: abs(g) > 1e-3),
    t_s=st.floats(0.02, 2.0),
    ratio=st.floats(0.0, 0.8),
    lead=st.floats(-3.0, 5.0),
    dead_samples=st.floats(0.0, 6.0),
)
def test_discrete_filter_property(gain, t_s, ratio, lead, dead_samples):
    t2 = ratio * t_s if ratio > 0.05 else 0.0
    model = TransferModel(gain, t_s, lead, t2, dead_samples * DT, "leadlag2")
    u = np.sin(np.arange(120) * 0.3) + (np.arange(120) > 40)
    for hold in ("zoh", "foh"):
        expected = superpose(model, u - u[0], DT, hold)
        got = identify.simulate(model, u, DT, hold)
        assert np.allclose(got, expected, atol=1e-9 * (1 + np.max(np.abs(expected))))
    b, a = identify.discrete_filter(model, DT)
    assert b.sum() / a.sum() == pytest.approx(gain, rel=1e-9)  # the holds keep the DC gain


def test_discrete_frequency_response_is_the_sampled_systems():
    model = TransferModel(3.0, 0.2, 1.5, 0.05, 0.013, "leadlag2")
    f_hz = np.array([0.3, 2.0, 11.0])
    response = model.frequency_response(f_hz, DT, "zoh")
    # a long sinusoid through the exact simulation, fundamental read by projection
    n = 20000
    t = np.arange(n) * DT
    for f, expected in zip(f_hz, response, strict=True):
        u = np.sin(2 * np.pi * f * t)
        y = identify.simulate(model, u, DT, "zoh")[n // 2 :]
        tail = t[n // 2 :]
        basis = np.column_stack([np.sin(2 * np.pi * f * tail), np.cos(2 * np.pi * f * tail)])
        s, c = np.linalg.lstsq(basis, y, rcond=None)[0]
        assert complex(s, c) == pytest.approx(expected, rel=1e-6)
    # the continuous response at low frequency: the hold's delay Δ/2 is the only difference
    low = model.frequency_response([0.05])[0] * np.exp(-1j * np.pi * 0.05 * DT)
    assert model.frequency_response([0.05], DT)[0] == pytest.approx(low, rel=1e-4)


# ---- fits ------------------------------------------------------------------------------------
STEP_INPUT = np.concatenate([np.zeros(50), np.full(300, 0.02), np.zeros(300), np.full(250, -0.01)])


@pytest.mark.parametrize("model", MODELS[:5], ids=lambda m: m.structure)
def test_time_fit_recovers_exact_models(model):
    y = identify.simulate(model, STEP_INPUT, DT) + 7.0
    fit = identify.fit_time_response(STEP_INPUT, y, DT, model.structure, max_dead_time_s=0.1)
    got = fit.model
    assert got.gain == pytest.approx(model.gain, rel=1e-6)
    assert got.time_constant_s == pytest.approx(model.time_constant_s, rel=1e-6)
    assert got.second_time_constant_s == pytest.approx(model.second_time_constant_s, abs=1e-6)
    assert fit.offset == pytest.approx(7.0, abs=1e-6 * abs(model.gain))
    if model.structure == "leadlag":
        # a feedthrough behind a sampled (held) input: lead and the fraction of a sample of dead
        # time trade off exactly; the family spans one sample and ≈ Δ/(aT) in a
        assert abs(got.dead_time_s - model.dead_time_s) <= DT
        assert got.lead == pytest.approx(model.lead, rel=0.05)
    else:
        assert got.dead_time_s == pytest.approx(model.dead_time_s, abs=1e-6)
        assert got.lead == pytest.approx(model.lead, abs=1e-6)


def test_time_fit_with_noise_is_unbiased_within_its_scatter():
    rng = np.random.default_rng(11)
    model = TransferModel(1000.0, 0.25, 0.0, 0.0, 0.02, "lag")
    clean = identify.simulate(model, STEP_INPUT, DT)
    values = []
    for _ in range(12):
        noisy = clean + rng.normal(0.0, 0.5, clean.size)
        values.append(
            identify.fit_time_response(STEP_INPUT, noisy, DT, "lag").model.time_constant_s
        )
    values = np.array(values)
    # mean within 4 standard errors of the truth (seeded Monte Carlo)
    assert abs(values.mean() - 0.25) < 4 * values.std(ddof=1) / math.sqrt(values.size)
    assert values.std(ddof=1) < 0.01


def test_frequency_fit_recovers_models():
    f_hz = np.geomspace(0.03, 20.0, 18)
    for model in MODELS[:5]:
        fit = identify.fit_frequency_response(
            f_hz, model.frequency_response(f_hz), model.structure, max_dead_time_s=0.1
        )
        assert fit.model.gain == pytest.approx(model.gain, rel=1e-6)
        assert fit.model.time_constant_s == pytest.approx(model.time_constant_s, rel=1e-6)
        assert fit.model.dead_time_s == pytest.approx(model.dead_time_s, abs=1e-6)
        assert fit.model.lead == pytest.approx(model.lead, abs=1e-6)


def test_structure_choice_follows_the_data():
    y2 = identify.simulate(TransferModel(1100.0, 0.25, 0.0, 0.09, 0.0, "lag2"), STEP_INPUT, DT)
    y1 = identify.simulate(TransferModel(1100.0, 0.25, 0.0, 0.0, 0.0, "lag"), STEP_INPUT, DT)
    for y, expected in ((y2, "lag2"), (y1, "lag")):
        fits = {s: identify.fit_time_response(STEP_INPUT, y, DT, s) for s in ("lag", "lag2")}
        chosen = identify.select_structure(fits, "lag", "lag2", resolution_s=DT / 2)
        assert chosen.model.structure == expected
        assert set(chosen.alternatives) == {"lag", "lag2"}
        assert chosen.reason.startswith(expected)


def test_step_segments_and_per_step_fits():
    u = STEP_INPUT
    segments = identify.step_segments(u)
    assert [(s, d) for s, _, d in segments] == [(50, "up"), (350, "down"), (650, "down")]
    model = TransferModel(100.0, 0.2, 0.0, 0.0, 0.01, "lag")
    analysis = identify.fit_steps(u, identify.simulate(model, u, DT), DT, "lag")
    assert len(analysis.steps) == 3
    for step in analysis.steps:
        assert step.fit.model.time_constant_s == pytest.approx(0.2, rel=1e-6)
    summary = analysis.summary()
    assert summary["spread"]["time_constant_s"] < 1e-6
    assert abs(summary["asymmetry"]["gain"]) < 1e-6
    assert len(analysis.to_pandas()) == 3


def test_fixed_lag_per_step():
    u = STEP_INPUT
    model = TransferModel(5.0, 0.2, 2.0, 0.0, 0.0, "leadlag")
    fixed = [{"time_constant_s": 0.2}] * 3
    analysis = identify.fit_steps(u, identify.simulate(model, u, DT), DT, "leadlag", fixed=fixed)
    assert all(s.fit.model.time_constant_s == 0.2 for s in analysis.steps)
    assert analysis.mean("lead") == pytest.approx(2.0, rel=1e-6)
    with pytest.raises(ValueError, match="fixed"):
        identify.fit_steps(u, u, DT, "lag", fixed=[{}])


# ---- static prediction -----------------------------------------------------------------------
def test_static_prediction_single_state_is_tr238s_formulas():
    c = 2 * math.pi / 60
    partials = identify.TorqueBalancePartials(
        inertia_kgm2=2.0,
        torque_speed=-0.8,
        torque_input=900.0,
        outputs={"x": (-0.05, 0.0, 100.0)},
    )
    prediction = identify.static_prediction(partials)
    t_e, k_e = -2.0 * c / -0.8, 900.0 / 0.8
    assert prediction.speed.time_constant_s == pytest.approx(t_e)
    assert prediction.speed.gain == pytest.approx(k_e)
    k_x = 100.0 - (-0.05) * 900.0 / -0.8
    a_x = 1.0 / (1.0 - (-0.05) * 900.0 / (100.0 * -0.8))
    assert prediction.outputs["x"].gain == pytest.approx(k_x)
    assert prediction.outputs["x"].lead == pytest.approx(a_x)
    assert prediction.quasi_steady["outputs"]["x"]["lead"] == pytest.approx(a_x)
    assert prediction.quasi_steady["time_constant_s"] == pytest.approx(t_e)


def test_static_prediction_with_intake_lag():
    c = 2 * math.pi / 60
    inertia, q_n, q_m, m_n, m_u, t_m = 2.5, -0.4, 0.004, -20.0, 1.6e5, 0.1
    partials = identify.TorqueBalancePartials(
        inertia_kgm2=inertia,
        torque_speed=q_n,
        torque_input=0.0,
        intake_lag_s=t_m,
        torque_intake=q_m,
        intake_speed=m_n,
        intake_input=m_u,
        outputs={"map": (0.0, 1.0, 0.0)},
    )
    prediction = identify.static_prediction(partials)
    # det(sI − A) = s² + p s + q with A = [[q_n/Ic, q_m/Ic], [m_n/T_m, −1/T_m]]
    a11, a12, a21, a22 = q_n / (inertia * c), q_m / (inertia * c), m_n / t_m, -1 / t_m
    p, q = -(a11 + a22), a11 * a22 - a12 * a21
    roots = sorted([(-p + math.sqrt(p * p - 4 * q)) / 2, (-p - math.sqrt(p * p - 4 * q)) / 2])
    lags = sorted([-1 / r for r in roots], reverse=True)
    assert prediction.speed.time_constant_s == pytest.approx(lags[0])
    assert prediction.speed.second_time_constant_s == pytest.approx(lags[1])
    gain = -(q_m * m_u) / (q_n + q_m * m_n)
    assert prediction.speed.gain == pytest.approx(gain)
    # MAP = m: (s − a11)·(m_u/T_m) / det → K(1 + aT s) with aT = −1/a11
    assert prediction.outputs["map"].lead * lags[0] == pytest.approx(-1 / a11)
    with pytest.raises(ValueError, match="stable"):
        identify.static_prediction(
            identify.TorqueBalancePartials(inertia_kgm2=1.0, torque_speed=0.1, torque_input=1.0)
        )


# ---- sine and random methods -----------------------------------------------------------------
def test_sine_response_reads_gain_and_phase():
    model = TransferModel(2.0, 0.3, 0.0, 0.0, 0.02, "lag")
    records = []
    for f in (0.1, 1.0, 5.0):
        t = np.arange(int(round(3 / (f * DT)))) * DT
        g = model.frequency_response([f])[0]
        u = 0.5 + 0.02 * np.sin(2 * np.pi * f * t)
        y = 10 + 0.02 * abs(g) * np.sin(2 * np.pi * f * t + np.angle(g))
        records.append((u, y, f))
    response = identify.sine_response(records, DT)
    assert np.allclose(response.response, model.frequency_response(response.f_hz), rtol=1e-9)
    assert np.all(response.distortion < 1e-9)
    assert len(response.to_pandas()) == 3


def test_random_signal_method_recovers_the_model_and_reproduces_the_estimator():
    rng = np.random.default_rng(5)
    u = np.where(rng.random(2048) < 0.5, -0.02, 0.02)
    u[0] = 0.0  # the record starts at the steady point
    dt = 0.015
    model = TransferModel(1100.0, 0.25, 0.0, 0.09, 0.02, "lag2")
    # independent simulation: lfilter of the ZOH-equivalent from the analytic step response
    y = superpose(model, u, dt, "zoh")
    result = identify.random_signal_analysis(u, y, dt, 256, 3, ("lag", "lag2"), max_dead_time_s=0.1)
    got = result.fit.model
    assert got.structure == "lag2"
    assert got.gain == pytest.approx(1100.0, rel=1e-5)
    assert got.time_constant_s == pytest.approx(0.25, rel=1e-5)
    assert got.dead_time_s == pytest.approx(0.02, abs=1e-5)
    # the fit's estimator is the Akaike estimator's own arithmetic
    estimator = _LagWindowCross(u, dt, 256, 3)
    spectrum = spectral.akaike(
        u, y, dt, lags=256, window="TR238", shift=0, pad_factor=3, prewhiten=False
    )
    ratio = estimator.cross(y) / estimator.cross(u)
    # where the window's matrix is admissible; elsewhere (a third of the padded frequencies of
    # this noise-free, steeply falling output) the estimate is the positive window's
    valid = spectrum.valid
    assert valid.mean() > 0.5
    assert np.allclose(ratio[valid], spectrum.frequency_response[valid], rtol=1e-9)
    # impulse response: the sampled system's, h_k per second (edge terms of the finite record)
    pulse = superpose(model, np.r_[0.0, 1.0, np.zeros(256)], dt, "zoh")[1:]
    h_true = pulse / dt  # response to a one-sample unit pulse, per second
    # the biased correlations' end terms (≈ lag/M with the response's ≈ 17-sample memory) and
    # the mean removal: a few per cent of the peak
    assert np.max(np.abs(result.impulse_response[:100] - h_true[:100])) < 0.03 * np.max(h_true)
    assert result.dead_time_impulse_s <= 0.02 + dt


def test_resonance_fit_recovers_a_governed_loop():
    f_hz = np.geomspace(0.05, 15.0, 80)
    for washout in (True, False):
        truth = identify.ResonanceFit(230.0, 3.0, 0.1, 0.097, 0.004, washout, 0.0, 0)
        fit = identify.fit_resonance(
            f_hz, truth.frequency_response(f_hz), washout, max_dead_time_s=0.02, lag=True
        )
        assert fit.natural_frequency_hz == pytest.approx(3.0, rel=1e-6)
        assert fit.damping_ratio == pytest.approx(0.1, rel=1e-5)
        assert fit.lag_s == pytest.approx(0.097, rel=1e-5)
        assert fit.gain == pytest.approx(230.0, rel=1e-6)
        assert fit.peak_gain == pytest.approx(abs(truth.frequency_response([3.0])[0]), rel=1e-6)


# ---- linearity -------------------------------------------------------------------------------
def _slew_limited(u, gain, rate_up, rate_down, dt):
    """y follows K·u at most at the given rates (a hand-written rate limiter)."""
    y = np.empty_like(u)
    y[0] = gain * u[0]
    for k in range(1, u.size):
        target = gain * u[k - 1]
        step = np.clip(target - y[k - 1], -rate_down * dt, rate_up * dt)
        y[k] = y[k - 1] + step
    return y


def test_linearity_check_flags_a_rate_limiter_and_passes_a_lag():
    amplitudes = [0.005, 0.01, 0.02, 0.04, 0.08]
    for limited in (True, False):
        t_values, gains, ups, downs = [], [], [], []
        for amplitude in amplitudes:
            u = np.concatenate([np.zeros(20), np.full(300, amplitude), np.zeros(300)])
            if limited:
                y = _slew_limited(u, 94.0, 23.0, 70.0, DT)
            else:
                y = identify.simulate(TransferModel(94.0, 0.2, structure="lag"), u, DT)
            analysis = identify.fit_steps(u, y, DT, "lag")
            rate = np.diff(y) / DT
            t_values.append(analysis.mean("time_constant_s"))
            gains.append(analysis.mean("gain"))
            ups.append(rate.max())
            downs.append(-rate.min())
        check = identify.linearity_check(amplitudes, t_values, gains, ups, downs)
        assert check.rate_limited is limited
        if limited:
            assert check.slew_rate_up == pytest.approx(23.0, rel=1e-9)
            assert check.slew_rate_down == pytest.approx(70.0, rel=1e-9)
            assert check.time_constant_exponent > 0.8
        else:
            assert check.rate_exponent == pytest.approx(1.0, abs=0.01)


# ---- arguments -------------------------------------------------------------------------------
def test_bad_arguments_are_rejected():
    with pytest.raises(ValueError, match="structure"):
        TransferModel(1.0, 0.1, structure="lag3")
    with pytest.raises(ValueError, match="time_constant_s"):
        TransferModel(1.0, 0.0)
    with pytest.raises(ValueError, match="hold"):
        identify.simulate(TransferModel(1.0, 0.1), np.ones(4), DT, hold="spline")
    with pytest.raises(ValueError, match="same length"):
        identify.fit_time_response(np.ones(10), np.ones(9), DT)
    with pytest.raises(ValueError, match="does not change"):
        identify.fit_time_response(np.ones(10), np.ones(10), DT)
    with pytest.raises(ValueError, match="fixed"):
        identify.fit_time_response(STEP_INPUT, STEP_INPUT, DT, "lag", fixed={"lead": 1.0})
    with pytest.raises(ValueError, match="dead_time_s must be >= 0"):
        TransferModel(1.0, 0.1, dead_time_s=-0.001)
    with pytest.raises(TypeError):  # the negative dead-time bound is gone
        identify.fit_time_response(STEP_INPUT, STEP_INPUT, DT, "lag", min_dead_time_s=-0.001)
    with pytest.raises(ValueError, match="frequencies"):
        identify.fit_frequency_response([0.0, 1.0, 2.0], [1, 1, 1])
    with pytest.raises(TypeError):
        identify.simulate(TransferModel(1.0, 0.1), np.ones(4), DT, holdd="zoh")


def test_results_plot_and_tabulate():
    from matplotlib.figure import Figure

    model = TransferModel(2.0, 0.3, 1.5, 0.05, 0.01, "leadlag2")
    y = identify.simulate(model, STEP_INPUT, DT)
    steps = identify.fit_steps(STEP_INPUT, y, DT, "leadlag2")
    records = [
        (np.sin(np.arange(300) * 0.1), np.sin(np.arange(300) * 0.1 - 0.2), 0.1 / (2 * np.pi * DT))
    ]
    sine = identify.sine_response(records, DT)
    rng = np.random.default_rng(1)
    u = np.where(rng.random(1024) < 0.5, -1.0, 1.0)
    random_result = identify.random_signal_analysis(u, identify.simulate(model, u, DT), DT, 128)
    partials = identify.TorqueBalancePartials(inertia_kgm2=1.0, torque_speed=-1.0, torque_input=1.0)
    check = identify.linearity_check([1, 2], [0.1, 0.1], [1, 1], [1, 2], [1, 2])
    resonance = identify.ResonanceFit(1.0, 2.0, 0.1, 0.0, 0.0, True, 0.0, 0)
    objects = [
        model,
        steps.steps[0].fit,
        steps,
        sine,
        random_result,
        check,
        resonance,
        identify.static_prediction(partials),
    ]
    for item in objects:
        assert isinstance(item.plot(), Figure)
        assert len(item.to_pandas()) >= 1
    assert sine.plot(model).axes


# ---- models out: python-control and summary.json forms --------------------------------------
@pytest.mark.parametrize("model", MODELS, ids=lambda m: f"{m.structure}-{m.dead_time_s}")
def test_models_leave_as_python_control_transfer_functions(model):
    control = pytest.importorskip("control")
    system = model.to_control()
    assert system.delay_s == model.dead_time_s
    assert system.dcgain() == pytest.approx(model.gain, rel=1e-12)
    lags = [model.time_constant_s] + [model.second_time_constant_s] * (
        model.second_time_constant_s > 0
    )
    assert np.sort(system.poles().real) == pytest.approx(np.sort([-1 / t for t in lags]))
    # the summary form rebuilds the same system with control.tf alone
    form = model.transfer_function()
    assert form["variable"] == "s" and form["delay_s"] == model.dead_time_s
    rebuilt = control.tf(form["num"], form["den"])
    f_hz = np.array([0.05, 0.7, 4.0, 30.0])
    s = 2j * np.pi * f_hz
    delay = np.exp(-s * model.dead_time_s)
    # python-control's evaluation against the model's own (scipy.signal.freqs) response
    assert rebuilt(s) * delay == pytest.approx(model.frequency_response(f_hz), rel=1e-12)
    # a Padé approximant carries the delay: exact at low frequency, delay_s then 0
    pade = model.to_control(pade_order=4)
    assert pade.delay_s == 0.0
    low = f_hz[:2]
    assert pade(2j * np.pi * low) == pytest.approx(model.frequency_response(low), rel=1e-6)


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_sampled_systems_equal_python_controls_for_whole_sample_delays(hold):
    control = pytest.importorskip("control")
    for model in (
        TransferModel(1100.0, 0.25, 0.0, 0.0, 2 * DT, "lag"),
        TransferModel(1.5, 0.3, 2.5, 0.07, 0.0, "leadlag2"),
        TransferModel(50.0, 0.3, 2.5, 0.0, 3 * DT, "leadlag"),
    ):
        ours = model.to_control(dt_s=DT, hold=hold)
        theirs = control.sample_system(model.to_control(), DT, hold)
        delay = round(model.dead_time_s / DT)
        f_hz = np.array([0.1, 3.0, 20.0, 45.0])
        z = np.exp(2j * np.pi * f_hz * DT)
        assert ours(z) == pytest.approx(theirs(z) * z**-delay, rel=1e-9)
    # a fraction of a sample: against the brute-force superposition of analytic responses
    model = TransferModel(1.5, 0.3, 2.5, 0.07, 0.0317, "leadlag2")
    u = np.r_[np.zeros(5), np.sin(np.arange(200) * 0.2)]
    system = model.to_control(dt_s=DT, hold=hold)
    response = control.forced_response(system, T=np.arange(u.size) * DT, U=u)
    assert response.outputs == pytest.approx(superpose(model, u, DT, hold), abs=1e-9)


def _leading(model, u, dt, lead_s):
    """The model's exact response to a held input, sampled ``lead_s`` (< dt) early."""
    later = TransferModel(**{**model.to_dict(), "dead_time_s": dt - lead_s})
    y = superpose(later, u, dt, "zoh")
    return np.concatenate((y[1:], [y[-1]]))  # one sample earlier: leads by lead_s


def test_an_output_leading_its_input_is_reported_not_modelled():
    model = TransferModel(1000.0, 0.25, 0.0, 0.08, 0.0, "lag2")
    u = STEP_INPUT
    fit = identify.fit_time_response(u, _leading(model, u, DT, 0.004), DT, "lag2")
    assert fit.model.dead_time_s == pytest.approx(0.0, abs=1e-9)
    assert fit.advance_s == pytest.approx(0.004, rel=1e-3)
    assert fit.advance_rms_relative < 1e-3 * fit.rms_relative  # the leading fit is exact
    # controls: an output on time, and one late by less than a sample, ask for no advance
    for dead in (0.0, 0.003):
        late = TransferModel(**{**model.to_dict(), "dead_time_s": dead})
        fit = identify.fit_time_response(u, superpose(late, u, DT, "zoh"), DT, "lag2")
        assert fit.advance_s == 0.0 and fit.advance_rms_relative is None
        assert fit.model.dead_time_s == pytest.approx(dead, abs=1e-6)
    # the random-signal method and the continuous frequency fit see the same
    rng = np.random.default_rng(2)
    prbs = np.where(rng.random(2048) < 0.5, -0.02, 0.02)
    prbs[0] = 0.0
    result = identify.random_signal_analysis(
        prbs, _leading(model, prbs, 0.015, 0.006), 0.015, 256, 3, "lag2"
    )
    assert result.fit.model.dead_time_s == pytest.approx(0.0, abs=1e-9)
    assert result.fit.advance_s == pytest.approx(0.006, rel=0.02)
    f_hz = np.geomspace(0.05, 20.0, 25)
    ahead = model.frequency_response(f_hz) * np.exp(2j * np.pi * f_hz * 0.002)
    fit = identify.fit_frequency_response(f_hz, ahead, "lag2", advance_search_s=0.005)
    assert fit.model.dead_time_s == pytest.approx(0.0, abs=1e-12)
    assert fit.advance_s == pytest.approx(0.002, rel=1e-4)


def test_sine_response_refers_to_the_held_command():
    model = TransferModel(2.0, 0.2, 1.5, 0.05, 0.0, "leadlag2")
    h = 0.005  # the plant's step; the record is every second step
    records = []
    for f in (0.5, 4.0, 15.0):
        settle, n = int(round(2.0 / h)), 2 * int(round(2 / (f * 2 * h)))  # two cycles analysed
        u_steps = 0.6 + 0.02 * np.sin(2 * np.pi * f * np.arange(settle + n) * h)
        y = superpose(model, u_steps - u_steps[0], h, "zoh")  # independent exact simulation
        records.append((u_steps[settle::2], y[settle::2], f))
    held = identify.sine_response(records, 2 * h, input_hold_s=h)
    plain = identify.sine_response(records, 2 * h)
    hold = np.exp(-1j * np.pi * held.f_hz * h) * np.sinc(held.f_hz * h)
    assert held.response * hold == pytest.approx(plain.response, rel=1e-12)
    # referred to the held command, the response is the plant's own but for the staircase's
    # images at 1/h ± f that the sampling folds back (2 % at 15 Hz for this lead–lag); referred
    # to the sampled sine, it carries the hold's delay h/2 as well (πfh: 24 % at 15 Hz)
    truth = model.frequency_response(held.f_hz)
    error_held = np.abs(held.response / truth - 1)
    error_plain = np.abs(plain.response / truth - 1)
    assert np.all(error_held < 0.025)
    assert np.all(error_held < 0.2 * error_plain)


def test_random_signal_estimate_is_valid_only_where_it_means_something():
    rng = np.random.default_rng(9)
    dt, noise = 0.01, 0.3
    u = np.repeat(np.where(rng.random(1024) < 0.5, -1.0, 1.0), 2)  # digits of two samples
    model = TransferModel(5.0, 0.1, 0.0, 0.0, 0.0, "lag")
    y = superpose(model, u - u[0], dt, "zoh") + rng.normal(0.0, noise, u.size)
    result = identify.random_signal_analysis(u, y, dt, 256, 3, "lag")
    spectrum = result.spectrum
    valid = result.valid
    assert np.all(spectrum.coherency[valid] > spectrum.coherency_threshold[valid])
    assert np.all(spectrum.coherency[valid] <= 1.1)
    # the binary signal of two-sample digits has no power at the Nyquist frequency
    assert result.validity[-1] == "no input power"
    lo, hi = result.measured_band_hz
    assert lo == spectrum.f_hz[1]
    # true coherency: signal |G|² P_uu against white noise, P_uu ∝ 1 + cos ωΔ for such digits
    f_hz = spectrum.f_hz[1:]
    signal = np.abs(model.frequency_response(f_hz, dt)) ** 2 * (1 + np.cos(2 * np.pi * f_hz * dt))
    coherency = signal / (signal + noise**2)
    assert f_hz[np.argmax(coherency < 0.9)] < hi < f_hz[np.argmax(coherency < 0.1)]
    table = result.to_pandas()
    assert {"valid", "validity", "in_band"} <= set(table.columns)
    assert table["in_band"].sum() == np.count_nonzero(result.in_band)


def test_step_resonance_and_static_results_give_control_systems():
    control = pytest.importorskip("control")
    model = TransferModel(100.0, 0.2, 0.0, 0.05, 0.01, "lag2")
    analysis = identify.fit_steps(STEP_INPUT, identify.simulate(model, STEP_INPUT, DT), DT, "lag2")
    mean = analysis.model()
    assert mean.time_constant_s == pytest.approx(analysis.mean("time_constant_s"))
    assert analysis.to_control().dcgain() == pytest.approx(analysis.mean("gain"))
    assert analysis.summary()["transfer_function"]["delay_s"] == pytest.approx(0.01, abs=1e-6)
    for washout in (True, False):
        resonance = identify.ResonanceFit(230.0, 3.0, 0.1, 0.097, 0.004, washout, 0.0, 0)
        system = resonance.to_control()
        wn, zeta, _ = control.damp(system)
        assert np.max(wn) == pytest.approx(2 * np.pi * 3.0, rel=1e-9)
        assert zeta[np.argmax(wn)] == pytest.approx(0.1, rel=1e-9)
        assert system.dcgain() == pytest.approx(0.0 if washout else 230.0, abs=1e-9)
        f_hz = np.array([0.3, 3.0])
        s = 2j * np.pi * f_hz
        assert system(s) * np.exp(-s * 0.004) == pytest.approx(
            resonance.frequency_response(f_hz), rel=1e-12
        )
    partials = identify.TorqueBalancePartials(
        inertia_kgm2=2.0, torque_speed=-0.8, torque_input=900.0, outputs={"x": (-0.05, 0.0, 1.0)}
    )
    prediction = identify.static_prediction(partials)
    assert prediction.to_control().dcgain() == pytest.approx(prediction.speed.gain)
    assert prediction.to_control("x").dcgain() == pytest.approx(prediction.outputs["x"].gain)
    with pytest.raises(ValueError, match="output"):
        prediction.to_control("y")
