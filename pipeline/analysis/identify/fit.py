"""Fitting the model family to records and to frequency responses (variable projection).

The lead ``a`` enters linearly (G = K·G₁ + K a·T s G₁), so for given (T, T₂, τ) the gain, the
lead and the output offset follow from linear least squares; only (T, T₂, τ) are searched: a
coarse grid, then :func:`scipy.optimize.least_squares` from the best grid points. TR-238 searched
one parameter by interval narrowing; the result is the same minimum.

Dead times are searched in [0, max]: a model never answers before its input. Where the best fit
sits at τ = 0, the data are asked whether they want an *advance* (the output leading the
recorded input): the fit is repeated with the output delayed by a known interval D and the dead
time searched in [D − S, D]; a dead time below D there means the output leads by D − τ. That
advance is reported beside the model (:attr:`ModelFit.advance_s`), never put into it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
import scipy.optimize
import scipy.signal

from pipeline.analysis.identify import _checks
from pipeline.analysis.identify.discrete import discrete_filter, simulate
from pipeline.analysis.identify.model import STRUCTURES, TransferModel

__all__ = ["ModelFit", "fit_frequency_response", "fit_time_response", "select_structure"]

_LEAD_BOUNDS = (-50.0, 50.0)
_STARTS = 4  # local searches per fit
#: Two equal lags are where the partial fractions degenerate and the exact discretisation needs
#: matrix exponentials (a hundred times slower); the fits stay just below, T₂ ≤ 0.9998 T, which
#: no record can tell from T₂ = T, so that every evaluation takes the closed form.
_MAX_LAG_RATIO = 1.0 - 2e-4
#: With T held, the second lag (an instrument's, e.g. a thermocouple's) is searched up to this
#: multiple of T.
_MAX_HELD_LAG_RATIO = 100.0
#: An advance smaller than this fraction of the searched span counts as none.
_ADVANCE_FLOOR = 0.01


@dataclass(frozen=True)
class ModelFit:
    """A model fitted to data, with its residual and the alternatives considered.

    Attributes
    ----------
    model : TransferModel
        Fitted model (dead time ≥ 0).
    rms_residual : float
        RMS residual [output unit] (time domain) or RMS relative complex error [-] (frequency).
    rms_relative : float
        ``rms_residual`` relative to the RMS of the output's deviation (time domain) or equal to
        it (frequency domain) [-].
    offset : float
        Fitted steady output before the record (time domain) [output unit]; 0 otherwise.
    n_points : int
        Number of samples or frequencies used [-].
    domain : str
        ``"time"`` or ``"frequency"``.
    alternatives : dict
        RMS relative residual of every structure tried, by structure name.
    reason : str
        Why this structure was chosen.
    advance_s : float
        How far the output leads the input according to the data, when the fitted dead time
        is 0 and a fit allowed to lead does better: 0 when the data ask for no advance [s].
        Not part of the model.
    advance_rms_relative : float or None
        Relative residual of that leading fit, to compare with ``rms_relative`` [-]; None when
        no advance was found.
    standard_errors : dict
        1σ standard error of each parameter the fit left free (``gain``, ``time_constant_s``,
        ``lead``, ``second_time_constant_s``, ``dead_time_s``) [its unit], from the residual's
        Jacobian at the fit: s² (JᵀJ)⁻¹ with s² the residual variance, times the number of
        points per independent one where the points are correlated (a smoothed spectrum).
        Conditional on the parameters held; a dead time at its bound or snapped to a whole
        sample counts as held. Empty where not computed.
    """

    model: TransferModel
    rms_residual: float
    rms_relative: float
    offset: float
    n_points: int
    domain: str
    alternatives: dict = field(default_factory=dict)
    reason: str = ""
    advance_s: float = 0.0
    advance_rms_relative: float | None = None
    standard_errors: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """Plain dict for ``summary.json``."""
        return {
            **self.model.to_dict(),
            "transfer_function": self.model.transfer_function(),
            "rms_residual": float(self.rms_residual),
            "rms_relative": float(self.rms_relative),
            "n_points": int(self.n_points),
            "domain": self.domain,
            "alternatives": {k: float(v) for k, v in self.alternatives.items()},
            "reason": self.reason,
            "advance_s": float(self.advance_s),
            "advance_rms_relative": self.advance_rms_relative,
            "standard_errors": {k: float(v) for k, v in self.standard_errors.items()},
        }

    def to_pandas(self) -> pd.DataFrame:
        """One-row table of the fitted parameters, residuals and standard errors (``se_<name>``)."""
        row = self.to_dict()
        row.pop("alternatives")
        row.pop("transfer_function")
        for name, value in row.pop("standard_errors").items():
            row[f"se_{name}"] = value
        return pd.DataFrame([row])

    def to_control(self, pade_order: int | None = None, name: str | None = None):
        """The fitted model as a python-control ``TransferFunction``.

        See :meth:`TransferModel.to_control`.

        Parameters
        ----------
        pade_order : int, optional
            Include the dead time as a Padé approximant of this order; None: attribute
            ``delay_s``.
        name : str, optional
            System name.
        """
        return self.model.to_control(pade_order=pade_order, name=name)

    def plot(self, f_hz=None):
        """Bode diagram of the fitted model (see :meth:`TransferModel.plot`).

        Parameters
        ----------
        f_hz : array_like, optional
            Frequencies of the curve [Hz].
        """
        return self.model.plot(f_hz)


class _Parametrisation:
    """Nonlinear parameters (log T, log(T₂/T), τ) of a structure, with bounds and basis models."""

    def __init__(
        self, structure: str, dead_range_s: tuple[float, float], fixed: Mapping[str, float]
    ):
        if structure not in STRUCTURES:
            raise ValueError(f"structure must be one of {sorted(STRUCTURES)}, got {structure!r}")
        unknown = set(fixed) - {"time_constant_s", "second_time_constant_s", "dead_time_s"}
        if unknown:
            raise ValueError(
                f"fixed: unknown {sorted(unknown)}; allowed time_constant_s, "
                "second_time_constant_s, dead_time_s"
            )
        self.structure = structure
        self.has_lead, self.has_second = STRUCTURES[structure]
        self.fixed = dict(fixed)
        if "second_time_constant_s" in self.fixed and not self.has_second:
            raise ValueError(f"fixed: structure {structure!r} has no second_time_constant_s")
        self.min_dead_time_s, self.max_dead_time_s = dead_range_s
        self.lag_held = "time_constant_s" in self.fixed
        self.free = [
            name
            for name, used in (
                ("time_constant_s", True),
                ("second_time_constant_s", self.has_second),
                ("dead_time_s", dead_range_s[1] > dead_range_s[0]),
            )
            if used and name not in self.fixed
        ]

    def values(self, theta: np.ndarray) -> dict[str, float]:
        values = dict(self.fixed)
        for name, x in zip(self.free, theta, strict=True):
            if name == "time_constant_s":
                values[name] = math.exp(x)
            elif name == "second_time_constant_s":
                values[name] = x  # log ratio, resolved below
            else:
                values[name] = float(x)
        if self.has_second and "second_time_constant_s" in self.free:
            values["second_time_constant_s"] = values["time_constant_s"] * math.exp(
                values["second_time_constant_s"]
            )
        values.setdefault("second_time_constant_s", 0.0)
        values.setdefault("dead_time_s", self.min_dead_time_s)
        return values

    def theta(self, values: Mapping[str, float]) -> np.ndarray:
        out = []
        for name in self.free:
            if name == "time_constant_s":
                out.append(math.log(values[name]))
            elif name == "second_time_constant_s":
                out.append(math.log(values[name] / values["time_constant_s"]))
            else:
                out.append(values[name])
        return np.array(out, dtype=float)

    def bounds(self, t_min_s: float, t_max_s: float):
        lower, upper = [], []
        for name in self.free:
            if name == "time_constant_s":
                lower.append(math.log(t_min_s))
                upper.append(math.log(t_max_s))
            elif name == "second_time_constant_s":
                lower.append(math.log(1e-3))
                # with T held (the speed's lag), T₂ is an instrument's lag and may exceed it
                upper.append(math.log(_MAX_HELD_LAG_RATIO if self.lag_held else _MAX_LAG_RATIO))
            else:
                lower.append(self.min_dead_time_s)
                upper.append(self.max_dead_time_s)
        return np.array(lower), np.array(upper)

    def bases(self, values: Mapping[str, float]) -> list[TransferModel]:
        """Unit-gain basis models: G₁ and (lead structures) T s G₁."""
        t_s = values["time_constant_s"]
        common = dict(
            time_constant_s=t_s,
            second_time_constant_s=values.get("second_time_constant_s", 0.0),
            dead_time_s=values.get("dead_time_s", 0.0),
            structure="leadlag2",
        )
        bases = [TransferModel(gain=1.0, lead=0.0, **common)]
        if self.has_lead:
            # (1 + T s) G₁ − G₁ = T s G₁: a lead-lag with a = 1 minus the plain lag
            bases.append(TransferModel(gain=1.0, lead=1.0, **common))
        return bases

    def model(self, values: Mapping[str, float], coefficients: np.ndarray) -> TransferModel:
        # y = K·G₁ + K·a·(T s G₁): the second column has zero steady gain
        gain = float(coefficients[0])
        lead = 0.0
        if self.has_lead:
            lead = float(coefficients[1] / gain) if gain != 0 else 0.0
            lead = float(np.clip(lead, *_LEAD_BOUNDS))
        return TransferModel(
            gain=gain,
            time_constant_s=values["time_constant_s"],
            lead=lead,
            second_time_constant_s=values.get("second_time_constant_s", 0.0)
            if self.has_second
            else 0.0,
            dead_time_s=values.get("dead_time_s", 0.0),
            structure=self.structure,
        )


def _lead_coefficients(basis_columns: list[np.ndarray]) -> list[np.ndarray]:
    """Rewrite [G₁, (1 + Ts)G₁] columns as [G₁, T s G₁] so that y = K G₁ + K a (T s G₁)."""
    if len(basis_columns) == 1:
        return basis_columns
    return [basis_columns[0], basis_columns[1] - basis_columns[0]]


def _linear_least_squares(design: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Least squares for a few columns by the normal equations (SVD if they are singular)."""
    normal = design.T @ design
    scale = np.sqrt(np.diag(normal))
    if np.all(scale > 0):
        try:
            return (
                np.linalg.solve(normal / np.outer(scale, scale), (design.T @ target) / scale)
                / scale
            )
        except np.linalg.LinAlgError:
            pass
    return np.linalg.lstsq(design, target, rcond=None)[0]


