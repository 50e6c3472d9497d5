"""TrackWindow: construction, validation messages, immutability, views."""

from dataclasses import FrozenInstanceError

import numpy as np
import pytest

from groupdet.tracks import TrackWindow, WindowError, labels_to_groups


def make(n=3, T=4, **kw):
    boxes = np.zeros((n, T, 4), np.float32)
    for i in range(n):
        for t in range(T):
            boxes[i, t] = [10 * i + t, 5, 10 * i + t + 4, 15]
    present = np.ones((n, T), bool)
    args = dict(
        boxes=boxes,
        present=present,
        person_ids=np.arange(100, 100 + n),
        frames=np.arange(0, 2 * T, 2) + 50,
        image_size=(640, 480),
    )
    args.update(kw)
    return TrackWindow(**args)


def test_valid_window_and_views():
    w = make()
    assert (w.n, w.T) == (3, 4)
    assert w.key_frame == 56
    assert w.boxes.dtype == np.float32 and w.present.dtype == bool
    assert w.groups.tolist() == [-1, -1, -1]
    np.testing.assert_array_equal(w.key_boxes, w.boxes[:, -1])
    np.testing.assert_array_equal(w.key_scores, np.ones(3, np.float32))
    np.testing.assert_allclose(w.centers[1, 0], [12.0, 10.0])
    assert not w.labelled


def test_empty_and_single_person_windows_are_valid():
    w0 = TrackWindow(
        boxes=np.zeros((0, 5, 4)),
        present=np.zeros((0, 5), bool),
        person_ids=[],
        frames=range(5),
        units="meters",
    )
    assert w0.n == 0 and w0.T == 5 and w0.boxes.shape == (0, 5, 4)
    assert w0.group_lists() == []
    w1 = make(n=1)
    assert w1.n == 1 and w1.group_lists() == [[100]]


def test_absent_boxes_become_nan_and_scores_follow_presence():
    present = np.ones((3, 4), bool)
    present[1, 0] = False
    w = make(present=present, scores=np.full((3, 4), 0.5))
    assert np.isnan(w.boxes[1, 0]).all()
    assert np.isnan(w.scores[1, 0])
    assert w.scores[0, 0] == np.float32(0.5)
    # Coordinates of absent boxes are not validated (they are meaningless).
    boxes = make().boxes.copy()
    boxes[1, 0] = [np.nan, 0, -5, np.inf]
    make(boxes=boxes, present=present)


@pytest.mark.parametrize(
    "value, what",
    [
        ([np.nan, 5, 16, 15], "non-finite"),
        ([12, 5, np.inf, 15], "non-finite"),
        ([12, 5, 12, 15], "non-positive width or height"),
        ([12, 15, 16, 5], "non-positive width or height"),
    ],
)
def test_bad_box_error_names_person_and_frame(value, what):
    boxes = make().boxes.copy()
    boxes[2, 1] = value
    with pytest.raises(WindowError) as err:
        make(boxes=boxes)
    msg = str(err.value)
    assert "person 102" in msg and "frame 52" in msg and what in msg


def test_bad_score_names_person_and_frame():
    scores = np.ones((3, 4))
    scores[0, 3] = 1.5
    with pytest.raises(WindowError, match=r"person 100, frame 56: score outside \[0, 1\]"):
        make(scores=scores)


def test_absent_at_key_frame_is_an_error_naming_the_person():
    present = np.ones((3, 4), bool)
    present[1, -1] = False
    with pytest.raises(WindowError, match="person 101: absent at the key frame 56"):
        make(present=present)


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(person_ids=[1, 2, 1]), "duplicate ids \\[1\\]"),
        (dict(frames=[0, 2, 2, 4]), "strictly increasing"),
        (dict(frames=[0, 1, 2]), "boxes: expected shape"),
        (dict(present=np.ones((3, 3), bool)), "present: expected shape"),
        (dict(groups=[0, 1]), "groups: expected shape"),
        (dict(groups=[0, -2, 1]), "person 101: label -2"),
        (dict(units="feet"), "units"),
        (dict(image_size=None), "image_size: required"),
        (dict(image_size=(0, 480)), "image_size: expected positive"),
        (dict(units="meters", image_size=None, wrap=True), "wrap"),
        (dict(fps=0.0), "fps"),
        (dict(key_frame=3), "key_frame"),
        (dict(boxes="abc"), "boxes: cannot convert"),
    ],
)
def test_structural_errors(kw, match):
    with pytest.raises(WindowError, match=match):
        make(**kw)


def test_window_is_immutable():
    w = make(groups=[0, 0, 1])
    with pytest.raises(FrozenInstanceError):
        w.n_people = 3  # type: ignore[attr-defined]
    with pytest.raises(FrozenInstanceError):
        w.boxes = np.zeros((3, 4, 4))  # type: ignore[misc]
    for arr in (w.boxes, w.present, w.person_ids, w.frames, w.groups, w.scores):
        with pytest.raises(ValueError):
            arr.flat[0] = 0


def test_input_arrays_are_copied_not_aliased():
    boxes = make().boxes.copy()
    w = make(boxes=boxes)
    boxes[0, 0] = [0, 0, 1, 1]
    assert w.boxes[0, 0, 2] == 4


def test_subset_with_groups_and_group_lists():
    w = make(groups=[3, -1, 3])
    assert w.group_lists() == [[100, 102], [101]]
    s = w.subset([2, 0])
    assert s.person_ids.tolist() == [102, 100] and s.groups.tolist() == [3, 3]
    assert s.boxes.shape == (2, 4, 4)
    g = w.with_groups([0, 1, 1])
    assert g.groups.tolist() == [0, 1, 1] and w.groups.tolist() == [3, -1, 3]
    assert g.labelled


def test_labels_to_groups_orders_by_first_member():
    assert labels_to_groups(np.array([5, -1, 2, 5, -1, 2])) == [[0, 3], [1], [2, 5], [4]]
    assert labels_to_groups(np.array([1, 1]), np.array([7, 9])) == [[7, 9]]


def test_window_error_is_a_groupdet_error_and_a_value_error():
    from groupdet.errors import GroupdetError
    from groupdet.tracks import WindowError

    assert issubclass(WindowError, GroupdetError) and issubclass(WindowError, ValueError)
