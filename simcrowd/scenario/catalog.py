"""The shipped scenarios, and finding a scenario by file name or by shipped name.

``simcrowd run campus`` finds ``scenarios/campus.yaml``; an unknown name is a
:class:`~simcrowd.errors.ScenarioNotFoundError` that suggests a close name and lists the
shipped scenarios.
"""

from __future__ import annotations

from pathlib import Path

from groupdet.errors import did_you_mean

from ..errors import ScenarioNotFoundError
from .parse import load_scenario
from .spec import Scenario

__all__ = ["SCENARIOS_DIR", "available_scenarios", "resolve_scenario", "open_scenario"]

#: The shipped scenarios: the repository's ``scenarios/`` folder (the project is installed
#: editable, ``pip install -e .``, so it sits next to the package).
SCENARIOS_DIR = Path(__file__).resolve().parents[2] / "scenarios"


def available_scenarios(folder: str | Path | None = None) -> dict[str, Path]:
    """``{name: file}`` of the shipped scenarios (``folder``, default :data:`SCENARIOS_DIR`),
    named by file stem (``campus`` for ``scenarios/campus.yaml``), sorted by name."""
    folder = SCENARIOS_DIR if folder is None else Path(folder)
    if not folder.is_dir():
        return {}
    return {p.stem: p for p in sorted(folder.glob("*.yaml")) if p.is_file()}


def resolve_scenario(spec: str | Path, folder: str | Path | None = None) -> Path:
    """The scenario file ``spec`` names: an existing path as given, else a shipped
    scenario by name (``"campus"`` or ``"campus.yaml"``, see :func:`available_scenarios`).

    Raises:
        ScenarioNotFoundError: neither; the message suggests a close name and lists the
            shipped scenarios.
    """
    path = Path(spec)
    if path.exists():
        return path
    known = available_scenarios(folder)
    text = str(spec)
    bare = path.parent == Path(".") and path.suffix in ("", ".yaml", ".yml")
    if not bare:
        raise ScenarioNotFoundError(f"{text}: no such file", text)
    stem = path.stem if path.suffix else text
    if stem in known:
        return known[stem]
    names = ", ".join(known) if known else "none found"
    hint = did_you_mean(Path(text).stem, known)
    hint = f"{hint} " if hint.startswith("did you mean") else ""
    raise ScenarioNotFoundError(
        f"{text}: no such file or shipped scenario; {hint}shipped scenarios: {names}", text
    )


def open_scenario(spec: str | Path, folder: str | Path | None = None) -> Scenario:
    """Find (:func:`resolve_scenario`) and load (:func:`~simcrowd.scenario.parse.load_scenario`)
    the scenario ``spec`` names: a file, or a shipped scenario's name such as ``campus``.
    ``Scenario.path`` is the file it came from.

    Raises:
        ScenarioNotFoundError: no such file or shipped scenario, or a folder.
        ScenarioError: the file is not a valid scenario.
    """
    path = resolve_scenario(spec, folder)
    try:
        return load_scenario(path)
    except IsADirectoryError:
        raise ScenarioNotFoundError(
            f"{path}: is a folder, expected a scenario YAML file", str(path)
        ) from None
    except FileNotFoundError:
        raise ScenarioNotFoundError(f"{path}: no such file", str(path)) from None
