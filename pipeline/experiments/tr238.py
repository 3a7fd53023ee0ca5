"""TR-238's findings 1–6 as falsifiable tests on an engine experiment's summary.

Each finding has TR-238's claim (:data:`pipeline.published.TR238_FINDINGS`), a criterion
written once here — and word for word in ``docs/turbojet.md`` — and a verdict that is a
function of the measured numbers in ``summary.json`` only: ``reproduced``,
``partly reproduced``, ``not reproduced``, or ``not evaluated`` where the run lacks the methods or outputs the criterion
needs. Every finding also states its *basis*: ``by_construction`` where a model input makes it
true whatever is measured (the dead time is a model input; a one-state rotor is first order),
so that the test is only that the methods recover it, or ``emergent`` where the methods measure
something that could have come out otherwise.

"Differ" and "agree" are judged against the methods' stated 1σ standard errors
(``standard_errors`` in the summary; the static prediction counts as exact): two values
differ when they are more than :data:`K_SIGMA` combined standard errors apart, and agree
when they are not.

Negative controls (:data:`CONTROLS`) are the same experiment on engines for which a finding
must fail: the JR100H linearised at each point (no acceleration/deceleration difference), or
linearised once (T_E, K_E and the leads constant in speed), without its dead time, and with a
combustor lag that makes the speed second order. :func:`assess` applies to any of them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from pipeline.published import TR238_DEAD_TIME_S, TR238_FINDINGS, TR238_LOST

__all__ = ["CONTROLS", "K_SIGMA", "Control", "Finding", "assess", "control_scenario_data"]

#: Values differ when more than this many combined standard errors apart.
K_SIGMA = 3.0
#: "About 0.01 s" (TR-238 §7): the dead time within this of 0.01 s [s].
DEAD_TIME_TOLERANCE_S = 0.003
#: "Slightly above": the static thrust lead above the measured by less than this fraction.
SLIGHTLY = 0.25
#: "→ 1 at high speed": the lead's excess over 1 at the highest speed at most this fraction of
#: its excess at the lowest.
TOWARDS_ONE = 0.5

VERDICTS = ("reproduced", "partly reproduced", "not reproduced", "not evaluated")


@dataclass(frozen=True)
class Check:
    """One part of a criterion: its statement, whether the numbers pass it (None: not
    evaluable), and the numbers it was decided on."""

    statement: str
    passed: bool | None
    detail: str = ""

    def to_dict(self) -> dict:
        """Plain dict."""
        return {"statement": self.statement, "passed": self.passed, "detail": self.detail}


@dataclass(frozen=True)
class Finding:
    """A finding of TR-238, its pre-registered criterion and verdict rule.

    Attributes
    ----------
    number : int
        The issue's numbering (1–6).
    title : str
        A few words for tables.
    criterion : str
        The criterion and the verdict rule, in words (also in ``docs/turbojet.md``).
    basis : str
        ``by_construction`` or ``emergent``.
    basis_note : str
        Why.
    evaluate : callable
        ``evaluate(summary) -> (verdict, checks, rows)``.
    """

    number: int
    title: str
    criterion: str
    basis: str
    basis_note: str
    evaluate: Callable = field(repr=False)

    @property
    def claim(self) -> str:
        """TR-238's claim."""
        return TR238_FINDINGS[self.number][0]

    @property
    def source(self) -> str:
        """Where TR-238 states it."""
        return TR238_FINDINGS[self.number][1]


# ----------------------------------------------------------------------------------------------
# reading a summary
# ----------------------------------------------------------------------------------------------


def _engine(summary: dict) -> dict:
    return summary["engine"]


def _method(summary: dict, method: str) -> dict | None:
    return _engine(summary)["methods"].get(method)


def _speeds(summary: dict) -> np.ndarray:
    methods = _engine(summary)["methods"]
    first = next(iter(methods.values()))
    return np.array(first["operating_speeds"], dtype=float)


def _array(values) -> np.ndarray:
    return np.array([math.nan if v is None else float(v) for v in values], dtype=float)


def _entry(summary: dict, method: str, output: str | None):
    entry = _method(summary, method)
    if entry is None:
        return None
    if output is None or output == _engine(summary)["speed_output"]:
        return entry
    return entry["outputs"].get(output)


def _series(summary: dict, method: str, key: str, output: str | None = None):
    """(values, standard errors) over the operating speeds; None if not measured."""
    entry = _entry(summary, method, output)
    if entry is None or entry.get(key) is None:
        return None
    values = _array(entry[key])
    if np.all(np.isnan(values)):
        return None
    if method == "static":
        return values, np.zeros_like(values)
    errors = entry.get("standard_errors") or [None] * values.size
    se = _array([None if e is None else e.get(key, 0.0) for e in errors])
    return values, se


