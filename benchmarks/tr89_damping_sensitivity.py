"""Findings 2–4 against the wing-bending damping ratio, 0.02 … 0.12 (issue 15).

Runs the eight cases of ``scenarios/tr89/`` with ``airframe.bending_damping_ratio`` set to each
value of ``--damping`` ("auto" is the derived one), for the shipped seeds and ``--replicates``
other seed sets (per-run figures, recordings and the error budget off), and prints per damping:
the half-power width 2ζf_n against the analysis' frequency step, the P_aa peak and its prominence,
how many estimates have coherency above 1 or a non-positive power in 4–9 Hz, the phase lag at
the peak (estimate and linear reference), the coherency bands, the gain ratio at the peak and the
verdicts of findings 2–4. Usage::

    python benchmarks/tr89_damping_sensitivity.py [--damping 0.02 0.03 0.05 auto 0.1 0.12]
        [--replicates 2] [--workers 2]

docs/tr89.md quotes its output.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from pipeline.experiments import study

ROOT = Path(__file__).resolve().parent.parent
TR89 = ROOT / "scenarios" / "tr89"


def _value(text: str):
    return text if text == "auto" else float(text)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--damping", nargs="+", type=_value,
                        default=[0.02, 0.03, 0.05, "auto", 0.10, 0.12])  # fmt: skip
    parser.add_argument("--replicates", type=int, default=2, help="extra seed sets")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    root = Path(tempfile.mkdtemp(prefix="tr89-damping-"))
    print(
        "ζ | 2ζf_n [Hz] | P_aa peak [Hz] | prominence | γ²>1 or P≤0 in 4–9 Hz | lag at peak "
        "[rad] (reference) | γ² 0.5–4 / 6–10 Hz | gain/io at peak | verdicts 2, 3, 4"
    )
    for damping in args.damping:
        override = {"outputs": {"figures": False, "recording": False},
                    "analysis": {"error_budget": {"enabled": False}},
                    "airframe": {"bending_damping_ratio": damping}}  # fmt: skip
        rows = []
        for replicate in range(0, args.replicates + 1):
            label = f"{damping}-{replicate}"
            scenarios = (
                [(p.name, d) for p, d in study.load_study_folder(TR89, override)]
                if replicate == 0
                else study.seed_replicate(TR89, replicate, override)
            )
            result = study.run_variant_study(scenarios, root / label,
                                             f"damping {damping}, replicate {replicate}",
                                             workers=args.workers)  # fmt: skip
            cases = result.ok_cases
            f2, f3, f4 = result.findings[1], result.findings[2], result.findings[3]
            bad = 0
            for case in cases:
                band = case.spectra_raw[
                    (case.spectra_raw["f_hz"] >= 4) & (case.spectra_raw["f_hz"] <= 9)
                ]
                bad += int(
                    ((band["coherency"] > 1) | (band["p_aa"] <= 0) | (band["p_ww"] <= 0)).sum()
                )
            rows.append(
                {
                    "width": np.mean([c.bending["half_power_width_hz"] for c in cases]),
                    "zeta": np.mean([c.bending["damping_ratio"] for c in cases]),
                    "peak": np.mean(list(f2.numbers["peak_hz"].values())),
                    "prominence": np.mean(list(f2.numbers["peak_prominence"].values())),
                    "bad": bad,
                    "lag": f3.numbers["phase_lag_mean_rad"],
                    "lag_ref": float(np.nanmean(f3.numbers["phase_lag_reference_rad"])),
                    "low": np.mean([v["coherency_low"] for v in f4.numbers["per_case"].values()]),
                    "high": np.mean([v["coherency_high"] for v in f4.numbers["per_case"].values()]),
                    "ratio": np.mean(
                        [v["gain_over_io_at_peak"] for v in f4.numbers["per_case"].values()]
                    ),
                    "verdicts": (f2.status, f3.status, f4.status),
                }
            )
        mean = {k: np.mean([r[k] for r in rows]) for k in rows[0] if k != "verdicts"}
        verdicts = "; ".join(", ".join(r["verdicts"]) for r in rows)
        print(f"{mean['zeta']:.3f} | {mean['width']:.2f} | {mean['peak']:.2f} | "
              f"{mean['prominence']:.1f} | {mean['bad'] / len(rows):.1f} per study | "
              f"{mean['lag']:.2f} ({mean['lag_ref']:.2f}) | {mean['low']:.2f} / {mean['high']:.2f} | "
              f"{mean['ratio']:.2f} | {verdicts}", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
