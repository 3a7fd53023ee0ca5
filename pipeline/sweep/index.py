"""The sweep index (one row per case), coverage of confidence intervals, and report figures.

Private helper of :mod:`pipeline.sweep` (public names re-exported there). Pure functions of
data except :func:`case_numbers`, which reads one run folder.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
import scipy.stats

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: Lists of at most this many numbers in summary.json become one column per element.
MAX_LIST_COLUMNS = 8
#: Spectra columns picked at each configured FRF frequency.
FRF_QUANTITIES = ("gain", "phase_rad", "coherency", "rel_error")
#: Statuses of cases with results.
OK_STATUSES = ("ok", "skipped-ok")

_UNITS = {
    "_mps2": "m/s²",
    "_mps": "m/s",
    "_radps": "rad/s",
    "_radpm": "rad/m",
    "_rad": "rad",
    "_deg": "deg",
    "_hz": "Hz",
    "_rpm": "rpm",
    "_kg": "kg",
    "_pa": "Pa",
    "_n": "N",
    "_m": "m",
    "_s": "s",
}
_NAMED_UNITS = {"gain": "(m/s²)/(m/s)", "coherency": "-", "rel_error": "-", "phase_rad": "rad"}


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def flatten_summary(summary: Mapping[str, Any], prefix: str = "") -> dict[str, float]:
    """Every numeric scalar of a (nested) summary, keyed by its dotted path.

    Short lists of numbers (at most :data:`MAX_LIST_COLUMNS`) give one entry per element,
    ``key[i]`` (e.g. ``slope.ci95[0]``, ``slope.ci95[1]``). Strings, booleans, ``None`` and
    longer lists are left out.

    Parameters
    ----------
    summary : mapping
        Parsed ``summary.json``.
    prefix : str
        Dotted path of ``summary`` itself [-].

    Returns
    -------
    dict
        Dotted path -> float.
    """
    flat: dict[str, float] = {}
    for key, value in summary.items():
        path = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, Mapping):
            flat.update(flatten_summary(value, path))
        elif _number(value):
            flat[path] = float(value)
        elif (
            isinstance(value, list | tuple)
            and 0 < len(value) <= MAX_LIST_COLUMNS
            and all(_number(v) for v in value)
        ):
            flat.update({f"{path}[{i}]": float(v) for i, v in enumerate(value)})
    return flat


def frf_column(quantity: str, f_hz: float) -> str:
    """Index column of a spectra quantity picked at a frequency, e.g. ``frf.gain@2hz``.

    Parameters
    ----------
    quantity : str
        Column of ``spectra.parquet`` [-].
    f_hz : float
        Requested frequency [Hz].
    """
    return f"frf.{quantity}@{f_hz:g}hz"


def pick_frf(spectra: pd.DataFrame, frequencies_hz: Sequence[float]) -> dict[str, float]:
    """Gain, phase, coherency and R(f) at the spectral line nearest each frequency.

    The nearest line is used, not an interpolation: the estimates of neighbouring lines are
    correlated, and a picked line is one estimate with known statistics. ``frf.f_hz@…`` holds
    the frequency of the line. Frequencies outside the table, and absent columns, are left out.

    Parameters
    ----------
    spectra : pandas.DataFrame
        A run folder's ``spectra.parquet`` (columns ``f_hz`` and any of
        :data:`FRF_QUANTITIES`).
    frequencies_hz : sequence of float
        Frequencies to pick at [Hz].

    Returns
    -------
    dict
        Column name (:func:`frf_column`) -> value.
    """
    if "f_hz" not in spectra or spectra.empty:
        return {}
    f_line_hz = spectra["f_hz"].to_numpy(dtype=float)
    step_hz = float(np.median(np.diff(f_line_hz))) if f_line_hz.size > 1 else 0.0
    picked: dict[str, float] = {}
    for f_hz in frequencies_hz:
        nearest = int(np.argmin(np.abs(f_line_hz - f_hz)))
        if abs(f_line_hz[nearest] - f_hz) > max(step_hz, 1e-12):
            continue  # beyond the estimated band
        picked[frf_column("f_hz", f_hz)] = float(f_line_hz[nearest])
        for quantity in FRF_QUANTITIES:
            if quantity in spectra:
                picked[frf_column(quantity, f_hz)] = float(spectra[quantity].iloc[nearest])
    return picked


def case_numbers(run_dir: Path, frequencies_hz: Sequence[float]) -> dict[str, float]:
    """Flattened summary numbers and FRF picks of one run folder.

    Parameters
    ----------
    run_dir : pathlib.Path
        A run folder (``summary.json``; ``spectra.parquet`` if present).
    frequencies_hz : sequence of float
        FRF frequencies [Hz].
    """
    numbers = flatten_summary(json.loads((run_dir / "summary.json").read_text(encoding="utf-8")))
    spectra_path = run_dir / "spectra.parquet"
    if frequencies_hz and spectra_path.is_file():
        numbers.update(pick_frf(pd.read_parquet(spectra_path), frequencies_hz))
    return numbers


def tidy_columns(frame: pd.DataFrame) -> pd.DataFrame:
    """Make object columns Parquet-safe: nested values as JSON text, mixed types as text.

    Parameters
    ----------
    frame : pandas.DataFrame
        Table to convert (not modified).

    Returns
    -------
    pandas.DataFrame
        A copy whose object columns hold one scalar type each.
    """
    frame = frame.copy()
    for column in frame.columns:
        values = frame[column]
        if not pd.api.types.is_object_dtype(values):
            continue
        kinds = {
            type(v)
            for v in values
            if v is not None and not (isinstance(v, float) and math.isnan(v))
        }
        if any(k in (list, tuple, dict) for k in kinds):
            frame[column] = [
                json.dumps(v, sort_keys=True) if isinstance(v, list | tuple | dict) else v
                for v in values
            ]
            kinds = {str}
        if len(kinds - {int, float}) > 0 and len(kinds) > 1:
            frame[column] = [None if v is None else str(v) for v in values]
    return frame


# -- coverage --------------------------------------------------------------------------------------
def _interval_columns(index: pd.DataFrame, name: str) -> tuple[np.ndarray, np.ndarray] | None:
    if f"{name}[0]" in index and f"{name}[1]" in index:
        return index[f"{name}[0]"].to_numpy(float), index[f"{name}[1]"].to_numpy(float)
    if name in index:  # an un-flattened column of pairs
        pairs = [
            v if isinstance(v, list | tuple | np.ndarray) and len(v) == 2 else (np.nan, np.nan)
            for v in index[name]
        ]
        pairs_array = np.asarray(pairs, dtype=float).reshape(-1, 2)
        return pairs_array[:, 0], pairs_array[:, 1]
    return None


def _coverage_row(quantity: str, covered: np.ndarray, nominal: float, undefined: int) -> dict:
    n = int(covered.size)
    k = int(covered.sum())
    if n:
        interval = scipy.stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="exact")
        lo, hi = float(interval.low), float(interval.high)
    else:
        lo = hi = math.nan
    return {
        "quantity": quantity,
        "nominal": nominal,
        "n_records": n,
        "n_covered": k,
        "n_undefined": undefined,
        "coverage": k / n if n else math.nan,
        "coverage_lo": lo,
        "coverage_hi": hi,
        "consistent": bool(n and lo <= nominal <= hi),
    }


def coverage_table(
    index: pd.DataFrame,
    truth_slope: float = -5.0 / 3.0,
    true_response: Mapping[float, complex] | None = None,
    confidence: float = 0.95,
) -> pd.DataFrame:
    """How often the per-record intervals of a sweep cover the truth.

    Reads the index columns ``slope.ci95[0]``, ``slope.ci95[1]`` (the 95 % interval of the
    spectral slope n) and, for each frequency f of ``true_response``, ``frf.gain@<f>hz``,
    ``frf.rel_error@<f>hz`` and, if present, ``frf.phase_rad@<f>hz``. The Goodman region of
    R(f) is the disc |H − Â| ≤ R·|Â| in the complex plane (joint gain and phase); without the
    phase column only the gain band |Â|(1 ± R) is checked. Records where R is undefined
    (coherency below the no-coherence threshold: the region is unbounded) are counted in
    ``n_undefined`` and left out. Only cases with status ``ok`` or ``skipped-ok`` count.

    Parameters
    ----------
    index : pandas.DataFrame
        The sweep index (:func:`pipeline.sweep.run_sweep` or ``index.parquet``).
    truth_slope : float
        True spectral slope n [-].
    true_response : mapping of float to complex, optional
        True frequency response H(f) of acceleration to gust by frequency [Hz -> (m/s²)/(m/s)].
    confidence : float
        Nominal level δ of the R(f) regions (the scenario's ``analysis.spectral.confidence``) [-].

    Returns
    -------
    pandas.DataFrame
        One row per checked quantity: ``quantity, nominal, n_records, n_covered, n_undefined,
        coverage, coverage_lo, coverage_hi`` (exact 95 % Clopper–Pearson interval of the
        coverage) and ``consistent`` (the nominal rate lies inside that interval). Empty when
        no interval columns exist yet.
    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    if "status" in index:
        index = index[index["status"].isin(OK_STATUSES)]
    rows = []
    bounds = _interval_columns(index, "slope.ci95")
    if bounds is not None:
        lo, hi = bounds
        usable = np.isfinite(lo) & np.isfinite(hi)
        covered = (lo[usable] <= truth_slope) & (truth_slope <= hi[usable])
        rows.append(_coverage_row("slope.ci95", covered, 0.95, int((~usable).sum())))
    for f_hz, response in (true_response or {}).items():
        gain_col, r_col = frf_column("gain", f_hz), frf_column("rel_error", f_hz)
        if gain_col not in index or r_col not in index:
            continue
        gain = index[gain_col].to_numpy(float)
        rel_error = index[r_col].to_numpy(float)
        phase_col = frf_column("phase_rad", f_hz)
        usable = np.isfinite(gain) & np.isfinite(rel_error)
        truth = complex(response)
        if phase_col in index:
            estimate = gain * np.exp(1j * index[phase_col].to_numpy(float))
            inside = np.abs(truth - estimate) <= rel_error * gain
            label = f"R(f)@{f_hz:g}hz"
        else:
            inside = np.abs(np.abs(truth) - gain) <= rel_error * gain
            label = f"R(f)@{f_hz:g}hz gain"
        rows.append(_coverage_row(label, inside[usable], confidence, int((~usable).sum())))
    columns = list(_coverage_row("", np.zeros(0, bool), 0.0, 0))
    return pd.DataFrame(rows, columns=columns)


# -- report ----------------------------------------------------------------------------------------
def unit_of(column: str) -> str:
    """Unit of an index column from its name, e.g. ``'m/s'`` for ``flight.tas_mps``.

    The unit comes from the name suffix of the innermost dotted part that has one
    (``counting.sigma_mps.level_crossing`` is in m/s); FRF quantities have their own; ``-``
    when the name carries no unit.

    Parameters
    ----------
    column : str
        Index column name [-].
    """
    parts = [re.sub(r"(\[\d+\]|@.*)$", "", part) for part in column.split(".")]
    if column.startswith("frf.") and parts[-1] in _NAMED_UNITS:
        return _NAMED_UNITS[parts[-1]]
    for part in reversed(parts):
        for suffix, unit in _UNITS.items():
            if part.endswith(suffix):
                return unit
    return "-"


def unit_label(column: str) -> str:
    """Axis label of an index column with its unit, e.g. ``'flight.tas_mps [m/s]'``.

    Parameters
    ----------
    column : str
        Index column name [-].
    """
    return f"{column} [{unit_of(column)}]"


_PREFERRED = (
    "slope.slope",
    "counting.sigma_mps",
    "gust.sigma_w_true_mps",
    "frf.gain@",
    "frf.coherency@",
    "response.peak_accel_up_true_mps2",
)
_NOT_RESULTS = ("case_index", "case_wall_time_s", "wall_time_s.", "trim.", "stations_m.", "seed")


def default_report_columns(
    index: pd.DataFrame, parameters: Sequence[str], limit: int = 6
) -> list[str]:
    """Summary columns worth plotting: numeric, varying, results rather than settings.

    Parameters
    ----------
    index : pandas.DataFrame
        Sweep index.
    parameters : sequence of str
        Swept parameter columns (not plotted as results).
    limit : int
        Most columns returned [-].
    """
    numeric = [
        c
        for c in index.columns
        if c not in parameters
        and pd.api.types.is_numeric_dtype(index[c])
        and not any(c.startswith(p) for p in _NOT_RESULTS)
        and index[c].nunique(dropna=True) > 1
    ]
    preferred = [c for p in _PREFERRED for c in numeric if c.startswith(p)]
    ordered = list(dict.fromkeys([*preferred, *numeric]))
    return ordered[:limit]


def plot_against_axis(
    index: pd.DataFrame,
    axis: str,
    columns: Sequence[str],
    is_seed: bool | None = None,
    references: Mapping[str, float] | None = None,
) -> Figure:
    """Summary numbers against one swept axis, one panel per number.

    Every case with results is a point; the other axes' values spread vertically. A seed axis
    (no physical order) is shown as histograms of the numbers instead.

    Parameters
    ----------
    index : pandas.DataFrame
        Sweep index.
    axis : str
        Swept parameter column [-].
    columns : sequence of str
        Index columns to plot [-].
    is_seed : bool, optional
        Plot histograms; default: when ``axis == "seed"``.
    references : mapping of str to float, optional
        A true value to mark (dashed) by column, e.g. ``{"slope.slope": -5/3}`` [column unit].

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not shown, not attached to pyplot).
    """
    if axis not in index:
        raise ValueError(f"axis must be a column of the index, got {axis!r}")
    if not columns:
        raise ValueError("columns must name at least one index column")
    missing = [c for c in columns if c not in index]
    if missing:
        raise ValueError(f"columns not in the index: {', '.join(missing)}")
    is_seed = axis == "seed" if is_seed is None else is_seed
    rows = index[index["status"].isin(OK_STATUSES)] if "status" in index else index
    from matplotlib.figure import Figure  # only to draw: a sweep without --report never does

    figure = Figure(figsize=(6.4, 2.2 * len(columns) + 0.6), layout="constrained")
    panels = figure.subplots(len(columns), 1, squeeze=False)[:, 0]
    x = rows[axis]
    categorical = not pd.api.types.is_numeric_dtype(x)
    for number, (panel, column) in enumerate(zip(panels, columns, strict=True)):
        y = rows[column].to_numpy(float)
        panel.set_title(column, loc="left", fontsize="small")
        if is_seed:
            finite = y[np.isfinite(y)]
            panel.hist(finite, bins=max(5, min(40, int(np.sqrt(finite.size)) + 1)), color="C0")
            panel.set_xlabel(f"[{unit_of(column)}]")
            panel.set_ylabel("cases [-]")
            if finite.size:
                panel.axvline(float(np.mean(finite)), color="k", lw=1, label="mean")
        elif categorical:
            levels = list(dict.fromkeys(x.astype(str)))
            positions = [levels.index(v) for v in x.astype(str)]
            panel.plot(positions, y, "o", ms=4, label="case")
            panel.set_xticks(range(len(levels)), levels)
            panel.set_xlabel(unit_label(axis))
            panel.set_ylabel(f"[{unit_of(column)}]")
        else:
            panel.plot(x.to_numpy(float), y, "o", ms=4, label="case")
            means = rows.groupby(axis)[column].mean()
            panel.plot(
                means.index.to_numpy(float),
                means.to_numpy(float),
                "-",
                color="C1",
                lw=1,
                label="mean",
            )
            panel.set_xlabel(unit_label(axis))
            panel.set_ylabel(f"[{unit_of(column)}]")
        if references and column in references:
            mark = panel.axvline if is_seed else panel.axhline
            mark(float(references[column]), color="C3", ls="--", lw=1, label="truth")
        if number == 0 and panel.get_legend_handles_labels()[0]:
            panel.legend(loc="best", fontsize="small")
        panel.grid(True, alpha=0.3)
    figure.suptitle(f"{len(rows)} cases against {axis}")
    return figure
