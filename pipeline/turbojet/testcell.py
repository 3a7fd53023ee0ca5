"""The turbojet on a static test stand, behind the plant interface of the engine experiment.

:class:`TurbojetTestCell` offers the members :mod:`pipeline.experiments.engine` drives a plant through
(``dt_s``, ``outputs``, ``operating_point``, ``restore``, ``run``, ``steady_point`` …; see that
module's docstring), so that the engine experiment can run TR-238's four methods on the
component model instead of a JSBSim engine.

The "throttle" is the metered fuel flow normalised by ``fuel_flow_scale_kgps`` (by default
the design-point fuel flow corrected to the inlet state): throttle 1 is the design point's
fuel, and a step of 0.02 is 2 % of it (≈ 80 rpm of speed at 12 500 rpm, ≈ 230 rpm at 9 500 rpm:
the size of TR-238's ±100–200 rpm tests). The fuel reaches the combustor after the fuel line's dead time.
"""

from __future__ import annotations

import math

import numpy as np

from pipeline.turbojet.cycle import (
    RPM_RADPS,
    Turbojet,
    free_running_point,
    gas_path,
    jr100h,
    steady_point,
)
from pipeline.turbojet.gas import InletConditions
from pipeline.turbojet.instruments import MeasuringChain, lag_filter
from pipeline.turbojet.simulate import FuelLine, GasPathTable, RotorState, simulate

#: Recorded outputs, speed first.
TURBOJET_OUTPUTS = (
    "speed_rpm",
    "thrust_n",
    "p3_pa",
    "t4_k",
    "t5_k",
    "fuel_flow_kgps",
    "airflow_kgps",
)


