# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # TR-89 reproduction: one case, then the eight
#
# NAL TR-89 (Ono & Yamane, 1965) flew a Queen Air through vertical gusts at four heights, two 15 s
# records each, reconstructed the gust from a nose-boom vane, a rate gyro and an accelerometer
# (eq. 1), estimated spectra and the gust response with Akaike's method, and counted the gust
# with an 11-level meter. This notebook walks through one case with the Python API and then runs
# the eight-case study (`gustpipe study scenarios/tr89/` does the same from the shell).
#
# Run it as a notebook: `pip install ".[notebook]"` in the checkout, then
# `jupytext --to ipynb --execute --run-path . notebooks/tr89_reproduction.py` (or open it in
# Jupyter through jupytext). The scenarios come from the installed package, so it runs from any folder; the
# study folder is written under `studies/` of the working directory.
#
# Set `TR89_NOTEBOOK_SHORT=1` for 5 s records (what CI runs); unset, the records are TR-89's 15 s.

# %%
# %matplotlib inline
import os
from pathlib import Path

import numpy as np
import yaml

from pipeline.analysis import counting, slope
from pipeline.data import scenarios_root
from pipeline.experiments import study
from pipeline.experiments.gust import run_scenario
from pipeline.outputs.report import table3_frame
from pipeline.scenario import parse_scenario

TR89 = scenarios_root() / "tr89"  # the eight shipped TR-89 scenarios
SHORT = os.environ.get("TR89_NOTEBOOK_SHORT") == "1"
DURATION_S = 5.0 if SHORT else 15.0
print(f"scenarios {TR89}, records of {DURATION_S:g} s")

# %% [markdown]
# ## One case: 580 m, record a
#
# The scenario is a YAML file; every key is documented in `docs/scenario.md`, the choices of the
# TR-89 cases (terrain, scale length, the calibrated gust intensity) in `docs/tr89.md`.

# %%
data = yaml.safe_load((TR89 / "580m_a.yaml").read_text())
data["duration_s"] = DURATION_S
scenario = parse_scenario(data).resolved()
turbulence = scenario.atmosphere.turbulence
print(
    f"{scenario.name}: {scenario.flight.altitude_m:g} m, TAS {scenario.flight.tas_mps:g} m/s, "
    f"sigma_w {turbulence.sigma_w_mps} m/s, L_w {turbulence.scale_length_m} m, "
    f"{turbulence.spanwise_strips} spanwise strips"
)

# %%
result = run_scenario(scenario)
timeseries = result.timeseries
summary = result.summary
print("stages [s]:", summary["wall_time_s"])
print(f"sigma of the reconstructed gust {summary['gust']['sigma_w_est_mps']:.3f} m/s")

# %% [markdown]
# The reconstructed gust (eq. 1, high-passed at 0.1 Hz) against the truth at the vane. The
# high-pass and the short record remove the long wavelengths, which is why TR-89's σ (Table 3)
# is well below the process σ_w; `pipeline.experiments.study.record_sigma_statistics` predicts by how much.

# %%
expected = study.record_sigma_statistics(
    turbulence.model,
    scenario.flight.tas_mps,
    turbulence.sigma_w_mps,
    turbulence.scale_length_m,
    scenario.duration_s,
    scenario.sample_rate_hz,
    band_limit_hz=scenario.sim_rate_hz / 2,
)
print(
    f"record sigma {np.std(timeseries['w_gust_est_mps']):.3f} m/s; expected "
    f"{expected.expected_mps:.3f} ± {expected.sd_mps:.3f} m/s (process {turbulence.sigma_w_mps} m/s)"
)
result.figures["time_history"]

# %% [markdown]
# TR-89 Fig. 5: gust and acceleration spectra (with the Ω axis), gain with sqrt(P_aa/P_ww),
# phase with the vane-to-wing delay removed, coherency and Goodman's relative error R(f).

# %%
result.figures["fig5_response"]

# %% [markdown]
# The spectral slope over 0.5–10 Hz (Whittle fit of the prewhitened periodogram) with its 95 %
# interval, and what the record length lets one expect of its scatter.

# %%
dt_s = 1.0 / scenario.sample_rate_hz
fitted = slope.fit(timeseries["w_gust_est_mps"].to_numpy(), dt_s, tas_mps=scenario.flight.tas_mps)
print(
    f"n = {fitted.slope:.3f} [{fitted.ci95[0]:.3f}, {fitted.ci95[1]:.3f}]; "
    f"expected scatter of one record {study.whittle_slope_stderr(scenario.duration_s):.3f}"
)
fitted.plot()

# %% [markdown]
# The counting meter (Appendix B): σ from each distribution (Table 3) and Figs. 6–10.

# %%
counts = counting.count(timeseries["w_gust_est_mps"].to_numpy(), dt_s, 0.5)
print({k: round(v, 3) for k, v in counts.sigma().items()})
counts.plot()

# %% [markdown]
# ## The eight cases
#
# `run_study` runs every scenario of the folder in worker processes, writes each run folder and the
# study folder (report.md, report.html, tables, figures). The override shortens the records here
# (in the short mode) and skips the per-run figures and recordings.

# %%
override = {"duration_s": DURATION_S, "outputs": {"figures": False, "recording": False}}
if SHORT:  # CI: no error budget either (it changes no number of the study)
    override["analysis"] = {"error_budget": {"enabled": False}}
out_dir = Path("studies") / ("tr89_notebook_short" if SHORT else "tr89_notebook")
result_8 = study.run_study(TR89, out_dir=out_dir, override=override)
print(
    f"{len(result_8.ok_cases)} cases ran, {len(result_8.failed)} failed; report {out_dir / 'report.md'}"
)

# %%
result_8.to_pandas()[["case", "slope", "ci95_lo", "ci95_hi", "stderr", "slope_truth_vane"]]

# %%
ensemble = result_8.ensemble
print(
    f"8-case mean n = {ensemble.slope:.3f} [{ensemble.ci95[0]:.3f}, {ensemble.ci95[1]:.3f}] "
    f"(TR-89: -1.7; -5/3 = {-5 / 3:.3f})"
)

# %% [markdown]
# Table 3: σ from each distribution, record a / record b, TR-89's value in brackets.

# %%
table3_frame(result_8)

# %% [markdown]
# The verdict on each of TR-89's findings, decided by its pre-registered criteria
# (`study.CLAIMS`), with the inputs that make part of it true by construction and what the
# pipeline measured that could have come out otherwise.

# %%
for finding in result_8.findings:
    print(f"Finding {finding.number}: {finding.status}")
    for result in finding.criteria:
        mark = {True: "pass", False: "FAIL", None: "n/a"}[result.passed]
        decisive = " (decisive)" if result.criterion.decisive else ""
        print(f"  [{mark}]{decisive} {result.criterion.text}: {result.measured}")
    for item in finding.by_construction:
        print(f"  by construction: {item.input} = {item.value}")
    print()

# %%
result_8.plot("fig5_overlay")
