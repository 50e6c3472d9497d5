"""Training recipes: everything a trained model depends on, in one validated record.

A recipe is a YAML file (``recipes/shipped.yaml`` makes the shipped model) with these
sections; every key may be left out and then takes its default, the paper's setting
(``docs/recipes.md`` lists them all):

- ``model``: the architecture, the fields of :class:`~groupdet.nn.DetectorConfig` (but its
  ``linkage_cut``, ``fill_gaps``, ``pixel_linkage_cut``, ``pixel_cut_per_halving``,
  ``pixel_window_frames``, ``pixel_window_seconds``, ``pixel_distance_frames``,
  ``panorama_lift`` and ``top_view_blend``, inference settings), plus ``ablation`` (``none`` or one of
  :data:`~groupdet.nn.config.ABLATIONS`: switches that field on);
- ``loss``: the fields of :class:`~groupdet.losses.LossConfig`;
- ``optim``: the optimisation fields of :class:`~groupdet.train.TrainConfig` (epochs, lr and
  its plateau schedule, batch size, gradient clip, weight decay, affinity prior, threads);
- ``data``: ``train``, a list of ``{spec: SPEC, weight: W}`` (or ``"SPEC[@W]"``; the data specs
  of :mod:`groupdet.datasets.spec`, in the order their windows are drawn), ``val``, a list of
  specs, ``key_every`` (ETH/UCY training windows every K annotation steps; validation uses the
  protocol's 5), ``augment`` (the fields of :class:`~groupdet.augment.AugmentConfig`) and
  ``prepare`` (the command that makes the files the specs read, or null);
- ``selection``: ``k``, how the epoch and the k rule are chosen: ``best`` (each epoch's best k
  rule on ``data.val``, the best epoch kept) or one k rule fixed a priori;
- ``inference``: what the checkpoint does with its affinity: ``k`` (``selected``: the rule the
  selection chose, or one of :data:`~groupdet.checkpoint.K_MODES`), ``symmetry``,
  ``linkage_cut``, ``pixel_linkage_cut`` (the cut for pixel windows; null: ``linkage_cut``),
  ``pixel_cut_per_halving``, ``pixel_window_frames`` and ``pixel_window_seconds`` (the pixel
  cut's rise per halving of a pixel window shorter than the network's, in frames or seconds),
  ``pixel_distance_frames`` (``union`` or ``shared``: the frames a pixel window's track
  distance averages over; training reads it too),
  ``fill_gaps`` (seconds of missed boxes inside a track filled in before the
  network reads it, :func:`groupdet.tracks.fill_gaps`), ``panorama_lift`` (``none`` or
  ``ground``: 360-degree panorama windows read on the ground plane, :mod:`groupdet.lift`;
  training and its selection read them as pixels), ``top_view_blend`` (the weight in [0, 1]
  of ``baseline:proximity``'s affinity averaged with the network's in windows given in
  meters; training and its selection read the network alone) and ``score`` (the score per person,
  :data:`groupdet.scoring.SCORE_RULES`);
- ``seed``: seeds initialisation, sampling and augmentation;
- ``members`` (1 by default): how many networks are trained, the k-th with seed
  ``seed + k`` and everything else the same; the checkpoint holds them all and the detector
  averages their affinities (a deep ensemble; :func:`train_recipe`).

The keys of ``model``, ``loss``, ``optim`` and ``data.augment`` are those dataclasses' fields
and are checked by their constraints (:mod:`groupdet.params`). A file's errors read
``FILE:LINE: key.path: message`` (:class:`RecipeError`), with a "did you mean" for a misspelt
key; ``--set key.path=VALUE`` overrides (:meth:`Recipe.with_overrides`) go through the same
checks. :meth:`Recipe.to_yaml` writes a complete recipe that loads back equal, as the
checkpoints of :func:`train_recipe` store it (``recipe`` entry) and ``groupdet info`` prints it.
"""

