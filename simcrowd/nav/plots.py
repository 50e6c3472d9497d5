"""The learning-curve picture of ``simcrowd nav-train`` (matplotlib's Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ["plot_curve"]


def plot_curve(curve: dict[str, list[dict[str, Any]]], path: str | Path, title: str = "") -> None:
    """Write the learning curve as a PNG: left, the imitation loss over the behaviour-cloning
    epochs (one line per DAgger round); right, the success and collision rates of the training
    episodes against environment steps of PPO, annotated with the wall-clock minutes since the start, and the
    success of whoever drove each BC round at step 0, and the validated checkpoints' mean success
    on the validation seeds (``curve["validate"]``, the warm start at step 0).

    Args:
        curve: ``{"bc": [round entries], "ppo": [iteration entries]}`` as
            :func:`simcrowd.nav.training.train_policy` logs them.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.8))
    for entry in curve.get("bc", []):
        if entry["loss"]:
            ax1.plot(
                range(1, len(entry["loss"]) + 1), entry["loss"], label=f"round {entry['round']}"
            )
    ax1.set_xlabel("BC epoch")
    ax1.set_ylabel("imitation loss (scaled MSE)")
    if any(v > 0 for e in curve.get("bc", []) for v in e["loss"]):
        ax1.set_yscale("log")
    if curve.get("bc"):
        ax1.legend(fontsize=8)
    ax1.set_title("behaviour cloning (DAgger rounds)")
    ppo = [e for e in curve.get("ppo", []) if e.get("success") is not None]
    if ppo:
        steps = [e["timesteps"] for e in ppo]
        ax2.plot(steps, [e["success"] for e in ppo], "o-", label="success (training episodes)")
        ax2.plot(steps, [e["collision"] for e in ppo], "s-", label="collision")
        for e in ppo[:: max(1, len(ppo) // 4)] + ppo[-1:]:
            ax2.annotate(
                f"{e['seconds'] / 60:.0f} min",
                (e["timesteps"], e["success"]),
                textcoords="offset points",
                xytext=(0, 8),
                ha="center",
                fontsize=7,
            )
    val = curve.get("validate", [])
    if val:
        ax2.plot(
            [e["timesteps"] for e in val],
            [e["success"] for e in val],
            "D--",
            label="success (validation seeds)",
        )
    for entry in curve.get("bc", []):
        ax2.plot([0], [entry["driver_success"]], "k^", ms=5)
    ax2.set_xlabel("PPO environment steps (triangles: BC rounds' drivers)")
    ax2.set_ylabel("rate")
    ax2.set_ylim(-0.02, 1.02)
    ax2.legend(fontsize=8, loc="lower right")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
