"""The engine-dynamics experiment (NAL TR-238) as a scenario kind of its own.

A scenario file with ``experiment: engine`` describes an engine test: which model, at which
flight condition, in a frozen test cell or in free trimmed flight, at which operating speeds,
with which test signals on the throttle. :func:`run_engine_scenario` runs it and writes a run
folder; the identification itself is :mod:`pipeline.analysis.identify` and the JSBSim side is
:class:`pipeline.flight.EngineTestCell`.

The four methods of TR-238, per operating point:

(a) ``static``: the torque balance linearised by central differences of steady points (engine
    torque against speed with the throttle fixed, via the propeller governor; propeller torque
    against speed at fixed pitch, via the throttle), the model's own rotor inertia and intake
    lag, then :func:`pipeline.analysis.identify.static_prediction`;
(b) ``step``: steps up and down, each fitted separately on its recorded input;
(c) ``sine``: TR-238's 20 frequencies scaled to the engine's band, gain and phase per frequency,
    then a model fit;
(d) ``random``: a band-limited binary signal, Akaike's estimator with TR-238's window and
    Table 7 constants, impulse response, model fit.

Plant interface
---------------
:func:`run_engine_experiment` drives any object with these members (JSBSim's is
:class:`pipeline.flight.EngineTestCell`; tests use a known plant):

- ``dt_s`` (simulation step [s]), ``engine_type`` (``"piston"`` or ``"turbine"``),
  ``outputs`` (names, speed first), ``speed_output``, ``load_outputs`` (outputs that depend on
  the load side only, e.g. thrust at fixed pitch), ``intake_output`` (e.g. ``"map_pa"``, or
  None), ``rotor_inertia_kgm2`` (None: no torque balance), ``intake_lag_s``,
  ``speed_to_radps``;
- ``operating_point(speed) -> dict`` with at least ``speed`` and ``throttle``;
- ``restore()``: back to the operating point's steady state;
- ``run(throttle_per_step, record_every) -> dict`` of ``t_s`` and every output, sample j read
  at t_j before the command ``throttle[j·record_every]`` is applied;
- ``steady_point(throttle, speed=None) -> dict`` of outputs and ``shaft_power_w``: speed held
  (governor) or free-running.

Optional: ``recording_note`` (str or None), what the plant's recording does to its raw outputs,
copied to ``summary.json`` ``engine.dead_time.recording``; ``instruments`` (dict), the measuring
chain at the operating point, per output ``lag_s``, ``lag_known``, ``noise_std``,
``description`` — a known lag is held in series with every fit, an unknown one fitted with the
speed's lag held (by the sine method first, then held in the others: TR-238 §6), and the models
reported are the engine's, the instrument taken out; ``input_note`` (what the throttle is) and
``fuel_flow_scale_kgps`` (``engine.input_scale``). The plants are named by ``plant.model``
(:mod:`pipeline.experiments.engine_plants`); ``report.findings: tr238`` adds TR-238's findings
with verdicts and negative controls (:mod:`pipeline.experiments.tr238`). The plant is taken to hold each
throttle value over its step ``dt_s`` (the sine method refers its responses to that held
command), and its recorded outputs to be the states at the sample instants: a plant whose
integration makes an output lead the command (JSBSim's rotor speed) corrects that in its
recording, since the fitted dead times are ≥ 0.

Models out: :meth:`EngineResult.to_control` and every method's ``transfer_function`` in
``summary.json`` (``docs/engine.md``, Models out).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import scipy.signal

from pipeline.analysis import identify
from pipeline.experiments import tr238
from pipeline.experiments.engine_plants import plant_factory
from pipeline.experiments.engine_scenario import (  # the document, apart so validate is light
    EngineScenario,
    load_engine_scenario,
    parse_engine_scenario,
)
from pipeline.flight import FlightError
from pipeline.results import add_elapsed, versions

__all__ = [
    "TR238_REFERENCE_TIME_CONSTANT_S",
    "EngineResult",
    "EngineScenario",
    "load_engine_scenario",
    "parse_engine_scenario",
    "prbs_signal",
    "run_engine_experiment",
    "run_engine_scenario",
    "sine_signal",
    "step_signal",
    "tr238_frequencies",
    "write_engine_run_folder",
]

#: T_E of TR-238's JR100H at its middle steady point (10 500 rpm) [s]: the engine band the
#: report's test frequencies and Table 7 intervals were chosen for.
TR238_REFERENCE_TIME_CONSTANT_S = 0.75

#: Outputs in TR-238 Table 7's slow row besides speed (turbine temperatures: thermal).
_SLOW_OUTPUTS = ("egt_k", "n1_pct", "t4_k", "t5_k")
_UNITS = {
    "engine_rpm": "rpm",
    "speed_rpm": "rpm",
    "n2_pct": "%",
    "n1_pct": "%",
    "thrust_n": "N",
    "map_pa": "Pa",
    "p3_pa": "Pa",
    "fuel_flow_kgps": "kg/s",
    "airflow_kgps": "kg/s",
    "egt_k": "K",
    "t4_k": "K",
    "t5_k": "K",
    "blade_angle_deg": "deg",
}


# ----------------------------------------------------------------------------------------------
# test signals
# ----------------------------------------------------------------------------------------------


def tr238_frequencies(scale: float = 1.0, max_frequency_hz: float | None = None) -> np.ndarray:
    """TR-238's 20 sine-test frequencies times ``scale``, those above the limit dropped.

    Parameters
    ----------
    scale : float, optional
        Band scale (TR-238's T_E over this engine's) [-].
    max_frequency_hz : float, optional
        Highest frequency kept [Hz].

    Returns
    -------
    numpy.ndarray
        Frequencies [Hz], ascending.
    """
    scale = float(scale)
    if not (scale > 0 and math.isfinite(scale)):
        raise ValueError(f"scale must be > 0, got {scale}")
    frequencies = np.array(identify.TR238_FREQUENCIES_HZ) * scale
    if max_frequency_hz is not None:
        frequencies = frequencies[frequencies <= max_frequency_hz * (1 + 1e-12)]
    return frequencies


def step_signal(
    throttle: float, amplitude: float, hold_samples: int, pre_samples: int, repeats: int = 1
) -> np.ndarray:
    """Steps about an operating point: up, back down, down, back up (TR-238 Table 4 style).

    Parameters
    ----------
    throttle : float
        Operating throttle u₀ [-].
    amplitude : float
        Step size A [-].
    hold_samples : int
        Samples at each level [-].
    pre_samples : int
        Samples at u₀ before the first step [-].
    repeats : int, optional
        Repeats of the four-step sequence [-].

    Returns
    -------
    numpy.ndarray
        Throttle per sample: u₀, u₀ + A, u₀, u₀ − A, u₀, … [-].
    """
    if not amplitude > 0:
        raise ValueError(f"amplitude must be > 0, got {amplitude}")
    if hold_samples < 2 or pre_samples < 1 or repeats < 1:
        raise ValueError("hold_samples must be >= 2, pre_samples >= 1, repeats >= 1")
    levels = [throttle + amplitude, throttle, throttle - amplitude, throttle] * int(repeats)
    return np.concatenate(
        [np.full(int(pre_samples), float(throttle))]
        + [np.full(int(hold_samples), level) for level in levels]
    )


def prbs_signal(
    n_samples: int,
    amplitude: float,
    bit_samples: int = 1,
    seed: int | np.random.SeedSequence | np.random.Generator = 0,
) -> np.ndarray:
    """Band-limited random binary signal ±amplitude: a maximum-length sequence.

    The sequence (period 2^b − 1 ≥ the number of digits) starts from a random register state;
    each digit lasts ``bit_samples`` samples, which flattens the spectrum up to about
    0.44 / (bit_samples Δ) (−3 dB).

    Parameters
    ----------
    n_samples : int
        Samples [-].
    amplitude : float
        Level ±A [-].
    bit_samples : int, optional
        Samples per digit [-].
    seed : int, SeedSequence or Generator, optional
        Randomness of the register's start state.

    Returns
    -------
    numpy.ndarray
        ±amplitude per sample [-].
    """
    n_samples, bit_samples = int(n_samples), int(bit_samples)
    if n_samples < 2 or bit_samples < 1:
        raise ValueError("n_samples must be >= 2 and bit_samples >= 1")
    if not amplitude > 0:
        raise ValueError(f"amplitude must be > 0, got {amplitude}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    digits = -(-n_samples // bit_samples)
    nbits = max(4, int(math.ceil(math.log2(digits + 1))))
    state = rng.integers(0, 2, size=nbits)
    if not state.any():
        state[0] = 1
    sequence, _ = scipy.signal.max_len_seq(nbits, state=state, length=digits)
    levels = amplitude * (2.0 * sequence.astype(float) - 1.0)
    return np.repeat(levels, bit_samples)[:n_samples]


def sine_signal(
    throttle: float, amplitude: float, f_hz: float, n_steps: int, dt_s: float
) -> np.ndarray:
    """u₀ + A sin(2πft), one value per simulation step from t = 0 [-].

    Parameters
    ----------
    throttle : float
        Operating throttle u₀ [-].
    amplitude : float
        Amplitude A [-].
    f_hz : float
        Frequency [Hz].
    n_steps : int
        Number of simulation steps [-].
    dt_s : float
        Simulation step [s].
    """
    return throttle + amplitude * np.sin(2.0 * np.pi * f_hz * np.arange(int(n_steps)) * dt_s)


# ----------------------------------------------------------------------------------------------
# the experiment
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class EngineResult:
    """Everything an engine experiment produced, ready for the run folder."""

    scenario: EngineScenario
    summary: dict[str, Any]
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    figures: dict[str, Any] = field(default_factory=dict)
    timeseries: pd.DataFrame | None = None
    points: tuple = ()
    linearity: identify.LinearityCheck | None = None

    def to_pandas(self) -> pd.DataFrame:
        """The comparison table: one row per method, operating speed, output and direction."""
        return self.tables["methods"]

    def model(
        self,
        method: str | None = None,
        output: str | None = None,
        operating_speed: float | None = None,
    ) -> identify.TransferModel:
        """One identified model: of a method, an output, at an operating point.

        Parameters
        ----------
        method : str, optional
            ``static``, ``step``, ``sine`` or ``random``; default ``random`` (TR-238's preferred
            method) if it was run, else the first method run.
        output : str, optional
            Output name; default the speed.
        operating_speed : float, optional
            Operating speed [rpm] (turbines: N2 [%]); default the middle operating point.

        Returns
        -------
        pipeline.analysis.identify.TransferModel
        """
        engine_summary = self.summary["engine"]
        run = self.scenario.methods
        method = method or ("random" if "random" in run else run[0])
        if method not in run:
            raise ValueError(f"method: {method!r} was not run; run: {', '.join(run)}")
        output = output or engine_summary["speed_output"]
        speeds = [p["speed"] for p in self.points]
        if operating_speed is None:
            operating_speed = speeds[(len(speeds) - 1) // 2]
        point = next((p for p in self.points if p["speed"] == float(operating_speed)), None)
        if point is None:
            raise ValueError(
                f"operating_speed: {operating_speed:g} is not an operating point "
                f"({', '.join(f'{v:g}' for v in speeds)})"
            )
        model = _model_of(point, method, output)
        if model is None:
            raise ValueError(
                f"output: no {method} model of {output!r} at {operating_speed:g} (identified: "
                f"{', '.join(engine_summary['outputs'])})"
            )
        return model

    def to_control(
        self,
        method: str | None = None,
        output: str | None = None,
        operating_speed: float | None = None,
        pade_order: int | None = None,
    ):
        """One identified model as a python-control ``TransferFunction`` (see :meth:`model`).

        Parameters
        ----------
        method : str, optional
            ``static``, ``step``, ``sine`` or ``random``; default as in :meth:`model`.
        output : str, optional
            Output name; default the speed.
        operating_speed : float, optional
            Operating speed; default the middle operating point.
        pade_order : int, optional
            Include the dead time as a Padé approximant of this order; None: the rational part,
            the dead time in the attribute ``delay_s`` [s].

        Returns
        -------
        control.TransferFunction
            Throttle [-] → output [its unit], time in seconds.
        """
        model = self.model(method, output, operating_speed)
        return model.to_control(pade_order=pade_order)

    def plot(self):
        """T_E, K_E, dead time, leads and second lags against speed (TR-238 Figs. 31–36)."""
        if "methods_vs_speed" in self.figures:
            return self.figures["methods_vs_speed"]
        engine_summary = self.summary["engine"]
        points = [dict(p, silent=p.get("silent", set())) for p in self.points]
        return _figures(
            points,
            engine_summary["methods"],
            engine_summary["outputs"],
            engine_summary["speed_output"],
            None,
            {"sine_frequencies_hz": np.array(engine_summary["band"]["sine_frequencies_hz"])},
        )["methods_vs_speed"]


def _default_plant_factory(scenario: EngineScenario) -> Callable[[str], Any]:
    return plant_factory(scenario)


def _candidates(scenario: EngineScenario, is_speed: bool):
    first, second = ("lag", "lag2") if is_speed else ("leadlag", "leadlag2")
    choice = scenario.analysis.structure
    if choice == "first_order":
        return first
    if choice == "second_order":
        return second
    return (first, second)


def _responds(values: np.ndarray) -> bool:
    """An output that changes during a test by more than rounding (JSBSim's EGT does not)."""
    return bool(np.ptp(values) > 1e-9 * max(1.0, float(np.max(np.abs(values)))))


def _dead_range(scenario, sim_step_s: float) -> dict:
    """Dead times in [0, max]; an output leading its input is looked for up to one step."""
    return {"max_dead_time_s": scenario.analysis.max_dead_time_s, "advance_search_s": sim_step_s}


class _Experiment:
    """One scenario's tests on one plant; collects records and results."""

    def __init__(self, scenario: EngineScenario, plant, dt_sample_s: float):
        self.scenario = scenario
        self.plant = plant
        self.dt_s = plant.dt_s
        self.every = max(1, int(round(dt_sample_s / plant.dt_s)))
        self.dt_sample_s = self.every * plant.dt_s
        self.records: list[pd.DataFrame] = []
        self.no_response: dict[str, set[float]] = {}  # output -> operating speeds
        #: method -> output -> the fit with every lag free (analysis.structure_test)
        self.structure_tests: dict[str, dict] = {}
        #: output -> the unknown instrument lag the sine method found at this point
        self.found_lags: dict[str, float] = {}

    def _record(self, test: str, speed: float, data: dict, throttle: np.ndarray, **extra):
        frame = pd.DataFrame({"t_s": data["t_s"], "throttle": throttle})
        for name in self.plant.outputs:
            frame[name] = data[name]
        if "tas_mps" in data:
            frame["tas_mps"] = data["tas_mps"]
        frame.insert(0, "operating_speed", float(speed))
        frame.insert(0, "test", test)
        for key, value in extra.items():
            frame[key] = value
        self.records.append(frame)

    def _run(self, per_step: np.ndarray, every: int) -> dict:
        self.plant.restore()
        return self.plant.run(per_step, every)

    @property
    def instruments(self) -> dict[str, dict]:
        """The plant's measuring chain at its operating point (``{}``: outputs read exactly)."""
        return dict(getattr(self.plant, "instruments", None) or {})

    @property
    def noisy(self) -> bool:
        """Whether the records carry instrument noise (then the sine fits are weighted)."""
        return any(v.get("noise_std", 0.0) > 0 for v in self.instruments.values())

    def _spec(self, name: str):
        """(structure or candidates, parameters held) of one output, instruments corrected as
        TR-238 did: a known instrument lag in series, held (the speed converter's); an unknown
        one in series, fitted with the speed's lag held (the thermocouples'), by the sine method
        where it ran first, its lag then held in the other methods (TR-238 §6: "the same
        correction")."""
        is_speed = name == self.plant.speed_output
        instrument = self.instruments.get(name)
        if instrument and instrument["lag_s"] > 0:
            structure = "lag2" if is_speed else "leadlag2"
            if instrument["lag_known"]:
                return structure, {"second_time_constant_s": instrument["lag_s"]}
            if name in self.found_lags:
                return structure, {"second_time_constant_s": self.found_lags[name]}
            return structure, {}
        return _candidates(self.scenario, is_speed), {}

    def _shared(self, speed_model) -> dict[str, float]:
        """What the other outputs of a random test take from its speed model."""
        shared = {"time_constant_s": speed_model.time_constant_s}
        if self.scenario.analysis.dead_time_from == "random_speed":
            shared["dead_time_s"] = speed_model.dead_time_s
        return shared

    def _silent(self, name: str, speed: float) -> None:
        self.no_response.setdefault(name, set()).add(float(speed))

    def _responsive(self, data: dict, speed: float) -> list[str]:
        names = []
        for name in self.plant.outputs:
            if _responds(data[name]):
                names.append(name)
            else:
                self._silent(name, speed)
        return names

    # (a) ------------------------------------------------------------------------------------
    def static(self, op: dict):
        plant, config = self.plant, self.scenario.static
        u0, n0 = op["throttle"], op["speed"]
        du = config.throttle_step
        free_plus = plant.steady_point(u0 + du)
        free_minus = plant.steady_point(u0 - du)
        steady_gain = {
            name: (free_plus[name] - free_minus[name]) / (2 * du) for name in plant.outputs
        }
        if plant.rotor_inertia_kgm2 is None:
            return None, steady_gain
        dn = config.speed_step_fraction * n0
        held = {
            "n+": plant.steady_point(u0, n0 + dn),
            "n-": plant.steady_point(u0, n0 - dn),
            "u+": plant.steady_point(u0 + du, n0),
            "u-": plant.steady_point(u0 - du, n0),
        }
        speed_name = plant.speed_output
        span_n = held["n+"][speed_name] - held["n-"][speed_name]

        def d_speed(name):  # ∂X/∂N at fixed throttle (speed held by the governor)
            return (held["n+"][name] - held["n-"][name]) / span_n

        def d_input(name):  # ∂X/∂u at fixed speed
            return (held["u+"][name] - held["u-"][name]) / (2 * du)

        load_span = free_plus[speed_name] - free_minus[speed_name]
        # at a steady point the load absorbs the engine's power: dP_load/dN along the load line
        load_power_speed = (free_plus["shaft_power_w"] - free_minus["shaft_power_w"]) / load_span
        omega = n0 * plant.speed_to_radps
        engine_power_speed = d_speed("shaft_power_w")
        engine_power_input = d_input("shaft_power_w")
        intake = plant.intake_output
        outputs: dict[str, tuple[float, float, float]] = {}
        if intake is None:
            torque_speed = (engine_power_speed - load_power_speed) / omega
            torque_input, torque_intake = engine_power_input / omega, 0.0
            intake_speed = intake_input = 0.0
            for name in plant.outputs[1:]:
                if name in plant.load_outputs:
                    outputs[name] = ((free_plus[name] - free_minus[name]) / load_span, 0.0, 0.0)
                else:
                    outputs[name] = (d_speed(name), 0.0, d_input(name))
        else:
            # the throttle acts through the intake state only: split the governed derivatives
            intake_speed, intake_input = d_speed(intake), d_input(intake)
            power_intake = engine_power_input / intake_input
            power_speed_at_intake = engine_power_speed - power_intake * intake_speed
            torque_speed = (power_speed_at_intake - load_power_speed) / omega
            torque_intake, torque_input = power_intake / omega, 0.0
            for name in plant.outputs[1:]:
                if name in plant.load_outputs:
                    outputs[name] = ((free_plus[name] - free_minus[name]) / load_span, 0.0, 0.0)
                else:
                    x_intake = d_input(name) / intake_input
                    outputs[name] = (d_speed(name) - x_intake * intake_speed, x_intake, 0.0)
        partials = identify.TorqueBalancePartials(
            inertia_kgm2=plant.rotor_inertia_kgm2,
            torque_speed=torque_speed,
            torque_input=torque_input,
            speed_to_radps=plant.speed_to_radps,
            intake_lag_s=plant.intake_lag_s if intake is not None else None,
            torque_intake=torque_intake,
            intake_speed=intake_speed,
            intake_input=intake_input,
            outputs=outputs,
        )
        return identify.static_prediction(partials), steady_gain

    # (b) ------------------------------------------------------------------------------------
    def steps(
        self,
        op: dict,
        hold_s: float,
        amplitude: float | None = None,
        test: str = "step",
        dead_time_s: float | None = None,
    ):
        config = self.scenario.step
        amplitude = config.amplitude if amplitude is None else amplitude
        hold = max(2, int(round(hold_s / self.dt_sample_s)))
        pre = max(1, int(round(config.pre_s / self.dt_sample_s)))
        u = step_signal(op["throttle"], amplitude, hold, pre, config.repeats)
        data = self._run(np.repeat(u, self.every), self.every)
        self._record(test, op["speed"], data, u, amplitude=amplitude)
        analyses = {}
        pre_fit = max(2, min(pre, int(round(0.2 * hold))))
        speed = self.plant.speed_output
        names = self._responsive(data, op["speed"])
        for name in sorted(names, key=lambda n: n != speed):  # speed first
            candidates, held = self._spec(name)
            if dead_time_s is not None:  # TR-238 §5.2: the random-signal method's dead time
                held = {**held, "dead_time_s": dead_time_s}
            fixed = dict(held) or None
            if (
                name != speed
                and speed in analyses
                and self.scenario.analysis.outputs_share_speed_lag
            ):
                fixed = [
                    {**held, "time_constant_s": s.fit.model.time_constant_s}
                    for s in analyses[speed].steps
                ]
            kwargs = dict(
                hold="zoh",
                pre_samples=pre_fit,
                min_change=0.5 * amplitude,
                fixed=fixed,
                **_dead_range(self.scenario, self.dt_s),
            )
            if isinstance(candidates, str):
                analyses[name] = identify.fit_steps(
                    u, data[name], self.dt_sample_s, candidates, **kwargs
                )
            else:
                analyses[name] = identify.fit_steps(
                    u, data[name], self.dt_sample_s, candidates=candidates, **kwargs
                )
        return analyses, data, u

    # (c) ------------------------------------------------------------------------------------
    def sines(
        self, op: dict, frequencies_hz: np.ndarray, t_ref_s: float, amplitude: float | None = None
    ):
        config = self.scenario.sine
        amplitude = config.amplitude if amplitude is None else amplitude
        records: dict[str, list] = {name: [] for name in self.plant.outputs}
        for f_hz in frequencies_hz:
            settle_cycles = math.ceil(config.settle_time_constants * t_ref_s * f_hz)
            n_cycle_samples = config.cycles / (f_hz * self.dt_sample_s)
            n_record = max(8, int(round(n_cycle_samples)))
            n_settle = int(round(settle_cycles / (f_hz * self.dt_sample_s)))
            n_total = n_settle + n_record
            per_step = sine_signal(op["throttle"], amplitude, f_hz, n_total * self.every, self.dt_s)
            data = self._run(per_step, self.every)
            u = per_step[:: self.every]
            self._record("sine", op["speed"], data, u, frequency_hz=float(f_hz))
            for name in self.plant.outputs:
                records[name].append((u[n_settle:], data[name][n_settle:], float(f_hz)))
        results = {}
        speed = self.plant.speed_output
        for name in sorted(self.plant.outputs, key=lambda n: n != speed):
            if not all(_responds(y) for _, y, _ in records[name]):
                self._silent(name, op["speed"])
                continue
            # the plant receives the sine held over each of its steps: the reference input
            response = identify.sine_response(
                records[name], self.dt_sample_s, input_hold_s=self.dt_s
            )
            candidates, held = self._spec(name)
            kwargs = _dead_range(self.scenario, self.dt_s)
            if held:
                kwargs["fixed"] = dict(held)
            if (
                name != speed
                and speed in results
                and self.scenario.analysis.outputs_share_speed_lag
            ):
                kwargs["fixed"] = {
                    **held,
                    "time_constant_s": results[speed][1].model.time_constant_s,
                }
            if self.noisy:  # weigh each frequency by its own standard error
                kwargs["weights"] = 1.0 / np.maximum(response.rel_se, 1e-12)
            if isinstance(candidates, str):
                fit = identify.fit_frequency_response(
                    response.f_hz, response.response, candidates, **kwargs
                )
            else:
                fits = {
                    c: identify.fit_frequency_response(
                        response.f_hz, response.response, c, **kwargs
                    )
                    for c in candidates
                }
                # resolution: a tenth of the highest test frequency's period over 2π
                resolution = 0.1 / (2 * np.pi * response.f_hz.max())
                fit = identify.select_structure(fits, *candidates, resolution_s=resolution)
            results[name] = (response, fit)
            if name in self.instruments and self.instruments[name]["lag_s"] > 0:
                if not self.instruments[name]["lag_known"] and "second_time_constant_s" not in (
                    kwargs.get("fixed") or {}
                ):
                    self.found_lags[name] = fit.model.second_time_constant_s
            if self.scenario.analysis.structure_test:
                # every lag free: does speed need a lag beyond its instrument's, do the others
                # need a lag of their own? (TR-238 finding 1, Figs. 17–20)
                lagged = self.instruments.get(name, {}).get("lag_s", 0.0) > 0
                free = "lag2" if name == speed else ("leadlag2" if lagged else "leadlag")
                self.structure_tests.setdefault("sine", {})[name] = identify.fit_frequency_response(
                    response.f_hz,
                    response.response,
                    free,
                    **{k: v for k, v in kwargs.items() if k != "fixed"},
                )
        return results

    # (d) ------------------------------------------------------------------------------------
    def random(
        self,
        op: dict,
        intervals_s: dict[str, float],
        pad: dict[str, int],
        seeds,
        amplitude: float | None = None,
    ):
        config = self.scenario.random
        amplitude = config.amplitude if amplitude is None else amplitude
        results = {}
        self.structure_tests["random"] = {}
        speed = self.plant.speed_output
        groups = {
            "slow": [n for n in self.plant.outputs if n == speed or n in _SLOW_OUTPUTS],
            "fast": [n for n in self.plant.outputs if n != speed and n not in _SLOW_OUTPUTS],
        }
        for group, names in groups.items():
            if not names:
                continue
            every = max(1, int(round(intervals_s[group] / self.dt_s)))
            dt_group = every * self.dt_s
            u = op["throttle"] + prbs_signal(
                config.samples, amplitude, config.bit_samples, seeds[group]
            )
            # the record starts at the steady point (the models are simulated from steady state
            # at the record's first input): the first digit is the operating throttle
            u[: config.bit_samples] = op["throttle"]
            data = self._run(np.repeat(u, every), every)
            self._record(f"random_{group}", op["speed"], data, u, sample_interval_s=dt_group)
            for name in names:
                if not _responds(data[name]):
                    self._silent(name, op["speed"])
                    continue
                structure, held = self._spec(name)
                fixed = dict(held) or None
                if (
                    name != speed
                    and speed in results
                    and self.scenario.analysis.outputs_share_speed_lag
                ):
                    fixed = {**held, **self._shared(results[speed].fit.model)}
                analyse = dict(
                    lags=config.lags,
                    pad_factor=pad[group],
                    hold="zoh",
                    confidence=self.scenario.analysis.confidence,
                    **_dead_range(self.scenario, self.dt_s),
                )
                result = identify.random_signal_analysis(
                    u, data[name], dt_group, structure=structure, fixed=fixed, **analyse
                )
                if result.fit is None:  # no coherent response (e.g. EGT with altitude in flight)
                    self._silent(name, op["speed"])
                    continue
                results[name] = result
                if self.scenario.analysis.structure_test:
                    # every lag free: does speed need a lag beyond its instrument's, do the
                    # others need a lag of their own? (TR-238 finding 1)
                    lagged = self.instruments.get(name, {}).get("lag_s", 0.0) > 0
                    free = "lag2" if name == speed else ("leadlag2" if lagged else "leadlag")
                    shared = self._shared(results[speed].fit.model) if name != speed else {}
                    shared.pop("time_constant_s", None)
                    test = identify.random_signal_analysis(
                        u, data[name], dt_group, structure=free, fixed=shared or None, **analyse
                    )
                    if test.fit is not None:
                        self.structure_tests["random"][name] = test.fit
        return results


def _peak_rates(u: np.ndarray, y: np.ndarray, dt_s: float) -> tuple[float, float]:
    """Largest rate of rise after up steps and of fall after down steps (positive) [unit/s]."""
    rate = np.diff(y) / dt_s
    up = down = 0.0
    for start, end, direction in identify.step_segments(u):
        segment = rate[start - 1 : end - 1]
        if direction == "up":
            up = max(up, float(np.max(segment)))
        else:
            down = max(down, float(-np.min(segment)))
    return up, down


def run_engine_experiment(
    scenario: EngineScenario, plant_factory: Callable[[str], Any] | None = None
) -> EngineResult:
    """Run every test of an engine scenario and identify with the four methods.

    Parameters
    ----------
    scenario : EngineScenario
        Validated scenario.
    plant_factory : callable, optional
        ``factory(mode) -> plant`` (see the module docstring); default the JSBSim
        :class:`pipeline.flight.EngineTestCell` of the scenario's aircraft and condition.

    Returns
    -------
    EngineResult

    Raises
    ------
    pipeline.flight.FlightError
        A failure while running (trim, engine stop, a test that cannot be analysed).
    """
    factory = plant_factory or _default_plant_factory(scenario)
    times: dict[str, float] = {}
    started = time.perf_counter()
    try:
        plant = factory(scenario.mode)
        cell = plant if scenario.mode == "test_cell" else factory("test_cell")
    except ValueError as exc:
        raise FlightError(f"engine set-up: {exc}") from exc
    experiment = _Experiment(scenario, plant, 1.0 / scenario.sample_rate_hz)
    cell_experiment = (
        experiment if cell is plant else _Experiment(scenario, cell, 1.0 / scenario.sample_rate_hz)
    )
    speeds = list(scenario.operating_speeds)
    reference_speed = speeds[(len(speeds) - 1) // 2]
    methods = scenario.methods
    try:
        # the engine's band from the reference point's static T_E, or from a step test
        op = cell.operating_point(reference_speed)
        static_ref, _ = cell_experiment.static(op)
        if static_ref is not None:
            t_ref = static_ref.speed.time_constant_s
            t_ref_source = "static"
        else:
            analyses, _, _ = cell_experiment.steps(op, 3.0, test="band_probe")
            t_ref = analyses[cell.speed_output].mean("time_constant_s")
            t_ref_source = "step"
        scale = (
            TR238_REFERENCE_TIME_CONSTANT_S / t_ref
            if scenario.band_scale == "auto"
            else float(scenario.band_scale)
        )
        band = _band(scenario, plant, t_ref, t_ref_source, scale)
        times["band"] = round(time.perf_counter() - started, 4)
        seeds = dict(
            zip(("slow", "fast"), np.random.SeedSequence(scenario.seed).spawn(2), strict=True)
        )
        points = []
        for speed in speeds:
            tick = time.perf_counter()
            points.append(
                _operating_point(experiment, cell_experiment, scenario, speed, band, seeds)
            )
            times[f"point_{speed:g}"] = round(time.perf_counter() - tick, 4)
        linearity = None
        if scenario.linearity.enabled and "step" in methods:
            tick = time.perf_counter()
            base = next(p for p in points if p["speed"] == reference_speed)["amplitudes"]["step"]
            linearity = _linearity(cell_experiment, scenario, reference_speed, band, base)
            times["linearity"] = round(time.perf_counter() - tick, 4)
        governor = None
        if scenario.governor.enabled:
            tick = time.perf_counter()
            governor = _governor_loop(cell_experiment, scenario, reference_speed, band)
            times["governor"] = round(time.perf_counter() - tick, 4)
        free_flight = None
        if scenario.mode == "free_flight" and "step" in methods:
            tick = time.perf_counter()
            free_flight = _free_flight_bias(cell_experiment, scenario, points, band)
            times["free_flight_comparison"] = round(time.perf_counter() - tick, 4)
    except ValueError as exc:  # an identification that the records cannot support
        raise FlightError(f"engine experiment: {exc}") from exc
    tick = time.perf_counter()
    result = _assemble(
        scenario, plant, experiment, cell_experiment, points, band, linearity, free_flight
    )
    if governor is not None:
        result.summary["engine"]["governor"] = governor["summary"]
        result.tables["governor_response"] = governor["table"]
    # the parts partition the experiment: band, each point, the optional tests, assembling
    # (summary, tables, drawing the figures)
    add_elapsed(times, "assemble", tick)
    result.summary["wall_time_s"] = times
    return result


def _band(scenario, plant, t_ref, t_ref_source, scale) -> dict:
    dt = plant.dt_s
    intervals = {}
    for group, key in (("slow", "slow_interval_s"), ("fast", "fast_interval_s")):
        given = getattr(scenario.random, key)
        wanted = (
            identify.TR238_TABLE7[group]["sample_interval_s"] / scale if given == "auto" else given
        )
        intervals[group] = max(1, int(round(wanted / dt))) * dt
    pad = {
        group: max(1, math.ceil(row["points_per_lag"] / 2))
        for group, row in identify.TR238_TABLE7.items()
    }
    max_f = scenario.sine.max_frequency_hz or scenario.sample_rate_hz / 4.0
    frequencies = (
        np.array(sorted(scenario.sine.frequencies_hz))
        if scenario.sine.frequencies_hz
        else tr238_frequencies(scale, max_f)
    )
    hold = scenario.step.hold_s
    hold_s = max(10.0 * t_ref, 1.0) if hold == "auto" else float(hold)
    return {
        "reference_time_constant_s": float(t_ref),
        "reference_source": t_ref_source,
        "scale": float(scale),
        "sine_frequencies_hz": frequencies,
        "random_intervals_s": intervals,
        "pad_factors": pad,
        "step_hold_s": hold_s,
    }


def _operating_point(experiment, cell_experiment, scenario, speed, band, seeds) -> dict:
    plant = experiment.plant
    methods = scenario.methods
    op = plant.operating_point(speed)
    point: dict[str, Any] = {"speed": float(speed), "op": op}
    if cell_experiment is not experiment:
        cell_op = cell_experiment.plant.operating_point(speed)
    else:
        cell_op = op
    static, steady_gain = cell_experiment.static(cell_op)
    point["static"] = static if "static" in methods else None
    point["steady_gain"] = steady_gain
    if cell_experiment is not experiment:
        op = plant.operating_point(speed)  # the free-flight plant back at its trim
    point["amplitudes"] = _amplitudes(scenario, steady_gain[plant.speed_output])
    point["instruments"] = experiment.instruments
    t_ref = band["reference_time_constant_s"]
    from_random = scenario.analysis.dead_time_from == "random_speed"

    def random_test():
        point["random"] = experiment.random(
            op,
            band["random_intervals_s"],
            band["pad_factors"],
            seeds,
            point["amplitudes"]["random"],
        )

    experiment.found_lags = {}
    unknown = any(not v["lag_known"] for v in _instrumented(point).values())
    sine_first = "sine" in methods and unknown  # the others hold the lags it finds

    def sine_test():
        point["sine"] = experiment.sines(
            op, band["sine_frequencies_hz"], t_ref, point["amplitudes"]["sine"]
        )

    if sine_first:
        sine_test()
    if "random" in methods and from_random:  # the steps hold its dead time
        random_test()
    if "step" in methods:
        held = None
        if from_random and plant.speed_output in point["random"]:
            held = point["random"][plant.speed_output].fit.model.dead_time_s
        point["step"], data, _ = experiment.steps(
            op, band["step_hold_s"], point["amplitudes"]["step"], dead_time_s=held
        )
        if "tas_mps" in data:  # free flight: how far the airspeed wandered during the steps
            point["step_tas_change_mps"] = float(np.ptp(data["tas_mps"]))
    if "sine" in methods and not sine_first:
        sine_test()
    if "random" in methods and not from_random:
        random_test()
    point["structure_test"] = dict(experiment.structure_tests)
    point["instrument_lags_found"] = dict(experiment.found_lags)
    experiment.structure_tests = {}
    return point


def _amplitudes(scenario, speed_gain: float) -> dict[str, float]:
    """Throttle amplitude of each test at a point: as given, or the speed-referred one over the
    point's steady gain K_E (TR-238 stated its test signals in rpm)."""
    out = {}
    for section in ("step", "sine", "random"):
        config = getattr(scenario, section)
        if config.speed_amplitude is None:
            out[section] = config.amplitude
        elif not (math.isfinite(speed_gain) and speed_gain != 0):
            raise ValueError(f"{section}.speed_amplitude: the speed has no steady gain here")
        else:
            out[section] = config.speed_amplitude / abs(speed_gain)
    return out


def _linearity(cell_experiment, scenario, speed, band, base_amplitude) -> identify.LinearityCheck:
    plant = cell_experiment.plant
    op = plant.operating_point(speed)
    amplitudes, t_values, gains, ups, downs = [], [], [], [], []
    factors = scenario.linearity.amplitude_factors
    nearest = min(factors, key=lambda f: abs(math.log(f)))  # the step method's own amplitude
    comparison = None
    name = plant.speed_output
    config = scenario.step
    for factor in factors:
        amplitude = factor * base_amplitude
        hold = max(2, int(round(band["step_hold_s"] / cell_experiment.dt_sample_s)))
        pre = max(1, int(round(config.pre_s / cell_experiment.dt_sample_s)))
        u = np.concatenate(
            [
                np.full(pre, op["throttle"]),
                np.full(hold, op["throttle"] + amplitude),
                np.full(hold, op["throttle"]),
            ]
        )
        data = cell_experiment._run(np.repeat(u, cell_experiment.every), cell_experiment.every)
        cell_experiment._record("linearity", speed, data, u, amplitude=amplitude)
        analysis = identify.fit_steps(
            u,
            data[name],
            cell_experiment.dt_sample_s,
            "lag",
            pre_samples=max(2, min(pre, int(round(0.2 * hold)))),
            min_change=0.5 * amplitude,
            **_dead_range(scenario, plant.dt_s),
        )
        up, down = _peak_rates(u, data[name], cell_experiment.dt_sample_s)
        if comparison is None and factor == nearest:
            # the step method's structure on the same record: what the single lag stands for
            candidates = _candidates(scenario, True)
            both = identify.fit_steps(
                u,
                data[name],
                cell_experiment.dt_sample_s,
                **(
                    {"structure": candidates}
                    if isinstance(candidates, str)
                    else {"candidates": candidates}
                ),
                pre_samples=max(2, min(pre, int(round(0.2 * hold)))),
                min_change=0.5 * amplitude,
                **_dead_range(scenario, plant.dt_s),
            )
            comparison = (amplitude, both.model())
        amplitudes.append(amplitude)
        t_values.append(analysis.mean("time_constant_s"))
        gains.append(analysis.mean("gain"))
        ups.append(up)
        downs.append(down)
    return identify.linearity_check(
        amplitudes,
        t_values,
        gains,
        ups,
        downs,
        comparison_amplitude=comparison[0],
        comparison_model=comparison[1],
    )


def _governor_loop(cell_experiment, scenario, speed, band) -> dict:
    """Throttle → speed and blade angle with the governor holding the speed (random signal)."""
    plant = cell_experiment.plant
    if not hasattr(plant, "set_governed"):
        raise FlightError("governor.enabled: this engine has no propeller governor")
    op = plant.operating_point(speed)
    config = scenario.random
    every = max(1, int(round(band["random_intervals_s"]["slow"] / plant.dt_s)))
    dt = every * plant.dt_s
    seed = np.random.SeedSequence(scenario.seed).spawn(3)[2]
    u = op["throttle"] + prbs_signal(config.samples, config.amplitude, config.bit_samples, seed)
    u[: config.bit_samples] = op["throttle"]
    plant.set_governed(True)
    try:
        data = cell_experiment._run(np.repeat(u, every), every)
    finally:
        plant.set_governed(False)
    cell_experiment._record("governor", speed, data, u, sample_interval_s=dt)
    summary: dict[str, Any] = {
        "operating_speed": float(speed),
        "sample_interval_s": dt,
        "note": "governor on: the speed returns to its setting (zero steady gain, a washout); "
        "the blade angle takes up the throttle change",
    }
    rows = []
    for name, washout in ((plant.speed_output, True), ("blade_angle_deg", False)):
        result = identify.random_signal_analysis(
            u,
            data[name],
            dt,
            lags=config.lags,
            pad_factor=band["pad_factors"]["slow"],
            structure=None,
            confidence=scenario.analysis.confidence,
        )
        spectrum = result.spectrum
        f_hz = spectrum.f_hz
        use = (
            (f_hz > 0)
            & (f_hz <= 0.4 / dt)
            & np.isfinite(spectrum.coherency)
            & (spectrum.coherency > spectrum.coherency_threshold)
        )
        rel_se = np.maximum(np.nan_to_num(spectrum.gain_rel_se[use], nan=1.0), 1e-3)
        fit = identify.fit_resonance(
            f_hz[use],
            spectrum.frequency_response[use],
            washout=washout,
            weights=1.0 / (rel_se * np.sqrt(f_hz[use] / f_hz[use].min())),
            max_dead_time_s=scenario.analysis.max_dead_time_s,
            lag=plant.intake_lag_s is not None,
        )
        fit_entry = fit.to_dict()
        fit_entry["transfer_function"]["gain_unit"] = f"{_UNITS.get(name, '-')}/throttle"
        summary[name] = {**fit_entry, "low_frequency_gain": float(spectrum.gain[1])}
        rows.append(
            pd.DataFrame(
                {
                    "output": name,
                    "f_hz": f_hz,
                    "gain": spectrum.gain,
                    "phase_rad": spectrum.phase_rad,
                    "coherency": spectrum.coherency,
                    "valid": result.valid,
                    "validity": result.validity.astype(str),
                    "model_gain": np.abs(fit.frequency_response(f_hz)),
                }
            )
        )
    return {"summary": summary, "table": pd.concat(rows, ignore_index=True)}


def _free_flight_bias(cell_experiment, scenario, points, band) -> dict:
    """Step fits in the test cell against the same steps in free flight (airspeed bias)."""
    speed_name = cell_experiment.plant.speed_output
    rows = []
    for point in points:
        op = cell_experiment.plant.operating_point(point["speed"])
        cell_steps, _, _ = cell_experiment.steps(op, band["step_hold_s"], test="step_test_cell")
        free = point["step"][speed_name]
        cell = cell_steps[speed_name]
        rows.append(
            {
                "operating_speed": point["speed"],
                "time_constant_free_s": free.mean("time_constant_s"),
                "time_constant_cell_s": cell.mean("time_constant_s"),
                "gain_free": free.mean("gain"),
                "gain_cell": cell.mean("gain"),
                "tas_change_mps": point.get("step_tas_change_mps", math.nan),
            }
        )
    frame = pd.DataFrame(rows)
    return {
        "operating_speeds": frame["operating_speed"].tolist(),
        "time_constant_free_s": frame["time_constant_free_s"].tolist(),
        "time_constant_test_cell_s": frame["time_constant_cell_s"].tolist(),
        "time_constant_rel": (
            frame["time_constant_free_s"] / frame["time_constant_cell_s"] - 1
        ).tolist(),
        "gain_free": frame["gain_free"].tolist(),
        "gain_test_cell": frame["gain_cell"].tolist(),
        "gain_rel": (frame["gain_free"] / frame["gain_cell"] - 1).tolist(),
        "tas_change_mps": frame["tas_change_mps"].tolist(),
    }


# ----------------------------------------------------------------------------------------------
# summary, tables, figures
# ----------------------------------------------------------------------------------------------

_PARAMETERS = ("gain", "time_constant_s", "lead", "second_time_constant_s", "dead_time_s")


_ENGINE_STRUCTURE = {"lag2": "lag", "leadlag2": "leadlag"}


def _instrumented(point: dict) -> dict[str, dict]:
    """The outputs read through an instrument with a lag at this point."""
    return {n: v for n, v in (point.get("instruments") or {}).items() if v.get("lag_s", 0) > 0}


def _engine_part(entry: dict, instrument: dict) -> dict:
    """An instrumented output's identified model with the instrument's lag taken out.

    The fit held the instrument's lag in series (known) or found it (TR-238's thermocouple
    correction): ``second_time_constant_s`` is that lag, reported as ``instrument_lag_s``; what
    remains (``transfer_function``, ``structure``) is the engine's own transfer function.
    """
    out = dict(entry)
    out["instrument_lag_s"] = entry.get("second_time_constant_s")
    out["instrument_lag_true_s"] = instrument["lag_s"]
    out["instrument_lag_known"] = instrument["lag_known"]
    out["second_time_constant_s"] = 0.0
    out["structure"] = _ENGINE_STRUCTURE.get(entry.get("structure"), entry.get("structure"))
    errors = dict(entry.get("standard_errors") or {})
    if "second_time_constant_s" in errors:
        errors["instrument_lag_s"] = errors.pop("second_time_constant_s")
    out["standard_errors"] = errors
    if entry.get("time_constant_s") is not None and entry.get("gain") is not None:
        out["transfer_function"] = identify.TransferModel(
            gain=entry["gain"],
            time_constant_s=entry["time_constant_s"],
            lead=entry.get("lead") or 0.0,
            dead_time_s=entry.get("dead_time_s") or 0.0,
            structure=out["structure"] or "leadlag",
        ).transfer_function()
    if "by_direction" in entry:
        out["by_direction"] = {
            d: {
                **values,
                "instrument_lag_s": values.get("second_time_constant_s"),
                "second_time_constant_s": 0.0,
            }
            for d, values in entry["by_direction"].items()
        }
    return out


def _method_models(point: dict, method: str) -> dict[str, dict]:
    """Per output, the method's model parameters (and extras) at one operating point; an
    instrumented output's without its instrument's lag (:func:`_engine_part`)."""
    models = _method_models_as_fitted(point, method)
    if method == "static":
        return models
    instrumented = _instrumented(point)
    return {
        name: _engine_part(entry, instrumented[name]) if name in instrumented else entry
        for name, entry in models.items()
    }


def _method_models_as_fitted(point: dict, method: str) -> dict[str, dict]:
    out: dict[str, dict] = {}
    if method == "static":
        static = point.get("static")
        if static is None:
            for name, gain in point["steady_gain"].items():
                out[name] = {"gain": gain, "structure": None, "transfer_function": None}
            return out
        speed_name = point["speed_name"]
        for name, model in static.models(speed_name).items():
            out[name] = {**model.to_dict(), "transfer_function": model.transfer_function()}
        return out
    if method == "step":
        for name, analysis in point.get("step", {}).items():
            summary = analysis.summary()
            entry = {p: summary[p] for p in _PARAMETERS}
            for key in ("structure", "transfer_function", "advance_s"):
                entry[key] = summary[key]
            entry["by_direction"] = summary["by_direction"]
            entry["spread"] = summary["spread"]
            entry["asymmetry"] = summary["asymmetry"]
            entry["standard_errors"] = summary["standard_errors"]
            out[name] = entry
        return out
    if method == "sine":
        for name, (response, fit) in point.get("sine", {}).items():
            entry = fit.to_dict()
            entry["max_distortion"] = float(np.nanmax(response.distortion))
            out[name] = entry
        return out
    for name, result in point.get("random", {}).items():
        entry = result.fit.to_dict()
        entry["impulse_dead_time_s"] = result.dead_time_impulse_s
        entry["sample_interval_s"] = result.spectrum.dt_s
        band = result.measured_band_hz
        entry["measured_band_hz"] = None if band is None else [float(b) for b in band]
        out[name] = entry
    return out


def _model_of(point: dict, method: str, name: str):
    """The identified TransferModel of one method, output and operating point (None if none);
    an instrumented output's without its instrument's lag."""
    model = _model_as_fitted(point, method, name)
    if model is None or method == "static" or name not in _instrumented(point):
        return model
    return dataclasses.replace(
        model,
        second_time_constant_s=0.0,
        structure=_ENGINE_STRUCTURE.get(model.structure, model.structure),
    )


def _model_as_fitted(point: dict, method: str, name: str):
    if name in point.get("silent", set()):
        return None
    if method == "static":
        static = point.get("static")
        return None if static is None else static.models(point["speed_name"]).get(name)
    if method == "step":
        analysis = point.get("step", {}).get(name)
        return None if analysis is None or not analysis.steps else analysis.model()
    if method == "sine":
        entry = point.get("sine", {}).get(name)
        return None if entry is None else entry[1].model
    result = point.get("random", {}).get(name)
    return None if result is None or result.fit is None else result.fit.model


def _lists(points: list[dict], method: str, name: str, keys) -> dict:
    columns: dict[str, list] = {k: [] for k in keys}
    gain_unit = f"{_UNITS.get(name, '-')}/throttle"
    for point in points:
        entry = {} if name in point["silent"] else _method_models(point, method).get(name, {})
        for k in keys:
            value = entry.get(k)
            if k == "transfer_function" and value is not None:
                value = {**value, "gain_unit": gain_unit}
            columns[k].append(value)
    return columns


def _advance_note(entry: dict, speed_name: str, limit_s: float) -> str | None:
    """A sentence naming where the data asked for an advance, or None.

    ``limit_s``: the advance searched at most; an advance there may be larger still.
    """
    found = []
    for name, values in [
        (speed_name, entry.get("advance_s")),
        *((n, e.get("advance_s")) for n, e in entry.get("outputs", {}).items()),
    ]:
        largest = max((v for v in values or [] if v), default=0.0)
        if largest > 0:
            at_limit = " (the search limit: at least)" if largest >= 0.99 * limit_s else ""
            found.append(f"{name} {1e3 * largest:.2g} ms{at_limit}")
    if not found:
        return None
    return (
        "the data ask for an advance (output leading the recorded command) of up to "
        + ", ".join(found)
        + "; the dead time is held at 0 there"
    )


def _input_scale(plant) -> dict | None:
    """What one unit of throttle is, where the plant says (a turbojet: a fuel flow)."""
    scale = getattr(plant, "fuel_flow_scale_kgps", None)
    if scale is None:
        return None
    return {"quantity": "metered fuel flow", "per_throttle": float(scale), "unit": "kg/s"}


def _instruments_summary(points) -> dict:
    """Per instrumented output: the instrument, its lag per point and how it was corrected."""
    out: dict[str, dict] = {}
    for index, point in enumerate(points):
        for name, instrument in (point.get("instruments") or {}).items():
            entry = out.setdefault(
                name,
                {
                    "description": instrument.get("description", ""),
                    "lag_known": instrument["lag_known"],
                    "noise_std": instrument.get("noise_std", 0.0),
                    "unit": _UNITS.get(name, ""),
                    "lag_s": [None] * len(points),
                },
            )
            entry["lag_s"][index] = instrument["lag_s"]
    found = [p.get("instrument_lags_found", {}) for p in points]
    for name, entry in out.items():
        if any(name in f for f in found):
            entry["found_by"] = "sine"
            entry["found_lag_s"] = [f.get(name) for f in found]
    for entry in out.values():
        if not any(entry["lag_s"]):
            entry["correction"] = "none (no lag)"
        elif entry["lag_known"]:
            entry["correction"] = (
                "the known lag held in series with the model while fitting (TR-238 App. 1); "
                "the reported model is the engine's"
            )
        else:
            entry["correction"] = (
                "a first-order lag in series fitted with the speed's T_E held, so that the "
                "corrected response is lead-lag with the known T_E (TR-238 §6): found by the "
                "sine method where it ran (found_lag_s) and held in the step and random fits "
                "('the same correction'), else by each method; its estimate is "
                "instrument_lag_s, beside the true lag_s"
            )
    return out


def _structure_test_summary(points, identified, method: str) -> dict:
    """Per output, a method's fits with every lag free (TR-238 finding 1)."""
    out: dict[str, dict] = {}
    for name in identified:
        rows = [p.get("structure_test", {}).get(method, {}).get(name) for p in points]
        if all(r is None for r in rows):
            continue
        out[name] = {
            key: [None if r is None else getattr(r.model, key) for r in rows]
            for key in ("time_constant_s", "second_time_constant_s", "lead", "structure")
        }
        out[name]["standard_errors"] = [None if r is None else r.standard_errors for r in rows]
        out[name]["rms_relative"] = [None if r is None else r.rms_relative for r in rows]
    return out


def _assemble(scenario, plant, experiment, cell_experiment, points, band, linearity, free_flight):
    speed_name = plant.speed_output
    for point in points:
        point["speed_name"] = speed_name
    no_response: dict[str, list[float]] = {}
    for source in (experiment.no_response, cell_experiment.no_response):
        for name, where in source.items():
            no_response[name] = sorted(set(no_response.get(name, [])) | where)
    # an output is reported where it responded; one silent at every point is left out
    identified = [
        n for n in plant.outputs if len(no_response.get(n, [])) < len(points) or n == speed_name
    ]
    for point in points:
        point["silent"] = {n for n, where in no_response.items() if point["speed"] in where}
    speeds = [p["speed"] for p in points]
    keys = (*_PARAMETERS, "structure", "advance_s")  # the comparison table's columns
    methods: dict[str, Any] = {}
    table_rows = []
    instrumented = any(_instrumented(p) for p in points)
    for method in scenario.methods:
        summary_keys = (*keys, "transfer_function", "standard_errors")
        if instrumented:
            summary_keys += ("instrument_lag_s",)
        if method == "random":
            summary_keys += ("measured_band_hz",)
        if method == "step":
            summary_keys += ("by_direction",)
        speed_lists = _lists(points, method, speed_name, summary_keys)
        entry: dict[str, Any] = {"operating_speeds": speeds, "output": speed_name, **speed_lists}
        entry["outputs"] = {
            name: _lists(points, method, name, summary_keys)
            for name in identified
            if name != speed_name
        }
        advance = _advance_note(entry, speed_name, plant.dt_s)
        if advance is not None:
            entry["advance_note"] = advance
        if method == "static":
            entry["available"] = all(p.get("static") is not None for p in points)
            if not entry["available"]:
                entry["note"] = (
                    "no torque balance in this engine model (JSBSim's turbine slews its spools): "
                    "only the steady gains are predicted"
                )
            else:
                entry["quasi_steady"] = [p["static"].quasi_steady for p in points]
                entry["partials"] = [p["static"].partials.to_dict() for p in points]
        if method == "step":
            per_point = [_method_models(p, "step").get(speed_name, {}) for p in points]
            entry["by_direction"] = {
                d: {
                    k: [e.get("by_direction", {}).get(d, {}).get(k) for e in per_point]
                    for k in (*_PARAMETERS, "standard_errors")
                }
                for d in ("up", "down")
            }
            for output in entry["outputs"].values():  # per output: lists by direction
                values = output.pop("by_direction")
                output["by_direction"] = {
                    d: {
                        k: [None if v is None else v.get(d, {}).get(k) for v in values]
                        for k in (*_PARAMETERS, "standard_errors")
                    }
                    for d in ("up", "down")
                }
            entry["spread"] = {
                k: [e.get("spread", {}).get(k) for e in per_point] for k in _PARAMETERS
            }
            entry["asymmetry"] = {
                k: [e.get("asymmetry", {}).get(k) for e in per_point] for k in _PARAMETERS
            }
        if method == "sine":
            entry["max_distortion"] = [
                _method_models(p, "sine").get(speed_name, {}).get("max_distortion") for p in points
            ]
        if method == "random":
            models = [_method_models(p, "random").get(speed_name, {}) for p in points]
            entry["impulse_dead_time_s"] = [m.get("impulse_dead_time_s") for m in models]

            entry["structure_reason"] = [
                p.get("random", {}).get(speed_name).fit.reason
                if speed_name in p.get("random", {})
                else None
                for p in points
            ]
        if method in ("sine", "random") and scenario.analysis.structure_test:
            entry["structure_test"] = _structure_test_summary(points, identified, method)
        methods[method] = entry
        for point in points:
            for name, model in _method_models(point, method).items():
                if name not in identified or name in point["silent"]:
                    continue
                base = {"method": method, "operating_speed": point["speed"], "output": name}
                table_rows.append({**base, "direction": "all", **{k: model.get(k) for k in keys}})
                for direction, values in model.get("by_direction", {}).items():
                    table_rows.append(
                        {**base, "direction": direction, **{k: values.get(k) for k in _PARAMETERS}}
                    )
    comparison = _comparison(methods, scenario.analysis.agreement_tolerance, identified, speed_name)
    summary: dict[str, Any] = {
        "scenario": scenario.name,
        "scenario_hash": scenario.content_hash(),
        "seed": scenario.seed,
        "experiment": "engine",
        "engine": {
            "plant": scenario.plant.model,
            "aircraft": scenario.aircraft if scenario.plant.kind.jsbsim else None,
            "engine_type": plant.engine_type,
            "mode": scenario.mode,
            "input": getattr(plant, "input_note", "throttle command (normalised, all engines)"),
            "input_scale": _input_scale(plant),
            "speed_output": speed_name,
            "speed_unit": _UNITS.get(speed_name, ""),
            "units": {n: _UNITS.get(n, "") for n in plant.outputs},
            "outputs": identified,
            "outputs_without_response": no_response,
            "rotor_inertia_kgm2": plant.rotor_inertia_kgm2,
            "intake_lag_s": plant.intake_lag_s,
            "dead_time": {
                "bounds_s": [0.0, scenario.analysis.max_dead_time_s],
                "advance_search_s": plant.dt_s,
                "recording": getattr(plant, "recording_note", None),
                "sine_reference": "the command held over each plant step (its Δ/2 delay and "
                "sinc removed)",
                "note": "dead times are fitted in [0, max]; where the best is 0, a fit allowed to "
                "lead by up to one plant step is tried and its advance reported as advance_s, "
                "never put into the model",
            },
            "operating_points": [
                {k: v for k, v in p["op"].items()}
                | {"steady_gain": p["steady_gain"], "amplitudes": p["amplitudes"]}
                for p in points
            ],
            "instruments": _instruments_summary(points),
            "band": {
                **{k: v for k, v in band.items() if k != "sine_frequencies_hz"},
                "sine_frequencies_hz": band["sine_frequencies_hz"].tolist(),
                "lags": scenario.random.lags,
                "samples": scenario.random.samples,
                "window": "TR238",
            },
            "methods": methods,
            "comparison": comparison,
        },
        "versions": versions(),
    }
    if linearity is not None:
        lin = linearity.to_dict()
        ref = next(
            p for p in points if p["speed"] == scenario.operating_speeds[(len(points) - 1) // 2]
        )
        step_speed = ref.get("step", {}).get(speed_name)
        lin["operating_speed"] = ref["speed"]
        lin["rate_unit"] = f"{_UNITS.get(speed_name, '')}/s"
        lin["amplitude_unit"] = "throttle"
        lin["note"] = (
            "time_constant_s: a first-order lag fitted to one step up and back per amplitude; "
            "comparison_model: the step method's structure fitted to the step of "
            "comparison_amplitude. Behind a second lag the single lag absorbs part of it and "
            "exceeds the step method's T_E."
        )
        if step_speed is not None:
            lin["up_down_asymmetry"] = {k: step_speed.asymmetry(k) for k in _PARAMETERS}
            lin["step_method_time_constant_s"] = step_speed.mean("time_constant_s")
        sine = ref.get("sine", {}).get(speed_name)
        if sine is not None:
            lin["sine_distortion_max"] = float(np.nanmax(sine[0].distortion))
        summary["engine"]["linearity"] = lin
    if free_flight is not None:
        summary["engine"]["free_flight_bias"] = free_flight
    tables = {"methods": pd.DataFrame(table_rows)}
    tables.update(_detail_tables(points, speed_name))
    if linearity is not None:
        tables["linearity"] = linearity.to_pandas()
    records = experiment.records + (
        cell_experiment.records if cell_experiment is not experiment else []
    )
    timeseries = pd.concat(records, ignore_index=True) if records else None
    figures = {}
    if scenario.outputs.figures:
        figures = _figures(points, methods, identified, speed_name, linearity, band)
    return EngineResult(
        scenario=scenario,
        summary=summary,
        tables=tables,
        figures=figures,
        timeseries=timeseries,
        points=tuple(points),
        linearity=linearity,
    )


def _relative(value, reference):
    if value is None or reference is None or not reference:
        return None
    return float(value / reference - 1.0)


def _comparison(methods, tolerance, identified, speed_name) -> dict:
    out: dict[str, Any] = {"reference": "static", "tolerance": tolerance}
    static = methods.get("static")
    if static is None or not static.get("available"):
        out["note"] = "no static prediction to compare with"
        return out
    for method in ("step", "sine", "random"):
        if method not in methods:
            continue
        entry = {}
        for key in ("time_constant_s", "gain"):
            entry[f"{key}_rel"] = [
                _relative(v, r) for v, r in zip(methods[method][key], static[key], strict=True)
            ]
        values = [
            abs(v) for k in ("time_constant_s_rel", "gain_rel") for v in entry[k] if v is not None
        ]
        entry["within_tolerance"] = bool(values) and max(values) <= tolerance
        entry["outputs"] = {}
        for name in identified:
            if name == speed_name or name not in methods[method]["outputs"]:
                continue
            mine, ref = methods[method]["outputs"][name], static["outputs"].get(name)
            if ref is None:
                continue
            entry["outputs"][name] = {
                "gain_rel": [
                    _relative(v, r) for v, r in zip(mine["gain"], ref["gain"], strict=True)
                ],
                # leads near zero (thrust at fixed pitch): an absolute difference
                "lead_diff": [
                    None if v is None or r is None else float(v - r)
                    for v, r in zip(mine["lead"], ref["lead"], strict=True)
                ],
            }
        out[method] = entry
    return out


def _detail_tables(points, speed_name) -> dict[str, pd.DataFrame]:
    frequency_rows, step_rows, impulse_rows = [], [], []
    for point in points:
        speed = point["speed"]
        for name, (response, fit) in point.get("sine", {}).items():
            frame = response.to_pandas()
            frame.insert(0, "output", name)
            frame.insert(0, "operating_speed", speed)
            frame.insert(0, "method", "sine")
            frame["model_gain"] = np.abs(fit.model.frequency_response(response.f_hz))
            frame["valid"] = True  # one harmonic fit per test frequency
            frame["validity"] = ""
            frame["in_band"] = True
            frequency_rows.append(frame)
        for name, result in point.get("random", {}).items():
            spectrum = result.spectrum
            frame = pd.DataFrame(
                {
                    "method": "random",
                    "operating_speed": speed,
                    "output": name,
                    "f_hz": spectrum.f_hz,
                    "gain": spectrum.gain,
                    "phase_rad": spectrum.phase_rad,
                    "coherency": spectrum.coherency,
                    "rel_error": spectrum.rel_error,
                    "model_gain": np.abs(
                        result.fit.model.frequency_response(spectrum.f_hz, spectrum.dt_s)
                    ),
                    "valid": result.valid,
                    "validity": result.validity.astype(str),
                    "in_band": result.in_band,
                }
            )
            frequency_rows.append(frame)
            impulse = result.impulse_table()
            impulse.insert(0, "output", name)
            impulse.insert(0, "operating_speed", speed)
            impulse_rows.append(impulse)
        for name, analysis in point.get("step", {}).items():
            frame = analysis.to_pandas()
            frame.insert(0, "output", name)
            frame.insert(0, "operating_speed", speed)
            step_rows.append(frame)
    tables = {}
    for key, rows in (
        ("frequency_response", frequency_rows),
        ("steps", step_rows),
        ("impulse_response", impulse_rows),
    ):
        if rows:
            tables[key] = pd.concat(rows, ignore_index=True)
    return tables


_MARKERS = {
    "static": ("k", "-", "s"),
    "step": ("C0", "", "^"),
    "sine": ("C1", "", "o"),
    "random": ("C2", "", "D"),
}


def _unit(name: str) -> str:
    return _UNITS.get(name, "-")


def _scaled(values, factor: float) -> list:
    return [np.nan if v is None else v * factor for v in values]


def _plot_methods(ax, speeds, methods, values_of, errors_of=None) -> list:
    """Each method's values against speed, with ±1σ error bars where ``errors_of`` gives them.

    Returns the (values, errors) drawn, for :func:`_off_scale`.
    """
    drawn = []
    for method, entry in methods.items():
        values = values_of(entry)
        if values is None:
            continue
        values = np.array([np.nan if v is None else v for v in values], dtype=float)
        errors = errors_of(entry) if errors_of is not None else None
        errors = (
            np.zeros_like(values)
            if errors is None
            else np.array([0.0 if e is None else e for e in errors], dtype=float)
        )
        colour, line, marker = _MARKERS[method]
        if np.any(errors > 0):
            ax.errorbar(
                speeds,
                values,
                yerr=errors,
                color=colour,
                ls=line or "none",
                marker=marker,
                label=method,
                capsize=2,
                elinewidth=0.8,
            )
        else:
            ax.plot(speeds, values, color=colour, ls=line or "none", marker=marker, label=method)
        drawn.append((values, errors))
    return drawn


def _off_scale(ax, speeds, drawn) -> None:
    """Scale the axis to the well-determined values (1σ below half the value); others are marked
    at the edge with their value and error written beside."""
    values = np.concatenate([v for v, _ in drawn]) if drawn else np.array([])
    errors = np.concatenate([e for _, e in drawn]) if drawn else np.array([])
    good = np.isfinite(values) & ((errors <= 0.5 * np.abs(values)) | (np.abs(values) < 1e-12))
    if not np.any(good) or np.all(good):
        return
    low, high = float(np.min(values[good])), float(np.max(values[good]))
    pad = 0.1 * (high - low) or 0.1 * max(abs(high), 1e-12)
    low, high = low - pad, high + pad
    ax.set_ylim(low, high)
    x_all = np.tile(speeds, len(drawn))
    for x, y, e in zip(x_all, values, errors, strict=True):
        if np.isfinite(y) and not low <= y <= high:
            edge = high if y > high else low
            ax.annotate(
                f"{y:.3g} ± {e:.2g}",
                (x, edge),
                xytext=(0, -10 if y > high else 4),
                textcoords="offset points",
                ha="center",
                fontsize="x-small",
                color="0.3",
            )
            ax.plot([x], [edge], marker="^" if y > high else "v", color="0.3", ls="none")


def _errors_of(entry: dict, key: str, factor: float = 1.0):
    errors = entry.get("standard_errors")
    if not errors:
        return None
    return [None if e is None or e.get(key) is None else e[key] * factor for e in errors]


def _figures(points, methods, identified, speed_name, linearity, band) -> dict:
    from matplotlib.figure import Figure

    figures = {}
    speeds = np.array([p["speed"] for p in points])
    speed_unit = _unit(speed_name)
    others = [n for n in identified if n != speed_name]
    n_cols = 1 + len(others)
    figure = Figure(figsize=(3.6 * n_cols, 9.5), layout="constrained")
    axes = figure.subplots(3, n_cols, squeeze=False)
    rows_speed = (
        ("time_constant_s", "T_E [s]", 1.0),
        ("gain", f"K_E [{speed_unit}/throttle]", 1.0),
        ("dead_time_s", "dead time τ [ms]", 1e3),
    )
    for row, (key, label, factor) in enumerate(rows_speed):
        ax = axes[row, 0]
        _plot_methods(
            ax,
            speeds,
            methods,
            lambda entry, key=key, f=factor: _scaled(entry[key], f),
            lambda entry, key=key, f=factor: _errors_of(entry, key, f),
        )
        if "step" in methods:
            for direction, m in (("up", "^"), ("down", "v")):
                d = methods["step"]["by_direction"][direction][key]
                ax.plot(speeds, _scaled(d, factor), color="C0", ls="none", marker=m, mfc="none")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[2, 0].set_ylim(bottom=0.0)  # dead times are ≥ 0 by construction
    notes = [f"{m}: {e['advance_note']}" for m, e in methods.items() if "advance_note" in e]
    axes[0, 0].set_title(speed_name)
    axes[0, 0].legend(fontsize="small")
    for col, name in enumerate(others, start=1):
        instrumented = any(name in _instrumented(p) for p in points)
        second = (
            ("instrument_lag_s", "instrument lag found [s]")
            if instrumented
            else (
                "second_time_constant_s",
                "T₂ [s]",
            )
        )
        for row, (key, label) in enumerate(
            (("gain", f"K_X [{_unit(name)}/throttle]"), ("lead", "lead a_X [-]"), second)
        ):
            ax = axes[row, col]
            drawn = _plot_methods(
                ax,
                speeds,
                methods,
                lambda e, n=name, k=key: e["outputs"].get(n, {}).get(k),
                lambda e, n=name, k=key: _errors_of(e["outputs"].get(n, {}), k),
            )
            _off_scale(ax, speeds, drawn)
            if key == "lead" and name in methods.get("step", {}).get("outputs", {}):
                by = methods["step"]["outputs"][name]["by_direction"]
                for direction, m in (("up", "^"), ("down", "v")):
                    ax.plot(
                        speeds,
                        _scaled(by[direction]["lead"], 1.0),
                        color="C0",
                        ls="none",
                        marker=m,
                        mfc="none",
                    )
            if key == "instrument_lag_s":
                applied = [_instrumented(p).get(name, {}).get("lag_s", np.nan) for p in points]
                ax.plot(speeds, applied, "k:", label="applied")
                ax.legend(fontsize="x-small")
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
        axes[0, col].set_title(name)
    for ax in axes[-1]:
        ax.set_xlabel(f"operating speed [{speed_unit}]")
    title = (
        "TR-238 Figs. 31–36 layout: four methods against operating speed (±1σ; step "
        "acceleration ▲ and deceleration ▼ hollow)"
    )
    figure.suptitle("\n".join([title, *notes]) if notes else title)
    figures["methods_vs_speed"] = figure

    for name in identified:
        figures[f"frequency_response_{name}"] = _frequency_figure(
            points, methods, name, speed_name, band
        )

    if any(speed_name in point.get("random", {}) for point in points):
        figures["impulse_response"] = _impulse_figure(points, speed_name, speed_unit)
    if linearity is not None:
        figures["linearity"] = linearity.plot(output_unit=speed_unit, input_unit="throttle")
    return figures


def _impulse_figure(points, speed_name, speed_unit):
    """The random-signal method's impulse responses of the speed, one line per point."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(8.0, 5.0), layout="constrained")
    ax = figure.subplots()
    for index, point in enumerate(points):
        result = point.get("random", {}).get(speed_name)
        if result is not None:
            ax.plot(
                result.lag_s,
                result.impulse_response,
                color=f"C{index}",
                label=f"{point['speed']:g} {speed_unit}",
            )
    ax.set_xlabel("lag [s]")
    ax.set_ylabel(f"h(τ) [{speed_unit}/throttle/s]")
    title = "impulse response of the speed (random-signal method)"
    if any(speed_name in _instrumented(p) for p in points):
        title += "\nas measured, through the speed instrument (uncorrected, as TR-238 Figs. 21–24)"
    ax.set_title(title)
    ax.legend()
    ax.grid(True, alpha=0.3)
    return figure


def _frequency_figure(points, methods, name, speed_name, band):
    """Bode plot of one output: sine points, random estimate in its measured band, static."""
    from matplotlib.figure import Figure

    figure = Figure(figsize=(8.0, 7.0), layout="constrained")
    ax_gain, ax_phase = figure.subplots(2, 1, sharex=True)
    bands = []
    for index, point in enumerate(points):
        colour = f"C{index}"
        label = f"{point['speed']:g}"
        result = point.get("random", {}).get(name)
        if result is not None:
            correction = _instrument_correction(point, "random", name, result.spectrum.f_hz)
            result.draw(ax_gain, ax_phase, colour, f"{label} random", correction=correction)
            if result.measured_band_hz is not None:
                bands.append(result.measured_band_hz[1])
        if name in point.get("sine", {}):
            response = point["sine"][name][0]
            values = response.response
            correction = _instrument_correction(point, "sine", name, response.f_hz)
            if correction is not None:
                values = values * correction
            ax_gain.loglog(response.f_hz, np.abs(values), "o", color=colour, label=f"{label} sine")
            ax_phase.semilogx(
                response.f_hz, np.degrees(np.unwrap(np.angle(values))), "o", color=colour
            )
        model = _model_of(point, "static", name)
        if model is not None:
            f_hz = band["sine_frequencies_hz"]
            f_dense = np.geomspace(f_hz.min(), f_hz.max(), 200)
            curve = model.frequency_response(f_dense)
            ax_gain.loglog(f_dense, np.abs(curve), "--", color=colour, label=f"{label} static")
            ax_phase.semilogx(f_dense, np.degrees(np.unwrap(np.angle(curve))), "--", color=colour)
    ax_gain.set_ylabel(f"gain [{_unit(name)}/throttle]")
    ax_phase.set_ylabel("phase [deg]")
    ax_phase.set_xlabel("f [Hz]")
    ax_gain.legend(
        fontsize="x-small",
        ncol=3,
        title=f"operating speed [{_unit(speed_name)}]",
        title_fontsize="x-small",
    )
    for ax in (ax_gain, ax_phase):
        ax.grid(True, which="both", alpha=0.3)
    lines = [f"frequency response of {name} per unit throttle"]
    detail = []
    if any(name in p.get("sine", {}) for p in points):
        detail.append("points: sine tests (referred to the held command)")
    if any(_model_of(p, "static", name) is not None for p in points):
        detail.append("dashed: static prediction (no dead time)")
    if any(name in _instrumented(p) for p in points):
        lag_kind = (
            "known"
            if all(_instrumented(p).get(name, {}).get("lag_known", True) for p in points)
            else "fitted"
        )
        detail.append(f"measured responses corrected for the instrument's {lag_kind} lag")
    if bands:
        detail.append(
            f"lines: random signal up to {_span(bands)} Hz, where the input "
            "has power and the coherency is meaningful (faint beyond, phase not drawn), hold "
            "delay Δ/2 removed"
        )
    lines.append("; ".join(detail))
    notes = [
        m
        for m in ("sine", "random")
        if m in methods and max(_values(methods[m], name, speed_name, "advance_s"), default=0) > 0
    ]
    if notes:
        lines.append(
            f"{' and '.join(notes)}: the data ask for an advance; dead time held at 0 "
            "(summary advance_s)"
        )
    figure.suptitle("\n".join(lines[:1]), fontsize="medium")
    ax_gain.set_title("\n".join(_wrap(t, 105) for t in lines[1:]), fontsize="x-small")
    return figure


def _instrument_correction(point, method: str, name: str, f_hz):
    """1 + j2πfT of the instrument lag the method held or found (None: no instrument)."""
    if name not in _instrumented(point):
        return None
    model = _model_as_fitted(point, method, name)
    if model is None:
        return None
    return 1.0 + 2j * np.pi * np.asarray(f_hz) * model.second_time_constant_s


def _span(values) -> str:
    low, high = f"{min(values):.3g}", f"{max(values):.3g}"
    return low if low == high else f"{low}–{high}"


def _values(entry: dict, name: str, speed_name: str, key: str) -> list:
    values = entry.get(key) if name == speed_name else entry["outputs"].get(name, {}).get(key)
    return [v for v in values or [] if v is not None]


def _wrap(text: str, width: int) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(text, width))


# ----------------------------------------------------------------------------------------------
# run folder
# ----------------------------------------------------------------------------------------------


def write_engine_run_folder(
    result: EngineResult,
    out_dir: str | Path,
    report: dict | None = None,
    controls: dict[str, EngineResult] | None = None,
    *,
    started_s: float | None = None,
) -> Path:
    """Write an engine experiment's run folder atomically.

    Assembled under a hidden temporary name beside ``out_dir`` and renamed when complete; an
    existing folder is replaced only then; on failure ``out_dir`` is untouched.

    Files: ``scenario.yaml``, ``summary.json``, ``timeseries.parquet`` (every test record, long
    format), ``methods.parquet`` (the comparison table), ``frequency_response.parquet``,
    ``steps.parquet``, ``impulse_response.parquet``, ``linearity.parquet``, ``figures/*.png``.

    Parameters
    ----------
    result : EngineResult
        Output of :func:`run_engine_experiment`.
    out_dir : str or pathlib.Path
        Run folder.
    report : dict, optional
        A findings report (:func:`findings_report`): adds ``report.md``, ``report.html`` and
        ``findings.json``.
    controls : dict of EngineResult, optional
        The report's control experiments: ``controls/<name>/summary.json`` and
        ``scenario.yaml`` each.
    started_s : float, optional
        :func:`time.perf_counter` reading of the process start: ``summary.json``
        ``wall_time_s`` then gets ``startup`` (to the experiment's start) and ``total`` [s].

    Returns
    -------
    pathlib.Path
    """
    from pipeline.outputs.runfolder import (
        atomic_folder,
        write_figures,
        write_parquet,
        write_results,
        write_summary,
        write_tables,
    )

    times = dict(result.summary.get("wall_time_s", {}))
    with atomic_folder(out_dir, "run", "engine") as staging:
        tick = time.perf_counter()
        if result.timeseries is not None and result.scenario.outputs.timeseries:
            write_parquet(result.timeseries, staging / "timeseries.parquet")
        write_tables(staging, result.scenario.to_yaml(), result.tables)
        for name, control in (controls or {}).items():
            folder = staging / "controls" / name
            folder.mkdir(parents=True)
            write_results(folder, control.scenario.to_yaml(), control.summary, {}, {})
        add_elapsed(times, "write_tables", tick)
        if result.figures:
            tick = time.perf_counter()
            write_figures(staging, result.figures)
            add_elapsed(times, "figures", tick)
        if report is not None:  # after the figures: the report embeds them
            from pipeline.outputs.engine_report import write_findings_report

            tick = time.perf_counter()
            write_findings_report(report, staging)
            add_elapsed(times, "write_report", tick)
        if started_s is not None:
            times["total"] = round(time.perf_counter() - started_s, 4)
        write_summary(staging, {**result.summary, "wall_time_s": times})
    return Path(out_dir)


def run_engine_scenario(
    scenario: EngineScenario,
    out_dir: str | Path,
    plant_factory: Callable[[str], Any] | None = None,
    *,
    started_s: float | None = None,
) -> Path:
    """Run an engine scenario and write its run folder (what ``gustpipe run`` calls).

    Parameters
    ----------
    scenario : EngineScenario
        From :func:`load_engine_scenario`.
    out_dir : str or pathlib.Path
        Run folder to write.
    plant_factory : callable, optional
        Plant factory (tests); default JSBSim.
    started_s : float, optional
        :func:`time.perf_counter` reading of the process start, for ``wall_time_s.startup``
        and ``total`` (``gustpipe run`` passes it) [s].

    Returns
    -------
    pathlib.Path
        The run folder.

    Raises
    ------
    pipeline.flight.FlightError
        Any failure while running; no run folder is left behind.
    """
    run_started_s = time.perf_counter()
    result = run_engine_experiment(scenario, plant_factory)
    times = result.summary["wall_time_s"]
    if started_s is not None:
        times["startup"] = round(run_started_s - started_s, 4)
    if scenario.report.findings != "tr238":
        return write_engine_run_folder(result, out_dir, started_s=started_s)
    tick = time.perf_counter()
    controls = {}
    for name in scenario.report.controls:
        data = tr238.control_scenario_data(scenario.to_dict(), name)
        controls[name] = run_engine_experiment(parse_engine_scenario(data))
    add_elapsed(times, "controls", tick)
    tick = time.perf_counter()
    report = findings_report(result, controls)
    add_elapsed(times, "findings", tick)
    return write_engine_run_folder(result, out_dir, report, controls, started_s=started_s)


def findings_report(result: EngineResult, controls: dict[str, EngineResult] | None = None) -> dict:
    """TR-238's findings on an experiment and its negative controls, for the report writer.

    Parameters
    ----------
    result : EngineResult
        The engine's experiment.
    controls : dict of EngineResult, optional
        Control experiments by :data:`pipeline.experiments.tr238.CONTROLS` name.

    Returns
    -------
    dict
        ``findings.json``'s content (:func:`pipeline.experiments.tr238.report_document`).
    """
    return tr238.report_document(
        result.summary,
        result.scenario.to_dict(),
        {name: control.summary for name, control in (controls or {}).items()},
        sorted(result.figures),
    )
