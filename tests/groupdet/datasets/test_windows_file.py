"""Windows files (groupdet.datasets.windows): exact round trip, determinism, errors, the
``windows:`` data spec."""

from __future__ import annotations

import zipfile
from dataclasses import replace

import numpy as np
import pytest
from same_samples import assert_same_samples

from groupdet.datasets.biwi import load_biwi, ucy_scene_dir
from groupdet.datasets.spec import SPEC_FORMS, load_samples, parse_data_spec
from groupdet.datasets.windows import WINDOWS_VERSION, load_windows, save_windows, windows_files
from groupdet.errors import DataError, SpecError
from groupdet.tracks import KeyFrameBoxes, Sample, TrackWindow, key_frame_boxes


def _pixel_samples() -> list[Sample]:
    """Panorama windows with gaps, odd scores, a box across the seam, unknown groups, a
    window with nobody, and a ground truth that is not the window's people."""
    rng = np.random.default_rng(0)
    out = []
    for k, n in enumerate((3, 0, 5)):
        T = 4
        frames = np.arange(T) * 2 + 10 * k
        xy = rng.uniform(0, 3700, (n, T, 1))
        boxes = np.concatenate([xy, xy * 0 + 100, xy + 90.5, xy * 0 + 300.25], axis=2)
        if n:
            boxes[0, :, 0], boxes[0, :, 2] = 3740.0, 3790.0  # across the seam
        present = rng.random((n, T)) < 0.7
        present[:, -1] = True
        scores = rng.random((n, T)).astype(np.float32)
        w = TrackWindow(
            boxes=boxes,
            present=present,
            person_ids=np.arange(n) * 7 + k,
            frames=frames,
            groups=np.array([0, -1, 0, 1, 1][:n]),
            scores=scores,
            image_size=(3760, 480),
            wrap=True,
            units="pixels",
            fps=15.0,
            source="simcrowd",
            sequence=f"seq_{k}",
        )
        gt = KeyFrameBoxes(
            sequence=f"seq_{k}",
            key_frame=int(frames[-1]),
            boxes=rng.random((2, 4)) * 10,
            groups=[0, 0],
            scores=[1, 1],
            person_ids=[5, 6],
        )
        out.append(Sample(window=w, gt=gt))
    return out


def test_round_trip_is_exact_for_meters_and_pixels(tmp_path):
    world = load_biwi(ucy_scene_dir("zara01"))
    for name, samples in (("world", world), ("pixels", _pixel_samples()), ("none", [])):
        for compress in (True, False):
            path = tmp_path / f"{name}_{compress}.npz"
            save_windows(path, samples, compress=compress)
            assert_same_samples(samples, load_windows(path))
    # NaN marks absent boxes after the round trip, as in any window.
    back = load_windows(tmp_path / "pixels_True.npz")
    assert np.isnan(back[0].window.boxes[~back[0].window.present]).all()
    assert (
        back[1].window.n == 0
        and back[0].window.image_size == (3760.0, 480.0)
        and back[0].window.wrap
    )


def test_a_pinhole_cameras_intrinsics_survive_the_round_trip(tmp_path):
    """Written only where a window has them: a file without any is as before (no key)."""
    pinhole = []
    for k, s in enumerate(_pixel_samples()):
        w = replace(
            s.window,
            image_size=(1280, 720),
            wrap=False,
            intrinsics=None if k == 1 else (900.0, 880.0 + k, 640.0, 360.5),
        )
        pinhole.append(Sample(window=w, gt=s.gt))
    save_windows(tmp_path / "pinhole.npz", pinhole)
    back = load_windows(tmp_path / "pinhole.npz")
    assert_same_samples(pinhole, back)
    assert [s.window.intrinsics for s in back] == [
        (900.0, 880.0, 640.0, 360.5),
        None,
        (900.0, 882.0, 640.0, 360.5),
    ]
    save_windows(tmp_path / "panorama.npz", _pixel_samples())
    with zipfile.ZipFile(tmp_path / "panorama.npz") as zf:
        assert "intrinsics.npy" not in zf.namelist()


