"""Result types that experiments produce and writers consume, and the provenance of a run.

Both :mod:`pipeline.experiments` and :mod:`pipeline.outputs` import this module; it imports
neither, so the writers never reach back into an experiment.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd

    from pipeline.flight import TrimResult
    from pipeline.scenario import Scenario


@dataclass(frozen=True)
class RunResult:
    """Everything one run produced, ready for the run folder.

    ``started_s`` is the :func:`time.perf_counter` reading when the run began, so that the
    writer can account for the seconds before it (``summary.json`` ``wall_time_s.startup``).
    """

    scenario: Scenario
    trim: TrimResult
    timeseries: pd.DataFrame
    summary: dict[str, Any]
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    figures: dict[str, Any] = field(default_factory=dict)
    started_s: float = math.nan
    #: The recorder's tape from its start, settling included: only the measured channels
    #: (``tape.parquet``, what ``gustpipe export`` writes out); None: not written.
    tape: pd.DataFrame | None = None


def process_started_s() -> float | None:
    """The :func:`time.perf_counter` reading at which this process started, or None where the
    operating system does not say (read from Linux's ``/proc``, to 10 ms) [s]."""
    try:
        after_name = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()
        start_ticks = int(after_name[19])  # field 22, starttime, in clock ticks after boot
        uptime_s = float(Path("/proc/uptime").read_text().split()[0])
        ticks_per_s = os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError, AttributeError):
        return None
    return time.perf_counter() - max(0.0, uptime_s - start_ticks / ticks_per_s)


def add_elapsed(times: dict[str, float], name: str, started_s: float) -> None:
    """Add the seconds since ``started_s`` to ``times[name]`` (a ``wall_time_s`` part).

    Parameters
    ----------
    times : dict of str to float
        The parts so far, changed in place [s].
    name : str
        The part, e.g. ``"write_tables"``; a part timed again accumulates [-].
    started_s : float
        :func:`time.perf_counter` reading when the part began [s].
    """
    times[name] = round(times.get(name, 0.0) + time.perf_counter() - started_s, 4)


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