def _by_direction(summary: dict, key: str, output: str | None = None):
    """{direction: (values, standard errors)} of the step method; None if not run."""
    entry = _entry(summary, "step", output)
    if entry is None or "by_direction" not in entry:
        return None
    out = {}
    for direction in ("up", "down"):
        part = entry["by_direction"][direction]
        values = _array(part[key])
        errors = part.get("standard_errors") or [None] * values.size
        out[direction] = (values, _array([None if e is None else e.get(key) for e in errors]))
    return out


def _lead_output(summary: dict, candidates: tuple[str, ...]) -> str | None:
    outputs = _engine(summary)["outputs"]
    return next((name for name in candidates if name in outputs), None)


def _combined(*errors) -> np.ndarray:
    return np.sqrt(sum(np.nan_to_num(e, nan=math.inf) ** 2 for e in errors))


def _fmt(values, digits: int = 3) -> str:
    return ", ".join("–" if not np.isfinite(v) else f"{v:.{digits}g}" for v in values)


def _all(flags) -> bool:
    return bool(np.all(flags))


# ----------------------------------------------------------------------------------------------
# the findings
# ----------------------------------------------------------------------------------------------

_THRUST = ("thrust_n",)
_OTHERS = ("thrust_n", "p3_pa", "t5_k")


def _finding_1(summary: dict):
    speed = _engine(summary)["speed_output"]
    checks, rows = [], []
    # TR-238 reads finding 1 off the frequency-response figures (17–20): the sine method first
    method = next(
        (
            m
            for m in ("sine", "random")
            if speed in ((_method(summary, m) or {}).get("structure_test") or {})
        ),
        None,
    )
    if method is None:
        missing = "sine or random-signal method with analysis.structure_test"
        return "not evaluated", [Check(f"needs the {missing}", None)], rows
    entry = _method(summary, method)
    test = entry["structure_test"]
    instrument = _engine(summary).get("instruments", {}).get(speed, {})
    known_lag = _array(instrument.get("lag_s") or [0.0] * len(entry["operating_speeds"]))
    known_lag = np.nan_to_num(known_lag)
    free = test[speed]
    second = _array(free["second_time_constant_s"])
    second_se = _array([(e or {}).get("second_time_constant_s") for e in free["standard_errors"]])
    speed_first_order = np.abs(second - known_lag) <= K_SIGMA * np.nan_to_num(second_se, nan=0.0)
    checks.append(
        Check(
            f"{method} method, speed: a second lag fitted free is the speed instrument's known "
            f"lag (within {K_SIGMA:g}σ) at every speed: the engine adds none",
            _all(speed_first_order),
            f"free second lag {_fmt(second * 1e3)} ms ± {_fmt(second_se * 1e3, 2)}, "
            f"instrument {_fmt(known_lag * 1e3)} ms",
        )
    )
    t_speed, t_speed_se = _series(summary, method, "time_constant_s")
    rows.append((f"speed T_E ({method}) [s]", t_speed, t_speed_se))
    shared, leads = [], []
    for name in (n for n in _OTHERS if n in test):
        entry = test[name]
        lags = np.vstack(
            [_array(entry["time_constant_s"]), _array(entry["second_time_constant_s"])]
        )
        lag_se = np.vstack(
            [
                _array([(e or {}).get(k) for e in entry["standard_errors"]])
                for k in ("time_constant_s", "second_time_constant_s")
            ]
        )
        # the lag nearer the speed's (an instrument lag free beside it is the other)
        pick = np.argmin(np.abs(lags - t_speed), axis=0)
        own = lags[pick, np.arange(lags.shape[1])]
        own_se = lag_se[pick, np.arange(lags.shape[1])]
        same = np.abs(own - t_speed) <= K_SIGMA * _combined(own_se, t_speed_se)
        shared.append((name, same, own, own_se))
        lead, lead_se = _series(summary, method, "lead", name)
        is_leadlag = (np.abs(lead) > K_SIGMA * lead_se) & (np.abs(lead - 1.0) > K_SIGMA * lead_se)
        leads.append((name, is_leadlag, lead, lead_se))
        rows.append((f"{name} own lag, every lag free [s]", own, own_se))
        rows.append((f"{name} lead ({method})", lead, lead_se))
    if not shared:
        checks.append(Check("thrust, p3, T5: none identified", None))
    else:
        checks.append(
            Check(
                "thrust, p3 and T5: their own lag, fitted free, is the speed's T_E "
                f"(within {K_SIGMA:g}σ combined) at every speed",
                _all([_all(s[1]) for s in shared]),
                "; ".join(f"{n}: {_fmt(v)} s" for n, _, v, _ in shared),
            )
        )
        checks.append(
            Check(
                f"thrust, p3 and T5 are lead–lag: lead ≠ 0 and ≠ 1 by more than {K_SIGMA:g}σ",
                _all([_all(s[1]) for s in leads]),
                "; ".join(f"{n}: {_fmt(v)}" for n, _, v, _ in leads),
            )
        )
    rows.append(("speed free second lag [s]", second, second_se))
    if not checks[0].passed:
        return "not reproduced", checks, rows
    if all(c.passed for c in checks):
        return "reproduced", checks, rows
    return "partly reproduced", checks, rows


