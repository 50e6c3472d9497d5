"""Scenario checks (:mod:`simcrowd.robustness.checks`, ``simcrowd check``): the suite format's errors, every
shipped check on the shipped model and the baselines, broken groupers failing them, and the
command's exit codes."""

from __future__ import annotations

import math
import textwrap

import pytest

from groupdet.registry import load_grouper
from simcrowd.cli import main
from simcrowd.robustness.checks import (
    CheckNotFoundError,
    CheckSuiteError,
    load_suite,
    parse_suite,
    run_check,
)

SUITE = load_suite("default")
CHECKS = [c.name for c in SUITE.checks]
MODELS = (
    "pretrained",
    "baseline:giou",
    "baseline:proximity",
    "baseline:threshold",
    "baseline:coherent",
)

#: (check, model) pairs that fail today, with why (strict: the mark must go when one passes).
EXPECTED_FAILURES = {
    (
        "crossing-groups-stay-apart",
        "baseline:giou",
    ): "puts all six in one group in the 2 windows where they pass",
    (
        "standing-group-with-passers-by",
        "baseline:giou",
    ): "joins passers-by to the standing group while they pass behind it",
    (
        "standing-group-with-passers-by",
        "baseline:proximity",
    ): "joins passers-by within its distance threshold",
    ("leaver-relabelled", "baseline:giou"): "whole-track distance: the leaver stays joined 3.7 s",
    (
        "leaver-relabelled",
        "baseline:proximity",
    ): "whole-window distance: the leaver stays joined 3.7 s",
    ("leaver-relabelled", "baseline:threshold"): "whole-window distance and velocity: joined 2.7 s",
    ("leaver-relabelled", "baseline:coherent"): "coherent motion over the window: joined 2.7 s",
    (
        "leaver-relabelled",
        "pretrained",
    ): "1.7 s after leaving its affinity to one mate is still .58: joined 2.67 s, as threshold",
    (
        "group-split-by-occluder",
        "pretrained",
    ): "on the ground plane the visible members stand 1.1-1.6 m apart and are never joined",
    (
        "group-split-by-occluder",
        "baseline:giou",
    ): "noisy, fragmented tracks of the occluded members break the group (passes clean)",
    (
        "group-split-by-occluder",
        "baseline:proximity",
    ): "the visible members 1.6 m apart are beyond its threshold",
    (
        "group-split-by-occluder",
        "baseline:threshold",
    ): "noisy, fragmented tracks of the occluded members break the group (passes clean)",
    (
        "group-split-by-occluder",
        "baseline:coherent",
    ): "noisy, fragmented tracks of the occluded members break the group (passes clean)",
}


@pytest.fixture(scope="module")
def groupers():
    return {m: load_grouper(m) for m in MODELS} | {
        m: load_grouper(m) for m in ("toy_groupers:EveryoneAlone", "toy_groupers:EveryoneTogether")
    }


def _cases():
    for c in CHECKS:
        for m in MODELS:
            why = EXPECTED_FAILURES.get((c, m))
            yield pytest.param(
                c,
                m,
                marks=[pytest.mark.xfail(strict=True, reason=why)] if why else [],
                id=f"{c}-{m}",
            )


@pytest.mark.parametrize("check, model", list(_cases()))
def test_shipped_check(check, model, groupers):
    r = run_check(SUITE.select([check])[0], groupers[model])
    assert r.windows >= 5, r
    assert r.passed, r.message


BROKEN = {
    "toy_groupers:EveryoneAlone": {"pair-with-dropped-boxes", "group-split-by-occluder"},
    "toy_groupers:EveryoneTogether": {
        "crossing-groups-stay-apart",
        "standing-group-with-passers-by",
        "leaver-relabelled",
    },
}


@pytest.mark.parametrize("model", sorted(BROKEN))
def test_broken_groupers_fail_the_relevant_checks(model, groupers):
    failed = {c.name for c in SUITE.checks if not run_check(c, groupers[model]).passed}
    assert BROKEN[model] <= failed


def test_results_are_reproducible(groupers):
    check = SUITE.select(["leaver-relabelled"])[0]
    a = run_check(check, groupers["baseline:threshold"])
    from simcrowd.robustness import check_run as mod

    mod._CACHE.clear()
    b = run_check(check, groupers["baseline:threshold"])
    assert (a.value, a.message, a.windows) == (b.value, b.message, b.windows)
    assert math.isclose(a.value, 8 / 3)


# ----------------------------------------------------------------------------- the format
GOOD = """\
checks:
  - name: pair
    description: a pair
    scenario:
      name: tiny
      duration: 6
      world: {bounds: [0, 0, 20, 12]}
      sinks: {east_exit: [19, 2, 20, 10]}
      sources:
        - {name: pair, area: [1, 5, 3, 7], initial: 1, route: [east_exit], group_sizes: {2: 1}}
      sensor: {camera: {type: panorama, pose: [10, 1, 1.5708]}}
    duration: 6
    criterion: {kind: together, people: {source: pair}, min_share: 0.5}
"""


def _error(text: str) -> CheckSuiteError:
    with pytest.raises(CheckSuiteError) as info:
        parse_suite(textwrap.dedent(text), "suite.yaml")
    return info.value


def test_good_suite_parses_and_runs():
    suite = parse_suite(GOOD, "suite.yaml")
    (c,) = suite.checks
    assert (c.name, c.duration, c.seed, c.noise, c.boxes, c.line) == (
        "pair",
        6.0,
        0,
        "clean",
        "gt",
        2,
    )
    r = run_check(c, load_grouper("baseline:threshold"))
    assert r.passed and r.windows >= 3


