"""Data specs: one string naming a dataset, as the command line takes it (``--data SPEC``).

=====================================================  ==========================================
``jrdb:ROOT[:SPLIT][:ground]``                          a JRDB-Act root (or a folder with
                                                        ``labels/``); SPLIT ``all`` (default),
                                                        ``train``, ``val`` or ``test``;
                                                        ``ground``: every panorama window
                                                        read on the ground plane (missed
                                                        boxes filled in, then
                                                        :func:`groupdet.lift.lift_panorama`)
``biwi:SCENE_DIR[:world|image[=HFILE]]``                an ETH/UCY scene folder; ``world``
                                                        (default, meters) or ``image`` boxes
                                                        through the homography HFILE (a name in
                                                        the folder or a path; default
                                                        ``H-old.txt`` if present, else ``H.txt``)
``ucy:SCENE[:world|image[=HFILE]]``                     a bundled UCY scene: ``zara01``,
                                                        ``zara02``, ``students03``
``PREFIX:...``                                          a data source of a plugin
                                                        (:mod:`groupdet.datasets.sources`), e.g.
                                                        ``sim:`` of simcrowd: windows simulated
                                                        on the fly, new ones every epoch
``windows:PATH``                                        a windows file (``.npz``,
                                                        :mod:`groupdet.datasets.windows`) or a
                                                        folder whose ``*.npz`` files are read in
                                                        sorted name order; the windows are
                                                        already cut (``simcrowd generate
                                                        --formats windows`` writes them)
=====================================================  ==========================================

Paths may contain ``:`` (POSIX): only a trailing ``:SPLIT`` / ``:world`` / ``:image[=HFILE]``
that names a known choice is taken as an option, the rest is the path.

A training source may carry a sampling weight, ``SPEC@WEIGHT`` (a recipe's ``data.train``):
:func:`parse_weighted_spec` splits it into a :class:`WeightedSpec`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from pathlib import Path

from ..errors import ConfigError, SpecError
from ..lift import lift_panorama
from ..params import Interval, Options, check_value
from ..tracks import BOX_SOURCES, Sample, fill_gaps
from .biwi import UCY_SCENES, load_biwi, ucy_scene_dir
from .jrdb import SPLITS, load_jrdb
from .sources import DataSource, parse_plugin_spec
from .windows import load_windows_path

__all__ = [
    "DataSpec",
    "WeightedSpec",
    "parse_data_spec",
    "parse_weighted_spec",
    "load_samples",
    "SPEC_FORMS",
]

SPEC_FORMS = (
    "jrdb:ROOT[:all|train|val|test][:ground]",
    "biwi:SCENE_DIR[:world|image[=HFILE]]",
    f"ucy:SCENE[:world|image[=HFILE]] with SCENE one of {', '.join(UCY_SCENES)}",
    "windows:FILE.npz or windows:FOLDER (its *.npz files)",
)
_JRDB_SPLITS = ("all", *SPLITS)
_SCENE_OPTION = re.compile(
    r"^(?P<path>.+?)(?::(?P<mode>world|image)(?:=(?P<hfile>.+))?)?$", re.DOTALL
)


@dataclass(frozen=True)
class DataSpec:
    """A parsed data spec.

    Attributes:
        text: the spec as given.
        kind: ``"jrdb"``, ``"biwi"``, ``"ucy"`` or ``"windows"``.
        path: the JRDB root, the scene folder (for ``ucy``, the bundled folder), or the
            windows file or folder.
        split: JRDB split (``"all"`` for the other kinds).
        mode: ETH/UCY box mode, ``"world"`` or ``"image"`` (``"as written"`` for windows
            files, whose windows carry their units; ``"image"`` for JRDB, whose
            boxes are pixels, or ``"ground"`` for JRDB panoramas lifted to the ground plane).
        homography: ETH/UCY image mode: the homography file given, or None (the default rule).
        scene: the bundled scene name for ``ucy``, else None.
        source: a plugin's parsed source (:class:`~groupdet.datasets.sources.DataSource`),
            else None; ``path`` is then empty.
    """

    text: str
    kind: str
    path: Path
    split: str = "all"
    mode: str = "world"
    homography: str | None = None
    scene: str | None = None
    source: DataSource | None = None

    @property
    def name(self) -> str:
        """A short display name: ``zara01``, ``jrdb/val``, the folder name."""
        if self.kind == "ucy":
            return f"ucy:{self.scene}"
        if self.kind == "jrdb":
            lifted = ":ground" if self.mode == "ground" else ""
            return f"jrdb:{self.path.name}:{self.split}{lifted}"
        if self.kind == "windows":
            return f"windows:{self.path.name}"
        if self.source is not None:
            return self.source.name
        return f"biwi:{self.path.name}"


def _choices() -> str:
    return "; ".join(SPEC_FORMS)


def parse_data_spec(spec: str) -> DataSpec:
    """Parse a data spec string (see the module doc); raises :class:`SpecError` naming the
    valid forms. Paths are not checked here; loading reports missing files."""
    if not isinstance(spec, str) or ":" not in spec:
        raise SpecError(f"data spec {spec!r}: expected PREFIX:..., one of: {_choices()}")
    kind, rest = spec.split(":", 1)
    if not rest:
        raise SpecError(
            f"data spec {spec!r}: nothing after {kind!r}:; expected one of: {_choices()}"
        )
    if kind == "jrdb":
        mode = "image"
        head, sep, tail = rest.rpartition(":")
        if sep and head and tail == "ground":
            rest, mode = head, "ground"
        root, split = rest, "all"
        head, sep, tail = rest.rpartition(":")
        if sep and head and tail in _JRDB_SPLITS:
            root, split = head, tail
        return DataSpec(text=spec, kind="jrdb", path=Path(root), split=split, mode=mode)
    if kind in ("biwi", "ucy"):
        m = _SCENE_OPTION.match(rest)
        target, mode, hfile = m.group("path"), m.group("mode") or "world", m.group("hfile")
        if mode == "world" and hfile is not None:
            raise SpecError(
                f"data spec {spec!r}: a homography file (=HFILE) goes with image mode: ...:image={hfile}"
            )
        if kind == "biwi":
            return DataSpec(text=spec, kind="biwi", path=Path(target), mode=mode, homography=hfile)
        if target not in UCY_SCENES:
            scene, sep, option = target.partition(":")
            if sep and scene in UCY_SCENES:
                raise SpecError(
                    f"data spec {spec!r}: unknown mode {option!r}; expected ucy:{scene} (world, meters) "
                    f"or ucy:{scene}:image[=HFILE] (pixels)"
                )
            raise SpecError(
                f"data spec {spec!r}: unknown UCY scene {target!r}; bundled scenes: {', '.join(UCY_SCENES)}"
            )
        return DataSpec(
            text=spec,
            kind="ucy",
            path=ucy_scene_dir(target),
            mode=mode,
            homography=hfile,
            scene=target,
        )
    if kind == "windows":
        return DataSpec(text=spec, kind="windows", path=Path(rest), mode="as written")
    source = parse_plugin_spec(spec, kind, rest, SPEC_FORMS)
    return DataSpec(text=spec, kind=kind, path=Path(), mode="as written", source=source)


@dataclass(frozen=True)
class WeightedSpec:
    """A data spec with a sampling weight (``SPEC@WEIGHT``).

    Attributes:
        spec: the data spec (not parsed here; see :func:`parse_data_spec`).
        weight: windows drawn per epoch as a multiple of the set's size (> 0; 1 without ``@``).
    """

    spec: str
    weight: float = 1.0


def parse_weighted_spec(text: str) -> WeightedSpec:
    """Split ``SPEC@WEIGHT`` at its last ``@``.

    Text after the last ``@`` that does not read as a number belongs to the spec (a path may
    contain ``@``): ``ucy:zara01@2`` -> ``("ucy:zara01", 2.0)``, ``jrdb:/data/a@b`` ->
    ``("jrdb:/data/a@b", 1.0)``.

    Raises:
        SpecError: the weight is a number but not > 0.
    """
    head, sep, tail = text.rpartition("@")
    if not (sep and head):
        return WeightedSpec(text)
    try:
        weight = float(tail)
    except ValueError:
        return WeightedSpec(text)
    try:
        check_value(weight, [Interval(float, 0, None, closed="neither")], "weight")
    except ConfigError as exc:
        raise SpecError(f"data spec {text!r}: weight after '@': {exc.message}") from None
    return WeightedSpec(head, weight)


def _lifted(sample: Sample) -> Sample:
    """A JRDB sample with its window on the ground plane and its ground-truth boxes the
    lifted window's key-frame boxes (matched by person id; the window's people are the
    ground truth's with ``--boxes gt``)."""
    window = lift_panorama(fill_gaps(sample.window))
    if window is sample.window:
        return sample
    row = {int(pid): i for i, pid in enumerate(window.person_ids)}
    try:
        rows = [row[int(pid)] for pid in sample.gt.person_ids]
    except KeyError as exc:
        raise SpecError(
            f"{sample.gt.sequence}, key frame {sample.gt.key_frame}: ground-truth person {exc} "
            "has no track in the window, so it cannot be placed on the ground plane"
        ) from None
    gt = replace(sample.gt, boxes=window.boxes[rows, -1])
    return replace(sample, window=window, gt=gt)


