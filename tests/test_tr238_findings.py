"""TR-238's findings as verdict functions of summary numbers only (pipeline.experiments.tr238).

Hand-built summaries with known numbers: each finding must come out reproduced where the
numbers show TR-238's claim and not reproduced where they show its negation (the controls'
situations), so that no verdict is fixed regardless of the measurement.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from pipeline.experiments import tr238

SPEEDS = [9500.0, 11000.0, 12500.0]
DOCS = Path(__file__).resolve().parent.parent / "docs" / "turbojet.md"


def _entry(values: dict, errors: dict, outputs: dict | None = None, **extra) -> dict:
    n = len(SPEEDS)
    entry = {"operating_speeds": SPEEDS, **{k: list(v) for k, v in values.items()}}
    entry["standard_errors"] = [{k: e[i] for k, e in errors.items()} for i in range(n)]
    entry["outputs"] = outputs or {}
    entry.update(extra)
    return entry


def _output(lead, gain=(100.0, 80.0, 60.0), se=0.002, dead=(0.01, 0.01, 0.01)) -> dict:
    n = len(SPEEDS)
    return {
        "lead": list(lead),
        "gain": list(gain),
        "dead_time_s": list(dead),
        "standard_errors": [{"lead": se, "gain": 0.1, "dead_time_s": 0.0005} for _ in range(n)],
    }


def summary(
    t_e=(0.67, 0.43, 0.28),
    accel=(0.65, 0.41, 0.27),
    decel=(0.71, 0.45, 0.30),
    dead=(0.0100, 0.0101, 0.0099),
    thrust_dead=(0.0105, 0.0110, 0.0108),
    c=(6.5, 2.2, 1.5),
    a_static=(0.195, 0.29, 0.40),
    a_measured=(0.19, 0.285, 0.395),
    a_accel=(0.17, 0.25, 0.37),
    a_decel=(0.22, 0.30, 0.42),
    free_second_lag=(0.044, 0.045, 0.043),
) -> dict:
    se = [0.001] * 3
    gains = (11400.0, 6810.0, 3900.0)  # per throttle; ÷ 0.412 kg/s: K_E falls with speed
    speed = {"time_constant_s": t_e, "gain": gains, "dead_time_s": dead}
    errors = {"time_constant_s": se, "gain": [5.0] * 3, "dead_time_s": [0.0005] * 3}
    outputs = {"thrust_n": _output(a_measured), "t5_k": _output(c, se=0.05)}
    static_outputs = {"thrust_n": _output(a_static), "t5_k": _output(c)}
    by_direction = {
        d: {
            "time_constant_s": list(t),
            "lead": [0.0] * 3,
            "standard_errors": [{"time_constant_s": 0.001} for _ in range(3)],
        }
        for d, t in (("up", accel), ("down", decel))
    }
    thrust_by_direction = {
        d: {"lead": list(a), "standard_errors": [{"lead": 0.002} for _ in range(3)]}
        for d, a in (("up", a_accel), ("down", a_decel))
    }
    step_outputs = {"thrust_n": {**_output(a_measured), "by_direction": thrust_by_direction}}
    structure_test = {
        "speed_rpm": {
            "time_constant_s": list(t_e),
            "second_time_constant_s": list(free_second_lag),
            "standard_errors": [{"second_time_constant_s": 0.001, "time_constant_s": 0.002}] * 3,
        },
        "thrust_n": {
            "time_constant_s": list(t_e),
            "second_time_constant_s": [0.0] * 3,
            "standard_errors": [{"time_constant_s": 0.005}] * 3,
        },
    }
    sine_outputs = {
        "thrust_n": _output(a_measured, dead=thrust_dead),
        "t5_k": _output(c, se=0.05),
    }
    return {
        "engine": {
            "speed_output": "speed_rpm",
            "speed_unit": "rpm",
            "engine_type": "turbojet",
            "outputs": ["speed_rpm", "thrust_n", "t5_k"],
            "input_scale": {"per_throttle": 0.412, "unit": "kg/s"},
            "instruments": {"speed_rpm": {"lag_s": [0.044] * 3, "lag_known": True}},
            "methods": {
                "static": _entry(speed, {k: [0.0] * 3 for k in errors}, static_outputs),
                "step": _entry(speed, errors, step_outputs, by_direction=by_direction),
                "sine": _entry(speed, errors, sine_outputs, structure_test=structure_test),
                "random": _entry(speed, errors, outputs),
            },
        }
    }


def verdicts(data: dict) -> dict[int, str]:
    return {f["number"]: f["verdict"] for f in tr238.assess(data)}


def test_engine_like_numbers():
    got = verdicts(summary())
    assert got[1] == "reproduced"
    assert got[2] == "reproduced"
    # (i) agree, (ii) acceleration faster, but the steps' mean is not below the others'
    assert got[3] == "partly reproduced"
    # predicted a above the measured by 0.005 ± 0.0012 (4σ, 2 %): all three parts hold
    assert got[4] == "reproduced"
    assert got[5] == "reproduced"
    assert got[6] == "reproduced"


def test_each_finding_fails_on_its_negation():
    # a linear engine: acceleration and deceleration alike
    assert verdicts(summary(accel=(0.67, 0.43, 0.28), decel=(0.67, 0.43, 0.28)))[3] == (
        "not reproduced"
    )
    # the frozen linearisation: T_E, K_E and the leads constant
    frozen = summary(t_e=(0.43, 0.43, 0.43), c=(2.2, 2.2, 2.2))
    for method in frozen["engine"]["methods"].values():
        method["gain"] = [6810.0] * 3
    got = verdicts(frozen)
    assert got[2] == "not reproduced" and got[5] == "not reproduced"
    # no dead time
    assert verdicts(summary(dead=(0.0003, 0.0002, 0.0004), thrust_dead=(0, 0, 0)))[6] == (
        "not reproduced"
    )
    # a second lag of the engine's own beside the instrument's
    assert verdicts(summary(free_second_lag=(0.14, 0.13, 0.15)))[1] == "not reproduced"
    # the thrust lead no different between step directions, nor from the prediction
    same = summary(a_measured=(0.195, 0.29, 0.40), a_accel=(0.2, 0.3, 0.4), a_decel=(0.2, 0.3, 0.4))
    assert verdicts(same)[4] == "partly reproduced"  # only the trend remains


def test_partial_and_missing_evidence():
    # a dead time right for speed, wrong for thrust: partly
    assert verdicts(summary(thrust_dead=(0.0, 0.0, 0.0)))[6] == "partly reproduced"
    # T_E falls by the static prediction only
    data = summary()
    data["engine"]["methods"]["random"]["time_constant_s"] = [0.5, 0.5, 0.5]
    assert verdicts(data)[2] == "partly reproduced"
    # sines and random signals disagree: (i) fails, the verdict stays partly
    data = summary()
    data["engine"]["methods"]["random"]["time_constant_s"] = [0.60, 0.43, 0.28]
    checks = next(f for f in tr238.assess(data) if f["number"] == 3)["checks"]
    assert checks[0]["passed"] is False
    # without steps finding 3 cannot be judged, without sines finding 1 falls back on random
    data = summary()
    del data["engine"]["methods"]["step"]
    assert verdicts(data)[3] == "not evaluated"
    del data["engine"]["methods"]["sine"]
    assert verdicts(data)[1] == "not evaluated"


def test_findings_carry_claim_criterion_and_basis():
    found = tr238.assess(summary())
    assert [f["number"] for f in found] == [1, 2, 3, 4, 5, 6]
    bases = {f["number"]: f["basis"] for f in found}
    assert bases[1] == bases[6] == "by_construction"  # model structure and input
    assert {bases[n] for n in (2, 3, 4, 5)} == {"emergent"}
    for finding in found:
        assert finding["claim"] and finding["source"] and finding["checks"]
        assert finding["verdict"] in tr238.VERDICTS


@pytest.mark.parametrize("finding", tr238.FINDINGS, ids=lambda f: f"finding {f.number}")
def test_criteria_are_written_in_the_docs_word_for_word(finding):
    text = " ".join(DOCS.read_text(encoding="utf-8").split())
    assert " ".join(finding.criterion.split()) in text


def test_control_scenarios_change_only_what_they_name():
    data = {
        "name": "run",
        "plant": {"model": "jr100h", "fuel_dead_time_s": 0.01},
        "methods": ["static", "step", "sine", "random"],
        "analysis": {"dead_time_from": "random_speed"},
        "report": {"findings": "tr238", "controls": ["no_dead_time"]},
        "outputs": {"figures": True, "timeseries": True},
    }
    control = tr238.control_scenario_data(data, "jr100h_linear")
    assert control["plant"] == {"model": "jr100h_linear", "fuel_dead_time_s": 0.01}
    assert control["methods"] == ["static", "step"]
    assert control["analysis"]["dead_time_from"] == "each"  # no random test to take it from
    assert control["report"] == {"findings": "none", "controls": []}
    assert tr238.control_scenario_data(data, "no_dead_time")["plant"]["fuel_dead_time_s"] == 0.0
    with pytest.raises(ValueError, match="control"):
        tr238.control_scenario_data(data, "nothing")
