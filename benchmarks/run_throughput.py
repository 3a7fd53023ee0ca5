"""Throughput of whole commands against the simulator they wrap (issue 18), in one run.

Prints:

- whole ``gustpipe run`` steps/s ÷ bare JSBSim steps/s, for 60 s and 600 s records (the default
  TR-89 scenario with that duration, figures and recording off). Both are fresh processes of the
  same interpreter, timed from outside, interpreter start to exit (the same process kind): the
  bare one imports JSBSim, loads and trims the same model at the same rate and steps its
  ``run()`` loop over the same number of steps (settling included), nothing else (target ≥ 0.5
  at 600 s). The ratio against the bare loop alone (its ``run()`` calls, timed inside) is
  printed beside it: it charges the run with the interpreter's and the libraries' start-up too;
- the run's own accounting (``summary.json`` ``wall_time_s``): the non-flight stages ÷ the
  flight stage (target ≤ 1), and every part;
- ``gustpipe validate`` of the default scenario, wall time of the whole process (target < 0.5 s);
- the speed-up of a 6-case sweep of 30 s records on 2 workers over 1 worker, each sweep a fresh
  ``gustpipe sweep`` process so that each pays its own start-up (target ≥ 1.8), and beside it
  the bound that start-up sets: a process importing what a case needs is timed alone (S), and
  with the 1-worker sweep's time T₁, no 2-worker sweep can beat T₁ / (S + (T₁ − S)/2).

Every measurement alternates with its baseline, ``--repeats`` times, and keeps the best of
each, so that other load on the machine hits both alike; the load average is printed. Usage::

    python benchmarks/run_throughput.py [--repeats 2] [--durations 60 600] [--no-sweep]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "scenarios" / "tr89" / "580m_a.yaml"
SWEEP = ROOT / "scenarios" / "sweeps" / "coverage.yaml"
# flight (the simulator's share) and startup are not "non-flight stages"; total is their sum
NOT_STAGES = ("flight", "startup", "total")

_BARE = """
import sys, time
from pipeline.flight import Airplane, FlightCondition
steps, rate = int(sys.argv[1]), float(sys.argv[2])
airplane = Airplane("queenair_b65", FlightCondition(580.0, 75.0, 2750.0), sim_rate_hz=rate)
airplane.trim()
airplane.node("simulation/models/FGPropagate/enabled").set_double_value(1.0)
run = airplane.fdm.run
started = time.perf_counter()
for _ in range(steps):
    run()
print(time.perf_counter() - started)
"""


# what a sweep process imports before its first case: its start-up, serial in every sweep
_CASE_IMPORTS = """
import importlib
from pipeline.experiments.gust import RUN_MODULES
for name in RUN_MODULES:
    importlib.import_module(name)
