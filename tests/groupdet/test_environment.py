"""groupdet.environment.software: the versions a result records."""

import platform

import numpy as np
import scipy

from groupdet.environment import software


def test_software_names_the_installed_versions_and_the_missing():
    s = software("torch", "no-such-distribution-anywhere")
    assert s["python"] == platform.python_version() and s["machine"] == platform.machine()
    assert s["numpy"] == np.__version__ and s["scipy"] == scipy.__version__
    import torch

    assert s["torch"] == torch.__version__ and s["no-such-distribution-anywhere"] == "not installed"
    assert s["simcrowd-groupdet"] != "not installed"


def test_checkpoints_record_the_software(tmp_path):
    from groupdet.checkpoint import load_checkpoint
    from groupdet.nn import DetectorConfig
    from groupdet.nn.synthetic import random_walk_windows
    from groupdet.train import TrainConfig, TrainingSet, train

    windows = random_walk_windows(np.random.default_rng(0), 4, (2, 4))
    res = train(
        DetectorConfig(dim=8, heads=2, layers=1, lstm_hidden=8),
        [TrainingSet("syn", windows)],
        windows,
        TrainConfig(epochs=1, batch_size=4),
        tmp_path,
        progress=False,
    )
    assert load_checkpoint(res.best_path).provenance["software"] == software("torch")
