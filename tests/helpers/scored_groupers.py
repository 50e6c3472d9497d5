"""A grouper of a user's own whose groups and scores a test chooses through the input:
``scored_groupers:TrackTens`` (for the ``MODULE:CLASS`` model spec)."""

from __future__ import annotations

import numpy as np

from groupdet.grouper import GroupPrediction
from groupdet.tracks import TrackWindow


class TrackTens:
    """People whose track ids share the tens (11 and 12; 20 alone) are one group; each
    person's score is its key-frame box confidence. Labels 0..k-1 in order of first
    appearance (the window's people are sorted by id)."""

    name = "track-tens"

    def predict(self, window: TrackWindow) -> GroupPrediction:
        _, first, inverse = np.unique(
            window.person_ids // 10, return_index=True, return_inverse=True
        )
        order = np.argsort(np.argsort(first))
        labels = order[inverse.reshape(-1)].astype(np.int64)
        return GroupPrediction(labels=labels, scores=np.asarray(window.key_scores, np.float32))
