"""The import graph follows the data flow: scenario -> world -> sensors -> tracks -> detector ->
groups -> metrics.

Every module of ``groupdet/`` and ``simcrowd/`` is parsed (not imported) and each import it
holds, at the top or inside a function (lazy imports count), and each
``importlib.import_module("literal")``, becomes an edge of the graph (to the module and to the
subpackages whose ``__init__`` the import runs). Checked: ``groupdet``
never imports ``simcrowd``; no cycles; every module has a stage in :data:`STAGES` and imports
only from its own stage or earlier ones. Two runtime checks in fresh interpreters: importing
the scenario loads no sensor module, and groupdet's numpy-only modules load without torch.

A new module needs a line in :data:`STAGES`: the stage whose inputs it reads.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("groupdet", "simcrowd")

#: Per package, its stages in data-flow order: ``(stage name, modules)``. A module may import
#: from its own stage and earlier ones. Names are relative to the package ("" is the package's
#: ``__init__``); a name ending in ``.*`` covers every module below that package.
STAGES: dict[str, list[tuple[str, list[str]]]] = {
    "groupdet": [
        ("base", ["errors", "params", "fileio", "workers", "environment", "yamlio", "retired"]),
        ("tracks", ["tracks", ""]),
        (
            "geometry and scores",
            [
                "distance",
                "scoring",
                "symmetry",
                "lift",
                "spacing",
                "clustering",
                "metrics",
                "metrics.grouping",
                "metrics.jrdb",
            ],
        ),
        # Model specs read as text (kinds, parameters, options): before anything they name.
        ("model specs", ["modelspec"]),
        (
            "datasets",
            [
                "datasets",
                "datasets.windows",
                "datasets.biwi.files",
                "datasets.biwi.windows",
                "datasets.biwi",
                "datasets.jrdb.files",
                "datasets.jrdb.labels",
                "datasets.jrdb.writer",
                "datasets.jrdb.windows",
                "datasets.jrdb.columns",
                "datasets.jrdb.load",
                "datasets.jrdb.toolkit",
                "datasets.jrdb",
                "datasets.sources",
                "datasets.spec",
                "nn.synthetic",
            ],
        ),
        ("groupers", ["grouper", "baselines", "blend"]),
        ("network", ["nn", "nn.config", "nn.features", "nn.layers", "nn.model", "nn.stacked"]),
        ("training parts", ["losses", "augment"]),
        ("detector", ["checkpoint", "detector"]),
        ("pipelines", ["train", "export", "evaluate"]),
        ("recipes", ["recipe_schema", "recipe"]),
        ("registry", ["registry"]),
        ("protocols", ["loso"]),
        ("command line", ["commandline", "cli"]),
        ("commands", ["commands", "commands.*"]),
    ],
    "simcrowd": [
        ("base", ["", "errors", "crowd", "crowd.state", "datasets", "robustness"]),
        # The sensors package's __init__ loads only the configuration records (the models
        # are imported when first asked for), so it sits with them.
        ("sensor configuration", ["sensors.noise_config", "sensors.config", "sensors"]),
        (
            "scenario",
            [
                "scenario",
                "scenario.limits",
                "scenario.geometry",
                "scenario.spec",
                "scenario.nodes",
                "scenario.sections",
                "scenario.parse",
                "scenario.catalog",
            ],
        ),
        # Variations of a parsed scenario (domain randomisation) and randomised scenarios drawn
        # from families: records in or drawn, records out.
        ("scenario variations", ["datasets.randomize", "datasets.families"]),
        (
            "world",
            [
                "crowd.world",
                "crowd.forces",
                "crowd.groups",
                "crowd.agents",
                "crowd.steering",
                "crowd.robot",
                "crowd.walking",
                "crowd.behaviour",
            ],
        ),
        ("simulation", ["crowd.simulation", "crowd.batch"]),
        (
            "sensors",
            [
                "sensors.cameras",
                "sensors.visibility",
                "sensors.noise",
                "sensors.records",
                "sensors.pipeline",
                "sensors.windows",
                "sensors.window_faults",
            ],
        ),
        ("simulate and sense", ["datasets.record"]),
        # Outputs: run folders, datasets, pictures (the camera view draws sensor records).
        (
            "outputs",
            [
                "datasets.io",
                "datasets.dataset",
                "render",
                "render.gif",
                "render.topdown",
                "render.camera",
            ],
        ),
        (
            "pipelines",
            [
                "datasets.calibrate",
                "datasets.job",
                "datasets.manifest",
                "datasets.generate_ray",
                "datasets.generate",
                "datasets.realism",
                "datasets.stream_spec",
                "datasets.stream",
            ],
        ),
        # Robustness tests: scenario checks, and stress plans (scenario + sensor knobs), cells,
        # scores, summaries, plots.
        (
            "robustness",
            [
                "robustness.check_records",
                "robustness.check_run",
                "robustness.checks",
                "robustness.knobs",
                "robustness.plan",
                "robustness.run",
                "robustness.summary",
                "robustness.plot",
            ],
        ),
        # Navigation: the environment (group spaces, rewards, metrics); policies read its
        # observations only; the evaluation runs them on it.
        (
            "navigation",
            [
                "nav",
                "nav.scenes",
                "nav.groupspace",
                "nav.rewards",
                "nav.metrics",
                "nav.outcome",
                "nav.actions",
                "nav.config",
                "nav.features",
                "nav.tracker",
                "nav.perception",
                "nav.env",
                "nav.stacked",
                "nav.vector",
                "nav.observation",
                "nav.policy",
                "nav.social_force",
                "nav.detour",
                "nav.mpc",
                "nav.oracle",
                "nav.policies",
                "nav.sb3",
                "nav.sb3vec",
                "nav.learned",
                "nav.evaluate",
                "nav.recipe",
                "nav.plots",
                "nav.residual",
                "nav.validation",
                "nav.training",
            ],
        ),
        ("command line", ["cli"]),
        ("commands", ["commands", "commands.*"]),
    ],
}

#: Modules that fail their layering check today, each with the reason (strict: the mark must
#: go when the module is fixed).
KNOWN_UPSTREAM: dict[str, str] = {}


def _modules() -> dict[str, tuple[Path, bool]]:
    """``{module name: (file, is a package __init__)}`` for every module of the packages."""
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            is_pkg = parts[-1] == "__init__"
            out[".".join(parts[:-1] if is_pkg else parts)] = (path, is_pkg)
    return out


MODULES = _modules()


def _known(name: str) -> str | None:
    """The longest module of the packages that ``name`` (a dotted import target) lies in."""
    while name:
        if name in MODULES:
            return name
        name = name.rpartition(".")[0]
    return None


def _imports(module: str) -> dict[str, int]:
    """``{imported module of the packages: first line}`` for one module (lazy imports too)."""
    path, is_pkg = MODULES[module]
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    here = module if is_pkg else module.rpartition(".")[0]
    found: dict[str, int] = {}

    def add(target: str | None, line: int) -> None:
        if target is None or target == module:
            return
        found.setdefault(target, line)
        # Importing a.b.c runs the __init__ of a.b first (the package roots aside: they only
        # hold the version); from inside a.b that one is already loading.
        parent = target.rpartition(".")[0]
        while "." in parent:
            if not (module == parent or module.startswith(parent + ".")):
                found.setdefault(parent, line)
            parent = parent.rpartition(".")[0]

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                add(_known(alias.name), node.lineno)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here.split(".")
                base = base[: len(base) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            for alias in node.names:
                # ``from . import x`` / ``from .pkg import sub`` import a module when x is one.
                sub = f"{source}.{alias.name}"
                add(sub if sub in MODULES else _known(source), node.lineno)
        elif (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr == "import_module"
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)
        ):
            add(_known(node.args[0].value), node.lineno)
    return found


GRAPH = {m: _imports(m) for m in MODULES}


def _stage(module: str) -> tuple[int, str] | None:
    """``(index, name)`` of the module's stage in its package, or None if it has none."""
    pkg, _, rel = module.partition(".")
    for i, (name, members) in enumerate(STAGES[pkg]):
        for m in members:
            if rel == m or (m.endswith(".*") and rel.startswith(m[:-1])):
                return i, name
    return None


