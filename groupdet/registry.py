"""Model specs: one string naming a group detector, as the command line takes it (``--model``).

==========================================  =================================================
``baseline:NAME``                           a baseline of :mod:`groupdet.baselines`: ``giou``,
                                            ``proximity``, ``coherent``, ``threshold``
``baseline:NAME?KEY=VALUE[&KEY=VALUE...]``  with parameters overridden, e.g.
                                            ``baseline:proximity?threshold=1.5``
``pretrained``                              the learned detector shipped with the package
``PATH``                                    a detector checkpoint file
``ensemble:PATH,PATH[,...]``                 checkpoints of one architecture, their
                                            affinities averaged (a deep ensemble)
``blend:SPEC;SPEC[;...]``                    detectors of any of these forms, their
                                            affinities averaged with equal weights and
                                            grouped by average linkage at 0.5
                                            (:mod:`groupdet.blend`)
``MODULE:CLASS[?KEY=VALUE&...]``            a user's own class: ``MODULE`` an importable
                                            module path (installed, on ``PYTHONPATH`` or in
                                            the working directory), ``CLASS`` constructed
                                            with no arguments, or with the given keyword
                                            parameters, e.g. ``mylab.groups:Radius?r=1.2``
==========================================  =================================================

``pretrained``, checkpoint paths and ensembles may end in ``#count``, ``#eigengap``, ``#components``, ``#linkage`` or
``#linkage@CUT`` (how the learned detector picks k; CUT in (0, 1) replaces the checkpoint's linkage cut) and in ``#symmetry=none`` or ``#symmetry=ground`` (whether metric windows are read as
the mean over their turned and mirrored images); see :func:`groupdet.detector.load_detector`.

Every command and every caller that reads a spec as text goes through one parser,
:func:`parse_model_spec` (of :mod:`groupdet.modelspec`, re-exported here with the shipped
model's constants :data:`PRETRAINED`, :func:`pretrained_path` and
:data:`PRETRAINED_SPACING_M`): it says the spec's kind, target, parameters, ``#`` options and
members without loading anything; :func:`load_grouper` builds the detector.

A user's class must build an object with a ``name`` (a string) and a ``predict(window) ->
GroupPrediction`` method (the :class:`~groupdet.grouper.Grouper` protocol; ``predict_many``
is supplied when missing). Parameters are read from text by the class's ``constraints``
(a :class:`groupdet.params.Validated` record, as the baselines are) where it states them,
else by the type of the parameter's annotation or default (``int``, ``float``, ``bool``,
``str``), else as a number or ``true``/``false`` where the text reads as one, else as text.
"""

from __future__ import annotations

import importlib
import inspect
import os
import sys
import typing
from collections.abc import Iterable
from typing import Any

from .baselines import BASELINES, make_baseline
from .blend import Blend, blend_members
from .errors import ConfigError, SpecError, did_you_mean
from .grouper import Grouper, GroupPrediction
from .modelspec import (
    BASELINE_PREFIX,
    BLEND_PREFIX,
    ENSEMBLE_PREFIX,
    KINDS,
    PRETRAINED,
    PRETRAINED_SPACING_M,
    USER_SPEC,
    InferenceOptions,
    ParsedSpec,
    parse_checkpoint_spec,
    parse_inference_options,
    parse_model_spec,
    parse_params,
    pretrained_path,
)
from .params import BOOLEAN, STRING, Interval, check_keys, value_from_text

__all__ = [
    "parse_model_spec",
    "parse_checkpoint_spec",
    "parse_inference_options",
    "ParsedSpec",
    "InferenceOptions",
    "KINDS",
    "PRETRAINED",
    "PRETRAINED_SPACING_M",
    "pretrained_path",
    "BASELINE_PREFIX",
    "ENSEMBLE_PREFIX",
    "BLEND_PREFIX",
    "USER_SPEC",
    "load_grouper",
    "load_user_grouper",
    "parse_baseline_spec",
    "parse_params",
    "read_plain",
    "MODEL_FORMS",
]

