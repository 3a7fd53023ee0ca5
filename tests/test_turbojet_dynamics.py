"""Static prediction, time simulation and the test-cell plant interface of the turbojet.

The static prediction (TR-238 §3 from the model's partial derivatives) is checked against
independent linearisations of the same model: finite differences of steady points, and
fits of simulated small fuel steps. The integrator is checked against the exact RK4
recursion of a linear plant, and for its order on the real one.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import least_squares

from pipeline.turbojet.cycle import RPM_RADPS, free_running_point, gas_path, jr100h, steady_point
from pipeline.turbojet.linear import static_prediction
from pipeline.turbojet.simulate import (
    TABLE_OUTPUTS,
    FuelLine,
    GasPathTable,
    RotorState,
    _patch_coefficients,
    simulate,
)
from pipeline.turbojet.testcell import TURBOJET_OUTPUTS, TurbojetTestCell

SPEEDS = (9500.0, 10500.0, 11500.0, 12500.0)
NO_DELAY = FuelLine(0.0, 0.0)


@pytest.fixture(scope="module")
def engine():
    return jr100h()


@pytest.fixture(scope="module")
def table(engine):
    return GasPathTable.build(engine)


@pytest.fixture(scope="module")
def predictions(engine):
    return {s: static_prediction(engine, s) for s in SPEEDS}


def _fit_lag(t, y):
    """(final value, time constant) of y = y∞ + (y0 − y∞) e^{−t/T}, least squares."""

    def miss(params):
        final, tau = params
        return final + (y[0] - final) * np.exp(-t / tau) - y

    fit = least_squares(miss, [y[-1], 0.5], x_scale=[abs(y[-1] - y[0]) + 1e-9, 0.1])
    return fit.x


def test_tr238_trends_emerge(predictions):
    t_e = [predictions[s].time_constant_s for s in SPEEDS]
    k_e = [predictions[s].speed_gain for s in SPEEDS]
    assert np.all(np.diff(t_e) < 0) and np.all(np.diff(k_e) < 0)  # TR-238 Figs. 31, 36
    b = [predictions[s].outputs["t4_k"].lead for s in SPEEDS]
    c = [predictions[s].outputs["t5_k"].lead for s in SPEEDS]
    # turbine temperatures overshoot, most at low speed, towards 1 at high speed (§7 (3), (4))
    assert np.all(np.array(b) > 1) and np.all(np.diff(b) < 0)
    assert np.all(np.array(c) > 1) and np.all(np.diff(c) < 0)
    # thrust and compressor pressure undershoot (a, d < 1), less so at high speed
    a = [predictions[s].outputs["thrust_n"].lead for s in SPEEDS]
    assert np.all((np.array(a) > 0) & (np.array(a) < 1)) and np.all(np.diff(a) > 0)


@pytest.mark.parametrize("speed", tuple(float(s) for s in range(9500, 12501, 500)))
def test_gains_and_leads_against_steady_point_differences(engine, speed):
    pred = static_prediction(engine, speed)
    fuel = pred.fuel_flow_kgps
    step = 1e-3 * fuel
    plus = free_running_point(engine, fuel + step)
    minus = free_running_point(engine, fuel - step)
    held = gas_path(engine, speed, [fuel + step, fuel - step])
    # central differences with h = 0.1 % of the fuel: truncation ~h² ≈ 1e-6 of the curvature
    k_e = (float(plus.speed_rpm) - float(minus.speed_rpm)) / (2 * step)
    assert pred.speed_gain == pytest.approx(k_e, rel=1e-4)
    for name in ("thrust_n", "p3_pa", "t4_k", "t5_k", "airflow_kgps"):
        final = (float(getattr(plus, name)) - float(getattr(minus, name))) / (2 * step)
        jump = (getattr(held, name)[0] - getattr(held, name)[1]) / (2 * step)
        model = pred.outputs[name]
        assert model.gain == pytest.approx(final, rel=1e-4), name
        # the lead is the jump at constant speed over the final change (TR-238 Fig. 3)
        assert model.lead == pytest.approx(jump / final, rel=1e-4), name


@pytest.mark.parametrize("speed", SPEEDS)
def test_simulated_small_steps_have_the_predicted_time_constant(table, predictions, speed):
    pred = predictions[speed]
    dt = 1e-3
    t_e = pred.time_constant_s
    steps = int(6 * t_e / dt)
    fits = []
    for sign in (1.0, -1.0):
        fuel = pred.fuel_flow_kgps * (1 + sign * 0.002)  # ≈ 10–20 rpm
        state = RotorState.steady(speed, pred.fuel_flow_kgps)
        run = simulate(table, np.full(steps, fuel), dt, state, NO_DELAY)
        final, tau = _fit_lag(run.t_s, run.outputs["speed_rpm"])
        fits.append(tau)
        gain = (final - speed) / (fuel - pred.fuel_flow_kgps)
        # the table's steady speed is within 1e-3 rpm of the exact one: 1e-4 of a 10-rpm step
        assert gain == pytest.approx(pred.speed_gain, rel=5e-3)
    up, down = fits
    # T_E falls by ≈ 0.03 %/rpm: over a 10–20 rpm step each direction is off by ≤ 0.4 %,
    # in opposite senses, so their mean agrees to second order (RK4 and table: < 1e-5)
    assert up < t_e < down
    assert up == pytest.approx(t_e, rel=5e-3) and down == pytest.approx(t_e, rel=5e-3)
    assert 0.5 * (up + down) == pytest.approx(t_e, rel=3e-4)


def test_simulated_small_step_leads(table, predictions):
    pred = predictions[10500.0]
    dt, fuel0 = 1e-3, pred.fuel_flow_kgps
    step = 0.002 * fuel0
    t_e = pred.time_constant_s
    state = RotorState.steady(10500.0, fuel0)
    run = simulate(table, np.full(int(6 * t_e / dt), fuel0 + step), dt, state, NO_DELAY)
    _, tau = _fit_lag(run.t_s, run.outputs["speed_rpm"])
    t = run.t_s[1:]
    shape = np.exp(-t / tau)
    for name in ("thrust_n", "t4_k", "t5_k"):
        y = run.outputs[name][1:] - run.outputs[name][0]
        # y = G (1 − (1 − a) e^{−t/T}) is linear in (G, G (1 − a))
        gain, drop = np.linalg.lstsq(np.stack([np.ones_like(t), -shape], 1), y, rcond=None)[0]
        lead = 1 - drop / gain
        # nonlinearity of a 0.2 % fuel step: ≈ 0.5 % in the lead (as in the time constant)
        assert lead == pytest.approx(pred.outputs[name].lead, rel=1e-2), name
        assert gain / step == pytest.approx(pred.outputs[name].gain, rel=1e-2), name


def test_large_steps_differ_between_acceleration_and_deceleration(engine, table, predictions):
    mid = 11000.0
    dt = 2e-3
    t_e = static_prediction(engine, mid).time_constant_s
    steps = int(8 * t_e / dt)
    taus = {}
    for start, end in (
        (mid - 250, mid + 250),
        (mid + 250, mid - 250),
        (mid, mid + 20),
        (mid, mid - 20),
    ):
        fuel0 = float(steady_point(engine, start).fuel_flow_kgps)
        fuel1 = float(steady_point(engine, end).fuel_flow_kgps)
        run = simulate(table, np.full(steps, fuel1), dt, RotorState.steady(start, fuel0), NO_DELAY)
        taus[(start, end)] = _fit_lag(run.t_s, run.outputs["speed_rpm"])[1]
    accel, decel = taus[(mid - 250, mid + 250)], taus[(mid + 250, mid - 250)]
    # ±250 rpm about the same midpoint: the torque balance's nonlinearity makes acceleration
    # faster than deceleration by several per cent (7 % here); the linear T_E lies between
    assert accel < t_e < decel
    assert decel / accel - 1 > 0.04
    # ±20 rpm steps agree with the linearisation to ≤ 0.5 %
    for key in ((mid, mid + 20), (mid, mid - 20)):
        assert taus[key] == pytest.approx(t_e, rel=5e-3)


def _linear_table(engine, torque_per_rpm, torque_per_log_fuel, speed_ref, log_fuel_ref):
    """A table whose Q = −q (N − N_ref) + p (ln W_f − ln W_ref): bicubic patches are exact."""
    speeds = np.linspace(9000.0, 12000.0, 7)
    fuels = np.linspace(-0.5, 0.5, 5)
    x, y = np.meshgrid(speeds, fuels, indexing="ij")
    values = -torque_per_rpm * (x - speed_ref) + torque_per_log_fuel * y
    coefficients = {
        "excess_torque_nm": _patch_coefficients(
            values,
            np.full_like(x, -torque_per_rpm),
            np.full_like(x, torque_per_log_fuel),
            np.zeros_like(x),
            speeds[1] - speeds[0],
            fuels[1] - fuels[0],
        )
    }
    for name in TABLE_OUTPUTS:
        coefficients[name] = coefficients["excess_torque_nm"]
    return GasPathTable(
        engine, table_inlet(), speeds, fuels, (log_fuel_ref, 0.0, 0.0, 0.0), coefficients
    )


def table_inlet():
    from pipeline.turbojet.gas import InletConditions

    return InletConditions()


def test_rk4_reproduces_its_exact_recursion_on_a_linear_plant(engine):
    q, p = 0.25, 2000.0  # N m per rpm, N m per unit ln W_f
    table = _linear_table(engine, q, p, 10500.0, math.log(0.26))
    rate = 1.0 / (engine.rotor_inertia_kgm2 * RPM_RADPS)
    tau = 1.0 / (rate * q)
    dt = 0.05  # a coarse step, so that RK4's own error shows: z = −dt/τ ≈ −0.13
    z = -dt / tau
    amplification = 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
    fuel0, fuel1 = 0.26, 0.26 * 1.1
    target = 10500.0 + p * math.log(1.1) / q
    for line, whole, fraction in ((FuelLine(0.15, 0.0), 3, 0.0), (FuelLine(0.125, 0.0), 2, 0.5)):
        run = simulate(table, np.full(40, fuel1), dt, RotorState.steady(10500.0, fuel0), line)
        speed = run.outputs["speed_rpm"]
        expected = [10500.0] * (whole + 1)
        if fraction:
            # the step straddling the delayed edge sees the step-average fuel flow
            mixed = 10500.0 + p * math.log((1 - fraction) * fuel1 / fuel0 + fraction) / q
            expected.append(mixed + (expected[-1] - mixed) * amplification)
        while len(expected) < 40:
            expected.append(target + (expected[-1] - target) * amplification)
        np.testing.assert_allclose(speed, expected, rtol=0, atol=1e-9)
        # and RK4 is 4th-order close to the exact exponential: error ≈ k z⁵/120 per step
        exact = target + (10500.0 - target) * np.exp(z * np.arange(1, 30))
        rk4 = target + (10500.0 - target) * amplification ** np.arange(1, 30)
        assert np.max(np.abs(rk4 - exact)) < 30 * abs(z) ** 5 / 120 * abs(target - 10500.0)


def test_rk4_is_fourth_order_on_the_engine(table, engine):
    fuel0 = float(steady_point(engine, 10750.0).fuel_flow_kgps)
    fuel1 = float(steady_point(engine, 11250.0).fuel_flow_kgps)
    state = RotorState.steady(10750.0, fuel0)

    def speed_at_1s(dt):
        run = simulate(table, np.full(int(round(1.0 / dt)), fuel1), dt, state, NO_DELAY)
        return run.final_state.speed_rpm

    reference = speed_at_1s(1.25e-3)
    errors = [abs(speed_at_1s(dt) - reference) for dt in (0.05, 0.025)]
    # halving the step divides a 4th-order method's error by ≈ 16 (here ≈ 15–17)
    assert 12 < errors[0] / errors[1] < 20


def test_table_interpolation_error(engine, table):
    rng = np.random.default_rng(7)
    speed = rng.uniform(8000.0, 12700.0, 1500)
    g = np.polynomial.polynomial.polyval(speed / engine.design_speed_rpm, table.fit_coefficients)
    fuel = np.exp(g + rng.uniform(math.log(0.6), math.log(1.6), 1500))
    exact = gas_path(engine, speed, fuel)
    # |Q_N| ≥ 0.2 N m/rpm on the range: 1e-3 N m is < 0.005 rpm of steady speed
    error = np.abs(table.evaluate("excess_torque_nm", speed, fuel) - exact.excess_torque_nm)
    assert error.max() < 1e-3
    for name in ("thrust_n", "p3_pa", "t4_k", "t5_k", "airflow_kgps"):
        relative = np.abs(table.evaluate(name, speed, fuel) / getattr(exact, name) - 1)
        assert relative.max() < 1e-6, name


@pytest.fixture(scope="module")
def cell(engine, table):
    return TurbojetTestCell(engine, sim_rate_hz=1000.0, table=table)


def test_cell_interface_members(cell, engine):
    assert cell.outputs == TURBOJET_OUTPUTS and cell.speed_output == cell.outputs[0]
    assert cell.dt_s == 1e-3 and cell.engine_type == "turbojet"
    assert cell.rotor_inertia_kgm2 == engine.rotor_inertia_kgm2
    assert cell.load_outputs == () and cell.intake_output is None and cell.intake_lag_s is None
    assert cell.speed_to_radps == pytest.approx(2 * math.pi / 60)
    assert cell.fuel_flow_scale_kgps == engine.design_fuel_flow_kgps
    op = cell.operating_point(11000.0)
    assert op["speed"] == 11000.0
    assert op["throttle"] * cell.fuel_flow_scale_kgps == pytest.approx(op["fuel_flow_kgps"], 1e-14)
    assert set(TURBOJET_OUTPUTS) <= set(op)


def test_cell_run_timing_and_dead_time(cell):
    op = cell.operating_point(11000.0)
    cell.restore()
    u = np.full(300, op["throttle"])
    u[100:] *= 1.02
    out = cell.run(u, 1)
    assert out["t_s"][1] == pytest.approx(1e-3) and out["t_s"].size == 300
    command = out["fuel_command_kgps"]
    assert command[100] == command[0] and command[101] > command[0]  # read before applying
    burning = out["fuel_flow_kgps"]
    # 10 ms dead time: the fuel lit at t = 0.110 s shows from the sample after, and so does
    # the speed (its first step with the new fuel ends then)
    assert burning[110] == burning[0] and burning[111] > burning[0]
    assert abs(out["speed_rpm"][110] - 11000.0) < 1e-3 and out["speed_rpm"][112] > 11000.0 + 0.01
    # runs continue from where the last one stopped; restore() goes back
    more = cell.run(np.full(10, op["throttle"] * 1.02), 5)
    assert more["speed_rpm"].size == 2 and more["speed_rpm"][0] > out["speed_rpm"][-1]
    cell.restore()
    steady = cell.run(np.full(2000, op["throttle"]), 100)
    # table versus exact steady point: well under 0.01 rpm over 2 s
    assert np.max(np.abs(steady["speed_rpm"] - 11000.0)) < 0.01


def test_cell_steady_points_give_the_static_prediction_by_the_engine_experiments_route(cell):
    # pipeline.experiments.engine's static method: T_E = −I c ω / (∂(Q ω)/∂N), with Q ω = shaft_power_w
    # at the speed held and the throttle fixed, by central differences of ±0.5 % in speed
    op = cell.operating_point(10500.0)
    free = cell.steady_point(op["throttle"])
    assert abs(free["shaft_power_w"]) < 1e-5 and free["speed_rpm"] == pytest.approx(10500.0)
    dn = 0.005 * 10500.0
    plus = cell.steady_point(op["throttle"], 10500.0 + dn)
    minus = cell.steady_point(op["throttle"], 10500.0 - dn)
    torque_speed = (
        (plus["shaft_power_w"] - minus["shaft_power_w"]) / (2 * dn) / (10500.0 * RPM_RADPS)
    )
    t_e = -cell.rotor_inertia_kgm2 * cell.speed_to_radps / torque_speed
    # truncation of a ±52-rpm central difference: ≈ (dn/N)² × curvature ≈ 1e-4
    assert t_e == pytest.approx(static_prediction(cell.engine, 10500.0).time_constant_s, rel=5e-4)
    richer = cell.steady_point(op["throttle"] * 1.01, 10500.0)
    assert richer["shaft_power_w"] > 0  # more fuel at the same speed accelerates the rotor


def test_cell_long_random_record_stays_on_the_table(cell):
    op = cell.operating_point(10500.0)
    cell.restore()
    rng = np.random.default_rng(5)
    bits = op["throttle"] + 0.02 * np.sign(rng.standard_normal(6000))
    out = cell.run(np.repeat(bits, 10), 10)  # 60 s at 1 kHz, recorded at 100 Hz
    assert out["t_s"].size == 6000
    for name in TURBOJET_OUTPUTS:
        assert np.all(np.isfinite(out[name])), name
    assert 10000.0 < out["speed_rpm"].min() < out["speed_rpm"].max() < 11000.0


def test_cell_arguments(engine, table):
    with pytest.raises(ValueError, match="sim_rate_hz"):
        TurbojetTestCell(engine, sim_rate_hz=50.0, table=table)
    cell = TurbojetTestCell(engine, table=table)
    with pytest.raises(ValueError, match="operating_point"):
        cell.run(np.ones(10), 1)
    with pytest.raises(ValueError, match="speed"):
        cell.operating_point(5000.0)
    cell.operating_point(10000.0)
    with pytest.raises(ValueError, match="multiple"):
        cell.run(np.ones(10), 3)
    with pytest.raises(ValueError, match="governor"):
        cell.set_governed(True)
    cell.set_governed(False)
    with pytest.raises(ValueError, match="table"):
        TurbojetTestCell(engine, altitude_m=3000.0, table=table)


def test_fuel_line_lag_is_an_exact_first_order_filter(table, engine):
    # with a lag after the dead time, the fuel burning at the step boundaries follows the
    # exact discrete first-order response to the (delayed) step: rounding only
    fuel0 = float(steady_point(engine, 11000.0).fuel_flow_kgps)
    fuel1 = 1.01 * fuel0
    dt, lag = 1e-3, 0.02
    line = FuelLine(dead_time_s=0.005, lag_s=lag)
    run = simulate(table, np.full(100, fuel1), dt, RotorState.steady(11000.0, fuel0), line)
    burning = run.outputs["fuel_flow_kgps"]
    k = np.arange(100)
    lit = np.clip(k - 5, 0, None)  # steps since the delayed step reached the combustor
    expected = fuel1 + (fuel0 - fuel1) * np.exp(-lit * dt / lag)
    np.testing.assert_allclose(burning, expected, rtol=1e-13)
