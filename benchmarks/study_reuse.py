"""A second ``gustpipe study scenarios/tr89/`` against the first (issue 15: under a third).

Runs the command twice into one fresh temporary study folder, as a user would (its default
outputs: per-run figures and recordings), each time as a subprocess so that imports count too,
and prints both wall times and their ratio; the second run reuses every finished case
(``--fresh`` would fly them again). Usage::

    python benchmarks/study_reuse.py [--folder scenarios/tr89] [--workers 2]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _timed(command: list[str]) -> float:
    started = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})  # fmt: skip
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed:\n{done.stderr}")
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--folder", type=Path, default=ROOT / "scenarios" / "tr89")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    out = Path(tempfile.mkdtemp(prefix="study-reuse-")) / "study"
    command = [sys.executable, "-m", "pipeline.cli", "study", str(args.folder), "--out", str(out),
               "--workers", str(args.workers)]  # fmt: skip
    first = _timed(command)
    second = _timed(command)
    print(f"first {first:.1f} s, second (every case reused) {second:.1f} s: "
          f"ratio {second / first:.3f} (issue 15 asks < 0.333)")  # fmt: skip


if __name__ == "__main__":
    main()
