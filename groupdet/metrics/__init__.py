"""Metrics: the JRDB-Act G1..G5+ AP on key-frame boxes, and grouping scores on partitions
(group match, G-MITRE, pairwise, ARI)."""

from .grouping import (
    GroupingScores,
    adjusted_rand_index,
    f1,
    gmitre,
    group_match,
    labels_to_partition,
    pairwise_prf,
)
from .jrdb import BINS, SINGLE_BIN, JRDBResult, box_iou, jrdb_group_ap, voc_ap

__all__ = [
    "BINS",
    "SINGLE_BIN",
    "JRDBResult",
    "box_iou",
    "jrdb_group_ap",
    "voc_ap",
    "GroupingScores",
    "adjusted_rand_index",
    "f1",
    "gmitre",
    "group_match",
    "labels_to_partition",
    "pairwise_prf",
]
