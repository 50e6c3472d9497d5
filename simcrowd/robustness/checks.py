"""Scenario checks: small named situations with pass criteria written next to them.

A check suite is a YAML file (shipped suites in ``simcrowd/scenarios/checks/``; the default one is
``default.yaml``) with a list of checks. Each check names a tiny scenario, how long and
with which seed to simulate it, the sensor noise, which key-frame windows and which people
to look at, and a criterion with its threshold::

    checks:
      - name: pair-with-dropped-boxes
        description: a pair walking past is still found with 30 % of its boxes dropped
        scenario:                    # an inline scenario (the schema of docs/scenarios.md) ...
          name: pair
          duration: 12
          world: {bounds: [0, 0, 20, 12]}
          ...
        # scenario: crossing         # ... or a shipped scenario / a file, with
        # overrides: {sources: [...]}  # top-level scenario keys replaced
        duration: 12                 # s (default: the scenario's)
        seed: 0                      # world and sensor seed (default 0)
        noise: clean                 # a preset: clean, jrdb-like, harsh
        boxes: gt                    # gt (true boxes) or detections (the tracker's); default:
                                     # gt for clean noise, detections otherwise
        drop: {fraction: 0.3, people: {source: pair}}   # remove this share of their boxes
        windows: {from: 2, to: 12}   # key frames with time in [from, to] s (default: all)
        criterion:
          kind: together             # together | apart | relabel
          people: {source: pair}
          min_share: 0.8

**People** are chosen by role or group: ``{source: NAME}`` (spawned by that source),
``{formation: NAME}`` (a member of that standing group at the start), ``grouped`` (in a
ground-truth group at the key frame), ``alone`` (alone at the key frame) or ``all``. The
roles come from the run itself: formations are populated first, so formation *i*'s
members are the next ``size`` person ids; a source's people are those who first appear
inside its spawn area (0.3 m margin; the first matching source in file order).

**Criteria** (ground truth: the world's group ids at the key frame; with
``boxes: detections`` a track is the person behind its key-frame box, false positives are
nobody):

``together`` (``people``, ``min_share``)
    Windows judged: those where two or more of the selected people share a ground-truth
    group. Value: the share of them where every such group's present members are all in
    one predicted group. Pass: value >= ``min_share``.
``apart`` (``between: [PEOPLE, PEOPLE]``, ``min_share``)
    Windows judged: those with a person of each side in different ground-truth units
    (different groups, or alone). Value: the share of them where no such pair is
    predicted in the same group. Pass: value >= ``min_share`` (1 for "never").
``relabel`` (``people``, ``max_delay``)
    The first selected person whose ground-truth label turns from a group to alone leaves
    at time t0; their old mates are the group's other members just before. Value: seconds
    from t0 to the first key frame from which on, in every judged window (the leaver and
    an old mate present), the leaver is predicted apart from every old mate present
    (infinite if never). Pass: value <= ``max_delay``.

Python: :func:`load_suite` (a path or a shipped suite's name) -> :class:`CheckSuite`;
:func:`run_check(check, grouper) <run_check>` -> :class:`CheckResult`; ``simcrowd check``
runs a suite for several models. Everything is seeded: a check gives the same value on
every run.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from groupdet.errors import did_you_mean

from ..errors import ScenarioError, SimcrowdError
from ..scenario import Scenario, open_scenario, parse_scenario
from ..scenario.catalog import SCENARIOS_DIR, resolve_reference
from ..scenario.parse import NodeParser, compose_yaml, plain_value, read_text
from ..sensors.config import PRESETS

__all__ = [
    "CHECKS_DIR",
    "CRITERIA",
    "CheckSuiteError",
    "CheckNotFoundError",
    "People",
    "Drop",
    "Criterion",
    "Check",
    "CheckSuite",
    "CheckResult",
    "available_suites",
    "resolve_suite",
    "parse_suite",
    "load_suite",
    "run_check",
    "run_suite",
]

#: The shipped suites (``simcrowd check default`` finds ``simcrowd/scenarios/checks/default.yaml``).
CHECKS_DIR = SCENARIOS_DIR / "checks"
#: Criterion kinds and the keys each takes (True: required).
CRITERIA: dict[str, dict[str, bool]] = {
    "together": {"kind": True, "people": True, "min_share": True},
    "apart": {"kind": True, "between": True, "min_share": True},
    "relabel": {"kind": True, "people": True, "max_delay": True},
}
_ROLE_WORDS = ("all", "grouped", "alone")
_ROLE_KEYS = ("source", "formation")
_MARGIN = 0.3  # m: a source's people first appear inside its area, moved a little


class CheckSuiteError(ScenarioError):
    """A check suite file is invalid: ``FILE:LINE: checks[i].key.path: message`` (the
    attributes of :class:`~simcrowd.errors.ScenarioError`)."""


class CheckNotFoundError(SimcrowdError, FileNotFoundError):
    """Neither a suite file nor a shipped suite's name; the message lists the shipped ones."""


