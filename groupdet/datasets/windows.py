"""Windows files: many :class:`~groupdet.tracks.Sample` s in one compact ``.npz``.

A training set of thousands of simulated sequences is too big as JRDB label JSON (about
25 MB per 120 s sequence) and slow to cut into windows again at every run. A windows file
holds the windows themselves, already cut: :func:`save_windows` writes a list of samples,
:func:`load_windows` reads them back bit for bit (every array, NaN included, has the bytes
it had). A recipe's ``data.train: [windows:PATH]`` and ``groupdet eval --data windows:PATH``
read them (:mod:`groupdet.datasets.spec`); ``simcrowd generate --formats windows`` writes
them.

The file is a NumPy ``.npz`` archive (a zip of ``.npy`` arrays, deflate-compressed or
stored), written atomically (:mod:`groupdet.fileio`) and deterministically (fixed zip
timestamps: the same samples give the same bytes). All windows' arrays are concatenated;
per-window counts give the offsets. With W windows, window w having ``n_w`` people,
``T_w`` frames, ``P_w`` present boxes and ``m_w`` ground-truth boxes:

==================  =====================  =================================================
key                 dtype, shape           content
==================  =====================  =================================================
``format``          str, []                ``"groupdet-windows"``
``version``         int64, []              :data:`WINDOWS_VERSION`
``n``, ``T``, ``m`` int64[W]               people, frames, ground-truth boxes per window
``image_size``      float64[W, 2]          ``(width, height)`` px; NaN for None (meters)
``wrap``            bool[W]                panorama wrap-around
``units``           str[W]                 ``"pixels"`` or ``"meters"``
``fps``             float64[W]             frames per second; NaN for None
``source``          str[W]                 provenance (``"biwi"``, ``"simcrowd"``, ...)
``sequence``        str[W]                 sequence name of the window
``frames``          int64[sum T]           each window's frame indices
``person_ids``      int64[sum n]           track ids
``groups``          int64[sum n]           group labels (-1 unknown)
``present``         bool[sum n*T]          row-major ``present[n, T]`` of each window
``boxes``           float32[sum P, 4]      the present boxes, xyxy in ``units``, in the
                                           row-major order of ``present`` (absent boxes are
                                           NaN in a window and not stored)
``scores``          float32[sum P]         their scores
``gt_sequence``     str[W]                 the ground truth's sequence
``gt_key_frame``    int64[W]               the ground truth's key frame
``gt_boxes``        float32[sum m, 4]      :class:`~groupdet.tracks.KeyFrameBoxes` boxes
``gt_groups``       int64[sum m]           their group ids
``gt_scores``       float32[sum m]         their scores
``gt_person_ids``   int64[sum m]           their track ids
``intrinsics``      float64[W, 4]          optional: a level pinhole camera's ``(fx, fy,
                                           cx, cy)`` px (``TrackWindow.intrinsics``), NaN
                                           for None; written only where a window has them,
                                           so other files are byte for byte as before
==================  =====================  =================================================

A file that is not such an archive, lacks a key, has another version or inconsistent
counts raises :class:`~groupdet.errors.DataError` naming the file, the key and what was
expected.
"""

from __future__ import annotations

import io
import os
import zipfile
from pathlib import Path

import numpy as np

from ..errors import DataError
from ..fileio import atomic_path, require_folder
from ..tracks import KeyFrameBoxes, Sample, TrackWindow, WindowError

__all__ = [
    "WINDOWS_FORMAT",
    "WINDOWS_VERSION",
    "save_windows",
    "load_windows",
    "windows_files",
    "load_windows_path",
    "write_npz",
    "read_npz",
]

WINDOWS_FORMAT = "groupdet-windows"
"""The ``format`` key of every windows file."""
WINDOWS_VERSION = 1
"""The ``version`` key this code writes and reads."""

_ZIP_TIME = (1980, 1, 1, 0, 0, 0)  # fixed timestamps: identical samples give identical bytes

#: key -> (dtype, trailing shape); the leading length is checked against the counts.
_LAYOUT: dict[str, tuple[str, tuple[int, ...]]] = {
    "n": ("int64", ()),
    "T": ("int64", ()),
    "m": ("int64", ()),
    "image_size": ("float64", (2,)),
    "wrap": ("bool", ()),
    "units": ("str", ()),
    "fps": ("float64", ()),
    "source": ("str", ()),
    "sequence": ("str", ()),
    "frames": ("int64", ()),
    "person_ids": ("int64", ()),
    "groups": ("int64", ()),
    "present": ("bool", ()),
    "boxes": ("float32", (4,)),
    "scores": ("float32", ()),
    "gt_sequence": ("str", ()),
    "gt_key_frame": ("int64", ()),
    "gt_boxes": ("float32", (4,)),
    "gt_groups": ("int64", ()),
    "gt_scores": ("float32", ()),
    "gt_person_ids": ("int64", ()),
    "intrinsics": ("float64", (4,)),
}
#: Keys a file may leave out (then every window's value is None).
_OPTIONAL = ("intrinsics",)


