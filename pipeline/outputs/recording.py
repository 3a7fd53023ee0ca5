"""rerun recording of a run: one quantity per panel, spectra drawn as static plots, the airplane.

The saved layout (blueprint) opens on an **Overview** tab that needs no click:

- time histories, each physical quantity in its own panel with its unit, the measurement beside
  the truth it measures: the reconstructed gust beside the true vane gust passed through the same
  drift filter (``w_gust_vane_ref_mps``), the vane angle beside the flow angle an ideal vane would
  read at the boom tip, the gyro beside the true pitch rate, the accelerometer beside the true CG
  acceleration (recorded, and as analysed: both drift-filtered); altitude and airspeed;
- the spectra of ``spectra.parquet`` as static log-log plots (``Spatial2DView``) with labelled
  axes, frequency in Hz: P_ww, P_aa, the gain with its bounds |Â|(1 ± R) and |Â|(1 ± R_total),
  the phase with ± asin R, the coherency and the bounds themselves. Static data show on any
  timeline (a plot against a frequency *timeline* stays blank while the viewer shows
  ``sim_time``). Rows with ``valid == False`` are not drawn as estimates: they appear as faint
  points labelled "not valid"; values outside their physical range (P ≤ 0, γ² outside [0, 1])
  are not drawn at all, and the panel's note counts them;
- the airplane in 3-D: a small mesh in its attitude with labelled body axes, the flight path, and
  the gust along the path as arrows (up red, down blue).

Further tabs hold the other airplane states, the gust along the airframe and the airframe's gust
hooks, any column the layout does not know (one panel each, unit from the name's suffix), and
notes on what each comparison is (and what was missing from the run folder).

Entity paths: ``/gust/…`` (true gusts, the reconstruction, the truth processed alike),
``/measured/…`` (instrument channels and the analysed acceleration), ``/truth/…`` (the airplane's
true states, the truth processed alike, the ideal vane reading), ``/airframe/…`` (gust hooks),
``/world/…`` (3-D), ``/spectra/<plot>/…`` (2-D plots), ``/notes``. Time series use the
``sim_time`` timeline (seconds from the record start), logged columnar (:func:`rerun.send_columns`).
"""

from __future__ import annotations

import math
from collections.abc import Collection
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

#: Recorder columns that are instrument outputs (or computed from them only).
MEASURED_COLUMNS = ("alpha_vane_rad", "q_radps", "accel_up_mps2")
#: Gust columns and their entity names.
GUST_COLUMNS = {
    "w_gust_true_mps": "gust/wing_true_mps",
    "w_gust_vane_true_mps": "gust/vane_true_mps",
    "w_gust_tail_true_mps": "gust/tail_true_mps",
    "w_gust_est_mps": "gust/reconstructed_mps",
}
#: Columns of the truth processed like the measurement (written by the measurement stage).
PROCESSED_TRUTH_COLUMNS = {
    "w_gust_vane_ref_mps": "gust/vane_true_processed_mps",
    "accel_up_ref_mps2": "truth/accel_up_ref_mps2",
}
#: Derived series the recording computes (entity path → what it is).
DERIVED_ENTITIES = {
    "gust/reconstruction_error_mps": "reconstructed − true vane gust (same processing) [m/s]",
    "truth/alpha_vane_ideal_rad": "(1 + ε) × true flow angle at the boom tip [rad]",
}
#: Spectra plots of the Overview and the ``spectra.parquet`` columns each draws.
SPECTRA_PLOTS = {
    "p_ww": ("p_ww",),
    "p_aa": ("p_aa",),
    "gain": ("gain", "rel_error", "rel_error_total", "io_ratio", "gain_reference"),
    "phase": ("phase_rad", "rel_error", "rel_error_total", "phase_reference_rad"),
    "coherency": ("coherency", "coherency_reference"),
    "bounds": ("rel_error", "rel_error_total"),
}
#: Airplane pose rate in the 3-D view (the time series keep the recorder rate) [Hz].
POSE_RATE_HZ = 25.0
#: Most points of the static flight path and arrows of the gust along it.
MAX_PATH_POINTS, MAX_GUST_ARROWS = 2000, 300
#: Length of a gust arrow per m/s of gust in the 3-D view [m/(m/s)].
GUST_ARROW_M_PER_MPS = 5.0

# colours (RGB): the truth blue, the measurement orange, differences red, references purple
TRUE, MEASURED, DIFFERENCE, REFERENCE = (31, 119, 180), (230, 110, 0), (214, 39, 40), (148, 103, 189)
PALETTE = ((31, 119, 180), (230, 110, 0), (44, 160, 44), (214, 39, 40), (148, 103, 189),
           (140, 86, 75), (227, 119, 194), (127, 127, 127))  # fmt: skip


def entity_path(column: str) -> str:
    """Entity path of a timeseries column.

    Parameters
    ----------
    column : str
        Column name of ``timeseries.parquet``.
    """
    if column in GUST_COLUMNS:
        return GUST_COLUMNS[column]
    if column in PROCESSED_TRUTH_COLUMNS:
        return PROCESSED_TRUTH_COLUMNS[column]
    if column.startswith("gust_hook_"):
        return f"airframe/{column}"
    if "gust" in column:  # airframe-fidelity gust inputs (centreline, lift-equivalent)
        return f"gust/{column}"
    if column in MEASURED_COLUMNS or column == "accel_up_hp_mps2":
        return f"measured/{column}"
    return f"truth/{column}"


# -- units ------------------------------------------------------------------------------------
#: Column-name suffixes and their units, longest first (the project's naming rule).
_UNIT_SUFFIXES = (
    ("_rad_s", "rad/s"), ("_radps", "rad/s"), ("_mps2", "m/s²"), ("_mps", "m/s"),
    ("_kgpm3", "kg/m³"), ("_rpm", "rpm"), ("_rad", "rad"), ("_deg", "deg"), ("_m2", "m²"),
    ("_m", "m"), ("_s", "s"), ("_hz", "Hz"), ("_pa", "Pa"), ("_n", "N"), ("_w", "W"),
    ("_k", "K"), ("_kg", "kg"), ("_coefficient", "-"), ("_norm", "-"),
)  # fmt: skip


def unit_of(column: str) -> str:
    """The unit a column's name declares by its suffix (``"?"`` where it declares none).

    Parameters
    ----------
    column : str
        Column name, e.g. ``"q_true_radps"`` [-].
    """
    for suffix, unit in _UNIT_SUFFIXES:
        if column.endswith(suffix):
            return unit
    return "?"


