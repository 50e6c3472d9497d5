"""Exporting the detector network to ONNX, so a robot can run it without torch.

The ONNX graph is the network only (:class:`groupdet.nn.GroupDetectorNet`) for one window:
inputs ``x`` float32 ``[1, n, T, C]`` (C = 5, or 9 with ``pixel_frame="both"``), ``dist`` float32 ``[1, n, n]``, ``mask`` bool
``[1, n]`` (see :mod:`groupdet.nn.features` to build them from a track window), outputs
``affinity`` float32 ``[1, n, n]`` (the sigmoid is included) and ``count`` float32 ``[1]``;
n and T are dynamic. Spectral clustering stays outside (numpy:
:func:`groupdet.clustering.spectral_clustering`), and so does the detector's reading of a
window before the network (missed boxes filled in, a panorama lifted to the ground plane,
the ground symmetry's images: :meth:`groupdet.detector.Detector.read_as`, then
:func:`groupdet.symmetry.view_features`).

Exporting needs the ``onnx`` package, an optional dependency: ``pip install -e ".[onnx]"``
(the ``onnx`` extra, which also brings ``onnxruntime`` to run the graph).
:func:`require_onnx` checks for it, and :func:`export_onnx` calls it first.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import torch
from torch import nn

from .errors import GroupdetError
from .fileio import atomic_path
from .nn.model import GroupDetectorNet

__all__ = ["export_onnx", "require_onnx", "ONNX_INSTALL", "INPUT_NAMES", "OUTPUT_NAMES"]

ONNX_INSTALL = 'pip install -e ".[onnx]"'
"""The command that installs the ``onnx`` extra (run in the project's folder)."""

INPUT_NAMES = ("x", "dist", "mask")
OUTPUT_NAMES = ("affinity", "count")


class _Exported(nn.Module):
    def __init__(self, net: GroupDetectorNet) -> None:
        super().__init__()
        self.net = net

    def forward(self, x: torch.Tensor, dist: torch.Tensor, mask: torch.Tensor):
        out = self.net(x, dist, mask)
        return torch.sigmoid(out.logits), out.count


def require_onnx() -> None:
    """Raise :class:`~groupdet.errors.GroupdetError` naming the ``onnx`` extra if the
    ``onnx`` package cannot be imported."""
    try:
        import onnx  # noqa: F401
    except ImportError:
        raise GroupdetError(
            f"ONNX export needs the onnx package, which is not installed; install the onnx extra: {ONNX_INSTALL} (in the project folder)"
        ) from None


def export_onnx(
    net: GroupDetectorNet, path: str | os.PathLike, n: int = 6, T: int = 15, opset: int = 17
) -> Path:
    """Write ``net`` as ONNX to ``path`` (atomically); returns the path.

    Args:
        net: the network.
        path: output file.
        n, T: example sizes used for tracing (the exported graph accepts any).
        opset: ONNX opset.

    Raises:
        GroupdetError: the ``onnx`` package is missing (:func:`require_onnx`; nothing is
            written), or the export fails.
    """
    require_onnx()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    net = net.eval()
    T = 1 if net.config.no_motion else T
    from .nn.features import node_channels

    x = torch.zeros(1, n, T, node_channels(net.config))
    x[..., -1] = 1.0
    dist = torch.full((1, n, n), 0.5)
    mask = torch.ones(1, n, dtype=torch.bool)
    try:
        with atomic_path(path) as tmp, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            torch.onnx.export(
                _Exported(net),
                (x, dist, mask),
                tmp,
                input_names=list(INPUT_NAMES),
                output_names=list(OUTPUT_NAMES),
                dynamic_axes={
                    "x": {1: "n", 2: "T"},
                    "dist": {1: "n", 2: "n"},
                    "mask": {1: "n"},
                    "affinity": {1: "n", 2: "n"},
                },
                opset_version=opset,
                dynamo=False,
            )
    except Exception as exc:
        if isinstance(exc, GroupdetError):
            raise
        raise GroupdetError(f"export to {path}: ONNX export failed: {exc}") from exc
    return path