MODEL_FORMS = (
    f"baseline:NAME[?KEY=VALUE&...] with NAME one of {', '.join(BASELINES)}",
    "pretrained[#count|#eigengap|#components|#linkage[@CUT]][#symmetry=none|ground|canonical|canonical2]",
    "a checkpoint path[#count|#eigengap|#components|#linkage[@CUT]][#symmetry=none|ground|canonical|canonical2]",
    "ensemble:PATH,PATH[,...][#OPTION...], checkpoints of one architecture averaged",
    "MODULE:CLASS[?KEY=VALUE&...], a class of your own (importable module path)",
    "blend:SPEC;SPEC[;...], detectors whose affinities are averaged and grouped at 0.5",
)


def parse_baseline_spec(spec: str) -> tuple[str, dict[str, str]]:
    """``"baseline:NAME?k=v&k2=v2"`` -> ``("NAME", {"k": "v", "k2": "v2"})``.

    Raises:
        SpecError: not a baseline spec, or a malformed parameter list.
    """
    parsed = parse_model_spec(spec)
    if parsed.kind != "baseline":
        raise SpecError(f"model spec {spec!r}: expected 'baseline:NAME'")
    return parsed.target, dict(parsed.params)


class _WithPredictMany:
    """A user's grouper without ``predict_many``: the same object, with one added that
    calls ``predict`` per window. Every other attribute is the wrapped object's."""

    def __init__(self, inner: Any):
        self.inner = inner

    @property
    def name(self) -> str:
        return self.inner.name

    def predict(self, window) -> GroupPrediction:
        return self.inner.predict(window)

    def predict_many(self, windows: Iterable) -> list[GroupPrediction]:
        return [self.inner.predict(w) for w in windows]

    def __getattr__(self, attr: str) -> Any:
        return getattr(self.inner, attr)

    def __repr__(self) -> str:
        return repr(self.inner)


def _import_module(spec: str, module: str):
    """Import ``module``; the working directory is tried too when it is not on ``sys.path``
    (as for an installed console script), so ``mygroups:Mine`` finds ``./mygroups.py``."""

    def attempt():
        """The module, or None when it is the module itself that is not found (a module it
        imports that is missing is the user's import error, reported as such)."""
        try:
            return importlib.import_module(module)
        except ModuleNotFoundError as exc:
            missing = exc.name or ""
            if not (module == missing or module.startswith(missing + ".")):
                raise SpecError(
                    f"model spec {spec!r}: importing module {module!r} failed: {exc}"
                ) from None
            return None

    found = attempt()
    cwd = os.getcwd()
    if found is None and cwd not in sys.path and "" not in sys.path:
        sys.path.append(cwd)
        try:
            found = attempt()
        finally:
            sys.path.remove(cwd)
    if found is not None:
        return found
    raise SpecError(
        f"model spec {spec!r}: no module named {module!r} (a MODULE:CLASS spec needs a module that Python can "
        f"import: installed, on PYTHONPATH or in the working directory)"
    )


def _text_constraints(cls: type, param: inspect.Parameter) -> list | None:
    """How to read a parameter of ``cls`` from text: the class's own ``constraints`` where
    it states them, else from the annotation's or the default's type; None: no rule."""
    own = getattr(cls, "constraints", None)
    if isinstance(own, dict) and param.name in own:
        return list(own[param.name])
    try:
        hint = typing.get_type_hints(cls.__init__).get(param.name, param.annotation)
    except Exception:  # unresolvable annotations: fall back to the raw one
        hint = param.annotation
    kind = (
        hint
        if isinstance(hint, type)
        else (type(param.default) if param.default is not inspect.Parameter.empty else None)
    )
    if kind is bool:
        return [BOOLEAN]
    if kind is int:
        return [Interval(int, None, None)]
    if kind is float:
        return [Interval(float, None, None)]
    if kind is str:
        return [STRING]
    return None