# ----------------------------------------------------------------------------- records
@dataclass(frozen=True)
class People:
    """Who a criterion looks at: ``role`` ``"all"``, ``"grouped"``, ``"alone"``,
    ``"source"`` or ``"formation"`` (then ``name`` is the source's or formation's name)."""

    role: str
    name: str = ""

    def __str__(self) -> str:
        return f"{self.role} {self.name}" if self.name else self.role


@dataclass(frozen=True)
class Drop:
    """Remove ``fraction`` (in [0, 1)) of the boxes of ``people`` (each box independently,
    seeded by the check's seed) before the windows are built."""

    fraction: float
    people: People


@dataclass(frozen=True)
class Criterion:
    """What must hold (see the module docstring): ``kind`` one of :data:`CRITERIA`;
    ``people`` (together, relabel) or ``between`` (apart: two selections); ``threshold``:
    ``min_share`` in [0, 1] (together, apart) or ``max_delay`` in seconds (relabel)."""

    kind: str
    threshold: float
    people: People | None = None
    between: tuple[People, People] | None = None

    def describe(self) -> str:
        """One line, e.g. ``"share together >= 0.80"``."""
        if self.kind == "relabel":
            return f"delay <= {self.threshold:g} s"
        what = "together" if self.kind == "together" else "apart"
        return f"share {what} >= {self.threshold:.2f}"


@dataclass(frozen=True)
class Check:
    """One named situation and its criterion (times in seconds).

    Attributes:
        name, description: free text; ``name`` is unique in its suite.
        scenario: the validated scenario.
        duration: seconds to simulate; seed: the world's and the sensor's seed.
        noise: a noise preset name; boxes: ``"gt"`` or ``"detections"``.
        drop: boxes removed before the windows are built, or None.
        window_from, window_to: key frames with time in ``[window_from, window_to]``.
        criterion: what must hold.
        file, line: where the check is written.
    """

    name: str
    description: str
    scenario: Scenario = field(repr=False)
    duration: float
    seed: int
    noise: str
    boxes: str
    drop: Drop | None
    window_from: float
    window_to: float
    criterion: Criterion
    file: str = ""
    line: int | None = None


@dataclass(frozen=True)
class CheckSuite:
    """A suite file's checks, in file order."""

    name: str
    path: str
    checks: tuple[Check, ...]

    def select(self, names: Sequence[str]) -> list[Check]:
        """The checks named, in ``names`` order.

        Raises:
            CheckSuiteError: a name the suite does not hold (with a "did you mean").
        """
        by_name = {c.name: c for c in self.checks}
        out = []
        for n in names:
            if n not in by_name:
                raise CheckSuiteError(
                    self.path,
                    None,
                    "",
                    f"no check named '{n}'; {did_you_mean(n, by_name, 'the suite holds')}",
                )
            out.append(by_name[n])
        return out