# -- the layout of the time histories ---------------------------------------------------------
@dataclass(frozen=True)
class Series:
    """One line of a time-history panel.

    Attributes
    ----------
    entity : str
        Entity path (without the leading slash).
    label : str
        Legend text.
    color : tuple of int
        RGB.
    width : float
        Line width [UI points].
    """

    entity: str
    label: str
    color: tuple[int, int, int]
    width: float = 1.5


@dataclass(frozen=True)
class TimePanel:
    """A time-history panel: one physical quantity, its unit in the title.

    Attributes
    ----------
    title : str
        Panel title with the unit in brackets.
    series : tuple of Series
        Its lines.
    """

    title: str
    series: tuple[Series, ...]


#: How each series is drawn, wherever it appears: column (or derived entity) → (legend text,
#: colour, width). One style an entity: rerun styles an entity, not an entity in a panel.
STYLES = {
    "w_gust_vane_ref_mps": ("true, same drift filter", TRUE, 2.0),
    "w_gust_est_mps": ("reconstructed", MEASURED, 1.5),
    "gust/reconstruction_error_mps": ("reconstructed − true", DIFFERENCE, 1.0),
    "w_gust_vane_true_mps": ("true at the vane, raw", PALETTE[0], 1.5),
    "w_gust_true_mps": ("true at the wing AC, raw", PALETTE[1], 1.5),
    "w_gust_wing_centreline_true_mps": ("wing centreline", PALETTE[5], 1.0),
    "w_gust_wing_lift_true_mps": ("lift-equivalent over the span", PALETTE[2], 1.5),
    "w_gust_tail_true_mps": ("at the tail", PALETTE[4], 1.5),
    "truth/alpha_vane_ideal_rad": ("ideal vane, (1+ε)·α at the boom tip", TRUE, 2.0),
    "alpha_vane_rad": ("vane, recorded", MEASURED, 1.5),
    "alpha_true_rad": ("α at the CG, true", TRUE, 2.0),
    "q_true_radps": ("q, true", TRUE, 2.0),
    "q_radps": ("q, gyro (recorded)", MEASURED, 1.5),
    "p_radps": ("p, true", PALETTE[2], 1.5),
    "r_radps": ("r, true", PALETTE[4], 1.5),
    "accel_up_true_mps2": ("a, true", TRUE, 2.0),
    "accel_up_mps2": ("a, accelerometer (recorded)", MEASURED, 1.5),
    "accel_up_ref_mps2": ("a, true, same processing", TRUE, 2.0),
    "accel_up_hp_mps2": ("a, accelerometer (analysed)", MEASURED, 1.5),
    "accel_up_rigid_true_mps2": ("a, rigid-body part", PALETTE[4], 1.0),
    "altitude_m": ("h, true", TRUE, 2.0),
    "tas_mps": ("true airspeed", TRUE, 2.0),
    "measured/tas_mps": ("true airspeed, recorded", MEASURED, 1.5),
    "theta_true_rad": ("θ (pitch)", PALETTE[0], 1.5),
    "phi_rad": ("φ (roll)", PALETTE[2], 1.5),
    "u_body_mps": ("u (forward)", TRUE, 1.5),
    "v_body_mps": ("v (right)", PALETTE[2], 1.5),
    "w_body_mps": ("w (down)", TRUE, 1.5),
    "w_body_rigid_mps": ("w, rigid-body part", PALETTE[4], 1.0),
    "climb_rate_mps": ("climb rate", TRUE, 1.5),
    "bending_modal_m": ("first wing bending mode", PALETTE[5], 1.5),
    "engine_rpm": ("engine speed", PALETTE[5], 1.5),
    "gust_hook_alphadot_rad_s": ("α̇ from the gust", PALETTE[0], 1.5),
    "gust_hook_wing_alpha_correction_rad": ("wing", PALETTE[1], 1.5),
    "gust_hook_tail_alpha_correction_rad": ("tail", PALETTE[4], 1.5),
    "gust_hook_roll_moment_coefficient": ("C_l from the gust", PALETTE[2], 1.5),
}


def _panel(have: set[str], title: str, *columns: str) -> TimePanel | None:
    """A panel of the columns present (None when none is)."""
    series = tuple(
        Series(c if "/" in c else entity_path(c), *STYLES[c]) for c in columns if c in have
    )
    return TimePanel(title, series) if series else None


@dataclass
class _Layout:
    """What the recording shows, decided from the columns present."""

    overview_left: list[TimePanel]
    overview_right: list[TimePanel]
    states: list[TimePanel]
    gust_field: list[TimePanel]
    other: list[TimePanel]
    notes: list[str]


