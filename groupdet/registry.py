"""Model specs: one string naming a group detector, as the command line takes it (``--model``).

==========================================  =================================================
``baseline:NAME``                           a baseline of :mod:`groupdet.baselines`: ``giou``,
                                            ``proximity``, ``coherent``, ``threshold``
``baseline:NAME?KEY=VALUE[&KEY=VALUE...]``  with parameters overridden, e.g.
                                            ``baseline:proximity?threshold=1.5``
``pretrained``                              the learned detector shipped with the package
``PATH``                                    a detector checkpoint file
==========================================  =================================================

``pretrained`` and checkpoint paths may end in ``#count``, ``#eigengap`` or ``#components`` (how the learned
detector picks k, see :func:`groupdet.detector.load_detector`).
"""

from __future__ import annotations

import importlib
import os
from pathlib import Path

from .baselines import BASELINES, make_baseline
from .errors import SpecError
from .grouper import Grouper

__all__ = ["load_grouper", "parse_baseline_spec", "MODEL_FORMS"]

MODEL_FORMS = (
    f"baseline:NAME[?KEY=VALUE&...] with NAME one of {', '.join(BASELINES)}",
    "pretrained[#count|#eigengap|#components]",
    "a checkpoint path[#count|#eigengap|#components]",
)


def parse_baseline_spec(spec: str) -> tuple[str, dict[str, str]]:
    """``"baseline:NAME?k=v&k2=v2"`` -> ``("NAME", {"k": "v", "k2": "v2"})``.

    Raises:
        SpecError: not a baseline spec, or a malformed parameter list.
    """
    if not spec.startswith("baseline:"):
        raise SpecError(f"model spec {spec!r}: expected 'baseline:NAME'")
    body = spec[len("baseline:") :]
    name, sep, query = body.partition("?")
    params: dict[str, str] = {}
    if sep:
        for item in query.split("&"):
            key, eq, value = item.partition("=")
            key, value = key.strip(), value.strip()
            if not eq or not key or not value:
                raise SpecError(f"model spec {spec!r}: parameter {item!r}: expected KEY=VALUE")
            if key in params:
                raise SpecError(f"model spec {spec!r}: parameter {key!r} given twice")
            params[key] = value
    return name.strip(), params


def load_grouper(spec: str) -> Grouper:
    """The group detector a model spec names (forms in the module docstring).

    The learned detector's module is imported only when the spec asks for it, so
    baselines work without loading torch.

    Returns:
        A :class:`~groupdet.grouper.Grouper` (a baseline's ``name`` is ``baseline:NAME``;
        its parameters are the dataclass fields).

    Raises:
        SpecError: unknown baseline or parameter, or a spec that is neither a baseline,
            ``pretrained`` nor an existing file (the message lists the valid forms).
        GroupdetError: an invalid checkpoint (from :mod:`groupdet.detector`).
    """
    spec = str(spec).strip()
    if spec.startswith("baseline:"):
        name, params = parse_baseline_spec(spec)
        return make_baseline(name, params)
    base = spec.partition("#")[0]
    if base != "pretrained" and not Path(os.path.expanduser(base)).is_file():
        raise SpecError(
            f"model spec {spec!r}: not a baseline, 'pretrained' or an existing checkpoint file; "
            f"expected one of: {'; '.join(MODEL_FORMS)}"
        )
    try:
        detector = importlib.import_module("groupdet.detector")
    except ImportError as exc:  # pragma: no cover - depends on the install
        raise SpecError(
            f"model spec {spec!r}: the learned detector is not available ({exc}); "
            f"valid baselines: {', '.join(BASELINES)}"
        ) from None
    return detector.load_detector(spec)
