"""Coverage of the total error bound R_total beside Goodman's R, over synthetic resonances.

The full grid (coherency 0.6 … 0.99 × ζ 0.05 … 0.5 × h 50 … 200 × W1/W2/W3, 108 cells) runs as
``benchmarks/error_bound_coverage.py`` and is quoted in docs/analysis.md. Here: its centre cell,
every one-at-a-time variation, four corners and the issue's white-noise example, 300 records
each (tests/_coverage.py says what is counted). R_total must cover 93–97 % in every cell; the
per-record standard error is 0.1–0.4 %, so the band is ≥ 4 standard errors wide on each side of
the cells' 94–96 %. Goodman's R, printed beside, falls below 93 % where the lag window's bias
matters: the same test applied to it fails, so the test can fail.
"""

from __future__ import annotations

import pytest
from _coverage import Setting, coverage

CENTRE = Setting(0.9, 0.3, 100, "W2")
CELLS = [
    CENTRE,
    Setting(0.6, 0.3, 100, "W2"),
    Setting(0.99, 0.3, 100, "W2"),
    Setting(0.9, 0.05, 100, "W2"),
    Setting(0.9, 0.5, 100, "W2"),
    Setting(0.9, 0.3, 50, "W2"),
    Setting(0.9, 0.3, 200, "W2"),
    Setting(0.9, 0.3, 100, "W1"),
    Setting(0.9, 0.3, 100, "W3"),
    # corners: most bias (little noise, light damping, few lags) and least (W1 at 200 lags)
    Setting(0.99, 0.05, 50, "W2"),
    Setting(0.99, 0.1, 50, "W3"),
    Setting(0.99, 0.5, 200, "W1"),
    Setting(0.6, 0.05, 200, "W3"),
    # the example: 3 Hz, ζ = 0.3, h = 100, W2, small white output noise
    Setting(None, 0.3, 100, "W2", noise_std=0.1),
]


@pytest.fixture(scope="module")
def results():
    return [coverage(cell, n_records=300, seed=11 + i) for i, cell in enumerate(CELLS)]


def test_total_bound_covers_93_to_97_percent_and_goodman_is_printed_beside(results, capsys):
    with capsys.disabled():
        print("\ncoverage at δ = 0.95, 300 records per cell:")
        for result in results:
            print("  " + result.row())
    for result in results:
        assert 0.93 <= result.total <= 0.97, result.row()
        # it says something: undefined only where R is or where the bias is not resolved by
        # doubling h (up to a fifth of the frequencies in the corners with 7× too few lags)
        assert result.total_defined > 0.75 * result.goodman_defined, result.row()
    # Goodman's R alone: random error only, it misses the resolution bias in the corners
    assert min(r.goodman for r in results) < 0.93
    worst = min(results, key=lambda r: r.goodman)
    assert worst.total - worst.goodman > 0.03, worst.row()