def _falls(values, errors) -> np.ndarray:
    """Each step to the next speed: a fall by more than K_SIGMA combined standard errors."""
    drop = values[:-1] - values[1:]
    return drop > K_SIGMA * _combined(errors[:-1], errors[1:])


def _finding_2(summary: dict):
    checks, rows = [], []
    if _speeds(summary).size < 2:
        return "not evaluated", [Check("needs two or more operating speeds", None)], rows
    scale = (_engine(summary).get("input_scale") or {}).get("per_throttle", 1.0)
    unit = "rpm/(kg/s)" if _engine(summary).get("input_scale") else "per throttle"
    results = []
    for method in ("static", "step", "sine", "random"):
        t = _series(summary, method, "time_constant_s")
        k = _series(summary, method, "gain")
        if t is None or k is None:
            continue
        k = (k[0] / scale, k[1] / scale)
        both = _all(_falls(*t)) and _all(_falls(*k))
        results.append(both)
        rows.append((f"T_E ({method}) [s]", *t))
        rows.append((f"K_E ({method}) [{unit}]", *k))
        checks.append(
            Check(
                f"{method}: T_E and K_E fall from each operating speed to the next by more than "
                f"{K_SIGMA:g}σ",
                both,
                f"T_E {_fmt(t[0])} s; K_E {_fmt(k[0], 4)}",
            )
        )
    if not results:
        return "not evaluated", [Check("needs a method with T_E and K_E", None)], rows
    if all(results):
        return "reproduced", checks, rows
    return ("partly reproduced" if any(results) else "not reproduced"), checks, rows


def _finding_3(summary: dict):
    checks, rows = [], []
    directions = _by_direction(summary, "time_constant_s")
    sine = _series(summary, "sine", "time_constant_s")
    random = _series(summary, "random", "time_constant_s")
    static = _series(summary, "static", "time_constant_s")
    if sine is not None and random is not None:
        agree = np.abs(sine[0] - random[0]) <= K_SIGMA * _combined(sine[1], random[1])
        checks.append(
            Check(
                f"sine and random-signal T_E agree within {K_SIGMA:g}σ combined at every speed",
                _all(agree),
                f"sine {_fmt(sine[0], 4)}, random {_fmt(random[0], 4)} s",
            )
        )
    else:
        checks.append(Check("sine and random-signal T_E agree", None, "needs both methods"))
    if directions is None:
        checks.append(Check("acceleration and deceleration steps differ", None, "needs steps"))
        return "not evaluated", checks, rows
    (t_up, se_up), (t_down, se_down) = directions["up"], directions["down"]
    differ = (t_down - t_up) > K_SIGMA * _combined(se_up, se_down)
    core = Check(
        "step method: acceleration T_E below deceleration T_E by more than "
        f"{K_SIGMA:g}σ combined at every speed (TR-238 Fig. 31, path (a) of Fig. 37)",
        _all(differ),
        f"acceleration {_fmt(t_up, 4)}, deceleration {_fmt(t_down, 4)} s",
    )
    checks.append(core)
    rows += [
        ("T_E acceleration steps [s]", t_up, se_up),
        ("T_E deceleration steps [s]", t_down, se_down),
    ]
    step = _series(summary, "step", "time_constant_s")
    frequency = [m for m in (sine, random) if m is not None]
    if frequency:
        f_mean = np.mean([m[0] for m in frequency], axis=0)
        f_se = _combined(*[m[1] for m in frequency]) / len(frequency)
        lower = (f_mean - step[0]) > K_SIGMA * _combined(step[1], f_se)
        checks.append(
            Check(
                "the transient (mean of all steps) gives lower T_E than the frequency methods "
                f"by more than {K_SIGMA:g}σ at every speed",
                _all(lower),
                f"step {_fmt(step[0], 4)}, frequency methods {_fmt(f_mean, 4)} s",
            )
        )
        if static is not None:
            between = (step[0] - static[0]) * (f_mean - static[0]) < 0
            checks.append(
                Check(
                    "the static prediction lies between the transient and the frequency methods",
                    _all(between),
                    f"static {_fmt(static[0], 4)} s",
                )
            )
        rows.append(("T_E frequency methods (mean) [s]", f_mean, f_se))
    if static is not None:
        rows.append(("T_E static [s]", *static))
    if not core.passed:
        return "not reproduced", checks, rows
    if all(c.passed for c in checks):
        return "reproduced", checks, rows
    return "partly reproduced", checks, rows