def _strings(values: list[str]) -> np.ndarray:
    return np.array(values, dtype=str) if values else np.zeros(0, dtype="<U1")


def _concat(parts: list[np.ndarray], dtype, tail: tuple[int, ...] = ()) -> np.ndarray:
    if not parts:
        return np.zeros((0, *tail), dtype)
    return np.ascontiguousarray(np.concatenate(parts).astype(dtype, copy=False))


def _arrays(samples: list[Sample]) -> dict[str, np.ndarray]:
    """The archive's arrays for ``samples`` (see the module doc)."""
    ws = [s.window for s in samples]
    gts = [s.gt for s in samples]
    present = [w.present.reshape(-1) for w in ws]
    return {
        "format": np.array(WINDOWS_FORMAT),
        "version": np.array(WINDOWS_VERSION, np.int64),
        "n": np.array([w.n for w in ws], np.int64),
        "T": np.array([w.T for w in ws], np.int64),
        "m": np.array([len(g) for g in gts], np.int64),
        "image_size": np.array(
            [w.image_size if w.image_size is not None else (np.nan, np.nan) for w in ws], np.float64
        ).reshape(-1, 2),
        "wrap": np.array([w.wrap for w in ws], bool),
        "units": _strings([w.units for w in ws]),
        "fps": np.array([np.nan if w.fps is None else w.fps for w in ws], np.float64),
        "source": _strings([w.source for w in ws]),
        "sequence": _strings([w.sequence for w in ws]),
        "frames": _concat([w.frames for w in ws], np.int64),
        "person_ids": _concat([w.person_ids for w in ws], np.int64),
        "groups": _concat([w.groups for w in ws], np.int64),
        "present": _concat(present, bool),
        "boxes": _concat([w.boxes[w.present] for w in ws], np.float32, (4,)),
        "scores": _concat([w.scores[w.present] for w in ws], np.float32),
        "gt_sequence": _strings([g.sequence for g in gts]),
        "gt_key_frame": np.array([g.key_frame for g in gts], np.int64),
        "gt_boxes": _concat([g.boxes for g in gts], np.float32, (4,)),
        "gt_groups": _concat([g.groups for g in gts], np.int64),
        "gt_scores": _concat([g.scores for g in gts], np.float32),
        "gt_person_ids": _concat([g.person_ids for g in gts], np.int64),
    } | (
        {
            "intrinsics": np.array(
                [(np.nan,) * 4 if w.intrinsics is None else w.intrinsics for w in ws], np.float64
            ).reshape(-1, 4)
        }
        if any(w.intrinsics is not None for w in ws)
        else {}
    )


def save_windows(path: str | os.PathLike, samples: list[Sample], compress: bool = True) -> Path:
    """Write ``samples`` to the windows file ``path`` (see the module doc); returns the path.

    Args:
        path: the file to write (``.npz`` by convention; the name is kept as given). Its
            folder must exist.
        samples: the samples, in the order :func:`load_windows` returns them.
        compress: deflate each array (default) or store them uncompressed.

    Raises:
        GroupdetError: the folder of ``path`` does not exist.
        TypeError: an entry of ``samples`` is not a :class:`~groupdet.tracks.Sample`.
    """
    path = Path(path)
    require_folder(path, "windows file")
    samples = list(samples)
    for k, s in enumerate(samples):
        if not isinstance(s, Sample):
            raise TypeError(
                f"samples[{k}]: expected a groupdet.tracks.Sample, got {type(s).__name__}"
            )
    write_npz(path, _arrays(samples), compress)
    return path


def write_npz(
    path: str | os.PathLike, arrays: dict[str, np.ndarray], compress: bool = True
) -> None:
    """Write ``arrays`` as a NumPy ``.npz`` archive (one ``KEY.npy`` per entry, in the
    dict's order), atomically and deterministically: fixed zip timestamps and modes, so
    the same arrays give the same bytes. ``compress``: deflate (default) or store.
    No pickled objects: every array must have a plain dtype."""
    method = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
    with atomic_path(path) as tmp:
        with (
            open(tmp, "wb") as fh,
            zipfile.ZipFile(fh, "w", compression=method, allowZip64=True) as zf,
        ):
            for key, arr in arrays.items():
                buf = io.BytesIO()
                np.lib.format.write_array(buf, np.asarray(arr), allow_pickle=False)
                info = zipfile.ZipInfo(f"{key}.npy", date_time=_ZIP_TIME)
                info.compress_type = method
                info.external_attr = 0o644 << 16
                zf.writestr(info, buf.getvalue())


