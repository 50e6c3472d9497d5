"""A tiny ETH/UCY-format scene (``obsmat.txt`` + ``groups.txt``) of pairs walking side by
side, for the spacing tests: its group members' distance and its nearest-neighbour spacing
are known by construction."""

from __future__ import annotations

from pathlib import Path


def pairs_scene(d: Path, gap: float = 1.0, between: float = 6.0, stranger: bool = False) -> Path:
    """Write 4 pairs walking up (+y, 1 m/s) ``gap`` m apart, pair k at x = ``between`` x k,
    and with ``stranger`` one person alone walking down through them; 20 annotation steps
    of 10 frames (0.4 s). Returns ``d``."""
    rows, groups, pid = [], [], 1
    for k in range(4):
        groups.append(f"{pid} {pid + 1}")
        for side in (0.0, gap):
            rows += [(10 * s, pid, between * k + side, 0.4 * s) for s in range(20)]
            pid += 1
    if stranger:
        rows += [(10 * s, pid, 0.5 * between, 8.0 - 0.4 * s) for s in range(20)]
    d.mkdir()
    rows.sort()
    (d / "obsmat.txt").write_text("".join(f"{f} {i} {x} 0 {y} 0 0 0\n" for f, i, x, y in rows))
    (d / "groups.txt").write_text("\n".join(groups) + "\n")
    return d