@pytest.mark.parametrize(
    "old, new, where, message",
    [
        (
            "    duration: 6\n    criterion",
            "    duraton: 6\n    criterion",
            "suite.yaml:12: checks[0].duraton",
            "did you mean 'duration'",
        ),
        (
            "      duration: 6\n",
            "      duration: -6\n",
            "suite.yaml:6: checks[0].scenario.duration",
            "expected a number > 0",
        ),
        (
            "route: [east_exit]",
            "route: [east_exti]",
            "suite.yaml:10: checks[0].scenario.sources[0].route[0]",
            "did you mean 'east_exit'",
        ),
        (
            "kind: together",
            "kind: togther",
            "suite.yaml:13: checks[0].criterion.kind",
            "did you mean 'together'",
        ),
        (
            "people: {source: pair}",
            "people: {source: pairs}",
            "suite.yaml:13: checks[0].criterion.people",
            "no source named 'pairs'; did you mean 'pair'",
        ),
        (
            "people: {source: pair}",
            "people: grouped_people",
            "suite.yaml:13: checks[0].criterion.people",
            "unknown people 'grouped_people'; did you mean 'grouped'",
        ),
        (
            "min_share: 0.5",
            "min_share: 1.5",
            "suite.yaml:13: checks[0].criterion.min_share",
            "expected a number <= 1",
        ),
        (
            "min_share: 0.5",
            "max_delay: 2",
            "suite.yaml:13: checks[0].criterion.max_delay",
            "unknown key 'max_delay'",
        ),
        (
            "    duration: 6\n    criterion",
            "    noise: jrdb\n    criterion",
            "suite.yaml:12: checks[0].noise",
            "did you mean 'jrdb-like'",
        ),
    ],
)
def test_suite_errors_name_line_and_key(old, new, where, message):
    assert old in GOOD
    err = _error(GOOD.replace(old, new, 1))
    assert str(err).startswith(where), str(err)
    assert message in str(err)


def test_duplicate_names_and_shipped_scenario_overrides(tmp_path):
    twice = GOOD + GOOD.split("checks:\n", 1)[1]
    assert str(_error(twice)).startswith(
        "suite.yaml:14: checks[1].name: duplicate check name 'pair'"
    )
    text = textwrap.dedent("""\
        checks:
          - name: plaza-standing
            scenario: plaza
            overrides:
              duration: 5
              sources: []
            criterion: {kind: together, people: grouped, min_share: 0.5}
        """)
    (c,) = parse_suite(text, "suite.yaml").checks
    assert c.scenario.sources == () and c.duration == 5.0 and c.scenario.formations
    bad = text.replace("sources: []", "sources: [{name: x}]")
    assert str(_error(bad)).startswith(
        "suite.yaml:6: checks[0].overrides.sources[0].area: required key missing"
    )
    assert "did you mean 'duration'" in str(_error(text.replace("duration: 5", "duratoin: 5")))
    with pytest.raises(CheckNotFoundError, match="did you mean 'default'"):
        load_suite("defualt")


# ----------------------------------------------------------------------------- the command
def test_check_command_exit_codes(tmp_path, capsys):
    assert (
        main(
            [
                "check",
                "default",
                "--check",
                "crossing-groups-stay-apart",
                "--model",
                "baseline:threshold",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert (
        "crossing-groups-stay-apart  baseline:threshold  1.000" in out
        and "PASS" in out
        and "1 of 1 passed" in out
    )
    assert (
        main(
            [
                "check",
                "default",
                "--check",
                "crossing-groups-stay-apart",
                "--check",
                "leaver-relabelled",
                "--model",
                "baseline:threshold",
                "--model",
                "toy_groupers:EveryoneTogether",
            ]
        )
        == 1
    )
    out = capsys.readouterr().out
    assert (
        "leaver-relabelled           toy_groupers:EveryoneTogether  never" in out
        and "FAIL" in out
        and "1 of 4 passed" in out
    )
    bad = tmp_path / "bad.yaml"
    bad.write_text(GOOD.replace("kind: together", "kind: togther"))
    for argv, message in [
        (["check", "nope-suite"], "no such file or shipped check suite"),
        (["check", str(bad)], f"{bad}:13: checks[0].criterion.kind"),
        (["check", "default", "--check", "leaver-relabeled"], "did you mean 'leaver-relabelled'"),
        (["check", "default", "--model", "baseline:gio"], "--model baseline:gio: unknown baseline"),
        (["check", "default", "--model", "toy_groupers:Nope"], "has no class 'Nope'"),
        (
            ["check", "default", "--model", "baseline:giou", "--model", "baseline:giou"],
            "given twice",
        ),
    ]:
        assert main(argv) == 2, argv
        assert message in capsys.readouterr().err, argv


def test_check_command_runs_the_suite_through_run_suite(monkeypatch, capsys):
    """The command has no loop of its own: its table is what run_suite returns."""
    import simcrowd.robustness.checks as checks

    calls = []
    real = checks.run_suite

    def spy(suite, groupers):
        calls.append(([c.name for c in suite], list(groupers)))
        return real(suite, groupers)

    monkeypatch.setattr(checks, "run_suite", spy)
    argv = ["check", "default", "--check", "crossing-groups-stay-apart"]
    assert main([*argv, "--model", "baseline:threshold"]) == 0
    assert calls == [(["crossing-groups-stay-apart"], ["baseline:threshold"])]
    assert "1 of 1 passed" in capsys.readouterr().out


def test_demo_reports_a_bad_user_class_instead_of_skipping_it(tmp_path, capsys):
    out = tmp_path / "demo.gif"
    assert main(["demo", "--model", "toy_groupers:Nope", "--out", str(out), "--no-progress"]) == 2
    assert (
        "--model: model spec 'toy_groupers:Nope': module 'toy_groupers' has no class 'Nope'"
        in capsys.readouterr().err
    )
    assert not out.exists()
