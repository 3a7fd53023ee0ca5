"""Recorded flight data through TR-89's reconstruction and analysis (``experiment: recorded``).

A user's file of vane angle, pitch rate, normal acceleration and airspeed goes through the very
functions a simulated run uses (:func:`pipeline.experiments.gust.reconstruction_stage`,
:func:`~pipeline.experiments.gust.record_analysis`, the summary sections, tables and figures),
so a simulated run exported with :func:`export_run` and read back gives the same numbers. The
run folder is a simulated run's without the truth: ``scenario.yaml``, ``timeseries.parquet``
(the analysed segment's channels in SI, ``w_gust_est_mps``, ``accel_up_hp_mps2``),
``spectra.parquet``, ``counts.parquet``, ``summary.json``, ``figures/``, ``recording.rrd``.
See ``docs/recorded.md`` for the format, the units, the sign conventions and what eq. (1)
assumes about the sensors.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from pipeline.experiments.gust import (
    _timed,
    analysis_figures,
    analysis_summary,
    analysis_tables,
    reconstruction_stage,
    record_analysis,
)
from pipeline.experiments.recorded_scenario import (  # the document, apart so validate is light
    RecordedScenario,
    check_against_record,
)
from pipeline.experiments.recorded_scenario import (
    load_recorded_scenario as load_recorded_scenario,  # re-exported: the run's readers
)
from pipeline.experiments.recorded_scenario import (
    parse_recorded_scenario as parse_recorded_scenario,
)
from pipeline.flight_record import (
    ACCEL_UNITS,
    ANGLE_UNITS,
    RATE_UNITS,
    SPEED_UNITS,
    read_record,
)
from pipeline.outputs.runfolder import (
    output_kind,
    write_file_atomic,
    write_parquet,
    write_run_folder,
)
from pipeline.results import RunResult, versions
from pipeline.scenario import parse_scenario

#: What eq. (1) and the full variant assume about a recorded file's sensors (summary.json).
ASSUMPTIONS = (
    "vane angle to the body axis at vane_arm_m ahead of the CG, (1 + vane_upwash_factor) times "
    "the local flow angle; pitch rate about the CG; accelerometer at the CG, up positive after "
    "`sign`, its trim level removed as `zero` says; constant airspeed over the record; sensor "
    "dynamics, filters and channel delays not undone (reconstruction_correction none)"
)


def run_recorded(scenario: RecordedScenario) -> RunResult:
    """Reconstruct and analyse a recorded flight: the simulated run's functions on the file.

    The reconstruction runs over the whole record (the drift filter starts up before the
    segment, as a simulated run's does during its settling time); the analysis over the
    segment.

    Parameters
    ----------
    scenario : RecordedScenario
        From :func:`parse_recorded_scenario` (resolved here).

    Returns
    -------
    RunResult
        ``trim`` is None (nothing was trimmed); the rest as a simulated run's.

    Raises
    ------
    pipeline.flight_record.RecordError
        The data file changed since validation and is no longer valid.
    pipeline.experiments.gust.StageError
        An analysis that cannot be computed from this record.
    """
    started_s = time.perf_counter()
    scenario = scenario.resolved()
    times: dict[str, float] = {}
    record = _timed(times, "read", read_record, scenario.data)
    check_against_record(scenario, record)
    spec = scenario.instrument_spec()
    tape = _timed(
        times, "reconstruction", reconstruction_stage, record.tape, spec, record.tas_mps,
        scenario.analysis,
    )  # fmt: skip
    timeseries = tape.iloc[record.segment].reset_index(drop=True)
    geometry = scenario.geometry
    analysis = _timed(
        times, "analysis", record_analysis, scenario.analysis, timeseries,
        record.sample_rate_hz, record.tas_mps, geometry.vane_to_wing_m,
    )  # fmt: skip
    summary = {
        "scenario": scenario.name,
        "scenario_hash": scenario.content_hash(),
        "data": {**record.provenance, "segment_s": list(record.segment_s)},
        "reconstruction": {
            "method": scenario.analysis.reconstruction,
            "correction": scenario.analysis.reconstruction_correction,
            "tas_mps": record.tas_mps,
            # full runs the same filter forward and backward (pipeline.reconstruct)
            "drift_highpass": (
                {
                    **spec.highpass.to_dict(),
                    "zero_phase": scenario.analysis.reconstruction == "full",
                }
                if spec.highpass
                else None
            ),
            "assumes": ASSUMPTIONS,
        },
        "geometry": geometry.model_dump(mode="json"),
        "gust": {"sigma_w_est_mps": float(np.std(timeseries["w_gust_est_mps"]))},
        **analysis_summary(scenario.analysis, analysis),
        "versions": versions(),
        "wall_time_s": times,
    }
    figures = {}
    if scenario.outputs.figures:
        started = time.perf_counter()
        figures = analysis_figures(scenario.analysis, analysis, record.tas_mps, timeseries)
        times["figures"] = round(time.perf_counter() - started, 4)
    return RunResult(
        scenario=scenario,
        trim=None,
        timeseries=timeseries,
        summary=summary,
        tables=analysis_tables(analysis),
        figures=figures,
        started_s=started_s,
    )


def run_recorded_scenario(
    scenario: RecordedScenario, out_dir: str | Path, *, started_s: float | None = None
) -> Path:
    """Run a recorded scenario and write its run folder (what ``gustpipe run`` calls).

    Parameters
    ----------
    scenario : RecordedScenario
        From :func:`load_recorded_scenario`.
    out_dir : str or pathlib.Path
        Run folder to write.
    started_s : float or None
        :func:`time.perf_counter` reading of the process start, for ``wall_time_s.startup`` and
        ``total`` (:func:`pipeline.outputs.runfolder.write_run_folder`) [s].
    """
    return write_run_folder(run_recorded(scenario), out_dir, started_s=started_s)


# -- export -----------------------------------------------------------------------------------
#: Unit sets of ``gustpipe export --units``: (angle, rate, acceleration, speed).
EXPORT_UNITS = {"si": ("rad", "rad/s", "m/s^2", "m/s"), "deg-g-kt": ("deg", "deg/s", "g", "kt")}
_SUFFIX = {"rad": "rad", "deg": "deg", "rad/s": "radps", "deg/s": "degps", "m/s^2": "mps2",
           "g": "g", "m/s": "mps", "kt": "kt"}  # fmt: skip


class ExportError(ValueError):
    """A run folder that cannot be exported, or a target that must not be written."""

    def __init__(self, problem: str):
        self.problems = [problem]
        super().__init__(problem)


def _read_run(run_dir: Path):
    if output_kind(run_dir) != "run":
        raise ExportError(f"{run_dir}: not a gustpipe run folder")
    marker = json.loads((run_dir / ".gustpipe-output").read_text(encoding="utf-8"))
    if marker.get("experiment") != "gust":
        raise ExportError(
            f"{run_dir}: a {marker.get('experiment')} run; only simulated TR-89 (gust) runs export"
        )
    tape_path = run_dir / "tape.parquet"
    if not tape_path.is_file():
        raise ExportError(
            f"{run_dir}: no tape.parquet (written by gustpipe before export existed); run the "
            "scenario again"
        )
    try:
        scenario = parse_scenario(yaml.safe_load((run_dir / "scenario.yaml").read_text("utf-8")))
        summary = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
        tape = pd.read_parquet(tape_path)
    except (OSError, ValueError, yaml.YAMLError) as exc:  # DocumentError is a ValueError
        words = " ".join(str(exc).split())[:200]
        raise ExportError(f"{run_dir}: cannot be read again ({words})") from None
    return tape, scenario, summary


def export_run(
    run_dir: str | Path,
    file_format: str = "csv",
    out: str | Path | None = None,
    units: str = "si",
) -> tuple[Path, Path]:
    """Write a simulated run's measured channels and a matching ``experiment: recorded`` scenario.

    Only what an instrumented airplane records goes out: time, vane angle, pitch rate, normal
    acceleration (the increment from trim, as TR-89's in-flight 1 g zero leaves it) and the
    airspeed the run's reconstruction used (a constant: the simulated instruments have no
    airspeed sensor), over the whole tape, settling included; the scenario analyses the run's
    record (``segment_s: [0, duration_s]``) with the run's analysis section, geometry and drift
    filter, so running it gives the run's numbers.

    Parameters
    ----------
    run_dir : str or pathlib.Path
        A gust run folder written by ``gustpipe run``.
    file_format : {'csv', 'parquet'}
        Data file format [-].
    out : str or pathlib.Path, optional
        Data file; default ``<run name>.<format>`` in the working directory. The scenario is
        written beside it with the suffix ``.yaml``.
    units : {'si', 'deg-g-kt'}
        Units of the channels (:data:`EXPORT_UNITS`) [-].

    Returns
    -------
    (pathlib.Path, pathlib.Path)
        The data file and the scenario file.

    Raises
    ------
    ExportError
        Not a gust run folder, no tape, a target file that exists (nothing is overwritten).
    """
    if file_format not in ("csv", "parquet"):
        raise ExportError(f"--format: must be csv or parquet, got {file_format!r}")
    if units not in EXPORT_UNITS:
        raise ExportError(f"--units: must be one of {', '.join(EXPORT_UNITS)}, got {units!r}")
    run_dir = Path(run_dir)
    tape, scenario, summary = _read_run(run_dir)
    data_path = Path(out) if out is not None else Path(f"{scenario.name}.{file_format}")
    if data_path.suffix.lower() != f".{file_format}":
        raise ExportError(
            f"--out: {data_path} must end in .{file_format} for --format {file_format}"
        )
    scenario_path = data_path.with_suffix(".yaml")
    for target in (data_path, scenario_path):
        if target.exists() or target.is_symlink():
            raise ExportError(f"{target}: exists; nothing written (no file is overwritten)")
    if not data_path.parent.is_dir():
        raise ExportError(f"--out: {data_path.parent}: no such folder")

    angle, rate, accel, speed = EXPORT_UNITS[units]
    spec = scenario.instruments.resolve()
    tas_mps = scenario.flight.tas_mps
    columns = {
        "alpha_vane": f"alpha_vane_{_SUFFIX[angle]}",
        "pitch_rate": f"pitch_rate_{_SUFFIX[rate]}",
        "accel_up": f"accel_up_{_SUFFIX[accel]}",
        "tas": f"tas_{_SUFFIX[speed]}",
    }
    table = pd.DataFrame(
        {
            "time_s": tape["t_s"].to_numpy(),
            columns["alpha_vane"]: tape["alpha_vane_rad"].to_numpy() / ANGLE_UNITS[angle],
            columns["pitch_rate"]: tape["q_radps"].to_numpy() / RATE_UNITS[rate],
            columns["accel_up"]: tape["accel_up_mps2"].to_numpy() / ACCEL_UNITS[accel],
            columns["tas"]: np.full(len(tape), tas_mps / SPEED_UNITS[speed]),
        }
    )
    label = (
        f"SIMULATED DATA, not a flight: exported by gustpipe from the run folder of scenario "
        f"'{scenario.name}' (hash {summary.get('scenario_hash', '?')[:12]}), JSBSim "
        f"{scenario.aircraft} through synthetic turbulence, instrument preset "
        f"'{scenario.instruments.preset}'; the airspeed column is the run's constant "
        f"{tas_mps:g} m/s (the simulated instruments have no airspeed sensor)"
    )
    a = scenario.analysis
    analysis = a.model_dump(mode="json")
    analysis.pop("vane_to_wing_m", None)
    analysis["error_budget"] = {"enabled": False, "effects": None}
    recorded = {
        "experiment": "recorded",
        "name": f"{scenario.name}-recorded",
        "description": f"Simulated TR-89 data exported from the run of '{scenario.name}'.",
        "data": {
            "file": data_path.name,
            "time": {"column": "time_s", "unit": "s"},
            "channels": {
                "alpha_vane": {"column": columns["alpha_vane"], "unit": angle},
                "pitch_rate": {"column": columns["pitch_rate"], "unit": rate},
                "accel_up": {
                    "column": columns["accel_up"],
                    "unit": accel,
                    "sign": 1,
                    "senses_gravity": spec.accel_senses_gravity,
                    "zero": "none",
                },
                "tas": {"column": columns["tas"], "unit": speed},
            },
            "segment_s": [0.0, scenario.duration_s],
        },
        "geometry": {
            "vane_arm_m": spec.vane_arm_m,
            "vane_to_wing_m": summary["spectral"]["vane_to_wing_m"],
            "vane_upwash_factor": spec.vane_upwash_factor,
        },
        "drift_highpass": (
            {"order": spec.highpass_order, "corner_hz": spec.highpass_corner_hz}
            if spec.highpass is not None
            else None
        ),
        "analysis": analysis,
        "outputs": scenario.outputs.model_dump(mode="json"),
    }
    notes = [f"# {label}."]
    if a.reconstruction_correction == "invert_linear":
        analysis["reconstruction_correction"] = "none"
        notes.append(
            "# The run inverted its sensors' known dynamics (invert_linear), which a recorded "
            "scenario cannot describe: this scenario uses none, so its numbers differ from the run's."
        )
    scenario_text = (
        "\n".join(notes) + "\n" + yaml.safe_dump(recorded, sort_keys=False, allow_unicode=True)
    )

    def write_data(path: Path) -> None:
        if file_format == "csv":
            with open(path, "w", encoding="utf-8", newline="") as stream:
                stream.write(f"# {label}.\n")
                table.to_csv(stream, index=False)  # shortest repr: the numbers round-trip
        else:
            write_parquet(table, path)

    write_file_atomic(data_path, write_data)
    try:
        write_file_atomic(
            scenario_path, lambda path: path.write_text(scenario_text, encoding="utf-8")
        )
    except BaseException:
        data_path.unlink(missing_ok=True)
        raise
    return data_path, scenario_path