from __future__ import annotations

import copy
import json
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .augment import AugmentConfig
from .checkpoint import K_MODES
from .datasets.spec import load_samples, parse_data_spec
from .errors import ConfigError
from .fileio import atomic_write_text
from .losses import LossConfig
from .nn.config import DetectorConfig
from .params import check_keys, value_from_text
from .recipe_schema import (
    INFERENCE_FIELDS,
    RETIRED,
    SECTIONS,
    RecipeError,
)
from .recipe_schema import Field as _Field
from .recipe_schema import built as _built
from .recipe_schema import join_key as _join
from .recipe_schema import normal_value as _normal
from .recipe_schema import resolve as _resolve
from .recipe_schema import schema as _schema
from .train import StreamingSet, TrainConfig, TrainingSet, TrainResult, train
from .yamlio import LocatedError, dump_yaml, load_yaml

__all__ = [
    "Recipe",
    "RecipeError",
    "SECTIONS",
    "RETIRED",
    "INFERENCE_FIELDS",
    "load_recipe",
    "recipe_from_text",
    "train_recipe",
]


class Recipe:
    """A complete, validated training recipe; immutable (:meth:`with_overrides` makes a new
    one). Two recipes are equal when every value is.

    Args:
        data: a mapping of :data:`SECTIONS` (missing keys take their defaults).
        source: the file it was read from, for messages.
        marks: key path -> (line of the key, line of the value) in ``source``, or the
            ``"--set TEXT"`` that gave it.

    Raises:
        RecipeError: at the first invalid key (``FILE:LINE:`` when ``marks`` know it).
    """

    __slots__ = ("_values", "source", "_marks")

    def __init__(
        self,
        data: Mapping[str, Any] | None = None,
        *,
        source: str | None = None,
        marks: Mapping[str, tuple[int, int] | str] | None = None,
    ) -> None:
        object.__setattr__(self, "source", source)
        object.__setattr__(self, "_marks", dict(marks or {}))
        try:
            values = _resolve(_schema(), data, "")
            object.__setattr__(self, "_values", values)
            self.detector_config()
            self.train_config()
            if not values["data"]["train"]:
                raise ConfigError(
                    "data.train", "no training data; expected a list of {spec: SPEC, weight: W}"
                )
            if (
                values["optim"]["symmetry"] == "canonical"
                and values["inference"]["symmetry"] != "canonical"
            ):
                raise ConfigError(
                    "inference.symmetry",
                    f"{values['inference']['symmetry']!r} for a network trained on canonical "
                    "images (optim.symmetry: canonical), which must read them: expected "
                    "'canonical'",
                )
            if not values["data"]["val"] and values["selection"]["k"] == "best":
                raise ConfigError(
                    "data.val",
                    "no validation data to choose the epoch and the k rule on; give data.val, "
                    "or fix the k rule (selection.k: one of " + ", ".join(K_MODES) + ")",
                )
        except RecipeError:
            raise
        except ConfigError as exc:
            raise self._error(exc.key, exc.message, exc.unknown_key) from None

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"Recipe is immutable; use with_overrides (setting {name})")

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Recipe) and self._values == other._values

    def __hash__(self) -> int:
        return hash(json.dumps(self._values, sort_keys=True))

    def __repr__(self) -> str:
        return f"Recipe({self._values!r})"

    # -- reading -------------------------------------------------------------------------

    def where(self, key: str) -> str:
        """Where ``key`` (or the nearest enclosing key given) was set: ``"FILE:LINE"`` in the
        file the recipe was read from, ``"--set TEXT"`` for an override; ``""`` when unknown."""
        probe = key
        while probe:
            mark = self._marks.get(probe)
            if isinstance(mark, str):
                return mark
            if mark is not None and self.source:
                return f"{self.source}:{mark[1]}"
            trimmed = re.sub(r"(\.[^.\[\]]+|\[\d+\])$", "", probe)
            if trimmed == probe:
                break
            probe = trimmed
        return f"{self.source}:1" if self.source else ""

    def _error(self, key: str, message: str, unknown_key: bool = False) -> RecipeError:
        where = self.where(key)
        if unknown_key and isinstance(self._marks.get(key), tuple) and self.source:
            where = f"{self.source}:{self._marks[key][0]}"
        return RecipeError(key, message, where, unknown_key)

    def to_dict(self) -> dict[str, Any]:
        """Every value, as plain data (what a checkpoint's ``recipe`` entry holds)."""
        return copy.deepcopy(self._values)

    def get(self, key: str) -> Any:
        """The value at a dotted key path (``"optim.lr"``, ``"data.augment"``)."""
        value: Any = self._values
        for part in key.split("."):
            if not isinstance(value, Mapping) or part not in value:
                raise ConfigError(key, "no such key in a recipe")
            value = value[part]
        return copy.deepcopy(value)

    model = property(lambda self: self.get("model"), doc="The ``model`` section (a copy).")
    loss = property(lambda self: self.get("loss"), doc="The ``loss`` section (a copy).")
    optim = property(lambda self: self.get("optim"), doc="The ``optim`` section (a copy).")
    data = property(lambda self: self.get("data"), doc="The ``data`` section (a copy).")
    selection = property(lambda self: self.get("selection"), doc="The ``selection`` section.")
    inference = property(lambda self: self.get("inference"), doc="The ``inference`` section.")
    seed = property(lambda self: self._values["seed"], doc="The seed (int).")
    members = property(
        lambda self: self._values["members"], doc="How many networks are trained (int)."
    )

    def member(self, k: int) -> Recipe:
        """The recipe of the ``k``-th network of a ``members`` recipe: one network, seeded
        ``seed + k``."""
        return self.with_overrides([f"seed={self.seed + k}", "members=1"])

    def detector_config(self) -> DetectorConfig:
        """The architecture to train: ``model`` with its ablation, ``inference.linkage_cut``
        and ``inference.fill_gaps``."""
        model = dict(self._values["model"])
        ablation = model.pop("ablation")
        inf = {k: self._values["inference"][k] for k in INFERENCE_FIELDS}
        return _built(
            lambda: DetectorConfig(**model, **inf).with_ablation(ablation),
            {"DetectorConfig": "model"},
        )

    def train_config(self) -> TrainConfig:
        """The optimisation settings: ``optim``, ``loss``, ``data.augment``, ``selection.k``
        (``best``: None) and ``seed``."""
        v = self._values
        k = v["selection"]["k"]
        return _built(
            lambda: TrainConfig(
                **v["optim"],
                seed=v["seed"],
                loss=_built(lambda: LossConfig(**v["loss"]), {"LossConfig": "loss"}),
                augment=_built(
                    lambda: AugmentConfig(**v["data"]["augment"]),
                    {"AugmentConfig": "data.augment"},
                ),
                k_mode=None if k == "best" else k,
            ),
            {"TrainConfig": "optim"},
        )

    # -- writing -------------------------------------------------------------------------

    def to_yaml(self, header: str | None = None) -> str:
        """The complete recipe as YAML (:func:`recipe_from_text` reads it back equal);
        ``header`` lines become ``#`` comments above it."""
        values = self.to_dict()
        body = dump_yaml(values, inline=("data.train",))
        lines = [f"# {line}".rstrip() for line in (header or "").splitlines()]
        return "\n".join([*lines, body.rstrip("\n")]) + "\n"

    def with_overrides(self, overrides: Sequence[str]) -> Recipe:
        """A copy with ``key.path=VALUE`` overrides applied in order, each checked as a file's
        value is: a scalar key reads VALUE by its constraints
        (:func:`groupdet.params.value_from_text`: ``optim.lr=1e-3``, ``data.prepare=none``), a
        list or section reads it as YAML flow text (``data.val=[ucy:zara02, ucy:students03]``).

        Raises:
            RecipeError: ``"--set TEXT: key.path: message"`` for the first bad override.
        """
        values, marks = self.to_dict(), dict(self._marks)
        schema = _schema()
        for text in overrides:
            key, eq, raw = str(text).partition("=")
            key = key.strip()
            try:
                if not eq or not key:
                    raise ConfigError("", "expected KEY.PATH=VALUE, e.g. optim.lr=1e-3")
                kind, parent, last = schema, values, ""
                parts = key.split(".")
                for i, part in enumerate(parts):
                    where = ".".join(parts[:i])
                    if not isinstance(kind, dict):
                        raise ConfigError(key, f"{where} is a value, not a section")
                    check_keys({part: None}, kind, where)
                    kind, last = kind[part], part
                    if i < len(parts) - 1:
                        parent = parent[part]
                if isinstance(kind, _Field):
                    value = value_from_text(raw, kind.constraints, key)
                else:
                    value = _yaml_value(raw, key)
                parent[last] = value
                for m in [m for m in marks if m == key or m.startswith((key + ".", key + "["))]:
                    del marks[m]
                marks[key] = f"--set {text}"
                Recipe(values)
            except ConfigError as exc:
                raise RecipeError(exc.key, exc.message, f"--set {text}", exc.unknown_key) from None
        return Recipe(values, source=self.source, marks=marks)

    def check_data(self) -> None:
        """Check, before any work, that every data spec's files are there.

        Raises:
            RecipeError: at the first spec whose file or folder is missing, quoting
                ``data.prepare`` (the command that makes them) when the recipe has one.
        """
        d = self._values["data"]
        keyed = [(f"data.train[{i}].spec", s["spec"]) for i, s in enumerate(d["train"])]
        keyed += [(f"data.val[{i}]", s) for i, s in enumerate(d["val"])]
        for key, spec in keyed:
            parsed = parse_data_spec(spec)
            if parsed.source is not None:  # made on the fly: no files
                continue
            path = parsed.path
            if not path.exists():
                hint = f"; make it with: {d['prepare']}" if d["prepare"] else ""
                raise self._error(key, f"{spec}: no such file or folder {path}{hint}")

    def training_sets(self, progress: bool = False) -> list[TrainingSet | StreamingSet]:
        """The training windows of ``data.train``, one set per entry in order
        (``data.key_every`` for ETH/UCY scenes); a plugin's source (``sim:``) becomes a
        :class:`~groupdet.train.StreamingSet` drawing new windows every epoch from the
        recipe's seed and the entry's index."""
        d = self._values["data"]
        out: list[TrainingSet | StreamingSet] = []
        for index, s in enumerate(d["train"]):
            parsed = parse_data_spec(s["spec"])
            if parsed.source is not None:
                out.append(
                    StreamingSet(s["spec"], _draw(parsed.source, self.seed, index), s["weight"])
                )
                continue
            samples = load_samples(parsed, progress=progress, key_every=d["key_every"])
            out.append(TrainingSet(s["spec"], [x.window for x in samples], s["weight"]))
        return out

    def val_windows(self, progress: bool = False) -> list:
        """The validation windows of ``data.val`` (the protocol's key frames; a plugin's
        source: its fixed windows, the same every epoch and every seed), in order."""
        return [
            s.window
            for spec in self._values["data"]["val"]
            for s in load_samples(spec, progress=progress)
        ]

    def checkpoint_entries(self) -> dict[str, Any]:
        """What every checkpoint trained from this recipe carries besides its weights
        (keyword arguments of :func:`groupdet.checkpoint.save_checkpoint`): the recipe, its
        symmetry, its score rule and, when ``inference.k`` is fixed, its k rule."""
        inf = self._values["inference"]
        fixed = {} if inf["k"] == "selected" else {"k_mode": inf["k"]}
        return {
            "recipe": self.to_dict(),
            "symmetry": inf["symmetry"],
            "score": inf["score"],
            **fixed,
        }


