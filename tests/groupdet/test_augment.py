"""Training augmentations: the crop (the m people nearest to an anchor), flip, rotation and
circular shift against hand-computed boxes, their invariants, frame dropout, identity
switches, truncation, hiding people, seeding."""

import numpy as np
import pytest

from groupdet.augment import (
    AugmentConfig,
    augment_window,
    circular_shift,
    crop_nearest,
    drop_frames,
    flip,
    hide_members,
    hide_people,
    rotate,
    switch_identities,
    truncate,
)
from groupdet.distance import track_distance
from groupdet.errors import ConfigError
from groupdet.nn.synthetic import random_walk_window
from groupdet.tracks import TrackWindow


def _line_window(xs, groups, wrap=False):
    """People standing still at x = xs (meters, 0.6 m boxes; pixels 30 px wide on a wrap)."""
    xs = np.asarray(xs, np.float64)[:, None].repeat(3, 1)
    half = 15.0 if wrap else 0.3
    boxes = np.stack(
        [xs - half, np.full_like(xs, 10.0), xs + half, np.full_like(xs, 10.0 + 2 * half)], -1
    )
    kw = dict(image_size=(1000, 100), wrap=True) if wrap else dict(units="meters")
    return TrackWindow(
        boxes=boxes.astype(np.float32),
        present=np.ones(xs.shape, bool),
        person_ids=range(len(groups)),
        frames=range(3),
        groups=groups,
        **kw,
    )


def test_crop_keeps_the_nearest_people_in_order_with_their_labels():
    w = _line_window([0.0, 10.0, 1.0, 3.0, 2.5, 20.0], [0, 1, 0, 2, 2, 3])
    c = crop_nearest(w, anchor=2, size=3)  # anchor at x=1: nearest 0 (1 m), 2.5 (1.5 m)
    assert c.person_ids.tolist() == [0, 2, 4]
    assert c.groups.tolist() == [0, 0, 2]
    np.testing.assert_array_equal(c.boxes, w.boxes[[0, 2, 4]])
    assert crop_nearest(w, anchor=0, size=6) is w


def test_crop_measures_around_the_panorama_seam():
    w = _line_window([5.0, 990.0, 500.0, 980.0], [0, 0, 1, 2], wrap=True)
    assert crop_nearest(w, anchor=0, size=2).person_ids.tolist() == [0, 1]  # 15 px across the seam


def test_augment_crop_is_seeded_and_bounds_the_size():
    rng = np.random.default_rng(3)
    w = _line_window(rng.uniform(0, 30, 40), rng.integers(0, 15, 40))
    a = augment_window(w, np.random.default_rng(1), AugmentConfig(crop=12))
    b = augment_window(w, np.random.default_rng(1), AugmentConfig(crop=12))
    assert a.n == 12 and a.person_ids.tolist() == b.person_ids.tolist()
    np.testing.assert_array_equal(a.boxes, b.boxes)
    np.testing.assert_array_equal(a.groups, w.groups[np.searchsorted(w.person_ids, a.person_ids)])


@pytest.mark.parametrize("bad", [-1, 2.5, True])
def test_crop_config_is_validated(bad):
    with pytest.raises(ConfigError, match="crop"):
        AugmentConfig(crop=bad)


# --- flip, rotate, circular shift: exact boxes on hand-computed windows ---------------------


def _box(cx, cy, hw, hh):
    """``x1, y1, x2, y2`` of a box centred at (cx, cy) with half width hw, half height hh."""
    return [cx - hw, cy - hh, cx + hw, cy + hh]


NAN4 = [np.nan] * 4


def _meters_window():
    """Three people over two frames (meters); person 2 is absent at the first frame.

    Key-frame centres (0, 0), (2, 0), (1, 3): their centroid is (1, 1) (the centroid over
    all frames is not).
    """
    boxes = [
        [_box(0, 2, 0.3, 0.3), _box(0, 0, 0.3, 0.3)],
        [_box(2, 1, 0.2, 0.4), _box(2, 0, 0.2, 0.4)],
        [NAN4, _box(1, 3, 0.3, 0.3)],
    ]
    present = [[True, True], [True, True], [False, True]]
    return TrackWindow(
        boxes=np.array(boxes, np.float32),
        present=present,
        person_ids=[4, 7, 9],
        frames=[10, 11],
        groups=[0, 0, 1],
        units="meters",
        fps=2.5,
    )


