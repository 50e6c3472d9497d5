"""Comparing lists of samples bit for bit (windows files, in-memory and file readers)."""

from __future__ import annotations

from groupdet.tracks import Sample

WINDOW_FIELDS = ("boxes", "present", "person_ids", "frames", "groups", "scores")
SCALAR_FIELDS = (
    "image_size",
    "wrap",
    "units",
    "fps",
    "source",
    "sequence",
    "key_frame",
    "intrinsics",
)
GT_FIELDS = ("boxes", "groups", "scores", "person_ids")


def assert_same_samples(a: list[Sample], b: list[Sample]) -> None:
    """Bit for bit: every array's dtype, shape and bytes (NaN included), every scalar."""
    assert len(a) == len(b)
    for k, (x, y) in enumerate(zip(a, b)):
        for f in WINDOW_FIELDS:
            u, v = getattr(x.window, f), getattr(y.window, f)
            assert u.dtype == v.dtype and u.shape == v.shape and u.tobytes() == v.tobytes(), (k, f)
        for f in SCALAR_FIELDS:
            assert getattr(x.window, f) == getattr(y.window, f), (k, f)
        for f in GT_FIELDS:
            u, v = getattr(x.gt, f), getattr(y.gt, f)
            assert u.dtype == v.dtype and u.shape == v.shape and u.tobytes() == v.tobytes(), (
                k,
                "gt",
                f,
            )
        assert (x.gt.sequence, x.gt.key_frame) == (y.gt.sequence, y.gt.key_frame)
