"""The TR-89 study's verdict machinery without flying: the verdict rule, the pre-registered
criteria, the Gaussianity test's size and power on synthetic records, valid-estimate masking,
the controls manifest, and the report's rendering (numbers, inline code, verdict colours)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import scipy.signal
import yaml

from pipeline import atmosphere
from pipeline.experiments import study
from pipeline.experiments.study import findings
from pipeline.outputs import report

REPO = Path(__file__).resolve().parent.parent
CONTROLS = REPO / "scenarios" / "tr89_controls"


# -- the verdict rule and the criteria --------------------------------------------------------------
def _results(*passes):
    """CriterionResults: (decisive, passed) pairs."""
    return [
        study.CriterionResult(study.Criterion(f"c{i}", "text", decisive), passed, "")
        for i, (decisive, passed) in enumerate(passes)
    ]


def test_verdict_is_a_function_of_the_criteria_only():
    assert study.verdict(_results((True, True), (False, True))) == "reproduced"
    assert study.verdict(_results((True, True), (False, False))) == "partly reproduced"
    assert study.verdict(_results((True, True), (False, None))) == "partly reproduced"
    assert study.verdict(_results((True, False), (False, True))) == "not reproduced"
    assert study.verdict(_results((True, None), (False, True))) == "not evaluated"
    assert study.verdict(_results((True, False), (True, None))) == "not reproduced"
    assert study.verdict([]) == "not evaluated"


def test_every_claim_has_a_decisive_criterion_and_unique_keys():
    assert sorted(study.CLAIMS) == list(range(1, 8))
    for number, claim in study.CLAIMS.items():
        keys = [c.key for c in claim.criteria]
        assert len(keys) == len(set(keys)), number
        assert any(c.decisive for c in claim.criteria), number
        assert all(len(c.text) > 20 for c in claim.criteria), number
    # finding 1 as the issue states it: −5/3 outside the interval decides alone
    assert [c.key for c in study.CLAIMS[1].criteria if c.decisive] == ["kolmogorov_inside"]


def _power_law_fits(exponent, rng, n_records=8):
    """Whittle fits of 15 s Gaussian records with an exact f^exponent spectrum (flat below
    0.05 Hz), as the pipeline fits them."""
    from pipeline.analysis import slope

    fs, n = 100.0, 1500
    f_hz = np.fft.rfftfreq(8 * n, 1 / fs)
    amplitude = np.sqrt(np.maximum(f_hz, 0.05) ** exponent)
    amplitude[0] = 0.0
    noise = rng.normal(size=(n_records, f_hz.size)) + 1j * rng.normal(size=(n_records, f_hz.size))
    records = np.fft.irfft(amplitude * noise, n=8 * n, axis=1)[:, :n]
    return [slope.fit(r, 1 / fs) for r in records]


def test_finding_one_fails_for_an_f_minus_2_gust_and_passes_for_f_minus_5_3():
    from pipeline.analysis import slope

    rng = np.random.default_rng(5)
    for exponent, allowed in ((-2.0, {"not reproduced"}),
                              (-5.0 / 3.0, {"reproduced", "partly reproduced"})):  # fmt: skip
        fits = _power_law_fits(exponent, rng)
        table = pd.DataFrame({"slope": [f.slope for f in fits], "stderr": [f.stderr for f in fits],
                              "expected_stderr": study.whittle_slope_stderr(15.0),
                              "slope_truth_vane": exponent, "chain_shift": 0.0,
                              "expected_slope": exponent})  # fmt: skip
        ivw, t = slope.combine(fits, method="ivw"), slope.combine(fits, method="t")
        finding = findings._finding_1(table, ivw, t, study.slope_scatter(table, ivw), [])
        assert finding.status in allowed, (exponent, finding.evidence)
        decisive = [c for c in finding.criteria if c.criterion.decisive]
        assert decisive[0].passed is (exponent != -2.0)


# -- Gaussianity: the test's size on Gaussian records, its power on intermittent ones ---------------
def _records(n_records, patchy=False, seed=0):
    tas, fs, duration, preroll = 75.0, 100.0, 15.0, 40.0
    total = n_records * duration + preroll
    kwargs = {"patch_length_m": 150.0, "patch_log_sigma_sd": 1.0} if patchy else {}
    field = atmosphere.synthesize("von_karman", 1.0, 342.6, tas * total + 10.0, tas / 200.0,
                                  seed, **kwargs)  # fmt: skip
    gust = field.sample(np.arange(int(total * fs)) * tas / fs)
    sos = scipy.signal.butter(2, 0.1, btype="highpass", fs=fs, output="sos")
    return scipy.signal.sosfilt(sos, gust)[int(preroll * fs) :].reshape(n_records, -1)


def _rejects(group):
    pooled = study.gaussianity(group)
    return abs(pooled["skewness_z"]) > 3.0 or abs(pooled["kurtosis_z"]) > 3.0


def test_gaussianity_test_keeps_its_size_on_gaussian_records():
    records = _records(480, seed=21)
    groups = records.reshape(60, 8, -1)  # 60 studies of eight 15 s records
    rate = np.mean([_rejects(g) for g in groups])
    # two 3-sigma tests would reject 0.5 % of Gaussian studies; Bartlett's variances from the
    # records' own autocorrelation are conservative (15-50 % wide), so fewer; the bound leaves
    # 4 binomial standard errors of a 0.5 % rate (benchmarks/tr89_criteria_null.py: 0 of 200)
    assert rate <= 0.005 + 4 * math.sqrt(0.005 * 0.995 / 60)
    # single records: the bias-corrected kurtosis is centred (its mean over 480 records within
    # 4 standard errors of 0)
    z = np.array([study.gaussianity([r])["kurtosis_z"] for r in records])
    assert abs(np.mean(z)) < 4 * np.std(z) / math.sqrt(z.size)


def test_gaussianity_test_finds_intermittent_turbulence():
    groups = _records(80, patchy=True, seed=22).reshape(10, 8, -1)
    assert np.mean([_rejects(g) for g in groups]) >= 0.9


# -- valid estimates only ---------------------------------------------------------------------------
def test_invalid_estimates_are_masked_and_listed():
    spectra = pd.DataFrame({"f_hz": [0.5, 1.0, 6.5], "p_ww": [1.0, -0.1, 2.0],
                            "p_aa": [1.0, 1.0, 3.0], "coherency": [1.2, 0.5, 0.4],
                            "gain": [1.0, 1.0, 1.0], "gain_reference": [1.0, 1.0, 1.0],
                            "valid": [False, False, True]})  # fmt: skip
    masked = study.valid_spectra(spectra)
    assert masked["p_ww"].isna().tolist() == [True, True, False]
    assert masked["coherency"].isna().tolist() == [True, True, False]
    assert masked["gain_reference"].notna().all()  # the linear reference is never masked
    assert study.invalid_frequencies(spectra) == [0.5, 1.0]
    assert study.invalid_frequencies(spectra, (5.5, 7.5)) == []
    # without the spectral stage's column: the physical range (P > 0, 0 <= γ² <= 1)
    without = spectra.drop(columns="valid")
    assert study.invalid_frequencies(without) == [0.5, 1.0]
    assert study.valid_spectra(without)["gain"].isna().tolist() == [True, True, False]
    fine = without.iloc[2:]
    assert study.valid_spectra(fine) is fine and study.invalid_frequencies(fine) == []


# -- the controls manifest ----------------------------------------------------------------------------
def test_shipped_controls_cover_every_finding():
    controls = study.load_controls(CONTROLS)
    assert controls.cases_folder.resolve() == (REPO / "scenarios" / "tr89").resolve()
    covered = {n for c in controls.controls for n in c.must_fail}
    assert covered == set(study.CLAIMS)  # every verdict has a control that makes it fail
    for control in controls.controls:
        scenarios = study.control_scenarios(control, controls.cases_folder)
        assert len(scenarios) == 8 and control.changes


def test_controls_manifest_errors_name_the_key(tmp_path):
    path = tmp_path / "controls.yaml"
    path.write_text(yaml.safe_dump({"controls_of": str(REPO / "scenarios" / "tr89"),
                                    "controls": [{"name": "x", "must_fail": [9], "colour": 1},
                                                 {"name": "x", "must_fail": [1]}]}))  # fmt: skip
    with pytest.raises(study.StudyInputError) as info:
        study.load_controls(tmp_path)
    text = " ".join(info.value.problems)
    assert "must_fail" in text and "colour" in text and "given twice" in text
    with pytest.raises(study.StudyInputError, match="no such file"):
        study.load_controls(tmp_path / "missing")
    path.write_text(
        yaml.safe_dump(
            {
                "controls_of": str(REPO / "scenarios" / "tr89"),
                "controls": [{"name": "x", "must_fail": [1], "by_case": {"nobody": {"seed": 1}}}],
            }
        )
    )
    with pytest.raises(study.StudyInputError, match="no case named 'nobody'"):
        study.control_scenarios(study.load_controls(path).controls[0],
                                REPO / "scenarios" / "tr89")  # fmt: skip


def test_a_control_that_does_not_fail_is_reported_as_such():
    outcome = study.ControlOutcome(
        "c", "what", (1, 2), {1: "not reproduced", 2: "partly reproduced"}, ""
    )
    assert not outcome.failed_as_it_must
    assert study.ControlOutcome("c", "", (1,), {1: "not reproduced"}, "").failed_as_it_must


def test_seed_replicates_change_only_the_seeds():
    replicate = study.seed_replicate(REPO / "scenarios" / "tr89", 7)
    shipped = study.load_study_folder(REPO / "scenarios" / "tr89")
    for (name, data), (path, original) in zip(replicate, shipped, strict=True):
        assert name == path.name and data["seed"] == original["seed"] * 1000 + 7
        assert {k: v for k, v in data.items() if k != "seed"} == {
            k: v for k, v in original.items() if k != "seed"
        }
    with pytest.raises(ValueError, match="replicate"):
        study.seed_replicate(REPO / "scenarios" / "tr89", 0)


# -- the report's rendering ---------------------------------------------------------------------------
def test_cells_write_numbers_as_numbers():
    assert report._cell(1520.0) == "1520" and report._cell(342.6) == "342.6"
    assert report._cell(0.0721) == "0.0721" and report._cell(123456.7) == "123457"
    assert report._cell(float("nan")) == "–" and report._cell(True) == "yes"
    assert findings._span([6.5, 6.5], 1, "Hz") == "6.5 Hz"
    assert findings._span([6.0, 6.5], 1) == "6.0 … 6.5"


def test_html_renders_inline_markdown_and_colours_verdicts(tmp_path):
    blocks = [
        report.Block("p", "Run `gustpipe study x` — **finding 1**: not reproduced; 2: reproduced."),
        report.Block("table", items=(("a", "verdict"), (("1", "partly reproduced"),))),
        report.Block("legend", "Colours:", items=(("180 m", "#1f77b4", "blue"),)),
    ]
    page = report.render_html(blocks, tmp_path)
    assert "`" not in page.split("<body>")[1]
    assert "<code>gustpipe study x</code>" in page and "<strong>finding 1</strong>" in page
    assert '<span class="not-reproduced">not reproduced</span>' in page
    assert '<span class="reproduced">reproduced</span>' in page
    assert '<span class="partly-reproduced">partly reproduced</span>' in page
    assert "background:#1f77b4" in page
    markdown = report.render_markdown(blocks)
    assert "180 m (blue)" in markdown and "`gustpipe study x`" in markdown


def test_criteria_are_written_once_in_code_and_docs():
    docs = (REPO / "docs" / "tr89.md").read_text(encoding="utf-8")
    for number, claim in study.CLAIMS.items():
        for criterion in claim.criteria:
            decisive = "**yes**" if criterion.decisive else "no"
            assert f"| {number} | {criterion.text} | {decisive} |" in docs, criterion.key