def _grid_starts(param: _Parametrisation, t_grid_s: np.ndarray, dead_grid_s: np.ndarray):
    ratios = ((0.1, 0.4, 2.5) if param.lag_held else (0.1, 0.4)) if param.has_second else (None,)
    for t_s in t_grid_s:
        for ratio in ratios:
            for dead in dead_grid_s:
                values = dict(param.fixed)
                values.setdefault("time_constant_s", float(t_s))
                if param.has_second:
                    values.setdefault("second_time_constant_s", values["time_constant_s"] * ratio)
                values.setdefault("dead_time_s", float(dead))
                yield values


def _local_search(param, residual_of, values, lower, upper, held=None):
    """:func:`scipy.optimize.least_squares` on the free parameters from ``values``.

    ``held``: the dead time kept at this value (not searched). Returns the values found.
    """
    keep = np.ones(len(param.free), dtype=bool)
    index = param.free.index("dead_time_s") if "dead_time_s" in param.free else None
    if held is not None:
        keep[index] = False

    def full(theta):
        complete = np.empty(keep.size)
        complete[keep] = theta
        if held is not None:
            complete[index] = held
        return param.values(complete)

    start = np.clip(param.theta(values), lower + 1e-9, upper - 1e-9)[keep]
    if start.size == 0:
        return full(np.array([]))
    solution = scipy.optimize.least_squares(
        lambda theta: residual_of(full(theta))[0],
        start,
        bounds=(lower[keep], upper[keep]),
        diff_step=1e-6,
        xtol=1e-10,
        ftol=1e-12,
        gtol=1e-12,
        max_nfev=100,
    )
    return full(solution.x)


