"""Recorded flight data: the ``data:`` section of an ``experiment: recorded`` scenario, and the
reader that turns a user's CSV or Parquet file into the tape channels of the TR-89 analysis.

The reader is strict, because a wrong unit or a silent gap gives a plausible-looking but wrong
gust: every column named must exist and hold numbers, every unit is one of a short list, time
stamps must increase, be unique and be evenly spaced to a stated tolerance, and NaN gaps are
refused unless the scenario asks for them to be bridged (then the summary says how much was).
Each problem is one line naming the field and the column (:class:`RecordError`). The result is
SI with the contract's names (``t_s``, ``alpha_vane_rad``, ``q_radps``, ``accel_up_mps2``,
``tas_mps``); see ``docs/recorded.md``.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import pandas as pd
from pydantic import BaseModel, ConfigDict, Field, model_validator

from pipeline.documents import DocumentError
from pipeline.instruments import STANDARD_GRAVITY_MPS2

#: Units of each channel and their factor to SI.
TIME_UNITS = {"s": 1.0, "ms": 1.0e-3}
ANGLE_UNITS = {"rad": 1.0, "deg": math.pi / 180.0}
RATE_UNITS = {"rad/s": 1.0, "deg/s": math.pi / 180.0}
ACCEL_UNITS = {"m/s^2": 1.0, "g": STANDARD_GRAVITY_MPS2}
SPEED_UNITS = {"m/s": 1.0, "kt": 1852.0 / 3600.0, "km/h": 1.0 / 3.6}
#: File suffixes the reader opens.
SUFFIXES = (".csv", ".parquet")
#: Plausibility limits that catch a channel given in degrees but labelled radians [SI].
ALPHA_LIMIT_RAD = 0.5
PITCH_RATE_LIMIT_RADPS = 3.0


class RecordError(DocumentError):
    """Recorded data that cannot be analysed; ``problems`` holds one line per problem."""


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class TimeConfig(_Section):
    """The time column."""

    column: str = Field(description="Column of the time stamps.")
    unit: Literal["s", "ms"] = Field("s", description="Unit of the time stamps.")


class AngleChannel(_Section):
    column: str = Field(description="Column of the vane angle to the body axis.")
    unit: Literal["rad", "deg"] = Field(description="Unit: rad or deg.")


class RateChannel(_Section):
    column: str = Field(description="Column of the pitch rate (nose up positive).")
    unit: Literal["rad/s", "deg/s"] = Field(description="Unit: rad/s or deg/s.")


class AccelChannel(_Section):
    column: str = Field(description="Column of the normal acceleration at the CG.")
    unit: Literal["m/s^2", "g"] = Field(description="Unit: m/s^2 or g.")
    sign: Literal[1, -1] = Field(
        1, description="1: up-positive sensor; -1: down-positive (body z) sensor."
    )
    senses_gravity: bool = Field(
        True,
        description="The sensor reads specific force, so pitch changes add g(cos θ − cos θ_trim); "
        "the full reconstruction removes that term, eq. (1) ignores it as TR-89 did.",
    )
    zero: Literal["mean", "one_g", "none"] = Field(
        "mean",
        description="How the trim level is removed: the record mean ('mean'), 1 g ('one_g'), or "
        "nothing ('none': the channel is already the increment from trim).",
    )


class SpeedChannel(_Section):
    column: str = Field(description="Column of the true airspeed.")
    unit: Literal["m/s", "kt", "km/h"] = Field(description="Unit: m/s, kt or km/h.")


class ChannelsConfig(_Section):
    """Which column holds which sensor, in which unit."""

    alpha_vane: AngleChannel
    pitch_rate: RateChannel
    accel_up: AccelChannel
    tas: SpeedChannel | None = Field(None, description="True-airspeed channel; or tas_mps.")
    tas_mps: float | None = Field(
        None, ge=10.0, le=400.0, description="Constant true airspeed instead of a channel [m/s]."
    )

    @model_validator(mode="after")
    def _one_airspeed(self) -> ChannelsConfig:
        if (self.tas is None) == (self.tas_mps is None):
            raise ValueError("tas: give a tas channel or a constant tas_mps, not both or neither")
        return self


class DataConfig(_Section):
    """The ``data:`` section of a recorded scenario (``docs/recorded.md``)."""

    file: str = Field(description="Data file (.csv or .parquet), relative to the scenario file.")
    time: TimeConfig | None = Field(None, description="Time column; or sample_rate_hz.")
    sample_rate_hz: float | None = Field(
        None, ge=20.0, le=2000.0, description="Recorder rate of a file without time column [Hz]."
    )
    channels: ChannelsConfig
    segment_s: tuple[float, float] | None = Field(
        None, description="Part of the record analysed, start <= t < end [s]; None: all of it."
    )
    timing_tolerance: float = Field(
        0.01,
        gt=0.0,
        le=0.1,
        description="Largest deviation of a time-stamp interval from the median interval, as a "
        "fraction of it [-].",
    )
    bridge_gaps_s: float = Field(
        0.0,
        ge=0.0,
        le=10.0,
        description="Longest run of NaN samples bridged by linear interpolation [s]; 0: refuse "
        "every NaN.",
    )

    @model_validator(mode="after")
    def _one_clock(self) -> DataConfig:
        if (self.time is None) == (self.sample_rate_hz is None):
            raise ValueError("time: give a time column or a sample_rate_hz, not both or neither")
        if self.segment_s is not None and not self.segment_s[0] < self.segment_s[1]:
            raise ValueError("segment_s: must be [start, end] with start < end")
        return self


@dataclass(frozen=True)
class Record:
    """A recorded file read into SI tape channels.

    Attributes
    ----------
    tape : pandas.DataFrame
        The whole record: ``t_s`` (uniform, t₀ + k/fs) [s], ``alpha_vane_rad`` [rad],
        ``q_radps`` [rad/s], ``accel_up_mps2`` (up positive, trim level removed) [m/s²], and
        ``tas_mps`` [m/s] when the file has an airspeed channel.
    sample_rate_hz : float
        Recorder rate [Hz].
    segment : slice
        Rows of the analysed segment.
    tas_mps : float
        Airspeed of the reconstruction: the constant, or the channel's mean over the segment [m/s].
    provenance : dict
        File, SHA-256, rows, record span, bridged gaps, accelerometer zero (for summary.json).
    """

    tape: pd.DataFrame
    sample_rate_hz: float
    segment: slice
    tas_mps: float
    provenance: dict = field(default_factory=dict)

    @property
    def segment_s(self) -> tuple[float, float]:
        """Start and end of the analysed segment, start <= t < end [s]."""
        t_s = self.tape["t_s"].to_numpy()
        start, stop = self.segment.start, self.segment.stop
        return float(t_s[start]), float(t_s[stop - 1] + 1.0 / self.sample_rate_hz)


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _read_table(path: Path) -> pd.DataFrame:
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise RecordError(
            [f"data.file: {path.name}: unknown format '{suffix}' (allowed: {', '.join(SUFFIXES)})"]
        )
    if not path.exists():
        raise RecordError([f"data.file: {path}: no such file"])
    if path.is_dir():
        raise RecordError([f"data.file: {path}: is a folder, not a data file"])
    try:
        if suffix == ".csv":
            # '#' lines are comments (the exported and shipped files label themselves there)
            return pd.read_csv(path, comment="#", skipinitialspace=True)
        return pd.read_parquet(path)
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        words = " ".join(str(exc).split())[:200]
        raise RecordError(
            [f"data.file: {path.name}: cannot read it as {suffix[1:]} ({words})"]
        ) from None


def _column(table: pd.DataFrame, name: str, field_path: str, file_name: str) -> np.ndarray:
    if name not in table.columns:
        shown = ", ".join(repr(str(c)) for c in list(table.columns)[:12])
        more = ", …" if len(table.columns) > 12 else ""
        raise RecordError(
            [f"{field_path}: no column {name!r} in {file_name} (columns: {shown}{more})"]
        )
    values = pd.to_numeric(table[name], errors="coerce").to_numpy(dtype=float)
    text = table[name]
    bad = np.isnan(values) & text.notna().to_numpy()
    if np.any(bad):
        row = int(np.flatnonzero(bad)[0])
        raise RecordError(
            [
                f"{field_path}: column {name!r} holds a value that is not a number "
                f"(data row {row + 1}: {str(text.iloc[row])!r})"
            ]
        )
    if np.any(np.isinf(values)):
        row = int(np.flatnonzero(np.isinf(values))[0])
        raise RecordError([f"{field_path}: column {name!r} holds an infinity (data row {row + 1})"])
    return values


def _clock(config: DataConfig, table: pd.DataFrame, file_name: str) -> tuple[np.ndarray, float]:
    """The uniform time axis t₀ + k/fs and fs, after checking the time stamps."""
    n_rows = len(table)
    if config.time is None:
        return np.arange(n_rows) / config.sample_rate_hz, float(config.sample_rate_hz)
    where = "data.time.column"
    stamps = _column(table, config.time.column, where, file_name) * TIME_UNITS[config.time.unit]
    name = repr(config.time.column)
    if np.any(np.isnan(stamps)):
        row = int(np.flatnonzero(np.isnan(stamps))[0])
        raise RecordError([f"{where}: column {name} has an empty time stamp (data row {row + 1})"])
    steps = np.diff(stamps)
    if np.any(steps == 0.0):
        row = int(np.flatnonzero(steps == 0.0)[0]) + 1
        raise RecordError(
            [
                f"{where}: duplicated time stamp {stamps[row]:g} s in column {name} "
                f"(data rows {row} and {row + 1})"
            ]
        )
    if np.any(steps < 0.0):
        row = int(np.flatnonzero(steps < 0.0)[0]) + 1
        raise RecordError(
            [
                f"{where}: time stamps not increasing in column {name} (data row {row + 1}: "
                f"{stamps[row]:g} s after {stamps[row - 1]:g} s)"
            ]
        )
    median = float(np.median(steps))
    deviation = np.abs(steps - median) / median
    if np.max(deviation) > config.timing_tolerance:
        row = int(np.argmax(deviation)) + 1
        raise RecordError(
            [
                f"{where}: uneven sampling in column {name}: the interval before data row "
                f"{row + 1} is {steps[row - 1]:.6g} s, {100 * deviation[row - 1]:.3g}% off the "
                f"median {median:.6g} s (data.timing_tolerance: {config.timing_tolerance:g}); "
                "resample the file to a uniform rate"
            ]
        )
    rate_hz = (n_rows - 1) / (stamps[-1] - stamps[0])
    # time stamps written in decimal: a rate within 1e-9 of a six-decimal value is that value
    rounded = round(rate_hz, 6)
    if abs(rate_hz - rounded) <= 1e-9 * rate_hz:
        rate_hz = rounded
    if not 20.0 <= rate_hz <= 2000.0:
        raise RecordError(
            [
                f"{where}: sample rate {rate_hz:.6g} Hz is outside 20 … 2000 Hz ({where} in {config.time.unit}?)"
            ]
        )
    return stamps[0] + np.arange(n_rows) / rate_hz, float(rate_hz)


def _bridge(values, rate_hz, bridge_gaps_s, field_path, name):
    """NaN runs refused, or bridged by linear interpolation up to ``bridge_gaps_s``."""
    missing = np.isnan(values)
    if not np.any(missing):
        return values, None
    edges = np.diff(np.concatenate([[0], missing.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    longest_s = float(np.max(stops - starts)) / rate_hz
    first = int(starts[0])
    n_missing = int(np.count_nonzero(missing))
    if bridge_gaps_s == 0.0 or longest_s > bridge_gaps_s + 1e-12:
        hint = (
            f"set data.bridge_gaps_s >= {longest_s:g} to bridge them by linear interpolation"
            if bridge_gaps_s == 0.0
            else f"longer than data.bridge_gaps_s = {bridge_gaps_s:g} s"
        )
        raise RecordError(
            [
                f"{field_path}: column {name!r} has {n_missing} NaN sample(s) in {len(starts)} "
                f"gap(s), the first at data row {first + 1}, the longest {longest_s:g} s; {hint}"
            ]
        )
    if starts[0] == 0 or stops[-1] == len(values):
        raise RecordError(
            [
                f"{field_path}: column {name!r} has NaN samples at the start or end of the "
                "record, which cannot be bridged; cut them from the file"
            ]
        )
    index = np.arange(len(values))
    bridged = values.copy()
    bridged[missing] = np.interp(index[missing], index[~missing], values[~missing])
    return bridged, {"samples": n_missing, "gaps": int(len(starts)), "longest_s": longest_s}


def _segment(config: DataConfig, t_s: np.ndarray, rate_hz: float) -> slice:
    if config.segment_s is None:
        return slice(0, len(t_s))
    start_s, end_s = config.segment_s
    tolerance = 1e-6 / rate_hz
    first, last_end = float(t_s[0]), float(t_s[-1]) + 1.0 / rate_hz
    if start_s < first - tolerance or end_s > last_end + tolerance:
        raise RecordError(
            [
                f"data.segment_s: [{start_s:g}, {end_s:g}] s lies outside the record "
                f"({first:g} … {last_end:g} s)"
            ]
        )
    start = int(np.searchsorted(t_s, start_s - tolerance))
    stop = int(np.searchsorted(t_s, end_s - tolerance))
    return slice(start, stop)


def read_record(config: DataConfig, base_dir: str | Path | None = None) -> Record:
    """Read and check a recorded file; the tape channels in SI.

    Parameters
    ----------
    config : DataConfig
        The scenario's ``data:`` section [-].
    base_dir : str or pathlib.Path, optional
        Folder a relative ``data.file`` is relative to (the scenario file's); default the
        working directory.

    Returns
    -------
    Record

    Raises
    ------
    RecordError
        One line naming the field and the column: missing file or column, a value that is not
        a number, non-monotonic, duplicated or uneven time stamps, NaN gaps (unless bridged),
        an implausible angle or rate for its unit, a segment outside the record.
    """
    path = Path(config.file).expanduser()
    if not path.is_absolute():
        path = Path(base_dir if base_dir is not None else Path.cwd()) / path
    table = _read_table(path)
    if len(table) < 8:
        raise RecordError([f"data.file: {path.name}: {len(table)} data rows; a record needs more"])
    t_s, rate_hz = _clock(config, table, path.name)
    channels = config.channels
    wanted = [
        ("alpha_vane_rad", "alpha_vane", channels.alpha_vane, ANGLE_UNITS),
        ("q_radps", "pitch_rate", channels.pitch_rate, RATE_UNITS),
        ("accel_up_mps2", "accel_up", channels.accel_up, ACCEL_UNITS),
    ]
    if channels.tas is not None:
        wanted.append(("tas_mps", "tas", channels.tas, SPEED_UNITS))
    tape = {"t_s": t_s}
    bridged = {}
    for name, key, channel, units in wanted:
        where = f"data.channels.{key}.column"
        values = _column(table, channel.column, where, path.name) * units[channel.unit]
        values, report = _bridge(values, rate_hz, config.bridge_gaps_s, where, channel.column)
        if report is not None:
            bridged[key] = report
        tape[name] = values
    for name, key, limit in (
        ("alpha_vane_rad", "alpha_vane", ALPHA_LIMIT_RAD),
        ("q_radps", "pitch_rate", PITCH_RATE_LIMIT_RADPS),
    ):
        peak = float(np.max(np.abs(tape[name])))
        if peak > limit:
            unit = getattr(channels, key).unit
            raise RecordError(
                [
                    f"data.channels.{key}.unit: column {getattr(channels, key).column!r} reaches "
                    f"{peak:.4g} {'rad' if key == 'alpha_vane' else 'rad/s'} read as {unit}, beyond "
                    f"the {limit:g} the reconstruction accepts; is the unit right?"
                ]
            )
    accel = channels.accel_up
    values = accel.sign * tape["accel_up_mps2"]
    if accel.zero == "mean":
        offset = float(np.mean(values))
    elif accel.zero == "one_g":
        offset = STANDARD_GRAVITY_MPS2
    else:
        offset = 0.0
    tape["accel_up_mps2"] = values - offset if offset else values
    segment = _segment(config, t_s, rate_hz)
    if channels.tas is not None:
        speed = tape["tas_mps"][segment]
        tas_mps = float(np.mean(speed))
        if not 10.0 <= tas_mps <= 400.0:
            raise RecordError(
                [
                    f"data.channels.tas.unit: mean airspeed {tas_mps:.4g} m/s over the segment is "
                    "outside 10 … 400 m/s; is the unit right?"
                ]
            )
        airspeed = {
            "source": f"channel {channels.tas.column!r} ({channels.tas.unit}), mean over the segment",
            "mean_mps": tas_mps,
            "min_mps": float(np.min(speed)),
            "max_mps": float(np.max(speed)),
        }
    else:
        tas_mps = float(channels.tas_mps)
        airspeed = {"source": "constant data.channels.tas_mps", "mean_mps": tas_mps}
    provenance = {
        "file": str(path),
        "sha256": _sha256(path),
        "rows": len(t_s),
        "sample_rate_hz": rate_hz,
        "record_s": [float(t_s[0]), float(t_s[-1]) + 1.0 / rate_hz],
        "bridged": bridged,
        "accel_zero_removed_mps2": offset,
        "airspeed": airspeed,
    }
    return Record(
        tape=pd.DataFrame(tape),
        sample_rate_hz=rate_hz,
        segment=segment,
        tas_mps=tas_mps,
        provenance=provenance,
    )
