"""The test cell's measuring chain and the linearised controls of the turbojet.

Instrument lags are checked against scipy's exact simulation of a first-order lag on a
piecewise-linear input; the instrumented cell against the bare cell's full-rate outputs through
that lag; the noise against its stated level over many samples. The linearised cell is checked
against the static prediction's closed-form step response (a linear engine is exactly TR-238 §3's
transfer functions), the frozen one for one T_E everywhere.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal

from pipeline.experiments.engine_plants import TURBOJET_OUTPUTS as PLANT_OUTPUTS
from pipeline.published import TR238_SPEED_PICKUP_LAG_S, TR238_THERMOCOUPLE_LAG_S
from pipeline.turbojet.cycle import jr100h
from pipeline.turbojet.instruments import (
    Channel,
    MeasuringChain,
    lag_filter,
    tr238_measuring_chain,
)
from pipeline.turbojet.linear import static_prediction
from pipeline.turbojet.linear_plant import LinearGasPath, LinearTurbojetCell
from pipeline.turbojet.simulate import GasPathTable
from pipeline.turbojet.testcell import TURBOJET_OUTPUTS, TurbojetTestCell


@pytest.fixture(scope="module")
def engine():
    return jr100h()


@pytest.fixture(scope="module")
def table(engine):
    return GasPathTable.build(engine)


def _lsim_lag(t, x, lag_s, y0):
    """A first-order lag by scipy (exact for input linear between the given instants)."""
    system = scipy.signal.lti([1.0], [lag_s, 1.0])
    _, y, _ = scipy.signal.lsim(system, x, t, X0=[y0 * lag_s], interp=True)
    return y


def test_lag_filter_is_the_exact_lag_of_a_piecewise_linear_input():
    rng = np.random.default_rng(3)
    dt = 0.01
    t = np.arange(400) * dt
    x = np.cumsum(rng.normal(size=t.size))
    y = lag_filter(x, 0.3, dt, initial=2.0)
    # lsim's state for 1/(T s + 1) in controllable form is y·T
    assert np.allclose(y, _lsim_lag(t, x, 0.3, 2.0), rtol=0, atol=1e-9 * np.ptp(x))
    assert np.array_equal(lag_filter(x, 0.0, dt), x)  # no lag: the input itself


def test_lag_filter_right_limits_place_a_jump_at_the_sample():
    # a unit jump right after t_0, constant after: the exact lag is 1 − e^{−t/T}
    dt, lag = 0.01, 0.05
    x = np.ones(50)
    x[0] = 0.0  # the left limit at t_0
    after = np.ones(49)  # the right limits: the jump happened at t_0
    y = lag_filter(x, lag, dt, initial=0.0, x_after=after)
    t = np.arange(50) * dt
    assert np.allclose(y, 1.0 - np.exp(-t / lag), atol=1e-13)
    with pytest.raises(ValueError, match="x_after"):
        lag_filter(x, lag, dt, x_after=after[:-1])
    with pytest.raises(ValueError, match="lag_s"):
        lag_filter(x, -1.0, dt)


def test_tr238_chain_carries_the_reports_lags():
    chain = tr238_measuring_chain()
    speed = chain.channels["speed_rpm"]
    assert speed.lag_at(10000) == TR238_SPEED_PICKUP_LAG_S and speed.lag_known
    for name in ("t4_k", "t5_k"):
        channel = chain.channels[name]
        assert not channel.lag_known  # TR-238 found them by the correction
        for rpm, lag in TR238_THERMOCOUPLE_LAG_S.items():
            assert channel.lag_at(rpm) == lag
        assert channel.lag_at(10000) == pytest.approx((1.14 + 0.75) / 2)  # linear between
        assert channel.lag_at(9000) == 1.14 and channel.lag_at(12500) == 0.70  # ends held
    assert chain.channels["thrust_n"].lag_at(10000) == 0.0
    quiet = chain.scaled(0.0)
    assert all(c.noise_std == 0 for c in quiet.channels.values())
    assert all(c.lag_at(11000) == 0 for c in chain.without_lags().channels.values())
    with pytest.raises(ValueError, match="noise_std"):
        Channel(0.1, True, -1.0)


def test_plant_registry_lists_the_cells_outputs():
    assert PLANT_OUTPUTS == TURBOJET_OUTPUTS


def test_instrumented_cell_reads_the_bare_cells_signals_through_the_lags(engine, table):
    chain = tr238_measuring_chain().scaled(0.0)
    measured = TurbojetTestCell(engine, sim_rate_hz=500, table=table, instruments=chain)
    bare = TurbojetTestCell(engine, sim_rate_hz=500, table=table)
    throttle = None
    for cell in (measured, bare):
        op = cell.operating_point(10500.0)
        throttle = np.concatenate(
            [np.full(50, op["throttle"]), np.full(200, op["throttle"] * 1.03)]
        )
    every = 5
    record = measured.run(throttle, every)
    full = bare.run(throttle, 1)
    t_full = full["t_s"]
    # the quasi-steady T5 jumps where the burning fuel does (a step boundary after the dead
    # time): over step k it runs from T5(N_k, W_{k+1}) to T5(N_{k+1}, W_{k+1}); lsim, step by
    # step from both limits, is exact for that input
    burning_after = np.append(full["fuel_flow_kgps"][1:], full["fuel_flow_kgps"][-1])
    right = {
        "speed_rpm": full["speed_rpm"],
        "t5_k": table.evaluate("t5_k", full["speed_rpm"], burning_after),
    }
    for name, lag in (("speed_rpm", 0.044), ("t5_k", 0.75), ("thrust_n", 0.0)):
        assert measured.instruments[name]["lag_s"] == lag
        x = full[name]
        if name == "speed_rpm":  # continuous: lsim over the whole record
            truth = _lsim_lag(t_full, x, lag, x[0])
        elif lag > 0:
            truth = [x[0]]
            for k in range(x.size - 1):
                interval = t_full[k : k + 2] - t_full[k]
                segment = [right[name][k], x[k + 1]]
                truth.append(_lsim_lag(interval, segment, lag, truth[-1])[-1])
            truth = np.array(truth)
        else:
            truth = x
        # the table's interpolation error (≈ 1e-8 relative) separates the two starts
        assert np.max(np.abs(record[name] - truth[::every])) <= 1e-7 * np.max(np.abs(x)), name
    # the instruments' state carries over to the next run (no restart of the lag)
    again = measured.run(np.full(500, throttle[-1]), every)
    assert abs(again["t5_k"][0] - measured._instrument_state["t5_k"]) < 2.0


def test_instrument_noise_has_its_stated_level(engine, table):
    chain = MeasuringChain({"thrust_n": Channel(0.0, True, 7.0, "load cell")})
    cell = TurbojetTestCell(engine, sim_rate_hz=500, table=table, instruments=chain, noise_seed=1)
    op = cell.operating_point(11000.0)
    record = cell.run(np.full(2 * 4096, op["throttle"]), 2)
    noise = record["thrust_n"] - op["thrust_n"]
    # the sample standard deviation of 4096 normal values has a standard error σ/√(2n) ≈ 1.1 %
    assert np.std(noise) == pytest.approx(7.0, rel=4 * 0.011)
    assert abs(np.mean(noise)) < 4 * 7.0 / math.sqrt(noise.size)
    # no channel: exact (to the gas-path table's interpolation, ≈ 1e-9 relative)
    assert np.max(np.abs(record["speed_rpm"] - 11000.0)) < 1e-5
    with pytest.raises(ValueError, match="outputs"):
        TurbojetTestCell(engine, table=table, outputs=["thrust_n", "speed_rpm"])
    narrow = TurbojetTestCell(engine, table=table, outputs=["speed_rpm", "t5_k"])
    narrow.operating_point(11000.0)
    assert set(narrow.run(np.full(10, op["throttle"]), 1)) == {
        "t_s",
        "speed_rpm",
        "t5_k",
        "fuel_command_kgps",
    }


@pytest.mark.parametrize("speed", (9500.0, 12500.0))
def test_linear_cell_is_the_static_prediction(engine, speed):
    cell = LinearTurbojetCell(engine=engine, sim_rate_hz=500, fuel_dead_time_s=0.01)
    op = cell.operating_point(speed)
    prediction = static_prediction(engine, speed)
    step = 0.05  # a large step: a linear engine does not care
    n = 2500
    throttle = np.full(n, op["throttle"] + step)
    for sign in (1.0, -1.0):  # acceleration and deceleration alike
        cell.restore()
        record = cell.run(op["throttle"] + sign * (throttle - op["throttle"]), 1)
        t = record["t_s"] - 0.01  # the dead time
        fuel = sign * step * cell.fuel_flow_scale_kgps
        for name in ("speed_rpm", "thrust_n", "t5_k"):
            # a sample reads the outputs just before its instant: the jump of a lead–lag at
            # t = 0 shows from the next sample on
            expected = np.where(
                t > 1e-12, prediction.step_response(name, np.maximum(t, 0), fuel), 0.0
            )
            change = record[name] - op[name]
            # RK4 on a linear lag at Δt/T ≤ 0.007: error ~ (Δt/T)⁴/120, far below 1e-8
            assert np.max(np.abs(change[1:] - expected[1:])) < 1e-7 * np.max(np.abs(expected)), name


def test_frozen_cell_has_one_linearisation_everywhere(engine):
    cell = LinearTurbojetCell(engine=engine, frozen_speed_rpm=11000.0)
    middle = static_prediction(engine, 11000.0)
    for speed in (9500.0, 12500.0):
        op = cell.operating_point(speed)
        # the steady point is the engine's own, its dynamics the middle speed's
        assert op["speed"] == speed
        path = cell.table
        assert isinstance(path, LinearGasPath) and path.partials_speed_rpm == 11000.0
        q_n, q_w = path.partials["excess_torque_nm"]
        assert -engine.rotor_inertia_kgm2 * 2 * math.pi / 60 / q_n == pytest.approx(
            middle.time_constant_s, rel=1e-9
        )
        up = cell.steady_point(op["throttle"] + 0.01)
        gain = (up["speed_rpm"] - speed) / (0.01 * cell.fuel_flow_scale_kgps)
        assert gain == pytest.approx(middle.speed_gain, rel=1e-9)
        assert cell.steady_point(op["throttle"], speed + 50)["excess_torque_nm"] == pytest.approx(
            q_n * 50, rel=1e-12
        )
    with pytest.raises(ValueError, match="table"):
        LinearTurbojetCell(engine=engine, table=None)
