"""``groupdet train``: train the detector on one or more data specs.

Example (the shipped model, see ``docs/detector.md``)::

    groupdet train --data ucy:zara01 --data ucy:zara02 --val ucy:students03 \\
        --epochs 30 --lr 2e-3 --out runs/pretrained

Several ``--data`` may be mixed; ``SPEC@WEIGHT`` draws ``WEIGHT x`` that set's windows per
epoch. ETH/UCY scenes give training windows at every annotation step
(``--train-key-every 1``, overlapping windows); validation uses the protocol's key frames
(every 5 steps). ``best.pt`` in ``--out`` is the checkpoint to use.
"""

from __future__ import annotations

import argparse
import sys

from ..augment import AugmentConfig
from ..checkpoint import K_MODES
from ..datasets.spec import load_samples, parse_weighted_spec
from ..losses import LossConfig
from ..nn.config import ABLATIONS, DetectorConfig


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--data",
        action="append",
        required=True,
        metavar="SPEC[@WEIGHT]",
        help="training data (repeatable)",
    )
    parser.add_argument(
        "--val", action="append", required=True, metavar="SPEC", help="validation data (repeatable)"
    )
    parser.add_argument("--epochs", type=int, default=50, help="training epochs")
    parser.add_argument(
        "--out", required=True, help="output folder (best.pt, last.pt, history.json)"
    )
    parser.add_argument("--resume", action="store_true", help="continue from OUT/last.pt")
    parser.add_argument(
        "--seed", type=int, default=0, help="seed of initialisation, sampling and augmentation"
    )
    parser.add_argument(
        "--ablation",
        choices=["none", *ABLATIONS],
        default="none",
        help="switch one of the paper's ablations on",
    )
    parser.add_argument(
        "--lr", type=float, default=1e-4, help="initial learning rate (paper: 1e-4)"
    )
    parser.add_argument("--batch-size", type=int, default=16, help="graphs per optimisation step")
    parser.add_argument(
        "--lr-patience",
        type=int,
        default=5,
        help="epochs without validation gain before the learning rate drops x0.1",
    )
    d = DetectorConfig()
    parser.add_argument("--dim", type=int, default=d.dim, help="transformer width")
    parser.add_argument("--layers", type=int, default=d.layers, help="graph transformer layers")
    parser.add_argument(
        "--heads", type=int, default=d.heads, help="attention heads (divides --dim)"
    )
    parser.add_argument("--lstm-hidden", type=int, default=d.lstm_hidden, help="LSTM hidden size")
    parser.add_argument(
        "--meter-scale",
        type=float,
        default=d.meter_scale,
        help="meters per unit of normalized metric coordinates",
    )
    parser.add_argument(
        "--dropout", type=float, default=d.dropout, help="dropout inside the layers"
    )
    lw = LossConfig()
    parser.add_argument("--w-bce", type=float, default=lw.bce, help="BCE weight")
    parser.add_argument("--w-eig", type=float, default=lw.eig, help="eig loss weight")
    parser.add_argument("--w-count", type=float, default=lw.count, help="count MSE weight")
    parser.add_argument(
        "--per-window-bce",
        action="store_true",
        help="average the BCE per window, then over windows (every window weighs the same)",
    )
    parser.add_argument(
        "--affinity-prior",
        type=float,
        default=0.0,
        metavar="P",
        help="start every pair's affinity at P (the output bias at log(P / (1 - P)); 0 = off, "
        "the default initialisation): keeps the first updates from switching off the "
        "affinity MLP's units on a few-percent positive rate",
    )
    parser.add_argument(
        "--k-mode",
        choices=K_MODES,
        default=None,
        help="fix how k is chosen (scores validation and is stored); default: best on validation",
    )
    parser.add_argument("--no-augment", action="store_true", help="switch all augmentations off")
    parser.add_argument(
        "--crop",
        type=int,
        default=0,
        metavar="M",
        help="training windows of more than M people keep the M nearest to a random one (0 = off)",
    )
    parser.add_argument(
        "--train-key-every", type=int, default=1, help="ETH/UCY training windows every K steps"
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from ..fileio import check_output_folder
    from ..train import TrainConfig, TrainingSet, train

    check_output_folder(args.out, "--out")

    model = DetectorConfig(
        lstm_hidden=args.lstm_hidden,
        dim=args.dim,
        layers=args.layers,
        heads=args.heads,
        meter_scale=args.meter_scale,
        dropout=args.dropout,
    ).with_ablation(args.ablation)
    cfg = TrainConfig(
        epochs=args.epochs,
        lr=args.lr,
        batch_size=args.batch_size,
        lr_patience=args.lr_patience,
        seed=args.seed,
        loss=LossConfig(
            bce=args.w_bce,
            eig=args.w_eig,
            count=args.w_count,
            per_window=args.per_window_bce,
        ),
        affinity_prior=args.affinity_prior,
        k_mode=args.k_mode,
        augment=AugmentConfig.disabled(crop=args.crop)
        if args.no_augment
        else AugmentConfig(crop=args.crop),
    )
    sets = []
    for text in args.data:
        source = parse_weighted_spec(text)
        windows = [s.window for s in load_samples(source.spec, key_every=args.train_key_every)]
        sets.append(TrainingSet(source.spec, windows, source.weight))
    val = [s.window for spec in args.val for s in load_samples(spec)]
    result = train(
        model,
        sets,
        val,
        cfg,
        args.out,
        resume=args.resume,
        progress=not args.no_progress,
        provenance={
            "command": "groupdet train "
            + " ".join(sys.argv[2:] if sys.argv[1:2] == ["train"] else sys.argv[1:]),
            "data": args.data,
            "val": args.val,
            "ablation": args.ablation,
        },
    )
    print(
        f"best epoch {result.best_epoch}: val group-match F1@2/3 = {result.best_score:.3f} (k from {result.k_mode}); "
        f"checkpoint {result.best_path}"
    )
    return 0
