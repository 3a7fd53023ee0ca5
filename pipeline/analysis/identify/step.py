"""(b) The step method: every step of a record fitted on its recorded input (TR-238 §5.2).

Steps up and back down, down and back up; each segment from a little before a step to the next
is fitted separately (:func:`pipeline.analysis.identify.fit.fit_time_response`: the model
simulated exactly on the recorded input), so that acceleration and deceleration, and the
scatter between steps, show.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from pipeline.analysis.identify import _checks
from pipeline.analysis.identify.fit import ModelFit, fit_time_response, select_structure
from pipeline.analysis.identify.model import TransferModel

__all__ = ["StepAnalysis", "StepFit", "fit_steps", "step_segments"]

_PARAMETERS = ("gain", "time_constant_s", "lead", "second_time_constant_s", "dead_time_s")


def step_segments(u, min_change: float | None = None) -> list[tuple[int, int, str]]:
    """Locate the steps of a recorded input: (first sample after the step, end, direction).

    Parameters
    ----------
    u : array_like
        Recorded input [input unit].
    min_change : float, optional
        Smallest sample-to-sample change that counts as a step [input unit]; default 10 % of
        the input's range.

    Returns
    -------
    list of (int, int, str)
        Index of the first sample at the new level, index one past the segment's end (the
        next step or the record's end), and ``"up"`` or ``"down"``.
    """
    u = _checks.record(u, "u")
    change = np.diff(u)
    threshold = (
        0.1 * np.ptp(u) if min_change is None else _checks.positive(min_change, "min_change")
    )
    if threshold == 0:
        return []
    jumps = np.flatnonzero(np.abs(change) >= threshold) + 1
    ends = np.append(jumps[1:], u.size)
    return [
        (int(j), int(e), "up" if change[j - 1] > 0 else "down")
        for j, e in zip(jumps, ends, strict=True)
    ]


@dataclass(frozen=True)
class StepFit:
    """One fitted step: direction, timing, amplitude and the model fit."""

    direction: str
    start_s: float
    amplitude: float
    fit: ModelFit

    def to_dict(self) -> dict:
        """Plain dict."""
        return {
            "direction": self.direction,
            "start_s": self.start_s,
            "amplitude": self.amplitude,
            **self.fit.to_dict(),
        }


@dataclass(frozen=True)
class StepAnalysis:
    """Step-response fits of one output, each step separately (TR-238 §5.2).

    Attributes
    ----------
    steps : tuple of StepFit
        Every step in the record, in order.
    """

    steps: tuple[StepFit, ...]

    def by_direction(self, direction: str) -> list[StepFit]:
        """Fits of the ``"up"`` (acceleration) or ``"down"`` (deceleration) steps.

        Parameters
        ----------
        direction : str
            ``"up"`` or ``"down"``.
        """
        return [s for s in self.steps if s.direction == direction]

    def mean(self, parameter: str, direction: str | None = None) -> float:
        """Mean of a model parameter over the steps (of one direction) [its unit].

        Parameters
        ----------
        parameter : str
            Model parameter, e.g. ``"time_constant_s"``.
        direction : str, optional
            ``"up"`` or ``"down"``; None: all steps.
        """
        chosen = self.steps if direction is None else self.by_direction(direction)
        values = [getattr(s.fit.model, parameter) for s in chosen]
        return float(np.mean(values)) if values else math.nan

    def standard_error(self, parameter: str, direction: str | None = None) -> float:
        """1σ standard error of :meth:`mean`: the steps' own errors combined [its unit].

        NaN where a step's fit has none for the parameter (held, or at a bound): 0 if every
        step held it.

        Parameters
        ----------
        parameter : str
            Model parameter, e.g. ``"time_constant_s"``.
        direction : str, optional
            ``"up"`` or ``"down"``; None: all steps.
        """
        chosen = self.steps if direction is None else self.by_direction(direction)
        if not chosen:
            return math.nan
        errors = [s.fit.standard_errors.get(parameter) for s in chosen]
        if all(e is None for e in errors):
            return 0.0
        if any(e is None for e in errors):
            return math.nan
        return float(math.sqrt(sum(e * e for e in errors)) / len(chosen))

    def spread(self, parameter: str) -> float:
        """(max − min) / |mean| of a parameter over all steps [-].

        Parameters
        ----------
        parameter : str
            Model parameter, e.g. ``"time_constant_s"``.
        """
        values = np.array([getattr(s.fit.model, parameter) for s in self.steps])
        if values.size == 0:
            return math.nan
        mean = np.mean(values)
        return float(np.ptp(values) / abs(mean)) if mean else math.inf

    def asymmetry(self, parameter: str) -> float:
        """(mean up − mean down) / mean of both [-]: acceleration against deceleration.

        Parameters
        ----------
        parameter : str
            Model parameter, e.g. ``"time_constant_s"``.
        """
        up, down = self.mean(parameter, "up"), self.mean(parameter, "down")
        mean = 0.5 * (up + down)
        return float((up - down) / mean) if mean else math.nan

    def model(self, direction: str | None = None) -> TransferModel:
        """The mean model: each parameter averaged over the steps (of one direction).

        Parameters
        ----------
        direction : str, optional
            ``"up"`` or ``"down"``; None: all steps.
        """
        chosen = self.steps if direction is None else self.by_direction(direction)
        if not chosen:
            raise ValueError(f"direction: no {direction or 'fitted'} steps in this record")
        return TransferModel(
            **{p: self.mean(p, direction) for p in _PARAMETERS},
            structure=chosen[0].fit.model.structure,
        )

    def to_control(
        self, direction: str | None = None, pade_order: int | None = None, name: str | None = None
    ):
        """The mean model as a python-control ``TransferFunction`` (:meth:`model`).

        Parameters
        ----------
        direction : str, optional
            ``"up"`` or ``"down"``; None: all steps.
        pade_order : int, optional
            Include the dead time as a Padé approximant of this order; None: attribute
            ``delay_s``.
        name : str, optional
            System name.
        """
        return self.model(direction).to_control(pade_order=pade_order, name=name)

    def summary(self) -> dict:
        """Means by direction, spread and asymmetry of gain, T, lead, T₂ and τ, the mean model's
        transfer function and the largest advance any step asked for."""
        out: dict = {p: self.mean(p) for p in _PARAMETERS}
        out["structure"] = self.steps[0].fit.model.structure if self.steps else None
        out["transfer_function"] = self.model().transfer_function() if self.steps else None
        out["advance_s"] = max((s.fit.advance_s for s in self.steps), default=0.0)
        out["standard_errors"] = {p: self.standard_error(p) for p in _PARAMETERS}
        out["by_direction"] = {
            d: {
                **{p: self.mean(p, d) for p in _PARAMETERS},
                "standard_errors": {p: self.standard_error(p, d) for p in _PARAMETERS},
            }
            for d in ("up", "down")
        }
        out["spread"] = {p: self.spread(p) for p in _PARAMETERS}
        out["asymmetry"] = {p: self.asymmetry(p) for p in _PARAMETERS}
        out["n_steps"] = len(self.steps)
        return out

    def to_pandas(self) -> pd.DataFrame:
        """One row per step."""
        rows = []
        for s in self.steps:
            row = s.to_dict()
            row.pop("alternatives")
            row.pop("transfer_function")
            for name, value in row.pop("standard_errors").items():
                row[f"se_{name}"] = value
            rows.append(row)
        return pd.DataFrame(rows)

    def plot(self):
        """Fitted T and gain of each step, acceleration and deceleration marked."""
        from matplotlib.figure import Figure

        figure = Figure(figsize=(7.0, 5.0), layout="constrained")
        ax_t, ax_k = figure.subplots(2, 1, sharex=True)
        for direction, marker in (("up", "^"), ("down", "v")):
            chosen = [(i, s) for i, s in enumerate(self.steps) if s.direction == direction]
            if not chosen:
                continue
            index = [i for i, _ in chosen]
            ax_t.plot(
                index, [s.fit.model.time_constant_s for _, s in chosen], marker, label=direction
            )
            ax_k.plot(index, [s.fit.model.gain for _, s in chosen], marker, label=direction)
        ax_t.set_ylabel("T [s]")
        ax_k.set_ylabel("gain K")
        ax_k.set_xlabel("step")
        ax_t.legend()
        for ax in (ax_t, ax_k):
            ax.grid(True, alpha=0.3)
        return figure


def fit_steps(
    u,
    y,
    dt_s: float,
    structure: str = "lag",
    candidates: tuple[str, str] | None = None,
    hold: str = "zoh",
    pre_samples: int = 5,
    max_dead_time_s: float | None = None,
    min_change: float | None = None,
    fixed: Mapping[str, float] | Sequence[Mapping[str, float]] | None = None,
    advance_search_s: float | None = None,
) -> StepAnalysis:
    """Fit every step of a record separately on its recorded input (TR-238 §5.2).

    Each segment runs from ``pre_samples`` before a step to the next step; the model is simulated
    from the steady state before the step.

    Parameters
    ----------
    u, y : array_like
        Recorded input and output [input unit], [output unit].
    dt_s : float
        Sampling interval [s].
    structure : str, optional
        Model structure when ``candidates`` is None.
    candidates : (str, str), optional
        (simple, rich) structures to choose between (:func:`select_structure`) on the first
        step; the other steps are fitted with the chosen one.
    hold : {"zoh", "foh"}, optional
        Input reconstruction between samples.
    pre_samples : int, optional
        Samples before each step included in its segment [-].
    max_dead_time_s : float, optional
        Dead-time bound [s].
    min_change : float, optional
        Step detection threshold (:func:`step_segments`) [input unit].
    fixed : Mapping[str, float] or sequence of them, optional
        Parameters held fixed, for every step or one mapping per step (TR-238 held each
        output's lag at the speed's lag of the same step).
    advance_search_s : float, optional
        How far ahead an output is looked for when a step's dead time is 0 [s] (see
        :func:`pipeline.analysis.identify.fit.fit_time_response`).

    Returns
    -------
    StepAnalysis
    """
    u, y = _checks.record(u, "u"), _checks.record(y, "y")
    if u.size != y.size:
        raise ValueError(f"u and y must have the same length, got {u.size} and {y.size}")
    pre_samples = int(pre_samples)
    if pre_samples < 1:
        raise ValueError(f"pre_samples must be >= 1, got {pre_samples}")
    fits = []
    segments = step_segments(u, min_change)
    if fixed is None or isinstance(fixed, Mapping):
        per_step = [fixed] * len(segments)
    else:
        per_step = list(fixed)
        if len(per_step) != len(segments):
            raise ValueError(f"fixed: {len(per_step)} mappings for {len(segments)} steps")
    for (start, end, direction), held in zip(segments, per_step, strict=True):
        kwargs = dict(
            hold=hold,
            max_dead_time_s=max_dead_time_s,
            fixed=held,
            advance_search_s=advance_search_s,
        )
        first = max(start - pre_samples, 0)
        segment_u, segment_y = u[first:end], y[first:end]
        if candidates is None:
            fit = fit_time_response(segment_u, segment_y, dt_s, structure, **kwargs)
        else:
            # the structure is chosen on the first step and kept for the others, so that the
            # steps' parameters compare like with like
            both = {
                c: fit_time_response(segment_u, segment_y, dt_s, c, **kwargs) for c in candidates
            }
            fit = select_structure(both, *candidates, resolution_s=0.5 * dt_s)
            candidates, structure = None, fit.model.structure
        fits.append(
            StepFit(
                direction=direction,
                start_s=float(start * dt_s),
                amplitude=float(u[start] - u[start - 1]),
                fit=fit,
            )
        )
    return StepAnalysis(steps=tuple(fits))
