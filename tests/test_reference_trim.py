"""The reference's second airplane takes the flown airplane's trim instead of searching again
(issue 18: the search was ~0.06 s of a 0.47 s sweep case), and agrees with a solved trim."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pipeline.experiments.gust import gust_stage, reference_stage
from pipeline.flight import STATIONS, Airplane, FlightCondition, FlightError
from pipeline.scenario import parse_scenario

CONDITION = FlightCondition(580.0, 75.0, 2750.0)
STATION = STATIONS["queenair_b65"]


@pytest.fixture(scope="module")
def solved():
    airplane = Airplane("queenair_b65", CONDITION, sim_rate_hz=200.0)
    return airplane, airplane.trim()


def test_a_known_trim_reproduces_the_solved_state(solved):
    airplane, trim = solved
    second = Airplane("queenair_b65", CONDITION, sim_rate_hz=200.0)
    taken = second.trim(known=trim)
    assert taken.iterations == 0 and taken.converged
    for name in ("alpha_rad", "throttle", "elevator_norm"):
        assert getattr(taken, name) == getattr(trim, name)  # taken as they are
    # the engine settles to 1e-7 rpm per 0.1 s block from another start: rpm, thrust and the
    # residual accelerations differ at that level (measured 9e-7 rpm, 1e-4 N, 3e-8 m/s²)
    assert taken.engine_rpm == pytest.approx(trim.engine_rpm, abs=1e-4)
    assert taken.thrust_n == pytest.approx(trim.thrust_n, rel=1e-6)
    assert taken.theta_rad == pytest.approx(trim.theta_rad, abs=1e-12)
    assert abs(taken.residual_udot_mps2) < 1e-6 and abs(taken.residual_wdot_mps2) < 1e-9
    first, other = airplane.linearise_longitudinal(), second.linearise_longitudinal()
    for field in ("state_matrix", "gust_column"):
        a, b = getattr(first, field), getattr(other, field)
        # measured 6e-8 and 3e-8 of the largest entry
        assert np.max(np.abs(a - b)) <= 1e-6 * np.max(np.abs(a)), field


def test_a_trim_of_another_condition_is_refused(solved):
    # control: the known values are checked as a solved trim is, not trusted
    _, trim = solved
    faster = Airplane("queenair_b65", FlightCondition(580.0, 90.0, 2750.0), sim_rate_hz=200.0)
    with pytest.raises(FlightError, match="trim failed at 580 m, 90 m/s: .*residuals"):
        faster.trim(known=trim)


def test_known_must_be_a_trim_result(solved):
    _, trim = solved
    fresh = Airplane("queenair_b65", CONDITION, sim_rate_hz=200.0)
    with pytest.raises(ValueError, match="known: expected a TrimResult or None, got dict"):
        fresh.trim(known=dataclasses.asdict(trim))


def test_reference_response_with_the_flown_trim_equals_the_solved_one(solved):
    _, trim = solved
    data = {
        "name": "reference-trim",
        "duration_s": 20.0,
        "atmosphere": {"turbulence": {"model": "von_karman", "sigma_w_mps": 1.0,
                                      "spanwise_strips": 4}},
        "outputs": {"figures": False, "recording": False},
    }  # fmt: skip
    scenario = parse_scenario(data).resolved()
    gusts = gust_stage(scenario, STATION)
    f_hz = np.linspace(0.1, 20.0, 60)
    solved_reference = reference_stage(scenario, STATION, gusts, f_hz)
    taken_reference = reference_stage(scenario, STATION, gusts, f_hz, trim=trim)
    # the linear models agree to ~1e-7 (above): so do their responses (measured 1.8e-7 at
    # worst, the coherency to rounding); 1e-5 leaves room for the bending peak, where a small
    # shift in the modal damping is amplified
    for field in ("response", "coherency"):
        a, b = getattr(solved_reference, field), getattr(taken_reference, field)
        assert np.max(np.abs(a - b) / np.maximum(np.abs(a), 1e-12)) < 1e-5, field
