"""ETH/UCY scene folders: the bundled UCY statistics, windows, boxes, groups and errors."""

from pathlib import Path

import numpy as np
import pytest

from groupdet.datasets.biwi import (
    UCY_DIR,
    UCY_SCENES,
    annotation_step,
    default_homography,
    load_biwi,
    read_groups,
    read_obsmat,
    scene_statistics,
    ucy_scene_dir,
    world_to_image,
)
from groupdet.errors import DataError

# The statistics table of groupdet/data/ucy/README.md (after merging overlapping lines).
README_TABLE = {
    "zara01": (148, 45, {2: 36, 3: 7, 4: 1, 5: 1}, 46, 5.8, 0.99),
    "zara02": (204, 58, {2: 52, 3: 6}, 82, 9.1, 0.78),
    "students03": (428, 101, {2: 79, 3: 14, 4: 7, 6: 1}, 194, 40.5, 0.81),
}


@pytest.mark.parametrize("scene", UCY_SCENES)
def test_statistics_table_of_the_readme(scene):
    people, groups, sizes, alone, per_step, median = README_TABLE[scene]
    st = scene_statistics(ucy_scene_dir(scene))
    assert st["people"] == people
    assert st["groups"] == groups
    assert st["group_sizes"] == sizes
    assert st["alone"] == alone
    assert round(st["mean_people_per_step"], 1) == per_step
    assert round(st["median_group_distance_m"], 2) == median


def test_bundled_scenes_with_credit():
    assert "Crowds by Example" in (UCY_DIR / "README.md").read_text()
    for scene in UCY_SCENES:
        assert {p.name for p in (UCY_DIR / scene).iterdir()} >= {
            "obsmat.txt",
            "groups.txt",
            "H.txt",
        }
    assert default_homography(UCY_DIR / "zara01").name == "H.txt"
    assert default_homography(UCY_DIR / "zara02").name == "H-old.txt"
    assert default_homography(UCY_DIR / "students03").name == "H-old.txt"


def test_students03_groups_quirks():
    groups = read_groups(UCY_DIR / "students03" / "groups.txt")
    # The "103" header line is no group; 103 is a person id of another line.
    assert [103] not in groups
    assert sum(103 in g for g in groups) == 1
    # Lines "6 18 421 422 423 425" and "421 422" merge; 121 is on two lines too.
    assert [6, 18, 421, 422, 423, 425] in groups
    assert sum(121 in g for g in groups) == 1
    assert all(len(g) == len(set(g)) >= 2 for g in groups)


def _write_scene(d: Path, rows, groups_text: str, H=None):
    d.mkdir(parents=True, exist_ok=True)
    lines = [" ".join(f"{v:.6e}" for v in (f, i, x, 0.0, y, 0.0, 0.0, 0.0)) for f, i, x, y in rows]
    (d / "obsmat.txt").write_text("\n".join(lines) + "\n")
    (d / "groups.txt").write_text(groups_text)
    if H is not None:
        np.savetxt(d / "H.txt", H)
    return d


def _toy_scene(tmp_path):
    # Frames every 10 video frames from 5: steps 0..19. Person 1 everywhere, 2 with a gap at
    # steps 10-11, 3 from step 12, 4 only at step 19, 5 leaves after step 13.
    rows = []
    for s in range(20):
        f = 5 + 10 * s
        rows.append((f, 1, 0.1 * s, 1.0))
        if not 10 <= s <= 11:
            rows.append((f, 2, 0.1 * s, 2.0))
        if s >= 12:
            rows.append((f, 3, 5.0, 0.2 * s))
        if s == 19:
            rows.append((f, 4, -1.0, -1.0))
        if s <= 13:
            rows.append((f, 5, 3.0, 3.0))
    # header, a group 1-2, group 3-5 (5 absent at the late key frames), repeated id, blank line
    groups = "2\n1 2 2\n\n3 5\n"
    return _write_scene(tmp_path / "toy", rows, groups)


def test_windows_of_a_hand_built_scene(tmp_path):
    samples = load_biwi(_toy_scene(tmp_path))
    # 20 steps, windows of 15 steps: key steps 14 and 19.
    assert [s.window.key_frame for s in samples] == [5 + 10 * 14, 5 + 10 * 19]
    w = samples[0].window
    assert w.frames.tolist() == [5 + 10 * s for s in range(0, 15)]
    assert w.person_ids.tolist() == [1, 2, 3]  # 5 left after step 13, 4 comes at 19
    assert w.present[0].all()
    assert w.present[1].tolist() == [s not in (10, 11) for s in range(15)]
    assert w.present[2].tolist() == [s >= 12 for s in range(15)]
    assert np.isnan(w.boxes[1, 10]).all()
    # 1 and 2 together; 3's partner 5 is absent at the key frame: alone.
    assert w.groups[0] == w.groups[1] != w.groups[2]
    assert w.units == "meters" and w.image_size is None and not w.wrap and w.fps == 25.0
    assert w.source == "biwi" and w.sequence == "toy"
    # 0.6 m square centred on the position (person 1 at step 14: (1.4, 1.0)).
    np.testing.assert_allclose(w.boxes[0, -1], [1.1, 0.7, 1.7, 1.3], atol=1e-6)
    w2 = samples[1].window
    assert w2.frames.tolist() == [5 + 10 * s for s in range(5, 20)]
    assert w2.person_ids.tolist() == [1, 2, 3, 4]
    assert len(set(w2.groups.tolist())) == 3
    gt = samples[1].gt
    assert gt.person_ids.tolist() == [1, 2, 3, 4] and gt.key_frame == w2.key_frame
    np.testing.assert_array_equal(gt.groups, w2.groups)
    np.testing.assert_array_equal(gt.boxes, w2.key_boxes)
    # Other window parameters.
    short = load_biwi(tmp_path / "toy", window_steps=3, key_every=4)
    assert [s.window.key_frame for s in short] == [5 + 10 * s for s in (2, 6, 10, 14, 18)]
    assert all(s.window.T == 3 for s in short)