@dataclass(frozen=True)
class CheckResult:
    """The outcome of one check for one grouper.

    Attributes:
        passed: whether the criterion holds.
        value: the measured value (a share in [0, 1], or a delay in seconds; ``inf`` when a
            leaver is never relabelled; NaN when no window could be judged).
        threshold: the criterion's threshold.
        message: one line saying what was measured, e.g. ``"together in 9 of 11 windows"``.
        check, model: the check's name and the grouper's name.
        criterion: the criterion, as text (:meth:`Criterion.describe`).
        windows: the number of windows judged.
    """

    passed: bool
    value: float
    threshold: float
    message: str
    check: str = ""
    model: str = ""
    criterion: str = ""
    windows: int = 0

    def __bool__(self) -> bool:
        return self.passed


# ----------------------------------------------------------------------------- parsing
class _SuiteParser(NodeParser):
    def fail(self, node, path, msg) -> CheckSuiteError:
        line = node.start_mark.line + 1 if node is not None else None
        return CheckSuiteError(self.file, line, path, msg)


_CHECK_KEYS = {
    "name": True,
    "description": False,
    "scenario": True,
    "overrides": False,
    "duration": False,
    "seed": False,
    "noise": False,
    "boxes": False,
    "drop": False,
    "windows": False,
    "criterion": True,
}


def _people(p: _SuiteParser, node, path: str) -> People:
    if isinstance(node, yaml.ScalarNode):
        word = p.string(node, path)
        if word not in _ROLE_WORDS:
            raise p.fail(
                node,
                path,
                f"unknown people '{word}'; {did_you_mean(word, _ROLE_WORDS)} "
                f"(or {{source: NAME}}, {{formation: NAME}})",
            )
        return People(word)
    m = p.mapping(node, path, {k: False for k in _ROLE_KEYS})
    if len(m) != 1:
        raise p.fail(
            node,
            path,
            f"expected one of {{source: NAME}} or {{formation: NAME}}, got {len(m)} keys",
        )
    ((role, (_, vnode)),) = m.items()
    return People(role, p.string(vnode, f"{path}.{role}"))


def _check_people(p: _SuiteParser, node, path: str, who: People, sc: Scenario) -> None:
    """A named source or formation must exist in the check's scenario."""
    if who.role == "source":
        names = [s.name for s in sc.sources]
    elif who.role == "formation":
        names = [f.name for f in sc.formations]
    else:
        return
    if who.name not in names:
        raise p.fail(
            node,
            path,
            f"the scenario has no {who.role} named '{who.name}'; {did_you_mean(who.name, names, 'defined:')}",
        )


def _inline_scenario(p: _SuiteParser, text: str, node, path: str) -> Scenario:
    """Parse the scenario mapping ``node`` of the suite ``text`` with the scenario parser, its
    lines those of the suite file and its key paths prefixed with ``path``."""
    start, end = node.start_mark, node.end_mark
    # the mapping's own text, indented as in the suite, after as many empty lines as precede it
    body = " " * start.column + text[start.index : end.index]
    try:
        return parse_scenario("\n" * start.line + body, p.file)
    except ScenarioError as exc:
        raise CheckSuiteError(
            exc.file, exc.line, f"{path}.{exc.path}" if exc.path else path, exc.message
        ) from None


def _shipped_scenario(p: _SuiteParser, node, path: str, overrides) -> Scenario:
    spec = p.string(node, path)
    try:
        sc = open_scenario(resolve_reference(spec, p.file))
    except SimcrowdError as exc:
        raise p.fail(node, path, str(exc)) from None
    if overrides is None:
        return sc
    onode, opath = overrides
    from ..scenario.parse import SCENARIO_KEYS

    m = p.mapping(onode, opath, {k: False for k in SCENARIO_KEYS})
    data = yaml.safe_load(Path(sc.path).read_text(encoding="utf-8"))
    marks: dict = {}
    for key, (knode, vnode) in m.items():
        marks[f"{opath}.{key}"] = (knode, vnode)
        data[key] = plain_value(p, vnode, f"{opath}.{key}", marks)
    try:
        return parse_scenario(
            yaml.safe_dump(data, sort_keys=False), f"{sc.path} with {p.file} {opath}"
        )
    except ScenarioError as exc:
        probe = f"{opath}.{exc.path}"
        while probe not in marks and probe != opath:  # the nearest entry written in the suite
            probe = probe[: max(probe.rfind("."), probe.rfind("["))]
        where = marks[probe][1] if probe in marks else onode
        raise p.fail(where, f"{opath}.{exc.path}" if exc.path else opath, exc.message) from None