class TurbojetTestCell:
    """A turbojet in a static test cell with the plant interface of :mod:`pipeline.experiments.engine`.

    Parameters
    ----------
    engine : Turbojet, optional
        The engine; default the JR100H (:func:`pipeline.turbojet.cycle.jr100h`).
    sim_rate_hz : float
        Integration rate [Hz], 100 … 10 000.
    altitude_m : float
        ISA altitude of the test cell [m] (ignored when ``inlet`` is given).
    inlet : InletConditions, optional
        Inlet state; default ISA at ``altitude_m``, static.
    fuel_dead_time_s : float
        Fuel-line and combustion dead time [s] (TR-238: ≈ 0.01 s).
    combustor_lag_s : float
        Optional first-order lag of the heat release after the dead time [s] (0: none).
    fuel_flow_scale_kgps : float, optional
        Fuel flow of throttle 1 [kg/s]; default the design fuel flow × δ₂√θ₂.
    table : GasPathTable, optional
        A table already built for this engine and inlet (saves the build, ≈ 0.5 s).
    instruments : MeasuringChain, optional
        The measuring chain (instrument lags and noise, e.g.
        :func:`pipeline.turbojet.instruments.tr238_measuring_chain`); None: outputs read exactly.
    noise_seed : int or numpy.random.SeedSequence, optional
        Seed of the instruments' noise (each run draws the next numbers).
    outputs : sequence of str, optional
        The recorded outputs, a subset of ``TURBOJET_OUTPUTS`` starting with ``speed_rpm``;
        default all.
    """

    engine_type = "turbojet"
    #: What the throttle is (``summary.json`` ``engine.input``).
    input_note = "metered fuel flow / fuel_flow_scale_kgps (throttle 1: the design fuel flow)"
    outputs = TURBOJET_OUTPUTS
    speed_output = "speed_rpm"
    #: No output depends on a load alone (a turbojet drives only its compressor).
    load_outputs: tuple[str, ...] = ()
    #: No intake state: the gas path is quasi-steady.
    intake_output = None
    intake_lag_s = None
    speed_to_radps = RPM_RADPS

    def __init__(
        self,
        engine: Turbojet | None = None,
        sim_rate_hz: float = 1000.0,
        altitude_m: float = 0.0,
        inlet: InletConditions | None = None,
        fuel_dead_time_s: float = 0.01,
        combustor_lag_s: float = 0.0,
        fuel_flow_scale_kgps: float | None = None,
        table: GasPathTable | None = None,
        instruments: MeasuringChain | None = None,
        noise_seed: int | np.random.SeedSequence | None = None,
        outputs=None,
    ) -> None:
        if outputs is not None:
            outputs = tuple(outputs)
            unknown = [n for n in outputs if n not in TURBOJET_OUTPUTS]
            if (
                unknown
                or not outputs
                or outputs[0] != "speed_rpm"
                or len(set(outputs)) != len(outputs)
            ):
                raise ValueError(
                    "outputs: distinct names of " + ", ".join(TURBOJET_OUTPUTS) + ", speed_rpm "
                    f"first; got {list(outputs)}"
                )
            self.outputs = outputs
        self.chain = instruments if instruments is not None else MeasuringChain()
        self._rng = np.random.default_rng(noise_seed)
        self._instrument_state: dict[str, float] = {}
        if not 100.0 <= sim_rate_hz <= 10000.0:
            raise ValueError(f"sim_rate_hz: must be within 100 … 10000 Hz, got {sim_rate_hz}")
        self.engine = engine if engine is not None else jr100h()
        self.inlet = inlet if inlet is not None else InletConditions.isa(altitude_m)
        self.dt_s = 1.0 / float(sim_rate_hz)
        self.fuel_line = FuelLine(fuel_dead_time_s, combustor_lag_s)
        correction = self.inlet.delta2 * math.sqrt(self.inlet.theta2)
        scale = (
            self.engine.design_fuel_flow_kgps * correction
            if fuel_flow_scale_kgps is None
            else float(fuel_flow_scale_kgps)
        )
        if not scale > 0:
            raise ValueError(f"fuel_flow_scale_kgps: must be > 0, got {fuel_flow_scale_kgps}")
        #: Fuel flow of throttle 1 [kg/s].
        self.fuel_flow_scale_kgps = scale
        #: Rotor polar moment of inertia [kg m²].
        self.rotor_inertia_kgm2 = self.engine.rotor_inertia_kgm2
        self._op: dict | None = None
        self._state: RotorState | None = None
        self._steady: dict[str, float] = {}
        self.table = self._build_table(table)

    def _build_table(self, table):
        if table is not None and (table.engine != self.engine or table.inlet != self.inlet):
            raise ValueError("table: built for another engine or inlet state")
        return table if table is not None else GasPathTable.build(self.engine, self.inlet)

    def _outputs(self, state) -> dict[str, float]:
        return {name: float(getattr(state, name)) for name in self.outputs}

    @property
    def instruments(self) -> dict[str, dict]:
        """The measuring chain at the operating point, per recorded output it covers: ``lag_s``
        [s], ``lag_known``, ``noise_std`` [output unit], ``description`` (empty: exact)."""
        speed = self._op["speed"] if self._op is not None else self.engine.design_speed_rpm
        return {k: v for k, v in self.chain.describe(speed).items() if k in self.outputs}

    def _lags(self) -> dict[str, float]:
        return {k: v["lag_s"] for k, v in self.instruments.items() if v["lag_s"] > 0}

    def _check_speed(self, speed: float) -> None:
        low, high = self.table.speed_nodes_rpm[[0, -1]]
        if not low + 200.0 <= speed <= high - 200.0:
            raise ValueError(
                f"speed: must be within {low + 200.0:g} … {high - 200.0:g} rpm, got {speed:g}"
            )

    def operating_point(self, speed: float) -> dict:
        """Set up the steady point at ``speed`` and hold it.

        Parameters
        ----------
        speed : float
            Rotor speed [rpm], inside the gas-path table's speed range.

        Returns
        -------
        dict
            ``speed`` [rpm], ``throttle`` [-] and the steady outputs (SI).
        """
        self._check_speed(speed)
        point = steady_point(self.engine, float(speed), self.inlet)
        fuel = float(point.fuel_flow_kgps)
        self._op = {"speed": float(speed), "throttle": fuel / self.fuel_flow_scale_kgps}
        self._at_operating_point(float(speed))
        self._steady = self._outputs(point)
        self.restore()
        return {**self._op, **self._steady}

    def _at_operating_point(self, speed: float) -> None:
        """Hook for a cell whose gas path depends on the operating point (none here)."""

    def restore(self) -> None:
        """Return to the operating point's steady state (speed, a full fuel line, instruments
        reading the steady outputs)."""
        if self._op is None:
            raise ValueError("restore() before operating_point()")
        self._state = RotorState.steady(
            self._op["speed"], self._op["throttle"] * self.fuel_flow_scale_kgps
        )
        self._instrument_state = dict(self._steady)

    def set_governed(self, on: bool) -> None:
        """A turbojet has no speed governor in this cell: only ``on=False`` is accepted.

        Parameters
        ----------
        on : bool
            Must be False (speed-held points come from :meth:`steady_point` with ``speed``).
        """
        if on:
            raise ValueError("set_governed: a turbojet test cell has no propeller governor")

    def run(self, throttle, record_every: int) -> dict[str, np.ndarray]:
        """Apply a throttle history, one value per step, recording every ``record_every`` steps.

        Sample j is read at t_j = j·record_every·dt, before the command ``throttle[j·record_every]``
        is applied; the run continues from the current state (call :meth:`restore` first for
        a test from the operating point).

        Parameters
        ----------
        throttle : array_like
            Metered fuel flow per step as a fraction of ``fuel_flow_scale_kgps`` [-] (> 0).
        record_every : int
            Simulation steps per recorded sample [-].

        Returns
        -------
        dict[str, numpy.ndarray]
            ``t_s`` [s] and every output, one value per sample; ``fuel_flow_kgps`` is the fuel
            burning in the combustor (after the fuel line), ``fuel_command_kgps`` the metered.
        """
        throttle = np.asarray(throttle, dtype=float)
        record_every = int(record_every)
        if record_every < 1 or throttle.size % record_every:
            raise ValueError("throttle: length must be a multiple of record_every >= 1")
        if self._state is None:
            raise ValueError("run() before operating_point()")
        lags = self._lags()
        # an instrument's lag acts on the continuous signal: simulate every step, then sample
        every = 1 if lags else record_every
        history = simulate(
            self.table,
            throttle * self.fuel_flow_scale_kgps,
            self.dt_s,
            self._state,
            self.fuel_line,
            every,
            names=[n for n in self.outputs if n not in ("speed_rpm", "fuel_flow_kgps")],
        )
        final = history.final_state
        self._state = final
        sample = slice(None, None, record_every // every)
        out = {"t_s": history.t_s[sample]}
        noise = self.instruments
        if lags:
            # the fuel burning over step k (after t_k): the next boundary's, the last the final
            speeds = history.outputs["speed_rpm"]
            burning_after = np.append(
                history.outputs["fuel_flow_kgps"][1:], final.combustor_fuel_kgps
            )
        for name in self.outputs:
            values = history.outputs[name]
            if name in lags:
                ends = _outputs_at(self.table, name, final.speed_rpm, final.combustor_fuel_kgps)
                after = _outputs_at(self.table, name, speeds, burning_after)
                lagged = lag_filter(
                    np.append(values, ends),
                    lags[name],
                    self.dt_s,
                    self._instrument_state[name],
                    x_after=after,
                )
                self._instrument_state[name] = float(lagged[-1])
                values = lagged[:-1]
            values = values[sample]
            level = noise.get(name, {}).get("noise_std", 0.0)
            if level > 0:
                values = values + self._rng.normal(0.0, level, values.size)
            out[name] = values
        out["fuel_command_kgps"] = history.outputs["fuel_command_kgps"][sample]
        return out

    def steady_point(self, throttle: float, speed: float | None = None) -> dict[str, float]:
        """A steady gas path: free-running, or at a speed held by a (virtual) dynamometer.

        Parameters
        ----------
        throttle : float
            Metered fuel flow as a fraction of ``fuel_flow_scale_kgps`` [-].
        speed : float, optional
            Speed held [rpm]; None: the speed where the rotor balances.

        Returns
        -------
        dict[str, float]
            Every output, ``shaft_power_w`` (the rotor's excess power Q·ω: turbine shaft power
            less compressor power; zero when free-running) and ``excess_torque_nm`` [SI].
        """
        fuel = float(throttle) * self.fuel_flow_scale_kgps
        if speed is None:
            point = free_running_point(self.engine, fuel, self.inlet)
        else:
            point = gas_path(self.engine, float(speed), fuel, self.inlet)
            if not np.isfinite(point.excess_torque_nm):
                raise ValueError(f"no gas-path solution at {speed:g} rpm, throttle {throttle:g}")
        out = self._outputs(point)
        torque = float(point.excess_torque_nm)
        out["excess_torque_nm"] = torque
        out["shaft_power_w"] = torque * float(point.speed_rpm) * RPM_RADPS
        return out


def _outputs_at(table, name: str, speed_rpm, fuel_flow_kgps):
    """An output at (speed, fuel burning): the speed itself, the fuel, or the gas path's."""
    if name == "speed_rpm":
        return np.asarray(speed_rpm, dtype=float)
    if name == "fuel_flow_kgps":
        return np.asarray(fuel_flow_kgps, dtype=float)
    return np.asarray(table.evaluate(name, speed_rpm, fuel_flow_kgps), dtype=float)
