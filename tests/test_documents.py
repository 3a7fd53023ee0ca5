"""The bounded YAML reader every file kind goes through, and strict validation.

The limits are checked against independent truth: the expanded size of an alias graph is
compared with the size of the fully expanded document (built by brute force where it is small),
and the alias bomb's cost is measured in a real ``gustpipe validate`` process with
``os.wait4`` (that child's own peak memory and CPU time).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from pipeline.cli import main
from pipeline.documents import (
    MAX_DEPTH,
    MAX_FILE_BYTES,
    MAX_VALUES,
    DocumentError,
    document_kind,
    non_finite_problems,
    parse_yaml,
    read_yaml,
)
from pipeline.scenario import ScenarioError, parse_scenario

REPO = Path(__file__).resolve().parent.parent


def alias_bomb(levels: int = 9, fan_out: int = 9) -> str:
    """ "Billion laughs": each level lists the previous level ``fan_out`` times."""
    lines = ["name: bomb", f"l0: &l0 [{', '.join(['lol'] * fan_out)}]"]
    for level in range(1, levels + 1):
        lines.append(f"l{level}: &l{level} [{', '.join([f'*l{level - 1}'] * fan_out)}]")
    return "\n".join(lines) + "\n"


def _expanded_values(data) -> int:
    """Values of a constructed document, counted by walking every reference (brute force)."""
    if isinstance(data, dict):
        return 1 + sum(1 + _expanded_values(v) for v in data.values())
    if isinstance(data, list):
        return 1 + sum(_expanded_values(v) for v in data)
    return 1


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("gustpipe: error: ")
    return err[0]


# -- aliases -------------------------------------------------------------------------------------
def test_small_alias_graphs_are_counted_like_their_expansion():
    # 3 levels of 4: small enough to expand; the reader accepts it and builds the same data
    text = alias_bomb(levels=3, fan_out=4)
    data = parse_yaml(text)
    assert data["l3"] == [[[["lol"] * 4] * 4] * 4] * 4
    assert _expanded_values(data) < MAX_VALUES


@pytest.mark.parametrize("levels, fan_out", [(9, 9), (6, 10), (17, 2)])
def test_alias_bombs_are_refused_from_the_graph(levels, fan_out):
    # fan_out ** levels values once expanded, far over the cap; (17, 2) is deep and narrow
    assert fan_out**levels > MAX_VALUES
    with pytest.raises(DocumentError) as caught:
        parse_yaml(alias_bomb(levels, fan_out))
    assert "aliases expanded" in caught.value.problems[0]


def test_the_cap_sits_between_accepted_and_refused_expansions():
    # a list of n aliases to a list of k scalars: 1 + n + n*k values (+ the anchor's own)
    k = 99
    accepted_n = (MAX_VALUES // 2) // (k + 1)
    refused_n = MAX_VALUES // (k + 1) + 1
    for n, ok in ((accepted_n, True), (refused_n, False)):
        text = f"base: &b [{', '.join(['0'] * k)}]\nmany: [{', '.join(['*b'] * n)}]\n"
        if ok:
            assert _expanded_values(parse_yaml(text)) <= MAX_VALUES
        else:
            with pytest.raises(DocumentError):
                parse_yaml(text)


def test_recursive_alias_is_refused():
    with pytest.raises(DocumentError) as caught:
        parse_yaml("a: &a [1, *a]\n")
    assert "recursive alias" in caught.value.problems[0]


def test_merge_keys_work_and_may_be_overridden():
    data = parse_yaml("base: &b {x: 1, y: 2}\ncase:\n  <<: *b\n  y: 3\n")
    assert data["case"] == {"x": 1, "y": 3}


_MEASURED_VALIDATE = """
import json, resource, sys
from pipeline.cli import main
code = main(["validate", sys.argv[1]])
usage = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps({"code": code, "cpu_s": usage.ru_utime + usage.ru_stime,
                  "peak_mb": usage.ru_maxrss / 1024}))
