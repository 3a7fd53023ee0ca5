"""Time simulation of the rotor: I dω/dt = Q(N, W_f) with the quasi-steady gas path.

The gas path is solved once per engine on a grid and interpolated (:class:`GasPathTable`):
solving it at every integrator stage would cost milliseconds per step. The grid runs in
rotor speed N and in y = ln W_f − g(N), where g is a cubic fit of ln W_f along the steady line,
so that the grid covers the same fuel-flow ratios about the steady line at every speed and stays
inside the region where the gas path has a solution. Each quantity is a C¹ piecewise-bicubic
Hermite surface whose node values and slopes come from the exact gas path (its slopes by
central differences), so the interpolation error falls as the fourth power of the grid step.

The fuel reaches the combustor through the fuel line: a dead time (TR-238: ≈ 0.01 s, fuel
line plus combustion) and an optional first-order lag (:class:`FuelLine`). The command is held
over each step; over a step the combustor sees the step-average of the delayed command (exact
when the dead time is a whole number of steps).

The rotor equation is integrated by the classical 4th-order Runge–Kutta method with the fuel
at the combustor evaluated at each stage's time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.signal import lfilter

from pipeline.turbojet.cycle import (
    RPM_RADPS,
    OperatingRangeError,
    Turbojet,
    gas_path,
    steady_point,
)
from pipeline.turbojet.gas import InletConditions

#: Quantities a table carries besides the excess torque.
TABLE_OUTPUTS = (
    "thrust_n",
    "p3_pa",
    "pressure_ratio",
    "t4_k",
    "t5_k",
    "airflow_kgps",
    "surge_margin",
    "turbine_power_w",
)
_SEA_LEVEL = InletConditions()
# Hermite basis: value and slope at 0 and 1 → cubic coefficients (rows: 1, t, t², t³)
_HERMITE = np.array(
    [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [-3.0, 3.0, -2.0, -1.0], [2.0, -2.0, 1.0, 1.0]]
)


def _patch_coefficients(values, d_x, d_y, d_xy, step_x, step_y):
    """Per-cell bicubic coefficients c[i, j, p, q] of Σ c_pq tx^p ty^q (tx, ty ∈ [0, 1])."""
    fx, fy, fxy = d_x * step_x, d_y * step_y, d_xy * step_x * step_y
    nx, ny = values.shape
    block = np.empty((nx - 1, ny - 1, 4, 4))
    for a, di in enumerate((0, 1)):
        sl_i = slice(di, nx - 1 + di)
        for b, ej in enumerate((0, 1)):
            sl_j = slice(ej, ny - 1 + ej)
            block[:, :, a, b] = values[sl_i, sl_j]
            block[:, :, a + 2, b] = fx[sl_i, sl_j]
            block[:, :, a, b + 2] = fy[sl_i, sl_j]
            block[:, :, a + 2, b + 2] = fxy[sl_i, sl_j]
    # block holds [f(0,0) f(0,1) fy(0,0) fy(0,1); f(1,0) …; fx …; …] in Hermite order
    return np.einsum("pa,ijab,qb->ijpq", _HERMITE, block, _HERMITE)


@dataclass(frozen=True)
class GasPathTable:
    """Tabulated quasi-steady gas path of one engine at one inlet state.

    Build with :meth:`build`. Coordinates: x = N [rpm], y = ln(W_f [kg/s]) − g(N).

    Attributes
    ----------
    engine : Turbojet
        The engine tabulated.
    inlet : InletConditions
        The inlet state tabulated.
    speed_nodes_rpm : numpy.ndarray
        Uniform speed grid [rpm].
    fuel_nodes : numpy.ndarray
        Uniform grid of y = ln(W_f/W_f,fit(N)) [-].
    fit_coefficients : tuple of float
        g(N) = Σ c_k (N/N_d)^k, k = 0 … 3: ln of the fitted steady-line fuel flow [ln(kg/s)].
    coefficients : dict[str, numpy.ndarray]
        Per quantity, the (n_x−1, n_y−1, 4, 4) bicubic patch coefficients.
    """

    engine: Turbojet
    inlet: InletConditions
    speed_nodes_rpm: np.ndarray
    fuel_nodes: np.ndarray
    fit_coefficients: tuple[float, float, float, float]
    coefficients: dict

    @classmethod
    def build(
        cls,
        engine: Turbojet,
        inlet: InletConditions = _SEA_LEVEL,
        speed_range_rpm: tuple[float, float] | None = None,
        fuel_ratio_range: tuple[float, float] = (0.5, 1.8),
        speed_step_rpm: float = 100.0,
        fuel_points: int = 33,
    ) -> GasPathTable:
        """Solve the gas path on the grid and fit the patches.

        Parameters
        ----------
        engine : Turbojet
            The engine.
        inlet : InletConditions
            Compressor-inlet total state and ambient pressure.
        speed_range_rpm : tuple of float, optional
            Speeds covered [rpm]; default 0.56 … 1.08 of the design speed (corrected).
        fuel_ratio_range : tuple of float
            Fuel flows covered, as ratios to the steady-line fuel flow at each speed [-].
        speed_step_rpm : float
            Grid step in speed [rpm].
        fuel_points : int
            Grid points in ln W_f [-].

        Returns
        -------
        GasPathTable

        Raises
        ------
        OperatingRangeError
            If the gas path has no solution somewhere on the grid.
        """
        design = engine.design_speed_rpm * math.sqrt(inlet.theta2)
        low, high = speed_range_rpm or (0.56 * design, 1.08 * design)
        if not 0.5 * design <= low < high <= 1.1 * design:
            raise ValueError(
                f"speed_range_rpm: must lie within 0.5 … 1.1 of the design speed "
                f"({0.5 * design:g} … {1.1 * design:g} rpm), got ({low:g}, {high:g})"
            )
        ratio_low, ratio_high = fuel_ratio_range
        if not 0.2 <= ratio_low < 1.0 < ratio_high <= 3.0:
            raise ValueError(
                f"fuel_ratio_range: must satisfy 0.2 <= low < 1 < high <= 3, got {fuel_ratio_range}"
            )
        if not 1.0 <= speed_step_rpm <= 0.1 * (high - low):
            raise ValueError(f"speed_step_rpm: must be within 1 … {(high - low) / 10:g} rpm")
        if not 8 <= fuel_points <= 400:
            raise ValueError(f"fuel_points: must be within 8 … 400, got {fuel_points}")
        n_x = int(math.ceil((high - low) / speed_step_rpm)) + 1
        speeds = np.linspace(low, low + (n_x - 1) * speed_step_rpm, n_x)
        # g(N): cubic in N/N_d through the steady line's ln W_f
        fit_speeds = np.linspace(low, speeds[-1], 9)
        fit_fuel = [float(steady_point(engine, s, inlet).fuel_flow_kgps) for s in fit_speeds]
        fit = np.polynomial.polynomial.polyfit(
            fit_speeds / engine.design_speed_rpm, np.log(fit_fuel), 3
        )
        fuels = np.linspace(math.log(ratio_low), math.log(ratio_high), fuel_points)
        step_x, step_y = speeds[1] - speeds[0], fuels[1] - fuels[0]
        grid_x, grid_y = np.meshgrid(speeds, fuels, indexing="ij")
        h_x, h_y = 1e-3 * step_x, 1e-3 * step_y
        shifts = [(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)]
        xs = np.concatenate([(grid_x + a * h_x).ravel() for a, _ in shifts])
        ys = np.concatenate([(grid_y + b * h_y).ravel() for _, b in shifts])
        g = np.polynomial.polynomial.polyval(xs / engine.design_speed_rpm, fit)
        state = gas_path(engine, xs, np.exp(ys + g), inlet)
        coefficients = {}
        for name in ("excess_torque_nm", *TABLE_OUTPUTS):
            v = np.asarray(getattr(state, name), dtype=float).reshape(len(shifts), n_x, fuel_points)
            if not np.all(np.isfinite(v)):
                raise OperatingRangeError(
                    "the gas path has no solution on part of the table grid: narrow "
                    "speed_range_rpm or fuel_ratio_range"
                )
            d_x = (v[1] - v[2]) / (2 * h_x)
            d_y = (v[3] - v[4]) / (2 * h_y)
            d_xy = (v[5] - v[6] - v[7] + v[8]) / (4 * h_x * h_y)
            coefficients[name] = _patch_coefficients(v[0], d_x, d_y, d_xy, step_x, step_y)
        return cls(engine, inlet, speeds, fuels, tuple(float(c) for c in fit), coefficients)

    def _coordinates(self, speed_rpm, fuel_flow_kgps):
        x = np.asarray(speed_rpm, dtype=float)
        g = np.polynomial.polynomial.polyval(
            x / self.engine.design_speed_rpm, np.array(self.fit_coefficients)
        )
        y = np.log(np.asarray(fuel_flow_kgps, dtype=float)) - g
        fx = (x - self.speed_nodes_rpm[0]) / (self.speed_nodes_rpm[1] - self.speed_nodes_rpm[0])
        fy = (y - self.fuel_nodes[0]) / (self.fuel_nodes[1] - self.fuel_nodes[0])
        inside = (fx >= 0) & (fx <= len(self.speed_nodes_rpm) - 1)
        inside &= (fy >= 0) & (fy <= len(self.fuel_nodes) - 1)
        if not np.all(inside):
            raise OperatingRangeError(
                "state outside the gas-path table: speed "
                f"{self.speed_nodes_rpm[0]:g} … {self.speed_nodes_rpm[-1]:g} rpm, fuel flow "
                f"{math.exp(self.fuel_nodes[0]):.2f} … {math.exp(self.fuel_nodes[-1]):.2f} of "
                "the steady line's"
            )
        i = np.minimum(fx.astype(int), len(self.speed_nodes_rpm) - 2)
        j = np.minimum(fy.astype(int), len(self.fuel_nodes) - 2)
        return i, j, fx - i, fy - j

    def evaluate(self, name: str, speed_rpm, fuel_flow_kgps):
        """Interpolated gas-path quantity.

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

        Raises
        ------
        OperatingRangeError
            Outside the table.
        """
        if name not in self.coefficients:
            raise ValueError(f"name: must be one of {sorted(self.coefficients)}, got {name!r}")
        i, j, tx, ty = self._coordinates(speed_rpm, fuel_flow_kgps)
        c = self.coefficients[name][i, j]
        powers_x = np.stack([np.ones_like(tx), tx, tx**2, tx**3], axis=-1)
        powers_y = np.stack([np.ones_like(ty), ty, ty**2, ty**3], axis=-1)
        return np.einsum("...p,...pq,...q->...", powers_x, c, powers_y)

    def _torque_function(self):
        """A scalar Q(N, ln W_f) for the integrator loop (plain floats: no numpy per call)."""
        x0 = float(self.speed_nodes_rpm[0])
        inv_dx = 1.0 / float(self.speed_nodes_rpm[1] - self.speed_nodes_rpm[0])
        y0 = float(self.fuel_nodes[0])
        inv_dy = 1.0 / float(self.fuel_nodes[1] - self.fuel_nodes[0])
        last_i, last_j = len(self.speed_nodes_rpm) - 1, len(self.fuel_nodes) - 1
        g0, g1, g2, g3 = self.fit_coefficients
        inv_nd = 1.0 / self.engine.design_speed_rpm
        table = self.coefficients["excess_torque_nm"]
        cells = [[tuple(table[i, j].ravel()) for j in range(last_j)] for i in range(last_i)]

        def torque(speed, log_fuel):
            fx = (speed - x0) * inv_dx
            s = speed * inv_nd
            fy = (log_fuel - (g0 + s * (g1 + s * (g2 + s * g3))) - y0) * inv_dy
            if not (0.0 <= fx <= last_i and 0.0 <= fy <= last_j):
                raise OperatingRangeError(
                    f"state outside the gas-path table at {speed:.1f} rpm, "
                    f"fuel {math.exp(log_fuel):.4f} kg/s"
                )
            i = min(int(fx), last_i - 1)
            j = min(int(fy), last_j - 1)
            tx, ty = fx - i, fy - j
            c = cells[i][j]
            r0 = c[0] + ty * (c[1] + ty * (c[2] + ty * c[3]))
            r1 = c[4] + ty * (c[5] + ty * (c[6] + ty * c[7]))
            r2 = c[8] + ty * (c[9] + ty * (c[10] + ty * c[11]))
            r3 = c[12] + ty * (c[13] + ty * (c[14] + ty * c[15]))
            return r0 + tx * (r1 + tx * (r2 + tx * r3))

        return torque


@dataclass(frozen=True)
class FuelLine:
    """Fuel line and combustion between the metered fuel flow and the heat release.

    Parameters
    ----------
    dead_time_s : float
        Pure delay [s] (TR-238 measured ≈ 0.01 s), 0 … 1.
    lag_s : float
        Optional first-order lag after the delay [s] (0: none), 0 … 1.
    """

    dead_time_s: float = 0.01
    lag_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("dead_time_s", "lag_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value <= 1.0):
                raise ValueError(f"{name}: must be within 0 … 1 s, got {value}")

    def delay_steps(self, dt_s: float) -> tuple[int, float]:
        """Whole steps m and fraction f of the dead time, τ = (m + f) Δt.

        Parameters
        ----------
        dt_s : float
            Simulation step [s].

        Returns
        -------
        tuple
            (m [-], f [-]).
        """
        steps = self.dead_time_s / dt_s
        whole = round(steps)
        if abs(steps - whole) < 1e-9 * max(1.0, steps):  # a whole number of steps, to rounding
            return int(whole), 0.0
        return int(math.floor(steps)), steps - math.floor(steps)


@dataclass(frozen=True)
class RotorState:
    """Everything a run starts from: rotor speed and the fuel line's contents.

    Parameters
    ----------
    speed_rpm : float
        Rotor speed [rpm].
    fuel_history_kgps : tuple of float
        Metered fuel flow of the latest steps, most recent last [kg/s] (earlier steps are taken
        equal to the first entry).
    combustor_fuel_kgps : float
        Fuel flow burning at this instant [kg/s].
    """

    speed_rpm: float
    fuel_history_kgps: tuple[float, ...]
    combustor_fuel_kgps: float

    @classmethod
    def steady(cls, speed_rpm: float, fuel_flow_kgps: float) -> RotorState:
        """A state that has held one fuel flow for ever.

        Parameters
        ----------
        speed_rpm : float
            Rotor speed [rpm].
        fuel_flow_kgps : float
            Fuel flow [kg/s].

        Returns
        -------
        RotorState
        """
        return cls(float(speed_rpm), (float(fuel_flow_kgps),), float(fuel_flow_kgps))


@dataclass(frozen=True)
class TimeHistory:
    """A simulated record, one sample per ``record_every`` steps.

    Attributes
    ----------
    t_s : numpy.ndarray
        Sample times from the start of the run [s].
    outputs : dict[str, numpy.ndarray]
        ``speed_rpm``, ``fuel_command_kgps`` (metered, in force just before the sample),
        ``fuel_flow_kgps`` (burning in the combustor), ``excess_torque_nm`` and
        ``TABLE_OUTPUTS``.
    final_state : RotorState
        State after the last step (to continue from).
    """

    t_s: np.ndarray
    outputs: dict
    final_state: RotorState

    def to_pandas(self) -> pd.DataFrame:
        """``t_s`` and every output as columns."""
        return pd.DataFrame({"t_s": self.t_s, **self.outputs})


def _combustor_fuel(commands, dt_s, state: RotorState, line: FuelLine):
    """Fuel at the combustor at each step's start, middle and end."""
    m, frac = line.delay_steps(dt_s)
    history = np.asarray(state.fuel_history_kgps, dtype=float)
    need = m + 1
    if history.size < need:
        history = np.concatenate([np.full(need - history.size, history[0]), history])
    history = history[-need:]
    extended = np.concatenate([history, commands])
    k = np.arange(commands.size) + need
    delayed = (1.0 - frac) * extended[k - m] + frac * extended[k - m - 1]
    if line.lag_s == 0.0:
        return delayed, delayed, delayed, extended[-need:]
    decay = math.exp(-dt_s / line.lag_s)
    half = math.exp(-0.5 * dt_s / line.lag_s)
    end, _ = lfilter([1.0 - decay], [1.0, -decay], delayed, zi=[decay * state.combustor_fuel_kgps])
    start = np.concatenate([[state.combustor_fuel_kgps], end[:-1]])
    middle = half * start + (1.0 - half) * delayed
    return start, middle, end, extended[-need:]