def _cost(residual_of, values) -> float:
    residual, _ = residual_of(values)
    return float(residual @ residual)


def _optimise(
    param, residual_of, t_min_s, t_max_s, t_grid_s, dead_grid_s, n_starts=_STARTS, snap_dead_s=None
):
    """Grid search over the free nonlinear parameters, then least squares from the best points.

    The residual is sharp in the dead time, so the grid is searched in two stages: lags on a
    coarse dead-time grid, then the dead time on the fine grid for the best lags.
    """
    if not param.free:
        values = param.values(np.array([]))
        return values, residual_of(values)[1]

    def cost(values):
        return _cost(residual_of, values)

    dead_grid_s = np.asarray(dead_grid_s, dtype=float)
    coarse = dead_grid_s
    if dead_grid_s.size > 4:
        coarse = dead_grid_s[np.unique(np.linspace(0, dead_grid_s.size - 1, 4).round().astype(int))]
    candidates, seen = [], set()
    for values in _grid_starts(param, t_grid_s, coarse):
        key = tuple(round(values.get(n, 0.0), 12) for n in param.free)
        if key not in seen:
            seen.add(key)
            candidates.append((cost(values), values))
    # start from the best grid point of each lag value: the residual can have a spurious basin
    # at short lags that wins on the coarse grid
    best_per_lag: dict[float, tuple[float, dict]] = {}
    for value_cost, values in candidates:
        key = round(values.get("time_constant_s", 0.0), 12)
        if key not in best_per_lag or value_cost < best_per_lag[key][0]:
            best_per_lag[key] = (value_cost, values)
    starts = sorted(best_per_lag.values(), key=lambda item: item[0])[:n_starts]
    if "dead_time_s" in param.free and dead_grid_s.size > coarse.size:
        refined = []
        for value_cost, values in starts:
            best = (value_cost, values)
            for dead in dead_grid_s:
                trial = {**values, "dead_time_s": float(dead)}
                trial_cost = cost(trial)
                if trial_cost < best[0]:
                    best = (trial_cost, trial)
            refined.append(best)
        starts = refined
    lower, upper = param.bounds(t_min_s, t_max_s)
    # the grid points themselves stay candidates (a local search may not improve on them)
    best_cost, best_values = min(starts, key=lambda item: item[0])
    searches = [(values, None) for _, values in starts]
    if snap_dead_s and "dead_time_s" in param.free:
        # a feedthrough behind a held input makes the residual jump where the dead time
        # crosses a whole number of samples: search with the dead time held there as well
        for _, values in starts:
            held = round(values["dead_time_s"] / snap_dead_s) * snap_dead_s
            if param.min_dead_time_s <= held <= param.max_dead_time_s:
                searches.append((values, float(held)))
    for values, held in searches:
        values = _local_search(param, residual_of, values, lower, upper, held)
        value_cost = cost(values)
        if value_cost < best_cost:
            best_cost, best_values = value_cost, values
    return best_values, residual_of(best_values)[1]