def _finding_4(summary: dict):
    checks, rows = [], []
    name = _lead_output(summary, _THRUST)
    if name is None:
        return "not evaluated", [Check("needs thrust", None)], rows
    static = _series(summary, "static", "lead", name)
    measured = [(m, s) for m in ("random", "sine") if (s := _series(summary, m, "lead", name))]
    if static is not None and measured and _speeds(summary).size >= 2:
        trend = np.sign(static[0][-1] - static[0][0])
        same = []
        for _, (values, se) in measured:
            change = values[-1] - values[0]
            same.append(
                np.sign(change) == trend and abs(change) > K_SIGMA * _combined(se[[0]], se[[-1]])[0]
            )
        checks.append(
            Check(
                "measured a (random, sine) changes from the lowest to the highest speed in the "
                f"direction of the predicted a, by more than {K_SIGMA:g}σ",
                bool(all(same)),
                f"static {_fmt(static[0])}; " + "; ".join(f"{m} {_fmt(v[0])}" for m, v in measured),
            )
        )
        above, details = [], []
        for method, (values, se) in measured:
            excess = float(np.mean(static[0] - values))
            excess_se = math.sqrt(float(np.mean(se**2)) / se.size)
            relative = excess / float(np.mean(static[0]))
            above.append(excess > K_SIGMA * excess_se and relative <= SLIGHTLY)
            details.append(f"{method} {excess:.3g} ± {excess_se:.2g} ({relative:.1%})")
        checks.append(
            Check(
                "predicted a above the measured (each of random, sine) on average over the speeds "
                f"by more than {K_SIGMA:g}σ, and by less than {SLIGHTLY:.0%} of it ('slightly')",
                all(above),
                "mean excess " + "; ".join(details),
            )
        )
        rows.append(("a static", *static))
        for method, series in measured:
            rows.append((f"a {method}", *series))
    else:
        checks.append(Check("predicted against measured a", None, "needs static and random/sine"))
    directions = _by_direction(summary, "lead", name)
    if directions is not None:
        (a_up, se_up), (a_down, se_down) = directions["up"], directions["down"]
        lower = (a_down - a_up) > K_SIGMA * _combined(se_up, se_down)
        checks.append(
            Check(
                f"a of acceleration steps below a of deceleration steps by more than {K_SIGMA:g}σ "
                "at every speed",
                _all(lower),
                f"acceleration {_fmt(a_up)}, deceleration {_fmt(a_down)}",
            )
        )
        rows += [("a acceleration steps", a_up, se_up), ("a deceleration steps", a_down, se_down)]
    else:
        checks.append(Check("a by step direction", None, "needs steps"))
    decided = [c.passed for c in checks if c.passed is not None]
    if not decided:
        return "not evaluated", checks, rows
    if all(decided) and len(decided) == len(checks):
        return "reproduced", checks, rows
    return ("partly reproduced" if any(decided) else "not reproduced"), checks, rows


def _finding_5(summary: dict):
    checks, rows = [], []
    if _speeds(summary).size < 2:
        return "not evaluated", [Check("needs two or more operating speeds", None)], rows
    outputs = [n for n in ("t5_k", "t4_k") if n in _engine(summary)["outputs"]]
    if not outputs:
        return "not evaluated", [Check("needs T4 or T5", None)], rows
    core = []
    for name in outputs:
        letter = "c" if name == "t5_k" else "b"
        for method in ("static", "random"):
            series = _series(summary, method, "lead", name)
            if series is None:
                continue
            values, se = series
            rows.append((f"{letter} ({name}, {method})", values, se))
            excess = values - 1.0
            above = excess[0] > K_SIGMA * se[0]
            falling = excess[0] - excess[-1] > K_SIGMA * _combined(se[[0]], se[[-1]])[0]
            rises = (excess[1:] - excess[:-1]) > K_SIGMA * _combined(se[1:], se[:-1])
            fall = bool(falling and not np.any(rises))
            towards = bool(excess[-1] <= TOWARDS_ONE * excess[0]) if excess[0] > 0 else False
            checks.append(
                Check(
                    f"{letter} ({method}) > 1 at the lowest speed by more than {K_SIGMA:g}σ",
                    bool(above),
                    _fmt(values),
                )
            )
            checks.append(
                Check(
                    f"{letter} ({method}) − 1 falls with speed (lowest to highest by more than "
                    f"{K_SIGMA:g}σ, no rise between neighbours beyond {K_SIGMA:g}σ)",
                    fall,
                    f"excess {excess[0]:.3g} → {excess[-1]:.3g}",
                )
            )
            checks.append(
                Check(
                    f"{letter} ({method}) → 1: its excess over 1 at the highest speed at most "
                    f"{TOWARDS_ONE:g} of that at the lowest",
                    towards,
                    f"{excess[-1]:.3g} against {TOWARDS_ONE:g} × {excess[0]:.3g}",
                )
            )
            core.append(fall)
    if not core:
        return "not evaluated", [Check("needs the leads of T4/T5", None)], rows
    if not any(core):
        return "not reproduced", checks, rows
    if all(c.passed for c in checks):
        return "reproduced", checks, rows
    return "partly reproduced", checks, rows


