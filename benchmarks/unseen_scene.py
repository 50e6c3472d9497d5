"""Score the shipped detector and every baseline, once, on labelled ETH/UCY-format scenes the
project has never seen: the test that the leave-one-scene-out benchmark cannot give any more,
since its three UCY scenes have each been a test scene of every experiment.

    python -m benchmarks.unseen_scene biwi:PATH/seq_eth biwi:PATH/seq_hotel --json out.json

Each SCENE is a ``biwi:SCENE_DIR`` spec in world mode (an ETH/UCY scene folder with
``obsmat.txt`` and ``groups.txt``, positions in meters; ``groupdet/data/ucy/README.md``).
Nothing is tuned or chosen on it: the models are fixed before it is read (:data:`MODELS`):

- ``pretrained``: the shipped checkpoint, read with the ground-plane symmetry as it reads
  every metric scene; ``pretrained#symmetry=none``: the same weights as trained;
- ``blend:pretrained;baseline:proximity``: its affinities averaged with the proximity
  baseline's (``groupdet.blend``);
- every baseline of ``groupdet.baselines`` with its defaults, tuned on the three UCY scenes
  (``benchmarks/tune_baselines.py``).

The shipped model trained on the three bundled UCY scenes, so they (or copies of them) are
refused: ``groupdet eval`` prints their in-sample scores. Printed and written: group match F1
at T = 2/3 on the windows with a labelled group (first) and on all windows, the window
counts, and the check "the learned detector (``pretrained``) beats every baseline on every
scene". Arguments and the output path are checked before any work (exit 2); ``--json`` is
written atomically.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from groupdet.baselines import BASELINES
from groupdet.datasets.biwi import UCY_SCENES, ucy_scene_dir
from groupdet.datasets.spec import SpecError, load_samples, parse_data_spec
from groupdet.evaluate import evaluate
from groupdet.fileio import atomic_write_text
from groupdet.loso import beats_every_baseline, fmt
from groupdet.registry import load_grouper

#: The models scored, fixed before any scene is read; the first is the learned detector the
#: check reads, the ``baseline:`` ones are its rivals.
DETECTOR = "pretrained"
MODELS: tuple[str, ...] = (
    DETECTOR,
    "pretrained#symmetry=none",
    "blend:pretrained;baseline:proximity",
    *(f"baseline:{b}" for b in BASELINES),
)


def _fail(msg: str) -> None:
    print(f"unseen_scene.py: error: {msg}", file=sys.stderr)
    raise SystemExit(2)


def check_scene(text: str) -> str:
    """A SCENE argument, checked: a ``biwi:`` spec in world mode, an existing folder with
    ``obsmat.txt``, not one of the bundled UCY scenes nor a copy of one.

    Raises:
        ValueError: naming the argument and what was expected.
    """
    try:
        spec = parse_data_spec(text)
    except SpecError as exc:
        raise ValueError(str(exc)) from exc
    if spec.kind == "ucy":
        raise ValueError(
            f"{text!r}: the shipped model trained on the bundled UCY scenes; "
            f"`groupdet eval --data {text} --model pretrained` prints its in-sample scores"
        )
    if spec.kind != "biwi" or spec.mode != "world":
        raise ValueError(
            f"{text!r}: expected biwi:SCENE_DIR (an ETH/UCY scene folder, world mode: meters)"
        )
    obsmat = spec.path / "obsmat.txt"
    if not obsmat.is_file():
        raise ValueError(f"{text!r}: {obsmat} does not exist")
    if not (spec.path / "groups.txt").is_file():
        raise ValueError(
            f"{text!r}: {spec.path / 'groups.txt'} does not exist: the scene needs group labels"
        )
    digest = hashlib.sha256(obsmat.read_bytes()).hexdigest()
    for scene in UCY_SCENES:
        bundled = ucy_scene_dir(scene)
        if (
            spec.path.resolve() == bundled.resolve()
            or digest == hashlib.sha256((bundled / "obsmat.txt").read_bytes()).hexdigest()
        ):
            raise ValueError(
                f"{text!r}: is (a copy of) the bundled UCY scene {scene}, one the shipped model trained on"
            )
    return text


def _f1(report: dict[str, Any]) -> float | None:
    v = report["group_match"]["2/3"]["f1"]
    return None if v is None or v != v else float(v)


def score(
    scenes: Sequence[str], models: Sequence[str] = MODELS, progress: bool = True
) -> dict[str, Any]:
    """``{"scenes": {scene: {model: {"with_groups": {"f1_23", "windows"}, "all": {...}}}}, "check": {...}}``."""
    out: dict[str, Any] = {}
    groupers = {m: load_grouper(m) for m in models}
    for scene in scenes:
        samples = load_samples(scene, progress=progress)
        out[scene] = {}
        for m in models:
            d = evaluate(samples, groupers[m], progress=progress, data=scene, model=m).as_dict()
            out[scene][m] = {
                "with_groups": {
                    "f1_23": _f1(d["with_groups"]),
                    "windows": d["with_groups"]["windows"],
                },
                "all": {"f1_23": _f1(d), "windows": d["windows"]},
            }
    return {"scenes": out, "check": check(out, models)}


def check(table: dict[str, dict[str, Any]], models: Sequence[str] = MODELS) -> dict[str, Any]:
    """The learned detector beats every baseline (strictly) on every scene, windows with a
    labelled group (``sim_to_real.beats_every_baseline``, the benchmark's check 1); ``passed``
    None where a scene has no such window."""
    means = {
        m: {
            scene: row[m]["with_groups"]["f1_23"]
            for scene, row in table.items()
            if row[m]["with_groups"]["f1_23"] is not None
        }
        for m in models
    }
    rivals = [m for m in models if m.startswith("baseline:")]
    return beats_every_baseline(means, rivals, DETECTOR, list(table))


def markdown(result: dict[str, Any], models: Sequence[str] = MODELS) -> str:
    scenes = list(result["scenes"])
    lines = [
        "| model | " + " | ".join(f"{s} (labelled groups / all)" for s in scenes) + " |",
        "|---|" + "---|" * len(scenes),
    ]
    for m in models:
        cells = [
            f"{fmt(result['scenes'][s][m]['with_groups']['f1_23'])} / {fmt(result['scenes'][s][m]['all']['f1_23'])}"
            for s in scenes
        ]
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    windows = [
        f"{s}: {result['scenes'][s][DETECTOR]['with_groups']['windows']} windows with a labelled group of "
        f"{result['scenes'][s][DETECTOR]['all']['windows']}"
        for s in scenes
    ]
    c = result["check"]
    word = {True: "PASS", False: "FAIL", None: "SKIP"}[c["passed"]]
    return "\n".join(lines + ["", "; ".join(windows), "", f"{word}  {c['name']}: {c['detail']}"])


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "scenes",
        nargs="+",
        metavar="SCENE",
        help="biwi:SCENE_DIR of a labelled scene never trained on",
    )
    ap.add_argument("--json", metavar="OUT", help="write the figures as JSON")
    ap.add_argument("--no-progress", action="store_true", help="no progress bars")
    args = ap.parse_args(argv)
    scenes = []
    for text in args.scenes:
        try:
            scenes.append(check_scene(text))
        except ValueError as exc:
            _fail(f"SCENE {exc}")
    if len(set(scenes)) != len(scenes):
        _fail("a SCENE is given twice")
    if args.json and not Path(args.json).resolve().parent.is_dir():
        _fail(f"--json {args.json}: its folder does not exist")
    result = score(scenes, progress=not args.no_progress)
    print(markdown(result))
    if args.json:
        payload = {
            "benchmark": "unseen_scene",
            "command": " ".join(sys.argv),
            "models": list(MODELS),
            **result,
        }
        atomic_write_text(Path(args.json), json.dumps(payload, indent=1))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