#: Relative steps of the Jacobian's central differences, per parameter.
_JACOBIAN_STEP = 1e-5


def _standard_errors(
    residual_of_model: Callable,
    model: TransferModel,
    param: _Parametrisation,
    n_extra: int = 0,
    extra: np.ndarray | None = None,
    extra_scale: np.ndarray | None = None,
    points_per_independent: float = 1.0,
    dead_held: bool = False,
    robust: bool = False,
) -> dict[str, float]:
    """1σ standard errors of a fit's free parameters from the Jacobian of its residual.

    ``residual_of_model(model, extra)`` is the (real) residual vector for a model and the
    fit's additional linear parameters (an offset). With equal scatter at every point,
    cov = s² (JᵀJ)⁻¹ with s² = |r|²/(n − p). Where the points scatter unequally and their
    weights are not inverse standard errors (``robust``: a spectral estimate weighted per
    octave), the sandwich (JᵀJ)⁻¹ (Σ rᵢ² Jᵢ Jᵢᵀ) (JᵀJ)⁻¹ · n/(n − p) with each point's own
    squared residual. Either is multiplied by ``points_per_independent`` where neighbouring
    points are correlated. The dead time counts as held at its bounds or when snapped
    (``dead_held``).
    """
    names = ["gain"] + (["lead"] if param.has_lead else [])
    names += [n for n in param.free if n != "dead_time_s"]
    dead = model.dead_time_s
    span = param.max_dead_time_s - param.min_dead_time_s
    if (
        "dead_time_s" in param.free
        and not dead_held
        and param.min_dead_time_s + 1e-3 * span < dead < param.max_dead_time_s - 1e-3 * span
    ):
        names.append("dead_time_s")
    base = {
        "gain": model.gain,
        "time_constant_s": model.time_constant_s,
        "lead": model.lead,
        "second_time_constant_s": model.second_time_constant_s,
        "dead_time_s": dead,
    }
    scale = {
        "gain": abs(model.gain) or 1.0,
        "time_constant_s": model.time_constant_s,
        "lead": max(abs(model.lead), 1.0),
        "second_time_constant_s": model.second_time_constant_s or model.time_constant_s,
        "dead_time_s": max(dead, 1e-3 * model.time_constant_s),
    }
    extra = np.zeros(0) if extra is None else np.asarray(extra, dtype=float)
    extra_scale = np.ones(extra.size) if extra_scale is None else np.asarray(extra_scale)

    def residual(values, extras):
        trial = dataclasses.replace(model, **values)
        return residual_of_model(trial, extras)

    r0 = residual({}, extra)
    columns = []
    for name in names:
        h = _JACOBIAN_STEP * scale[name]
        plus = residual({name: base[name] + h}, extra)
        minus = residual({name: base[name] - h}, extra)
        columns.append((plus - minus) / (2.0 * h))
    for index in range(extra.size):
        h = _JACOBIAN_STEP * extra_scale[index]
        step = np.zeros(extra.size)
        step[index] = h
        columns.append((residual({}, extra + step) - residual({}, extra - step)) / (2.0 * h))
    jacobian = np.column_stack(columns)
    n_params = jacobian.shape[1]
    dof = r0.size - n_params
    if dof <= 0:
        return {}
    inflation = max(float(points_per_independent), 1.0)
    try:
        bread = np.linalg.pinv(jacobian.T @ jacobian)
    except np.linalg.LinAlgError:
        return {}
    if not robust:
        covariance = float(r0 @ r0) / dof * inflation * bread
    else:
        meat = jacobian.T @ (jacobian * (r0**2 * (r0.size / dof))[:, None])
        covariance = inflation * bread @ meat @ bread
    errors = np.sqrt(np.clip(np.diag(covariance), 0.0, None))
    return {name: float(e) for name, e in zip(names, errors[: len(names)], strict=True)}