def _finding_6(summary: dict):
    checks, rows = [], []
    speed = _engine(summary)["speed_output"]
    results = []
    # speed by the random-signal method (TR-238's); thrust by the sine method: behind a held
    # input a lead-lag's dead time within one sample trades off exactly against its lead
    for name, method in ((speed, "random"), ("thrust_n", "sine")):
        series = _series(summary, method, "dead_time_s", name)
        if series is None:
            checks.append(Check(f"{name}: dead time by the {method} method", None, "not run"))
            continue
        values, se = series
        # "about 0.01 s": within 3 ms, or within 3σ where the method is less precise
        near = np.abs(values - TR238_DEAD_TIME_S) <= np.maximum(
            DEAD_TIME_TOLERANCE_S, K_SIGMA * np.nan_to_num(se, nan=0.0)
        )
        results.append(_all(near))
        rows.append((f"dead time {name} ({method}) [ms]", values * 1e3, se * 1e3))
        checks.append(
            Check(
                f"{name}: {method}-method dead time within {DEAD_TIME_TOLERANCE_S * 1e3:g} ms "
                f"(or {K_SIGMA:g}σ if larger) of {TR238_DEAD_TIME_S * 1e3:g} ms at every speed",
                _all(near),
                f"{_fmt(values * 1e3)} ms",
            )
        )
    for method in ("step", "sine", "random"):
        series = _series(summary, method, "dead_time_s")
        if series is not None and method != "random":
            rows.append((f"dead time speed ({method}) [ms]", series[0] * 1e3, series[1] * 1e3))
    if not results:
        return "not evaluated", checks, rows
    if all(results) and len(results) == len(checks):
        return "reproduced", checks, rows
    return ("partly reproduced" if any(results) else "not reproduced"), checks, rows


FINDINGS: tuple[Finding, ...] = (
    Finding(
        1,
        "speed first order; thrust, p3, T5 lead–lag with its lag",
        "Sine method (TR-238 reads it off Figs. 17–20; the random-signal method if no sines) "
        "with every lag free (analysis.structure_test): (a) the speed's "
        "free second lag equals its instrument's known lag within 3σ at every speed; (b) thrust, "
        "p3 and T5 fitted with their own lag free give the speed's T_E within 3σ combined; "
        "(c) their leads differ from 0 and from 1 by more than 3σ. Reproduced: all; not "
        "reproduced: (a) fails at any speed; partly: otherwise.",
        "by_construction",
        "one rotor state with a quasi-steady gas path: the speed is first order and every other "
        "output a combination of speed and fuel; the test is that the methods recover it",
        _finding_1,
    ),
    Finding(
        2,
        "T_E and K_E fall with speed",
        "For each method run (static, step, sine, random): T_E and K_E (rpm per kg/s) fall from "
        "each operating speed to the next by more than 3σ combined. Reproduced: every method; "
        "partly: some; not reproduced: none.",
        "emergent",
        "nothing in the model sets T_E(N): it comes from the map and cycle (compressor work "
        "against turbine power)",
        _finding_2,
    ),
    Finding(
        3,
        "sine ≈ random; steps lower, acceleration ≠ deceleration",
        "(i) sine and random T_E agree within 3σ combined at every speed; (ii) acceleration "
        "steps' T_E below deceleration steps' by more than 3σ combined at every speed; (iii) "
        "the steps' mean T_E below the frequency methods' by more than 3σ; (iv) the static "
        "prediction between them. Not reproduced: (ii) fails; reproduced: all; partly: "
        "otherwise.",
        "emergent",
        "the acceleration/deceleration difference comes from the nonlinear torque balance along "
        "the path of a large step; a linear model has none (control jr100h_linear)",
        _finding_3,
    ),
    Finding(
        4,
        "thrust lead: predicted slightly above measured; acceleration below deceleration",
        "Thrust lead a: (i) measured (random, sine) changes from the lowest to the highest speed "
        "in the direction of the predicted, by more than 3σ; (ii) the predicted above each "
        "measured (random, sine) on average by more than 3σ and by less than 25 %; (iii) a of "
        "acceleration steps below a of deceleration steps by more than 3σ at every speed. "
        "Reproduced: all; partly: some; not reproduced: none.",
        "emergent",
        "the leads follow from the compressor map's constant-speed lines and the nozzle; their "
        "change with speed and step direction is not put in",
        _finding_4,
    ),
    Finding(
        5,
        "T4, T5 leads > 1 at low speed, → 1 at high speed",
        "T4 lead b and T5 lead c, static and random (thermocouples corrected): each > 1 at the "
        "lowest speed by more than 3σ; its excess over 1 falls with speed (lowest to highest by "
        "more than 3σ, no rise beyond 3σ between neighbours); at the highest speed that excess "
        "is at most half the lowest speed's. Not reproduced: no lead falls; reproduced: all; "
        "partly: otherwise.",
        "emergent",
        "b, c come from how T4, T5 respond to fuel at constant speed compared with along the "
        "steady line; nothing sets them",
        _finding_5,
    ),
    Finding(
        6,
        "dead time ≈ 0.01 s",
        "Dead time of the speed by the random-signal method and of the thrust by the sine "
        "method (behind a held input a lead–lag's dead time within a sample is not determined) "
        "within 3 ms (or 3σ if larger) of 10 ms at every speed. Reproduced: both; partly: one, "
        "or one not run; "
        "not reproduced: none.",
        "by_construction",
        "the fuel line's dead time 0.01 s is a model input (plant.fuel_dead_time_s); the test is "
        "that the methods recover it, and with it set to 0 find ≈ 0 (control no_dead_time)",
        _finding_6,
    ),
)