def read_npz(
    path: str | os.PathLike, what: str, keys: tuple[str, ...] | None = None
) -> dict[str, np.ndarray]:
    """Every array of the ``.npz`` archive ``path`` (no pickled objects); with ``keys``,
    only those of them that it has (the others are not decompressed).

    Raises:
        DataError: the file is missing or is not a ``.npz`` archive; the message names the
            file and ``what`` it should be (e.g. ``"windows file (format 'groupdet-windows')"``).
    """
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: {what} not found")
    try:
        with np.load(path, allow_pickle=False) as npz:
            if not hasattr(npz, "files"):
                raise DataError(f"{path}: a single .npy array, expected a {what} (.npz archive)")
            return {k: npz[k] for k in npz.files if keys is None or k in keys}
    except DataError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        raise DataError(f"{path}: not a readable {what} (expected a .npz archive): {exc}") from None


def _read_arrays(path: Path) -> dict[str, np.ndarray]:
    if not path.is_file():
        raise DataError(f"{path}: windows file not found")
    arrays = read_npz(path, f"windows file (format {WINDOWS_FORMAT!r})")
    fmt = arrays.get("format")
    if fmt is None or fmt.shape != () or str(fmt) != WINDOWS_FORMAT:
        got = "no 'format' key" if fmt is None else f"format {str(fmt)!r}"
        raise DataError(
            f"{path}: key 'format': expected {WINDOWS_FORMAT!r} (a groupdet windows file), got {got}"
        )
    version = arrays.get("version")
    if version is None or version.shape != () or version.dtype.kind not in "iu":
        raise DataError(f"{path}: key 'version': expected an integer scalar, got {version!r}")
    if int(version) != WINDOWS_VERSION:
        raise DataError(
            f"{path}: key 'version': this groupdet reads windows files of version {WINDOWS_VERSION}, got {int(version)}"
        )
    return arrays


def _check(path: Path, arrays: dict[str, np.ndarray], key: str, length: int) -> np.ndarray:
    """``arrays[key]``, checked to have the dtype of :data:`_LAYOUT` and ``length`` rows."""
    if key not in arrays:
        raise DataError(
            f"{path}: key {key!r} missing; a windows file has "
            f"{', '.join(sorted(set(_LAYOUT) - set(_OPTIONAL)))}"
        )
    arr = arrays[key]
    dtype, tail = _LAYOUT[key]
    ok_dtype = arr.dtype.kind == "U" if dtype == "str" else arr.dtype == np.dtype(dtype)
    if not ok_dtype or arr.shape != (length, *tail):
        want = f"{dtype}[{', '.join(str(v) for v in (length, *tail))}]"
        raise DataError(f"{path}: key {key!r}: expected {want}, got {arr.dtype}{list(arr.shape)}")
    return arr


