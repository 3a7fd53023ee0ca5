"""Coverage of Goodman's R and of the total bound R_total over the full grid (docs/analysis.md).

Grid: coherency 0.6 / 0.9 / 0.99 (output noise shaped like the output, so the coherency is the
same at every frequency) × damping ζ 0.05 / 0.1 / 0.3 / 0.5 of a 3 Hz resonance × h = 50 / 100 /
200 lags × windows W1 / W2 / W3, white input, M = 1500 (TR-89's 15 s at 100 Hz), δ = 0.95,
300 records per cell. Extra rows: gust-like (f^−5/3) input, and white output noise at three
levels (the issue's example: 3 Hz, ζ = 0.3, h = 100, W2, falling noise).

Coverage is counted as ``tests/_coverage.py`` says: interior frequencies with true coherency
≥ 0.5 where the bound is defined. Prints one line per cell and the range of R_total's coverage.

Run: ``python benchmarks/error_bound_coverage.py [--records N] [--quick]`` (about 3 minutes).
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from _coverage import Setting, coverage  # noqa: E402

COHERENCIES = (0.6, 0.9, 0.99)
DAMPINGS = (0.05, 0.1, 0.3, 0.5)
LAGS = (50, 100, 200)
WINDOWS = ("W1", "W2", "W3")


def grid() -> list[Setting]:
    cells = [
        Setting(coherency, damping, lags, window)
        for window, coherency, damping, lags in itertools.product(
            WINDOWS, COHERENCIES, DAMPINGS, LAGS
        )
    ]
    extra = [
        Setting(coherency, damping, lags, "W2", input="gust")
        for coherency, damping, lags in itertools.product((0.6, 0.99), (0.05, 0.3), (50, 200))
    ]
    extra += [Setting(None, 0.3, 100, "W2", noise_std=sigma) for sigma in (1.0, 0.3, 0.1)]
    extra += [Setting(None, 0.3, 50, "W2", noise_std=sigma) for sigma in (1.0, 0.1)]
    return cells + extra


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--records", type=int, default=300, help="records per cell")
    parser.add_argument("--quick", action="store_true", help="W2 cells and extra rows only")
    args = parser.parse_args(argv)
    cells = grid()
    if args.quick:
        cells = [c for c in cells if c.window == "W2"]
    started = time.perf_counter()
    results = []
    for setting in cells:
        result = coverage(setting, n_records=args.records, seed=7)
        results.append(result)
        print(result.row(), flush=True)
    main_grid = [r for r in results if r.setting.noise_std is None and r.setting.input == "white"]
    totals = [r.total for r in main_grid]
    goodmans = [r.goodman for r in main_grid]
    print(
        f"\nmain grid ({len(main_grid)} cells × {args.records} records): R_total covers "
        f"{min(totals):.1%} … {max(totals):.1%}; Goodman's R {min(goodmans):.1%} … "
        f"{max(goodmans):.1%}; {time.perf_counter() - started:.0f} s"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