def _advance(
    structure: str,
    fixed: Mapping[str, float],
    shifted_residual_of: Callable,
    values: Mapping[str, float],
    shift_s: float,
    search_s: float,
    t_range_s: tuple[float, float],
):
    """The advance the data ask for, when the best dead time is 0.

    ``shifted_residual_of`` is the residual of the same fit with the output delayed by
    ``shift_s``; the dead time is searched in [shift − search, shift] from the fit's other
    parameters. Returns (advance [s], values of the leading fit) or (0.0, None).
    """
    if search_s <= 0 or "dead_time_s" in fixed or values["dead_time_s"] > _ADVANCE_FLOOR * search_s:
        return 0.0, None
    param = _Parametrisation(structure, (shift_s - search_s, shift_s), fixed)
    on_time = {**values, "dead_time_s": shift_s}
    leading = {**values, "dead_time_s": shift_s - 0.05 * search_s}
    base_cost = _cost(shifted_residual_of, on_time)
    if _cost(shifted_residual_of, leading) >= base_cost:  # the residual does not fall that way
        return 0.0, None
    lower, upper = param.bounds(*t_range_s)
    found = _local_search(param, shifted_residual_of, leading, lower, upper)
    advance = shift_s - found["dead_time_s"]
    if advance < _ADVANCE_FLOOR * search_s or _cost(shifted_residual_of, found) >= base_cost:
        return 0.0, None
    return float(advance), found


