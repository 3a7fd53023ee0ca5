"""The study's result: its cases combined into tables, tests and TR-89's findings.

:func:`analyse_cases` builds a :class:`StudyResult` (the study folder is written from it by
:func:`pipeline.outputs.report.write_study_folder`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from pipeline.experiments.study.cases import (
    CaseResult,
    case_frf_homogeneity,
    deadband_table,
    invalid_frequencies,
    segment_summary,
    segment_table,
    sigma_table,
    slope_table,
)
from pipeline.experiments.study.findings import (
    Finding,
    _finding_1,
    _finding_2,
    _finding_3,
    _finding_4,
    _finding_5,
    _finding_6,
    _finding_7,
    _not_evaluated,
    coherency_bands,
)
from pipeline.experiments.study.statistics import (
    FrfHomogeneity,
    SlopeScatter,
    slope_scatter,
)


@dataclass(frozen=True)
class StudyResult:
    """Everything a study produced (the study folder is written from it).

    Attributes
    ----------
    name : str
        Study name (the scenario folder's name).
    source : str
        The scenario folder.
    cases : tuple of CaseResult
        Every case, in file order, failed ones included.
    slopes : pandas.DataFrame
        :func:`slope_table`.
    ensemble, ensemble_t : EnsembleSlope or None
        Inverse-variance and plain (t) means of the slopes (None with < 2 cases).
    scatter : SlopeScatter or None
        :func:`slope_scatter`.
    sigmas : pandas.DataFrame
        :func:`sigma_table`.
    frf : FrfHomogeneity or None
        Finding 3's test on the raw responses; ``frf_rho_v`` on responses divided by ρV.
    deadband : pandas.DataFrame
        :func:`deadband_table`.
    segments, segment_summary : pandas.DataFrame
        :func:`segment_table` and :func:`segment_summary` (empty without long records).
    findings : tuple of Finding
        Findings 1–7.
    wall_time_s : float
        Wall time of the study [s].
    workers : int
        Worker processes used [-].
    controls : tuple of ControlOutcome
        Negative controls run with the study (:func:`run_controls`), empty when none were.
    """

    name: str
    source: str
    cases: tuple[CaseResult, ...]
    slopes: pd.DataFrame
    ensemble: Any
    ensemble_t: Any
    scatter: SlopeScatter | None
    sigmas: pd.DataFrame
    frf: FrfHomogeneity | None
    frf_rho_v: FrfHomogeneity | None
    deadband: pd.DataFrame
    segments: pd.DataFrame
    segment_summary: pd.DataFrame
    findings: tuple[Finding, ...]
    wall_time_s: float = math.nan
    workers: int = 1
    controls: tuple = ()

    @property
    def failed(self) -> tuple[CaseResult, ...]:
        """The cases that did not run."""
        return tuple(c for c in self.cases if not c.ok)

    @property
    def ok_cases(self) -> tuple[CaseResult, ...]:
        """The cases that ran."""
        return tuple(c for c in self.cases if c.ok)

    def to_pandas(self) -> pd.DataFrame:
        """The slope table (one row per case that ran)."""
        return self.slopes.copy()

    def to_dict(self) -> dict:
        """Numbers of the study for ``study.json``."""
        return {
            "name": self.name,
            "source": self.source,
            "wall_time_s": self.wall_time_s,
            "workers": self.workers,
            "cases": [
                {
                    "name": c.name,
                    "source": c.source,
                    "status": c.status,
                    "error": c.error,
                    "error_type": c.error_type,
                    "wall_time_s": c.wall_time_s,
                    "run_dir": c.run_dir,
                    "altitude_m": c.altitude_m,
                    "tas_mps": c.tas_mps,
                    "seed": c.seed,
                    "duration_s": c.duration_s,
                    "turbulence": c.turbulence,
                    "airframe": c.airframe,
                    "sigma_mps": c.sigma_mps,
                    "sigma_record_mps": c.sigma_record_mps,
                    "expected_sigma": c.expected_sigma.to_dict() if c.expected_sigma else None,
                    "slope": c.slope_fit.to_dict() if c.slope_fit is not None else None,
                    "slope_truth_vane": (
                        c.truth_slope_fit.to_dict() if c.truth_slope_fit is not None else None
                    ),
                    "expected_slope": c.expected_slope,
                    "expected_slope_stderr": c.expected_slope_stderr,
                    "coherency_bands": coherency_bands(c.spectra)
                    if c.spectra is not None
                    else None,
                    "bending": c.bending,
                    "gaussianity": c.gaussianity,
                    "invalid_spectra_hz": invalid_frequencies(c.spectra_raw),
                    "scenario_hash": c.scenario_hash,
                    "reused": c.reused,
                }
                for c in self.cases
            ],
            "reused_cases": [c.name for c in self.cases if c.reused],
            "ensemble": self.ensemble.to_dict() if self.ensemble is not None else None,
            "ensemble_t": self.ensemble_t.to_dict() if self.ensemble_t is not None else None,
            "scatter": self.scatter.to_dict() if self.scatter is not None else None,
            "frf": self.frf.to_dict() if self.frf is not None else None,
            "frf_rho_v": self.frf_rho_v.to_dict() if self.frf_rho_v is not None else None,
            "segment_summary": self.segment_summary.to_dict(orient="records"),
            "findings": [f.to_dict() for f in self.findings],
            "controls": [c.to_dict() for c in self.controls],
        }

    def figures(self) -> dict:
        """The study-level figures by name (:mod:`pipeline.outputs.study_figures`)."""
        from pipeline.outputs.study_figures import study_figures

        return study_figures(self)

    def plot(self, name: str = "slopes"):
        """One study figure.

        Parameters
        ----------
        name : str, optional
            One of :data:`pipeline.outputs.study_figures.FIGURES`.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from pipeline.outputs.study_figures import FIGURES

        if name not in FIGURES:
            raise ValueError(f"name must be one of {', '.join(FIGURES)}, got {name!r}")
        return FIGURES[name](self)


def case_order(case: CaseResult) -> tuple:
    """Sort key of cases: by height, then by name with its numbers compared as numbers.

    Parameters
    ----------
    case : CaseResult
    """
    import re

    height = case.altitude_m if np.isfinite(case.altitude_m) else math.inf
    parts = re.split(r"(\d+)", case.name)
    return (height, [(0, int(p)) if p.isdigit() else (1, p) for p in parts if p])


def analyse_cases(
    cases: Sequence[CaseResult],
    name: str = "study",
    source: str = "",
    wall_time_s: float = math.nan,
    workers: int = 1,
) -> StudyResult:
    """Combine the cases of a study: tables, tests and the verdict on every TR-89 finding.

    Parameters
    ----------
    cases : sequence of CaseResult
        Results of :func:`run_case` (failed ones are listed, not analysed).
    name : str, optional
        Study name.
    source : str, optional
        Scenario folder.
    wall_time_s : float, optional
        Wall time of the runs [s].
    workers : int, optional
        Worker processes used [-].

    Returns
    -------
    StudyResult
    """
    from pipeline.analysis import slope

    cases = tuple(sorted(cases, key=case_order))
    ran = [c for c in cases if c.ok]
    slopes = slope_table(ran)
    ensemble = ensemble_t = scatter = None
    fits = [c.slope_fit for c in ran if c.slope_fit is not None]
    if len(fits) >= 2:
        ensemble = slope.combine(fits, method="ivw")
        ensemble_t = slope.combine(fits, method="t")
        scatter = slope_scatter(slopes, ensemble)
    frf = case_frf_homogeneity(ran)
    frf_rho_v = case_frf_homogeneity(ran, normalisation="rho_v")
    deadband = deadband_table(ran)
    findings = (
        _finding_1(slopes, ensemble, ensemble_t, scatter, ran)
        if ensemble is not None
        else _not_evaluated(1, "fewer than two cases ran"),
        _finding_2(ran),
        _finding_3(ran, frf, frf_rho_v),
        _finding_4(ran),
        _finding_5(ran),
        _finding_6(ran),
        _finding_7(deadband, ran),
    )
    return StudyResult(
        name=name,
        source=source,
        cases=cases,
        slopes=slopes,
        ensemble=ensemble,
        ensemble_t=ensemble_t,
        scatter=scatter,
        sigmas=sigma_table(ran),
        frf=frf,
        frf_rho_v=frf_rho_v,
        deadband=deadband,
        segments=segment_table(ran),
        segment_summary=segment_summary(ran),
        findings=findings,
        wall_time_s=wall_time_s,
        workers=workers,
    )
