"""How often does each TR-89 verdict come out otherwise with other seeds? (issue 15)

Runs the eight cases of ``scenarios/tr89/`` with ``--replicates`` other sets of seeds (each seed
s replaced by 1000·s + k, k = 1 … N: the same experiment with other fixed draws; per-run figures,
recordings and the error budget off, which change no number the findings use), analyses each
replicate as a study and prints, per finding, how many replicates gave each verdict, with the
false-failure rate (verdict "not reproduced") and its binomial standard error. With
``--controls`` it also runs every negative control of ``scenarios/tr89_controls/`` per replicate
and counts how often each failed as it must. Usage::

    python benchmarks/tr89_seed_robustness.py [--replicates 20] [--workers 2] [--controls]
        [--out DIR] [--json FILE] [--reanalyse]

docs/tr89.md quotes its output.
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
import time
from collections import Counter
from pathlib import Path

from pipeline.experiments import study

ROOT = Path(__file__).resolve().parent.parent
TR89 = ROOT / "scenarios" / "tr89"
CONTROLS = ROOT / "scenarios" / "tr89_controls"
QUIET = {"outputs": {"figures": False, "recording": False},
         "analysis": {"error_budget": {"enabled": False}}}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replicates", type=int, default=20, help="seed replicates to run")
    parser.add_argument("--first", type=int, default=1, help="first replicate number")
    parser.add_argument("--workers", type=int, default=2, help="worker processes")
    parser.add_argument("--controls", action="store_true", help="also run every control")
    parser.add_argument("--out", type=Path, default=None, help="keep the studies here")
    parser.add_argument("--json", type=Path, default=None, help="write the verdicts here")
    parser.add_argument("--reanalyse", action="store_true",
                        help="analyse the run folders already under --out instead of flying")  # fmt: skip
    args = parser.parse_args()
    if args.reanalyse and args.out is None:
        parser.error("--reanalyse needs --out")
    root = args.out or Path(tempfile.mkdtemp(prefix="tr89-seeds-"))
    verdicts: dict[int, Counter] = {n: Counter() for n in study.CLAIMS}
    controls: dict[str, Counter] = {}
    records = []
    started = time.perf_counter()
    for replicate in range(args.first, args.first + args.replicates):
        study_dir = root / f"replicate-{replicate}"
        if args.reanalyse:
            runs = sorted((study_dir / "runs").iterdir())
            result = study.analyse_cases([study.case_from_run_folder(r) for r in runs])
        else:
            result = study.run_variant_study(
                study.seed_replicate(TR89, replicate, QUIET), study_dir,
                f"seed replicate {replicate} of {TR89}", workers=args.workers,
            )  # fmt: skip
        row = {"replicate": replicate, "verdicts": {f.number: f.status for f in result.findings},
               "criteria": {f.number: {c.criterion.key: c.passed for c in f.criteria}
                            for f in result.findings}}  # fmt: skip
        for finding in result.findings:
            verdicts[finding.number][finding.status] += 1
        if args.controls:
            control_set = study.load_controls(CONTROLS)
            replicated = study.ControlSet(
                control_set.source, study_dir / "scenarios", control_set.controls
            )  # the controls vary this replicate's cases
            outcomes = study.run_controls(
                replicated, root / f"replicate-{replicate}" / "controls", workers=args.workers
            )
            row["controls"] = {o.name: o.failed_as_it_must for o in outcomes}
            for outcome in outcomes:
                controls.setdefault(outcome.name, Counter())[outcome.failed_as_it_must] += 1
        records.append(row)
        print(f"replicate {replicate}: " + ", ".join(
            f"{n}: {s}" for n, s in row["verdicts"].items()), flush=True)  # fmt: skip
    elapsed = time.perf_counter() - started
    count = args.replicates
    print(f"\n{count} replicates of {TR89.name} in {elapsed:.0f} s")
    print(
        "finding | reproduced | partly | not reproduced | not evaluated | false-failure rate ± se"
    )
    for number, counter in verdicts.items():
        failed = counter["not reproduced"]
        rate = failed / count
        se = math.sqrt(max(rate * (1 - rate), 1.0 / count) / count)
        print(f"{number} | {counter['reproduced']} | {counter['partly reproduced']} | {failed} | "
              f"{counter['not evaluated']} | {rate:.2f} ± {se:.2f}")  # fmt: skip
    for name, counter in controls.items():
        print(f"control {name}: failed as it must in {counter[True]} of {count}")
    if args.json:
        args.json.write_text(json.dumps(records, indent=1, default=str) + "\n")


if __name__ == "__main__":
    main()
