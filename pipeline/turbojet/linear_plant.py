"""Negative controls: the JR100H linearised, behind the same test-cell interface.

:class:`LinearGasPath` replaces the tabulated gas path by its first-order expansion about a
steady point, X = X₀ + X_N ΔN + X_W ΔW_f for the excess torque and every output, with the
partial derivatives of :func:`pipeline.turbojet.linear.partial_derivatives`. Integrated by the
same RK4 rotor loop and fuel line (:func:`pipeline.turbojet.simulate.simulate`), it is the
engine TR-238 §3 linearised — exactly the static prediction's transfer functions, at any
amplitude: an acceleration and a deceleration step give the same T_E, a large step the same
as a small one.

:class:`LinearTurbojetCell` builds that expansion at each operating point (the control for
TR-238's acceleration/deceleration finding), or with the partials frozen at one speed and only
the steady point moved (``frozen_speed_rpm``: T_E, K_E and every lead the same at every
operating speed; the control for the findings that they change with speed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from pipeline.turbojet.cycle import Turbojet, steady_point
from pipeline.turbojet.linear import partial_derivatives
from pipeline.turbojet.simulate import TABLE_OUTPUTS
from pipeline.turbojet.testcell import TurbojetTestCell

__all__ = ["LinearGasPath", "LinearTurbojetCell"]

_QUANTITIES = ("excess_torque_nm", *TABLE_OUTPUTS)


@dataclass(frozen=True)
class LinearGasPath:
    """The gas path expanded to first order about a steady point (a drop-in for the table).

    Attributes
    ----------
    engine : Turbojet
        The engine (its rotor inertia drives the integration).
    speed_rpm, fuel_flow_kgps : float
        The steady point expanded about [rpm], [kg/s].
    values : dict[str, float]
        Each quantity at the steady point [its unit] (excess torque 0).
    partials : dict[str, tuple[float, float]]
        Per quantity (∂X/∂N [unit per rpm], ∂X/∂W_f [unit per kg/s]).
    partials_speed_rpm : float
        Where the partials were taken [rpm]: the steady point itself, or a frozen speed.
    """

    engine: Turbojet
    speed_rpm: float
    fuel_flow_kgps: float
    values: dict = field(default_factory=dict)
    partials: dict = field(default_factory=dict)
    partials_speed_rpm: float = math.nan

    @classmethod
    def at(cls, engine: Turbojet, speed_rpm: float, inlet, partials_speed_rpm=None):
        """The expansion about the steady point at ``speed_rpm``.

        Parameters
        ----------
        engine : Turbojet
            The engine.
        speed_rpm : float
            Steady point [rpm].
        inlet : InletConditions
            Inlet state.
        partials_speed_rpm : float, optional
            Take the partial derivatives at this speed's steady point instead [rpm] (a frozen
            linearisation); default ``speed_rpm``.

        Returns
        -------
        LinearGasPath
        """
        point = steady_point(engine, float(speed_rpm), inlet)
        values = {name: float(getattr(point, name)) for name in _QUANTITIES}
        values["excess_torque_nm"] = 0.0  # the steady point balances (to ~1e-12 N m)
        where = float(speed_rpm if partials_speed_rpm is None else partials_speed_rpm)
        frozen = steady_point(engine, where, inlet)
        partials = partial_derivatives(
            engine, where, float(frozen.fuel_flow_kgps), names=_QUANTITIES, inlet=inlet
        )
        return cls(engine, float(speed_rpm), float(point.fuel_flow_kgps), values, partials, where)

    def evaluate(self, name: str, speed_rpm, fuel_flow_kgps):
        """X₀ + X_N ΔN + X_W ΔW_f.

        Parameters
        ----------
        name : str
            ``"excess_torque_nm"`` or one of ``TABLE_OUTPUTS``.
        speed_rpm : array_like
            Rotor speed [rpm].
        fuel_flow_kgps : array_like
            Fuel flow at the combustor [kg/s].

        Returns
        -------
        numpy.ndarray
            The quantity [its unit].
        """
        if name not in self.values:
            raise ValueError(f"name: must be one of {sorted(self.values)}, got {name!r}")
        d_speed, d_fuel = self.partials[name]
        speed = np.asarray(speed_rpm, dtype=float) - self.speed_rpm
        fuel = np.asarray(fuel_flow_kgps, dtype=float) - self.fuel_flow_kgps
        return self.values[name] + d_speed * speed + d_fuel * fuel

    def _torque_function(self):
        """Q(N, ln W_f) for the integrator loop (the table's protocol)."""
        q_n, q_w = self.partials["excess_torque_nm"]
        n0, w0 = self.speed_rpm, self.fuel_flow_kgps

        def torque(speed, log_fuel):
            return q_n * (speed - n0) + q_w * (math.exp(log_fuel) - w0)

        return torque


class LinearTurbojetCell(TurbojetTestCell):
    """The test cell with the linearised engine (:class:`LinearGasPath`) at each point.

    Parameters as :class:`~pipeline.turbojet.testcell.TurbojetTestCell` (no ``table``), and

    Parameters
    ----------
    frozen_speed_rpm : float, optional
        Take every operating point's partial derivatives at this speed [rpm]: the same T_E,
        K_E and leads everywhere. None: at the operating point itself.
    **kwargs
        ``engine``, ``sim_rate_hz``, ``altitude_m``, ``inlet``, ``fuel_dead_time_s``,
        ``combustor_lag_s``, ``fuel_flow_scale_kgps``, ``instruments``, ``noise_seed``,
        ``outputs`` as for the nonlinear cell.
    """

    engine_type = "turbojet (linearised)"

    def __init__(self, frozen_speed_rpm: float | None = None, **kwargs) -> None:
        if "table" in kwargs:
            raise ValueError("table: a linearised cell builds its own expansion per point")
        self.frozen_speed_rpm = None if frozen_speed_rpm is None else float(frozen_speed_rpm)
        super().__init__(**kwargs)
        if self.frozen_speed_rpm is not None:
            self._check_speed(self.frozen_speed_rpm)
        self.engine_type = (
            "turbojet (linearised at each point)"
            if self.frozen_speed_rpm is None
            else f"turbojet (linearised at {self.frozen_speed_rpm:g} rpm everywhere)"
        )

    def _build_table(self, table):
        return None  # set per operating point

    def _check_speed(self, speed: float) -> None:
        low, high = 0.6 * self.engine.design_speed_rpm, 1.06 * self.engine.design_speed_rpm
        if not low <= speed <= high:
            raise ValueError(f"speed: must be within {low:g} … {high:g} rpm, got {speed:g}")

    def _at_operating_point(self, speed: float) -> None:
        self.table = LinearGasPath.at(self.engine, speed, self.inlet, self.frozen_speed_rpm)

    def steady_point(self, throttle: float, speed: float | None = None) -> dict[str, float]:
        """A steady point of the linearised engine: free-running, or at a held speed.

        Parameters
        ----------
        throttle : float
            Metered fuel flow as a fraction of ``fuel_flow_scale_kgps`` [-].
        speed : float, optional
            Speed held [rpm]; None: where the linear torque balances.

        Returns
        -------
        dict[str, float]
            Every output, ``excess_torque_nm`` and ``shaft_power_w`` (Q·ω) [SI].
        """
        if self.table is None:
            raise ValueError("steady_point() before operating_point()")
        path = self.table
        fuel = float(throttle) * self.fuel_flow_scale_kgps
        q_n, q_w = path.partials["excess_torque_nm"]
        if speed is None:
            speed = path.speed_rpm - q_w * (fuel - path.fuel_flow_kgps) / q_n
        speed = float(speed)
        out = {}
        for name in self.outputs:
            if name == "speed_rpm":
                out[name] = speed
            elif name == "fuel_flow_kgps":
                out[name] = fuel
            else:
                out[name] = float(path.evaluate(name, speed, fuel))
        torque = float(path.evaluate("excess_torque_nm", speed, fuel))
        out["excess_torque_nm"] = torque
        out["shaft_power_w"] = torque * speed * 2.0 * math.pi / 60.0
        return out