def _layout(columns: Collection[str], recorded: bool = False) -> _Layout:
    """Panels for the columns present (``columns`` includes the derived entities' paths)."""
    have = set(columns)
    notes = []
    if "w_gust_vane_ref_mps" in have:
        gust_truth = "w_gust_vane_ref_mps"
        notes.append(
            "Gust: the reconstruction against the true vane gust band-limited and passed through "
            "the reconstruction's drift filter (`w_gust_vane_ref_mps`): like with like; the red "
            "line is their difference."
        )
    else:
        gust_truth = "w_gust_vane_true_mps"
        notes.append(
            "Gust: this run folder has no `w_gust_vane_ref_mps` (an older run), so the "
            "reconstruction is drawn against the RAW true vane gust — not processed alike: the "
            "drift filter's low-frequency loss shows as a difference."
        )
    if "truth/alpha_vane_ideal_rad" in have:
        vane_truth = "truth/alpha_vane_ideal_rad"
        notes.append(
            "Vane angle: the recorded vane against what an ideal vane reads, (1 + ε) times the "
            "true flow angle at the boom tip (ε the upwash); the difference is the vane's "
            "dynamics, the anti-vibration low-pass, noise and quantisation."
        )
    else:
        vane_truth = "alpha_true_rad"
        notes.append(
            "Vane angle: no instrument spec was given to the recording, so the vane is drawn "
            "against the true angle of attack at the CG, not the flow angle at the boom tip."
        )
    notes.append(
        "Pitch rate and recorded acceleration: the instrument channels as recorded (with the "
        "gyro's bias and scale factor; the accelerometer's vibration, gravity tilt and bias) "
        "against the truth."
    )
    if "accel_up_hp_mps2" in have and "accel_up_ref_mps2" not in have:
        notes.append(
            "Analysed acceleration: this run folder has no `accel_up_ref_mps2` (an older run): "
            "no truth processed alike to draw beside it."
        )
    elif "accel_up_ref_mps2" in have:
        notes.append(
            "Analysed acceleration: the accelerometer as the spectral analysis sees it against "
            "the true CG acceleration processed the same way (`accel_up_ref_mps2`)."
        )
    if recorded:  # no truth column exists, so the panels hold the measurements alone
        notes = [
            "Recorded data: every channel is a measurement read from the data file, drawn "
            "against the record's own time axis; there is no truth to draw beside it. The gust "
            "is the reconstruction from the vane, the gyro and the accelerometer (eq. 1)."
        ]
    left = [
        _panel(have, "Gust at the vane w_g [m/s]", gust_truth, "w_gust_est_mps",
               "gust/reconstruction_error_mps"),
        _panel(have, "Vane angle α_vane [rad]", vane_truth, "alpha_vane_rad"),
        _panel(have, "Pitch rate q [rad/s]", "q_true_radps", "q_radps"),
        _panel(have, "CG acceleration a, recorded [m/s²]", "accel_up_true_mps2", "accel_up_mps2"),
        _panel(have, "CG acceleration a, analysed [m/s²]", "accel_up_ref_mps2", "accel_up_hp_mps2"),
    ]  # fmt: skip
    right = [
        _panel(have, "Altitude h [m]", "altitude_m"),
        _panel(have, "True airspeed [m/s]", "tas_mps", "measured/tas_mps"),
    ]
    states = [
        _panel(have, "Attitude θ, φ [rad]", "theta_true_rad", "phi_rad"),
        _panel(have, "Angle of attack α [rad]", "alpha_true_rad"),
        _panel(have, "Body rates p, q, r [rad/s]", "p_radps", "q_true_radps", "r_radps"),
        _panel(have, "Body velocity u [m/s]", "u_body_mps"),
        _panel(have, "Body velocity v, w [m/s]", "v_body_mps", "w_body_mps", "w_body_rigid_mps"),
        _panel(have, "Climb rate [m/s]", "climb_rate_mps"),
        _panel(have, "CG acceleration a, rigid and total [m/s²]", "accel_up_true_mps2",
               "accel_up_rigid_true_mps2"),
        _panel(have, "Wing bending, modal displacement [m]", "bending_modal_m"),
        _panel(have, "Engine speed [rpm]", "engine_rpm"),
    ]  # fmt: skip
    gust_field = [
        _panel(have, "True vertical gust along the airframe [m/s]", "w_gust_vane_true_mps",
               "w_gust_true_mps", "w_gust_wing_centreline_true_mps", "w_gust_wing_lift_true_mps",
               "w_gust_tail_true_mps"),
        _panel(have, "Gust hook: α̇ [rad/s]", "gust_hook_alphadot_rad_s"),
        _panel(have, "Gust hooks: α corrections [rad]", "gust_hook_wing_alpha_correction_rad",
               "gust_hook_tail_alpha_correction_rad"),
        _panel(have, "Gust hook: rolling-moment coefficient C_l [-]",
               "gust_hook_roll_moment_coefficient"),
    ]  # fmt: skip
    groups = [[p for p in group if p] for group in (left, right, states, gust_field)]
    shown = {s.entity for group in groups for panel in group for s in panel.series}
    other = []
    for column in sorted(c for c in have if "/" not in c and c != "t_s"):
        if entity_path(column) not in shown:
            color = PALETTE[len(other) % len(PALETTE)]
            series = (Series(entity_path(column), column, color),)
            other.append(TimePanel(f"{column} [{unit_of(column)}]", series))
    return _Layout(*groups, other, notes)


# -- static 2-D plots (the spectra) -----------------------------------------------------------
#: Plot area of a 2-D plot in scene units (the view keeps the aspect ratio).
PLOT_WIDTH, PLOT_HEIGHT = 160.0, 112.0
_AXIS_INK, _GRID_INK, _FAINT = (60, 60, 60), (215, 215, 215), (190, 190, 190)
#: Ink of the error bounds, R_total (the wider) lighter than R: neutral greys, so that a bound
#: never reads as the estimate it brackets (the estimates have the colours).
_BOUND_INK = ((150, 150, 150), (85, 85, 85))


def _one_two_five(lo: float, hi: float) -> list[float]:
    """1-2-5 values that span [lo, hi] (lo > 0) for log-axis ticks."""
    values = []
    for decade in range(math.floor(math.log10(lo)) - 1, math.ceil(math.log10(hi)) + 1):
        for mantissa in (1, 2, 5):
            value = mantissa * 10.0**decade
            if lo * (1 - 1e-9) <= value <= hi * (1 + 1e-9):
                values.append(value)
    return values


def _tick_text(value: float) -> str:
    if value == 0:
        return "0"
    exponent = math.floor(math.log10(abs(value)) + 1e-9)
    if -2 <= exponent <= 3:
        return f"{value:g}"
    mantissa = value / 10.0**exponent
    return f"{mantissa:g}e{exponent}" if round(mantissa, 6) != 1 else f"1e{exponent}"


@dataclass(frozen=True)
class _Axis:
    lo: float
    hi: float
    log: bool
    ticks: tuple[tuple[float, str], ...]

    def fraction(self, values) -> np.ndarray:
        values = np.asarray(values, dtype=float)
        if self.log:
            with np.errstate(divide="ignore", invalid="ignore"):
                return (np.log10(values) - math.log10(self.lo)) / math.log10(self.hi / self.lo)
        return (values - self.lo) / (self.hi - self.lo)


def _log_axis(values: np.ndarray, min_decades: float = 1.0) -> _Axis:
    """A log axis over the positive finite values, its ends and ticks on 1-2-5 values."""
    positive = values[np.isfinite(values) & (values > 0)]
    if positive.size == 0:
        positive = np.array([0.1, 1.0])
    lo, hi = float(positive.min()), float(positive.max())
    if math.log10(hi / lo) < min_decades:  # a flat curve still gets a readable range
        middle = math.sqrt(lo * hi)
        lo, hi = middle / 10 ** (min_decades / 2), middle * 10 ** (min_decades / 2)
    candidates = _one_two_five(lo / 10, hi * 10)
    lo = max(v for v in candidates if v <= lo * (1 + 1e-9))
    hi = min(v for v in candidates if v >= hi * (1 - 1e-9))
    decades = math.log10(hi / lo)
    if decades <= 2.5:
        ticks = _one_two_five(lo, hi)
    else:
        step = max(1, math.ceil(decades / 6))
        first = math.ceil(math.log10(lo) - 1e-9)
        ticks = [10.0**e for e in range(first, math.floor(math.log10(hi) + 1e-9) + 1, step)]
    return _Axis(lo, hi, True, tuple((t, _tick_text(t)) for t in ticks))


