"""Every second of an engine run is accounted for in ``summary.json`` (issue 18, item 3).

The gust run's accounting is tested in ``tests/test_throughput.py``; here the engine run's,
through ``gustpipe run`` in this process (its ``startup`` then holds the test session's life).
"""

from __future__ import annotations

import json

import yaml

from pipeline import cli
from pipeline.data import scenarios_root


def test_engine_run_wall_times_partition_the_total(tmp_path):
    # the linearised JR100H with the findings report (its parts: points, findings, report);
    # figures off keeps the test at ~2 s, the figure path is the gust run's writer
    data = yaml.safe_load((scenarios_root() / "engine" / "jr100h_linear_control.yaml").read_text())
    data["outputs"] = {"figures": False}
    data["operating_speeds"] = [9500, 12500]
    path = tmp_path / "engine.yaml"
    path.write_text(yaml.safe_dump(data))
    assert cli.main(["run", str(path), "--out", str(tmp_path / "run")]) == 0
    times = json.loads((tmp_path / "run" / "summary.json").read_text())["wall_time_s"]
    parts = ("startup", "band", "point_9500", "point_12500", "assemble", "controls", "findings",
             "write_tables", "write_report")  # fmt: skip
    assert set(parts) <= set(times) and "figures" not in times
    assert all(times[name] >= 0.0 for name in parts)
    after_startup_s = times["total"] - times["startup"]
    covered_s = sum(v for name, v in times.items() if name not in ("total", "startup"))
    # what is left is the CLI around the run (folder checks, the summary's own writing)
    assert 0.9 * after_startup_s <= covered_s <= after_startup_s


def test_engine_experiment_alone_has_no_total(tmp_path):
    # without the process start (the Python API), the parts are there and no total is claimed
    from pipeline.experiments import engine

    data = yaml.safe_load((scenarios_root() / "engine" / "jr100h_linear_control.yaml").read_text())
    data.update(operating_speeds=[11000], report={"findings": "none"}, outputs={"figures": False})
    result = engine.run_engine_experiment(engine.parse_engine_scenario(data))
    times = result.summary["wall_time_s"]
    assert {"band", "point_11000", "assemble"} <= set(times) and "total" not in times
