"""Study-level figures of a TR-89 study: every case on one set of axes, coloured by height.

Per-case figures (Fig. 5, Figs. 6–10, Figs. 11–14 of one record) are in each run folder; these
overlay the cases the way the report compares them. Every function takes a
:class:`pipeline.experiments.study.StudyResult` and returns a :class:`matplotlib.figure.Figure` (object API,
no pyplot, no global state). Fonts are set per element: 11 pt labels, 10 pt ticks.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

LABEL_PT = 11
TICK_PT = 10
TITLE_PT = 12
_LINESTYLES = ("-", "--", ":", "-.")


def _style(ax, xlabel: str | None = None, ylabel: str | None = None, title: str | None = None):
    if xlabel:
        ax.set_xlabel(xlabel, fontsize=LABEL_PT)
    if ylabel:
        ax.set_ylabel(ylabel, fontsize=LABEL_PT)
    if title:
        ax.set_title(title, fontsize=TITLE_PT)
    ax.tick_params(labelsize=TICK_PT)
    ax.grid(True, which="both", alpha=0.3)


def height_colours(study) -> dict[float, str]:
    """Colour of each height (tab10 in height order).

    Parameters
    ----------
    study : pipeline.experiments.study.StudyResult
    """
    heights = sorted({c.altitude_m for c in study.ok_cases})
    return {h: f"C{i % 10}" for i, h in enumerate(heights)}


def _linestyles(study) -> dict[str, str]:
    """Solid for the first record of a height, dashed for the second, …"""
    seen: dict[float, int] = {}
    styles = {}
    for case in study.ok_cases:
        index = seen.get(case.altitude_m, 0)
        seen[case.altitude_m] = index + 1
        styles[case.name] = _LINESTYLES[index % len(_LINESTYLES)]
    return styles


def _omega_axis(ax, tas_mps: float) -> None:
    top = ax.secondary_xaxis(
        "top",
        functions=(
            lambda f: 2.0 * np.pi * np.asarray(f) / tas_mps,
            lambda omega: np.asarray(omega) * tas_mps / (2.0 * np.pi),
        ),
    )
    top.set_xlabel(f"Ω = 2πf/u_T [rad/m] (u_T = {tas_mps:.0f} m/s)", fontsize=LABEL_PT)
    top.tick_params(labelsize=TICK_PT)


def _positive(values) -> np.ndarray:
    values = np.asarray(values, dtype=float)
    return np.where(values > 0, values, np.nan)


def _empty(message: str) -> Figure:
    figure = Figure(figsize=(6, 2.5), layout="constrained")
    ax = figure.subplots()
    ax.text(0.5, 0.5, message, ha="center", va="center", fontsize=LABEL_PT)
    ax.set_axis_off()
    return figure


def slopes_figure(study) -> Figure:
    """Per-case slopes with 95 % intervals, the true vane gust's, the means, −5/3, −2, TR-89.

    Parameters
    ----------
    study : pipeline.experiments.study.StudyResult
        The study [-].
    """
    table = study.slopes
    if table.empty:
        return _empty("no slopes: no case ran")
    colours = height_colours(study)
    figure = Figure(figsize=(8.5, 0.45 * len(table) + 2.6), layout="constrained")
    ax = figure.subplots()
    y = np.arange(len(table))[::-1]
    ax.axvspan(-1.8, -1.6, color="0.85", label="TR-89 range −1.8 … −1.6")
    ax.axvline(-5.0 / 3.0, color="k", lw=1.2, label="−5/3 (Kolmogorov)")
    ax.axvline(-2.0, color="0.4", lw=1.0, ls=":", label="−2 (then in use)")
    for yi, (_, row) in zip(y, table.iterrows(), strict=True):
        colour = colours[row["altitude_m"]]
        ax.errorbar(
            row["slope"],
            yi,
            xerr=[[row["slope"] - row["ci95_lo"]], [row["ci95_hi"] - row["slope"]]],
            fmt="o",
            color=colour,
            capsize=3,
        )
        ax.plot(row["slope_truth_vane"], yi - 0.25, "x", color=colour, ms=6)
    labels = list(table["case"])
    if study.ensemble is not None:
        for offset, (ens, _label) in enumerate(
            ((study.ensemble, "mean (inverse variance)"), (study.ensemble_t, "mean (t)"))
        ):
            yi = -1.5 - offset
            ax.errorbar(
                ens.slope,
                yi,
                xerr=[[ens.slope - ens.ci95[0]], [ens.ci95[1] - ens.slope]],
                fmt="D",
                color="k",
                capsize=4,
            )
        y = np.concatenate([y, [-1.5, -2.5]])
        labels += ["mean (inverse variance)", "mean (t)"]
    ax.plot([], [], "x", color="0.3", label="true vane gust, same fit")
    ax.set_yticks(y, labels, fontsize=TICK_PT)
    _style(
        ax, "spectral slope n of P_ww ∝ f^n, 0.5–10 Hz [-]", None, "Gust spectrum slope (finding 1)"
    )
    ax.legend(fontsize=9, loc="lower left")
    return figure


def gust_spectra_figure(study) -> Figure:
    """P_ww of every case with the Ω axis and an f^−5/3 reference.

    Parameters
    ----------
    study : pipeline.experiments.study.StudyResult
        The study [-].
    """
    cases = [c for c in study.ok_cases if c.spectra is not None]
    if not cases:
        return _empty("no spectra: no case ran")
    colours, styles = height_colours(study), _linestyles(study)
    figure = Figure(figsize=(8.5, 6.0), layout="constrained")
    ax = figure.subplots()
    for case in cases:
        table = case.spectra[case.spectra["f_hz"] > 0]
        ax.loglog(table["f_hz"], _positive(table["p_ww"]), color=colours[case.altitude_m],
                  ls=styles[case.name], lw=1.1, label=case.name)  # fmt: skip
    f_ref = np.array([0.5, 10.0])
    at_1hz = []
    for case in cases:  # P_ww at 1 Hz from the valid estimates, for the reference lines' level
        rows = case.spectra[np.isfinite(case.spectra["p_ww"]) & (case.spectra["p_ww"] > 0)]
        if len(rows) >= 2:
            at_1hz.append(float(np.interp(1.0, rows["f_hz"], rows["p_ww"])))
    if at_1hz:
        level = float(np.median(at_1hz))
        ax.loglog(f_ref, level * f_ref ** (-5.0 / 3.0), "k-", lw=2, alpha=0.6, label="f^−5/3")
        ax.loglog(f_ref, level * f_ref**-2.0, "k:", lw=2, alpha=0.6, label="f^−2")
    ax.axvspan(0.5, 10.0, color="0.93", zorder=0)
    _omega_axis(ax, float(np.mean([c.tas_mps for c in cases])))
    _style(ax, "f [Hz]", "P_ww, reconstructed gust [(m/s)²/Hz]", None)
    ax.legend(fontsize=8, ncol=2)
    return figure


def fig5_overlay_figure(study) -> Figure:
    """TR-89 Fig. 5 with every case: P_ww (Ω axis), P_aa, gain with sqrt(P_aa/P_ww), phase,
    coherency, R — six stacked panels against frequency.

    Parameters
    ----------
    study : pipeline.experiments.study.StudyResult
        The study [-].
    """
    cases = [c for c in study.ok_cases if c.spectra is not None]
    if not cases:
        return _empty("no spectra: no case ran")
    colours, styles = height_colours(study), _linestyles(study)
    figure = Figure(figsize=(9.0, 16.0), layout="constrained")
    axes = figure.subplots(6, 1, sharex=True)
    ax_ww, ax_aa, ax_gain, ax_phase, ax_coh, ax_r = axes
    drawn: set[float] = set()
    for case in cases:  # the runs' linear reference of the airframe, once per height
        table = case.spectra[(case.spectra["f_hz"] > 0) & (case.spectra["f_hz"] <= 20.0)]
        if "gain_reference" not in table or case.altitude_m in drawn:
            continue
        drawn.add(case.altitude_m)
        style = {"color": colours[case.altitude_m], "lw": 3.5, "alpha": 0.3}
        ax_gain.loglog(table["f_hz"], _positive(table["gain_reference"]), **style)
        ax_phase.semilogx(
            table["f_hz"], np.unwrap(table["phase_reference_rad"].to_numpy()), **style
        )
        if "coherency_reference" in table:
            ax_coh.semilogx(table["f_hz"], table["coherency_reference"], **style)
    for case in cases:
        table = case.spectra[(case.spectra["f_hz"] > 0) & (case.spectra["f_hz"] <= 20.0)]
        style = {"color": colours[case.altitude_m], "ls": styles[case.name], "lw": 1.0}
        f_hz = table["f_hz"]
        ax_ww.loglog(f_hz, _positive(table["p_ww"]), label=case.name, **style)
        ax_aa.loglog(f_hz, _positive(table["p_aa"]), **style)
        ax_gain.loglog(f_hz, _positive(table["gain"]), **style)
        ax_gain.loglog(f_hz, _positive(table["io_ratio"]), color=style["color"], ls=":", lw=0.8)
        ax_phase.semilogx(f_hz, np.unwrap(table["phase_rad"].to_numpy()), **style)
        ax_coh.semilogx(f_hz, table["coherency"], **style)
        ax_r.loglog(f_hz, _positive(table["rel_error"]), **style)
    _omega_axis(ax_ww, float(np.mean([c.tas_mps for c in cases])))
    for ax in axes:
        ax.axvline(4.0, color="0.5", lw=0.8, ls="--")
        ax.axvline(6.0, color="0.5", lw=0.8, ls="-.")
    _style(ax_ww, None, "P_ww [(m/s)²/Hz]", "Fig. 5, all cases (dashed: 4 Hz, dash-dot: 6 Hz)")
    _style(ax_aa, None, "P_aa [(m/s²)²/Hz]")
    _style(ax_gain, None, "|A| [(m/s²)/(m/s)]")
    ax_gain.plot([], [], "k:", lw=0.8, label="sqrt(P_aa/P_ww)")
    ax_gain.plot([], [], "k-", lw=1.0, label="|A|")
    if drawn:
        ax_gain.plot([], [], "k-", lw=3.5, alpha=0.3, label="linear reference (run)")
    ax_gain.legend(fontsize=8)
    _style(ax_phase, None, "phase φ, delay removed [rad]")
    _style(ax_coh, None, "coherency γ² [-]")
    ax_coh.set_ylim(0.0, 1.05)
    _style(ax_r, "f [Hz]", "relative error R [-]")
    ax_ww.legend(fontsize=8, ncol=2)
    return figure


def frf_homogeneity_figure(frf) -> Figure:
    """Group gains and phases below 4 Hz with ±2 sd and the homogeneity p-values.

    Parameters
    ----------
    frf : pipeline.experiments.study.FrfHomogeneity
    """
    figure = Figure(figsize=(8.5, 9.0), layout="constrained")
    ax_gain, ax_phase, ax_p = figure.subplots(3, 1, sharex=True)
    width = 0.04 * (len(frf.groups) - 1)
    for index, label in enumerate(frf.groups):
        offset = (index - (len(frf.groups) - 1) / 2) * 0.04 if width else 0.0
        response = frf.group_response[index]
        sd = np.sqrt(frf.group_variance[index])
        colour = f"C{index % 10}"
        f_hz = frf.f_hz + offset
        ax_gain.errorbar(f_hz, np.abs(response), yerr=2 * sd, fmt="o-", color=colour, capsize=3,
                         ms=4, label=label)  # fmt: skip
        with np.errstate(invalid="ignore", divide="ignore"):
            phase_sd = np.where(np.abs(response) > 0, sd / np.abs(response), np.nan)
        ax_phase.errorbar(f_hz, np.angle(response), yerr=2 * phase_sd, fmt="o-", color=colour,
                          capsize=3, ms=4)  # fmt: skip
    unit = "[(m/s²)/(m/s)]" if frf.normalisation == "none" else "[(m/s²)/(m/s)/(kg/m²/s)]"
    kind = "divided by ρV" if frf.normalisation == "rho_v" else "as estimated"
    _style(ax_gain, None, f"|A| {unit}", f"Response by height below 4 Hz (±2 sd), {kind}")
    ax_gain.legend(fontsize=9)
    _style(ax_phase, None, "phase φ [rad]")
    ax_p.semilogy(frf.f_hz, frf.p_between, "ko-", label="p, between heights")
    ax_p.axhline(frf.level / frf.f_hz.size, color="C3", ls="--", label="Bonferroni 5 % line")
    _style(ax_p, "f [Hz]", "p-value [-]")
    ax_p.legend(fontsize=9)
    return figure


def frf_figure(study) -> Figure:
    """:func:`frf_homogeneity_figure` of the study's raw-response test.

    Parameters
    ----------
    study : pipeline.experiments.study.StudyResult
        The study [-].
    """
    if study.frf is None:
        return _empty("no homogeneity test: fewer than two heights ran")
    return frf_homogeneity_figure(study.frf)


def distributions_figure(study) -> Figure:
    """TR-89 Figs. 6–10: normalised distributions N·σ/(ΣN·Δw) of every case with the Gaussian.

    Parameters
    ----------
    study : pipeline.experiments.study.StudyResult
        The study [-].
    """
    from pipeline.analysis.counting import FIGURE_DISTRIBUTIONS

    cases = [c for c in study.ok_cases if c.counts is not None]
    if not cases:
        return _empty("no counts: no case ran")
    colours = height_colours(study)
    titles = {
        "time_above": "Fig. 6: time above level",
        "level_crossing": "Fig. 7: level crossings",
        "maxima": "Fig. 8: maxima",
        "minima": "Fig. 9: minima",
        "zero_crossing_extremes": "Fig. 10: zero-crossing extremes",
    }
    figure = Figure(figsize=(13.0, 8.0), layout="constrained")
    axes = figure.subplots(2, 3).ravel()
    u = np.linspace(-4.0, 4.0, 401)
    for ax, name in zip(axes, FIGURE_DISTRIBUTIONS, strict=False):
        ax.plot(
            u, np.exp(-0.5 * u**2) / math.sqrt(2 * math.pi), color="k", lw=1.5, label="Gaussian"
        )
        for case in cases:
            rows = case.counts[case.counts["distribution"] == name]
            ax.plot(rows["w_over_sigma"], rows["normalized"], "o", ms=4, alpha=0.75,
                    color=colours[case.altitude_m])  # fmt: skip
        ax.set_xlim(-4.0, 4.0)
        _style(ax, "w_g/σ [-]", "N·σ/(ΣN·Δw_g) [-]", titles[name])
    legend_ax = axes[-1]
    for height, colour in colours.items():
        legend_ax.plot([], [], "o", color=colour, label=f"{height:g} m")
    legend_ax.plot([], [], "k-", label="Gaussian density")
    legend_ax.legend(loc="center", fontsize=LABEL_PT, frameon=False)
    legend_ax.set_axis_off()
    return figure


def deadband_figure(study) -> Figure:
    """TR-89 Figs. 11–14: count and σ ratios against D/σ(S), every case and their mean.

    Parameters
    ----------
    study : pipeline.experiments.study.StudyResult
        The study [-].
    """
    table = study.deadband
    if table.empty:
        return _empty("no dead-band study: no case ran")
    colours = height_colours(study)
    panels = (
        ("n_co_ratio", "N_co(D)/N_co(S) [-]", "Fig. 11: zero-level crossings"),
        ("sum_np_ratio", "ΣN_p(D)/ΣN_p(S) [-]", "Fig. 12: total maxima"),
        ("sigma_c_ratio", "σ_c(D)/σ_c(S) [-]", "Fig. 13: σ from level crossings"),
        ("sigma_p_ratio", "σ_p(D)/σ_p(S) [-]", "Fig. 14: σ from maxima"),
    )
    figure = Figure(figsize=(11.0, 8.5), layout="constrained")
    axes = figure.subplots(2, 2, sharex=True).ravel()
    mean = table.groupby("deadband_over_sigma").mean(numeric_only=True)
    for ax, (column, label, title) in zip(axes, panels, strict=True):
        for _case, rows in table.groupby("case", sort=False):
            ax.plot(rows["deadband_over_sigma"], rows[column], "-", lw=0.9, alpha=0.7,
                    color=colours[rows["altitude_m"].iloc[0]])  # fmt: skip
        ax.plot(mean.index, mean[column], "ko-", lw=2, ms=4, label="mean of the cases")
        ax.axvline(0.4, color="0.5", ls="--", lw=0.8)
        _style(ax, "D/σ(S) [-]", label, title)
    for ax in axes[:2]:
        ax.set_ylim(bottom=0.0)
    for ax in axes[2:]:
        ax.set_ylim(0.7, 1.15)
    for height, colour in colours.items():
        axes[0].plot([], [], "-", color=colour, label=f"{height:g} m")
    axes[0].legend(fontsize=9)
    return figure


def sigma_figure(study) -> Figure:
    """Table 3 as a picture: our σ per distribution against TR-89's, by height.

    Parameters
    ----------
    study : pipeline.experiments.study.StudyResult
        The study [-].
    """
    table = study.sigmas
    if table.empty:
        return _empty("no σ: no case ran")
    colours = height_colours(study)
    figure = Figure(figsize=(12.0, 5.2), layout="constrained")
    axes = figure.subplots(1, 2)
    ax, ax_exp = axes
    headings = dict(zip(table["distribution"], table["heading"], strict=False))
    basis = dict(zip(table["distribution"], table["basis"], strict=False))
    markers = dict(zip(headings, "osD^vPX*", strict=False))
    for _, row in table.iterrows():
        calibrated = row["basis"] == "calibrated"
        ax.plot(row["tr89_sigma_mps"], row["sigma_mps"], markers[row["distribution"]],
                color=colours[row["altitude_m"]], ms=6, alpha=0.8,
                mfc="none" if calibrated else colours[row["altitude_m"]])  # fmt: skip
    limits = [0.0, 1.1 * float(np.nanmax(table[["sigma_mps", "tr89_sigma_mps"]].to_numpy()))]
    ax.plot(limits, limits, "k-", lw=1)
    ax.set_xlim(limits)
    ax.set_ylim(limits)
    for key, marker in markers.items():
        note = " — calibrated" if basis[key] == "calibrated" else ""
        ax.plot([], [], marker, color="0.3", mfc="none" if note else "0.3",
                label=headings[key] + note)  # fmt: skip
    for height, colour in colours.items():
        ax.plot([], [], "s", color=colour, label=f"{height:g} m")
    ax.legend(fontsize=7.5, ncol=2)
    _style(ax, "TR-89 Table 3 σ [m/s]", "simulated σ [m/s]", "σ per distribution")
    base = table[table["distribution"] == "time_above"]
    for _, row in base.iterrows():
        ax_exp.errorbar(row["altitude_m"], row["expected_sigma_mps"], yerr=2 * row["expected_sd_mps"],
                        fmt="_", color="0.3", capsize=6, ms=14)  # fmt: skip
        ax_exp.plot(row["altitude_m"], row["sigma_mps"], "o", color=colours[row["altitude_m"]])
        ax_exp.plot(row["altitude_m"], row["tr89_sigma_mps"], "k*", ms=10)
    ax_exp.plot([], [], "_", color="0.3", ms=14, label="expected for the record, ±2 sd")
    ax_exp.plot([], [], "o", color="0.5", label="simulated (time above level)")
    ax_exp.plot([], [], "k*", ms=10, label="TR-89 (time above level)")
    ax_exp.legend(fontsize=8)
    _style(ax_exp, "altitude [m]", "σ [m/s]", "σ of the records against the calibration")
    return figure


def segments_figure(study) -> Figure:
    """Long records: their 15 s segments' slopes and σ beside the full record's estimate.

    Parameters
    ----------
    study : pipeline.experiments.study.StudyResult
        The study [-].
    """
    table = study.segments
    if table.empty:
        return _empty("no long records in this study")
    colours = height_colours(study)
    figure = Figure(figsize=(11.0, 4.8), layout="constrained")
    ax_slope, ax_sigma = figure.subplots(1, 2)
    for index, (case, rows) in enumerate(table.groupby("case", sort=False)):
        colour = colours[rows["altitude_m"].iloc[0]]
        jitter = index + 0.15 * np.linspace(-1, 1, len(rows))
        ax_slope.plot(jitter, rows["slope"], ".", color=colour, alpha=0.6)
        ax_sigma.plot(jitter, rows["sigma_record_mps"], ".", color=colour, alpha=0.6)
        full = next(c for c in study.ok_cases if c.name == case)
        ax_slope.errorbar(index + 0.35, full.slope_fit.slope,
                          yerr=[[full.slope_fit.slope - full.slope_fit.ci95[0]],
                                [full.slope_fit.ci95[1] - full.slope_fit.slope]],
                          fmt="D", color="k", capsize=4)  # fmt: skip
        ax_sigma.plot(index + 0.35, full.sigma_record_mps, "kD")
    names = list(dict.fromkeys(table["case"]))
    for ax in (ax_slope, ax_sigma):
        ax.set_xticks(range(len(names)), names, rotation=20, fontsize=TICK_PT)
    ax_slope.axhline(-5.0 / 3.0, color="k", lw=1)
    _style(ax_slope, None, "slope n [-]", "15 s segments (dots) and the whole record (◆, 95 %)")
    _style(ax_sigma, None, "σ of the record [m/s]", "σ: 15 s segments and the whole record")
    return figure


#: Figure name → function of a StudyResult.
FIGURES = {
    "slopes": slopes_figure,
    "gust_spectra": gust_spectra_figure,
    "fig5_overlay": fig5_overlay_figure,
    "frf_homogeneity": frf_figure,
    "distributions": distributions_figure,
    "deadband": deadband_figure,
    "sigma_table": sigma_figure,
    "segments": segments_figure,
}


def study_figures(study) -> dict[str, Figure]:
    """Every study figure that has data (``segments`` only with long records).

    Parameters
    ----------
    study : pipeline.experiments.study.StudyResult

    Returns
    -------
    dict of str to matplotlib.figure.Figure
    """
    names = [n for n in FIGURES if n != "segments" or not study.segments.empty]
    return {name: FIGURES[name](study) for name in names}