def fit_time_response(
    u,
    y,
    dt_s: float,
    structure: str = "lag",
    hold: str = "zoh",
    max_dead_time_s: float | None = None,
    fixed: Mapping[str, float] | None = None,
    time_constant_range_s: tuple[float, float] | None = None,
    advance_search_s: float | None = None,
) -> ModelFit:
    """Fit a model to a response by exact simulation on the recorded input (TR-238 App. 1).

    Minimises Σ (y_k − y₀ − ŷ_k)² over the model parameters and the offset y₀, where ŷ is the
    model's exact sampled response (:func:`pipeline.analysis.identify.discrete.simulate`) to the
    recorded input.

    Parameters
    ----------
    u : array_like
        Recorded input [input unit], starting from steady state.
    y : array_like
        Recorded output, same length [output unit].
    dt_s : float
        Sampling interval [s].
    structure : str, optional
        Model structure (:data:`STRUCTURES`).
    hold : {"zoh", "foh"}, optional
        Input reconstruction between samples.
    max_dead_time_s : float, optional
        Upper bound of the dead time [s]; 0 fixes it at 0. Default 10 samples.
    fixed : Mapping[str, float], optional
        Parameters held at given values: ``time_constant_s``, ``second_time_constant_s``,
        ``dead_time_s`` (TR-238 took T_E from speed and τ from the random-signal method when
        fitting the lead of the other outputs).
    time_constant_range_s : (float, float), optional
        Search range of T [s]. Default (Δ/5, record length).
    advance_search_s : float, optional
        When the fitted dead time is 0: how far ahead of the input the output is looked for
        (:attr:`ModelFit.advance_s`; at most one sample, zero-order hold) [s]. Default one
        sample; 0: no look.

    Returns
    -------
    ModelFit
        ``domain="time"``; ``rms_relative`` relative to the RMS output deviation.
    """
    u, y = _checks.record(u, "u"), _checks.record(y, "y")
    if u.size != y.size:
        raise ValueError(f"u and y must have the same length, got {u.size} and {y.size}")
    if u.size < 8:
        raise ValueError(f"u: need at least 8 samples, got {u.size}")
    dt_s = _checks.positive(dt_s, "dt_s")
    hold = _checks.hold(hold)
    if np.ptp(u) == 0:
        raise ValueError("u: the input does not change, nothing to identify")
    max_dead = (
        10 * dt_s
        if max_dead_time_s is None
        else _checks.non_negative(max_dead_time_s, "max_dead_time_s")
    )
    search = _advance_span(advance_search_s, dt_s, hold)
    fixed = dict(fixed or {})
    param = _Parametrisation(structure, (0.0, max_dead), fixed)
    t_min, t_max = time_constant_range_s or (dt_s / 5.0, u.size * dt_s)
    ones = np.ones_like(y)
    deviation = u - u[0]

    def residual_for(target):
        def residual_of(values):
            columns = _lead_coefficients(
                [
                    scipy.signal.lfilter(*discrete_filter(b, dt_s, hold), deviation)
                    for b in param.bases(values)
                ]
            )
            design = np.column_stack([*columns, ones])
            coefficients = _linear_least_squares(design, target)
            return target - design @ coefficients, (values, coefficients)

        return residual_of

    residual_of = residual_for(y)
    t_grid = np.geomspace(max(t_min, dt_s / 2), t_max / 3, 8)
    # the residual is sharp in the dead time: a grid of half samples
    dead_grid = np.linspace(0.0, max_dead, int(np.clip(np.ceil(2 * max_dead / dt_s), 1, 40)) + 1)
    # a recorded response has one basin: two local searches suffice
    snap = dt_s if (hold == "zoh" and param.has_lead and not param.has_second) else None
    values, (_, coefficients) = _optimise(
        param, residual_of, t_min, t_max, t_grid, dead_grid, n_starts=2, snap_dead_s=snap
    )
    model = param.model(values, coefficients[:-1])
    residual, _ = residual_of(values)
    rms = float(np.sqrt(np.mean(residual**2)))
    scale = float(np.sqrt(np.mean((y - coefficients[-1]) ** 2)))

    def relative(rms_value):
        return rms_value / scale if scale > 0 else math.inf

    # the output one sample later: a dead time below one sample there is an advance here
    delayed = np.concatenate(([y[0]], y[:-1]))
    advance, leading = _advance(
        structure, fixed, residual_for(delayed), values, dt_s, search, (t_min, t_max)
    )
    advance_rms = None
    if leading is not None:
        residual_leading, _ = residual_for(delayed)(leading)
        advance_rms = relative(float(np.sqrt(np.mean(residual_leading**2))))

    def residual_of_model(trial, extras):
        return y - extras[0] - simulate(trial, u, dt_s, hold)

    errors = _standard_errors(
        residual_of_model,
        model,
        param,
        extra=np.array([coefficients[-1]]),
        extra_scale=np.array([max(scale, abs(coefficients[-1]) * 1e-6, 1e-12)]),
        dead_held=snap is not None,
    )
    return ModelFit(
        model=model,
        rms_residual=rms,
        rms_relative=relative(rms),
        offset=float(coefficients[-1] + 0.0),
        n_points=int(u.size),
        domain="time",
        alternatives={structure: relative(rms)},
        reason="structure given",
        advance_s=advance,
        advance_rms_relative=advance_rms,
        standard_errors=errors,
    )


def _advance_span(value, dt_s: float | None, hold: str) -> float:
    """The advance search span: default one sample; a held input allows less than one sample."""
    if dt_s is None:
        return 0.0 if value is None else _checks.non_negative(value, "advance_search_s")
    span = dt_s if value is None else _checks.non_negative(value, "advance_search_s")
    if hold != "zoh":  # the output one sample later is the same test only for a held input
        return 0.0
    return min(span, 0.999 * dt_s)


