import numpy as np

from groupdet.baselines import make_baseline
from groupdet.datasets.base import Sample, key_frame_boxes
from groupdet.evaluate import evaluate
from groupdet.tracks import TrackWindow


def _window(key_frame, xs, groups):
    n, T = len(xs), 4
    frames = np.arange(key_frame - T + 1, key_frame + 1)
    boxes = np.zeros((n, T, 4), np.float32)
    for i, x in enumerate(xs):
        boxes[i, :] = [x, 0.0, x + 0.6, 0.6]
    return TrackWindow(
        boxes=boxes, present=np.ones((n, T), bool), person_ids=np.arange(n), frames=frames,
        groups=np.asarray(groups, np.int64), units="meters", fps=2.5, sequence="s",
    )


def _sample(w):
    return Sample(window=w, gt=key_frame_boxes(w))


def test_empty_key_frames_do_not_change_the_grouping_scores():
    # Two people far apart who are labelled as a pair: the proximity baseline splits them,
    # so the window scores recall 0. An empty key frame must not add a free P = R = 1.
    grouper = make_baseline("proximity", {})
    hard = _sample(_window(10, [0.0, 30.0], [0, 0]))
    empty = _sample(_window(20, [], []))
    alone = evaluate([hard], grouper, progress=False).as_dict()
    padded = evaluate([hard, empty], grouper, progress=False).as_dict()
    assert alone["group_match"]["2/3"]["recall"] == 0.0
    assert padded["group_match"] == alone["group_match"]
    assert padded["windows"] == 2