@dataclass(frozen=True)
class _Line:
    """One series of a 2-D plot: one or more curves (a bound's upper and lower edge) of a style."""

    name: str
    x: np.ndarray
    curves: tuple[np.ndarray, ...]
    color: tuple[int, int, int]
    width: float
    label: str
    points: bool = False  # markers instead of a line (the rows that are not valid)


def _runs(mask: np.ndarray) -> list[slice]:
    """Slices of consecutive True runs."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(np.int8), [0]])))
    return [slice(a, b) for a, b in zip(edges[::2], edges[1::2], strict=True)]


@dataclass(frozen=True)
class _Plot:
    """A static 2-D plot: frame, grid, tick labels, series with direct labels, a note."""

    key: str
    title: str
    x_axis: _Axis
    y_axis: _Axis
    x_label: str
    y_label: str
    lines: tuple[_Line, ...]
    note: str = ""

    def canvas(self, x, y) -> np.ndarray:
        # scene y points down: the largest value at the top of the plot area
        return np.column_stack(
            [self.x_axis.fraction(x) * PLOT_WIDTH, (1 - self.y_axis.fraction(y)) * PLOT_HEIGHT]
        )

    def inside(self, x, y) -> np.ndarray:
        fx, fy = self.x_axis.fraction(x), self.y_axis.fraction(y)
        with np.errstate(invalid="ignore"):
            return (
                np.isfinite(fx) & np.isfinite(fy) & (fx >= -1e-9) & (fx <= 1 + 1e-9)
                & (fy >= -1e-9) & (fy <= 1 + 1e-9)
            )  # fmt: skip

    def log(self, rec) -> None:
        """Log the plot under ``/spectra/<key>`` as static data (shown on any timeline)."""
        import rerun as rr

        root = f"spectra/{self.key}"
        w, h = PLOT_WIDTH, PLOT_HEIGHT
        x_at = self.x_axis.fraction([t for t, _ in self.x_axis.ticks]) * w
        y_at = (1 - self.y_axis.fraction([t for t, _ in self.y_axis.ticks])) * h
        grid = [[[x, 0.0], [x, h]] for x in x_at] + [[[0.0, y], [w, y]] for y in y_at]
        frame = [[0.0, 0.0], [w, 0.0], [w, h], [0.0, h], [0.0, 0.0]]
        rr.log(
            f"{root}/axes",
            rr.LineStrips2D(
                [*grid, frame],
                colors=[_GRID_INK] * len(grid) + [_AXIS_INK],
                radii=[rr.Radius.ui_points(0.5)] * len(grid) + [rr.Radius.ui_points(1.0)],
                draw_order=1.0,
            ),
            static=True,
            recording=rec,
        )
        labels = [
            (x, h + 6.0, text, _AXIS_INK)
            for x, (_, text) in zip(x_at, self.x_axis.ticks, strict=True)
        ]
        labels += [
            (-16.0, y, text, _AXIS_INK)
            for y, (_, text) in zip(y_at, self.y_axis.ticks, strict=True)
        ]
        labels += [(w / 2, h + 17.0, self.x_label, _AXIS_INK)]
        labels += [(_text_width(self.y_label) / 2 - 10.0, -11.0, self.y_label, _AXIS_INK)]
        if self.note:
            labels.append((w / 2, h + 28.0, self.note, _AXIS_INK))
        ends = []  # (y, label, colour): each series named at the right edge, where it ends
        for index, line in enumerate(self.lines):
            strips, dots, named = [], [], not line.label
            for curve in line.curves:
                keep = self.inside(line.x, curve)
                xy = self.canvas(line.x, curve)
                if line.points:
                    dots.append(xy[keep])
                else:
                    for run in _runs(keep):
                        (strips if run.stop - run.start >= 2 else dots).append(xy[run])
                if keep.any() and not named:
                    ends.append((float(xy[np.flatnonzero(keep)[-1], 1]), line.label, line.color))
                    named = True
            path = f"{root}/{line.name}"
            order = 10.0 + index
            if strips:
                rr.log(
                    path,
                    rr.LineStrips2D(
                        strips,
                        colors=[line.color],
                        radii=rr.Radius.ui_points(line.width),
                        draw_order=order,
                    ),
                    static=True,
                    recording=rec,
                )
            if dots:
                rr.log(
                    path + ("/isolated" if strips else ""),
                    rr.Points2D(
                        np.vstack(dots),
                        colors=[line.color],
                        radii=rr.Radius.ui_points(line.width + 0.8),
                        draw_order=order,
                    ),
                    static=True,
                    recording=rec,
                )
        for y, text, color in _spread(ends, spacing=11.0, low=0.0, high=h):
            labels.append((w + 4.0 + _text_width(text) / 2, y, text, color))
        rr.log(
            f"{root}/labels",
            rr.Points2D(
                [[float(x), float(y)] for x, y, _, _ in labels],
                labels=[text for _, _, text, _ in labels],
                colors=[color for *_, color in labels],
                radii=rr.Radius.ui_points(0.01),
                show_labels=True,
                draw_order=30.0,
            ),
            static=True,
            recording=rec,
        )


def _text_width(text: str) -> float:
    """Rough width of a label in scene units at the Overview's usual zoom (for placing it)."""
    return 4.2 * len(text)


def _spread(items, spacing: float, low: float, high: float):
    """``(y, …)`` items moved apart vertically by at least ``spacing``, kept within [low, high]."""
    items = sorted(items, key=lambda item: item[0])
    placed = []
    for y, *rest in items:
        y = max(y, placed[-1][0] + spacing) if placed else y
        placed.append((y, *rest))
    overflow = placed[-1][0] - high if placed else 0.0
    if overflow > 0:  # shift the stack up, but not above the top
        placed = [(max(low, y - overflow), *rest) for y, *rest in placed]
    return placed


def _column(spectra: pd.DataFrame, name: str) -> np.ndarray | None:
    return spectra[name].to_numpy(dtype=float) if name in spectra else None


def _physical(values, low=0.0, high=math.inf, low_inclusive=False) -> np.ndarray:
    """Where values are finite and in their physical range (low, high] or [low, high]."""
    with np.errstate(invalid="ignore"):
        above = values >= low if low_inclusive else values > low
        return np.isfinite(values) & above & (values <= high)