"""


def _environment() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT)}


def _wall_s(argv: list[str]) -> float:
    started = time.perf_counter()
    subprocess.run(argv, env=_environment(), check=True, capture_output=True)
    return time.perf_counter() - started


def _gustpipe(*args: str) -> list[str]:
    return [sys.executable, "-m", "pipeline.cli", *args]


def _run_case(duration_s: float, scratch: Path, repeats: int) -> dict:
    data = yaml.safe_load(SCENARIO.read_text())
    data["duration_s"] = duration_s
    data["outputs"] = {"figures": False, "recording": False}
    path = scratch / f"run_{duration_s:g}.yaml"
    path.write_text(yaml.safe_dump(data))
    steps = int(round((duration_s + data["settle_s"]) * data["sim_rate_hz"]))
    bare_s, loop_s, whole_s, times = [], [], [], []
    for index in range(repeats):
        started = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-c", _BARE, str(steps), str(data["sim_rate_hz"])],
            env=_environment(),
            check=True,
            capture_output=True,
            text=True,
        )
        bare_s.append(time.perf_counter() - started)
        loop_s.append(float(done.stdout.split()[-1]))
        out = scratch / f"run_{duration_s:g}_{index}"
        whole_s.append(_wall_s(_gustpipe("run", str(path), "--out", str(out))))
        times.append(json.loads((out / "summary.json").read_text())["wall_time_s"])
    best = min(range(repeats), key=lambda i: whole_s[i])
    return {
        "steps": steps,
        "bare_s": min(bare_s),
        "loop_s": min(loop_s),
        "whole_s": min(whole_s),
        "times": times[best],
    }


def _sweep_file(scratch: Path, cases: int, duration_s: float) -> Path:
    data = yaml.safe_load(SWEEP.read_text())
    data["name"] = "throughput"
    data["base"]["duration_s"] = duration_s
    data["axes"] = {"seed": {"seeds": cases}}
    path = scratch / "sweep.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2, help="alternating repetitions")
    parser.add_argument("--durations", type=float, nargs="+", default=[60.0, 600.0])
    parser.add_argument("--cases", type=int, default=6, help="sweep cases")
    parser.add_argument("--case-seconds", type=float, default=30.0, help="sweep record [s]")
    parser.add_argument("--no-sweep", action="store_true", help="skip the sweep speed-up")
    args = parser.parse_args()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load average (1 min) at start: {load:.2f} on {os.cpu_count()} cores")
    with tempfile.TemporaryDirectory(prefix="throughput-") as scratch_name:
        scratch = Path(scratch_name)
        validate_s = min(
            _wall_s(_gustpipe("validate", str(SCENARIO))) for _ in range(max(3, args.repeats))
        )
        print(f"validate (whole process)     : {validate_s:6.3f} s  (target < 0.5 s)")
        for duration_s in args.durations:
            case = _run_case(duration_s, scratch, args.repeats)
            times = case["times"]
            whole_rate = case["steps"] / case["whole_s"]
            non_flight = sum(v for k, v in times.items() if k not in NOT_STAGES)
            print(
                f"{duration_s:g} s record ({case['steps']} steps): whole run "
                f"{case['whole_s']:.2f} s, bare JSBSim process {case['bare_s']:.2f} s "
                f"(its run() loop {case['loop_s']:.2f} s)"
            )
            print(
                f"  whole-run / bare steps/s   : {whole_rate * case['bare_s'] / case['steps']:6.3f}  "
                f"(target >= 0.5 at 600 s; against the loop alone "
                f"{whole_rate * case['loop_s'] / case['steps']:.3f})"
            )
            print(
                f"  non-flight stages / flight : {non_flight / times['flight']:6.3f}  "
                f"(target <= 1; startup {times.get('startup', float('nan')):.2f} s apart)"
            )
            parts = ", ".join(f"{k} {v:.2f}" for k, v in times.items())
            print(f"  wall_time_s                : {parts}")
        if not args.no_sweep:
            sweep = _sweep_file(scratch, args.cases, args.case_seconds)
            serial_s, pool_s = [], []
            for index in range(args.repeats):
                for workers, into in ((1, serial_s), (2, pool_s)):
                    out = scratch / f"sweep_{workers}_{index}"
                    into.append(
                        _wall_s(_gustpipe("sweep", str(sweep), "--workers", str(workers),
                                          "--out", str(out)))  # fmt: skip
                    )
            print(
                f"sweep {args.cases} x {args.case_seconds:g} s: 1 worker {min(serial_s):.2f} s, "
                f"2 workers {min(pool_s):.2f} s"
            )
            startup_s = min(_wall_s([sys.executable, "-c", _CASE_IMPORTS]) for _ in range(3))
            serial = min(serial_s)
            bound = serial / (startup_s + 0.5 * (serial - startup_s))
            print(
                f"  speed-up                   : {serial / min(pool_s):6.3f}  "
                f"(target >= 1.8; start-up of a case's imports {startup_s:.2f} s bounds it "
                f"at {bound:.2f})"
            )
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load average (1 min) at end: {load:.2f} (other load lowers every ratio)")


if __name__ == "__main__":
    main()