def assess(summary: dict) -> list[dict]:
    """TR-238's findings on one engine experiment's summary: verdict, checks and numbers.

    Parameters
    ----------
    summary : dict
        An engine experiment's ``summary.json`` content.

    Returns
    -------
    list of dict
        Per finding: ``number``, ``claim``, ``source``, ``criterion``, ``basis``,
        ``basis_note``, ``verdict``, ``checks`` (statement, passed, detail) and ``rows``
        (label, values per operating speed, 1σ standard errors).
    """
    out = []
    for finding in FINDINGS:
        verdict, checks, rows = finding.evaluate(summary)
        out.append(
            {
                "number": finding.number,
                "title": finding.title,
                "claim": finding.claim,
                "source": finding.source,
                "criterion": finding.criterion,
                "basis": finding.basis,
                "basis_note": finding.basis_note,
                "verdict": verdict,
                "checks": [c.to_dict() for c in checks],
                "rows": [
                    {"label": label, "values": _listed(values), "standard_errors": _listed(se)}
                    for label, values, se in rows
                ],
            }
        )
    return out


def _listed(values) -> list:
    return [None if not np.isfinite(v) else float(v) for v in np.asarray(values, dtype=float)]


# ----------------------------------------------------------------------------------------------
# negative controls
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Control:
    """A negative control: the experiment on an engine for which some findings must fail.

    Attributes
    ----------
    description : str
        What the engine is and why the findings must fail on it.
    plant : dict
        ``plant`` keys changed from the scenario's.
    methods : tuple of str
        The methods run (those the findings it tests need).
    must_fail : tuple of int
        Findings whose verdict must be "not reproduced".
    analysis : dict
        ``analysis`` keys changed.
    """

    description: str
    plant: dict
    methods: tuple[str, ...]
    must_fail: tuple[int, ...]
    analysis: dict = field(default_factory=dict)


#: The negative controls a TR-238 report can run beside the engine.
CONTROLS: dict[str, Control] = {
    "jr100h_linear": Control(
        "the JR100H linearised at each operating point: a large step accelerates and "
        "decelerates with one T_E, so finding 3 (and 4's step-direction part) must fail",
        {"model": "jr100h_linear"},
        ("static", "step"),
        (3,),
    ),
    "jr100h_frozen": Control(
        "the JR100H linearised once at the middle speed: T_E, K_E and the leads are the same "
        "everywhere, so findings 2 and 5 must fail",
        {"model": "jr100h_frozen"},
        ("static", "random"),
        (2, 5),
    ),
    "no_dead_time": Control(
        "the JR100H with its fuel line's dead time set to 0: the methods must find ≈ 0, so "
        "finding 6 must fail",
        {"fuel_dead_time_s": 0.0},
        ("random",),
        (6,),
    ),
    "combustor_lag": Control(
        "the JR100H with a 0.1 s first-order lag of the heat release: the speed is second "
        "order, so finding 1 must fail",
        {"combustor_lag_s": 0.1},
        ("sine",),
        (1,),
        {"structure_test": True},
    ),
}


def control_scenario_data(data: dict, name: str) -> dict:
    """A control's scenario data from the engine scenario's (every default filled in).

    Parameters
    ----------
    data : dict
        The engine scenario as a dict (``EngineScenario.to_dict()``).
    name : str
        Key of :data:`CONTROLS`.

    Returns
    -------
    dict
        The control's scenario data, its report off, its name ``<name>-<control>``.
    """
    if name not in CONTROLS:
        raise ValueError(f"control: must be one of {', '.join(CONTROLS)}; got {name!r}")
    control = CONTROLS[name]
    out = {**data, "name": f"{data['name']}-{name}"[:100]}
    out["plant"] = {**data["plant"], **control.plant}
    out["methods"] = [m for m in data["methods"] if m in control.methods] or list(control.methods)
    out["analysis"] = {**data["analysis"], **control.analysis}
    if "random" not in out["methods"]:
        out["analysis"]["dead_time_from"] = "each"
    out["report"] = {**data["report"], "findings": "none", "controls": []}
    out["outputs"] = {**data["outputs"], "figures": False, "timeseries": False}
    return out