def _panorama_window():
    """Four people on a 1000 x 100 px panorama (wrap) over two frames; person 3 absent at the
    first frame. Key-frame x ranges: [900, 930], [960, 990], [10, 40], [880, 910]."""
    boxes = [
        [[890, 10, 920, 60], [900, 10, 930, 60]],
        [[950, 20, 980, 70], [960, 20, 990, 70]],
        [[20, 10, 50, 60], [10, 10, 40, 60]],
        [NAN4, [880, 0, 910, 50]],
    ]
    present = [[True, True], [True, True], [True, True], [False, True]]
    return TrackWindow(
        boxes=np.array(boxes, np.float32),
        present=present,
        person_ids=[0, 1, 2, 3],
        frames=[0, 1],
        groups=[0, 0, 1, 2],
        image_size=(1000, 100),
        wrap=True,
    )


def _same_people(a: TrackWindow, b: TrackWindow) -> None:
    """Everything but the boxes is kept: presence, ids, frames, groups, image, units."""
    np.testing.assert_array_equal(a.present, b.present)
    np.testing.assert_array_equal(a.person_ids, b.person_ids)
    np.testing.assert_array_equal(a.frames, b.frames)
    np.testing.assert_array_equal(a.groups, b.groups)
    assert (a.units, a.image_size, a.wrap, a.fps) == (b.units, b.image_size, b.wrap, b.fps)
    assert np.isnan(a.boxes[~a.present]).all() and np.isfinite(a.boxes[a.present]).all()


def test_flip_mirrors_meters_about_zero():
    w = _meters_window()
    f = flip(w)
    expected = [
        [_box(0, 2, 0.3, 0.3), _box(0, 0, 0.3, 0.3)],
        [_box(-2, 1, 0.2, 0.4), _box(-2, 0, 0.2, 0.4)],
        [NAN4, _box(-1, 3, 0.3, 0.3)],
    ]
    np.testing.assert_allclose(f.boxes, np.array(expected, np.float32), atol=1e-6)
    _same_people(f, w)


def test_flip_mirrors_pixels_about_the_image_width():
    w = _panorama_window()
    f = flip(w)
    # x -> 1000 - x, and x1 / x2 swap so that x1 < x2 stays true.
    expected = [
        [[80, 10, 110, 60], [70, 10, 100, 60]],
        [[20, 20, 50, 70], [10, 20, 40, 70]],
        [[950, 10, 980, 60], [960, 10, 990, 60]],
        [NAN4, [90, 0, 120, 50]],
    ]
    np.testing.assert_array_equal(f.boxes, np.array(expected, np.float32))
    _same_people(f, w)


def test_rotate_turns_centres_about_the_key_frame_centroid():
    w = _meters_window()
    r = rotate(w, np.pi / 2)
    # About (1, 1) by +90 degrees: (x, y) -> (2 - y, x); box sizes (half 0.2 x 0.4) kept.
    expected = [
        [_box(0, 0, 0.3, 0.3), _box(2, 0, 0.3, 0.3)],
        [_box(1, 2, 0.2, 0.4), _box(2, 2, 0.2, 0.4)],
        [NAN4, _box(-1, 1, 0.3, 0.3)],
    ]
    np.testing.assert_allclose(r.boxes, np.array(expected, np.float32), atol=1e-6)
    _same_people(r, w)
    # -90 degrees: (x, y) -> (y, 2 - x).
    np.testing.assert_allclose(rotate(w, -np.pi / 2).key_boxes[2], _box(3, 1, 0.3, 0.3), atol=1e-6)