def fit_frequency_response(
    f_hz,
    response,
    structure: str = "lag",
    weights=None,
    dt_s: float | None = None,
    hold: str = "zoh",
    max_dead_time_s: float | None = None,
    fixed: Mapping[str, float] | None = None,
    advance_search_s: float | None = None,
) -> ModelFit:
    """Fit a model to a measured complex frequency response.

    Minimises Σ w_i² |(H_i − Ĝ(f_i)) / H_i|² (relative complex error), the gain and lead by
    linear least squares for each (T, T₂, τ).

    Parameters
    ----------
    f_hz : array_like
        Frequencies, > 0 [Hz].
    response : array_like
        Measured complex response H(f) [output unit per input unit].
    structure : str, optional
        Model structure (:data:`STRUCTURES`).
    weights : array_like, optional
        Non-negative weights w_i, e.g. 1 / (relative standard error) [-]. Default 1.
    dt_s : float, optional
        If given, the model's exact discrete-time response at this sampling interval and
        ``hold`` is fitted (for responses estimated from sampled records with a sampled input);
        otherwise the continuous G(j2πf) [s].
    hold : {"zoh", "foh"}, optional
        Input reconstruction for the discrete-time response.
    max_dead_time_s : float, optional
        Upper bound of the dead time [s]; default a period of the highest frequency.
    fixed : Mapping[str, float], optional
        Parameters held at given values (as in :func:`fit_time_response`).
    advance_search_s : float, optional
        When the fitted dead time is 0: how far ahead of the input the output is looked for
        (:attr:`ModelFit.advance_s`) [s]. Default: one sample with ``dt_s`` (at most), none for
        the continuous response; 0: no look.

    Returns
    -------
    ModelFit
        ``domain="frequency"``; residuals are relative complex errors.
    """
    f_hz = _checks.record(f_hz, "f_hz")
    response = np.asarray(response, dtype=complex).ravel()
    if response.size != f_hz.size:
        raise ValueError(f"response must have one value per frequency, got {response.size}")
    if np.any(f_hz <= 0):
        raise ValueError("f_hz: frequencies must be > 0")
    if np.any(~np.isfinite(response)) or np.any(response == 0):
        raise ValueError("response: must be finite and non-zero")
    if f_hz.size < 3:
        raise ValueError(f"f_hz: need at least 3 frequencies, got {f_hz.size}")
    weights = np.ones_like(f_hz) if weights is None else _checks.record(weights, "weights")
    if weights.size != f_hz.size or np.any(weights < 0):
        raise ValueError("weights: one non-negative value per frequency")
    hold = _checks.hold(hold)
    if dt_s is not None:
        dt_s = _checks.positive(dt_s, "dt_s")
    f_max = float(f_hz.max())
    max_dead = (
        1.0 / f_max
        if max_dead_time_s is None
        else _checks.non_negative(max_dead_time_s, "max_dead_time_s")
    )
    search = _advance_span(advance_search_s, dt_s, hold)
    # the output delayed by one sample (sampled response) or by the span itself (continuous)
    shift = search if dt_s is None else dt_s
    param = _Parametrisation(structure, (0.0, max_dead), fixed or {})
    feedthrough = param.has_lead and not param.has_second
    return _fit_complex(
        param,
        lambda model: model.frequency_response(f_hz, dt_s, hold),
        response,
        weights,
        float(f_hz.min()),
        f_max,
        snap_dead_s=dt_s if (dt_s is not None and hold == "zoh" and feedthrough) else None,
        advance=(response * np.exp(-2j * np.pi * f_hz * shift), shift, search),
    )


