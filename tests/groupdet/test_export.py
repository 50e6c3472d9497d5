"""ONNX export: same affinity and count as torch (needs onnx + onnxruntime)."""

import numpy as np
import pytest
import torch

pytest.importorskip("onnx")
ort = pytest.importorskip("onnxruntime")

from groupdet.checkpoint import save_checkpoint  # noqa: E402
from groupdet.cli import main  # noqa: E402
from groupdet.export import export_onnx  # noqa: E402
from groupdet.nn import DetectorConfig, GroupDetectorNet, collate  # noqa: E402
from groupdet.nn.synthetic import random_walk_window  # noqa: E402

TINY = DetectorConfig(dim=16, heads=4, layers=2, lstm_hidden=8)


@pytest.mark.parametrize("ablation", ["none", "gat", "no_euclidean", "no_motion"])
def test_onnx_matches_torch_for_other_sizes(tmp_path, ablation):
    torch.manual_seed(0)
    net = GroupDetectorNet(TINY.with_ablation(ablation)).eval()
    path = export_onnx(net, tmp_path / "m.onnx", n=5, T=15)
    sess = ort.InferenceSession(str(path))
    for n, T in ((9, 12), (2, 15)):
        w = random_walk_window(np.random.default_rng(n), n, T=T)
        b = collate([w], net.config)
        aff, count = sess.run(
            None, {"x": b.x.numpy(), "dist": b.dist.numpy(), "mask": b.mask.numpy()}
        )
        with torch.inference_mode():
            ref = net(b.x, b.dist, b.mask)
        np.testing.assert_allclose(aff, ref.affinity.numpy(), atol=1e-4)
        np.testing.assert_allclose(count, ref.count.numpy(), atol=1e-4)


def test_export_command(tmp_path, capsys):
    ckpt = save_checkpoint(tmp_path / "m.pt", GroupDetectorNet(TINY))
    assert main(["export", "--model", str(ckpt), "--onnx", str(tmp_path / "out.onnx")]) == 0
    assert (tmp_path / "out.onnx").is_file()
    assert "symmetry" not in capsys.readouterr().out
    # a checkpoint read with the ground-plane symmetry says that the graph is one pass
    sym = save_checkpoint(tmp_path / "s.pt", GroupDetectorNet(TINY), symmetry="ground")
    assert main(["export", "--model", str(sym), "--onnx", str(tmp_path / "s.onnx")]) == 0
    assert "symmetry 'ground'" in capsys.readouterr().out
    assert (
        main(
            ["export", "--model", str(tmp_path / "missing.pt"), "--onnx", str(tmp_path / "x.onnx")]
        )
        == 2
    )
    assert not (tmp_path / "x.onnx").exists()
    capsys.readouterr()
    # an ensemble is several networks: refused with a message that says so, nothing written
    assert (
        main(["export", "--model", f"ensemble:{ckpt},{sym}", "--onnx", str(tmp_path / "e.onnx")])
        == 2
    )
    err = capsys.readouterr().err
    assert "ensemble is 2 networks" in err and "export each member" in err
    assert not (tmp_path / "e.onnx").exists()
    # so is a blend (a network and a baseline)
    assert (
        main(
            [
                "export",
                "--model",
                f"blend:{ckpt};baseline:proximity",
                "--onnx",
                str(tmp_path / "b.onnx"),
            ]
        )
        == 2
    )
    assert (
        "a blend averages the affinities" in capsys.readouterr().err
        and not (tmp_path / "b.onnx").exists()
    )
