"""benchmarks.sim_stream: arguments checked before any work; a tiny run prints the table and
writes its figures."""

import json

from benchmarks import sim_stream


def test_bad_arguments_exit_2_before_any_work(tmp_path, capsys):
    assert sim_stream.main(["--windows", "0"]) == 2
    assert "--windows: expected a positive int, got 0" in capsys.readouterr().err
    assert sim_stream.main(["--spec-options", "view=top"]) == 2
    assert "view: expected one of world, camera, both" in capsys.readouterr().err
    assert sim_stream.main(["--json", str(tmp_path / "no" / "such" / "out.json")]) == 2


def test_a_tiny_run_prints_the_table_and_writes_json(tmp_path, capsys, monkeypatch):
    for var in sim_stream.THREAD_VARIABLES:  # main sets them: restored after the test
        monkeypatch.setenv(var, "1")
    out = tmp_path / "bench.json"
    assert sim_stream.main(["--windows", "4", "--file-duration", "8", "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "sim: on the fly, 2 workers" in printed and "windows files, read" in printed
    figures = json.loads(out.read_text())
    assert figures["one_worker"]["windows"] == figures["two_workers"]["windows"] == 4
    assert figures["files"]["windows"] == 4
