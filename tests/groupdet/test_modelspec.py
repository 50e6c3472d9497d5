"""The one parser of model specs (groupdet.modelspec, re-exported by groupdet.registry): every
form split into its kind, target, parameters, options and members; the options read; and no
other module of groupdet or simcrowd splitting spec text itself."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from groupdet.errors import SpecError
from groupdet.registry import (
    PRETRAINED,
    PRETRAINED_SPACING_M,
    InferenceOptions,
    parse_checkpoint_spec,
    parse_model_spec,
    pretrained_path,
)

ROOT = Path(__file__).resolve().parents[2]


def test_every_form_is_split_into_its_parts(tmp_path):
    ckpt = tmp_path / "a.pt"
    ckpt.write_bytes(b"")
    cases = {
        "baseline:giou": ("baseline", "giou", {}, (), ()),
        " baseline:proximity?threshold=1.5&x=2 ": (
            "baseline",
            "proximity",
            {"threshold": "1.5", "x": "2"},
            (),
            (),
        ),
        "pretrained": ("pretrained", "pretrained", {}, (), ()),
        "pretrained#symmetry=none": ("pretrained", "pretrained", {}, ("symmetry=none",), ()),
        f"{ckpt}#linkage@0.6#symmetry=ground": (
            "checkpoint",
            str(ckpt),
            {},
            ("linkage@0.6", "symmetry=ground"),
            (),
        ),
        "ensemble:a.pt, b.pt#count": ("ensemble", "", {}, ("count",), ("a.pt", "b.pt")),
        "blend:pretrained#count; baseline:giou": (
            "blend",
            "",
            {},
            (),
            ("pretrained#count", "baseline:giou"),
        ),
        "mylab.groups:Radius?r=1.2": ("user", "mylab.groups:Radius", {"r": "1.2"}, (), ()),
        "missing.pt#count": ("checkpoint", "missing.pt", {}, ("count",), ()),
    }
    for text, (kind, target, params, options, members) in cases.items():
        p = parse_model_spec(text)
        assert (p.text, p.kind, p.target, dict(p.params), p.options, p.members) == (
            text.strip(),
            kind,
            target,
            params,
            options,
            members,
        ), text
        assert p.learned == (kind in ("pretrained", "checkpoint", "ensemble"))


def test_a_file_wins_over_the_user_class_form(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert parse_model_spec("mod:Cls").kind == "user"
    Path("mod:Cls").write_bytes(b"")
    assert parse_model_spec("mod:Cls").kind == "checkpoint"


def test_options_are_read_once_for_every_learned_spec():
    assert parse_model_spec("pretrained#linkage@0.6#symmetry=none").inference() == (
        InferenceOptions("linkage", "none", 0.6)
    )
    assert parse_model_spec("ensemble:a.pt,b.pt#eigengap").inference() == InferenceOptions(
        "eigengap"
    )
    assert parse_checkpoint_spec("x.pt").inference() == InferenceOptions()
    for bad, message in (
        ("pretrained#fast", "after '#': k mode: expected one of 'count'"),
        ("pretrained#count#eigengap", "given twice ('count' and 'eigengap')"),
        ("pretrained#linkage@1.5", "CUT a number in (0, 1)"),
        ("pretrained#symmetry=odd", "symmetry"),
        ("pretrained#colour=red", "expected a k mode"),
    ):
        with pytest.raises(SpecError, match=re.escape(message)):
            parse_model_spec(bad).inference()


def test_bad_parameters_are_refused_as_text():
    for bad in ("baseline:giou?x", "baseline:giou?x=1&x=2", "mod:Cls?=3"):
        with pytest.raises(SpecError, match=re.escape(f"model spec {bad!r}: parameter")):
            parse_model_spec(bad)


def test_the_shipped_model_constants():
    assert PRETRAINED == "pretrained"
    assert pretrained_path() == parse_model_spec("pretrained#count").checkpoint_path()
    assert pretrained_path().name == "pretrained.pt" and pretrained_path().is_file()
    assert PRETRAINED_SPACING_M == 0.792
    from groupdet.checkpoint import load_checkpoint

    recorded = load_checkpoint(pretrained_path()).provenance["spacing_m"]
    assert abs(recorded - PRETRAINED_SPACING_M) < 1e-3
    with pytest.raises(SpecError, match="names no one checkpoint"):
        parse_model_spec("ensemble:a.pt,b.pt").checkpoint_path()


#: Text that splits or recognises a model spec by hand.
_HAND_PARSING = re.compile(
    r"""split\("[#?]"\)|partition\("[#?]"\)|startswith\(\(?"(baseline|ensemble|blend):"|"""
    r"""startswith\(\(?(BASELINE|ENSEMBLE|BLEND)_PREFIX|(?<!kind) == "pretrained"|PRETRAINED_SPACING = """
)


def test_no_module_but_the_parser_reads_spec_text_by_hand():
    """Every command and simcrowd's check, stress and nav code go through parse_model_spec.
    (groupdet/commands/train.py, being reworked around recipes, is left out.)"""
    # stream_spec.py parses the sim: data spec (NAMES?KEY=VALUE&...), nav/evaluate.py a
    # navigation policy spec (NAME?KEY=VALUE&...): neither is a model spec
    allowed = {
        ROOT / "groupdet" / "modelspec.py",
        ROOT / "simcrowd" / "datasets" / "stream_spec.py",
        ROOT / "simcrowd" / "nav" / "evaluate.py",
    }
    found = []
    for package in ("groupdet", "simcrowd"):
        for path in sorted((ROOT / package).rglob("*.py")):
            if path in allowed:
                continue
            for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
                if _HAND_PARSING.search(line):
                    found.append(f"{path.relative_to(ROOT)}:{i}: {line.strip()}")
    assert found == []