def _fit_complex(
    param,
    basis_response,
    target,
    weights,
    f_min_hz,
    f_max_hz,
    snap_dead_s=None,
    advance=None,
    points_per_independent=1.0,
    robust=False,
) -> ModelFit:
    """Relative complex least squares Σ wᵢ² |(Hᵢ − Σ c_j B_j,ᵢ)/Hᵢ|² over the bases' parameters.

    ``basis_response(model)`` returns a basis model's complex values at the target's points.
    ``advance``: (the target with the output delayed by D, D [s], search span S [s]) for the
    advance check, or None.
    """
    scale = weights / np.abs(target)

    def residual_for(values_target):
        stacked = np.concatenate([(values_target * scale).real, (values_target * scale).imag])

        def residual_of(values):
            columns = _lead_coefficients([basis_response(b) for b in param.bases(values)])
            design = np.column_stack(
                [np.concatenate([(c * scale).real, (c * scale).imag]) for c in columns]
            )
            coefficients = _linear_least_squares(design, stacked)
            return stacked - design @ coefficients, (values, coefficients)

        return residual_of

    residual_of = residual_for(target)
    t_min = 0.02 / (2 * np.pi * f_max_hz)
    t_max = 50.0 / (2 * np.pi * f_min_hz)
    t_grid = np.geomspace(0.2 / (2 * np.pi * f_max_hz), 5.0 / (2 * np.pi * f_min_hz), 12)
    # the phase at f_max turns by 2π f_max τ: a grid of 1/20 cycle there
    low, high = param.min_dead_time_s, param.max_dead_time_s
    dead_grid = np.linspace(
        low, high, int(np.clip(np.ceil(20 * (high - low) * f_max_hz), 1, 40)) + 1
    )
    values, (_, coefficients) = _optimise(
        param, residual_of, t_min, t_max, t_grid, dead_grid, snap_dead_s=snap_dead_s
    )
    model = param.model(values, coefficients)
    residual, _ = residual_of(values)
    used = weights > 0
    norm = max(np.sum(weights[used] ** 2), 1e-300)
    rms = float(np.sqrt(np.sum(residual**2) / norm))
    advance_s, advance_rms = 0.0, None
    if advance is not None:
        shifted_target, shift_s, search_s = advance
        shifted = residual_for(shifted_target)
        advance_s, leading = _advance(
            param.structure, param.fixed, shifted, values, shift_s, search_s, (t_min, t_max)
        )
        if leading is not None:
            advance_rms = float(np.sqrt(_cost(shifted, leading) / norm))

    def residual_of_model(trial, extras):
        difference = (target - basis_response(trial)) * scale
        return np.concatenate([difference.real, difference.imag])[np.concatenate([used, used])]

    errors = _standard_errors(
        residual_of_model,
        model,
        param,
        points_per_independent=points_per_independent,
        dead_held=snap_dead_s is not None,
        robust=robust,
    )
    return ModelFit(
        model=model,
        rms_residual=rms,
        rms_relative=rms,
        offset=0.0,
        n_points=int(np.count_nonzero(used)),
        domain="frequency",
        alternatives={param.structure: rms},
        reason="structure given",
        advance_s=advance_s,
        advance_rms_relative=advance_rms,
        standard_errors=errors,
    )


def select_structure(
    fits: Mapping[str, ModelFit],
    simple: str,
    rich: str,
    resolution_s: float,
    improvement: float = 0.5,
    exact_floor: float = 1e-6,
) -> ModelFit:
    """Choose between a first-order structure and its second-order extension by the data.

    The richer model is chosen when it at least halves the relative residual (``improvement``),
    its second lag is resolvable (T₂ ≥ ``resolution_s``) and the simple model is not already
    exact to ``exact_floor``.

    Parameters
    ----------
    fits : Mapping[str, ModelFit]
        Fits of both structures.
    simple, rich : str
        Names of the two structures in ``fits`` (e.g. ``"lag"``, ``"lag2"``).
    resolution_s : float
        Smallest second lag the data can resolve, e.g. half a sample [s].
    improvement : float, optional
        Required factor on the relative residual: rich ≤ improvement × simple [-].
    exact_floor : float, optional
        Relative residual below which the simple model counts as exact [-].

    Returns
    -------
    ModelFit
        The chosen fit, with ``alternatives`` holding both residuals and ``reason`` the choice.
    """
    for name in (simple, rich):
        if name not in fits:
            raise ValueError(f"fits: missing structure {name!r}; have {sorted(fits)}")
    a, b = fits[simple], fits[rich]
    alternatives = {simple: a.rms_relative, rich: b.rms_relative}
    t2 = b.model.second_time_constant_s
    if a.rms_relative <= exact_floor:
        chosen, reason = a, f"{simple}: already exact (relative residual {a.rms_relative:.2g})"
    elif b.rms_relative > improvement * a.rms_relative:
        chosen, reason = (
            a,
            (
                f"{simple}: {rich} lowers the relative residual only from {a.rms_relative:.3g} "
                f"to {b.rms_relative:.3g}"
            ),
        )
    elif t2 < resolution_s:
        chosen, reason = a, f"{simple}: {rich}'s second lag {t2:.3g} s is below the resolution"
    else:
        chosen, reason = (
            b,
            (
                f"{rich}: relative residual {b.rms_relative:.3g} against {a.rms_relative:.3g} for "
                f"{simple}; second lag {t2:.3g} s"
            ),
        )
    return dataclasses.replace(chosen, alternatives=alternatives, reason=reason)