def _draw(source: Any, seed: int, index: int):
    """``epoch -> windows`` of a plugin's source for training set ``index`` of a run seeded
    ``seed``."""

    def draw(epoch: int) -> list:
        return [x.window for x in source.samples("train", seed=seed, stream=index, epoch=epoch)]

    return draw


def _yaml_value(text: str, key: str) -> Any:
    try:
        return load_yaml(text, "--set")[0]
    except LocatedError as exc:
        raise ConfigError(key, exc.message) from None


def recipe_from_text(text: str, source: str = "<recipe>") -> Recipe:
    """A recipe from YAML text; errors name ``source`` and the line."""
    try:
        data, marks = load_yaml(text, source)
    except LocatedError as exc:
        raise RecipeError(exc.key, exc.message, exc.where) from None
    return Recipe(data, source=source, marks=marks)


def load_recipe(path: str | os.PathLike) -> Recipe:
    """Read a recipe file (safe YAML).

    Raises:
        RecipeError: the file is missing or unreadable, or a value is invalid
            (``FILE:LINE: key.path: message``).
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        why = "no such file" if isinstance(exc, FileNotFoundError) else type(exc).__name__
        raise RecipeError("", why, str(p)) from None
    return recipe_from_text(text, str(p))


def train_recipe(
    recipe: Recipe,
    out_dir: str | os.PathLike,
    *,
    resume: bool = False,
    progress: bool = True,
    provenance: Mapping[str, Any] | None = None,
    train_sets: Sequence[TrainingSet] | None = None,
    val_windows: Sequence | None = None,
) -> TrainResult:
    """Train what ``recipe`` says into ``out_dir`` (:func:`groupdet.train.train`): its
    ``recipe.yaml`` is written first, every checkpoint carries the recipe and its inference
    settings (:meth:`Recipe.checkpoint_entries`). ``train_sets`` / ``val_windows``: the
    windows already loaded from ``data`` (:meth:`Recipe.training_sets`,
    :meth:`Recipe.val_windows`); loaded here when None."""
    if recipe.members > 1:
        return _train_members(
            recipe,
            Path(out_dir),
            resume=resume,
            progress=progress,
            provenance=provenance,
            train_sets=train_sets,
            val_windows=val_windows,
        )
    if train_sets is None:
        recipe.check_data()
        train_sets = recipe.training_sets(progress=progress)
    if val_windows is None:
        val_windows = recipe.val_windows(progress=progress)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "recipe.yaml", recipe.to_yaml())
    return train(
        recipe.detector_config(),
        train_sets,
        val_windows,
        recipe.train_config(),
        out,
        resume=resume,
        progress=progress,
        provenance=dict(provenance or {}),
        checkpoint=recipe.checkpoint_entries(),
    )


#: The folder of a ``members`` recipe's k-th network inside the run's output folder.
MEMBER_FOLDER = "member-{k}"


def _train_members(
    recipe: Recipe,
    out: Path,
    *,
    resume: bool,
    progress: bool,
    provenance: Mapping[str, Any] | None,
    train_sets: Sequence[TrainingSet] | None,
    val_windows: Sequence | None,
) -> TrainResult:
    """:func:`train_recipe` of a recipe with ``members`` > 1: each network trained in
    ``out/member-K`` by :meth:`Recipe.member` (``--resume`` continues the unfinished ones
    and reads the finished ones back), then ``out/best.pt``: the networks' best checkpoints
    in one file, the first member's settings, the whole recipe and every member's
    provenance. ``train_sets`` are the first member's (a streaming set draws by the seed, so
    the others load their own)."""
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "recipe.yaml", recipe.to_yaml())
    if val_windows is None:
        val_windows = recipe.val_windows(progress=progress)
    results = []
    for k in range(recipe.members):
        member = recipe.member(k)
        folder = out / MEMBER_FOLDER.format(k=k)
        sets = train_sets if k == 0 and train_sets is not None else None
        if progress:
            print(f"member {k + 1} of {recipe.members} (seed {member.seed}) -> {folder}")
        results.append(
            train_recipe(
                member,
                folder,
                resume=resume and (folder / "last.pt").is_file(),
                progress=progress,
                provenance={**(provenance or {}), "member": k, "of": recipe.members},
                train_sets=sets,
                val_windows=val_windows,
            )
        )
    best = pack_members(recipe, [r.best_path for r in results], out / "best.pt")
    r0 = results[0]
    return TrainResult(best, r0.last_path, r0.best_score, r0.best_epoch, r0.k_mode, r0.history)


def pack_members(
    recipe: Recipe, checkpoints: Sequence[str | os.PathLike], out: str | os.PathLike
) -> Path:
    """One checkpoint holding the networks of ``checkpoints`` (the same config; trained by
    :meth:`Recipe.member` of ``recipe``, the k-th with seed ``recipe.seed + k``), written
    atomically to ``out``: the first one's inference settings and provenance, ``recipe`` as
    its recipe, and each member's seed (its own recipe's), best epoch and validation score
    under ``provenance["members"]``. What :func:`train_recipe` writes for ``members`` > 1.

    Raises:
        GroupdetError: a checkpoint is missing or invalid, or the configs differ.
    """
    from .checkpoint import load_checkpoint, save_checkpoint

    ckpts = [load_checkpoint(p) for p in checkpoints]
    first = ckpts[0]
    keep = ("command", "epoch", "val_f1_23", "val_k")
    info = [
        {"seed": (c.recipe or {}).get("seed", recipe.seed + k), "checkpoint": str(c.path)}
        | {key: c.provenance[key] for key in keep if key in c.provenance}
        for k, c in enumerate(ckpts)
    ]
    provenance = {
        **{k: v for k, v in first.provenance.items() if k not in ("member", "of")},
        "members": info,
    }
    return save_checkpoint(
        out,
        first.build(),
        members=[c.build() for c in ckpts[1:]],
        k_mode=first.k_mode,
        symmetry=first.symmetry,
        score=first.score,
        provenance=provenance,
        recipe=recipe.to_dict(),
    )


def recipe_difference(a: Mapping[str, Any], b: Mapping[str, Any], path: str = "") -> str | None:
    """The first key path at which two recipe mappings differ, with both values; None if equal."""
    for key in list(a) + [k for k in b if k not in a]:
        sub = _join(path, key)
        x, y = a.get(key, "<missing>"), b.get(key, "<missing>")
        if isinstance(x, Mapping) and isinstance(y, Mapping):
            found = recipe_difference(x, y, sub)
            if found:
                return found
        elif x != y:
            return f"{sub}: {x!r} there, {y!r} here"
    return None


def inference_overrides(overrides: Sequence[str], base: Mapping[str, Any]) -> dict[str, Any]:
    """The ``inference`` section ``base`` with ``--set inference.KEY=VALUE`` overrides applied,
    each checked by its constraints; an override of any other key is refused (it would need
    another training run).

    Raises:
        RecipeError: ``"--set TEXT: key.path: message"`` for the first bad override.
    """
    schema = _schema()["inference"]
    out = dict(base)
    for text in overrides:
        key, eq, raw = str(text).partition("=")
        key = key.strip()
        try:
            section, _, name = key.partition(".")
            if not eq or section != "inference" or not name:
                raise ConfigError(
                    key,
                    "expected inference.KEY=VALUE with KEY one of "
                    + ", ".join(schema)
                    + "; the other recipe values make the weights and need a new training run",
                )
            check_keys({name: None}, schema, "inference")
            out[name] = _normal(value_from_text(raw, schema[name].constraints, key), schema[name])
        except ConfigError as exc:
            raise RecipeError(exc.key, exc.message, f"--set {text}", exc.unknown_key) from None
    return out
