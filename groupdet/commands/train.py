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
from ..distance import FRAMES
from ..losses import LossConfig
from ..nn.config import ABLATIONS, NODE_INPUTS, DetectorConfig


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
        "--init",
        default=None,
        metavar="CKPT",
        help="fine-tune: start from CKPT's weights and architecture (e.g. a run on simulated crowds); "
        "the optimiser and learning-rate schedule start afresh",
    )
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
    parser.add_argument(
        "--node-input",
        choices=NODE_INPUTS,
        default=d.node_input,
        help="what the LSTM reads: the paper's boxes, or each person's own motion "
        "(speed, offset, size: unchanged by moving or turning a scene)",
    )
    parser.add_argument(
        "--pair-features",
        action="store_true",
        help="join the track distance with per-pair distance, velocity difference and time together",
    )
    parser.add_argument(
        "--distance-frames",
        choices=FRAMES,
        default=d.distance_frames,
        help="the frames the track distance averages over: either person seen (the paper's "
        "OSPA) or both seen (a frame with one of the two missing is no evidence)",
    )
    parser.add_argument(
        "--affinity-skip",
        action="store_true",
        help="add a linear map of the affinity MLP's input to its logit (starts at zero; "
        "cannot switch off the way the MLP's ReLU units can)",
    )
    lw = LossConfig()
    parser.add_argument("--w-bce", type=float, default=lw.bce, help="BCE weight")
    parser.add_argument("--w-eig", type=float, default=lw.eig, help="eig loss weight")
    parser.add_argument("--w-count", type=float, default=lw.count, help="count MSE weight")
    parser.add_argument(
        "--pos-weight",
        type=float,
        default=lw.pos_weight,
        help="BCE weight of same-group pairs (1 = plain BCE; > 1 for dense windows)",
    )
    parser.add_argument(
        "--per-window-bce",
        action="store_true",
        help="average the BCE per window, then over windows (every window weighs the same)",
    )
    parser.add_argument("--weight-decay", type=float, default=0.0, help="Adam L2 penalty")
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
        "--weight-ema",
        type=float,
        default=0.0,
        metavar="D",
        help="validate and keep an exponential moving average of the weights, decay D per step "
        "(0 = off; e.g. 0.998)",
    )
    parser.add_argument(
        "--k-mode",
        choices=K_MODES,
        default=None,
        help="fix how k is chosen (scores validation and is stored); default: best on validation",
    )
    parser.add_argument("--no-augment", action="store_true", help="switch all augmentations off")
    parser.add_argument(
        "--augment-scale",
        type=float,
        default=0.0,
        metavar="S",
        help="scale the distances between people by up to 1 + S either way (metric windows; 0 = off)",
    )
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
        node_input=args.node_input,
        pair_features=args.pair_features,
        distance_frames=args.distance_frames,
        affinity_skip=args.affinity_skip,
    ).with_ablation(args.ablation)
    if args.init is not None:
        model = _init_architecture(args.init, model)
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
            pos_weight=args.pos_weight,
            per_window=args.per_window_bce,
        ),
        weight_decay=args.weight_decay,
        affinity_prior=args.affinity_prior,
        weight_ema=args.weight_ema,
        k_mode=args.k_mode,
        augment=AugmentConfig.disabled(crop=args.crop)
        if args.no_augment
        else AugmentConfig(crop=args.crop, scale=args.augment_scale),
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
        init=args.init,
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


def _init_architecture(path: str, given: DetectorConfig) -> DetectorConfig:
    """The architecture of ``--init CKPT``: the checkpoint's. Architecture options left at
    their defaults take it; options set to something else are an error (a fine-tuned
    network has the architecture of the one it starts from)."""
    from ..checkpoint import load_checkpoint
    from ..errors import GroupdetError

    ckpt = load_checkpoint(path)
    default = DetectorConfig()
    theirs = ckpt.config.to_dict()
    clash = [
        k
        for k, v in given.to_dict().items()
        if k != "linkage_cut" and v != default.to_dict()[k] and v != theirs[k]
    ]
    if clash:
        raise GroupdetError(
            f"--init {path}: the architecture comes from the checkpoint; "
            + ", ".join(f"{k} is {theirs[k]!r} there, {given.to_dict()[k]!r} asked" for k in clash)
            + " (drop those options)"
        )
    return ckpt.config
