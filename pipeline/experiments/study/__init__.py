"""The TR-89 study: every scenario of a folder, run in parallel, analysed together, beside the report.

``gustpipe study FOLDER [--out DIR] [--workers N] [--controls DIR] [--fresh]``
(:func:`run_study_command`) runs every ``*.yaml`` scenario of ``FOLDER`` (local worker processes,
each building everything from its scenario; finished cases of an earlier run are reused), writes
each run folder atomically under ``DIR/runs/<name>/`` and then the study folder (default
``studies/<folder name>/``)::

    report.md, report.html     verdicts, findings with their criteria and basis, controls
    slopes.csv                 slope n per case with its 95 % interval, the 8-case means
    sigma_table.csv            σ per distribution per case, Table 3's value beside ours
    frf_homogeneity.csv        the test of TR-89 finding 3 (no height dependence below 4 Hz)
    deadband.csv               the dead-band study (Figs. 11–14) of every case
    segments.csv               15 s segments of long records (when records are ≥ 4 × 15 s)
    study.json                 all of the above as numbers, the findings, controls, failures
    figures/*.png              study-level overlays (Fig. 5 by height, Figs. 6–14, slopes)
    runs/<case>/               the run folders (``gustpipe run`` contract)
    controls/<name>/           with --controls: each negative control's study

A case that fails is recorded (report and ``study.json``), the others go on, and the command
exits 1. A bad folder (missing, not a folder, no scenarios, an invalid scenario, two scenarios
with one name) or bad controls exit 2 with one line per problem and run nothing.

The package's parts, each importing only those before it:

- :mod:`.statistics`: what records of this length should show (the σ_w calibration, the
  expected slope and its scatter) and the tests (Goodman variances, homogeneity, Gaussianity);
- :mod:`.cases`: one case, flown or read back (reuse), and the study's tables of the cases;
- :mod:`.findings`: TR-89's findings 1–7, their pre-registered criteria, verdicts and basis;
- :mod:`.result`: the cases combined into a :class:`StudyResult`;
- :mod:`.runner`: checking a folder, flying the cases, writing the study folder;
- :mod:`.controls`: negative controls and seed replicates;
- :mod:`.command`: ``gustpipe study``.

docs/tr89.md explains the study; every public name of the parts is importable from here.
"""

from pipeline.experiments.study.cases import (
    FRF_TEST_BAND_HZ,
    RUN_FOLDER_FILES,
    TABLE3_COMPARISON,
    CaseResult,
    case_frf_homogeneity,
    case_from_run_folder,
    deadband_table,
    invalid_frequencies,
    reusable_run_folder,
    run_case,
    segment_summary,
    segment_table,
    sigma_table,
    slope_table,
    table3_row,
    valid_spectra,
)
from pipeline.experiments.study.command import (
    EXIT_BAD_INPUT,
    EXIT_FAILED,
    EXIT_OK,
    run_study_command,
)
from pipeline.experiments.study.controls import (
    CONTROLS_FILE,
    Control,
    ControlOutcome,
    ControlSet,
    control_scenarios,
    load_controls,
    parse_controls,
    prepare_controls,
    run_controls,
    run_variant_study,
    seed_replicate,
    write_variant_scenarios,
)
from pipeline.experiments.study.findings import (
    BENDING_BAND_HZ,
    CLAIMS,
    HIGH_BAND_HZ,
    KOLMOGOROV_SLOPE,
    LOW_BAND_HZ,
    OLD_SLOPE,
    BasisItem,
    Claim,
    Criterion,
    CriterionResult,
    Finding,
    coherency_bands,
    input_values,
    peak_crossing_ratio,
    phase_lag_rad,
    reference_gain_spread,
    verdict,
)
from pipeline.experiments.study.result import (
    StudyResult,
    analyse_cases,
    case_order,
)
from pipeline.experiments.study.runner import (
    StudyInputError,
    available_cores,
    default_study_dir,
    load_study_folder,
    reused_case,
    run_study,
)
from pipeline.experiments.study.statistics import (
    SEGMENT_S,
    FrfHomogeneity,
    RecordSigma,
    SlopeScatter,
    calibrated_sigma_w_mps,
    expected_whittle_slope,
    frf_homogeneity,
    gaussianity,
    highpass_power_gain,
    record_sigma_statistics,
    record_variance_fraction,
    response_variance,
    slope_scatter,
    whittle_slope_stderr,
)

__all__ = [
    "BENDING_BAND_HZ",
    "BasisItem",
    "CLAIMS",
    "CONTROLS_FILE",
    "CaseResult",
    "Claim",
    "Control",
    "ControlOutcome",
    "ControlSet",
    "Criterion",
    "CriterionResult",
    "EXIT_BAD_INPUT",
    "EXIT_FAILED",
    "EXIT_OK",
    "FRF_TEST_BAND_HZ",
    "Finding",
    "FrfHomogeneity",
    "HIGH_BAND_HZ",
    "KOLMOGOROV_SLOPE",
    "LOW_BAND_HZ",
    "OLD_SLOPE",
    "RUN_FOLDER_FILES",
    "RecordSigma",
    "SEGMENT_S",
    "SlopeScatter",
    "StudyInputError",
    "StudyResult",
    "TABLE3_COMPARISON",
    "analyse_cases",
    "available_cores",
    "calibrated_sigma_w_mps",
    "case_frf_homogeneity",
    "case_from_run_folder",
    "case_order",
    "coherency_bands",
    "control_scenarios",
    "deadband_table",
    "default_study_dir",
    "expected_whittle_slope",
    "frf_homogeneity",
    "gaussianity",
    "highpass_power_gain",
    "input_values",
    "invalid_frequencies",
    "load_controls",
    "load_study_folder",
    "parse_controls",
    "peak_crossing_ratio",
    "phase_lag_rad",
    "prepare_controls",
    "record_sigma_statistics",
    "record_variance_fraction",
    "reference_gain_spread",
    "response_variance",
    "reusable_run_folder",
    "reused_case",
    "run_case",
    "run_controls",
    "run_study",
    "run_study_command",
    "run_variant_study",
    "seed_replicate",
    "segment_summary",
    "segment_table",
    "sigma_table",
    "slope_scatter",
    "slope_table",
    "table3_row",
    "valid_spectra",
    "verdict",
    "whittle_slope_stderr",
    "write_variant_scenarios",
]