def _criterion(p: _SuiteParser, node, path: str, sc: Scenario) -> Criterion:
    if not isinstance(node, yaml.MappingNode):
        raise p.fail(
            node,
            path,
            f"expected a mapping with a 'kind' ({', '.join(CRITERIA)}), got a single value or list",
        )
    kind_node = next(
        (v for k, v in node.value if isinstance(k, yaml.ScalarNode) and k.value == "kind"), None
    )
    if kind_node is None:
        raise p.fail(
            node, f"{path}.kind", f"required key missing; expected one of {', '.join(CRITERIA)}"
        )
    kind = p.string(kind_node, f"{path}.kind")
    if kind not in CRITERIA:
        raise p.fail(
            kind_node, f"{path}.kind", f"unknown criterion '{kind}'; {did_you_mean(kind, CRITERIA)}"
        )
    m = p.mapping(node, path, CRITERIA[kind])
    if kind == "relabel":
        threshold = p.number(m["max_delay"][1], f"{path}.max_delay", 0.0)
    else:
        threshold = p.number(m["min_share"][1], f"{path}.min_share", 0.0, 1.0)
    if kind == "apart":
        bnode = m["between"][1]
        items = p.seq(bnode, f"{path}.between")
        if len(items) != 2:
            raise p.fail(
                bnode,
                f"{path}.between",
                f"expected two selections [PEOPLE, PEOPLE], got {len(items)}",
            )
        sides = tuple(_people(p, n, f"{path}.between[{i}]") for i, n in enumerate(items))
        for i, (n, who) in enumerate(zip(items, sides)):
            _check_people(p, n, f"{path}.between[{i}]", who, sc)
        return Criterion(kind, threshold, between=sides)  # type: ignore[arg-type]
    who = _people(p, m["people"][1], f"{path}.people")
    _check_people(p, m["people"][1], f"{path}.people", who, sc)
    return Criterion(kind, threshold, people=who)