def _irregular_scene(tmp_path):
    """Annotated every 6 video frames, with three irregular gaps (395, 112 and 54 frames, the
    first an empty stretch of the scene) and one frame off the grid (+2)."""
    frames, f = [], 0
    for k in range(60):
        frames.append(f)
        f += {20: 395, 35: 112, 50: 54}.get(k, 6)
    frames[10] += 2  # off the grid: snaps to its step
    rows = []
    for f in frames:
        rows.append((f, 1, 0.01 * f, 1.0))
        rows.append((f, 2, 0.01 * f, 1.7))
        rows.append((f, 3, 5.0, 0.01 * f))
    return _write_scene(tmp_path / "irregular", rows, "1 2\n"), frames


def test_irregular_gaps_keep_the_annotation_step(tmp_path):
    scene, frames = _irregular_scene(tmp_path)
    obs = read_obsmat(scene / "obsmat.txt")
    # The gcd of the gaps is 1 (6, 8, 4, 395, ...); the annotation step is the common gap.
    assert int(np.gcd.reduce(np.diff(frames))) == 1
    assert obs.frame_step == 6 and obs.fps == 15.0
    assert obs.steps[obs.frames == frames[10]].tolist() == [10, 10, 10]  # 62 -> step 10 (60)
    samples = load_biwi(scene)
    span = (15 - 1) * 6  # every window spans 15 annotation steps = 84 video frames = 5.6 s
    assert all(int(s.window.frames[-1] - s.window.frames[0]) == span for s in samples)
    # Windows lie on the grid from the first frame; key frames inside the empty stretch of
    # the 395-frame gap (and its neighbours) have nobody annotated and are not windows.
    grid_keys = range(14, (frames[-1] - frames[0]) // 6 + 1, 5)
    annotated = {(f - frames[0] + 3) // 6 for f in frames}
    expected = [frames[0] + 6 * k for k in grid_keys if k in annotated]
    assert [s.window.key_frame for s in samples] == expected
    assert len(expected) < len(grid_keys) and all(s.window.n == 3 for s in samples)
    # The off-grid row sits at its snapped step of the window grid.
    w = next(s.window for s in samples if s.window.frames[0] <= 60 <= s.window.frames[-1])
    t = int(np.flatnonzero(w.frames == 60)[0])
    assert w.present[:, t].all()
    np.testing.assert_allclose(w.boxes[0, t, [0, 2]], [0.62 - 0.3, 0.62 + 0.3], atol=1e-5)


def test_annotation_step_rule():
    assert annotation_step([0, 10, 20, 30, 433]) == 10
    assert annotation_step([5]) == 1
    assert annotation_step([0, 4, 8, 14, 20]) == 4  # 4 and 6 twice each: the smaller
    assert annotation_step([0, 0, 7, 7, 14]) == 7  # repeated frames count once


def test_two_rows_snapped_onto_one_step_keep_the_nearer(tmp_path):
    rows = [(f, 1, float(f), 0.0) for f in range(0, 100, 10)] + [(53, 1, 99.0, 0.0)]
    obs = read_obsmat(_write_scene(tmp_path / "snap", rows, "").joinpath("obsmat.txt"))
    assert obs.frame_step == 10 and obs.frames.tolist() == list(range(0, 100, 10))
    assert obs.positions[5, 0] == 50.0  # frame 50 is on the grid; 53 (also step 5) is dropped


def test_window_groups_match_the_group_file():
    scene = ucy_scene_dir("zara01")
    groups = read_groups(scene / "groups.txt")
    group_of = {p: k for k, g in enumerate(groups) for p in g}
    samples = load_biwi(scene)
    # 178 key frames (901 steps, the first key frame at step 14, one every 5); 7 have nobody.
    assert len(samples) == (901 - 14 + 4) // 5 - 7 and all(s.window.n > 0 for s in samples)
    checked = 0
    for s in samples:
        ids, labels = s.window.person_ids.tolist(), s.window.groups.tolist()
        for a in range(len(ids)):
            for b in range(a + 1, len(ids)):
                same = ids[a] in group_of and group_of.get(ids[a]) == group_of.get(ids[b])
                assert (labels[a] == labels[b]) == same
                checked += same
    assert checked > 100


def test_image_mode_projects_with_row_col_order(tmp_path):
    # H maps (row, col, 1) -> world (x, y, 1): x = 0.01 row, y = 0.02 col + 1.
    H = np.array([[0.01, 0.0, 0.0], [0.0, 0.02, 1.0], [0.0, 0.0, 1.0]])
    rows = [(10 * s, 1, 1.0, 2.0) for s in range(15)]
    d = _write_scene(tmp_path / "img", rows, "", H=H)
    np.testing.assert_allclose(world_to_image(H, [1.0, 2.0]), [50.0, 100.0])  # (x=col, y=row)
    (s,) = load_biwi(d, mode="image", image_size=(640, 480))
    # Footprint x in [0.7, 1.3] -> rows 70..130; y in [1.7, 2.3] -> cols 35..65.
    np.testing.assert_allclose(s.window.boxes[0, -1], [35, 70, 65, 130], atol=1e-3)
    assert s.window.units == "pixels" and s.window.image_size == (640.0, 480.0)
    (tall,) = load_biwi(d, mode="image", body_height=1.7)
    scale = np.sqrt(30 * 60) / 0.6  # px per meter at the person
    np.testing.assert_allclose(tall.window.boxes[0, -1], [35, 70 - 1.7 * scale, 65, 130], atol=1e-3)


def test_homography_choice_on_zara02():
    scene = ucy_scene_dir("zara02")
    default = load_biwi(scene, mode="image")
    old = load_biwi(scene, mode="image", homography="H-old.txt")
    wrong = load_biwi(scene, mode="image", homography=scene / "H.txt")
    np.testing.assert_array_equal(default[40].window.boxes, old[40].window.boxes)
    c = np.concatenate([s.window.centers[:, -1] for s in default])
    assert np.mean((c[:, 0] >= 0) & (c[:, 0] <= 720) & (c[:, 1] >= 0) & (c[:, 1] <= 576)) > 0.97
    cw = np.concatenate([s.window.centers[:, -1] for s in wrong])
    assert np.mean(cw[:, 0] < 0) > 0.9  # zara02's H.txt is zara01's matrix
    with pytest.raises(DataError, match="homography file not found"):
        load_biwi(scene, mode="image", homography="H-missing.txt")


def test_read_groups_merging_and_known_ids(tmp_path):
    p = tmp_path / "groups.txt"
    p.write_text("7\n\n1 2\n3 4 4\n2 5\n9 10\n11\n")
    assert read_groups(p) == [[1, 2, 5], [3, 4], [9, 10]]
    assert read_groups(p, known_ids=[1, 2, 3, 4, 5, 9]) == [[1, 2, 5], [3, 4]]
    p.write_text("1 2\n2 x\n")
    with pytest.raises(DataError, match=r"groups.txt: line 2: .*'x'"):
        read_groups(p)


def test_read_obsmat_record():
    obs = read_obsmat(ucy_scene_dir("zara02") / "obsmat.txt")
    assert len(obs) == 9537 and obs.frame_step == 10 and obs.fps == 25.0
    assert obs.positions.shape == (9537, 2) and obs.velocities.shape == (9537, 2)
    assert obs.frames[0] == 7 and obs.ids.size == 204
    assert np.all(np.diff(obs.frames) >= 0)
    np.testing.assert_allclose(obs.positions[obs.person_ids == 1][0], [-2.647565, 5.080180])


@pytest.mark.parametrize(
    "line, match",
    [
        ("1 2 3 4 5 6 7", r"line 2: expected 8 .*columns.*got 7"),
        ("11 2 abc 0 1 0 0 0", r"line 2: column 3 \(pos_x\): expected a number, got 'abc'"),
        ("11 2 nan 0 1 0 0 0", r"line 2: column 3 \(pos_x\): expected a finite number"),
        ("11.5 2 1 0 1 0 0 0", r"line 2: column 1 \(frame\): expected a non-negative integer"),
        ("1 1 1 0 1 0 0 0", r"line 2: person 1 appears twice at frame 1 \(also on line 1\)"),
    ],
)
def test_malformed_obsmat(tmp_path, line, match):
    d = tmp_path / "bad"
    d.mkdir()
    (d / "obsmat.txt").write_text("1 1 0 0 0 0 0 0\n" + line + "\n")
    (d / "groups.txt").write_text("")
    with pytest.raises(DataError, match=match) as exc:
        load_biwi(d)
    assert str(d / "obsmat.txt") in str(exc.value)


def test_scene_without_groups(tmp_path):
    d = tmp_path / "nogroups"
    d.mkdir()
    (d / "obsmat.txt").write_text("1 1 0 0 0 0 0 0\n")
    with pytest.raises(DataError, match="missing groups.txt"):
        load_biwi(d)
    with pytest.raises(DataError, match="missing groups.txt"):
        scene_statistics(d)
    with pytest.raises(DataError, match="not a scene folder"):
        load_biwi(tmp_path / "nowhere")