def load_windows(path: str | os.PathLike) -> list[Sample]:
    """Read a windows file written by :func:`save_windows`: the samples, in their order.

    Raises:
        DataError: the file is missing, not a ``.npz`` archive, not a windows file, of
            another version, or its arrays do not fit together (the message names the file
            and the key) or do not make valid windows (naming the window).
    """
    path = Path(path)
    a = _read_arrays(path)
    if "n" in a and a["n"].ndim != 1:
        raise DataError(
            f"{path}: key 'n': expected int64[W] (people per window), got {a['n'].dtype}{list(a['n'].shape)}"
        )
    W = int(a["n"].shape[0]) if "n" in a else 0
    n = _check(path, a, "n", W)
    T, m = _check(path, a, "T", W), _check(path, a, "m", W)
    for key, counts in (("n", n), ("T", T), ("m", m)):
        if (counts < 0).any():
            raise DataError(f"{path}: key {key!r}: expected counts >= 0, got {int(counts.min())}")
    per_window = {
        k: _check(path, a, k, W)
        for k in (
            "image_size",
            "wrap",
            "units",
            "fps",
            "source",
            "sequence",
            "gt_sequence",
            "gt_key_frame",
        )
    }
    intrinsics = _check(path, a, "intrinsics", W) if "intrinsics" in a else None
    nT = n * T
    frames = _check(path, a, "frames", int(T.sum()))
    ids = _check(path, a, "person_ids", int(n.sum()))
    groups = _check(path, a, "groups", int(n.sum()))
    present = _check(path, a, "present", int(nT.sum()))
    P = int(present.sum())
    boxes, scores = _check(path, a, "boxes", P), _check(path, a, "scores", P)
    M = int(m.sum())
    gt = {k: _check(path, a, k, M) for k in ("gt_boxes", "gt_groups", "gt_scores", "gt_person_ids")}

    o_n, o_T, o_nT, o_m = (np.concatenate([[0], np.cumsum(c)]) for c in (n, T, nT, m))
    o_P = np.concatenate(
        [
            [0],
            np.cumsum(
                [int(present[o_nT[w] : o_nT[w + 1]].sum()) for w in range(W)], dtype=np.int64
            ),
        ]
    )
    samples: list[Sample] = []
    for w in range(W):
        nw, Tw = int(n[w]), int(T[w])
        pres = present[o_nT[w] : o_nT[w + 1]].reshape(nw, Tw)
        bx = np.full((nw, Tw, 4), np.nan, np.float32)
        sc = np.full((nw, Tw), np.nan, np.float32)
        bx[pres] = boxes[o_P[w] : o_P[w + 1]]
        sc[pres] = scores[o_P[w] : o_P[w + 1]]
        size = per_window["image_size"][w]
        fps = float(per_window["fps"][w])
        k = None if intrinsics is None or np.isnan(intrinsics[w]).any() else intrinsics[w]
        try:
            window = TrackWindow(
                boxes=bx,
                present=pres,
                person_ids=ids[o_n[w] : o_n[w + 1]],
                frames=frames[o_T[w] : o_T[w + 1]],
                groups=groups[o_n[w] : o_n[w + 1]],
                scores=sc,
                image_size=None if np.isnan(size).any() else (float(size[0]), float(size[1])),
                wrap=bool(per_window["wrap"][w]),
                units=str(per_window["units"][w]),
                fps=None if np.isnan(fps) else fps,
                source=str(per_window["source"][w]),
                sequence=str(per_window["sequence"][w]),
                intrinsics=None if k is None else tuple(float(v) for v in k),
            )
            s = slice(o_m[w], o_m[w + 1])
            key = KeyFrameBoxes(
                sequence=str(per_window["gt_sequence"][w]),
                key_frame=int(per_window["gt_key_frame"][w]),
                boxes=gt["gt_boxes"][s],
                groups=gt["gt_groups"][s],
                scores=gt["gt_scores"][s],
                person_ids=gt["gt_person_ids"][s],
            )
        except WindowError as exc:
            raise DataError(f"{path}: window {w} ({per_window['sequence'][w]}): {exc}") from None
        samples.append(Sample(window=window, gt=key))
    return samples


def windows_files(path: str | os.PathLike) -> list[Path]:
    """The windows files ``path`` names: itself (a file) or a folder's ``*.npz`` in sorted
    name order.

    Raises:
        DataError: ``path`` does not exist, or is a folder without ``*.npz`` files.
    """
    path = Path(path)
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise DataError(
            f"{path}: no such windows file or folder (expected a .npz file or a folder of them)"
        )
    files = sorted(p for p in path.iterdir() if p.suffix == ".npz" and p.is_file())
    if not files:
        subs = _windows_folders(path)
        hint = (
            f"; its subfolders {', '.join(str(s.relative_to(path)) for s in subs)} have some "
            f"(windows:{subs[0]})"
            if subs
            else ""
        )
        raise DataError(f"{path}: folder holds no *.npz windows files{hint}")
    return files


def _is_windows_file(path: Path) -> bool:
    """Whether ``path`` is a windows file (its ``format`` key says so; nothing else read)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            return "format" in z.files and str(z["format"]) == WINDOWS_FORMAT
    except (OSError, ValueError, KeyError, EOFError):
        return False


def _windows_folders(path: Path, depth: int = 2) -> list[Path]:
    """The subfolders of ``path`` (``depth`` levels down, sorted) whose first ``*.npz`` file is
    a windows file (a generated dataset's ``columns/`` holds other ``.npz`` files)."""
    found = []
    for sub in sorted(p for p in path.iterdir() if p.is_dir()):
        first = next(iter(sorted(sub.glob("*.npz"))), None)
        if first is not None and _is_windows_file(first):
            found.append(sub)
        elif depth > 1:
            found += _windows_folders(sub, depth - 1)
    return found


def load_windows_path(path: str | os.PathLike) -> list[Sample]:
    """The samples of every windows file :func:`windows_files` finds, file after file."""
    out: list[Sample] = []
    for f in windows_files(path):
        out.extend(load_windows(f))
    return out
