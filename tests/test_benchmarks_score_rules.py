"""``python -m benchmarks.score_rules``: every rule scored on a short run, the reliability of the
group confidence, bad arguments refused before any work."""

import json

import pytest

from benchmarks import score_rules
from groupdet.scoring import SCORE_RULES


def test_short_run_scores_every_rule_and_the_reliability(tmp_path, capsys):
    out = tmp_path / "r.json"
    assert score_rules.main(["--seeds", "900", "--duration", "4", "--json", str(out)]) == 0
    report = json.loads(out.read_text())
    assert len(report["sets"]) == 6 and len(report["map"]) == len(SCORE_RULES)
    rel = report["reliability"]
    assert rel["groups"] > 0
    for name in ("group_confidence", "mean_person_confidence"):
        assert 0 <= rel[name]["ece"] <= 1
        assert sum(b["groups"] for b in rel[name]["bins"]) == rel["groups"]
    assert "sets above product" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--seeds", "a"], "--seeds"),
        (["--duration", "0"], "--duration"),
        (["--model", "pretrained#score=box"], "#score="),
    ],
)
def test_bad_arguments_exit_2(argv, message, capsys):
    with pytest.raises(SystemExit) as ei:
        score_rules.main(argv)
    assert ei.value.code == 2 and message in capsys.readouterr().err
