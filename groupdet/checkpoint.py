"""Saving and loading detector checkpoints.

A checkpoint is a ``torch.save`` d dict of plain data and tensors (loaded with
``weights_only=True``, so opening one never runs code):

- ``format`` = ``"groupdet-detector"``, ``format_version`` (this module's
  :data:`FORMAT_VERSION`), ``groupdet_version`` (the package version that wrote it);
- ``config``: the :class:`~groupdet.nn.DetectorConfig` fields; ``state_dict``: the weights.
  A stored key of a retired option (``groupdet.retired.RETIRED``) at the value that
  behaved as today's model is dropped; at any other value the checkpoint is refused, naming
  the key and the commit whose code has the option;
- ``inference``: how to turn the affinity into groups (``{"k": "count" | "eigengap" |
  "components" | "linkage", "symmetry": "none" | "ground" | "canonical" | "canonical2", "score": "product" |
  "group" | "odds" | "box"}``; a missing ``symmetry`` reads as ``"none"`` and a missing
  ``score`` as ``"product"``, as checkpoints written before they existed behave);
- ``provenance``: how it was made (command line, data specs, seed, epochs, scores);
- ``recipe`` (optional): the complete training recipe as plain data
  (:class:`groupdet.recipe.Recipe`, ``to_dict``): ``groupdet info`` prints it as YAML that
  ``groupdet train --recipe`` reads back; checkpoints written before recipes have none;
- ``training`` (optional): optimizer, scheduler, epoch and generator states for
  ``groupdet train --resume``; the shipped model leaves it out;
- ``members`` (optional): the weights of more networks of the same config, trained from
  other seeds (a recipe's ``members``, :func:`groupdet.recipe.train_recipe`): the detector
  reads every window with all of them and averages their affinities and counts
  (``Detector([net, ...])``); a file without it holds one network.

Writing goes to a temporary file in the same folder, then a rename, so a crash never leaves
a half-written checkpoint. A missing, corrupt or incompatible file raises
:class:`~groupdet.errors.GroupdetError` naming the file and the problem.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch

from . import __version__
from .errors import ConfigError, GroupdetError
from .fileio import atomic_path
from .modelspec import K_MODES
from .nn.config import DetectorConfig
from .nn.model import GroupDetectorNet
from .params import Options, check_value, from_mapping
from .retired import drop_retired
from .scoring import SCORE_RULES
from .symmetry import SYMMETRY

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "K_MODES",
    "K_MODE",
    "SCORE_RULE",
    "Checkpoint",
    "save_checkpoint",
    "load_checkpoint",
]

FORMAT = "groupdet-detector"
FORMAT_VERSION = 1
#: The constraint of a k mode value (:data:`groupdet.modelspec.K_MODES`: how the learned
#: detector turns its affinity into groups, see :mod:`groupdet.detector`).
K_MODE = Options(*K_MODES)
#: The accepted ``inference.score`` values.
SCORE_RULE = Options(*SCORE_RULES)


@dataclass(frozen=True, eq=False)
class Checkpoint:
    """A loaded checkpoint.

    Attributes:
        config: the architecture.
        state_dict: the network weights.
        k_mode: ``"count"`` (k from the cardinality head), ``"eigengap"``,
            ``"components"`` or ``"linkage"`` (see :mod:`groupdet.detector`).
        symmetry: ``"none"``, ``"ground"`` (metric windows averaged over their eight
            images under turns by 90 degrees and mirrors), ``"canonical"`` (read as their
            one canonical image) or ``"canonical2"`` (that image and its mirror across the
            motion axis, averaged); :mod:`groupdet.symmetry`.
        score: the score rule per person, one of :data:`groupdet.scoring.SCORE_RULES`
            (``"product"`` for a checkpoint that does not say).
        provenance: how the checkpoint was made (free-form, JSON-like).
        training: resume state or None.
        groupdet_version: version of the package that wrote it.
        path: where it was read from (None if built in memory).
        recipe: the training recipe as plain data (:meth:`groupdet.recipe.Recipe.to_dict`),
            or None (a checkpoint written before recipes); not validated here.
        members: the weights of the further networks the file holds (same config), in
            order; empty for one network.
    """

    config: DetectorConfig
    state_dict: dict[str, torch.Tensor]
    k_mode: str = "count"
    provenance: dict[str, Any] = field(default_factory=dict)
    training: dict[str, Any] | None = None
    groupdet_version: str = __version__
    path: Path | None = None
    symmetry: str = "none"
    recipe: dict[str, Any] | None = None
    score: str = "product"
    members: tuple[dict[str, torch.Tensor], ...] = ()

    @property
    def networks(self) -> int:
        """How many networks the checkpoint holds (1 + ``len(members)``)."""
        return 1 + len(self.members)

    def build(self) -> GroupDetectorNet:
        """The (first) network with these weights, in eval mode."""
        return self._build(self.state_dict, "weights")

    def build_all(self) -> list[GroupDetectorNet]:
        """Every network the checkpoint holds, the first one first, in eval mode."""
        return [self.build()] + [
            self._build(sd, f"members[{i}]") for i, sd in enumerate(self.members)
        ]

    def _build(self, state_dict: dict[str, torch.Tensor], what: str) -> GroupDetectorNet:
        net = GroupDetectorNet(self.config)
        try:
            net.load_state_dict(state_dict, strict=True)
        except RuntimeError as exc:
            first = str(exc).strip().splitlines()
            raise GroupdetError(
                f"checkpoint {self.path or '<memory>'}: {what} do not fit its config: {' '.join(first[:3])}"
            ) from None
        return net.eval()


def save_checkpoint(
    path: str | os.PathLike,
    net: GroupDetectorNet,
    *,
    k_mode: str = "count",
    provenance: dict[str, Any] | None = None,
    training: dict[str, Any] | None = None,
    symmetry: str = "none",
    recipe: dict[str, Any] | None = None,
    score: str = "product",
    members: list[GroupDetectorNet] | tuple[GroupDetectorNet, ...] = (),
) -> Path:
    """Write ``net`` (its config and weights) to ``path`` atomically; returns the path.
    ``recipe``: the training recipe as plain data (stored as the ``recipe`` entry);
    ``members``: further networks of the same config, stored with it (the ``members`` entry).

    Raises:
        GroupdetError: a member's config is not ``net``'s.
    """
    for i, other in enumerate(members):
        if other.config != net.config:
            raise GroupdetError(
                f"save_checkpoint {path}: members[{i}] has another config than the first network "
                f"({other.config} against {net.config}); the networks of a checkpoint share one"
            )
    check_value(k_mode, [K_MODE], "k_mode")
    check_value(symmetry, [SYMMETRY], "symmetry")
    check_value(score, [SCORE_RULE], "score")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "groupdet_version": __version__,
        "config": net.config.to_dict(),
        "state_dict": {k: v.detach().clone() for k, v in net.state_dict().items()},
        "inference": {"k": k_mode, "symmetry": symmetry, "score": score},
        "provenance": dict(provenance or {}),
    }
    if recipe is not None:
        payload["recipe"] = recipe
    if members:
        payload["members"] = [
            {k: v.detach().clone() for k, v in m.state_dict().items()} for m in members
        ]
    if training is not None:
        payload["training"] = training
    with atomic_path(path) as tmp:
        torch.save(payload, tmp)
    return path


def load_checkpoint(path: str | os.PathLike) -> Checkpoint:
    """Read a checkpoint written by :func:`save_checkpoint`.

    Raises:
        GroupdetError: the file is missing, unreadable, not a groupdet checkpoint, of a
            newer format, or its config or weights are invalid.
    """
    path = Path(path)
    if not path.is_file():
        raise GroupdetError(f"checkpoint {path}: no such file")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for a corrupt file
        text = str(exc).strip()
        if "Weights only load failed" in text:
            msg = "not a torch file of plain data and tensors"
        else:
            msg = (
                f"{type(exc).__name__}: {text.splitlines()[0][:160]}"
                if text
                else type(exc).__name__
            )
        raise GroupdetError(
            f"checkpoint {path}: cannot be read as a groupdet checkpoint ({msg})"
        ) from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise GroupdetError(
            f"checkpoint {path}: not a groupdet detector checkpoint (expected format {FORMAT!r})"
        )
    version = payload.get("format_version")
    if not isinstance(version, int) or version > FORMAT_VERSION or version < 1:
        raise GroupdetError(
            f"checkpoint {path}: format_version {version!r} is not supported (this groupdet reads 1..{FORMAT_VERSION})"
        )
    for key in ("config", "state_dict"):
        if not isinstance(payload.get(key), dict):
            raise GroupdetError(f"checkpoint {path}: entry {key!r} missing or not a mapping")
    recipe = payload.get("recipe")
    if recipe is not None and not isinstance(recipe, dict):
        raise GroupdetError(f"checkpoint {path}: entry 'recipe' is not a mapping")
    members = payload.get("members", [])
    if not isinstance(members, list) or not all(isinstance(m, dict) for m in members):
        raise GroupdetError(f"checkpoint {path}: entry 'members' is not a list of weight mappings")
    inference = payload.get("inference", {})
    k_mode = inference.get("k", "count") if isinstance(inference, dict) else None
    symmetry = inference.get("symmetry", "none") if isinstance(inference, dict) else None
    score = inference.get("score", "product") if isinstance(inference, dict) else None
    try:
        config = from_mapping(DetectorConfig, drop_retired(payload["config"]), where="config")
        check_value(k_mode, [K_MODE], "inference.k")
        check_value(symmetry, [SYMMETRY], "inference.symmetry")
        check_value(score, [SCORE_RULE], "inference.score")
    except ConfigError as exc:
        raise GroupdetError(f"checkpoint {path}: {exc}") from None
    ckpt = Checkpoint(
        config=config,
        state_dict=payload["state_dict"],
        k_mode=k_mode,
        provenance=dict(payload.get("provenance") or {}),
        training=payload.get("training"),
        groupdet_version=str(payload.get("groupdet_version", "?")),
        path=path,
        symmetry=symmetry,
        recipe=recipe,
        score=score,
        members=tuple(members),
    )
    ckpt.build_all()  # validates that the weights fit the config
    return ckpt
