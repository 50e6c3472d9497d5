"""The paper's detector as torch modules (Jahangard, Hayat & Rezatofighi, IROS 2023).

- :mod:`groupdet.nn.config`: :class:`DetectorConfig`, the frozen architecture config with
  the paper's defaults and its four ablation switches.
- :mod:`groupdet.nn.features`: track windows -> padded tensors (:class:`GraphBatch`).
- :mod:`groupdet.nn.layers`: :class:`TrackEncoder`, :class:`GraphTransformerLayer`,
  :class:`GATLayer`.
- :mod:`groupdet.nn.model`: :class:`GroupDetectorNet`, tracks in, affinity logits and group
  count out.
"""

from .config import ABLATIONS, DetectorConfig
from .features import GraphBatch, collate, window_features
from .layers import GATLayer, GraphTransformerLayer, TrackEncoder
from .model import DetectorOutput, GroupDetectorNet

__all__ = [
    "ABLATIONS",
    "DetectorConfig",
    "GraphBatch",
    "collate",
    "window_features",
    "TrackEncoder",
    "GraphTransformerLayer",
    "GATLayer",
    "DetectorOutput",
    "GroupDetectorNet",
]
