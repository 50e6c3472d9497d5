"""The crop augmentation: the m people nearest to an anchor, labels kept, deterministic."""

import numpy as np
import pytest

from groupdet.augment import AugmentConfig, augment_window, crop_nearest
from groupdet.errors import ConfigError
from groupdet.tracks import TrackWindow


def _line_window(xs, groups, wrap=False):
    """People standing still at x = xs (meters, 0.6 m boxes; pixels 30 px wide on a wrap)."""
    xs = np.asarray(xs, np.float64)[:, None].repeat(3, 1)
    half = 15.0 if wrap else 0.3
    boxes = np.stack([xs - half, np.full_like(xs, 10.0), xs + half, np.full_like(xs, 10.0 + 2 * half)], -1)
    kw = dict(image_size=(1000, 100), wrap=True) if wrap else dict(units="meters")
    return TrackWindow(boxes=boxes.astype(np.float32), present=np.ones(xs.shape, bool),
                       person_ids=range(len(groups)), frames=range(3), groups=groups, **kw)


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
