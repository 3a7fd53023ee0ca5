"""rerun recording of a run: time histories, the airplane's attitude, spectra, and a saved layout.

Everything is logged columnar (:func:`rerun.send_columns`), never sample by sample. Entity paths:

- ``/gust/<station>`` true gust at the wing AC, vane and tail, and ``/gust/reconstructed``;
- ``/measured/<channel>`` the recorded instrument channels;
- ``/truth/<state>`` the airplane's true states (attitude, rates, acceleration, altitude, speed);
- ``/airplane`` a 3-D transform (along-track position, altitude, attitude) and a wire-frame
  airplane for the spatial view;
- ``/spectra/<quantity>`` log10 of the spectra and the response function against the
  ``frequency_mhz`` sequence timeline (rerun's plots need a timeline; one step is 1 mHz).

Time series use the ``sim_time`` timeline (seconds from the record start); a recorded run's
(``experiment: recorded``) the ``record_time`` timeline (the data file's own clock), with every
channel but the gust under ``/measured`` (nothing in it is truth).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

#: Recorder columns that are instrument outputs (everything else is truth).
MEASURED_COLUMNS = ("alpha_vane_rad", "q_radps", "accel_up_mps2")
#: Gust columns and their entity names.
GUST_COLUMNS = {
    "w_gust_true_mps": "gust/wing_true_mps",
    "w_gust_vane_true_mps": "gust/vane_true_mps",
    "w_gust_tail_true_mps": "gust/tail_true_mps",
    "w_gust_est_mps": "gust/reconstructed_mps",
}
#: Spectra columns logged (log10 for densities).
SPECTRA_COLUMNS = (
    "p_ww",
    "p_aa",
    "gain",
    "io_ratio",
    "gain_reference",
    "phase_rad",
    "phase_reference_rad",
    "coherency",
    "rel_error",
)
#: Spectra columns shown in log10.
LOG_SPECTRA_COLUMNS = ("p_ww", "p_aa", "gain", "io_ratio", "gain_reference")


def entity_path(column: str, recorded: bool = False) -> str:
    """Entity path of a timeseries column.

    Parameters
    ----------
    column : str
        Column name of ``timeseries.parquet``.
    recorded : bool, optional
        The column is from recorded data (no truth): every non-gust column is measured.
    """
    if column in GUST_COLUMNS:
        return GUST_COLUMNS[column]
    if "gust" in column:  # airframe-fidelity gust inputs (centreline, lift-equivalent, hooks)
        return f"gust/{column}"
    if column in MEASURED_COLUMNS or recorded:
        return f"measured/{column}"
    return f"truth/{column}"


def _airplane_wireframe(span_m: float = 13.98, length_m: float = 10.16):
    """Line strips of a plan-view airplane in body axes (x forward, y right, z down) [m]."""
    half = span_m / 2
    return [
        [[4.46, 0.0, 0.0], [-length_m + 3.8, 0.0, 0.0]],  # boom tip to tail cone
        [[0.3, -half, 0.0], [0.3, half, 0.0]],  # wing
        [[-5.5, -2.4, 0.0], [-5.5, 2.4, 0.0]],  # horizontal tail
        [[-5.5, 0.0, 0.0], [-5.9, 0.0, -2.0]],  # fin
    ]


def _quaternions_xyzw(phi_rad, theta_rad, psi_rad) -> np.ndarray:
    """Body-to-local rotation quaternions (x, y, z, w) from Euler angles (z-y-x order)."""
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


def blueprint():
    """The saved layout: gusts, sensors and states stacked, 3-D attitude and spectra beside."""
    import rerun.blueprint as rrb

    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.TimeSeriesView(origin="/gust", name="Vertical gust [m/s]"),
                rrb.TimeSeriesView(origin="/measured", name="Measured channels (SI)"),
                rrb.TimeSeriesView(
                    origin="/truth",
                    name="Airplane true states (SI)",
                    contents=[
                        "/truth/accel_up_true_mps2",
                        "/truth/q_true_radps",
                        "/truth/theta_true_rad",
                        "/truth/alpha_true_rad",
                    ],
                ),
            ),
            rrb.Vertical(
                rrb.Spatial3DView(origin="/", contents=["/airplane/**"], name="Attitude"),
                rrb.TimeSeriesView(origin="/spectra", name="Spectra (log10) vs frequency [mHz]"),
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def write_recording(
    path: str | Path,
    timeseries: pd.DataFrame,
    spectra: pd.DataFrame | None = None,
    recording_id: str = "gustpipe",
    application_id: str = "gustpipe",
    recorded: bool = False,
) -> None:
    """Write the rerun recording of one run.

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
        rerun application id.
    recorded : bool, optional
        A recorded run's: the ``record_time`` timeline, every non-gust channel measured.
    """
    import rerun as rr

    rec = rr.RecordingStream(application_id, recording_id=recording_id, send_properties=False)
    timeline = "record_time" if recorded else "sim_time"
    times = rr.TimeColumn(timeline, duration=timeseries["t_s"].to_numpy())
    for column in timeseries.columns:
        if column == "t_s":
            continue
        values = timeseries[column].to_numpy(dtype=float)
        rr.send_columns(
            entity_path(column, recorded),
            indexes=[times],
            columns=rr.Scalars.columns(scalars=values),
            recording=rec,
        )
    needed = {"theta_true_rad", "phi_rad", "altitude_m", "tas_mps"}
    if needed <= set(timeseries.columns):
        n = len(timeseries)
        distance_m = np.concatenate(
            [
                [0.0],
                np.cumsum(
                    0.5
                    * (timeseries["tas_mps"].to_numpy()[1:] + timeseries["tas_mps"].to_numpy()[:-1])
                    * np.diff(timeseries["t_s"].to_numpy())
                ),
            ]
        )
        # rerun's 3-D view is z-up: local frame x = along track, y = left, z = up
        translations = np.column_stack(
            [distance_m, np.zeros(n), timeseries["altitude_m"].to_numpy()]
        )
        # body (x fwd, y right, z down) to z-up frame: flip y and z, so pitch-up stays nose-up
        quats = _quaternions_xyzw(
            timeseries["phi_rad"].to_numpy(), -timeseries["theta_true_rad"].to_numpy(), np.zeros(n)
        )
        rr.log(
            "airplane/shape",
            rr.LineStrips3D(
                [[[x, -y, -z] for x, y, z in strip] for strip in _airplane_wireframe()]
            ),
            static=True,
            recording=rec,
        )
        rr.send_columns(
            "airplane",
            indexes=[times],
            columns=rr.Transform3D.columns(translation=translations, quaternion=quats),
            recording=rec,
        )
    if spectra is not None and len(spectra):
        frequency = rr.TimeColumn(
            "frequency_mhz", sequence=np.round(spectra["f_hz"].to_numpy() * 1000).astype(np.int64)
        )
        for column in SPECTRA_COLUMNS:
            if column not in spectra:
                continue
            values = spectra[column].to_numpy(dtype=float)
            if column in LOG_SPECTRA_COLUMNS:
                with np.errstate(divide="ignore", invalid="ignore"):
                    values = np.log10(values)
                name = f"spectra/log10_{column}"
            else:
                name = f"spectra/{column}"
            rr.send_columns(
                name, indexes=[frequency], columns=rr.Scalars.columns(scalars=values), recording=rec
            )
    rec.save(str(path), default_blueprint=blueprint())
    rec.flush()


def read_entity_counts(path: str | Path) -> dict[str, int]:
    """Rows per entity path in an ``.rrd`` file (for checking recordings).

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