def _check(p: _SuiteParser, text: str, node, path: str) -> Check:
    m = p.mapping(node, path, _CHECK_KEYS)
    name = p.string(m["name"][1], f"{path}.name")
    snode = m["scenario"][1]
    overrides = (m["overrides"][1], f"{path}.overrides") if "overrides" in m else None
    if isinstance(snode, yaml.MappingNode):
        if overrides is not None:
            raise p.fail(
                overrides[0],
                overrides[1],
                "overrides go with a shipped scenario or a file (scenario: NAME); edit the inline scenario instead",
            )
        sc = _inline_scenario(p, text, snode, f"{path}.scenario")
    else:
        sc = _shipped_scenario(p, snode, f"{path}.scenario", overrides)

    def get(key, conv, default):
        return conv(m[key][1], f"{path}.{key}") if key in m else default

    duration = get("duration", lambda n, q: p.number(n, q, 0.0, lo_open=True), sc.duration)
    seed = get("seed", lambda n, q: p.integer(n, q, 0), 0)
    noise = get("noise", p.string, "clean")
    if noise not in PRESETS:
        raise p.fail(
            m["noise"][1],
            f"{path}.noise",
            f"unknown noise preset '{noise}'; {did_you_mean(noise, PRESETS)}",
        )
    boxes = get("boxes", p.string, "gt" if noise == "clean" else "detections")
    if boxes not in ("gt", "detections"):
        raise p.fail(
            m["boxes"][1], f"{path}.boxes", f"expected 'gt' or 'detections', got '{boxes}'"
        )
    drop = None
    if "drop" in m:
        dnode = m["drop"][1]
        d = p.mapping(dnode, f"{path}.drop", {"fraction": True, "people": False})
        frac = p.number(d["fraction"][1], f"{path}.drop.fraction", 0.0, 1.0)
        if frac >= 1.0:
            raise p.fail(
                d["fraction"][1], f"{path}.drop.fraction", f"expected a number < 1, got {frac:g}"
            )
        who = _people(p, d["people"][1], f"{path}.drop.people") if "people" in d else People("all")
        if "people" in d:
            _check_people(p, d["people"][1], f"{path}.drop.people", who, sc)
        drop = Drop(frac, who)
    w_from, w_to = 0.0, duration
    if "windows" in m:
        w = p.mapping(m["windows"][1], f"{path}.windows", {"from": False, "to": False})
        w_from = _get_in(w, "from", lambda n, q: p.number(n, q, 0.0), 0.0, f"{path}.windows")
        w_to = _get_in(w, "to", lambda n, q: p.number(n, q, 0.0), duration, f"{path}.windows")
        if w_to < w_from:
            raise p.fail(
                w["to"][1], f"{path}.windows.to", f"expected to >= from ({w_from:g}), got {w_to:g}"
            )
    crit = _criterion(p, m["criterion"][1], f"{path}.criterion", sc)
    return Check(
        name,
        get("description", p.string, ""),
        sc,
        duration,
        seed,
        noise,
        boxes,
        drop,
        w_from,
        w_to,
        crit,
        p.file,
        node.start_mark.line + 1,
    )


def _get_in(m: dict, key: str, conv, default, path: str):
    return conv(m[key][1], f"{path}.{key}") if key in m else default


def parse_suite(text: str, file: str = "<string>", name: str | None = None) -> CheckSuite:
    """Parse and validate check-suite YAML ``text``; ``file`` names it in error messages (and
    anchors relative scenario paths).

    Raises:
        CheckSuiteError: ``FILE:LINE: checks[i].key.path: message`` for the first problem
            (unknown keys with a "did you mean", bad values, an invalid inline scenario at
            its own line, duplicate check names, people the scenario does not define).
    """
    root = compose_yaml(text, file, "a mapping with 'checks: [...]'", CheckSuiteError)
    p = _SuiteParser(file)
    top = p.mapping(root, "", {"description": False, "checks": True})
    nodes = p.seq(top["checks"][1], "checks", 1)
    checks: list[Check] = []
    seen: dict[str, int] = {}
    for i, n in enumerate(nodes):
        c = _check(p, text, n, f"checks[{i}]")
        if c.name in seen:
            raise p.fail(
                p.mapping(n, f"checks[{i}]", _CHECK_KEYS)["name"][1],
                f"checks[{i}].name",
                f"duplicate check name '{c.name}' (also checks[{seen[c.name]}])",
            )
        seen[c.name] = i
        checks.append(c)
    return CheckSuite(name or Path(file).stem, file, tuple(checks))


def available_suites(folder: str | Path | None = None) -> dict[str, Path]:
    """``{name: file}`` of the shipped suites (``folder``, default :data:`CHECKS_DIR`)."""
    folder = CHECKS_DIR if folder is None else Path(folder)
    return (
        {q.stem: q for q in sorted(folder.glob("*.yaml")) if q.is_file()} if folder.is_dir() else {}
    )


