"""Shared fixtures, and the hypothesis profile: property tests draw the same examples on every
run (CI cannot flake on a newly found example); ``HYPOTHESIS_PROFILE=explore`` draws fresh ones
for a developer hunting for new counterexamples."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

settings.register_profile("deterministic", derandomize=True, database=None)
settings.register_profile("explore", max_examples=1000)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "deterministic"))

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO


@pytest.fixture(scope="session")
def tr89_study(tmp_path_factory):
    """The shipped eight TR-89 cases as one study, per-run figures off (they change no number);
    shared by the study's tests (tests/test_study.py, tests/test_study_controls.py)."""
    from pipeline.experiments import study

    out = tmp_path_factory.mktemp("study") / "tr89"
    done = []
    result = study.run_study(
        REPO / "scenarios" / "tr89", out_dir=out, workers=2,
        override={"outputs": {"figures": False}},
        progress=lambda case, i, n: done.append((case.name, case.status)),
    )  # fmt: skip
    return result, out, done
