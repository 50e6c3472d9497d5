"""E76's readings (log E76): E75's ensemble (the shipped checkpoint and the full-data runs of
seeds 1 and 2, each read with the canonical pair) against the shipped checkpoint, on sets
nothing has read.

    python -m benchmarks.results.e76.read FULL1 FULL2 CAMPUS OUT.json

``FULL1``, ``FULL2``: the run folders of seeds 1 and 2 (their ``best.pt``); ``CAMPUS``: the
JRDB-layout campus panoramas of seeds 110-113 (``simcrowd generate campus --seeds 110-113
--noise jrdb-like --formats jrdb --out CAMPUS``).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from benchmarks.grouping import f1_with_groups
from groupdet.datasets.spec import load_samples
from groupdet.fileio import atomic_write_text
from groupdet.modelspec import pretrained_path
from groupdet.registry import load_grouper


def main(argv: list[str]) -> int:
    if len(argv) != 4:
        print(
            "usage: python -m benchmarks.results.e76.read FULL1 FULL2 CAMPUS OUT.json",
            file=sys.stderr,
        )
        return 2
    full = [str(pretrained_path())] + [str(Path(a) / "best.pt") for a in argv[:2]]
    missing = [p for p in full if not Path(p).is_file()]
    if missing or not Path(argv[2]).is_dir():
        print(f"e76.read: missing: {', '.join(missing) or argv[2]}", file=sys.stderr)
        return 2
    sets = {
        "camera3600": "sim:shipped,families?view=camera&windows=3600&workers=2",
        "campus_fresh": f"jrdb:{argv[2]}",
        "world1500": "sim:shipped,families?view=world&windows=1500&workers=2",
        "campus_val": "jrdb:runs/simdata/campus_val",
    }
    models = {
        "shipped": "pretrained",
        "E": f"ensemble:{','.join(full)}#symmetry=canonical2",
    }
    out: dict = {}
    for key, spec in sets.items():
        ws = [s.window for s in load_samples(spec)]
        out[key] = {name: f1_with_groups(load_grouper(m), ws) for name, m in models.items()}
        out[key]["windows"] = len(ws)
        print(key, {k: round(v, 4) for k, v in out[key].items()}, flush=True)
    atomic_write_text(argv[3], json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