def test_rotate_leaves_pixel_windows_alone():
    w = _panorama_window()
    assert rotate(w, 1.0) is w


def test_circular_shift_wraps_boxes_whose_centre_passes_the_seam():
    w = _panorama_window()
    s = circular_shift(w, 100.0)
    expected = [
        [[-10, 10, 20, 60], [0, 10, 30, 60]],  # centres 905, 915 + 100 pass 1000: minus 1000
        [[50, 20, 80, 70], [60, 20, 90, 70]],  # centres 965, 975 + 100: past the seam too
        [[120, 10, 150, 60], [110, 10, 140, 60]],  # centres 35, 25 + 100: plain shift
        [NAN4, [980, 0, 1010, 50]],  # centre 895 + 100 = 995: stays, reaching past the edge
    ]
    np.testing.assert_array_equal(s.boxes, np.array(expected, np.float32))
    _same_people(s, w)
    # A negative offset wraps the other way: [10, 40] - 100 = [-90, -60] -> [910, 940].
    np.testing.assert_array_equal(circular_shift(w, -100.0).key_boxes[2], [910, 10, 940, 60])


def test_circular_shift_leaves_non_panoramas_alone():
    w = _meters_window()
    assert circular_shift(w, 100.0) is w


def test_flip_twice_rotate_full_turn_and_shift_by_the_width_are_identities():
    m, p = _meters_window(), _panorama_window()
    np.testing.assert_array_equal(flip(flip(m)).boxes, m.boxes)
    np.testing.assert_array_equal(flip(flip(p)).boxes, p.boxes)
    np.testing.assert_allclose(rotate(m, 2 * np.pi).boxes, m.boxes, atol=1e-5)
    np.testing.assert_allclose(circular_shift(p, 1000.0).boxes, p.boxes, atol=1e-4)
    np.testing.assert_allclose(
        circular_shift(circular_shift(p, 317.0), 683.0).boxes, p.boxes, atol=1e-4
    )
    for out in (flip(m), flip(p), rotate(m, 2 * np.pi), circular_shift(p, 1000.0)):
        _same_people(out, m if out.units == "meters" else p)


def test_random_windows_keep_distances_presence_and_groups():
    w = random_walk_window(np.random.default_rng(3), 6, gap_rate=0.2)
    c0, c1 = w.centers[:, -1], rotate(w, 1.1).centers[:, -1]
    d0 = np.linalg.norm(c0[:, None] - c0[None], axis=-1)
    d1 = np.linalg.norm(c1[:, None] - c1[None], axis=-1)
    np.testing.assert_allclose(d0, d1, atol=1e-4)
    for out in (flip(w), rotate(w, 1.1)):
        _same_people(out, w)
    rng = np.random.default_rng(4)
    x = rng.uniform(0, 1000, (5, 1))
    boxes = (
        np.stack([x, np.full_like(x, 10), x + 30, np.full_like(x, 60)], -1)
        .repeat(3, 1)
        .astype(np.float32)
    )
    pano = TrackWindow(
        boxes=boxes,
        present=np.ones((5, 3), bool),
        person_ids=range(5),
        frames=range(3),
        image_size=(1000, 100),
        wrap=True,
    )
    np.testing.assert_allclose(
        track_distance(circular_shift(pano, 517.0)), track_distance(pano), atol=1e-5
    )


OFF = dict(flip=0.0, rotate=0.0, shift=0.0, jitter=0.0, dropout=0.0)


