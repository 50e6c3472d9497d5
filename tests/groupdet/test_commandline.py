"""groupdet.commandline.dispatch: a Ctrl-C while a command's modules load is one line and
exit code 130, as it is while the command runs."""

from __future__ import annotations

import pytest

from groupdet.commandline import dispatch


def _never(exc: BaseException) -> int | None:
    return None


def _dispatch(commands, argv):
    try:
        return dispatch("prog", "test", "0", commands, argv, _never)
    except KeyboardInterrupt:
        pytest.fail("the interrupt escaped dispatch")


def test_ctrl_c_while_a_command_loads_is_one_line_and_130(tmp_path, monkeypatch, capsys):
    (tmp_path / "slow_to_load.py").write_text("raise KeyboardInterrupt\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    commands = {"go": ("slow_to_load", "a command whose import is interrupted")}
    assert _dispatch(commands, ["go"]) == 130
    err = capsys.readouterr().err
    assert err.strip().splitlines() == ["prog: interrupted"]


def test_ctrl_c_while_a_command_runs_is_one_line_and_130(tmp_path, monkeypatch, capsys):
    (tmp_path / "interrupted_run.py").write_text(
        "def add_arguments(parser):\n    pass\n\n\ndef run(args):\n    raise KeyboardInterrupt\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    commands = {"go": ("interrupted_run", "a command interrupted while it runs")}
    assert _dispatch(commands, ["go"]) == 130
    assert capsys.readouterr().err.strip().splitlines() == ["prog go: interrupted"]