def resolve_suite(spec: str | Path) -> Path:
    """The suite file ``spec`` names: an existing file, else a shipped suite by name.

    Raises:
        CheckNotFoundError: neither (the message lists the shipped suites).
    """
    path = Path(spec)
    if path.is_file():
        return path
    if path.is_dir():
        raise CheckNotFoundError(f"{spec}: is a folder, expected a check suite YAML file")
    known = available_suites()
    stem = path.stem if path.suffix in (".yaml", ".yml") and path.parent == Path(".") else str(spec)
    if stem in known:
        return known[stem]
    hint = did_you_mean(stem, known)
    hint = f"{hint} " if hint.startswith("did you mean") else ""
    raise CheckNotFoundError(
        f"{spec}: no such file or shipped check suite; {hint}shipped suites: {', '.join(known) or 'none'}"
    )


def load_suite(spec: str | Path) -> CheckSuite:
    """Read and validate a check suite: a file, or a shipped suite's name (``"default"``).

    Raises:
        CheckNotFoundError: no such file or shipped suite.
        CheckSuiteError: not UTF-8, not YAML, or not a valid suite.
    """
    path = resolve_suite(spec)
    return parse_suite(read_text(path, CheckSuiteError), str(path))


# ----------------------------------------------------------------------------- running
@dataclass(frozen=True, eq=False)
class _Situation:
    """A simulated and sensed check: its windows with person ids and ground truth."""

    samples: list  # groupdet Samples, in key-frame order, inside the time range
    persons: list  # int64[n] the person behind each window row (-1: nobody)
    truth: list  # int64[n] ground-truth group at the key frame (-1 alone or nobody)
    times: list  # key-frame time, s
    roles: dict  # person id -> set of role strings ("source:NAME", "formation:NAME")
    states: list  # the world's frames
    fps: float


_CACHE: dict[tuple, _Situation] = {}


def _roles(check: Check, states) -> dict[int, set[str]]:
    sc = check.scenario
    roles: dict[int, set[str]] = {}
    first = 0
    for f in sc.formations:
        for pid in range(first, first + f.size):
            roles.setdefault(pid, set()).add(f"formation:{f.name}")
        first += f.size
    seen: set[int] = set()
    for s in states:
        for pid, (x, y) in zip(s.ids.tolist(), s.position.tolist()):
            if pid in seen:
                continue
            seen.add(pid)
            if pid < first:
                continue
            for src in sc.sources:
                a = src.area
                if a.x0 - _MARGIN <= x <= a.x1 + _MARGIN and a.y0 - _MARGIN <= y <= a.y1 + _MARGIN:
                    roles.setdefault(pid, set()).add(f"source:{src.name}")
                    break
    return roles


def _situation(check: Check) -> _Situation:
    """Simulate, sense and cut the windows of ``check`` (cached per check: every model of a
    run sees the same windows)."""
    key = (id(check), check.name, check.seed)
    if key in _CACHE:
        return _CACHE[key]
    from ..datasets.record import simulate_and_sense
    from ..sensors.windows import recording_samples

    run = simulate_and_sense(check.scenario, check.seed, check.duration, noise=check.noise)
    rec = run.recording
    roles = _roles(check, run.states)
    if check.drop is not None and check.drop.fraction > 0:
        rec = _drop_boxes(rec, check.drop, roles, check.seed)
    samples = recording_samples(rec, check.boxes)
    gt_group = {
        (f, q): g
        for f, q, g in zip(rec.gt.frame.tolist(), rec.gt.person_id.tolist(), rec.gt.group.tolist())
    }
    det_person = {
        (f, t): q
        for f, t, q in zip(
            rec.detections.frame.tolist(),
            rec.detections.track_id.tolist(),
            rec.detections.person_id.tolist(),
        )
    }
    fps = float(rec.fps)
    kept, persons, truth, times = [], [], [], []
    for s in samples:
        w = s.window
        t = w.key_frame / fps
        if not (check.window_from - 1e-9 <= t <= check.window_to + 1e-9) or w.n == 0:
            continue
        ids = w.person_ids.tolist()
        pid = ids if check.boxes == "gt" else [det_person.get((w.key_frame, i), -1) for i in ids]
        kept.append(s)
        persons.append(np.asarray(pid, np.int64))
        truth.append(
            np.asarray(
                [gt_group.get((w.key_frame, q), -1) if q >= 0 else -1 for q in pid], np.int64
            )
        )
        times.append(t)
    sit = _Situation(kept, persons, truth, times, roles, run.states, fps)
    _CACHE.clear()  # one situation at a time: checks are run one after another
    _CACHE[key] = sit
    return sit


