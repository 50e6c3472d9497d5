"""Leave-one-scene-out on the three bundled UCY scenes: the learned detector, its four
ablations and the baselines, scored on the held-out scene.

Train first (one run per variant and held-out scene; see ``docs/detector.md`` for the
exact command), with the layout ``RUNS/VARIANT/SCENE/best.pt`` (VARIANT = ``none`` for
the full model, or an ablation name). Then::

    python -m benchmarks.detector_loso --runs RUNS [--json OUT] [--markdown]

prints, per scene and model, group-match F1 at T = 2/3 and T = 1, G-MITRE F1 and pairwise
F1 over all windows and over the windows with a labelled group. Baselines run with their
default parameters.

Several training protocols side by side: ``--runs LABEL=RUNS`` (repeatable; the label
goes into the model names, e.g. ``detector[sim+ucy]``), and ``--checkpoint LABEL=CKPT``
(repeatable) for one checkpoint scored on every scene, e.g. a model trained on simulated
crowds only (zero-shot on each UCY scene) or the shipped one (in-sample)::

    python -m benchmarks.detector_loso --runs ucy=runs/loso --runs sim+ucy=runs/loso_mix \
        --checkpoint sim-only=runs/sim_only/best.pt --markdown

``--k-val SPEC`` (repeatable) adds, for every checkpoint, a row ``...#k-val`` whose way of
choosing k is the one that scores best (group match F1 at T = 2/3) on those validation
windows, e.g. held-out simulated runs: k picked on data that is neither the test scene
nor the training scenes.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import torch  # noqa: E402

from groupdet.checkpoint import K_MODES, load_checkpoint  # noqa: E402
from groupdet.datasets.spec import load_samples  # noqa: E402
from groupdet.evaluate import evaluate  # noqa: E402
from groupdet.fileio import atomic_write_text  # noqa: E402
from groupdet.loso import SCENES  # noqa: E402
from groupdet.nn.config import ABLATIONS  # noqa: E402
from groupdet.registry import load_grouper  # noqa: E402
from groupdet.train import validate  # noqa: E402

BASELINES = ("baseline:threshold", "baseline:proximity", "baseline:coherent", "baseline:giou")


def _row(report) -> dict:
    d = report.as_dict()
    out = {}
    for tag, src in (("all", d), ("groups", d["with_groups"])):
        out[tag] = {
            "f1_23": src["group_match"]["2/3"]["f1"],
            "f1_1": src["group_match"]["1"]["f1"],
            "gmitre_f1": src["gmitre"]["f1"],
            "pairwise_f1": src["pairwise"]["f1"],
        }
    return out


def _labelled(text: str, what: str, optional: bool) -> tuple[str | None, Path]:
    label, sep, path = text.partition("=")
    if not sep:
        if not optional:
            raise SystemExit(f"detector_loso.py: error: {what}: expected LABEL=PATH")
        return None, Path(text)
    if not label or not path:
        raise SystemExit(f"detector_loso.py: error: {what}: expected LABEL=PATH")
    return label, Path(path)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--runs",
        action="append",
        default=[],
        metavar="[LABEL=]RUNS",
        help="RUNS/VARIANT/SCENE/best.pt (repeatable)",
    )
    ap.add_argument(
        "--checkpoint",
        action="append",
        default=[],
        metavar="LABEL=CKPT",
        help="one checkpoint scored on every scene (repeatable)",
    )
    ap.add_argument("--no-baselines", action="store_true", help="skip the baseline rows")
    ap.add_argument(
        "--k-val",
        action="append",
        default=[],
        metavar="SPEC",
        help="validation data for a '#k-val' row per checkpoint: k mode chosen there (repeatable)",
    )
    ap.add_argument("--json", default=None, metavar="OUT")
    ap.add_argument("--markdown", action="store_true", help="print markdown tables")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    variants = ["none", *ABLATIONS]
    runs = [_labelled(text, f"--runs {text!r}", optional=True) for text in args.runs]
    checkpoints = [
        _labelled(text, f"--checkpoint {text!r}", optional=False) for text in args.checkpoint
    ]
    if not runs and not checkpoints:
        ap.error("give at least one --runs or --checkpoint")
    results: dict[str, dict[str, dict]] = {}
    k_val_windows = [s.window for spec in args.k_val for s in load_samples(spec)]
    k_choice: dict[str, dict[str, dict]] = {}

    def k_val_mode(ckpt: Path) -> str:
        """The k mode that scores best on the --k-val windows (ties: K_MODES order)."""
        key = str(ckpt)
        if key not in k_choice:
            net = load_checkpoint(ckpt).build()
            net.eval()
            val = validate(net, k_val_windows)
            f1 = {m: val[m]["group_match"]["2/3"]["f1"] for m in K_MODES}
            k_choice[key] = {
                "mode": max(K_MODES, key=lambda m: -1.0 if f1[m] is None else f1[m]),
                "f1": f1,
            }
        return k_choice[key]["mode"]

    for scene in SCENES:
        samples = load_samples(f"ucy:{scene}")
        models = []
        for label, root in runs:
            tag = "" if label is None else f"[{label}]"
            for v in variants:
                for suffix in ("", "#count", "#eigengap", "#components"):
                    ckpt = root / v / scene / "best.pt"
                    if ckpt.is_file():
                        models.append(
                            (
                                f"detector{tag}{'' if v == 'none' else '-' + v}{suffix}",
                                f"{ckpt}{suffix}",
                            )
                        )
                    if v != "none":
                        break
                ckpt = root / v / scene / "best.pt"
                if k_val_windows and v == "none" and ckpt.is_file():
                    models.append((f"detector{tag}#k-val", f"{ckpt}#{k_val_mode(ckpt)}"))
        for label, ckpt in checkpoints:
            for suffix in ("", "#count", "#eigengap", "#components"):
                models.append((f"detector[{label}]{suffix}", f"{ckpt}{suffix}"))
            if k_val_windows:
                models.append((f"detector[{label}]#k-val", f"{ckpt}#{k_val_mode(ckpt)}"))
        if not args.no_baselines:
            models += [(b, b) for b in BASELINES]
        for name, spec in models:
            rep = evaluate(
                samples, load_grouper(spec), progress=False, data=f"ucy:{scene}", model=name
            )
            results.setdefault(name, {})[scene] = _row(rep)
            r = results[name][scene]
            print(
                f"{scene:11} {name:34} F1@2/3 {r['all']['f1_23']:.3f} (groups {r['groups']['f1_23']:.3f})",
                file=sys.stderr,
            )
    if args.markdown:
        for tag, title in (("all", "all windows"), ("groups", "windows with a labelled group")):
            print(f"\n### {title}\n")
            print(
                "| model | "
                + " | ".join(f"{s} F1@2/3 | {s} F1@1 | {s} G-MITRE | {s} pairwise" for s in SCENES)
                + " |"
            )
            print("|---|" + "---|" * (4 * len(SCENES)))
            for name, per in results.items():
                cells = []
                for s in SCENES:
                    r = per.get(s, {}).get(tag)
                    cells += (
                        ["-"] * 4
                        if r is None
                        else [f"{r[k]:.3f}" for k in ("f1_23", "f1_1", "gmitre_f1", "pairwise_f1")]
                    )
                print(f"| {name} | " + " | ".join(cells) + " |")
        print("\n### group match F1 at T = 2/3, all windows\n")
        print("| model | " + " | ".join(SCENES) + " | mean |")
        print("|---|" + "---|" * (len(SCENES) + 1))
        for name, per in results.items():
            vals = [per.get(s, {}).get("all", {}).get("f1_23") for s in SCENES]
            mean = "-" if any(v is None for v in vals) else f"{sum(vals) / len(vals):.3f}"
            print(
                f"| {name} | "
                + " | ".join("-" if v is None else f"{v:.3f}" for v in vals)
                + f" | {mean} |"
            )
    if k_choice:
        print("\n### k mode chosen on --k-val (validation F1@2/3 per mode)\n")
        for key, c in k_choice.items():
            print(
                f"- `{key}`: {c['mode']} ("
                + ", ".join(f"{m} {c['f1'][m]:.3f}" for m in K_MODES)
                + ")"
            )
    if args.json:
        atomic_write_text(
            args.json,
            json.dumps({"results": results, "k_val": k_choice} if k_choice else results, indent=1),
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
