"""Result types that experiments produce and writers consume, and the provenance of a run.

Both :mod:`pipeline.experiments` and :mod:`pipeline.outputs` import this module; it imports
neither, so the writers never reach back into an experiment.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd

    from pipeline.flight import TrimResult
    from pipeline.scenario import Scenario


@dataclass(frozen=True)
class RunResult:
    """Everything one run produced, ready for the run folder."""

    scenario: Scenario
    trim: TrimResult
    timeseries: pd.DataFrame
    summary: dict[str, Any]
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    figures: dict[str, Any] = field(default_factory=dict)
    #: The recorder's tape from its start, settling included: only the measured channels
    #: (``tape.parquet``, what ``gustpipe export`` writes out); None: not written.
    tape: pd.DataFrame | None = None


def versions() -> dict[str, str]:
    """Versions of the pipeline and the libraries its numbers depend on."""
    import numpy
    import pandas
    import pyarrow
    import pydantic
    import scipy

    import pipeline
    from pipeline.flight import jsbsim_version

    return {
        "gustpipe": pipeline.__version__,
        "jsbsim": jsbsim_version(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "pandas": pandas.__version__,
        "pyarrow": pyarrow.__version__,
        "pydantic": pydantic.__version__,
    }