def _spectra_plots(spectra: pd.DataFrame) -> tuple[list[_Plot], list[str]]:
    """The Overview's spectra plots from ``spectra.parquet`` (rows with f > 0), and notes."""
    spectra = spectra[spectra["f_hz"] > 0].reset_index(drop=True)
    notes = []
    f_hz = spectra["f_hz"].to_numpy(dtype=float)
    if "valid" in spectra:
        valid = spectra["valid"].to_numpy(dtype=bool)
        if (~valid).any():
            notes.append(
                f"Spectra: {int((~valid).sum())} frequencies have valid = False (the requested "
                "window's estimate was not admissible there; the row holds a substitute): drawn "
                "as faint grey points labelled 'not valid', never as the estimate."
            )
            if "invalid_reason" in spectra:
                for reason, rows in spectra[~valid].groupby("invalid_reason", sort=True):
                    at = ", ".join(f"{f:g}" for f in rows["f_hz"])
                    notes.append(f"Not valid at f = {at} Hz: {reason or 'no reason stored'}")
    else:
        valid = np.ones(len(spectra), dtype=bool)
        notes.append(
            "Spectra: this spectra.parquet has no `valid` column (an older run); values outside "
            "their physical range are still left out."
        )
    notes.append(
        "Spectra (gust → CG acceleration): static log-log plots against frequency f, ticks in Hz "
        "(they show on any timeline). Gain with |Â|(1 ± R), Goodman's random-error bound, and "
        "|Â|(1 ± R_total), which adds the lag window's resolution bias, where the run has it; "
        "phase with ± asin R; 'model' is the airframe's linear reference — a prediction, not a "
        "measurement. Each series is named at the right edge, where it ends; gaps in R are "
        "where γ² is at the no-coherence level or R ≥ 1 (the bound is undefined there)."
    )
    x_axis, x_label = _log_axis(f_hz), "frequency f [Hz]"
    rel = _column(spectra, "rel_error")
    rel_total = _column(spectra, "rel_error_total")

    def mask(values, ok):
        return np.where(ok, values, np.nan)

    def estimate(name, values, ok, color, label) -> list[_Line]:
        lines = [_Line(name, f_hz, (mask(values, ok & valid),), color, 2.0, label)]
        if (ok & ~valid).any():
            substitute = mask(values, ok & ~valid)
            lines.append(_Line(f"{name}_not_valid", f_hz, (substitute,), _FAINT, 1.6, "not valid", points=True))  # fmt: skip
        return lines

    def dropped(values, ok, words) -> str:
        bad = int((np.isfinite(values) & ~ok).sum())
        return f"{bad} values {words}: not drawn" if bad else ""

    def bounds():
        """(name, R, label words, shade index) of the bounds present, widest first."""
        for name, values, words, shade in (
            ("bound_total", rel_total, "R_total", 0),
            ("bound_r", rel, "R", 1),
        ):
            if values is not None:
                yield name, np.where(valid & _physical(values, high=1.0, low_inclusive=True) & (values < 1), values, np.nan), words, shade  # fmt: skip

    plots = []
    for key, title, y_label in (
        ("p_ww", "P_ww, gust [(m/s)²/Hz]", "P_ww [(m/s)²/Hz]"),
        ("p_aa", "P_aa, acceleration [(m/s²)²/Hz]", "P_aa [(m/s²)²/Hz]"),
    ):
        values = _column(spectra, key)
        if values is None:
            continue
        ok = _physical(values)
        color = PALETTE[0] if key == "p_ww" else PALETTE[1]
        plots.append(
            _Plot(key, title, x_axis, _log_axis(values[ok]), x_label, y_label,
                  tuple(estimate(key, values, ok, color, "")), dropped(values, ok, "≤ 0"))  # fmt: skip
        )

    gain = _column(spectra, "gain")
    if gain is not None:
        ok = _physical(gain)
        lines = estimate("gain", gain, ok, PALETTE[2], "|Â|")
        for name, r, words, shade in bounds():
            curves = (mask(gain * (1 + r), ok), mask(gain * (1 - r), ok))
            lines.append(_Line(name, f_hz, curves, _BOUND_INK[shade], 0.9, f"±{words}"))
        reference = _column(spectra, "gain_reference")
        if reference is not None:
            reference = mask(reference, _physical(reference))
            lines.append(_Line("gain_reference", f_hz, (reference,), REFERENCE, 1.0, "model"))
        drawn = np.concatenate([c for line in lines for c in line.curves])
        plots.append(
            _Plot("gain", "Gain |A| [(m/s²)/(m/s)]", x_axis, _log_axis(drawn),
                  x_label, "|A| [(m/s²)/(m/s)]", tuple(lines), dropped(gain, ok, "≤ 0"))  # fmt: skip
        )

    phase = _column(spectra, "phase_rad")
    if phase is not None:
        ok = np.isfinite(phase)
        lines = estimate("phase", phase, ok, PALETTE[3], "φ̂")
        for name, r, words, shade in bounds():
            half = np.arcsin(r)
            curves = (mask(phase + half, ok), mask(phase - half, ok))
            lines.append(_Line(name, f_hz, curves, _BOUND_INK[shade], 0.9, f"±{words}"))
        reference = _column(spectra, "phase_reference_rad")
        if reference is not None:
            lines.append(_Line("phase_reference_rad", f_hz, (reference,), REFERENCE, 1.0, "model"))
        ticks = tuple(zip((-math.pi, -math.pi / 2, 0.0, math.pi / 2, math.pi), ("−π", "−π/2", "0", "π/2", "π"), strict=True))  # fmt: skip
        plots.append(
            _Plot("phase", "Phase φ [rad]", x_axis,
                  _Axis(-1.25 * math.pi, 1.25 * math.pi, False, ticks), x_label, "φ [rad], vane→wing delay removed",
                  tuple(lines))  # fmt: skip
        )

    coherency = _column(spectra, "coherency")
    if coherency is not None:
        ok = _physical(coherency, 0.0, 1.0, low_inclusive=True)
        lines = estimate("coherency", coherency, ok, PALETTE[4], "γ̂²")
        reference = _column(spectra, "coherency_reference")
        if reference is not None:
            reference = mask(reference, _physical(reference, 0.0, 1.0, low_inclusive=True))
            lines.append(_Line("coherency_reference", f_hz, (reference,), REFERENCE, 1.0, "model"))
        ticks = tuple((v, f"{v:g}") for v in (0.0, 0.25, 0.5, 0.75, 1.0))
        plots.append(
            _Plot("coherency", "Coherency γ² [-]", x_axis,
                  _Axis(0.0, 1.0, False, ticks), x_label, "γ² [-], gust → acceleration", tuple(lines),
                  dropped(coherency, ok, "outside [0, 1]"))  # fmt: skip
        )

    lines = [
        _Line(name, f_hz, (r,), _BOUND_INK[shade], 1.5, words)
        for name, r, words, shade in bounds()
    ]
    if lines:
        drawn = np.concatenate([line.curves[0] for line in lines])
        plots.append(
            _Plot("bounds", "Error bounds R, R_total [-]", x_axis, _log_axis(drawn),
                  x_label, "R [-]", tuple(lines))  # fmt: skip
        )
    return plots, notes


