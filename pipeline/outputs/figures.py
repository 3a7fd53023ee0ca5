"""Figures of a run that belong to no single analysis result (matplotlib object API, Agg-safe)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure


def time_history_figure(timeseries: pd.DataFrame, method: str = "eq. (1)") -> Figure:
    """Reconstructed gust and analysed acceleration, each beside the truth processed alike.

    Like with like: the reconstructed gust is drawn against the true vane gust band-limited at
    the recorder's Nyquist frequency and passed through the reconstruction's drift filter
    (``w_gust_vane_ref_mps``), the analysed acceleration against the true CG acceleration
    through the same filter (``accel_up_ref_mps2``); the raw truth is drawn faintly. The error
    that remains is the measurement chain's own (see the error budget). Columns missing from
    the table (older runs) are skipped.

    Parameters
    ----------
    timeseries : pandas.DataFrame
        The run's ``timeseries.parquet`` content.
    method : str, optional
        Reconstruction in words, for the legend.
    """
    figure = Figure(figsize=(10, 8), layout="constrained")
    gust_axes, accel_axes, attitude_axes = figure.subplots(3, 1, sharex=True)
    t = timeseries["t_s"]

    def draw(axes, raw, ref, estimate, labels):
        if raw in timeseries:
            axes.plot(t, timeseries[raw], lw=0.6, color="0.7", label=labels[0])
        if ref in timeseries:
            axes.plot(t, timeseries[ref], lw=1.0, color="C0", label=labels[1])
        if estimate in timeseries:
            axes.plot(t, timeseries[estimate], lw=0.8, color="C1", label=labels[2])
        if ref in timeseries and estimate in timeseries:
            error = timeseries[estimate] - timeseries[ref]
            axes.plot(t, error, lw=0.6, color="C3", label=labels[3])
            reference = timeseries[ref].to_numpy()
            estimated = timeseries[estimate].to_numpy()
            if np.ptp(reference) > 0.0 and np.ptp(estimated) > 0.0:
                correlation = f"{np.corrcoef(reference, estimated)[0, 1]:.3f}"
            else:  # calm air: a constant curve has no correlation
                correlation = "undefined (a constant signal)"
            axes.set_title(
                f"rms difference {np.sqrt(np.mean(error**2)):.3g}, "
                f"correlation {correlation} (same processing)",
                fontsize="medium",
            )
        axes.legend(loc="upper right", fontsize=8, ncol=2)

    draw(
        gust_axes,
        "w_gust_vane_true_mps",
        "w_gust_vane_ref_mps",
        "w_gust_est_mps",
        (
            "true vane gust, raw",
            "true vane gust, same processing (drift filter)",
            f"reconstructed, {method}",
            "reconstructed − true",
        ),
    )
    gust_axes.set_ylabel("vertical gust at the vane w_g [m/s]")
    draw(
        accel_axes,
        "accel_up_true_mps2",
        "accel_up_ref_mps2",
        "accel_up_hp_mps2",
        (
            "true CG acceleration, raw",
            "true CG acceleration, same processing",
            "accelerometer as analysed",
            "analysed − true",
        ),
    )
    if "accel_up_hp_mps2" not in timeseries and "accel_up_mps2" in timeseries:
        accel_axes.plot(t, timeseries["accel_up_mps2"], lw=0.8, label="accelerometer (recorded)")
        accel_axes.legend(loc="upper right", fontsize=8)
    accel_axes.set_ylabel("CG acceleration, up [m/s²]")
    for column, label in (("theta_true_rad", "pitch attitude θ"), ("alpha_vane_rad", "vane angle")):
        if column in timeseries:
            attitude_axes.plot(t, timeseries[column], lw=0.8, label=label)
    attitude_axes.set_ylabel("angle [rad]")
    has_truth = "w_gust_vane_true_mps" in timeseries
    # a recorded run (no truth) keeps its file's own clock
    attitude_axes.set_xlabel("time from record start t [s]" if has_truth else "time t [s]")
    attitude_axes.legend(loc="upper right", fontsize=8)
    attitude_axes.set_title("Attitude and vane angle (as recorded)", fontsize="medium")
    for axes in (gust_axes, accel_axes, attitude_axes):
        axes.grid(True, alpha=0.3)
    figure.suptitle(
        "Time histories: reconstruction and analysed acceleration against the truth"
        if has_truth
        else "Time histories: reconstructed gust and analysed acceleration (recorded data, no truth)"
    )
    return figure
