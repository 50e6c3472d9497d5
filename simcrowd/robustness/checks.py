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

from pathlib import Path

import yaml

from groupdet.errors import did_you_mean

from ..errors import ScenarioError, SimcrowdError
from ..scenario import Scenario, open_scenario, parse_scenario
from ..scenario.catalog import SCENARIOS_DIR, resolve_reference
from ..scenario.parse import NodeParser, compose_yaml, plain_value, read_text
from ..sensors.config import PRESETS
from .check_records import (
    _ROLE_KEYS,
    _ROLE_WORDS,
    CRITERIA,
    Check,
    CheckNotFoundError,
    CheckResult,
    CheckSuite,
    CheckSuiteError,
    Criterion,
    Drop,
    People,
)
from .check_run import run_check, run_suite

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
