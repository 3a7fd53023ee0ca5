"""Are the engine experiment's stated standard errors honest on the JR100H? (seeded Monte Carlo)

Runs the sine and random-signal methods with TR-238's settings (±200 rpm sines at 0.1 … 12.8 Hz,
±100 rpm binary noise, Table 7) through the instruments and their noise, over many seeds, on the
linearised JR100H (whose T_E is exactly the static prediction's) and on the JR100H itself, and
prints the standardised errors (estimate − static)/σ of T_E: their standard deviation should be
near 1 if the stated σ are honest; on the engine their mean shows how far the methods' linear
approximation of the nonlinear engine sits from the tangent linearisation.

    python benchmarks/tr238_uncertainty.py [--seeds 40] [--speed 10500]

Quoted in docs/turbojet.md (Uncertainty).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from pipeline.experiments import engine


def run(model: str, seed: int, speed: float) -> dict:
    scenario = engine.parse_engine_scenario(
        {
            "experiment": "engine",
            "name": "uncertainty",
            "seed": seed,
            "plant": {"model": model, "outputs": ["speed_rpm", "thrust_n"]},
            "operating_speeds": [speed],
            "sim_rate_hz": 500,
            "band_scale": 1.0,
            "methods": ["static", "sine", "random"],
            "linearity": {"enabled": False},
            "sine": {
                "speed_amplitude": 200,
                "frequencies_hz": [0.1, 0.2, 0.4, 0.8, 1.6, 3.24, 6.4, 12.8],
                "cycles": 2,
                "settle_time_constants": 6,
            },
            "random": {"speed_amplitude": 100},
        }
    )
    methods = engine.run_engine_experiment(scenario).summary["engine"]["methods"]
    truth = methods["static"]["time_constant_s"][0]
    return {
        m: (methods[m]["time_constant_s"][0] - truth)
        / methods[m]["standard_errors"][0]["time_constant_s"]
        for m in ("sine", "random")
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=40)
    parser.add_argument("--speed", type=float, default=10500.0)
    args = parser.parse_args()
    for model in ("jr100h_linear", "jr100h"):
        started = time.perf_counter()
        z = {"sine": [], "random": []}
        for seed in range(args.seeds):
            for method, value in run(model, seed, args.speed).items():
                z[method].append(value)
        for method, values in z.items():
            values = np.array(values)
            print(
                f"{model:14s} {method:6s} at {args.speed:g} rpm, {values.size} seeds: "
                f"z mean {values.mean():+.2f} ± {1 / math.sqrt(values.size):.2f}, "
                f"std {values.std(ddof=1):.2f} ± {1 / math.sqrt(2 * values.size):.2f}"
            )
        print(f"  ({time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
