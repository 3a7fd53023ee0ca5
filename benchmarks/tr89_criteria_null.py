"""The counting criteria's statistics under the claim: 15 s records of a Gaussian field (issue 15).

Synthesises long von Kármán fields (V = 75 m/s, the scale lengths of the four TR-89 heights),
high-passes them as the tr89 instruments do (2nd-order Butterworth at 0.1 Hz), cuts them into
``--records`` 15 s records per height, runs the counting meter (Δw = 0.5 m/s at TR-89's σ) and
prints the sampling distribution of the statistics findings 5 and 6 are judged by: σ(level
crossing)/σ(time above), σ(maxima), σ(minima), σ(zero-crossing extremes) over σ(time above), both
amplitude conventions over σ(time above), and the pooled Gaussianity z of eight records
(:func:`pipeline.experiments.study.gaussianity`). These records are independent of the study's
seeds and fix the criteria's thresholds (docs/tr89.md, "Criteria"). No JSBSim: the field itself.
Usage::

    python benchmarks/tr89_criteria_null.py [--records 400]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import scipy.signal

from pipeline import atmosphere
from pipeline.analysis import counting
from pipeline.experiments import study

#: (L_w [m], σ_w [m/s]) of the four heights (scenarios/tr89/).
HEIGHTS = ((90.0, 0.688), (210.0, 0.903), (342.6, 1.088), (762.0, 2.14))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--records", type=int, default=400, help="15 s records per height")
    args = parser.parse_args()
    tas, fs, duration, preroll = 75.0, 100.0, 15.0, 40.0
    rows, pooled = [], []
    started = time.perf_counter()
    for index, (scale, sigma_w) in enumerate(HEIGHTS):
        total = args.records * duration + preroll
        field = atmosphere.synthesize("von_karman", sigma_w, scale, tas * total + 10.0,
                                      tas / 200.0, 1000 + index)  # fmt: skip
        gust = field.sample(np.arange(int(total * fs)) * tas / fs)
        sos = scipy.signal.butter(2, 0.1, btype="highpass", fs=fs, output="sos")
        records = scipy.signal.sosfilt(sos, gust)[int(preroll * fs) :].reshape(args.records, -1)
        for record in records:
            s = counting.count(record, 1.0 / fs, 0.5).sigma()
            base = s["time_above"]
            rows.append([s["level_crossing"] / base, s["maxima"] / base, s["minima"] / base,
                         s["zero_crossing_extremes"] / base, s["amplitude_rise"] / base,
                         s["amplitude"] / base])  # fmt: skip
        for group in records[: (args.records // 8) * 8].reshape(-1, 8, records.shape[1]):
            result = study.gaussianity(group)
            pooled.append([result["skewness_z"], result["kurtosis_z"]])
    table = np.array(rows)
    names = ("σ(level crossing)/σ(time above)", "σ(maxima)/σ(time above)",
             "σ(minima)/σ(time above)", "σ(zero-crossing extremes)/σ(time above)",
             "σ(amplitude, rise as amplitude)/σ(time above)",
             "σ(amplitude, rise as range)/σ(time above)")  # fmt: skip
    print(f"{table.shape[0]} records of 15 s in {time.perf_counter() - started:.0f} s")
    print("statistic | mean | sd | 0.5 % | 2.5 % | 97.5 % | 99.5 %")
    for name, column in zip(names, table.T, strict=True):
        q = np.nanpercentile(column, [0.5, 2.5, 97.5, 99.5])
        print(f"{name} | {np.nanmean(column):.3f} | {np.nanstd(column):.3f} | "
              + " | ".join(f"{v:.3f}" for v in q))  # fmt: skip
    z = np.array(pooled)
    rejected = np.mean((np.abs(z) > 3.0).any(axis=1))
    print(
        f"pooled Gaussianity of 8 records, {z.shape[0]} groups: sd(z_skew) {z[:, 0].std():.2f}, "
        f"sd(z_kurt) {z[:, 1].std():.2f}, mean z_kurt {z[:, 1].mean():+.2f}, "
        f"rejected at |z| > 3: {100 * rejected:.1f} %"
    )


if __name__ == "__main__":
    main()