def simulate(
    table: GasPathTable,
    fuel_command_kgps,
    dt_s: float,
    state: RotorState,
    fuel_line: FuelLine = FuelLine(),
    record_every: int = 1,
    names=None,
) -> TimeHistory:
    """Integrate the rotor through a metered fuel-flow history (RK4, fixed step).

    Sample j is taken at t_j = j·record_every·Δt, before the command of that step acts.

    Parameters
    ----------
    table : GasPathTable
        The engine's tabulated gas path.
    fuel_command_kgps : array_like
        Metered fuel flow, one value per step, held over the step [kg/s].
    dt_s : float
        Step [s], 1e-5 … 0.05.
    state : RotorState
        Initial state.
    fuel_line : FuelLine
        Dead time and lag between metering and combustion.
    record_every : int
        Steps per recorded sample [-]; the number of steps must be a multiple of it.
    names : sequence of str, optional
        The table quantities to record (``excess_torque_nm`` or ``TABLE_OUTPUTS``); default all.

    Returns
    -------
    TimeHistory

    Raises
    ------
    OperatingRangeError
        If the state leaves the table.
    """
    commands = np.asarray(fuel_command_kgps, dtype=float)
    if commands.ndim != 1 or commands.size == 0:
        raise ValueError("fuel_command_kgps: must be a non-empty 1-d array")
    if not np.all(commands > 0):
        raise ValueError("fuel_command_kgps: must be > 0 at every step")
    if not 1e-5 <= dt_s <= 0.05:
        raise ValueError(f"dt_s: must be within 1e-5 … 0.05 s, got {dt_s}")
    record_every = int(record_every)
    if record_every < 1 or commands.size % record_every:
        raise ValueError("record_every: must be >= 1 and divide the number of steps")
    start, middle, end, history = _combustor_fuel(commands, dt_s, state, fuel_line)
    log_start, log_middle, log_end = np.log(start), np.log(middle), np.log(end)
    torque = table._torque_function()
    rate = 1.0 / (table.engine.rotor_inertia_kgm2 * RPM_RADPS)  # rpm/s per N m
    half, sixth = 0.5 * dt_s, dt_s / 6.0
    speed = float(state.speed_rpm)
    speeds = [speed]
    for a, b, c in zip(log_start.tolist(), log_middle.tolist(), log_end.tolist(), strict=True):
        k1 = rate * torque(speed, a)
        k2 = rate * torque(speed + half * k1, b)
        k3 = rate * torque(speed + half * k2, b)
        k4 = rate * torque(speed + dt_s * k3, c)
        speed += sixth * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        speeds.append(speed)
    speeds = np.array(speeds)
    # the fuel burning at each step boundary: the end of the step before
    burning = np.concatenate([[state.combustor_fuel_kgps], end])
    metered = np.concatenate([[state.fuel_history_kgps[-1]], commands])
    sample = np.arange(0, commands.size, record_every)
    outputs = {
        "speed_rpm": speeds[sample],
        "fuel_command_kgps": metered[sample],
        "fuel_flow_kgps": burning[sample],
    }
    for name in ("excess_torque_nm", *TABLE_OUTPUTS) if names is None else names:
        outputs[name] = table.evaluate(name, speeds[sample], burning[sample])
    final = RotorState(float(speeds[-1]), tuple(history.tolist()), float(end[-1]))
    return TimeHistory(sample * dt_s, outputs, final)
