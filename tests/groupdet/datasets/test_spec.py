"""Data specs: parsing (colons in paths), bundled UCY scenes, JRDB roots and errors."""

import json
from pathlib import Path

import numpy as np
import pytest

from groupdet.datasets.biwi import UCY_DIR, load_biwi
from groupdet.datasets.jrdb import label_path
from groupdet.datasets.spec import (
    DataSpec,
    WeightedSpec,
    load_samples,
    parse_data_spec,
    parse_weighted_spec,
)
from groupdet.errors import ConfigError, SpecError


@pytest.mark.parametrize(
    "spec, kind, path, split, mode, hfile",
    [
        ("jrdb:/data/jrdb", "jrdb", "/data/jrdb", "all", "image", None),
        ("jrdb:/data/jrdb:val", "jrdb", "/data/jrdb", "val", "image", None),
        ("jrdb:/mnt/a:b/jrdb:test", "jrdb", "/mnt/a:b/jrdb", "test", "image", None),
        ("jrdb:/mnt/a:b/jrdb", "jrdb", "/mnt/a:b/jrdb", "all", "image", None),
        ("jrdb:runs/sim:train", "jrdb", "runs/sim", "train", "image", None),
        ("jrdb:runs/sim:ground", "jrdb", "runs/sim", "all", "ground", None),
        ("jrdb:/mnt/a:b/jrdb:val:ground", "jrdb", "/mnt/a:b/jrdb", "val", "ground", None),
        ("biwi:/d/eth", "biwi", "/d/eth", "all", "world", None),
        ("biwi:/d/eth:world", "biwi", "/d/eth", "all", "world", None),
        ("biwi:/d/x:y/hotel:image", "biwi", "/d/x:y/hotel", "all", "image", None),
        ("biwi:/d/hotel:image=H.txt", "biwi", "/d/hotel", "all", "image", "H.txt"),
        ("biwi:/d/hotel:image=/h:1/H.txt", "biwi", "/d/hotel", "all", "image", "/h:1/H.txt"),
        ("ucy:zara01", "ucy", str(UCY_DIR / "zara01"), "all", "world", None),
        ("ucy:students03:image", "ucy", str(UCY_DIR / "students03"), "all", "image", None),
        ("ucy:zara02:image=H.txt", "ucy", str(UCY_DIR / "zara02"), "all", "image", "H.txt"),
    ],
)
def test_parse(spec, kind, path, split, mode, hfile):
    p = parse_data_spec(spec)
    assert isinstance(p, DataSpec) and p.text == spec
    assert (p.kind, p.path, p.split, p.mode, p.homography) == (kind, Path(path), split, mode, hfile)


@pytest.mark.parametrize(
    "spec, match",
    [
        ("zara01", r"expected PREFIX:.*jrdb:ROOT.*biwi:SCENE_DIR.*ucy:SCENE"),
        ("eth:/d/eth", r"unknown prefix 'eth'.*jrdb:ROOT\[:all\|train\|val\|test\].*biwi:.*ucy:"),
        ("ucy:zara03", r"unknown UCY scene 'zara03'; bundled scenes: zara01, zara02, students03"),
        ("ucy:", r"nothing after 'ucy'"),
        ("biwi:/d:world=H.txt", r"=HFILE\) goes with image mode"),
    ],
)
def test_parse_errors(spec, match):
    with pytest.raises(SpecError, match=match):
        parse_data_spec(spec)


def test_load_bundled_ucy():
    samples = load_samples("ucy:zara01")
    assert len(samples) == 171 and all(s.window.units == "meters" for s in samples)
    assert samples[0].window.sequence == "zara01"
    image = load_samples("ucy:students03:image")
    ref = load_biwi(UCY_DIR / "students03", mode="image", homography="H-old.txt")
    np.testing.assert_array_equal(image[7].window.boxes, ref[7].window.boxes)
    assert image[7].window.image_size == (720.0, 576.0)
    with pytest.raises(SpecError, match="ETH/UCY scenes have none"):
        load_samples("ucy:zara01", box_source="detections")
    with pytest.raises(
        ConfigError, match="box_source: expected one of 'gt', 'detections', got 'tracker'"
    ):
        load_samples("ucy:zara01", box_source="tracker")
    with pytest.raises(ConfigError, match="key_every: expected an integer >= 1, got 0"):
        load_samples("ucy:zara01", key_every=0)
    dense = load_samples("ucy:zara01", key_every=1)
    ref = load_biwi(UCY_DIR / "zara01", key_every=1)
    assert len(dense) == len(ref) > 4 * len(samples)
    assert [s.window.key_frame for s in dense] == [s.window.key_frame for s in ref]


@pytest.mark.parametrize(
    "text, spec, weight",
    [
        ("ucy:zara01", "ucy:zara01", 1.0),
        ("ucy:zara01@2", "ucy:zara01", 2.0),
        ("ucy:zara01@0.5", "ucy:zara01", 0.5),
        ("jrdb:/data/a@b", "jrdb:/data/a@b", 1.0),
        ("jrdb:/data/a@b@3", "jrdb:/data/a@b", 3.0),
        ("@2", "@2", 1.0),
    ],
)
def test_parse_weighted_spec(text, spec, weight):
    assert parse_weighted_spec(text) == WeightedSpec(spec, weight)


@pytest.mark.parametrize("text", ["ucy:zara01@0", "ucy:zara01@-1", "ucy:zara01@nan"])
def test_parse_weighted_spec_rejects_non_positive_weights(text):
    with pytest.raises(SpecError, match=r"weight after '@': expected a number > 0"):
        parse_weighted_spec(text)


def test_load_jrdb_root_with_colon_in_path(tmp_path):
    root = tmp_path / "sim:run"
    entry = {
        "label_id": "pedestrian:1", "box": [10, 10, 20, 40],
        "attributes": {"occlusion": "Fully_visible", "truncated": "false", "no_eval": False},
        "social_group": {"cluster_ID": 1, "cluster_stat": 1},
    }  # fmt: skip
    p = label_path(root, "seq")
    p.parent.mkdir(parents=True)
    p.write_text(json.dumps({"labels": {f"{f:06d}.jpg": [entry] for f in range(31)}}))
    samples = load_samples(f"jrdb:{root}")
    assert [s.window.key_frame for s in samples] == [15, 30]
    assert samples[0].window.source == "jrdb"
