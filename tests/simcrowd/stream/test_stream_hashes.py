"""The ``sim:`` stream's windows, pinned bit for bit: a digest of every array and scalar of
every window and ground truth, for small specs over both views, shipped scenarios and
families, non-default key-frame spacing and warm-up, training and validation draws, 1 and 2
workers. Detectors are trained on this stream, so a change that speeds it up must keep
these digests; a change that means to alter the windows updates them on purpose.

``python tests/simcrowd/stream/test_stream_hashes.py [SPEC ...]`` prints the digests of the
pinned specs (or of the given ones, training draw seed 0, epoch 0).
"""

from __future__ import annotations

import dataclasses
import hashlib
import sys

import numpy as np
import pytest

from groupdet.datasets.spec import parse_data_spec

#: (spec, role, seed, epoch) -> digest of the draw (on main at cddcd00, this machine's numpy).
PINNED: dict[tuple[str, str, int, int], str] = {
    ("sim:campus,plaza?windows=8&per_scene=4", "train", 0, 0): "641f3f13b0f9f4ec2bf0",
    ("sim:campus,plaza?windows=8&per_scene=4", "train", 3, 1): "b07f1133d540374b9c92",
    ("sim:campus,plaza?windows=8&per_scene=4", "val", 0, 0): "b42b93f4438158b192da",
    ("sim:campus?windows=12&per_scene=3&view=camera", "train", 0, 0): "7413747c0ca7cbce0a2d",
    ("sim:shipped?windows=32&view=world", "train", 0, 0): "a046cb9342b69ccc73b7",
    ("sim:shipped?windows=32&per_scene=2&view=camera", "train", 0, 0): "a047140327cb8f17c254",
    ("sim:families?windows=32&per_scene=2&view=both", "train", 0, 0): "70fcd42b19cf8f14f4bd",
    (
        "sim:shipped?windows=16&per_scene=2&noise=random&randomize=0.5",
        "train",
        0,
        0,
    ): "2fdfc7f32e22b7c52823",
    (
        "sim:family:crossing,dense,occluded,join_leave?windows=12&per_scene=3"
        "&every=1.2&warmup=0.5&view=both",
        "train",
        0,
        0,
    ): "41bfe1b08fc0212a76e2",
    (
        "sim:queue,station?windows=12&per_scene=6&every=0.4&warmup=0&view=camera&noise=clean+harsh",
        "train",
        0,
        0,
    ): "6773b2123fde13c55a29",
    (
        "sim:shipped?windows=12&per_scene=6&every=1&warmup=0&view=world",
        "train",
        0,
        0,
    ): "92461a021982eccc3e7f",
    (
        "sim:shipped,families?windows=24&per_scene=3&view=both&randomize=0&noise=jrdb-like"
        "&every=3&warmup=4",
        "train",
        0,
        0,
    ): "c629adb5ef9d92748f0b",
    # the pinhole camera in the panoramas' place (log E79; pinned when the option was added)
    (
        "sim:families?windows=8&per_scene=2&view=camera&camera=pinhole",
        "train",
        0,
        0,
    ): "b0b9736b4d6495902a05",
}

#: Window fields added after the digests were pinned; left out of a digest where unset, so
#: the pinned digests still say the windows are bit for bit those of ``cddcd00``.
LATER_FIELDS = ("intrinsics",)

#: Specs that run with ``workers=2`` too (the same digest expected).
TWO_WORKERS = (
    "sim:families?windows=32&per_scene=2&view=both",
    "sim:shipped,families?windows=24&per_scene=3&view=both&randomize=0&noise=jrdb-like"
    "&every=3&warmup=4",
)


def _feed(h, value) -> None:
    if isinstance(value, np.ndarray):
        h.update(f"{value.dtype.str}{value.shape}".encode())
        h.update(np.ascontiguousarray(value).tobytes())
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        h.update(type(value).__name__.encode())
        for f in dataclasses.fields(value):
            if f.name in LATER_FIELDS and getattr(value, f.name) is None:
                continue  # a field added after the digests were pinned, unset: as before it
            h.update(f.name.encode())
            _feed(h, getattr(value, f.name))
    else:
        h.update(repr(value).encode())


def draw_digest(spec: str, role: str = "train", seed: int = 0, epoch: int = 0) -> str:
    """The digest of one draw: its length and every field of every sample, in order."""
    samples = parse_data_spec(spec).source.samples(role, seed=seed, epoch=epoch)
    return _digest(samples)[:20]


@pytest.mark.parametrize("key", list(PINNED), ids=lambda k: f"{k[0]}|{k[1]}|{k[2]}|{k[3]}")
def test_the_stream_makes_the_pinned_windows(key):
    spec, role, seed, epoch = key
    assert draw_digest(spec, role, seed, epoch) == PINNED[key]


@pytest.mark.parametrize("key", [k for k in PINNED if k[0] in TWO_WORKERS], ids=lambda k: k[0])
def test_two_workers_make_the_pinned_windows(key):
    spec, role, seed, epoch = key
    assert draw_digest(spec + "&workers=2", role, seed, epoch) == PINNED[key]


def test_scenes_simulated_together_make_each_scenes_windows_alone():
    from simcrowd.datasets.stream import run_scene, run_scenes

    src = parse_data_spec("sim:shipped,families?windows=14&per_scene=2&view=both").source
    jobs = src.jobs("train", seed=5)
    together = run_scenes(jobs)
    assert len(together) == len(jobs) == 7
    for job, got in zip(jobs, together):
        alone = run_scene(job)
        assert _digest(got) == _digest(alone)


def _digest(samples) -> str:
    h = hashlib.sha256(str(len(samples)).encode())
    for s in samples:
        _feed(h, s)
    return h.hexdigest()


if __name__ == "__main__":
    keys = [(s, "train", 0, 0) for s in sys.argv[1:]] or list(PINNED)
    for key in keys:
        print(f"    {key!r}: {draw_digest(*key)!r},", flush=True)