def _drop_boxes(rec, drop: Drop, roles: dict[int, set[str]], seed: int):
    """``rec`` without a ``drop.fraction`` share of the selected people's boxes (ground truth
    and detections of the same person at the same frame go together)."""
    from dataclasses import fields, replace

    gt = rec.gt
    rng = np.random.default_rng(
        [int(seed), 0x0D50]
    )  # a stream of its own, apart from the world's and the sensor's
    who = np.array(
        [
            _selected(drop.people, q, g, roles)
            for q, g in zip(gt.person_id.tolist(), gt.group.tolist())
        ],
        bool,
    )
    gone = who & (rng.random(len(gt)) < drop.fraction)
    lost = set(zip(gt.frame[gone].tolist(), gt.person_id[gone].tolist()))
    keep_gt = ~gone

    def subset(table, keep):
        return replace(table, **{f.name: getattr(table, f.name)[keep] for f in fields(table)})

    det = rec.detections
    keep_det = (
        np.array(
            [(f, q) not in lost for f, q in zip(det.frame.tolist(), det.person_id.tolist())], bool
        )
        if len(det)
        else np.ones(0, bool)
    )
    return replace(rec, gt=subset(gt, keep_gt), detections=subset(det, keep_det))


def _selected(who: People, person: int, group: int, roles: dict[int, set[str]]) -> bool:
    if person < 0:
        return False
    if who.role == "all":
        return True
    if who.role == "grouped":
        return group >= 0
    if who.role == "alone":
        return group < 0
    return f"{who.role}:{who.name}" in roles.get(person, ())


def _mask(who: People, persons: np.ndarray, truth: np.ndarray, roles) -> np.ndarray:
    return np.array(
        [_selected(who, q, g, roles) for q, g in zip(persons.tolist(), truth.tolist())], bool
    )