"""


def test_alias_bomb_costs_little_in_a_real_process(tmp_path):
    """The bomb through ``gustpipe validate``: exit 2, one line, < 1 s CPU, < 100 MB peak.

    Measured with ``resource`` inside a fresh interpreter, started by a shell so that its peak
    memory does not inherit the test process's (Linux carries ``ru_maxrss`` over ``fork`` +
    ``exec``). The whole process counts, interpreter start and imports included. Before the
    reader existed the same file took 105 s and 3.2 GB.
    """
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text(alias_bomb(9, 9))
    out = subprocess.run(
        [
            "/bin/sh",
            "-c",
            '"$0" "$@"; exit $?',
            sys.executable,
            "-c",
            _MEASURED_VALIDATE,
            str(bomb),
        ],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        timeout=60,
    )
    measured = json.loads(out.stdout)
    err = out.stderr.strip().splitlines()
    assert measured["code"] == 2
    assert len(err) == 1 and "aliases expanded" in err[0], err
    assert measured["cpu_s"] < 1.0, measured
    assert measured["peak_mb"] < 100.0, measured


# -- size, depth, bytes ------------------------------------------------------------------------
def test_a_100_mb_file_is_refused_without_reading_it(tmp_path, capsys):
    big = tmp_path / "big.yaml"
    with open(big, "wb") as stream:
        stream.write(b"name: big\n")
        stream.truncate(100 * 1024 * 1024)  # sparse: costs no disk
    assert main(["validate", str(big)]) == 2
    assert "larger than 1 MiB" in _one_error_line(capsys)


def test_the_size_limit_is_exact(tmp_path):
    at_limit = tmp_path / "limit.yaml"
    at_limit.write_bytes(b"name: x\n" + b"#" * (MAX_FILE_BYTES - 9) + b"\n")
    assert at_limit.stat().st_size == MAX_FILE_BYTES
    assert read_yaml(at_limit) == {"name": "x"}
    at_limit.write_bytes(at_limit.read_bytes() + b"\n")
    with pytest.raises(DocumentError, match="larger than 1 MiB"):
        read_yaml(at_limit)


def test_nesting_deeper_than_the_limit_is_refused():
    assert parse_yaml("a: " + "[" * (MAX_DEPTH - 1) + "]" * (MAX_DEPTH - 1)) is not None
    with pytest.raises(DocumentError, match="nested deeper"):
        parse_yaml("a: " + "[" * 5000 + "]" * 5000)


@pytest.mark.parametrize(
    "content, expected",
    [
        (b"name: x\n\xff\xfe", "not UTF-8 text (byte 0xff at offset 8)"),
        (b"name: x\x00\n", "character #x0000 at offset 7 is not allowed"),
        (b"name: x\n---\nname: y\n", "found another document"),
        (b"when: 2024-01-01\nname: x\n", None),  # a date stays a string
        (b"name: !!binary aGVsbG8=\n", "could not determine a constructor"),
        (b"s: !!set {a, b}\n", "could not determine a constructor"),
        (b"name: !!python/object:os.system x\n", "could not determine a constructor"),
    ],
)
def test_bytes_and_tags(tmp_path, content, expected):
    path = tmp_path / "f.yaml"
    path.write_bytes(content)
    if expected is None:
        assert read_yaml(path)["when"] == "2024-01-01"
        return
    with pytest.raises(DocumentError) as caught:
        read_yaml(path)
    assert len(caught.value.problems) == 1
    assert caught.value.problems[0].startswith(str(path))
    assert expected in caught.value.problems[0]


# -- duplicate keys ------------------------------------------------------------------------------
def test_duplicate_key_names_the_key_and_both_lines(tmp_path, capsys):
    path = tmp_path / "dup.yaml"
    path.write_text("name: d\nflight:\n  tas_mps: 70\n  altitude_m: 580\n  tas_mps: 80\n")
    assert main(["validate", str(path)]) == 2
    line = _one_error_line(capsys)
    assert "flight.tas_mps: duplicate key at line 5 (first at line 3)" in line


def test_duplicate_keys_inside_lists_and_quoted():
    with pytest.raises(DocumentError, match=r"cases\[1\]\.seed: duplicate key at line 1"):
        parse_yaml("cases: [{seed: 1}, {seed: 2, 'seed': 3}]\n")


@settings(max_examples=40, derandomize=True, deadline=None)
@given(keys=st.lists(st.from_regex(r"[a-z][a-z_]{0,6}", fullmatch=True), min_size=1, max_size=6))
def test_duplicates_are_found_exactly_when_present(keys):
    text = "".join(f"{key}: {i}\n" for i, key in enumerate(keys))
    if len(set(keys)) == len(keys):
        assert parse_yaml(text) == {key: i for i, key in enumerate(keys)}
    else:
        with pytest.raises(DocumentError, match="duplicate key"):
            parse_yaml(text)


# -- strict types --------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "data, expected",
    [
        ({"name": "t", "duration_s": True}, "duration_s: must be a number, got true"),
        ({"name": "t", "duration_s": float("nan")}, "duration_s: must be a finite number"),
        ({"name": "t", "duration_s": float("inf")}, "duration_s: must be a finite number"),
        (
            {"name": "t", "analysis": {"slope_band_hz": [0.5, float("-inf")]}},
            "analysis.slope_band_hz[1]: must be a finite number",
        ),
        ({"name": "t", "seed": True}, "seed: must be a whole number, got true"),
        ({"name": "t", "seed": 3.0}, "seed: must be a whole number, got 3.0"),
        ({"name": "t", "flight": {"tas_mps": "75"}}, "flight.tas_mps: must be a number, got '75'"),
        ({"name": 12}, "name: must be a string, got 12"),
        ({"name": "t", "outputs": {"figures": 1}}, "outputs.figures: must be true or false"),
    ],
)
def test_strict_types(data, expected):
    with pytest.raises(ScenarioError) as caught:
        parse_scenario(data)
    assert any(expected in p for p in caught.value.problems), caught.value.problems


def test_nan_and_booleans_in_files_exit_2_with_one_line(tmp_path, capsys):
    for text, expected in (
        ("name: t\nduration_s: .nan\n", "duration_s: must be a finite number, got nan"),
        ("name: t\nduration_s: .inf\n", "duration_s: must be a finite number, got inf"),
        ("name: t\nduration_s: 1.0e+400\n", "duration_s: must be a finite number, got inf"),
        ("name: t\nduration_s: true\n", "duration_s: must be a number, got true"),
    ):
        path = tmp_path / "t.yaml"
        path.write_text(text)
        assert main(["validate", str(path)]) == 2
        assert expected in _one_error_line(capsys)


def test_numbers_still_mean_numbers():
    scenario = parse_scenario({"name": "t", "duration_s": 4, "analysis": {"slope_band_hz": [1, 8]}})
    assert scenario.duration_s == 4.0 and scenario.analysis.slope_band_hz == (1.0, 8.0)


def test_non_finite_problems_walks_everything():
    data = {"a": [1.0, {"b": float("nan")}], "c": float("-inf"), "d": "nan"}
    assert non_finite_problems(data) == [
        "a[1].b: must be a finite number, got nan",
        "c: must be a finite number, got -inf",
    ]


def test_a_record_too_short_for_its_lags_names_both_and_the_fix(capsys, tmp_path):
    # 0.05 s at 100 Hz is 5 samples; lags = 100 needs samples/2 - 2 >= 100: 204 samples, 2.04 s
    path = tmp_path / "short.yaml"
    path.write_text("name: short\nduration_s: 0.05\n")
    assert main(["validate", str(path)]) == 2
    line = _one_error_line(capsys)
    assert "duration_s:" in line and "analysis.spectral.lags = 100" in line
    assert "duration_s >= 2.04 s" in line
    assert "lags <= " not in line.split("Appendix")[0].split("set")[1]  # no lag count fits
    data = {"name": "t", "duration_s": 2.04}
    assert parse_scenario(data).duration_s == 2.04  # the shortest duration named works
    with pytest.raises(
        ScenarioError, match=r"duration_s >= 2.04 s, or analysis.spectral.lags <= 98"
    ):
        parse_scenario({"name": "t", "duration_s": 2.0})


# -- kinds -------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "data, kind",
    [
        ({"name": "x"}, "gust"),
        ({"experiment": "engine", "name": "x"}, "engine"),
        ({"experiment": "gust", "name": "x"}, "gust"),
        ({"name": "s", "base": {}}, "sweep"),
        ({"name": "s", "base_file": "a.yaml"}, "sweep"),
        ({"name": "s", "cases": []}, "sweep"),
        ({"experiment": "engine", "axes": {}}, "engine"),  # an explicit experiment wins
        ([1, 2], None),
    ],
)
def test_document_kind(data, kind):
    assert document_kind(data) == kind


def test_validate_knows_every_shipped_file_kind(capsys):
    files = sorted(str(p) for p in (REPO / "scenarios").rglob("*.yaml"))
    kinds = {document_kind(yaml.safe_load(Path(f).read_text())) for f in files}
    assert kinds == {"gust", "engine", "recorded", "sweep", "controls"}
    assert main(["validate", *files]) == 0
    assert capsys.readouterr().out.strip() == "ok"


def test_validate_checks_a_sweep_by_its_own_schema(tmp_path, capsys):
    sweep = tmp_path / "s.yaml"
    sweep.write_text(
        json.dumps({"name": "s", "base": {"name": "b"}, "axes": {"flight.tas_mps": [70, 200]}})
    )
    assert main(["validate", str(sweep)]) == 2
    line = _one_error_line(capsys)
    assert "axes.flight.tas_mps[1]: must be <= 150" in line


def test_run_refuses_a_sweep_file_and_names_the_command(tmp_path, capsys):
    sweep = REPO / "scenarios" / "sweeps" / "tr89_grid.yaml"
    assert main(["run", str(sweep), "--out", str(tmp_path / "x")]) == 2
    assert "is a sweep file, not a scenario; run it with gustpipe sweep FILE" in _one_error_line(
        capsys
    )
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize(
    "text, expected",
    [
        ("experiment: replay\nname: x\n", "got 'replay'"),
        ("experiment: sweep\nname: x\nbase: {name: b}\n", "got 'sweep'"),  # a shape, no experiment
        ("experiment: false\nname: x\n", "got false"),
        ("experiment: [engine]\nname: x\n", "got ['engine']"),
    ],
)
def test_an_unknown_experiment_lists_the_known_ones(tmp_path, capsys, text, expected):
    path = tmp_path / "e.yaml"
    path.write_text(text)
    assert main(["validate", str(path)]) == 2
    line = _one_error_line(capsys)
    assert f"experiment: must be one of 'gust', 'engine', 'recorded', {expected}" in line


@pytest.mark.parametrize("text, got", [("s\n", "str"), ("- 1\n- 2\n", "list"), ("3\n", "int")])
def test_a_document_that_is_not_a_mapping(tmp_path, capsys, text, got):
    path = tmp_path / "n.yaml"
    path.write_text(text)
    assert main(["validate", str(path)]) == 2
    assert f"(scenario): must be a mapping of keys to values, got {got}" in _one_error_line(capsys)


def test_study_on_a_folder_of_another_kind_says_so_in_one_line(capsys):
    for folder, kinds, hint in (
        ("engine", "engine", "gustpipe run FILE"),
        ("sweeps", "sweep", "gustpipe sweep FILE"),
    ):
        assert main(["study", str(REPO / "scenarios" / folder)]) == 2
        line = _one_error_line(capsys)
        assert f"holds {kinds} files, not gust scenarios" in line and hint in line


def test_version(capsys):
    from pipeline import __version__

    with pytest.raises(SystemExit) as caught:
        main(["--version"])
    assert caught.value.code == 0
    assert capsys.readouterr().out.strip() == f"gustpipe {__version__}"
    out = subprocess.run(
        [sys.executable, "-m", "pipeline.cli", "--version"],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    assert out.returncode == 0 and out.stdout.strip() == f"gustpipe {__version__}"