# -- the airplane -----------------------------------------------------------------------------
def _box(x0, x1, y0, y1, z0, z1):
    """Vertices, normals and triangles of an axis-aligned box (a flat-shaded face each)."""
    faces = (
        ((x1, y0, z0), (x1, y1, z0), (x1, y1, z1), (x1, y0, z1), (1, 0, 0)),
        ((x0, y0, z0), (x0, y0, z1), (x0, y1, z1), (x0, y1, z0), (-1, 0, 0)),
        ((x0, y1, z0), (x0, y1, z1), (x1, y1, z1), (x1, y1, z0), (0, 1, 0)),
        ((x0, y0, z0), (x1, y0, z0), (x1, y0, z1), (x0, y0, z1), (0, -1, 0)),
        ((x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1), (0, 0, 1)),
        ((x0, y0, z0), (x0, y1, z0), (x1, y1, z0), (x1, y0, z0), (0, 0, -1)),
    )
    return faces


def _tapered_panel(x_root_le, root_chord, tip_chord, half_span, thickness, z):
    """Faces of a straight-tapered lifting surface (both halves), leading edge unswept."""
    faces = []
    for side in (1, -1):
        y_tip = side * half_span
        root = ((x_root_le, 0.0), (x_root_le - root_chord, 0.0))
        tip = ((x_root_le, y_tip), (x_root_le - tip_chord, y_tip))
        quad = (root[0], tip[0], tip[1], root[1]) if side > 0 else (root[0], root[1], tip[1], tip[0])
        top = tuple((x, y, z + thickness / 2) for x, y in quad)
        bottom = tuple((x, y, z - thickness / 2) for x, y in reversed(quad))
        faces += [(*top, (0, 0, 1)), (*bottom, (0, 0, -1))]
    return faces


