"""Training with the shipped model's settings is pinned: a tiny run's weights, recorded as
one SHA-256 over every tensor of its state dict, stay bit for bit what they were. A change
that draws one random number more or less (an option's draw, another order of the
augmentations, another initialisation) or computes one step differently changes it."""

import hashlib

import numpy as np
import torch

from groupdet.augment import AugmentConfig
from groupdet.checkpoint import load_checkpoint
from groupdet.losses import LossConfig
from groupdet.nn import DetectorConfig
from groupdet.nn.synthetic import random_walk_windows
from groupdet.train import TrainConfig, TrainingSet, train

#: The shipped model's architecture and settings (``groupdet info --model pretrained``),
#: three epochs on synthetic metric windows, crops of 6 so that the crop draws too.
SHIPPED_MODEL = DetectorConfig(dim=32, heads=4, layers=2, lstm_hidden=32)
SHIPPED_TRAIN = TrainConfig(
    epochs=3,
    lr=5e-3,
    batch_size=8,
    affinity_prior=0.05,
    loss=LossConfig(bce=1.0, eig=0.01, count=0.01, per_window=True),
    augment=AugmentConfig(crop=6),
    seed=0,
)

#: sha256 of the run's ``last.pt`` and ``best.pt`` state dicts (:func:`state_digest`),
#: recorded before the options beyond the shipped recipe left the training loop.
LAST_DIGEST = "c1293b78fcbddb0fc83d6e833a3b3c28fbb220e476c9136d1225041d039f01a4"
BEST_DIGEST = "0ba5f93bf3e742bf7785413f652422a391f27904775cebbe269b2e30200f4530"


def state_digest(state: dict[str, torch.Tensor]) -> str:
    """SHA-256 over the names, dtypes, shapes and bytes of ``state``'s tensors, in name order."""
    h = hashlib.sha256()
    for name in sorted(state):
        t = state[name].detach().cpu().contiguous()
        h.update(f"{name}:{t.dtype}:{tuple(t.shape)}".encode())
        h.update(t.numpy().tobytes())
    return h.hexdigest()


def test_a_tiny_training_run_with_the_shipped_settings_keeps_its_weights(tmp_path):
    rng = np.random.default_rng(7)
    train_windows = random_walk_windows(rng, 20, (2, 9))
    sim_windows = random_walk_windows(rng, 12, (3, 10))
    val_windows = random_walk_windows(rng, 6, (2, 8))
    result = train(
        SHIPPED_MODEL,
        [TrainingSet("real", train_windows), TrainingSet("sim", sim_windows, 0.5)],
        val_windows,
        SHIPPED_TRAIN,
        tmp_path,
        progress=False,
    )
    last = state_digest(load_checkpoint(result.last_path).state_dict)
    best = state_digest(load_checkpoint(result.best_path).state_dict)
    assert (last, best) == (LAST_DIGEST, BEST_DIGEST)
