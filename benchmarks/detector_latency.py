"""Detector latency per key frame, whole pipeline against whole pipeline.

For n = 5, 20, 50, 200 people (synthetic groups walking, 15-frame windows in meters), the
median time from a track window to its groups:

- ours: ``Detector.predict(window)``: track distance + network (``torch.inference_mode``,
  1 thread, the fast inference path) + our spectral clustering with k from the model;
- ref, the authors' pipeline as released: track distance + the paper-size network (5 layers
  x 8 heads, width 104, the plain dense forward under ``torch.no_grad``) + scikit-learn
  ``SpectralClustering(k, affinity="precomputed", n_init=100)`` on its affinity (their
  clustering call; k at least 2, which scikit-learn requires);
- alt, a fast off-the-shelf alternative: our pipeline with scikit-learn's spectral clustering
  (``n_init=1``) in place of ours, on the same affinity and k;
- ratio = ref / ours (how many times faster ours is), alt_ratio = alt / ours;
- for a model of several networks, ``one by one``: ours with its networks run one after the
  other instead of in one stacked pass (``groupdet.nn.stacked``, small windows only), and
  its ratio to ours.

Then batched throughput (``predict_many`` over 1,000 windows of ~20 people) and, unless
``--no-train``, one training epoch over 1,400 windows of ~20 people.

Run: ``python -m benchmarks.detector_latency [--model pretrained] [--json OUT]``; any model
spec works, e.g. ``--model "pretrained#symmetry=canonical"`` times the shipped checkpoint
read as its one canonical image instead of the mean of eight (``docs/detector.md``, "Latency
with the symmetry"). BLAS and
OpenMP are limited to one thread before numpy loads (on a shared 2-core machine several
BLAS threads make a 200 x 200 eigendecomposition slower, not faster).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from groupdet.detector import Detector, choose_k, load_detector, pretrained_path  # noqa: E402
from groupdet.fileio import atomic_write_text  # noqa: E402
from groupdet.nn import DetectorConfig, GroupDetectorNet, window_features  # noqa: E402
from groupdet.nn.synthetic import random_walk_window, random_walk_windows  # noqa: E402

SIZES = (5, 20, 50, 200)


def _median_ms(fn, repeats: int) -> float:
    fn()  # warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1000.0 * statistics.median(times)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--model",
        default="pretrained",
        help="a model spec: 'pretrained', a checkpoint path, options after '#' (e.g. pretrained#symmetry=canonical)",
    )
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--json", default=None, metavar="OUT")
    ap.add_argument("--no-train", action="store_true", help="skip the training-epoch check")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)

    if args.model == "pretrained" and not pretrained_path().is_file():
        print(
            "note: no shipped checkpoint; timing an untrained network of the shipped size",
            file=sys.stderr,
        )
        torch.manual_seed(0)
        det = Detector(GroupDetectorNet(DetectorConfig(dim=32, heads=4, layers=2)), k_mode="count")
    else:
        det = load_detector(args.model)
    try:
        from sklearn.cluster import SpectralClustering
    except ImportError:
        SpectralClustering = None
        print(
            "note: scikit-learn is missing (pip install '.[bench]'); reference column left empty",
            file=sys.stderr,
        )

    rng = np.random.default_rng(0)
    rows = []
    torch.manual_seed(0)
    paper = GroupDetectorNet(DetectorConfig()).eval()  # the paper's size, as released (timing only)
    print(
        f"model: {args.model} ({len(det.nets)} x {det.net.num_parameters():,} parameters, "
        f"symmetry {det.symmetry}, k from {det.k_mode}); "
        f"authors' pipeline: paper-size network ({paper.num_parameters():,} parameters) + scikit-learn n_init=100"
    )
    one_by_one = None  # the same model with its networks run one after the other
    if len(det.nets) > 1:
        one_by_one = load_detector(args.model)
        one_by_one._outputs = lambda x, d, m: [net(x, d, m) for net in one_by_one.nets]
    print(
        f"{'n':>5} {'ours ms':>10} {'authors ms':>11} {'ratio':>7} {'sklearn n_init=1 ms':>20} {'ratio':>7}"
        + (f" {'one by one ms':>14} {'ratio':>7}" if one_by_one is not None else "")
    )
    for n in SIZES:
        window = random_walk_window(rng, n, area=max(20.0, 2.0 * np.sqrt(n)))
        reps = args.repeats if n < 200 else max(5, args.repeats // 3)
        ours = _median_ms(lambda: det.predict(window), reps)
        ref = alt = None
        if SpectralClustering is not None:

            def authors() -> None:
                x, d = window_features(window, paper.config)
                with torch.no_grad():
                    out = paper.forward_reference(
                        torch.from_numpy(x)[None],
                        torch.from_numpy(d)[None],
                        torch.ones(1, window.n, dtype=torch.bool),
                    )
                aff = torch.sigmoid(out.logits[0]).numpy().astype(np.float64)
                aff = (aff + aff.T) / 2
                k = max(2, min(window.n, int(round(float(out.count[0])))))
                SpectralClustering(
                    n_clusters=k, affinity="precomputed", n_init=100, random_state=0
                ).fit(aff)

            def off_the_shelf() -> None:
                ((aff, count),) = det.forward_windows([window])
                k = max(2, choose_k(aff, count, det.k_mode) if det.k_mode != "linkage" else 2)
                SpectralClustering(
                    n_clusters=k, affinity="precomputed", n_init=1, random_state=0
                ).fit(aff.astype(np.float64))

            ref = _median_ms(authors, max(3, reps // 5))
            alt = _median_ms(off_the_shelf, reps)
        ratio = None if ref is None else ref / ours
        alt_ratio = None if alt is None else alt / ours
        apart = None if one_by_one is None else _median_ms(lambda: one_by_one.predict(window), reps)
        rows.append(
            {
                "n": n,
                "ms_median": ours,
                "ref_ms_median": ref,
                "ratio": ratio,
                "alt_ms_median": alt,
                "alt_ratio": alt_ratio,
                "one_by_one_ms_median": apart,
            }
        )
        fmt = lambda v, suffix="": "-" if v is None else f"{v:.2f}{suffix}"
        print(
            f"{n:>5} {ours:>10.2f} {fmt(ref):>11} {fmt(ratio, 'x'):>7} {fmt(alt):>20} {fmt(alt_ratio, 'x'):>7}"
            + ("" if apart is None else f" {apart:>14.2f} {apart / ours:>6.2f}x")
        )
    windows = random_walk_windows(np.random.default_rng(1), 1000, (15, 25))
    det.predict_many(windows[:50])
    t0 = time.perf_counter()
    det.predict_many(windows)
    wps = len(windows) / (time.perf_counter() - t0)
    rows.append({"batched_windows_per_s": wps})
    print(f"batched: {wps:,.0f} windows/s (1,000 windows of 15-25 people)")

    if not args.no_train:
        from groupdet.losses import LossConfig
        from groupdet.train import TrainConfig, TrainingSet, train

        tr = random_walk_windows(np.random.default_rng(2), 1400, (15, 25))
        va = random_walk_windows(np.random.default_rng(3), 20, (15, 25))
        cfg = TrainConfig(
            epochs=1, lr=5e-3, batch_size=8, loss=LossConfig(bce=1.0, eig=0.01, count=0.01)
        )
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            train(det.config, [TrainingSet("synthetic", tr)], va, cfg, tmp, progress=False)
            epoch_s = time.perf_counter() - t0
        rows.append({"train_epoch_s": epoch_s, "train_windows": len(tr)})
        print(
            f"training: one epoch over {len(tr)} windows of 15-25 people in {epoch_s:.1f} s (target < 60 s)"
        )

    if args.json:
        atomic_write_text(args.json, json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