def _units(persons: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """A ground-truth unit per row: the group, or the person alone (negative, unique)."""
    return np.where(truth >= 0, truth, -2 - np.maximum(persons, 0) * 2 - (persons < 0))


def _predict(grouper, samples) -> list[np.ndarray]:
    windows = [s.window for s in samples]
    many = getattr(grouper, "predict_many", None)
    preds = many(windows) if callable(many) else [grouper.predict(w) for w in windows]
    out = []
    for w, pr in zip(windows, preds):
        labels = np.asarray(pr.labels)
        if labels.shape != (w.n,):
            raise ValueError(
                f"{getattr(grouper, 'name', grouper)}: predicted {labels.shape} labels for a window of {w.n} people"
            )
        out.append(labels)
    return out


def run_check(check: Check, grouper) -> CheckResult:
    """Run one check for one grouper.

    Args:
        check: a check of a suite (:func:`load_suite`).
        grouper: any :class:`groupdet.grouper.Grouper` (``predict(window)``; ``predict_many``
            is used when present), e.g. ``groupdet.registry.load_grouper("pretrained")``.

    Returns:
        :class:`CheckResult`; the simulation of the last check run is kept, so running the
        same check for several groupers one after another simulates it once.
    """
    sit = _situation(check)
    labels = _predict(grouper, sit.samples)
    crit = check.criterion
    if crit.kind == "together":
        value, judged, msg = _together(sit, labels, crit.people)
        passed = judged > 0 and value >= crit.threshold
    elif crit.kind == "apart":
        value, judged, msg = _apart(sit, labels, crit.between)
        passed = judged > 0 and value >= crit.threshold
    else:
        value, judged, msg = _relabel(sit, labels, crit.people)
        passed = judged > 0 and value <= crit.threshold
    return CheckResult(
        bool(passed),
        float(value),
        float(crit.threshold),
        msg,
        check.name,
        str(getattr(grouper, "name", type(grouper).__name__)),
        crit.describe(),
        judged,
    )


def run_suite(suite: CheckSuite | Sequence[Check], groupers: dict[str, Any]) -> list[CheckResult]:
    """Every check for every grouper (``{model name: grouper}``), check by check (each
    simulated once); results in check order, then model order, named by the dict's keys."""
    checks = suite.checks if isinstance(suite, CheckSuite) else tuple(suite)
    out = []
    for c in checks:
        for name, g in groupers.items():
            r = run_check(c, g)
            out.append(
                CheckResult(
                    r.passed, r.value, r.threshold, r.message, r.check, name, r.criterion, r.windows
                )
            )
    return out


def _together(sit: _Situation, labels, who: People) -> tuple[float, int, str]:
    judged = good = 0
    for q, g, lab in zip(sit.persons, sit.truth, labels):
        sel = _mask(who, q, g, sit.roles) & (g >= 0)
        groups = [k for k in np.unique(g[sel]) if (g[sel] == k).sum() >= 2]
        if not groups:
            continue
        judged += 1
        good += all(len(np.unique(lab[sel & (g == k)])) == 1 for k in groups)
    if not judged:
        return math.nan, 0, f"no window shows two or more of {who} in a group"
    return good / judged, judged, f"together in {good} of {judged} windows"


def _apart(sit: _Situation, labels, between) -> tuple[float, int, str]:
    judged = good = 0
    a_who, b_who = between
    for q, g, lab in zip(sit.persons, sit.truth, labels):
        a, b = _mask(a_who, q, g, sit.roles), _mask(b_who, q, g, sit.roles)
        unit = _units(q, g)
        pairs = a[:, None] & b[None, :] & (unit[:, None] != unit[None, :])
        if not pairs.any():
            continue
        judged += 1
        good += not (pairs & (lab[:, None] == lab[None, :])).any()
    if not judged:
        return math.nan, 0, f"no window shows {a_who} and {b_who} together"
    return good / judged, judged, f"apart in {good} of {judged} windows"


def _relabel(sit: _Situation, labels, who: People) -> tuple[float, int, str]:
    # the first leave event in the world's frames: a selected person's group turns to -1
    prev: dict[int, int] = {}
    event = None
    for s in sit.states:
        now = dict(zip(s.ids.tolist(), s.group.tolist()))
        for pid, g in now.items():
            g0 = prev.get(pid, -1)
            if g0 >= 0 and g < 0 and _selected(who, pid, g0, sit.roles):
                mates = {q for q, h in prev.items() if h == g0 and q != pid}
                event = (pid, s.time, mates)
                break
        if event is not None:
            break
        prev = now
    if event is None:
        return math.nan, 0, f"no one of {who} leaves a group within the run"
    pid, t0, mates = event
    verdicts = []  # (time, apart) of the judged windows after the leave
    for q, lab, t in zip(sit.persons, labels, sit.times):
        if t < t0 - 1e-9:
            continue
        rows = q.tolist()
        if pid not in rows:
            continue
        i = rows.index(pid)
        others = [j for j, r in enumerate(rows) if r in mates]
        if not others:
            continue
        verdicts.append((t, all(lab[j] != lab[i] for j in others)))
    if not verdicts:
        return (
            math.nan,
            0,
            f"no window after the leave (t = {t0:.1f} s) shows person {pid} with an old mate",
        )
    settle = None
    for t, apart in reversed(verdicts):
        if not apart:
            break
        settle = t
    if settle is None:
        return (
            math.inf,
            len(verdicts),
            f"person {pid} leaves at {t0:.1f} s and is still predicted with an old mate at {verdicts[-1][0]:.1f} s",
        )
    return (
        settle - t0,
        len(verdicts),
        f"person {pid} leaves at {t0:.1f} s, predicted apart from {settle:.1f} s on",
    )
