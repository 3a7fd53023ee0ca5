"""Commands that only read or describe files start at once: they import nothing heavy.

Each command runs in a fresh interpreter (the only way to see what an import pulls in); the test
fails if a numerical or plotting library is in ``sys.modules`` afterwards.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
import yaml

from pipeline.data import default_scenario, scenarios_root

SHIPPED_SWEEP = scenarios_root() / "sweeps" / "coverage.yaml"
SHIPPED_ENGINE = scenarios_root() / "engine" / "queenair_test_cell.yaml"
SHIPPED_TURBOJET = scenarios_root() / "engine" / "jr100h_test_cell.yaml"
SHIPPED_RECORDED = scenarios_root() / "recorded" / "tr89_580m_minute.yaml"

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
        ("validate", str(SHIPPED_ENGINE)),
        ("validate", str(SHIPPED_TURBOJET)),
    ],
    ids=["help", "version", "schema", "validate", "validate-sweep", "validate-engine",
         "validate-turbojet"],
)  # fmt: skip
def test_command_imports_nothing_heavy(argv):
    code, loaded = _loaded_after(*argv)
    assert code == 0
    assert not loaded & set(HEAVY), f"{argv[0]} imported {sorted(loaded & set(HEAVY))}"


def test_validating_a_recorded_scenario_reads_its_data_and_nothing_more():
    # the data file is read to check it against the analysis: pandas (and pyarrow for
    # Parquet data) are what that needs; the analysis and the physics are not loaded
    code, loaded = _loaded_after("validate", str(SHIPPED_RECORDED))
    assert code == 0
    heavy = loaded & (set(HEAVY) - {"pandas", "pyarrow"})
    assert not heavy, f"validate imported {sorted(heavy)}"


def test_a_sweep_reads_each_model_once_and_still_checks_every_model(tmp_path, monkeypatch):
    import pipeline.scenario as scenario_module
    from pipeline.sweep import SweepError, plan_sweep

    reads = []
    check = scenario_module.check_model_files
    monkeypatch.setattr(scenario_module, "check_model_files", lambda p: reads.append(p) or check(p))
    document = yaml.safe_load(SHIPPED_SWEEP.read_text())
    document["axes"] = {"seed": {"seeds": 20}}
    plan = plan_sweep(document, base_dir=SHIPPED_SWEEP.parent)
    assert len(plan.cases) == 20
    assert len(reads) == 1  # one model, read once for the base and its 20 cases
    # control: a case naming a model that does not exist is refused, naming the case
    document["axes"] = {"aircraft": ["queenair_b65", "no_such_airplane"]}
    with pytest.raises(SweepError, match=r"axes\.aircraft\[1\].*unknown aircraft 'no_such_airplane'"):
        plan_sweep(document, base_dir=SHIPPED_SWEEP.parent)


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


_BLAS_PROBE = """
import json, os, sys
from pipeline import cli
assert "numpy" not in sys.modules  # the setting must come before numpy loads its BLAS
try:
    cli.main(["--version"])
except SystemExit:
    pass
print(json.dumps({v: os.environ.get(v) for v in cli.BLAS_THREAD_VARIABLES}))
"""


@pytest.mark.parametrize("preset", [None, "2"])
def test_blas_runs_on_one_thread_unless_the_user_chose(preset):
    import os

    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS",
                                                             "MKL_NUM_THREADS", "OMP_NUM_THREADS")}
    if preset is not None:
        env["OPENBLAS_NUM_THREADS"] = preset
    done = subprocess.run([sys.executable, "-c", _BLAS_PROBE], capture_output=True, text=True,
                          check=True, env=env)  # fmt: skip
    chosen = json.loads(done.stdout.strip().splitlines()[-1])
    assert chosen["OPENBLAS_NUM_THREADS"] == (preset or "1")  # the user's choice is kept
    assert chosen["MKL_NUM_THREADS"] == chosen["OMP_NUM_THREADS"] == "1"


def test_a_sweep_without_figures_never_loads_matplotlib():
    # matplotlib costs ~0.3 s to import; a sweep of runs with figures off never draws
    probe = (
        "import importlib, sys\nimport pipeline.sweep.command\n"
        "from pipeline.experiments.gust import RUN_MODULES\n"
        "for name in RUN_MODULES:\n    importlib.import_module(name)\n"
        "print('matplotlib' in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "False"
