"""JRDB toolkit exchange files and the ``groupdet jrdb-eval`` command."""

from __future__ import annotations

import json

import numpy as np
import pytest

from groupdet.cli import main
from groupdet.datasets.jrdb.toolkit import ACTION_ID, read_toolkit_file, write_toolkit_files
from groupdet.errors import DataError
from groupdet.metrics.jrdb import jrdb_group_ap
from groupdet.tracks import KeyFrameBoxes


def kfb(seq, kf, boxes, groups, scores=None) -> KeyFrameBoxes:
    boxes = np.asarray(boxes, np.float32)
    n = boxes.shape[0]
    return KeyFrameBoxes(
        seq, kf, boxes, groups, np.ones(n) if scores is None else scores, np.full(n, -1)
    )


def example():
    boxes = [[10, 20, 60, 200], [100, 20, 150, 200], [300.25, 10, 350.5, 190]]
    gt = [kfb("b-seq", 15, boxes, [0, 0, 3]), kfb("a-seq", 30, boxes[:2], [2, 7])]
    det = [
        kfb("b-seq", 15, boxes, [4, 4, 4], scores=[0.9, 0.8, 0.7]),
        kfb("a-seq", 30, boxes[:2], [1, 2], scores=[0.6, 0.55]),
    ]
    return gt, det


def test_write_read_round_trip(tmp_path):
    gt, det = example()
    gt_path, det_path = write_toolkit_files(tmp_path / "out", gt, det)
    assert gt_path.name == "gt_group.txt" and det_path.name == "det_group.txt"
    lines = gt_path.read_text().splitlines()
    # seq_id = index in the sorted names: a-seq -> 0 first, b-seq -> 1; group ids written + 1
    assert lines[0] == f"0 30 10 20 60 200 3 {ACTION_ID} 0"
    assert lines[-1] == f"1 15 300.25 10 350.5 190 4 {ACTION_ID} 0"
    back_gt = read_toolkit_file(gt_path, "gt")
    back_det = read_toolkit_file(det_path, "det")
    assert [(f.sequence, f.key_frame) for f in back_det] == [("0", 30), ("1", 15)]
    np.testing.assert_array_equal(back_det[1].boxes, det[0].boxes)
    np.testing.assert_array_equal(back_det[1].scores, det[0].scores)
    np.testing.assert_array_equal(back_gt[1].groups, [1, 1, 4])
    assert np.all(back_gt[0].scores == 1.0)
    # Scoring the files equals scoring the records.
    assert jrdb_group_ap(back_gt, back_det).as_dict() == jrdb_group_ap(gt, det).as_dict()


def test_sequences_argument_fixes_seq_ids_and_clipping(tmp_path):
    gt = [kfb("s2", 15, [[3700, 0, 3800, 100], [-20, 0, -5, 100]], [0, 1])]
    gt_path, det_path = write_toolkit_files(
        tmp_path, gt, [], sequences=["s3", "s1", "s2"], image_width=3760
    )
    # x clipped to the panorama; the box fully left of x = 0 is dropped (x2 <= x1)
    assert gt_path.read_text() == f"1 15 3700 0 3760 100 1 {ACTION_ID} 0\n"
    assert det_path.read_text() == ""
    with pytest.raises(ValueError, match="not in the sequence list"):
        write_toolkit_files(tmp_path, gt, [], sequences=["other"])


@pytest.mark.parametrize(
    "text, message",
    [
        ("", "empty file"),
        ("\n\n", "empty file"),
        ("0 15 1 2 3 4 1 1\n", "line 1: expected 9 space-separated columns"),
        (
            "0 15 1 2 3 4 1 1 1\n0 15 1 2 x 4 1 1 1\n",
            "line 2, column 5 (x2): expected a number, got 'x'",
        ),
        ("0 15 1 2 3 4 1 1 nan\n", "line 1, column 9 (score): expected a finite number"),
        ("0 15.5 1 2 3 4 1 1 1\n", "line 1, column 2 (keyframe): expected an integer"),
        ("0 15 1 2 3 4 -2 1 1\n", "line 1, column 7 (group_id): expected a non-negative integer"),
    ],
)
def test_malformed_files(tmp_path, text, message):
    path = tmp_path / "det_group.txt"
    path.write_text(text)
    with pytest.raises(DataError) as info:
        read_toolkit_file(path, "det")
    assert message in str(info.value)
    assert str(path) in str(info.value)


def test_crlf_and_degenerate_rows_are_read(tmp_path):
    path = tmp_path / "gt_group.txt"
    path.write_bytes(b"0 15 1 2 3 4 1 1 0\r\n0 15 5 2 5 4 1 1 0\r\n")
    (frame,) = read_toolkit_file(path, "gt")
    assert len(frame) == 2  # kept here; the metric drops the zero-width box


def run_cli(args, capsys):
    code = main(["jrdb-eval", *args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_good_files(tmp_path, capsys):
    gt, det = example()
    gt_path, det_path = write_toolkit_files(tmp_path, gt, det)
    out_json = tmp_path / "scores.json"
    code, out, _ = run_cli(
        ["--gt", str(gt_path), "--det", str(det_path), "--json", str(out_json)], capsys
    )
    assert code == 0
    assert "G5+" in out and "mAP" in out
    expect = jrdb_group_ap(
        read_toolkit_file(gt_path, "gt"), read_toolkit_file(det_path, "det")
    ).as_dict()
    assert json.loads(out_json.read_text()) == expect
    # Frame 15: pair grouped with the singleton -> pair right, singleton dropped; frame 30:
    # two singletons right. G1 = 2 of 3, G2 = 2 of 2.
    assert expect["G1"] == pytest.approx(2 / 3) and expect["G2"] == 1.0
    assert "66.7" in out and "100.0" in out
    code, out, _ = run_cli(["--gt", str(gt_path), "--det", str(det_path), "--single-bin"], capsys)
    assert code == 0 and "all" in out and "80.0" in out


def test_cli_malformed_file_writes_nothing(tmp_path, capsys):
    gt, det = example()
    gt_path, det_path = write_toolkit_files(tmp_path, gt, det)
    det_path.write_text(det_path.read_text() + "0 30 1 2 3\n")
    out_json = tmp_path / "scores.json"
    code, _, err = run_cli(
        ["--gt", str(gt_path), "--det", str(det_path), "--json", str(out_json)], capsys
    )
    assert code == 2
    assert "line 6, column" not in err and "line 6: expected 9" in err
    assert len(err.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "det_group.txt",
        "gt_group.txt",
    ]  # no JSON, no temp file


def test_cli_all_fp_key_frame(tmp_path, capsys):
    (tmp_path / "gt.txt").write_text("0 15 0 0 50 100 1 1 0\n0 15 100 0 150 100 1 1 0\n")
    # key frame 15: nothing overlaps; key frame 30 has no GT at all
    (tmp_path / "det.txt").write_text("0 15 1000 0 1050 100 1 1 0.9\n0 30 0 0 50 100 1 1 0.8\n")
    out_json = tmp_path / "s.json"
    code, out, _ = run_cli(
        [
            "--gt",
            str(tmp_path / "gt.txt"),
            "--det",
            str(tmp_path / "det.txt"),
            "--json",
            str(out_json),
        ],
        capsys,
    )
    assert code == 0
    assert json.loads(out_json.read_text()) == {
        "G1": None,
        "G2": 0.0,
        "G3": None,
        "G4": None,
        "G5+": None,
        "mAP": 0.0,
    }
