"""Negative controls and seed replicates of the TR-89 study, flown (issue 15's acceptance).

- Every negative control of ``scenarios/tr89_controls/`` fails the findings it must, on the
  four "a" records (one per height; 15 s as in TR-89, per-run outputs off).
- The main study's verdicts over other seeds: a smaller version of
  ``benchmarks/tr89_seed_robustness.py`` (20 replicates, quoted in docs/tr89.md) that can still
  fail: four more replicates of the eight cases beside the shipped seeds.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from pipeline.experiments import study

REPO = Path(__file__).resolve().parent.parent
TR89 = REPO / "scenarios" / "tr89"
QUIET = {"outputs": {"figures": False, "recording": False},
         "analysis": {"error_budget": {"enabled": False}}}  # fmt: skip
REPLICATES = (1, 2, 3, 4)


@pytest.fixture(scope="module")
def controls(tmp_path_factory):
    """Every shipped control on the four 'a' records."""
    root = tmp_path_factory.mktemp("controls")
    cases = study.write_variant_scenarios(
        root / "cases",
        [(p.name, d) for p, d in study.load_study_folder(TR89) if p.stem.endswith("_a")],
        "the 'a' records of scenarios/tr89",
    )
    shipped = study.load_controls(REPO / "scenarios" / "tr89_controls")
    reduced = study.ControlSet(
        shipped.source,
        cases,
        tuple(
            dataclasses.replace(c, by_case={k: v for k, v in c.by_case.items() if k.endswith("-a")})
            for c in shipped.controls
        ),
    )
    # the controls' own report files are not written (the verdicts are in the outcomes)
    outcomes = study.run_controls(reduced, root / "out", workers=2, override=QUIET, write=False)
    return outcomes, root


def test_every_control_fails_what_it_must(controls):
    outcomes, root = controls
    assert {o.name for o in outcomes} == {
        "dryden", "rigid-wing", "height-dependent-airframe", "uniform-span", "intermittent",
        "narrow-band"}  # fmt: skip
    for outcome in outcomes:
        assert outcome.failed_cases == 0, outcome.name
        assert outcome.failed_as_it_must, (outcome.name, outcome.verdicts)
        # the control's study is on disk with its scenarios, so it can be rerun by hand
        assert len(list((Path(outcome.study_dir) / "runs").iterdir())) == 4
        assert len(list((Path(outcome.study_dir) / "scenarios").glob("*.yaml"))) == 4


def test_the_main_report_lists_the_controls(controls, tmp_path):
    outcomes, root = controls
    cases = [
        study.case_from_run_folder(p) for p in sorted((root / "out" / "dryden" / "runs").iterdir())
    ]
    result = dataclasses.replace(study.analyse_cases(cases, name="x"), controls=outcomes)
    from pipeline.outputs.report import render_markdown, study_blocks

    text = render_markdown(study_blocks(result, tmp_path))
    assert "## Negative controls" in text and "Every control failed as it must" in text
    for outcome in outcomes:
        assert outcome.name in text
    numbers = result.to_dict()["controls"]
    assert {c["name"] for c in numbers} == {o.name for o in outcomes}
    assert all(c["failed_as_it_must"] for c in numbers)


@pytest.fixture(scope="module")
def replicates(tmp_path_factory):
    """The eight cases with four other seed sets (outputs off)."""
    root = tmp_path_factory.mktemp("replicates")
    results = []
    for replicate in REPLICATES:
        scenarios = study.seed_replicate(TR89, replicate, QUIET)
        results.append(study.run_variant_study(scenarios, root / f"r{replicate}",
                                               f"replicate {replicate}", workers=2,
                                               write=False))  # fmt: skip
    return results


def test_verdicts_hold_over_seeds(tr89_study, replicates):
    studies = [tr89_study[0], *replicates]
    for number in study.CLAIMS:
        verdicts = [s.findings[number - 1].status for s in studies]
        if verdicts[0] == "not reproduced":
            continue
        # A verdict that fails ("not reproduced") in more than 10 % of seeds would fail here 2 or
        # more times of 5 with probability 8 % at 10 %, 47 % at 30 %: the benchmark's 20
        # replicates measure the rate itself (docs/tr89.md)
        assert verdicts.count("not reproduced") <= 1, (number, verdicts)
        assert "not evaluated" not in verdicts, (number, verdicts)


def test_slope_interval_is_calibrated_over_seeds(tr89_study, replicates):
    # 40 slopes of 15 s records: their mean is the field's pseudo-true slope and their sd the
    # Whittle standard error (4 standard errors of the mean; a sd within its 99.9 % chi range)
    table = np.concatenate([s.slopes[["slope", "expected_slope", "expected_stderr"]].to_numpy()
                            for s in (tr89_study[0], *replicates)])  # fmt: skip
    deviation = table[:, 0] - table[:, 1]
    se = float(np.sqrt(np.mean(table[:, 2] ** 2)))
    assert abs(deviation.mean()) < 4 * se / math.sqrt(deviation.size)
    ratio = deviation.std(ddof=1) / se
    import scipy.stats

    dof = deviation.size - 1
    low, high = (math.sqrt(scipy.stats.chi2.ppf(q, dof) / dof) for q in (0.0005, 0.9995))
    assert low < ratio < high


def test_decisive_margins_hold_over_seeds(tr89_study, replicates):
    for result in (tr89_study[0], *replicates):
        numbers = {f.number: f.numbers for f in result.findings}
        assert min(numbers[2]["peak_prominence"].values()) >= 2.0
        homogeneity = numbers[3]["homogeneity"]
        assert homogeneity["pairs_overlapping"] >= 0.9 * homogeneity["pairs_tested"]
        drops = [v["coherency_low"] - v["coherency_high"] for v in numbers[4]["per_case"].values()]
        assert min(drops) >= 0.2
        pooled = numbers[5]["pooled"]
        assert abs(pooled["skewness_z"]) <= 3 and abs(pooled["kurtosis_z"]) <= 3
        assert max(numbers[7]["n_co_ratio_0_4"], numbers[7]["sum_np_ratio_0_4"]) < 0.75
