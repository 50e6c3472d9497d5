"""Model specs as text: the one parser of the strings that name a group detector, and the
shipped model's constants.

:func:`parse_model_spec` splits a spec (the forms of :mod:`groupdet.registry`, which loads
them and re-exports everything here) into a :class:`ParsedSpec`: its kind, its target, its
``?KEY=VALUE&...`` parameters, its ``#OPTION`` suffixes and its members;
:func:`parse_inference_options` reads the suffixes (``#count``, ``#eigengap``,
``#components``, ``#linkage``, ``#linkage@CUT``, ``#pixel_linkage@CUT``, ``#pixel_halving@S``,
``#symmetry=none|ground|canonical|canonical2``, ``#score=RULE``, ``#fill_gaps=SECONDS``,
``#lift=none|ground``, ``#top_view_blend=W``); :func:`checkpoint_for` resolves a learned
model's spec to its checkpoint file, display name and those options (a :class:`ModelSpec`;
:mod:`groupdet.detector` loads it). Nothing here imports torch or reads a checkpoint: a
spec is checked as text before any work.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from .errors import ConfigError, GroupdetError, SpecError
from .lift import PANORAMA_LIFTS
from .params import Options, check_value
from .scoring import SCORE_RULES
from .symmetry import SYMMETRY

__all__ = [
    "PRETRAINED",
    "PRETRAINED_SPACING_M",
    "pretrained_path",
    "BASELINE_PREFIX",
    "ENSEMBLE_PREFIX",
    "BLEND_PREFIX",
    "K_MODES",
    "USER_SPEC",
    "KINDS",
    "ParsedSpec",
    "InferenceOptions",
    "parse_model_spec",
    "parse_checkpoint_spec",
    "parse_params",
    "parse_inference_options",
    "ModelSpec",
    "checkpoint_for",
]

#: The spec of the learned detector shipped with the package.
PRETRAINED = "pretrained"
#: Meters: the median nearest-neighbour spacing of the shipped checkpoint's metric training
#: windows (``groupdet.train.training_spacing`` over the three UCY scenes and the 16 simulated
#: sequences of its provenance, cut every 3 steps), as measured for the checkpoint shipped
#: before log E35; the one shipped now records its own, 0.7926 m (``provenance["spacing_m"]``,
#: what ``groupdet eval --spacing model`` reads), within a millimetre of it.
PRETRAINED_SPACING_M = 0.792

#: Prefix of a baseline: ``baseline:NAME[?KEY=VALUE&...]``.
BASELINE_PREFIX = "baseline:"
#: Prefix of an ensemble of checkpoints: ``ensemble:A.pt,B.pt[,...][#OPTION...]``.
ENSEMBLE_PREFIX = "ensemble:"
#: Prefix of a blend of detectors: ``blend:SPEC;SPEC[;...]``.
BLEND_PREFIX = "blend:"

#: How the learned detector turns its affinity into groups, i.e. picks k (``#MODE``; the
#: checkpoint's own choice is one of these too).
K_MODES = ("count", "eigengap", "components", "linkage")
_K_MODE = Options(*K_MODES)

#: ``module.path:ClassName`` with an optional ``?KEY=VALUE&...``.
USER_SPEC = re.compile(
    r"^(?P<module>[A-Za-z_][\w]*(?:\.[A-Za-z_][\w]*)*):(?P<cls>[A-Za-z_][\w]*)(?:\?(?P<query>.*))?$"
)

#: The kinds of :class:`ParsedSpec`.
KINDS = ("baseline", "pretrained", "checkpoint", "ensemble", "blend", "user")


def pretrained_path() -> Path:
    """Path of the checkpoint shipped in ``groupdet/weights/pretrained.pt``."""
    return Path(str(resources.files("groupdet") / "weights" / "pretrained.pt"))


def parse_params(spec: str, query: str, label: str = "model spec") -> dict[str, str]:
    """``"k=v&k2=v2"`` -> ``{"k": "v", "k2": "v2"}`` (the part of ``spec`` after ``?``).

    ``label`` opens the error messages (``"model spec"``; simcrowd's navigation policy specs
    pass ``"--policy"``).

    Raises:
        SpecError: an item without ``=``, an empty key or value, or a key given twice.
    """
    params: dict[str, str] = {}
    for item in query.split("&"):
        key, eq, value = item.partition("=")
        key, value = key.strip(), value.strip()
        if not eq or not key or not value:
            raise SpecError(f"{label} {spec!r}: parameter {item!r}: expected KEY=VALUE")
        if key in params:
            raise SpecError(f"{label} {spec!r}: parameter {key!r} given twice")
        params[key] = value
    return params


@dataclass(frozen=True)
class InferenceOptions:
    """What a learned model spec's ``#`` suffixes set; None: the checkpoint's own choice.

    Attributes:
        k_mode: one of :data:`K_MODES`.
        symmetry: ``"none"``, ``"ground"``, ``"canonical"`` or ``"canonical2"`` (:mod:`groupdet.symmetry`).
        linkage_cut: average linkage's cut in (0, 1) (``#linkage@CUT``; k_mode ``linkage``).
        score: the score rule per person, one of :data:`groupdet.grouper.SCORE_RULES`
            (``#score=RULE``).
        fill_gaps: seconds of missed boxes inside a track filled in before the network reads
            it, >= 0, ``inf`` for every gap (``#fill_gaps=SECONDS``;
            ``groupdet.nn.DetectorConfig.fill_gaps``).
        pixel_linkage_cut: average linkage's cut for pixel windows, in (0, 1)
            (``#pixel_linkage@CUT``; ``DetectorConfig.pixel_linkage_cut``).
        pixel_cut_per_halving: the pixel cut's rise per halving of a pixel window shorter
            than the network's, in [0, 1] (``#pixel_halving@S``;
            ``DetectorConfig.pixel_cut_per_halving``).
        panorama_lift: ``"none"`` or ``"ground"`` (``#lift=VALUE``;
            ``DetectorConfig.panorama_lift``, :mod:`groupdet.lift`).
        top_view_blend: the weight in [0, 1] of ``baseline:proximity``'s affinity in windows
            given in meters (``#top_view_blend=W``; ``DetectorConfig.top_view_blend``).
        pinhole_lift: ``"none"`` or ``"ground"`` (``#pinhole_lift=VALUE``;
            ``DetectorConfig.pinhole_lift``): pinhole windows with intrinsics read on the ground.
        attention_neighbours: K > 0: each person attends to the K people nearest by the
            track distance only (``#attention_neighbours=K``, 0 for everyone;
            ``DetectorConfig.attention_neighbours``).
        network: read only this one of the checkpoint's networks (``#network=K``, from 0;
            a checkpoint of several networks, :class:`groupdet.checkpoint.Checkpoint`'s
            ``members``, is otherwise read with all of them).
    """

    k_mode: str | None = None
    symmetry: str | None = None
    linkage_cut: float | None = None
    score: str | None = None
    fill_gaps: float | None = None
    pixel_linkage_cut: float | None = None
    pixel_cut_per_halving: float | None = None
    panorama_lift: str | None = None
    top_view_blend: float | None = None
    network: int | None = None
    attention_neighbours: int | None = None
    pinhole_lift: str | None = None


def _in_open_unit(v: float) -> bool:
    return 0.0 < v < 1.0


#: What a cut option expects after its ``NAME@``.
_CUT = "CUT with CUT a number in (0, 1)"


def _number_after(opt: str, prefix: str, ok: Callable[[float], bool], what: str) -> float:
    """The number after ``prefix`` in the option ``opt`` (``NAME@NUMBER``), checked by ``ok``.

    Raises:
        ConfigError: not a number, or ``ok`` refuses it (``"expected {prefix}{what}"``).
    """
    try:
        value = float(opt[len(prefix) :])
    except ValueError:
        value = float("nan")
    if not ok(value):
        raise ConfigError(f"'#{opt}'", f"expected {prefix}{what}")
    return value


def _checked(value: str, allowed: list, key: str) -> str:
    check_value(value, allowed, key)
    return value


def _number(value: str, ok: Callable[[float], bool], key: str, expected: str) -> float:
    """``value`` as a number that ``ok`` accepts (ConfigError ``key``: ``expected ...``)."""
    try:
        number = float(value)
    except ValueError:
        number = float("nan")
    if not ok(number):
        raise ConfigError(key, f"expected {expected}, got {value!r}")
    return number


def _whole(value: str, key: str) -> int:
    """``value`` as an integer >= 0 (ConfigError ``key`` otherwise)."""
    return int(_number(value, lambda x: x >= 0 and x == int(x), key, "an integer >= 0"))


#: The ``#KEY=VALUE`` options: each one's parser of its value (raising ConfigError).
_KEYED: dict[str, Callable[[str], object]] = {
    "symmetry": lambda v: _checked(v, [SYMMETRY], "symmetry"),
    "score": lambda v: _checked(v, [Options(*SCORE_RULES)], "score"),
    "fill_gaps": lambda v: _number(v, lambda x: x >= 0, "fill_gaps", "seconds >= 0 (or inf)"),
    "lift": lambda v: _checked(v, [Options(*PANORAMA_LIFTS)], "lift"),
    "pinhole_lift": lambda v: _checked(v, [Options(*PANORAMA_LIFTS)], "pinhole_lift"),
    "top_view_blend": lambda v: _number(
        v, lambda x: 0.0 <= x <= 1.0, "top_view_blend", "a weight in [0, 1]"
    ),
    "network": lambda v: _whole(v, "network"),
    "attention_neighbours": lambda v: _whole(v, "attention_neighbours"),
}


def parse_inference_options(spec: str, options: Sequence[str]) -> InferenceOptions:
    """The :class:`InferenceOptions` of ``options``, the ``#`` suffixes of ``spec`` (without
    their ``#``), e.g. ``["linkage@0.6", "symmetry=none"]``.

    Raises:
        SpecError: an unknown option, a cut outside (0, 1), or a k mode or symmetry given twice
            (``"model spec 'S': after '#': ..."``).
    """
    mode = cut = pixel_cut = halving = None
    keyed: dict[str, object] = {}
    for opt in options:
        key, eq, value = opt.partition("=")
        try:
            if opt.startswith("pixel_halving@"):
                number = _number_after(
                    opt, "pixel_halving@", lambda v: 0.0 <= v <= 1.0, "S with S a number in [0, 1]"
                )
                if halving is not None:
                    raise ConfigError("pixel_halving", "given twice")
                halving = number
            elif opt.startswith("pixel_linkage@"):
                number = _number_after(opt, "pixel_linkage@", _in_open_unit, _CUT)
                if pixel_cut is not None:
                    raise ConfigError("pixel_linkage", "given twice")
                pixel_cut = number
            elif opt.startswith("linkage@"):
                cut = _number_after(opt, "linkage@", _in_open_unit, _CUT)
                if mode is not None:
                    raise ConfigError("k mode", f"given twice ({mode!r} and {opt!r})")
                mode = "linkage"
            elif eq and key in _KEYED:
                if keyed.get(key) is not None:
                    raise ConfigError(key, "given twice")
                keyed[key] = _KEYED[key](value)
            elif eq:
                raise ConfigError(
                    f"'#{opt}'",
                    f"expected a k mode ({', '.join(K_MODES)}), symmetry=VALUE, score=RULE, "
                    "fill_gaps=SECONDS, lift=none|ground, pinhole_lift=none|ground, "
                    "top_view_blend=W, attention_neighbours=K or network=K",
                )
            else:
                check_value(opt, [_K_MODE], "k mode")
                if mode is not None:
                    raise ConfigError("k mode", f"given twice ({mode!r} and {opt!r})")
                mode = opt
        except ConfigError as exc:
            raise SpecError(f"model spec {spec!r}: after '#': {exc}") from None
    return InferenceOptions(
        mode,
        keyed.get("symmetry"),
        cut,
        keyed.get("score"),
        keyed.get("fill_gaps"),
        pixel_cut,
        halving,
        keyed.get("lift"),
        keyed.get("top_view_blend"),
        keyed.get("network"),
        keyed.get("attention_neighbours"),
        keyed.get("pinhole_lift"),
    )


@dataclass(frozen=True)
class ParsedSpec:
    """A model spec split into its parts (:func:`parse_model_spec`).

    Attributes:
        text: the spec as given, stripped.
        kind: one of :data:`KINDS`.
        target: a baseline's NAME, ``"pretrained"``, a checkpoint's path as written (``~``
            not expanded), a user's ``MODULE:CLASS``; ``""`` for an ensemble or a blend.
        params: the ``?KEY=VALUE&...`` parameters of a baseline or a user's class.
        options: the ``#`` suffixes of ``pretrained``, a checkpoint or an ensemble, without
            their ``#`` (read by :meth:`inference`).
        members: an ensemble's checkpoint specs, a blend's model specs (stripped; an empty
            one stays empty: their owners say how many they need).
    """

    text: str
    kind: str
    target: str = ""
    params: Mapping[str, str] = field(default_factory=dict)
    options: tuple[str, ...] = ()
    members: tuple[str, ...] = ()

    @property
    def learned(self) -> bool:
        """Whether the spec names checkpoints (``pretrained``, a checkpoint, an ensemble)."""
        return self.kind in ("pretrained", "checkpoint", "ensemble")

    def inference(self) -> InferenceOptions:
        """The inference options of its ``#`` suffixes (:func:`parse_inference_options`)."""
        return parse_inference_options(self.text, self.options)

    def checkpoint_path(self) -> Path:
        """The checkpoint file of a ``pretrained`` or checkpoint spec (``~`` expanded; not
        checked to exist)."""
        if self.kind == "pretrained":
            return pretrained_path()
        if self.kind != "checkpoint":
            raise SpecError(f"model spec {self.text!r}: a {self.kind} spec names no one checkpoint")
        return Path(os.path.expanduser(self.target))


def parse_model_spec(spec: str) -> ParsedSpec:
    """Split a model spec into its parts; see :mod:`groupdet.registry` for the forms.

    A spec without a prefix is ``pretrained``, a checkpoint (an existing file), a user's
    ``MODULE:CLASS`` (the form matches and no such file exists), else a checkpoint whose
    file is missing (the loader says so). Members and options are split, not loaded.

    Raises:
        SpecError: a malformed ``?KEY=VALUE&...`` list.
    """
    text = str(spec).strip()
    if text.startswith(BASELINE_PREFIX):
        name, sep, query = text[len(BASELINE_PREFIX) :].partition("?")
        return ParsedSpec(text, "baseline", name.strip(), parse_params(text, query) if sep else {})
    if text.startswith(BLEND_PREFIX):
        members = tuple(p.strip() for p in text[len(BLEND_PREFIX) :].split(";"))
        return ParsedSpec(text, "blend", members=members)
    if text.startswith(ENSEMBLE_PREFIX):
        body, hash_, options = text[len(ENSEMBLE_PREFIX) :].partition("#")
        members = tuple(p.strip() for p in body.split(","))
        return ParsedSpec(
            text, "ensemble", options=tuple(options.split("#")) if hash_ else (), members=members
        )
    parsed = parse_checkpoint_spec(text)
    if parsed.kind == "checkpoint" and not parsed.checkpoint_path().is_file():
        m = USER_SPEC.match(text)
        if m is not None:
            query = m.group("query")
            params = parse_params(text, query) if query is not None else {}
            return ParsedSpec(text, "user", f"{m.group('module')}:{m.group('cls')}", params)
    return parsed


def parse_checkpoint_spec(spec: str) -> ParsedSpec:
    """``pretrained`` or a checkpoint path, each with its ``#`` suffixes, as a
    :class:`ParsedSpec` of kind ``"pretrained"`` or ``"checkpoint"`` (the file is not looked
    at: any other text is a path)."""
    text = str(spec).strip()
    base, *options = text.split("#")
    kind = "pretrained" if base == PRETRAINED else "checkpoint"
    return ParsedSpec(text, kind, base, options=tuple(options))


@dataclass(frozen=True)
class ModelSpec:
    """A learned detector's model spec, parsed (:func:`checkpoint_for`).

    Attributes:
        path: the checkpoint file.
        name: ``"pretrained"`` or ``"detector:FILE"``.
        options: the inference options its ``#`` suffixes set (None: the checkpoint's own).
    """

    path: Path
    name: str
    options: InferenceOptions = field(default_factory=InferenceOptions)


def checkpoint_for(spec: str) -> ModelSpec:
    """The checkpoint file a model spec names, its display name and its inference options.

    Args:
        spec: ``"pretrained"`` (the shipped checkpoint) or a checkpoint path (``~`` expanded),
            either optionally followed by inference options, each after a ``#``: a k mode
            (``#count``, ``#eigengap``, ``#components``, ``#linkage``, or ``#linkage@CUT``:
            average linkage with ``DetectorConfig.linkage_cut`` = CUT, in (0, 1), for every
            window, whatever its length, unless ``#pixel_linkage@CUT`` sets the pixel windows'
            cut and ``#pixel_halving@S`` its rise per halving of a short pixel window) and
            ``#symmetry=none``, ``#symmetry=ground``, ``#symmetry=canonical`` or ``#symmetry=canonical2``
            (:mod:`groupdet.symmetry`), ``#score=RULE`` (:data:`groupdet.scoring.SCORE_RULES`)
            ``#fill_gaps=SECONDS`` (``DetectorConfig.fill_gaps``; ``inf`` for every gap),
            ``#lift=none|ground`` (``DetectorConfig.panorama_lift``, :mod:`groupdet.lift`) and
            ``#top_view_blend=W`` (``DetectorConfig.top_view_blend``, in [0, 1]) and
            ``#network=K`` (only the K-th of a checkpoint's networks, from 0),
            e.g. ``pretrained#linkage@0.6#symmetry=none``.

    Returns:
        A :class:`ModelSpec`: ``name`` is ``"pretrained"`` or ``"detector:FILE"``; its
        ``options`` are None where the spec does not set them (the checkpoint's own choice).
        The path is not checked to exist, except the shipped one.

    Raises:
        GroupdetError: an unknown option, or one given twice, or the shipped checkpoint is missing.
    """
    parsed = parse_checkpoint_spec(spec)
    options = parsed.inference()
    if parsed.kind == "pretrained":
        path = pretrained_path()
        if not path.is_file():
            raise GroupdetError(
                f"model spec 'pretrained': the shipped checkpoint {path} is missing from this install"
            )
        return ModelSpec(path, PRETRAINED, options)
    path = parsed.checkpoint_path()
    return ModelSpec(path, f"detector:{path.name}", options)