def _where(module: str, line: int) -> str:
    return f"{MODULES[module][0].relative_to(ROOT)}:{line}"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_every_module_has_a_stage(module):
    if _stage(module) is None:
        pkg, _, rel = module.partition(".")
        pytest.fail(
            f"module {module} has no stage: add {rel or '(the package __init__)'!r} to the stage "
            f"of STAGES[{pkg!r}] in tests/test_layering.py whose inputs it reads"
        )


def test_the_stage_table_names_no_module_twice():
    for _pkg, stages in STAGES.items():
        names = [m for _, members in stages for m in members]
        assert len(names) == len(set(names)), sorted({m for m in names if names.count(m) > 1})


def test_the_stage_table_names_only_existing_modules():
    stale = [
        f"{pkg}.{m}" if m else pkg
        for pkg, stages in STAGES.items()
        for _, members in stages
        for m in members
        if not m.endswith(".*") and (f"{pkg}.{m}" if m else pkg) not in MODULES
    ]
    assert not stale, f"STAGES names modules that do not exist: {stale}"


def _layering_cases():
    for module in sorted(MODULES):
        reason = KNOWN_UPSTREAM.get(module)
        marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
        yield pytest.param(module, marks=marks, id=module)


@pytest.mark.parametrize("module", _layering_cases())
def test_no_module_imports_from_a_later_stage(module):
    own = _stage(module)
    if own is None:
        pytest.skip("no stage (see test_every_module_has_a_stage)")
    bad = []
    for target, line in sorted(GRAPH[module].items()):
        if target.partition(".")[0] != module.partition(".")[0]:
            continue  # across packages: see test_groupdet_never_imports_simcrowd
        theirs = _stage(target)
        if theirs is not None and theirs[0] > own[0]:
            bad.append(
                f"{_where(module, line)}: {module} (stage {own[1]!r}) imports {target} (stage {theirs[1]!r})"
            )
    assert not bad, "imports from a later stage:\n" + "\n".join(bad)


