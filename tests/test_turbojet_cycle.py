"""Steady points of the JR100H model: closure of every component relation, similarity, data."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.turbojet.cycle import (
    CP_AIR_JPKGK,
    CP_GAS_JPKGK,
    OperatingRangeError,
    free_running_point,
    gas_path,
    instrument_lags,
    jr100h,
    steady_line,
    steady_point,
)
from pipeline.turbojet.gas import GAS_CONSTANT_JPKGK, InletConditions

SPEEDS = tuple(float(s) for s in range(9500, 12501, 500))  # TR-238 Table 4


@pytest.fixture(scope="module")
def engine():
    return jr100h()


@pytest.fixture(scope="module")
def line(engine):
    return steady_line(engine, SPEEDS)


def test_tr238_constants_are_carried(engine):
    # TR-238 Table 3 in its own units: I = 0.1375 kg·m·s², h = 10 500 kcal/kg
    assert engine.rotor_inertia_kgm2 == pytest.approx(0.1375 * 9.80665, 1e-12)
    assert engine.fuel_heating_value_jpkg == pytest.approx(10500 * 4186.8, 1e-12)
    assert (engine.jet_nozzle_area_m2, engine.turbine_nozzle_area_m2) == (0.133, 0.0595)
    lags = instrument_lags()
    assert lags["speed_pickup_lag_s"] == 0.044
    assert lags["thermocouple_lag_s"] == {9500.0: 1.14, 10500.0: 0.75, 11500.0: 0.70}


def test_design_point_is_a_steady_point(engine):
    point = steady_point(engine, engine.design_speed_rpm)
    # the residual torque is rounding of ≈ 4 000 N m turbine and compressor torques
    assert abs(float(point.excess_torque_nm)) < 1e-9
    assert float(point.fuel_flow_kgps) == pytest.approx(engine.design_fuel_flow_kgps, 1e-9)
    assert float(point.pressure_ratio) == pytest.approx(
        engine.compressor.design_pressure_ratio, 1e-9
    )
    assert float(point.airflow_kgps) == pytest.approx(engine.design_airflow_kgps, 1e-9)
    assert float(point.turbine_velocity_ratio) == pytest.approx(1.0, 1e-9)


@pytest.mark.parametrize("index", range(len(SPEEDS)))
def test_steady_point_closes_every_component_relation(engine, line, index):
    p = line.points[index]
    f = {k: float(v) for k, v in p.to_dict().items()}
    inlet = line.inlet
    assert abs(f["excess_torque_nm"]) < 1e-9  # torque balance, to rounding
    # compressor: adiabatic efficiency definition
    t3 = inlet.t2_k * (1 + (f["pressure_ratio"] ** (0.4 / 1.4) - 1) / f["compressor_efficiency"])
    assert f["t3_k"] == pytest.approx(t3, 1e-13)
    # choked turbine nozzle: W = A_t p4 Φ*/√T4 with Φ* for γ = 4/3 written out
    phi = math.sqrt((4 / 3) / GAS_CONSTANT_JPKGK) * (6 / 7) ** 3.5
    choked = engine.turbine_nozzle_area_m2 * f["p4_pa"] * phi / math.sqrt(f["t4_k"])
    assert f["gas_flow_kgps"] == pytest.approx(choked, 1e-12)
    # turbine: isentropic efficiency definition
    drop = f["t4_k"] * f["turbine_efficiency"] * (1 - f["turbine_pressure_ratio"] ** -0.25)
    assert f["t4_k"] - f["t5_k"] == pytest.approx(drop, 1e-11)
    # jet nozzle unchoked at every TR-238 speed (its Fliegner p5 < 2 p0 regime); fully
    # expanded, so W = ρ_e V_e A_e and F = W V_e with V_e from the isentropic expansion to p0
    assert not p.to_dict()["nozzle_choked"]
    r = 1 / f["nozzle_pressure_ratio"]
    velocity = math.sqrt(2 * CP_GAS_JPKGK * f["t5_k"] * (1 - r**0.25))
    exit_t = f["t5_k"] * r**0.25
    density = inlet.p0_pa / (GAS_CONSTANT_JPKGK * exit_t)
    assert f["gas_flow_kgps"] == pytest.approx(
        density * velocity * engine.jet_nozzle_area_m2, 1e-11
    )
    assert f["thrust_n"] == pytest.approx(f["gas_flow_kgps"] * velocity, 1e-11)
    # energy: fuel heat = enthalpy leaving in the jet − enthalpy entering + bearing losses
    heat = engine.combustion_efficiency * engine.fuel_heating_value_jpkg * f["fuel_flow_kgps"]
    leaving = f["gas_flow_kgps"] * CP_GAS_JPKGK * f["t5_k"]
    entering = f["airflow_kgps"] * CP_AIR_JPKGK * inlet.t2_k
    losses = (1 - engine.mechanical_efficiency) * f["turbine_power_w"]
    assert heat == pytest.approx(leaving - entering + losses, 1e-10)
    assert f["gas_flow_kgps"] == pytest.approx(f["airflow_kgps"] + f["fuel_flow_kgps"], 1e-14)


def test_steady_line_is_physical(line):
    frame = line.to_pandas()
    for name in ("fuel_flow_kgps", "airflow_kgps", "pressure_ratio", "thrust_n", "t4_k"):
        assert np.all(np.diff(frame[name]) > 0), name
    assert np.all(frame["surge_margin"] > 0.1)
    # design-class figures (docs/turbojet.md): 1 337 kgf at 12 500 rpm, sfc ≈ 1.1 kg/(kgf h)
    top = frame.iloc[-1]
    assert top["thrust_n"] / 9.80665 == pytest.approx(1337.0, abs=1.0)
    sfc = top["fuel_flow_kgps"] * 3600 / (top["thrust_n"] / 9.80665)
    assert 1.0 < sfc < 1.2


def test_free_running_point_inverts_steady_point(engine):
    point = steady_point(engine, 11000.0)
    back = free_running_point(engine, float(point.fuel_flow_kgps))
    assert float(back.speed_rpm) == pytest.approx(11000.0, abs=1e-7)


def _corrected_ratios(sea, other, inlet):
    theta, delta = inlet.theta2, inlet.delta2
    factors = {
        "corrected_flow": 1.0,
        "fuel_flow_kgps": delta * math.sqrt(theta),
        "airflow_kgps": delta / math.sqrt(theta),
        "pressure_ratio": 1.0,
        "t4_k": theta,
        "t5_k": theta,
        "p3_pa": delta,
        "thrust_n": delta,
    }
    return {
        name: float(getattr(other, name)) / factor / float(getattr(sea, name)) - 1.0
        for name, factor in factors.items()
    }


def test_corrected_similarity_is_exact_for_inlet_pressure(engine):
    # constant specific heats, no Reynolds effects: at θ₂ = 1 the corrected gas path is the
    # same at any δ₂ (TR-238 §3) — an independent check of every δ factor; rounding only
    sea = steady_point(engine, 11000.0)
    low = InletConditions(p2_pa=60000.0, p0_pa=60000.0)
    deviations = _corrected_ratios(sea, steady_point(engine, 11000.0, low), low)
    assert max(abs(v) for v in deviations.values()) < 1e-9, deviations


def test_corrected_similarity_for_inlet_temperature_up_to_the_fuel_mass(engine):
    # with θ₂ ≠ 1 the fuel–air ratio of a corrected point scales with θ₂ (W_f/W_a =
    # θ₂ W_fc/W_ac): the gas flow W_a (1 + f) and the heat per kg of air break the similarity
    # at first order in f·|θ₂ − 1| — a term TR-238's corrected quantities neglect
    sea = steady_point(engine, 11000.0)
    fuel_air = float(sea.fuel_flow_kgps / sea.airflow_kgps)
    for inlet in (InletConditions.isa(6000.0), InletConditions.isa(0.0, temperature_offset_k=30.0)):
        other = steady_point(engine, 11000.0 * math.sqrt(inlet.theta2), inlet)
        deviations = _corrected_ratios(sea, other, inlet)
        bound = fuel_air * abs(inlet.theta2 - 1.0)
        assert max(abs(v) for v in deviations.values()) < bound, deviations


def test_bad_arguments(engine):
    with pytest.raises(ValueError, match="speed_rpm"):
        steady_point(engine, 3000.0)
    with pytest.raises(ValueError, match="fuel_flow_kgps"):
        gas_path(engine, 10000.0, -0.1)
    with pytest.raises(OperatingRangeError):
        free_running_point(engine, 5.0)
    with pytest.raises(ValueError, match="jet_nozzle_area_m2"):
        data = engine.to_dict()
        data["jet_nozzle_area_m2"] = -1.0
        type(engine).from_dict(data)
    # a fuel flow the compressor cannot swallow at this speed: NaN, not an invented state
    state = gas_path(engine, 8000.0, 1.5)
    assert not np.isfinite(float(state.excess_torque_nm))