@pytest.mark.parametrize(
    "name, apply",
    [
        ("flip", lambda w, angle, offset: flip(w)),
        ("rotate", lambda w, angle, offset: rotate(w, angle)),
        ("shift", lambda w, angle, offset: circular_shift(w, offset)),
    ],
)
@pytest.mark.parametrize("window", [_meters_window, _panorama_window])
def test_augment_window_applies_each_switched_on_augmentation(name, apply, window):
    w = window()
    got = augment_window(w, np.random.default_rng(11), AugmentConfig(**{**OFF, name: 1.0}))
    # The draws, in augment_window's documented order: three switches, an angle, an offset.
    rng = np.random.default_rng(11)
    rng.random(3)
    angle = rng.uniform(0.0, 2.0 * np.pi)
    offset = rng.uniform(0.0, w.image_size[0]) if w.image_size is not None else 0.0
    np.testing.assert_array_equal(got.boxes, apply(w, angle, offset).boxes)
    applies = (
        name == "flip" or (name == "rotate" and w.units == "meters") or (name == "shift" and w.wrap)
    )
    assert np.array_equal(got.boxes[w.present], w.boxes[w.present]) != applies
    none = augment_window(w, np.random.default_rng(11), AugmentConfig(**OFF))
    np.testing.assert_array_equal(none.boxes, w.boxes)


def test_frame_dropout_keeps_the_key_frame_and_augment_is_seeded():
    w = random_walk_window(np.random.default_rng(5), 8, gap_rate=0.0)
    d = drop_frames(w, np.random.default_rng(0), 0.9)
    assert d.present[:, -1].all() and d.present.sum() < w.present.sum()
    assert np.isnan(d.boxes[~d.present]).all()
    np.testing.assert_array_equal(d.boxes[d.present], w.boxes[d.present])
    a = augment_window(w, np.random.default_rng(7), AugmentConfig())
    b = augment_window(w, np.random.default_rng(7), AugmentConfig())
    np.testing.assert_array_equal(a.boxes, b.boxes)
    np.testing.assert_array_equal(a.groups, w.groups)


def test_truncate_keeps_the_last_frames_and_everyone():
    w = random_walk_window(np.random.default_rng(3), 8, gap_rate=0.2)
    t = truncate(w, 3)
    assert t.T == 3 and t.n == w.n and t.key_frame == w.key_frame
    np.testing.assert_array_equal(t.frames, w.frames[-3:])
    np.testing.assert_array_equal(t.boxes, w.boxes[:, -3:])
    np.testing.assert_array_equal(t.present, w.present[:, -3:])
    np.testing.assert_array_equal(t.groups, w.groups)
    assert truncate(w, w.T) is w


def test_an_identity_switch_swaps_the_history_and_keeps_each_key_frame_person():
    w = _line_window([0.0, 1.0, 5.0], [0, 0, 1])  # 3 frames
    s = switch_identities(w, 0, 2, 2)  # tracks 0 and 2 swap frames 0 and 1
    np.testing.assert_array_equal(s.boxes[0, :2], w.boxes[2, :2])
    np.testing.assert_array_equal(s.boxes[2, :2], w.boxes[0, :2])
    np.testing.assert_array_equal(s.boxes[:, 2], w.boxes[:, 2])  # the key frame stays
    np.testing.assert_array_equal(s.boxes[1], w.boxes[1])
    np.testing.assert_array_equal(s.groups, w.groups)
    with pytest.raises(ValueError, match="1 <= frame < T"):
        switch_identities(w, 0, 2, 3)


def test_augment_switches_with_the_nearest_neighbour_and_truncates_to_two_or_more_frames():
    w = _line_window([0.0, 1.0, 5.0, 5.5], [0, 0, 1, 1])
    moved = []
    for seed in range(40):
        a = augment_window(w, np.random.default_rng(seed), AugmentConfig(**OFF, switch=1.0))
        changed = np.flatnonzero((a.boxes != w.boxes).any(axis=(1, 2)))
        moved.append(tuple(changed))
        np.testing.assert_array_equal(a.boxes[:, -1], w.boxes[:, -1])
    assert set(moved) == {(0, 1), (2, 3)}  # only nearest neighbours swap, both pairs drawn
    long = random_walk_window(np.random.default_rng(5), 8, gap_rate=0.0)
    lengths = {
        augment_window(long, np.random.default_rng(seed), AugmentConfig(**OFF, truncate=1.0)).T
        for seed in range(200)
    }
    assert lengths == set(range(2, long.T + 1))