def test_files_are_deterministic_small_and_atomic(tmp_path):
    samples = load_biwi(ucy_scene_dir("zara01"))
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    save_windows(a, samples)
    save_windows(b, samples)
    assert a.read_bytes() == b.read_bytes()  # fixed zip timestamps
    raw = tmp_path / "raw.npz"
    save_windows(raw, samples, compress=False)
    assert a.stat().st_size < raw.stat().st_size
    with zipfile.ZipFile(a) as zf:
        assert {i.compress_type for i in zf.infolist()} == {zipfile.ZIP_DEFLATED}
        assert {i.date_time for i in zf.infolist()} == {
            (1980, 1, 1, 0, 0, 0)
        }  # not the clock's time
        assert "version.npy" in zf.namelist()
    assert not list(tmp_path.glob(".*.tmp"))
    # A failed write leaves the old file untouched.
    with pytest.raises(TypeError, match=r"samples\[1\]: expected a groupdet.tracks.Sample"):
        save_windows(a, [samples[0], "nope"])
    assert a.read_bytes() == b.read_bytes() and not list(tmp_path.glob(".*.tmp"))


def _rewrite(src, dst, change):
    with np.load(src) as npz:
        arrays = {k: npz[k] for k in npz.files}
    change(arrays)
    np.savez(dst, **arrays)


def test_bad_files_are_data_errors_naming_file_and_key(tmp_path):
    good = tmp_path / "good.npz"
    save_windows(good, _pixel_samples())
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip at all")
    with pytest.raises(DataError, match=rf"{junk}: not a readable windows file"):
        load_windows(junk)
    with pytest.raises(DataError, match="windows file not found"):
        load_windows(tmp_path / "missing.npz")
    cases = [
        (
            "format",
            lambda a: a.update(format=np.array("something-else")),
            r"key 'format': expected 'groupdet-windows'",
        ),
        (
            "noformat",
            lambda a: a.pop("format"),
            r"key 'format': expected 'groupdet-windows'.*no 'format' key",
        ),
        (
            "version",
            lambda a: a.update(version=np.array(WINDOWS_VERSION + 1)),
            rf"key 'version': .* version {WINDOWS_VERSION}, got {WINDOWS_VERSION + 1}",
        ),
        ("missing", lambda a: a.pop("scores"), r"key 'scores' missing"),
        (
            "short",
            lambda a: a.update(boxes=a["boxes"][:-1]),
            r"key 'boxes': expected float32\[\d+, 4\], got float32",
        ),
        (
            "dtype",
            lambda a: a.update(groups=a["groups"].astype(np.float64)),
            r"key 'groups': expected int64\[8\], got float64",
        ),
        ("count", lambda a: a.update(T=a["T"] + 1), r"key 'frames': expected int64\[15\]"),
        (
            "invalid",
            lambda a: a.update(frames=a["frames"][::-1].copy()),
            r"window 0 \(seq_0\): frames: must be strictly increasing",
        ),
    ]
    for name, change, match in cases:
        bad = tmp_path / f"{name}.npz"
        _rewrite(good, bad, change)
        with pytest.raises(DataError, match=match) as err:
            load_windows(bad)
        assert str(bad) in str(err.value)


def test_windows_data_spec_reads_a_file_or_a_folder_in_name_order(tmp_path):
    assert any(f.startswith("windows:") for f in SPEC_FORMS)
    px = _pixel_samples()
    world = load_biwi(ucy_scene_dir("zara01"))
    folder = tmp_path / "w:x"  # a colon in the path is the path's
    folder.mkdir()
    save_windows(folder / "b.npz", px)
    save_windows(folder / "a.npz", world[:3])
    (folder / "notes.txt").write_text("ignored")
    spec = parse_data_spec(f"windows:{folder}")
    assert spec.kind == "windows" and spec.path == folder and spec.name == "windows:w:x"
    assert [p.name for p in windows_files(folder)] == ["a.npz", "b.npz"]
    assert_same_samples(load_samples(f"windows:{folder}"), world[:3] + px)
    assert_same_samples(load_samples(f"windows:{folder / 'b.npz'}", key_every=1), px)
    with pytest.raises(SpecError, match="windows files hold the boxes they were written with"):
        load_samples(f"windows:{folder}", box_source="detections")
    empty = tmp_path / "empty"
    (empty / "world").mkdir(parents=True)
    save_windows(empty / "world" / "s.npz", px)
    with pytest.raises(
        DataError, match=r"holds no \*.npz windows files; its subfolders world have some"
    ):
        load_samples(f"windows:{empty}")
    with pytest.raises(DataError, match="no such windows file or folder"):
        load_samples(f"windows:{tmp_path / 'nothing'}")


def test_key_frame_boxes_of_loaded_windows_match(tmp_path):
    samples = load_biwi(ucy_scene_dir("zara02"))[:5]
    save_windows(tmp_path / "z.npz", samples)
    for s in load_windows(tmp_path / "z.npz"):
        kb = key_frame_boxes(s.window)
        assert (
            kb.boxes.tobytes() == s.gt.boxes.tobytes()
            and kb.groups.tolist() == s.gt.groups.tolist()
        )