def lost_figure(key: str) -> str:
    """Where TR-238 shows a quantity whose values the OCR lost (e.g. ``lost: Fig. 31``).

    Parameters
    ----------
    key : str
        A key of :data:`pipeline.published.TR238_LOST`.
    """
    return f"lost: {TR238_LOST[key][0]}"


# ----------------------------------------------------------------------------------------------
# the report's document
# ----------------------------------------------------------------------------------------------


def _thermocouple_reference(speeds) -> list:
    from pipeline.published import TR238_THERMOCOUPLE_LAG_S

    return [TR238_THERMOCOUPLE_LAG_S.get(int(round(s))) for s in speeds]


def number_rows(summary: dict) -> list[dict]:
    """The numbers per operating speed, each beside TR-238's (or where TR-238 lost it).

    Rows: T_E (static, step acceleration and deceleration, sine, random), K_E (static, random),
    the leads a, b, c, d (static, sine, random, steps by direction), the dead times, and the
    thermocouple lags (applied, and found by the correction). Each row: ``quantity``, ``unit``,
    ``values``, ``standard_errors``, ``tr238`` (TR-238's value per speed or None) and
    ``tr238_note`` (where TR-238 states it, or which lost figure showed it).

    Parameters
    ----------
    summary : dict
        An engine experiment's summary.
    """
    speeds = _speeds(summary)
    engine = _engine(summary)
    scale = (engine.get("input_scale") or {}).get("per_throttle")
    gain_unit = "rpm/(kg/s)" if scale else "rpm/throttle"
    rows = []

    def add(quantity, unit, series, note="", tr238=None, factor=1.0):
        if series is None:
            return
        values, se = series
        rows.append(
            {
                "quantity": quantity,
                "unit": unit,
                "values": _listed(values * factor),
                "standard_errors": _listed(se * factor),
                "tr238": tr238 if tr238 is not None else [None] * speeds.size,
                "tr238_note": note,
            }
        )

    fig31 = lost_figure("time_constant_s")
    add("T_E static", "s", _series(summary, "static", "time_constant_s"), fig31)
    directions = _by_direction(summary, "time_constant_s")
    if directions is not None:
        add("T_E step, acceleration", "s", directions["up"], fig31)
        add("T_E step, deceleration", "s", directions["down"], fig31)
    add("T_E sine", "s", _series(summary, "sine", "time_constant_s"), fig31)
    add("T_E random", "s", _series(summary, "random", "time_constant_s"), fig31)
    for method in ("static", "random"):
        series = _series(summary, method, "gain")
        if series is not None and scale:
            series = (series[0] / scale, series[1] / scale)
        add(f"K_E {method}", gain_unit, series, lost_figure("speed_gain"))
    for name, letter, key in (
        ("thrust_n", "a", "thrust_lead"),
        ("t4_k", "b", "t4_lead"),
        ("t5_k", "c", "t5_lead"),
        ("p3_pa", "d", "p3_lead"),
    ):
        if name not in engine["outputs"]:
            continue
        for method in ("static", "sine", "random"):
            add(
                f"{letter} ({name}) {method}",
                "-",
                _series(summary, method, "lead", name),
                lost_figure(key),
            )
        by = _by_direction(summary, "lead", name)
        if by is not None:
            add(f"{letter} ({name}) step, acceleration", "-", by["up"], lost_figure(key))
            add(f"{letter} ({name}) step, deceleration", "-", by["down"], lost_figure(key))
    reference = [TR238_DEAD_TIME_S * 1e3] * speeds.size
    add(
        "dead time speed, random",
        "ms",
        _series(summary, "random", "dead_time_s"),
        "§7 (1), Figs. 21–24",
        reference,
        1e3,
    )
    add(
        "dead time speed, sine",
        "ms",
        _series(summary, "sine", "dead_time_s"),
        "§7 (1)",
        reference,
        1e3,
    )
    add(
        "dead time thrust, sine",
        "ms",
        _series(summary, "sine", "dead_time_s", "thrust_n"),
        "§7 (2), Fig. 22",
        reference,
        1e3,
    )
    instruments = engine.get("instruments", {})
    for name in ("t5_k", "t4_k"):
        if name not in instruments or name not in engine["outputs"]:
            continue
        applied = _array(instruments[name]["lag_s"])
        rows.append(
            {
                "quantity": f"thermocouple lag {name}, applied",
                "unit": "s",
                "values": _listed(applied),
                "standard_errors": [0.0] * speeds.size,
                "tr238": _thermocouple_reference(speeds),
                "tr238_note": "§6; interpolated in speed, end values held",
            }
        )
        found = instruments[name].get("found_by")
        for method in ("sine",) if found == "sine" else ("step", "sine", "random"):
            add(
                f"thermocouple lag {name}, found ({method})",
                "s",
                _series(summary, method, "instrument_lag_s", name),
                "§6: TR-238's correction",
                _thermocouple_reference(speeds),
            )
    return rows


