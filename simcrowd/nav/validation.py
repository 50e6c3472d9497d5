"""Model selection for ``simcrowd nav-train``: checkpoints driven on validation seeds.

A recipe's ``validate`` section (``episodes`` per scene from ``seed``, every ``every``-th PPO
iteration; :mod:`.recipe`) makes the run drive the warm start (``bc.pt``) and those PPO
checkpoints on the validation seeds (never evaluation or training seeds), log each result
(``{"stage": "validate", "checkpoint", "timesteps", "success", "collision", "scenes"}``,
rates averaged over the scenes) and ship the checkpoint with the highest mean success.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["validate_checkpoint", "select_checkpoint"]


def validate_checkpoint(recipe, path: Path, timesteps: int, curve: dict, say) -> bool:
    """Drive ``validate.episodes`` per scene with the checkpoint at ``path`` (validation seeds)
    and add the result to ``curve["validate"]`` and the log; False when validation is off."""
    from .evaluate import aggregate, run_episodes

    va = recipe["validate"]
    if not va["episodes"]:
        return False
    seeds = list(range(va["seed"], va["seed"] + va["episodes"]))
    scenes = {}
    for scene in recipe["scenes"]:
        s = aggregate(run_episodes(f"learned:{path}", recipe.nav_config(scene).to_dict(), seeds))
        scenes[scene] = {"success": s["success"]["rate"], "collision": s["collision"]["rate"]}
    entry = {
        "stage": "validate",
        "checkpoint": path.name,
        "timesteps": int(timesteps),
        "success": float(np.mean([v["success"] for v in scenes.values()])),
        "collision": float(np.mean([v["collision"] for v in scenes.values()])),
        "scenes": scenes,
    }
    curve.setdefault("validate", [])
    curve["validate"] = [e for e in curve["validate"] if e["checkpoint"] != path.name] + [entry]
    with open(path.parent.parent / "log.jsonl", "a", encoding="utf-8") as f:
        f.write(json.dumps(entry) + "\n")
    per = ", ".join(f"{k} {v['success']:.2f}" for k, v in scenes.items())
    say(
        f"nav-train: validation of {path.name} ({len(seeds)} episodes per scene, seeds "
        f"{seeds[0]}-{seeds[-1]}): success {entry['success']:.3f} ({per}), collision "
        f"{entry['collision']:.3f}"
    )
    return True


def select_checkpoint(recipe, ckpt: Path, curve: dict, say) -> dict:
    """The validated checkpoint with the highest mean success (then the fewest collisions,
    then the later), validating the candidates an interrupted run left out."""
    ppo = recipe["ppo"]
    every = recipe["validate"]["every"]
    names = {e["checkpoint"] for e in curve.get("validate", [])}
    due = [(ckpt / "bc.pt", 0)]
    for e in curve["ppo"]:
        it = e["iteration"]
        if (it + 1) % every == 0 or it + 1 == ppo["iterations"]:
            due.append((ckpt / f"ppo-{it:03d}.pt", e["timesteps"]))
    for path, steps in due:
        if path.name not in names and path.is_file():
            validate_checkpoint(recipe, path, steps, curve, say)
    order = {e["checkpoint"]: i for i, e in enumerate(curve["validate"])}
    best = max(
        curve["validate"], key=lambda e: (e["success"], -e["collision"], order[e["checkpoint"]])
    )
    say(f"nav-train: selected {best['checkpoint']} (validation success {best['success']:.3f})")
    return best
