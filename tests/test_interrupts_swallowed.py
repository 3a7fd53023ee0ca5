"""A Ctrl-C that library code swallows or rewords still stops the command (issue 13, found
again by issue 18's faster start: tests/test_interrupts.py's "while starting" case hit it
two times in ten).

Interrupted while pandas' C modules initialise, the import fails with ``ImportError:
PyCapsule_Import could not import module "pandas"``; inside an ``except ImportError`` around an
optional import, the interrupt vanishes and the run went on to exit 0. In-process here: the
signal is raised in this process, inside the command's signal context.
"""

from __future__ import annotations

import signal

import pytest

from pipeline import cli, interrupts
from pipeline.outputs.runfolder import atomic_folder


def _swallowed_sigint():
    try:
        signal.raise_signal(signal.SIGINT)
    except KeyboardInterrupt:
        pass  # what an `except ImportError` around an interrupted C-module import amounts to


def test_a_swallowed_interrupt_is_raised_again_at_the_next_checkpoint():
    with interrupts.signals_as_interrupts():
        interrupts.raise_if_interrupted()  # nothing pending: nothing happens
        _swallowed_sigint()
        assert interrupts.pending_interrupt().signal_name == "SIGINT"
        with pytest.raises(interrupts.Interrupted) as caught:
            interrupts.raise_if_interrupted()
        assert caught.value.exit_code == 130
    assert interrupts.pending_interrupt() is None  # the context's signals end with it


def test_an_output_folder_is_not_put_in_place_after_a_swallowed_interrupt(tmp_path):
    with interrupts.signals_as_interrupts():
        _swallowed_sigint()
        with pytest.raises(interrupts.Interrupted):
            with atomic_folder(tmp_path / "run", "run", "gust") as staging:
                (staging / "summary.json").write_text("{}")
    assert list(tmp_path.iterdir()) == []  # neither the folder nor its staging copy


def test_an_interrupt_reworded_by_a_library_exits_like_an_interrupt(monkeypatch, capsys):
    def command(args):
        _swallowed_sigint()
        raise ImportError('PyCapsule_Import could not import module "pandas"')

    monkeypatch.setattr(cli, "cmd_validate", command)
    assert cli.main(["validate", "any.yaml"]) == 130
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines == ["gustpipe: interrupted (SIGINT)"]


def test_the_same_error_without_a_signal_is_not_an_interrupt(monkeypatch):
    # control: an ImportError of its own is a bug to show, not an interrupt to hide
    def command(args):
        raise ImportError("a real import failure")

    monkeypatch.setattr(cli, "cmd_validate", command)
    with pytest.raises(ImportError, match="a real import failure"):
        cli.main(["validate", "any.yaml"])
