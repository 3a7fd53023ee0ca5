"""The TR-89 study: calibration formulas against Monte Carlo, the homogeneity test, the shipped
scenarios, `gustpipe study` end to end (the issue's acceptance), and `gustpipe run`'s folder.

Tolerances of Monte Carlo checks are 4 standard errors of the simulated quantity (the reason is
given at each); the study itself runs the shipped eight cases once (module fixture)."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import scipy.signal
import scipy.stats
import yaml

from pipeline import atmosphere
from pipeline.analysis import slope, spectral
from pipeline.cli import main
from pipeline.experiments import study
from pipeline.published import TR89_TABLE3_MPS
from pipeline.scenario import load_scenario

REPO = Path(__file__).resolve().parent.parent
TR89 = REPO / "scenarios" / "tr89"
TR89_LONG = REPO / "scenarios" / "tr89_long"
TAS_BY_HEIGHT = {180.0: 74.0, 300.0: 76.0, 580.0: 75.0, 1520.0: 79.0}
RUN_FILES = ("scenario.yaml", "timeseries.parquet", "spectra.parquet", "counts.parquet",
             "summary.json")  # fmt: skip


# -- calibration against brute force -------------------------------------------------------------
def test_record_sigma_matches_monte_carlo_of_a_synthesized_field():
    # one long von Kármán field, sampled at 100 Hz, causal 2nd-order 0.1 Hz high-pass from a long
    # pre-roll, cut into 15 s records: mean s² and sd of s against the Gaussian theory
    tas, scale, fs, duration, n_records = 75.0, 342.6, 100.0, 15.0, 800
    preroll_s = 40.0
    total_s = n_records * duration + preroll_s
    field = atmosphere.synthesize("von_karman", 1.0, scale, tas * total_s + 10.0, tas / 200.0, 8)
    gust = field.sample(np.arange(int(total_s * fs)) * tas / fs)
    sos = scipy.signal.butter(2, 0.1, btype="highpass", fs=fs, output="sos")
    records = scipy.signal.sosfilt(sos, gust)[int(preroll_s * fs) :].reshape(n_records, -1)
    s = records.std(axis=1)  # ddof=0: the record mean removed, as the theory's A = I − 11ᵀ/N
    theory = study.record_sigma_statistics(
        "von_karman", tas, 1.0, scale, duration, fs, 2, 0.1, band_limit_hz=100.0
    )
    assert theory.exact and theory.n_samples == 1500
    # 4 standard errors of the mean of s² over nearly independent records (15 s ≫ the 1.6 s
    # memory of the high-pass)
    se_var = np.std(s**2, ddof=1) / math.sqrt(n_records)
    assert abs(np.mean(s**2) - theory.expected_mps**2) < 4 * se_var
    # sd of s: 4 standard errors of a sample sd, sd/sqrt(2(n − 1)), plus 3 % for the delta method
    sd = np.std(s, ddof=1)
    assert abs(sd - theory.sd_mps) < 4 * sd / math.sqrt(2 * (n_records - 1)) + 0.03 * theory.sd_mps
    # the record sees well under half of the process variance at this scale length
    assert 0.35 < theory.variance_fraction < 0.42


def test_variance_fraction_agrees_with_the_sampled_theory_and_limits():
    # two independent computations: quad of the continuous formula, DCT + quadratic form of the
    # sampled record (nearly no aliasing with a 10 kHz band limit and 1 kHz sampling)
    for model, scale in (("von_karman", 90.0), ("von_karman", 762.0), ("dryden", 300.0)):
        continuous = study.record_variance_fraction(model, 75.0, scale, 15.0)
        sampled = study.record_sigma_statistics(
            model, 75.0, 1.0, scale, 15.0, 200.0, band_limit_hz=1.0e4
        ).variance_fraction
        assert abs(sampled / continuous - 1.0) < 5e-3  # discrete vs continuous mean removal
    # no high-pass, a very long record: the whole variance
    assert study.record_variance_fraction("von_karman", 75.0, 100.0, 1.0e5, 2, None) > 0.99
    # a short record sees less; a high-pass removes more
    short = study.record_variance_fraction("von_karman", 75.0, 300.0, 5.0)
    long_ = study.record_variance_fraction("von_karman", 75.0, 300.0, 600.0)
    assert short < long_
    assert study.record_variance_fraction("von_karman", 75.0, 300.0, 15.0, 2, None) > long_


def test_calibrated_sigma_inverts_the_fraction():
    fraction = study.record_variance_fraction("von_karman", 76.0, 210.0, 15.0)
    sigma_w = study.calibrated_sigma_w_mps(0.645, "von_karman", 76.0, 210.0)
    assert sigma_w * math.sqrt(fraction) == pytest.approx(0.645, rel=1e-12)
    with pytest.raises(ValueError, match="target_sigma_mps"):
        study.calibrated_sigma_w_mps(0.0, "von_karman", 76.0, 210.0)
    with pytest.raises(ValueError, match="highpass_order"):
        study.record_variance_fraction("von_karman", 76.0, 210.0, 15.0, highpass_order=0)


def test_whittle_stderr_is_the_scatter_of_fitted_slopes():
    # 400 records of Gaussian noise with an exact f^(−5/3) spectrum (flat below 0.05 Hz), each the
    # first 15 s of an 8× longer periodic synthesis; fitted like the pipeline does
    rng = np.random.default_rng(3)
    fs, n, n_records = 100.0, 1500, 400
    f_hz = np.fft.rfftfreq(8 * n, 1 / fs)
    amplitude = np.sqrt(np.maximum(f_hz, 0.05) ** (-5.0 / 3.0))
    amplitude[0] = 0.0
    coefficients = amplitude * (
        rng.normal(size=(n_records, f_hz.size)) + 1j * rng.normal(size=(n_records, f_hz.size))
    )
    records = np.fft.irfft(coefficients, n=8 * n, axis=1)[:, :n]
    slopes = np.array([slope.fit(r, 1 / fs).slope for r in records])
    expected = study.whittle_slope_stderr(15.0, fs, (0.5, 10.0))
    assert 0.11 < expected < 0.13  # what the digest calls ≈ 0.12–0.15 for 15 s
    # 4 standard errors of a sample sd (sd/sqrt(2(n − 1)) = 3.5 %)
    sd = slopes.std(ddof=1)
    assert abs(sd - expected) < 4 * sd / math.sqrt(2 * (n_records - 1))
    # the estimator is unbiased for a pure power law: 4 standard errors of the mean
    assert abs(slopes.mean() + 5.0 / 3.0) < 4 * sd / math.sqrt(n_records)
    assert study.whittle_slope_stderr(600.0) == pytest.approx(expected / math.sqrt(40), rel=0.05)


def test_expected_whittle_slope():
    # pure power law (outer scale far below the band) and no aliasing: exactly −5/3
    pure = study.expected_whittle_slope("power_law", 75.0, 2000.0, 15.0, band_limit_hz=50.0)
    assert pure == pytest.approx(-5.0 / 3.0, abs=2e-3)
    # von Kármán is a little flatter near L_wΩ ≈ 5, aliasing flattens a little more
    alias_free = study.expected_whittle_slope("von_karman", 74.0, 90.0, 15.0, band_limit_hz=50.0)
    aliased = study.expected_whittle_slope("von_karman", 74.0, 90.0, 15.0, band_limit_hz=100.0)
    assert -1.667 < alias_free < -1.64
    assert alias_free < aliased < alias_free + 0.03
    # the spline sampling of the synthesised field damps what would fold: between the two
    splined = study.expected_whittle_slope(
        "von_karman", 74.0, 90.0, 15.0, band_limit_hz=100.0, grid_dx_m=74.0 / 200.0
    )
    assert alias_free < splined < aliased
    assert study.expected_whittle_slope("dryden", 75.0, 300.0, 15.0) == pytest.approx(-2, abs=0.05)


# -- the frequency-response homogeneity test -------------------------------------------------------
def test_response_variance_is_goodmans_region():
    coherency = np.array([0.3, 0.6, 0.9, 0.99])
    gain = np.array([1.0, 2.0, 0.5, 1.5])
    n_dof = 14.4
    _, rel_error = spectral.goodman(coherency, n_dof, 0.95)
    v = study.response_variance(gain, coherency, n_dof)
    quantile = scipy.stats.f.ppf(0.95, 2, 2 * (n_dof - 1))
    np.testing.assert_allclose(2 * v * quantile / gain**2, rel_error**2, rtol=1e-12)
    # undefined R (γ̂² ≥ 1 or below the null threshold): no information
    v = study.response_variance([1.0, 1.0], [1.2, 0.5], n_dof, rel_error=[np.nan, 0.4])
    assert v[0] == np.inf and np.isfinite(v[1])


def _simulated_groups(rng, shift_sd=0.0, n_freq=7):
    """Four groups of two records sharing one response; group 0 shifted by shift_sd sd."""
    truth = 1.5 * np.exp(-1j * np.linspace(0.2, 1.0, n_freq))
    responses, variances, labels = [], [], []
    for group in range(4):
        for _ in range(2):
            v = rng.uniform(0.002, 0.02, n_freq)
            noise = np.sqrt(v) * (rng.normal(size=n_freq) + 1j * rng.normal(size=n_freq))
            offset = shift_sd * np.sqrt(v / 2) if group == 0 else 0.0
            responses.append(truth + noise + offset)
            variances.append(v)
            labels.append(f"{group}")
    rel = [np.full(n_freq, 0.1)] * len(responses)
    return responses, variances, rel, labels, np.linspace(1.0, 4.0, n_freq)


def test_homogeneity_test_has_its_size_and_power():
    rng = np.random.default_rng(11)
    trials = 1500
    single, adjusted = [], []
    for _ in range(trials):
        result = study.frf_homogeneity(*_simulated_groups(rng))
        single.append(result.p_between[0])
        adjusted.append(result.p_between_adjusted)
    single = np.array(single)
    # known variances (no n_dof): Q ~ χ²₆ exactly, so p is uniform; 4 binomial standard errors
    se = math.sqrt(0.05 * 0.95 / trials)
    assert abs(np.mean(single < 0.05) - 0.05) < 4 * se
    assert abs(np.mean(single) - 0.5) < 4 * math.sqrt(1 / 12 / trials)
    # Bonferroni over 7 frequencies is conservative
    assert np.mean(np.array(adjusted) < 0.05) < 0.05 + 4 * se
    # a shift of 3 sd (of the group mean) in one group out of four is found nearly always
    found = [
        study.frf_homogeneity(*_simulated_groups(rng, shift_sd=6.0)).p_between_adjusted < 0.05
        for _ in range(200)
    ]
    assert np.mean(found) > 0.9
    # estimated variances (F reference, heavier tails) make small p-values larger than χ²'s
    args = _simulated_groups(np.random.default_rng(1), shift_sd=3.0)
    with_f = study.frf_homogeneity(*args, n_dof=14.4).p_between
    with_chi2 = study.frf_homogeneity(*args).p_between
    tail = with_chi2 < 0.2
    assert tail.any() and (with_f[tail] > with_chi2[tail]).all()


def test_homogeneity_rejects_bad_input():
    with pytest.raises(ValueError, match="at least two"):
        study.frf_homogeneity([np.ones(3)], [np.ones(3)], [np.ones(3)], ["a"], np.arange(3))
    with pytest.raises(ValueError, match="one entry each"):
        study.frf_homogeneity(
            [np.ones(3)] * 2, [np.ones(3)], [np.ones(3)] * 2, ["a", "b"], np.arange(3)
        )
    with pytest.raises(ValueError, match="n_dof"):
        study.response_variance([1.0], [0.5], 1.0)


# -- the shipped scenarios ---------------------------------------------------------------------------
def _raw(path: Path) -> dict:
    return yaml.safe_load(path.read_text(encoding="utf-8"))


def test_tr89_scenarios_are_the_report_experiment():
    files = sorted(TR89.glob("*.yaml"))
    assert len(files) == 8
    seeds, by_height = set(), {}
    for path in files:
        raw = _raw(path)
        assert "scale_length_m" not in raw["atmosphere"]["turbulence"]  # the MIL law gives L_w
        s = load_scenario(path).resolved()
        h = s.flight.altitude_m
        by_height.setdefault(h, []).append(s.name)
        assert s.name == f"tr89-{h:g}m-{path.stem[-1]}"
        assert s.flight.tas_mps == TAS_BY_HEIGHT[h] and s.flight.engine_rpm == 2750
        terrain = (80.0, 100.0) if h < 400 else (200.0, 300.0)  # Tama hills / Akagi–Haruna
        assert terrain[0] <= s.flight.ground_elevation_m <= terrain[1]
        t = s.atmosphere.turbulence
        agl = h - s.flight.ground_elevation_m
        assert t.model == "von_karman" and t.spanwise_strips == 8
        assert t.scale_length_m == pytest.approx(atmosphere.mil_scale_length_m(agl, "w"), rel=1e-6)
        assert s.airframe.penetration and s.airframe.unsteady_lift and s.airframe.bending_mode
        assert s.duration_s == 15.0 and s.sample_rate_hz == 100.0
        a = s.analysis
        assert (a.spectral.lags, a.spectral.window, a.spectral.confidence) == (100, "W2", 0.95)
        assert a.counting.level_width_mps == 0.5 and a.counting.deadband_mps == 0.0
        assert tuple(a.slope_band_hz) == (0.5, 10.0) and a.reconstruction == "eq1"
        assert s.instruments.preset == "tr89" and not s.instruments.disable
        spec = s.instruments.resolve()
        assert (spec.highpass.order, spec.highpass.corner_hz) == (2, 0.1)
        seeds.add(s.seed)
    assert len(seeds) == 8
    assert {h: len(v) for h, v in by_height.items()} == {h: 2 for h in TAS_BY_HEIGHT}
    assert load_scenario(TR89 / "580m_a.yaml").name == "tr89-580m-a"


def test_tr89_intensities_are_calibrated_to_table3():
    # an input check, not a result: σ_w is chosen so that a 15 s record's expected σ is TR-89's
    for path in sorted(TR89.glob("*.yaml")):
        s = load_scenario(path).resolved()
        row = TR89_TABLE3_MPS[study.table3_row(s.flight.altitude_m)]
        target = 0.5 * (row["time_above"] + row["level_crossing"])
        t = s.atmosphere.turbulence
        hp = s.instruments.resolve().highpass
        calibrated = study.calibrated_sigma_w_mps(
            target, t.model, s.flight.tas_mps, t.scale_length_m, 15.0, hp.order, hp.corner_hz
        )
        assert t.sigma_w_mps == pytest.approx(calibrated, abs=6e-4)  # written to 3 decimals


def test_long_variants_fly_the_same_atmosphere_for_600s():
    files = sorted(TR89_LONG.glob("*.yaml"))
    assert len(files) == 4
    for path in files:
        s = load_scenario(path).resolved()
        short = load_scenario(TR89 / f"{s.flight.altitude_m:g}m_a.yaml").resolved()
        assert s.duration_s == 600.0
        assert s.atmosphere == short.atmosphere
        assert s.flight == short.flight and s.airframe == short.airframe
        assert s.analysis == short.analysis and s.seed != short.seed


# -- the study end to end -------------------------------------------------------------------------
def test_study_runs_every_case_and_writes_the_folder(tr89_study):
    result, out, done = tr89_study
    assert len(done) == 8 and all(status == "ok" for _, status in done)
    assert not result.failed
    for case in result.cases:
        run = out / "runs" / case.name
        assert all((run / name).is_file() for name in (*RUN_FILES, "recording.rrd"))
        assert case.summary["airframe"]["bending_mode"]  # the run used the airframe elements
    assert not [p for p in (out / "runs").iterdir() if p.name.startswith(".")]
    for name in ("report.md", "report.html", "slopes.csv", "sigma_table.csv", "study.json",
                 "frf_homogeneity.csv", "deadband.csv"):  # fmt: skip
        assert (out / name).is_file(), name
    for name in ("slopes", "gust_spectra", "fig5_overlay", "frf_homogeneity", "distributions",
                 "deadband", "sigma_table"):  # fmt: skip
        data = (out / "figures" / f"{name}.png").read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
    assert len(pd.read_csv(out / "slopes.csv")) == 8
    sigmas = pd.read_csv(out / "sigma_table.csv")
    assert len(sigmas) == 8 * len(study.TABLE3_COMPARISON)
    assert set(sigmas.loc[sigmas["basis"] == "calibrated", "distribution"]) == {
        "time_above", "level_crossing"}  # fmt: skip
    numbers = json.loads((out / "study.json").read_text())
    assert [c["status"] for c in numbers["cases"]] == ["ok"] * 8


def test_study_mean_slope_contains_kolmogorov_and_scatter_fits_15s(tr89_study):
    result, _, _ = tr89_study
    lo, hi = result.ensemble.ci95
    assert lo <= -5.0 / 3.0 <= hi
    assert not lo <= -2.0 <= hi
    scatter = result.scatter
    # expected scatter of a 15 s slope 0.118; the observed sd of 8 slopes inside its 95 % range
    assert scatter.expected_se == pytest.approx(0.118, abs=0.002)
    assert scatter.consistent and scatter.cochran_p > 0.05
    assert (abs(result.slopes["stderr"] / result.slopes["expected_stderr"] - 1) < 0.2).all()


def test_study_responses_agree_below_4hz_and_coherency_drops_above_6hz(tr89_study):
    result, _, _ = tr89_study
    frf = result.frf
    assert frf.groups and len(frf.groups) == 4 and frf.f_hz.max() == 4.0
    # no difference beyond the error bounds (TR-89's standard); the stricter F test resolves the
    # simulated airframe's 6.7 % height dependence in about a third of seed sets (docs/tr89.md)
    assert frf.pairs_overlapping >= 0.95 * frf.pairs_tested
    for case in result.cases:
        bands = study.coherency_bands(case.spectra)
        assert bands["coherency_high"] < bands["coherency_low"] - 0.2, case.name


def test_study_sigma_from_time_above_and_crossings_agree(tr89_study):
    result, _, _ = tr89_study
    for case in result.cases:
        sigma = case.sigma_mps
        assert abs(sigma["level_crossing"] / sigma["time_above"] - 1) <= 0.10, case.name
        # the calibration: each record's σ within 3 sd of what a 15 s record should show
        expected = case.expected_sigma
        assert abs(case.sigma_record_mps - expected.expected_mps) < 3 * expected.sd_mps


def test_report_states_every_finding_with_its_criteria_and_basis(tr89_study):
    result, out, _ = tr89_study
    text = (out / "report.md").read_text()
    assert "## Findings (could have failed)" in text
    assert "## Consistency checks (true by construction)" in text
    assert "## Negative controls" in text  # says none were run with this study
    for number in range(1, 8):
        match = re.search(
            rf"### Finding {number}: (reproduced|partly reproduced|not reproduced)\n(.*?)\n###",
            text + "\n###", re.S,
        )
        assert match, number
        assert len(re.findall(r"\d\.\d", match.group(2))) >= 3, number  # numbers, not words
        assert "pre-registered" in match.group(2) and "Emergent" in match.group(2), number
    assert [f.number for f in result.findings] == list(range(1, 8))
    assert result.findings[0].status == "reproduced"
    # the inputs behind each finding are named; calibrated Table 3 columns are labelled
    numbers = json.loads((out / "study.json").read_text())
    for finding in numbers["findings"]:
        assert finding["emergent"] and finding["criteria"], finding["number"]
        assert all({"key", "text", "decisive", "passed", "measured"} <= set(c)
                   for c in finding["criteria"])  # fmt: skip
        assert all(c["measured"] != "not measured" for c in finding["criteria"]), finding["number"]
    inputs = {b["input"] for f in numbers["findings"] for b in f["by_construction"]}
    assert {"atmosphere.turbulence.model", "airframe.bending_frequency_hz", "calibration"} <= inputs
    assert "[calibrated]" in text and "rise as amplitude" in text
    # altitudes as numbers, cases in numeric order, no "6.5–6.5"-style ranges
    assert "1.52e+03" not in text and re.search(r"\| 1520 \|", text)
    order = [c.name for c in result.cases]
    assert order == sorted(order, key=lambda n: (int(n.split("-")[1][:-1]), n))
    assert not re.search(r"(\d+\.\d+)\s*[–…]\s*\1(?!\d)", text)
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") >= 7 and 'src="figures/' not in page
    body = re.sub(r"<code>.*?</code>", "", page.split("<body>")[1])
    assert "`" not in body  # markdown rendered
    assert 'class="reproduced"' in page and "swatch" in page


def test_bending_damping_is_derived_and_the_peak_resolved(tr89_study):
    result, _, _ = tr89_study
    for case in result.cases:
        bending = case.bending
        assert bending["damping_source"] == "derived"
        derived = case.summary["airframe"]["bending_damping"]
        assert derived["total"] == pytest.approx(derived["structural"] + derived["aerodynamic"])
        assert 0.06 < bending["damping_ratio"] < 0.09
        # the half-power width resolves at h = 100: Δf = 1/(2hΔt) = 0.5 Hz
        assert bending["half_power_width_hz"] >= 0.5
        near_peak = case.spectra_raw[(case.spectra_raw["f_hz"] >= 4.0)
                                     & (case.spectra_raw["f_hz"] <= 9.0)]  # fmt: skip
        assert (near_peak["coherency"] <= 1.0).all(), case.name


# -- failures and bad input -----------------------------------------------------------------------
def _short(name: str, **flight) -> dict:
    data = _raw(TR89 / "580m_a.yaml")
    data.update(name=name, duration_s=5.0, outputs={"figures": False, "recording": False})
    data["flight"] = {**data["flight"], **flight}
    data["analysis"]["error_budget"] = {"enabled": False}
    return data


def test_a_failed_case_is_reported_and_exits_1(tmp_path, capsys):
    folder = tmp_path / "mixed"
    folder.mkdir()
    (folder / "good.yaml").write_text(yaml.safe_dump(_short("good")))
    (folder / "stall.yaml").write_text(yaml.safe_dump(_short("stall", tas_mps=30.0)))
    out = tmp_path / "out"
    assert main(["study", str(folder), "--out", str(out), "--workers", "2"]) == 1
    err = capsys.readouterr().err
    assert "case stall failed: trim failed" in err
    assert (out / "runs" / "good" / "summary.json").is_file()
    assert not (out / "runs" / "stall").exists()
    numbers = json.loads((out / "study.json").read_text())
    status = {c["name"]: (c["status"], c["error_type"]) for c in numbers["cases"]}
    assert status == {"good": ("ok", None), "stall": ("failed", "FlightError")}
    report = (out / "report.md").read_text()
    assert "## Failed cases" in report and "stall" in report
    assert "not evaluated" in report  # one case is too few for the ensemble findings


def test_a_study_where_every_case_fails_still_writes_its_report(tmp_path):
    folder = tmp_path / "stalls"
    folder.mkdir()
    for name in ("s1", "s2"):
        (folder / f"{name}.yaml").write_text(yaml.safe_dump(_short(name, tas_mps=30.0)))
    result = study.run_study(folder, out_dir=tmp_path / "out", workers=1)
    assert len(result.failed) == 2 and result.ensemble is None
    assert {f.status for f in result.findings} == {"not evaluated"}
    report = (tmp_path / "out" / "report.md").read_text()
    assert report.count("not evaluated") >= 7 and "s1" in report and "s2" in report
    assert (tmp_path / "out" / "figures" / "slopes.png").is_file()


def _missing(tmp: Path) -> Path:
    return tmp / "missing"


def _a_file(tmp: Path) -> Path:
    (tmp / "file.yaml").write_text("name: x\n")
    return tmp / "file.yaml"


def _empty(tmp: Path) -> Path:
    (tmp / "empty").mkdir()
    return tmp / "empty"


@pytest.mark.parametrize(
    ("make", "message"),
    [(_missing, "no such folder"), (_a_file, "is not a folder"), (_empty, "no scenario files")],
)
def test_bad_folders_exit_2_with_one_line(tmp_path, capsys, make, message):
    folder = make(tmp_path)
    out = tmp_path / "out"
    assert main(["study", str(folder), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and err[0].startswith("gustpipe: error:")
    assert not out.exists()


def test_invalid_and_duplicate_scenarios_exit_2_naming_file_and_field(tmp_path, capsys):
    folder = tmp_path / "bad"
    folder.mkdir()
    broken = _short("one")
    broken["flight"]["tas_mps"] = 500.0
    (folder / "a.yaml").write_text(yaml.safe_dump(broken))
    (folder / "b.yaml").write_text(yaml.safe_dump(_short("two")))
    (folder / "c.yaml").write_text(yaml.safe_dump(_short("two")))
    out = tmp_path / "out"
    assert main(["study", str(folder), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2
    assert "a.yaml" in err[0] and "flight.tas_mps" in err[0]
    assert "c.yaml" in err[1] and "'two'" in err[1]
    assert not out.exists()
    assert main(["study", str(TR89), "--out", str(out), "--workers", "0"]) == 2
    assert "--workers" in capsys.readouterr().err and not out.exists()


# -- the default run ---------------------------------------------------------------------------------
def test_gustpipe_run_default_writes_the_complete_run_folder(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "pipeline.cli", "run"], cwd=tmp_path, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    run = tmp_path / "runs" / "tr89-580m-a"
    assert all((run / name).is_file() for name in (*RUN_FILES, "recording.rrd"))
    figures = sorted(p.name for p in (run / "figures").glob("*.png"))
    assert {"fig5_response.png", "counting_distributions.png", "deadband_study.png"} <= set(figures)
    summary = json.loads((run / "summary.json").read_text())
    assert summary["scenario"] == "tr89-580m-a" and summary["airframe"]["spanwise_strips"] == 8
    spectra = pd.read_parquet(run / "spectra.parquet")
    assert {"f_hz", "omega_radpm", "p_ww", "p_aa", "gain", "phase_rad", "coherency", "rel_error",
            "io_ratio"} <= set(spectra.columns)  # fmt: skip
    counts = pd.read_parquet(run / "counts.parquet")
    assert {"distribution", "level_lo_mps", "level_hi_mps", "count", "normalized"} <= set(counts)


# -- rerunning a study reuses finished cases ------------------------------------------------------
def test_a_rerun_reuses_finished_cases_and_fresh_flies_again(tmp_path, capsys):
    folder = tmp_path / "pair"
    folder.mkdir()
    for name, seed in (("one", 11), ("two", 12)):
        (folder / f"{name}.yaml").write_text(yaml.safe_dump({**_short(name), "seed": seed}))
    out = tmp_path / "out"
    first = study.run_study(folder, out_dir=out, workers=1, write=False)
    assert not any(c.reused for c in first.cases)
    summary = (out / "runs" / "one" / "summary.json").read_bytes()
    # the same scenarios: both read back, the numbers identical, the report says so
    assert main(["study", str(folder), "--out", str(out), "--workers", "1"]) == 0
    err = capsys.readouterr().err
    assert "one reused" in err and "two reused" in err
    again = json.loads((out / "study.json").read_text())
    assert again["reused_cases"] == ["one", "two"]
    assert (out / "runs" / "one" / "summary.json").read_bytes() == summary  # not flown again
    assert [c["slope"]["slope"] for c in again["cases"]] == pytest.approx(
        [c.slope_fit.slope for c in first.cases]
    )
    assert "were reused from an earlier run" in (out / "report.md").read_text()
    # one scenario changed: only that case is flown
    (folder / "two.yaml").write_text(yaml.safe_dump({**_short("two"), "seed": 13}))
    third = study.run_study(folder, out_dir=out, workers=1, write=False)
    assert {c.name: c.reused for c in third.cases} == {"one": True, "two": False}
    # a run folder that lost a file is not trusted
    (out / "runs" / "one" / "counts.parquet").unlink()
    fourth = study.run_study(folder, out_dir=out, workers=1, write=False)
    assert {c.name: c.reused for c in fourth.cases} == {"one": False, "two": True}
    # fresh flies every case
    fifth = study.run_study(folder, out_dir=out, workers=1, write=False, fresh=True)
    assert not any(c.reused for c in fifth.cases)


def test_bad_controls_exit_2_before_anything_runs(tmp_path, capsys):
    controls = tmp_path / "controls"
    controls.mkdir()
    (controls / "controls.yaml").write_text(yaml.safe_dump(
        {"controls_of": str(TR89), "controls": [{"name": "x", "must_fail": [8]}]}))  # fmt: skip
    out = tmp_path / "out"
    assert main(["study", str(TR89), "--out", str(out), "--controls", str(controls)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "must_fail" in err[0] and err[0].startswith("gustpipe: error:")
    assert not out.exists()
    assert main(["study", str(TR89), "--out", str(out), "--controls", str(tmp_path / "no")]) == 2
    assert "no such file" in capsys.readouterr().err and not out.exists()