def test_switch_and_truncate_off_draw_nothing():
    """A recipe without them trains bit for bit as before they existed: at 0 they take no
    draws from the generator; switched on they take theirs after every other augmentation."""
    w = random_walk_window(np.random.default_rng(5), 8, gap_rate=0.0)
    r1 = np.random.default_rng(9)
    augment_window(w, r1, AugmentConfig())
    r2 = np.random.default_rng(9)  # the draws of the augmentations that existed before
    r2.random(3)
    r2.uniform(0.0, 2.0 * np.pi)
    if w.image_size is not None:
        r2.uniform(0.0, w.image_size[0])
    r2.normal(0.0, 1.0, (w.n, w.T, 2))
    r2.normal(0.0, 1.0, (w.n, w.T, 2))
    r2.random(w.present.shape)
    assert r1.bit_generator.state == r2.bit_generator.state
    r3 = np.random.default_rng(9)
    on = augment_window(w, r3, AugmentConfig(switch=1e-9, truncate=1e-9))
    assert r3.bit_generator.state != r1.bit_generator.state
    plain = augment_window(w, np.random.default_rng(9), AugmentConfig())
    np.testing.assert_array_equal(on.boxes, plain.boxes)


def test_hide_people_leaves_people_out_with_their_labels_and_keeps_one():
    w = _line_window([0.0, 1.6, 5.0, 5.5], [0, 0, 1, -1])
    h = hide_people(w, np.array([0.9, 0.1, 0.5, 0.2]))  # below 0.3: hidden
    assert h.person_ids.tolist() == [0, 2]
    assert h.groups.tolist() == [0, 1]
    np.testing.assert_array_equal(h.boxes, w.boxes[[0, 2]])
    assert hide_people(w, np.full(4, 0.5)) is w  # nobody hidden
    one = hide_people(w, np.array([0.1, 0.25, 0.05, 0.2]))  # all would go: the largest stays
    assert one.person_ids.tolist() == [1]


def test_augment_hides_about_a_share_of_people_and_off_draws_nothing():
    w = _line_window(np.arange(10.0), [0] * 5 + [1] * 5)
    sizes = [
        augment_window(w, np.random.default_rng(s), AugmentConfig(**OFF, hide=1.0)).n
        for s in range(300)
    ]
    assert 6.5 < np.mean(sizes) < 7.5  # 30 % of 10 hidden on average
    again = augment_window(w, np.random.default_rng(4), AugmentConfig(**OFF, hide=1.0))
    first = augment_window(w, np.random.default_rng(4), AugmentConfig(**OFF, hide=1.0))
    np.testing.assert_array_equal(again.person_ids, first.person_ids)  # seeded
    r1, r2 = np.random.default_rng(9), np.random.default_rng(9)
    augment_window(w, r1, AugmentConfig())
    augment_window(w, r2, AugmentConfig(hide=0.0))
    assert r1.bit_generator.state == r2.bit_generator.state
    with pytest.raises(ConfigError, match="hide"):
        AugmentConfig(hide=1.5)


def test_hide_members_hides_only_larger_groups_and_keeps_two_of_each():
    w = _line_window(np.arange(9.0), [0, 0, 0, 0, 1, 1, -1, 2, 2])
    u = np.array([0.1, 0.2, 0.9, 0.05, 0.0, 0.0, 0.0, 0.1, 0.1])
    h = hide_members(w, u)
    assert h.person_ids.tolist() == [1, 2, 4, 5, 6, 7, 8]  # the four keep their two largest u
    assert h.groups.tolist() == [0, 0, 1, 1, -1, 2, 2]
    assert hide_members(w, np.full(9, 0.5)) is w
    assert hide_members(w, np.array([0.1, 0.5, 0.6, 0.7, 0, 0, 0, 0, 0])).n == 8  # one hidden
    r1, r2 = np.random.default_rng(3), np.random.default_rng(3)
    augment_window(w, r1, AugmentConfig())
    augment_window(w, r2, AugmentConfig(hide_members=0.0))
    assert r1.bit_generator.state == r2.bit_generator.state  # off: no draws
