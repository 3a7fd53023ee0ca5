"""What the package ships (pipeline.data): the aircraft and scenarios through importlib.resources,
``gustpipe scenarios`` and its copy, user aircraft folders (``aircraft_path``), and one-line
errors for a missing model, engine or propeller file."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from pipeline import cli, data
from pipeline.experiments.engine import load_engine_scenario, parse_engine_scenario
from pipeline.experiments.recorded import load_recorded_scenario
from pipeline.experiments.study import load_controls, load_study_folder
from pipeline.scenario import ScenarioError, load_scenario, parse_scenario
from pipeline.sweep import load_sweep, plan_sweep

REPO = Path(__file__).resolve().parent.parent
QUEEN_AIR = "queenair_b65"


def test_the_repository_folders_are_the_single_source():
    # pipeline/data/{aircraft,scenarios} are links to the top-level folders, never copies
    for name, finder in (("aircraft", data.aircraft_root), ("scenarios", data.scenarios_root)):
        link = REPO / "pipeline" / "data" / name
        assert link.is_symlink(), f"{link} must be a link to ../../{name}"
        assert finder() == (REPO / name).resolve()
    assert (data.aircraft_root() / QUEEN_AIR / f"{QUEEN_AIR}.xml").is_file()
    assert data.default_scenario() == (REPO / "scenarios" / "tr89" / "580m_a.yaml").resolve()


def test_every_shipped_scenario_is_listed_once_and_valid():
    shipped = data.shipped_scenarios()
    on_disk = sorted(p.relative_to(REPO / "scenarios").as_posix()
                     for p in (REPO / "scenarios").rglob("*.yaml"))  # fmt: skip
    assert [s.file for s in shipped] == on_disk
    assert len({s.name for s in shipped}) == len(shipped), "copy NAME must be unambiguous"
    kinds = {s.file: s.kind for s in shipped}
    assert kinds["tr89/580m_a.yaml"] == "gust"
    assert kinds["engine/t38_turbine.yaml"] == "engine"
    assert kinds["sweeps/coverage.yaml"] == "sweep"
    assert kinds["tr89_controls/controls.yaml"] == "controls"
    for item in shipped:
        assert 10 < len(item.description) <= 200 and "\n" not in item.description, item
        if item.kind == "gust":
            assert load_scenario(item.path).name == item.name
        elif item.kind == "engine":
            assert load_engine_scenario(item.path).name == item.name
        elif item.kind == "recorded":
            assert load_recorded_scenario(item.path).name == item.name  # data file checked too
        elif item.kind == "controls":
            assert load_controls(item.path).controls  # checked against its study's cases
        else:
            assert load_sweep(item.path).spec.name == item.name


def test_description_is_the_first_sentence_of_the_leading_comment():
    text = "# One sentence, which goes on\n# to a second line. Not this.\n#\n# Nor this.\nname: x\n"
    assert data._first_sentence(text) == "One sentence, which goes on to a second line."
    assert data._first_sentence("name: x\n") == ""


def test_scenarios_lists_kind_name_file_description(capsys):
    assert cli.main(["scenarios"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["kind", "name", "file", "description"]
    row = next(line for line in lines if " tr89-580m-a " in line)
    assert row.split()[:3] == ["gust", "tr89-580m-a", "tr89/580m_a.yaml"]
    assert row.endswith("(the default of gustpipe run)")
    assert len(lines) == 1 + len(data.shipped_scenarios())


def test_a_reader_that_goes_away_gets_no_traceback():
    # `gustpipe scenarios | head -1`: the reader closes the pipe before the listing is written
    read_end, write_end = os.pipe()
    os.close(read_end)
    finished = subprocess.run(
        [sys.executable, "-m", "pipeline.cli", "scenarios"],
        stdout=write_end,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        timeout=120,
    )
    os.close(write_end)
    assert finished.stderr == ""
    assert finished.returncode == 141


def test_copy_one_scenario_by_name_or_file(tmp_path, capsys):
    target = tmp_path / "new" / "folder"  # created
    assert cli.main(["scenarios", "copy", "tr89-580m-a", str(target)]) == 0
    assert cli.main(["scenarios", "copy", "engine/t38_turbine", str(target)]) == 0
    assert sorted(p.name for p in target.iterdir()) == ["580m_a.yaml", "t38_turbine.yaml"]
    assert (target / "580m_a.yaml").read_bytes() == data.default_scenario().read_bytes()
    assert load_scenario(target / "580m_a.yaml").name == "tr89-580m-a"  # runnable where it lands
    assert str(target / "580m_a.yaml") in capsys.readouterr().out


def test_copy_a_folder_or_all_keeps_the_paths(tmp_path):
    assert cli.main(["scenarios", "copy", "tr89", str(tmp_path / "a")]) == 0
    assert len(list((tmp_path / "a" / "tr89").glob("*.yaml"))) == 8
    assert load_study_folder(tmp_path / "a" / "tr89")  # gustpipe study DIR/tr89 runs it
    assert cli.main(["scenarios", "copy", "--all", str(tmp_path / "b")]) == 0
    copied = sorted(p.relative_to(tmp_path / "b").as_posix() for p in (tmp_path / "b").rglob("*"))
    expected = sorted(p.relative_to(REPO / "scenarios").as_posix()
                      for p in (REPO / "scenarios").rglob("*"))  # fmt: skip
    assert copied == expected


def test_copy_never_overwrites_and_writes_nothing_when_it_refuses(tmp_path, capsys):
    mine = tmp_path / "tr89" / "300m_b.yaml"
    mine.parent.mkdir()
    mine.write_text("my edits\n")
    assert cli.main(["scenarios", "copy", "--all", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"gustpipe: error: {mine}: exists; nothing copied (no file is overwritten)"]
    assert mine.read_text() == "my edits\n"
    assert sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*")) == [
        "tr89", "tr89/300m_b.yaml"]  # fmt: skip


def test_copy_refuses_a_file_in_the_way_and_bad_arguments(tmp_path, capsys):
    (tmp_path / "tr89").write_text("a file, not a folder\n")
    assert cli.main(["scenarios", "copy", "tr89", str(tmp_path)]) == 2
    assert "tr89: exists and is not a folder; nothing copied" in capsys.readouterr().err
    assert cli.main(["scenarios", "copy", "no-such-scenario", str(tmp_path / "x")]) == 2
    assert "no shipped scenario or folder 'no-such-scenario'" in capsys.readouterr().err
    assert cli.main(["scenarios", "copy", str(tmp_path / "x")]) == 2
    assert cli.main(["scenarios", "copy", "--all", "tr89", str(tmp_path / "x")]) == 2
    assert not (tmp_path / "x").exists()


def test_copy_removes_what_it_wrote_when_a_write_fails(tmp_path, monkeypatch):
    calls = []
    real_read = Path.read_bytes

    def failing_read(self):
        calls.append(self)
        if len(calls) == 3:
            raise OSError(28, "No space left on device")
        return real_read(self)

    monkeypatch.setattr(Path, "read_bytes", failing_read)
    with pytest.raises(OSError):
        data.copy_shipped("tr89", tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_default_scenario_comes_from_the_package_not_the_working_directory(tmp_path, monkeypatch):
    decoy = tmp_path / "scenarios" / "tr89" / "580m_a.yaml"
    decoy.parent.mkdir(parents=True)
    decoy.write_text("name: [broken\n")
    monkeypatch.chdir(tmp_path)
    assert cli._default_scenario() == data.default_scenario()


# ---- aircraft_path ----------------------------------------------------------------------------
@pytest.fixture()
def user_models(tmp_path) -> Path:
    """A folder of models holding a renamed copy of the Queen Air (``qa_user``)."""
    folder = tmp_path / "models" / "qa_user"
    shutil.copytree(
        data.aircraft_root() / QUEEN_AIR, folder, ignore=shutil.ignore_patterns("tools")
    )
    (folder / f"{QUEEN_AIR}.xml").rename(folder / "qa_user.xml")
    return tmp_path / "models"


def _scenario_file(folder: Path, **keys) -> Path:
    path = folder / "case.yaml"
    path.write_text(yaml.safe_dump({"name": "user-model", **keys}))
    return path


def test_aircraft_path_is_relative_to_the_scenario_file(user_models, tmp_path, monkeypatch):
    cases = tmp_path / "cases"
    cases.mkdir()
    path = _scenario_file(cases, aircraft="qa_user", aircraft_path="../models")
    monkeypatch.chdir(tmp_path)  # not the scenario's folder
    scenario = load_scenario(path)
    assert Path(scenario.aircraft_path) == user_models and scenario.aircraft_root() == user_models
    # the written-back scenario holds the absolute folder, so it is valid anywhere
    assert parse_scenario(yaml.safe_load(scenario.to_yaml())) == scenario
    with pytest.raises(ScenarioError, match="aircraft: unknown aircraft 'qa_user'"):
        parse_scenario({"name": "x", "aircraft": "qa_user"})  # not one of the project's
    loaded = load_study_folder(cases)
    assert loaded[0][1]["aircraft_path"] == str(user_models)
    sweep = {"name": "s", "base": {"name": "b", "aircraft": "qa_user",
                                   "aircraft_path": "models"}, "axes": {"seed": [1, 2]}}  # fmt: skip
    plan = plan_sweep(sweep, base_dir=tmp_path)
    assert {c.scenario.aircraft_path for c in plan.cases} == {str(user_models)}


def test_a_run_flies_the_user_model(user_models, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    path = _scenario_file(
        tmp_path, aircraft="qa_user", aircraft_path="models", duration_s=2.0, settle_s=0.5,
        analysis={"spectral": {"lags": 40}, "error_budget": {"enabled": False}},
        outputs={"figures": False, "recording": False},
    )  # fmt: skip
    assert cli.main(["run", str(path)]) == 0
    run = tmp_path / "runs" / "user-model"
    assert yaml.safe_load((run / "scenario.yaml").read_text())["aircraft"] == "qa_user"


@pytest.mark.parametrize(
    ("remove", "message"),
    [
        ("qa_user/Engines/eng_IGSO480.xml", "aircraft: engine file 'eng_IGSO480.xml' of model"),
        ("qa_user/Engines/prop_queenair_93in3v.xml",
         "aircraft: thruster (propeller) file 'prop_queenair_93in3v.xml' of model"),
        ("qa_user/qa_user.xml", "aircraft: unknown aircraft 'qa_user' (allowed: no model in"),
    ],
)  # fmt: skip
def test_a_missing_model_file_is_one_line_and_exit_2(user_models, tmp_path, capsys, remove,
                                                     message):  # fmt: skip
    (user_models / remove).unlink()
    for kind in ({}, {"experiment": "engine"}):
        path = _scenario_file(tmp_path, aircraft="qa_user", aircraft_path="models", **kind)
        for command in (
            ["run", str(path), "--out", str(tmp_path / "out")],
            ["validate", str(path)],
        ):
            assert cli.main(command) == 2
            err = capsys.readouterr().err.strip().splitlines()
            assert len(err) == 1 and f"{path}: {message}" in err[0], err
            looked = user_models / "qa_user" / ("Engines" if "Engines" in remove else "qa_user.xml")
            assert str(looked) in err[0]  # where it was looked for
    assert not (tmp_path / "out").exists() and not (tmp_path / "runs").exists()


def test_aircraft_path_errors_name_the_field(tmp_path):
    with pytest.raises(ScenarioError) as info:
        parse_scenario({"name": "x", "aircraft_path": "nowhere"}, base_dir=tmp_path)
    assert info.value.problems == [f"aircraft_path: {tmp_path / 'nowhere'}: no such folder"]
    with pytest.raises(ScenarioError) as info:
        parse_engine_scenario({"experiment": "engine", "name": "e", "aircraft": "nope"})
    assert "or a model shipped with JSBSim, e.g. T38" in info.value.problems[0]


def test_engine_scenarios_take_aircraft_path(user_models, tmp_path):
    scenario = parse_engine_scenario(
        {"experiment": "engine", "name": "e", "aircraft": "qa_user", "aircraft_path": "models",
         "mode": "free_flight"}, base_dir=tmp_path)  # fmt: skip
    assert scenario.aircraft_root() == user_models
    t38 = parse_engine_scenario(
        {"experiment": "engine", "name": "t", "aircraft": "T38", "aircraft_path": "models"},
        base_dir=tmp_path,
    )  # a JSBSim model is still found after the user's folder
    assert t38.aircraft == "T38"