def airplane_mesh() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A low-poly twin (the Queen Air's proportions) in x forward, y left, z up, CG at 0 [m].

    Returns vertex positions [m], vertex normals [-] and triangle indices: fuselage, tapered
    wing (span, root and tip chord of :class:`pipeline.airframe.planform.WingPlanform`),
    nacelles, horizontal tail and fin. Overall length 10.16 m as TR-89 Table 1.
    """
    from pipeline.airframe.planform import WingPlanform

    wing = WingPlanform()
    faces = []
    faces += _box(-6.9, 3.26, -0.7, 0.7, -0.75, 0.85)  # fuselage, nose 3.26 m ahead of the CG
    faces += _tapered_panel(0.9, wing.root_chord_m, wing.tip_chord_m, wing.semispan_m, 0.25, -0.45)
    for y in (-2.3, 2.3):
        faces += _box(-1.0, 2.1, y - 0.45, y + 0.45, -0.55, 0.25)  # engine nacelles
    faces += _tapered_panel(-5.6, 1.4, 0.8, 3.4, 0.12, 0.2)  # horizontal tail (≈ 9 m²)
    faces += [  # fin: a vertical trapezoid, both sides
        ((-5.1, 0.0, 0.85), (-6.9, 0.0, 0.85), (-6.9, 0.0, 2.8), (-6.0, 0.0, 2.8), (0, 1, 0)),
        ((-5.1, 0.0, 0.85), (-6.0, 0.0, 2.8), (-6.9, 0.0, 2.8), (-6.9, 0.0, 0.85), (0, -1, 0)),
    ]
    positions, normals, triangles = [], [], []
    for *corners, normal in faces:
        start = len(positions)
        positions += corners
        normals += [normal] * 4
        triangles += [(start, start + 1, start + 2), (start, start + 2, start + 3)]
    return (
        np.asarray(positions, dtype=np.float32),
        np.asarray(normals, dtype=np.float32),
        np.asarray(triangles, dtype=np.uint32),
    )


def _quaternions_xyzw(phi_rad, theta_rad, psi_rad) -> np.ndarray:
    """Rotation quaternions (x, y, z, w) of Euler angles applied z-y-x (ψ, then θ, then φ)."""
    cr, sr = np.cos(phi_rad / 2), np.sin(phi_rad / 2)
    cp, sp = np.cos(theta_rad / 2), np.sin(theta_rad / 2)
    cy, sy = np.cos(psi_rad / 2), np.sin(psi_rad / 2)
    return np.column_stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ]
    )


def _every(n: int, most: int) -> int:
    return max(1, math.ceil(n / most))


def _log_airplane(rec, timeseries: pd.DataFrame) -> str:
    """The 3-D scene, centred on the airplane; returns a note on what it shows.

    The airplane stays at the origin and turns with its attitude (``/world/airplane``); the
    flight path and the gust along it (``/world/track``) move past it, so the view's camera
    keeps the airplane in sight at any time.
    """
    import rerun as rr

    t_s = timeseries["t_s"].to_numpy(dtype=float)
    tas = timeseries["tas_mps"].to_numpy(dtype=float)
    along_m = np.concatenate([[0.0], np.cumsum(0.5 * (tas[1:] + tas[:-1]) * np.diff(t_s))])
    height_m = timeseries["altitude_m"].to_numpy(dtype=float)
    height_m = height_m - height_m[0]
    track = np.column_stack([along_m, np.zeros_like(t_s), height_m])
    # rerun's 3-D view is z-up: x along the track (air distance), y left, z up
    rr.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True, recording=rec)
    dt_s = float(np.median(np.diff(t_s)))
    step = max(1, round(1.0 / (POSE_RATE_HZ * dt_s)))
    pose = slice(None, None, step)
    times = [rr.TimeColumn("sim_time", duration=t_s[pose])]
    # body (x fwd, y right, z down) to the z-up frame flips y and z: φ keeps its sign, θ and ψ
    # change theirs, so a nose-up θ lifts the nose and a positive φ lowers the right wing
    quaternions = _quaternions_xyzw(
        timeseries["phi_rad"].to_numpy()[pose],
        -timeseries["theta_true_rad"].to_numpy()[pose],
        np.zeros(len(t_s[pose])),
    )
    rr.send_columns(
        "world/airplane",
        indexes=times,
        columns=rr.Transform3D.columns(quaternion=quaternions),
        recording=rec,
    )
    rr.send_columns(
        "world/track",
        indexes=times,
        columns=rr.Transform3D.columns(translation=-track[pose]),
        recording=rec,
    )
    positions, normals, triangles = airplane_mesh()
    rr.log(
        "world/airplane/shape",
        rr.Mesh3D(
            vertex_positions=positions,
            vertex_normals=normals,
            triangle_indices=triangles,
            albedo_factor=(200, 205, 215),
        ),
        static=True,
        recording=rec,
    )
    rr.log(
        "world/airplane/vane_boom",
        rr.LineStrips3D([[[3.26, 0, 0], [4.46, 0, 0]]], colors=[(40, 40, 40)]),
        static=True,
        recording=rec,
    )
    rr.log(
        "world/airplane/body_axes",
        rr.Arrows3D(
            vectors=[[9.0, 0, 0], [0, -9.0, 0], [0, 0, -5.0]],  # x_b fwd, y_b right, z_b down
            colors=[(220, 40, 40), (30, 150, 30), (40, 80, 220)],
            labels=["x_b", "y_b", "z_b"],
            radii=rr.Radius.ui_points(2.0),
            show_labels=True,
        ),
        static=True,
        recording=rec,
    )
    path = slice(None, None, _every(len(t_s), MAX_PATH_POINTS))
    rr.log(
        "world/track/flight_path",
        rr.LineStrips3D([track[path]], colors=[(70, 70, 70)], radii=rr.Radius.ui_points(1.0)),
        static=True,
        recording=rec,
    )
    gust_column = next(
        (c for c in ("w_gust_true_mps", "w_gust_vane_true_mps") if c in timeseries), None
    )
    words = (
        f"3-D: the airplane at the origin in its attitude (to scale: θ and φ are small), body "
        f"axes x_b forward, y_b right, z_b down; the flight path (air distance along the track, "
        f"height above the record start) moves past it; pose at {1.0 / (step * dt_s):.3g} Hz "
        f"(the time series keep the recorder rate)."
    )
    if gust_column is None:
        return words + " No true gust in this run: no gust along the path."
    arrows = slice(None, None, _every(len(t_s), MAX_GUST_ARROWS))
    gust = np.nan_to_num(timeseries[gust_column].to_numpy(dtype=float)[arrows])
    peak = float(np.max(np.abs(gust))) or 1.0
    strength = np.clip(np.abs(gust) / peak, 0.0, 1.0)[:, None]
    up, down, pale = np.array([214, 39, 40]), np.array([31, 119, 180]), np.array([225, 225, 225])
    colors = np.where(gust[:, None] > 0, up, down) * strength + pale * (1 - strength)
    zeros = np.zeros_like(gust)
    rr.log(
        "world/track/gust",
        rr.Arrows3D(
            vectors=np.column_stack([zeros, zeros, GUST_ARROW_M_PER_MPS * gust]),
            origins=track[arrows],
            colors=colors.astype(np.uint8),
            radii=rr.Radius.ui_points(1.5),
        ),
        static=True,
        recording=rec,
    )
    return words + (
        f" The true gust at the wing AC (`{gust_column}`) stands on the path as vertical "
        f"arrows, {GUST_ARROW_M_PER_MPS:g} m per m/s, up red, down blue, one every "
        f"{arrows.step * dt_s:.3g} s."
    )


# -- the blueprint ----------------------------------------------------------------------------
def _time_view(panel: TimePanel):
    import rerun.blueprint as rrb

    return rrb.TimeSeriesView(
        name=panel.title,
        origin="/",
        contents=[f"/{s.entity}" for s in panel.series],
        plot_legend=rrb.PlotLegend(corner="LeftTop"),
    )


def _plot_view(plot: _Plot):
    import rerun.blueprint as rrb

    return rrb.Spatial2DView(
        name=plot.title,
        origin=f"/spectra/{plot.key}",
        background=(255, 255, 255),
        visual_bounds=rrb.VisualBounds2D(
            x_range=[-34.0, PLOT_WIDTH + 40.0], y_range=[-18.0, PLOT_HEIGHT + 36.0]
        ),
    )


#: Title of the 3-D view.
AIRPLANE_VIEW_TITLE = "Airplane, path, gust along it [m]"


def _blueprint(layout: _Layout, plots: list[_Plot], airplane: bool):
    import rerun.blueprint as rrb

    left = rrb.Vertical(*[_time_view(p) for p in layout.overview_left])
    columns = [left]
    shares = [4.0]
    if plots:
        columns.append(rrb.Grid(*[_plot_view(p) for p in plots], grid_columns=2))
        shares.append(5.0)
    right = []
    if airplane:
        right.append(
            rrb.Spatial3DView(
                name=AIRPLANE_VIEW_TITLE,
                origin="/world",
                contents=["/world/**"],
                background=(235, 238, 242),
                line_grid=rrb.LineGrid3D(visible=False),
                # the airplane stays at the origin: a fixed camera behind its left wing sees it
                eye_controls=rrb.EyeControls3D(
                    kind=rrb.Eye3DKind.Orbital,
                    position=(-24.0, 34.0, 11.0),
                    look_target=(-6.0, 0.0, 0.0),
                    eye_up=(0.0, 0.0, 1.0),
                ),
            )
        )
    right += [_time_view(p) for p in layout.overview_right]
    if right:
        columns.append(rrb.Vertical(*right, row_shares=[2.2] * airplane + [1.0] * len(layout.overview_right)))  # fmt: skip
        shares.append(2.6)
    tabs = [rrb.Horizontal(*columns, column_shares=shares, name="Overview")]
    for name, panels in (
        ("Airplane states", layout.states),
        ("Gust along the airframe, gust hooks", layout.gust_field),
        ("Other recorded columns", layout.other),
    ):
        if panels:
            tabs.append(rrb.Grid(*[_time_view(p) for p in panels], name=name))
    tabs.append(rrb.TextDocumentView(origin="/notes", name="Notes on this recording"))
    return rrb.Blueprint(rrb.Tabs(*tabs, active_tab=0), collapse_panels=True)


# -- writing ----------------------------------------------------------------------------------
def _derived(timeseries: pd.DataFrame, instruments) -> dict[str, np.ndarray]:
    """The series the recording computes: the gust error, the ideal vane reading."""
    derived = {}
    if {"w_gust_est_mps", "w_gust_vane_ref_mps"} <= set(timeseries.columns):
        derived["gust/reconstruction_error_mps"] = (
            timeseries["w_gust_est_mps"] - timeseries["w_gust_vane_ref_mps"]
        ).to_numpy(dtype=float)
    from pipeline.instruments import VANE_FLOW_COLUMNS, vane_flow_angle_rad

    if instruments is not None and set(VANE_FLOW_COLUMNS) <= set(timeseries.columns):
        derived["truth/alpha_vane_ideal_rad"] = (1.0 + instruments.vane_upwash_factor) * (
            vane_flow_angle_rad(timeseries, instruments.vane_arm_m)
        )
    return derived


def write_recording(
    path: str | Path,
    timeseries: pd.DataFrame,
    spectra: pd.DataFrame | None = None,
    recording_id: str = "gustpipe",
    application_id: str = "gustpipe",
    recording_name: str | None = None,
    instruments=None,
    recorded: bool = False,
) -> None:
    """Write the rerun recording of one run, with its saved layout.

    Parameters
    ----------
    path : str or pathlib.Path
        Target ``.rrd`` file.
    timeseries : pandas.DataFrame
        The run's ``timeseries.parquet`` content (needs ``t_s`` [s]).
    spectra : pandas.DataFrame, optional
        The run's ``spectra.parquet`` content (needs ``f_hz`` [Hz]).
    recording_id : str
        Recording id (the scenario hash makes repeated runs comparable in the viewer).
    application_id : str
        rerun application id (recordings of one id share the layout in the viewer).
    recording_name : str, optional
        Name the viewer lists the recording by (the run's or case's name).
    instruments : pipeline.instruments.InstrumentSpec, optional
        The run's instruments; with it the vane angle is drawn beside the flow angle an ideal
        vane reads at the boom tip (``vane_arm_m``, ``vane_upwash_factor``).
    recorded : bool
        The timeseries holds a user's recorded data (``experiment: recorded``): every channel is
        a measurement (the airspeed too), and the notes say there is no truth.
    """
    import rerun as rr

    rec = rr.RecordingStream(application_id, recording_id=recording_id, send_properties=False)
    if recording_name:
        rec.send_recording_name(recording_name)
    derived = _derived(timeseries, instruments)
    if recorded and "tas_mps" in timeseries:  # the record's airspeed channel, not a truth
        derived["measured/tas_mps"] = timeseries["tas_mps"].to_numpy()
        timeseries = timeseries.drop(columns="tas_mps")
    layout = _layout([*timeseries.columns, *derived], recorded=recorded)
    notes = list(layout.notes)
    # the 3-D scene first: the view's camera settles on the airplane from the first data it has
    airplane = {"theta_true_rad", "phi_rad", "altitude_m", "tas_mps"} <= set(timeseries.columns)
    airplane = airplane and len(timeseries) > 1
    if airplane:
        notes.append(_log_airplane(rec, timeseries))
    plots: list[_Plot] = []
    if spectra is not None and len(spectra) and "f_hz" in spectra:
        plots, spectra_notes = _spectra_plots(spectra)
        notes += spectra_notes
        for plot in plots:
            plot.log(rec)
    groups = (layout.overview_left, layout.overview_right, layout.states, layout.gust_field)
    styles = {s.entity: s for group in (*groups, layout.other) for p in group for s in p.series}
    data = {entity_path(c): timeseries[c] for c in timeseries.columns if c != "t_s"} | derived
    times = rr.TimeColumn("sim_time", duration=timeseries["t_s"].to_numpy())
    for entity, values in data.items():
        rr.send_columns(
            entity,
            indexes=[times],
            columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)),
            recording=rec,
        )
        style = styles[entity]
        rr.log(
            entity,
            rr.SeriesLines(names=[style.label], colors=[style.color], widths=[style.width]),
            static=True,
            recording=rec,
        )
    text = "# What this recording shows\n\n" + "\n\n".join(f"- {n}" for n in notes)
    rr.log("notes", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True, recording=rec)  # fmt: skip
    rec.save(str(path), default_blueprint=_blueprint(layout, plots, airplane))
    rec.flush()


def read_entity_counts(path: str | Path) -> dict[str, int]:
    """Rows per entity path of the time-varying data in an ``.rrd`` file.

    Parameters
    ----------
    path : str or pathlib.Path
        ``.rrd`` file written by :func:`write_recording`.
    """
    from rerun.chunk import RrdReader

    counts: dict[str, int] = {}
    for chunk in RrdReader(str(path)).stream():
        if chunk.is_static:
            continue
        counts[chunk.entity_path] = counts.get(chunk.entity_path, 0) + chunk.num_rows
    return counts


def read_panel_titles(path: str | Path, shown_only: bool = False) -> list[str]:
    """Titles of the panels (views) of the layout saved in an ``.rrd`` file.

    Parameters
    ----------
    path : str or pathlib.Path
        ``.rrd`` file written by :func:`write_recording`, or a blueprint the viewer saved.
    shown_only : bool
        Only the panels shown when the layout opens, in layout order: every container's
        contents, but of a tab container only its active tab. Otherwise every panel, in no
        fixed order.
    """
    import uuid

    from rerun.chunk import RrdReader

    reader = RrdReader(str(path))
    views: dict[str, str] = {}
    containers: dict[str, dict] = {}
    root = None
    for store in reader.blueprints():
        for chunk in reader.stream(store=store):
            entity = chunk.entity_path
            batch = chunk.to_record_batch()
            columns = {n.split(":", 1)[-1]: batch.column(n).to_pylist() for n in batch.schema.names}
            last = {k: v[-1] for k, v in columns.items() if v and v[-1] is not None}
            if entity.startswith("/view/") and entity.count("/") == 2:
                if "display_name" in last:
                    views[entity[1:]] = last["display_name"][0]
            elif entity.startswith("/container/") and entity.count("/") == 2:
                containers.setdefault(entity[1:], {}).update(last)
            elif entity == "/viewport" and "root_container" in last:
                root = f"container/{uuid.UUID(bytes=bytes(last['root_container'][0]))}"
    if not shown_only:
        return list(views.values())
    shown: list[str] = []

    def walk(item: str) -> None:
        if item in views:
            shown.append(views[item])
            return
        container = containers.get(item, {})
        contents = container.get("contents", [])
        if container.get("container_kind", [None])[0] == 1:  # tabs: only the active one shows
            contents = container.get("active_tab", contents[:1])
        for child in contents:
            walk(child)

    if root is not None:
        walk(root)
    return shown
