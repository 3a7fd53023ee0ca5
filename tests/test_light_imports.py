"""Commands that only read or describe files start at once: they import nothing heavy.

Each command runs in a fresh interpreter (the only way to see what an import pulls in); the test
fails if a numerical or plotting library is in ``sys.modules`` afterwards.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from pipeline.data import default_scenario, scenarios_root

SHIPPED_SWEEP = scenarios_root() / "sweeps" / "coverage.yaml"

# libraries that cost 0.2–1.7 s each to import and that these commands do not use
HEAVY = ("scipy", "pandas", "matplotlib", "rerun", "jsbsim", "pyarrow", "dask")

_PROBE = """
import contextlib, io, json, sys
from pipeline import cli
with contextlib.redirect_stdout(io.StringIO()):
    try:
        code = cli.main(sys.argv[1:])
    except SystemExit as exc:  # argparse's --help and --version exit
        code = exc.code
loaded = sorted({name.split(".")[0] for name in sys.modules})
print(json.dumps({"code": code, "loaded": loaded}))
"""


def _loaded_after(*argv: str) -> tuple[int, set[str]]:
    done = subprocess.run(
        [sys.executable, "-c", _PROBE, *argv], capture_output=True, text=True, check=True
    )
    answer = json.loads(done.stdout.strip().splitlines()[-1])
    return answer["code"], set(answer["loaded"])


@pytest.mark.parametrize(
    "argv",
    [
        ("--help",),
        ("--version",),
        ("schema",),
        ("validate", str(default_scenario())),
        ("validate", str(SHIPPED_SWEEP)),
    ],
    ids=["help", "version", "schema", "validate", "validate-sweep"],
)
def test_command_imports_nothing_heavy(argv):
    code, loaded = _loaded_after(*argv)
    assert code == 0
    assert not loaded & set(HEAVY), f"{argv[0]} imported {sorted(loaded & set(HEAVY))}"


def test_the_probe_sees_heavy_imports():
    # control: the same probe on a command that loads the gust run's stages reports them
    done = subprocess.run(
        [sys.executable, "-c", "import pipeline.experiments.gust\n" + _PROBE, "--version"],
        capture_output=True,
        text=True,
        check=True,
    )
    loaded = set(json.loads(done.stdout.strip().splitlines()[-1])["loaded"])
    assert {"scipy", "pandas"} <= loaded


def test_written_out_structural_damping_matches_the_airframe():
    from pipeline import airframe
    from pipeline.scenario import AirframeConfig

    assert AirframeConfig().bending_structural_damping_ratio == airframe.STRUCTURAL_DAMPING_RATIO