def report_document(
    summary: dict,
    scenario: dict,
    controls: dict[str, dict] | None = None,
    figures: list[str] | None = None,
) -> dict:
    """Everything the findings report shows (``findings.json``), from summaries only.

    Parameters
    ----------
    summary : dict
        The engine experiment's summary.
    scenario : dict
        Its scenario, every default filled in.
    controls : dict of dict, optional
        Control experiments' summaries by :data:`CONTROLS` name.
    figures : list of str, optional
        The run folder's figure names (``figures/<name>.png``).

    Returns
    -------
    dict
        ``scenario``, ``engine_type``, ``operating_speeds``, ``settings``, ``instruments``,
        ``numbers`` (:func:`number_rows`), ``findings`` (:func:`assess`), ``controls``
        (per control: ``description``, ``methods``, ``must_fail``, ``findings``, and
        ``fails_as_required``), ``figures``, ``k_sigma``.
    """
    engine = _engine(summary)
    out = {
        "report": "tr238",
        "scenario": scenario["name"],
        "scenario_hash": summary.get("scenario_hash"),
        "plant": scenario["plant"],
        "engine_type": engine["engine_type"],
        "operating_speeds": _listed(_speeds(summary)),
        "speed_unit": engine.get("speed_unit", ""),
        "settings": _settings(summary, scenario),
        "instruments": engine.get("instruments", {}),
        "numbers": number_rows(summary),
        "findings": assess(summary),
        "controls": {},
        "figures": list(figures or []),
        "lost": {key: {"where": where, "what": what} for key, (where, what) in TR238_LOST.items()},
        "k_sigma": K_SIGMA,
        "versions": summary.get("versions", {}),
    }
    for name, control_summary in (controls or {}).items():
        control = CONTROLS[name]
        findings = assess(control_summary)
        verdicts = {f["number"]: f["verdict"] for f in findings}
        out["controls"][name] = {
            "description": control.description,
            "methods": list(_engine(control_summary)["methods"]),
            "engine_type": _engine(control_summary)["engine_type"],
            "must_fail": list(control.must_fail),
            "findings": findings,
            "fails_as_required": all(verdicts[n] == "not reproduced" for n in control.must_fail),
        }
    return out


def _settings(summary: dict, scenario: dict) -> list[dict]:
    """The test settings used, beside TR-238's."""
    from pipeline.published import TR238_TEST_SIGNALS

    engine = _engine(summary)
    band = engine["band"]
    points = engine["operating_points"]
    unit = engine.get("speed_unit", "")
    rows = []

    def amplitude(section):
        given = scenario[section].get("speed_amplitude")
        throttle = [p["amplitudes"][section] for p in points]
        text = (
            f"{given:g} {unit} of steady speed"
            if given
            else f"{scenario[section]['amplitude']:g} throttle"
        )
        return text + f" (throttle {min(throttle):.4g} … {max(throttle):.4g})"

    if "step" in scenario["methods"]:
        rows.append(
            {
                "test": "steps",
                "used": f"±{amplitude('step')}, held {band['step_hold_s']:g} s, up–back–down–back",
                "tr238": f"{TR238_TEST_SIGNALS['step']['speed_change_rpm']:g} rpm at 9 500 … 12 500 rpm (Table 4)",
            }
        )
    if "sine" in scenario["methods"]:
        f = band["sine_frequencies_hz"]
        rows.append(
            {
                "test": "sines",
                "used": f"±{amplitude('sine')}, {len(f)} frequencies {min(f):g} … {max(f):g} Hz, {scenario['sine']['cycles']} cycles after {scenario['sine']['settle_time_constants']:g} T_E",
                "tr238": f"±{TR238_TEST_SIGNALS['sine']['speed_amplitude_rpm']:g} rpm, 20 frequencies 0.01 … 12.8 Hz (Table 5)",
            }
        )
    if "random" in scenario["methods"]:
        intervals = band["random_intervals_s"]
        rows.append(
            {
                "test": "random signal",
                "used": f"binary ±{amplitude('random')}, n = {band['samples']}, m = {band['lags']}, Δ = {intervals['slow']:g} s (speed, T4, T5) and {intervals['fast']:g} s (thrust, p3, fuel)",
                "tr238": "binary ±100 rpm, white to 1 kHz (Table 6); n = 2048, m = 256, Δ = 0.0395 / 0.0159 s (Table 7)",
            }
        )
    return rows