def load_samples(
    spec: str | DataSpec,
    box_source: str = "gt",
    progress: bool = False,
    key_every: int | None = None,
) -> list[Sample]:
    """Load the samples a data spec names.

    Args:
        spec: a spec string or a parsed :class:`DataSpec`.
        box_source: ``"gt"`` (ground-truth boxes as input) or ``"detections"`` (JRDB detection
            files; ETH/UCY scenes have none: :class:`SpecError`). Windows files hold the
            boxes they were written with (ground truth or noisy tracks): ``"gt"`` reads
            them as they are, ``"detections"`` is a :class:`SpecError`.
        progress: show progress bars.
        key_every: ETH/UCY only: annotation steps between key frames (None: the evaluation
            protocol's 5; training uses 1, overlapping windows). JRDB key frames are the
            annotated ones, and windows files hold the key frames they were cut at,
            whatever it says.

    Returns:
        The samples of :func:`groupdet.datasets.jrdb.load_jrdb`,
        :func:`groupdet.datasets.biwi.load_biwi` (sorted by (sequence, key frame)) or
        :func:`groupdet.datasets.windows.load_windows` (in file order, file after file); for
        a plugin's source, its fixed (validation) samples.
    """
    parsed = spec if isinstance(spec, DataSpec) else parse_data_spec(spec)
    check_value(box_source, [Options(*BOX_SOURCES)], "box_source")
    if key_every is not None:
        check_value(key_every, [Interval(int, 1, None)], "key_every")
    if parsed.source is not None:
        if box_source == "detections":
            raise SpecError(
                f"data spec {parsed.text!r}: its windows hold the boxes the source makes; "
                "use --boxes gt to read them as they are"
            )
        return parsed.source.samples("val")
    if parsed.kind == "jrdb":
        if parsed.mode == "ground" and box_source != "gt":
            raise SpecError(
                f"data spec {parsed.text!r}: the ground-plane reading needs --boxes gt (the key "
                "frame's boxes are then the ground truth's); read detections with a detector's "
                "#lift=ground instead"
            )
        samples = load_jrdb(
            parsed.path, split=parsed.split, box_source=box_source, progress=progress
        )
        return [_lifted(s) for s in samples] if parsed.mode == "ground" else samples
    if parsed.kind == "windows":
        if box_source == "detections":
            raise SpecError(
                f"data spec {parsed.text!r}: windows files hold the boxes they were written with "
                "(simcrowd generate --windows camera: noisy tracks); use --boxes gt to read them as they are"
            )
        return load_windows_path(parsed.path)
    if box_source == "detections":
        raise SpecError(
            f"data spec {parsed.text!r}: --boxes detections needs detection files, and ETH/UCY scenes "
            "have none; use --boxes gt"
        )
    step = {} if key_every is None else {"key_every": key_every}
    return load_biwi(
        parsed.path, mode=parsed.mode, homography=parsed.homography, progress=progress, **step
    )