def test_groupdet_never_imports_simcrowd():
    bad = [
        f"{_where(m, line)}: {m} imports {t}"
        for m in MODULES
        if m.partition(".")[0] == "groupdet"
        for t, line in GRAPH[m].items()
        if t.partition(".")[0] == "simcrowd"
    ]
    assert not bad, "\n".join(bad)


def test_no_import_cycles():
    # Tarjan's strongly connected components; any component of two or more is a cycle.
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in GRAPH[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in sorted(GRAPH):
        if v not in index:
            visit(v)
    assert not cycles, f"import cycles: {cycles}"


def test_the_graph_sees_lazy_and_relative_imports():
    # The parser itself: a lazy import inside a function, ``from ..x import y``, ``from . import
    # x`` and an ``importlib.import_module`` literal are all edges.
    assert "groupdet.detector" in GRAPH["groupdet.registry"]  # import_module("groupdet.detector")
    assert "simcrowd.datasets.record" in GRAPH["simcrowd.commands.demo"]  # lazy, inside run()
    assert "groupdet.nn.model" in GRAPH["groupdet.checkpoint"]
    assert "groupdet" in GRAPH["groupdet.checkpoint"]  # from . import __version__
    assert "groupdet.nn" in GRAPH["groupdet.checkpoint"]  # ..nn.config runs nn/__init__ first
    assert "simcrowd.sensors" not in GRAPH["simcrowd.sensors.pipeline"]  # its own package


# --- at run time, in fresh interpreters ---------------------------------------------------


def _fresh(code: str) -> str:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    return out.stdout


#: Modules of the sensor model that configuration must not need.
SENSOR_MODULES = (
    "simcrowd.sensors.pipeline",
    "simcrowd.sensors.noise",
    "simcrowd.sensors.cameras",
    "simcrowd.sensors.visibility",
    "simcrowd.sensors.windows",
    "simcrowd.sensors.records",
    "simcrowd.render.camera",
)


def test_importing_the_scenario_loads_no_sensor_module():
    code = (
        "import sys, json, simcrowd.scenario, simcrowd.crowd.groups\n"
        f"print(json.dumps(sorted(m for m in sys.modules if m in {SENSOR_MODULES!r})))"
    )
    assert json.loads(_fresh(code)) == []


#: groupdet's modules that need numpy and scipy only.
NUMPY_ONLY = (
    "groupdet.tracks",
    "groupdet.distance",
    "groupdet.spacing",
    "groupdet.clustering",
    "groupdet.metrics",
    "groupdet.datasets.jrdb",
    "groupdet.datasets.biwi",
    "groupdet.datasets.jrdb.toolkit",
    "groupdet.datasets.spec",
    "groupdet.baselines",
    "groupdet.augment",
    "groupdet.evaluate",
    "groupdet.registry",
    "groupdet.modelspec",
    "groupdet.grouper",
    "groupdet.errors",
    "groupdet.params",
    "groupdet.fileio",
)

_BLOCK_TORCH = """
import importlib, json, sys, traceback

class BlockTorch:
    def find_spec(self, name, path=None, target=None):
        if name == "torch" or name.startswith("torch."):
            raise ModuleNotFoundError(f"torch is blocked; imported by {who()}")
        return None

def who():
    frames = [f for f in traceback.extract_stack() if "/groupdet/" in f.filename.replace("\\\\", "/")]
    return f"{frames[-1].filename}:{frames[-1].lineno}" if frames else "?"

sys.meta_path.insert(0, BlockTorch())
failed = {}
for name in MODULES:
    try:
        importlib.import_module(name)
    except Exception as exc:
        failed[name] = f"{type(exc).__name__}: {exc}"
print(json.dumps(failed))
"""


def test_numpy_only_modules_load_without_torch():
    failed = json.loads(_fresh(f"MODULES = {NUMPY_ONLY!r}\n" + _BLOCK_TORCH))
    assert failed == {}, "\n".join(f"{m}: {e}" for m, e in failed.items())


def test_the_torch_block_catches_a_module_that_needs_torch():
    failed = json.loads(_fresh("MODULES = ('groupdet.nn.model',)\n" + _BLOCK_TORCH))
    assert "torch is blocked" in failed["groupdet.nn.model"]
