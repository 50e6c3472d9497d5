"""The manifest of a generated dataset (``OUT/manifest.json``) and the resume check.

The manifest holds the generator version, each scenario's path, name, SHA-256 and sensor
settings, the noise, formats and duration, the seeds and one entry per sequence (its name,
scenario file and seed). A finished sequence's entry gains ``files``: for each file it
wrote (path relative to ``OUT``, ``/``-separated) ``{"bytes": size, "sha256": hex digest}``.
A rerun skips a sequence only when every one of its files is on disk with the recorded
size and SHA-256 (:func:`verified`); a file cut short, changed or unrecorded (a sequence
finished in the last seconds before a ``kill -9``) makes it redo that sequence.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from groupdet.environment import software
from groupdet.fileio import atomic_write_text

from .. import __version__

__all__ = ["build_manifest", "resume_settings", "file_records", "verified", "ManifestRecorder"]


def build_manifest(
    sources: Sequence[Any],
    seeds: Sequence[int],
    noise: str | None,
    formats,
    duration,
    jobs: Sequence[Any],
    windows: tuple[str, ...] = (),
    randomize: float | None = None,
    variations: dict | None = None,
    group_spacing_scale: float = 1.0,
) -> dict:
    """The manifest of ``sources`` (:class:`~simcrowd.datasets.generate.ScenarioSource`) and
    ``jobs`` (:class:`~simcrowd.datasets.job.Job`); the ``windows``, ``randomize`` and ``group_spacing_scale`` entries appear
    only when used (a dataset made without them has the manifest it always had)."""
    out = {
        "generator": "simcrowd generate",
        "version": __version__,
        "software": software("pymunk", "pyyaml"),
        "noise": noise,
        "formats": list(formats),
        "duration": duration,
        "layout": {
            "labels": "labels/labels_2d_stitched",
            "detections": "detections/detections_2d_stitched",
            "mot": "mot/{gt,tracks}",
        },
        "scenarios": [
            {"path": s.path, "name": s.name, "sha256": s.sha256, "sensor": s.sensor.to_dict()}
            for s in sources
        ],
        "seeds": list(seeds),
        "sequences": [
            {"name": j.sequence, "scenario": Path(j.scenario.path).name, "seed": j.seed}
            for j in jobs
        ],
    }
    if "columns" in formats:
        out["layout"]["columns"] = "columns/<sequence>.npz"
    if "windows" in formats:
        out["windows"] = list(windows)
        out["layout"]["windows"] = "windows/{" + ",".join(windows) + "}/<sequence>.npz"
    if group_spacing_scale != 1.0:
        out["group_spacing_scale"] = group_spacing_scale
    if randomize is not None:
        out["randomize"] = randomize
        for entry in out["sequences"]:
            entry["randomize"] = variations[entry["name"]]
    return out


def resume_settings(manifest: dict) -> dict:
    """The part of a manifest that must match for a rerun to resume (not the seeds)."""
    keep = (
        "version",
        "noise",
        "formats",
        "duration",
        "windows",
        "randomize",
        "group_spacing_scale",
    )
    out = {k: manifest.get(k) for k in keep}
    out["scenarios"] = sorted(
        (s["name"], s["sha256"], json.dumps(s["sensor"], sort_keys=True))
        for s in manifest.get("scenarios", [])
    )
    return out


def file_records(out: str | Path, paths: Sequence[Path]) -> dict[str, dict]:
    """``{relative path: {"bytes": size, "sha256": hex digest}}`` of ``paths`` under ``out``."""
    out = Path(out)
    records = {}
    for path in paths:
        h = hashlib.sha256()
        with open(path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
        records[Path(path).relative_to(out).as_posix()] = {
            "bytes": Path(path).stat().st_size,
            "sha256": h.hexdigest(),
        }
    return records


def verified(out: str | Path, paths: Sequence[Path], record: dict | None) -> bool:
    """Whether every file of ``paths`` (under ``out``) is on disk with the size and SHA-256
    that ``record`` (a sequence entry's ``files``) holds for it."""
    if not record:
        return False
    out = Path(out)
    rels = [Path(p).relative_to(out).as_posix() for p in paths]
    if any(rel not in record for rel in rels):
        return False
    try:
        if any(Path(p).stat().st_size != record[rel]["bytes"] for p, rel in zip(paths, rels)):
            return False
        return file_records(out, paths) == {rel: record[rel] for rel in rels}
    except (OSError, KeyError, TypeError):
        return False


class ManifestRecorder:
    """Writes the manifest (atomically) and records the files of each finished sequence in
    it, at most every ``every_s`` seconds, and on :meth:`flush` (call it when the run ends,
    however it ends)."""

    def __init__(self, path: str | Path, manifest: dict, every_s: float = 5.0):
        self.path = Path(path)
        self.manifest = manifest
        self.every_s = every_s
        self._entries = {e["name"]: e for e in manifest["sequences"]}
        self._dirty = True
        self._last = -float("inf")
        self.flush()

    def forget(self, sequence: str) -> None:
        """Drop ``sequence``'s record (it is to be made again)."""
        if self._entries[sequence].pop("files", None) is not None:
            self._dirty = True

    def record(self, sequence: str, out: str | Path, paths: Sequence[Path]) -> None:
        """Record the files of finished ``sequence``."""
        self._entries[sequence]["files"] = file_records(out, paths)
        self._dirty = True
        if time.monotonic() - self._last >= self.every_s:
            self.flush()

    def flush(self) -> None:
        if self._dirty:
            text = json.dumps(self.manifest, indent=1, sort_keys=True) + "\n"
            atomic_write_text(self.path, text)
            self._dirty = False
            self._last = time.monotonic()