def read_plain(text: str) -> Any:
    """A ``?KEY=VALUE`` value without a stated type: true/false, none, an int, a float, or
    the text (also read so by simcrowd's navigation policy specs)."""
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    if low == "none":
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def load_user_grouper(spec: str) -> Grouper:
    """The grouper a ``MODULE:CLASS[?KEY=VALUE&...]`` spec names (see the module docstring).

    Raises:
        SpecError: not of that form; no such module (or the module fails to import: the
            message carries its error); no such class (with a "did you mean" among the
            module's classes); an unknown or unreadable parameter; the constructor
            raised; or the object built is not a Grouper (no string ``name``, no callable
            ``predict``).
    """
    spec = str(spec).strip()
    m = USER_SPEC.match(spec)
    if m is None:
        raise SpecError(
            f"model spec {spec!r}: expected MODULE:CLASS[?KEY=VALUE&...], e.g. mypackage.groups:MyGrouper"
        )
    module_name, cls_name, query = m.group("module"), m.group("cls"), m.group("query")
    module = _import_module(spec, module_name)
    cls = getattr(module, cls_name, None)
    if cls is None:
        classes = [
            k for k, v in vars(module).items() if inspect.isclass(v) and not k.startswith("_")
        ]
        raise SpecError(
            f"model spec {spec!r}: module {module_name!r} has no class {cls_name!r}; "
            f"{did_you_mean(cls_name, classes, 'its classes:')}"
        )
    if not inspect.isclass(cls):
        raise SpecError(
            f"model spec {spec!r}: {module_name}.{cls_name} is a {type(cls).__name__}, expected a class"
        )
    params = parse_params(spec, query) if query is not None else {}
    kwargs: dict[str, Any] = {}
    if params:
        try:
            signature = inspect.signature(cls)
        except (TypeError, ValueError):
            raise SpecError(
                f"model spec {spec!r}: cannot read the parameters of {module_name}.{cls_name}"
            ) from None
        accepted = {
            k: p
            for k, p in signature.parameters.items()
            if p.kind in (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
        }
        try:
            check_keys(params, accepted, where=cls_name)
            for key, text in params.items():
                cs = _text_constraints(cls, accepted[key])
                kwargs[key] = (
                    read_plain(text)
                    if cs is None
                    else value_from_text(text, cs, f"{cls_name}.{key}")
                )
        except ConfigError as exc:
            raise SpecError(f"model spec {spec!r}: {exc}") from None
    try:
        obj = cls(**kwargs)
    except Exception as exc:  # the user's constructor: report what it said
        raise SpecError(
            f"model spec {spec!r}: {module_name}.{cls_name}({', '.join(f'{k}={v!r}' for k, v in kwargs.items())}) "
            f"raised {type(exc).__name__}: {exc}"
        ) from None
    name = getattr(obj, "name", None)
    if not callable(getattr(obj, "predict", None)):
        raise SpecError(
            f"model spec {spec!r}: {module_name}.{cls_name} is not a Grouper: it has no predict(window) method "
            f"(groupdet.grouper.Grouper: a 'name' string and predict(window) -> GroupPrediction)"
        )
    if not isinstance(name, str) or not name:
        raise SpecError(
            f"model spec {spec!r}: {module_name}.{cls_name} is not a Grouper: its 'name' is {name!r}, expected "
            f"a non-empty string (groupdet.grouper.Grouper: a 'name' string and predict(window) -> GroupPrediction)"
        )
    if not callable(getattr(obj, "predict_many", None)):
        obj = _WithPredictMany(obj)
    return obj


def load_grouper(spec: str) -> Grouper:
    """The group detector a model spec names (forms in the module docstring).

    The learned detector's module is imported only when the spec asks for it, so
    baselines work without loading torch.

    Returns:
        A :class:`~groupdet.grouper.Grouper` (a baseline's ``name`` is ``baseline:NAME``;
        its parameters are the dataclass fields).

    Raises:
        SpecError: unknown baseline or parameter, a bad ``MODULE:CLASS`` spec
            (:func:`load_user_grouper`), or a spec that is none of the forms (the message
            lists the valid forms).
        GroupdetError: an invalid checkpoint (from :mod:`groupdet.detector`).
    """
    parsed = parse_model_spec(spec)
    spec = parsed.text
    if parsed.kind == "baseline":
        return make_baseline(parsed.target, dict(parsed.params))
    if parsed.kind == "blend":
        return Blend([load_grouper(p) for p in blend_members(spec)])
    if parsed.kind == "user":
        return load_user_grouper(spec)
    if parsed.kind == "checkpoint" and not parsed.checkpoint_path().is_file():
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
    if parsed.kind == "ensemble":  # its members are checked by groupdet.detector.load_ensemble
        return detector.load_ensemble(spec)
    return detector.load_detector(spec)
