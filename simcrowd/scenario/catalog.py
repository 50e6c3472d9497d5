"""The shipped scenarios, and finding a scenario by file name or by shipped name.

``simcrowd run campus`` finds the shipped ``campus.yaml`` (package data:
``simcrowd/scenarios/``, found through :mod:`importlib.resources`, so an installed wheel
has them too); an unknown name is a :class:`~simcrowd.errors.ScenarioNotFoundError` that
suggests a close name and lists the shipped scenarios. A name ending in ``.yaml`` / ``.yml``
or holding a path separator is a path, never a shipped name. A stress plan or check suite
names its scenario with :func:`resolve_reference`: a shipped name, or a path relative to the
plan's folder that stays inside it.
"""

from __future__ import annotations

import os
from importlib.resources import files
from pathlib import Path

from groupdet.errors import did_you_mean

from ..errors import ScenarioNotFoundError
from .parse import load_scenario
from .spec import Scenario

__all__ = [
    "SCENARIOS_DIR",
    "available_scenarios",
    "is_path",
    "resolve_scenario",
    "resolve_reference",
    "open_scenario",
]

#: The shipped scenarios: the package data folder ``simcrowd/scenarios/`` (``nav/``,
#: ``stress/`` and ``checks/`` below it), where an editable install and a wheel both put it.
SCENARIOS_DIR = Path(str(files("simcrowd") / "scenarios"))


def available_scenarios(folder: str | Path | None = None) -> dict[str, Path]:
    """``{name: file}`` of the shipped scenarios (``folder``, default :data:`SCENARIOS_DIR`),
    named by file stem (``campus`` for ``simcrowd/scenarios/campus.yaml``), sorted by name."""
    folder = SCENARIOS_DIR if folder is None else Path(folder)
    if not folder.is_dir():
        return {}
    return {p.stem: p for p in sorted(folder.glob("*.yaml")) if p.is_file()}


def is_path(spec: str | Path) -> bool:
    """Whether ``spec`` names a file rather than a shipped scenario: a :class:`~pathlib.Path`,
    a name ending in ``.yaml`` / ``.yml``, or one holding a path separator."""
    if isinstance(spec, Path):
        return True
    seps = {"/", os.sep} | ({os.altsep} if os.altsep else set())
    return Path(spec).suffix.lower() in (".yaml", ".yml") or any(s in spec for s in seps)


def resolve_scenario(spec: str | Path, folder: str | Path | None = None) -> Path:
    """The scenario file ``spec`` names: a path (:func:`is_path`) as given, else a shipped
    scenario by name (``"campus"``, see :func:`available_scenarios`) or an existing file.

    Raises:
        ScenarioNotFoundError: neither; for a name, the message suggests a close name and
            lists the shipped scenarios.
    """
    path = Path(spec)
    text = str(spec)
    if is_path(spec):
        if path.exists():
            return path
        shipped = available_scenarios(folder)
        hint = (
            f" (the shipped scenario is named without the suffix: {path.stem})"
            if path.parent == Path(".") and path.stem in shipped
            else ""
        )
        raise ScenarioNotFoundError(f"{text}: no such file{hint}", text)
    known = available_scenarios(folder)
    if text in known:
        return known[text]
    if path.exists():
        return path
    names = ", ".join(known) if known else "none found"
    hint = did_you_mean(Path(text).stem, known)
    hint = f"{hint} " if hint.startswith("did you mean") else ""
    raise ScenarioNotFoundError(
        f"{text}: no such file or shipped scenario; {hint}shipped scenarios: {names}", text
    )


def resolve_reference(spec: str, referrer: str | Path, folder: str | Path | None = None) -> Path:
    """The scenario file a stress plan or check suite ``referrer`` names with ``spec``: a path
    relative to ``referrer``'s folder (it must stay inside that folder: no absolute path, no
    ``..`` out of it), or a shipped scenario's name (:func:`resolve_scenario`).

    Raises:
        ScenarioNotFoundError: an absolute path, a path leaving the folder, a path that names
            no file, or an unknown name; one line.
    """
    text = str(spec)
    path = Path(text)
    home = Path(referrer).parent
    where = f"a path relative to the folder of {referrer}"
    if path.is_absolute() or path.drive:
        raise ScenarioNotFoundError(
            f"{text}: expected a shipped scenario's name or {where}, got an absolute path", text
        )
    beside = home / path
    inside = os.path.realpath(beside).startswith(os.path.join(os.path.realpath(home), ""))
    if ".." in path.parts or not inside:
        raise ScenarioNotFoundError(
            f"{text}: expected a shipped scenario's name or {where}, got a path out of that folder",
            text,
        )
    if beside.is_file():
        return beside
    if is_path(text):
        raise ScenarioNotFoundError(f"{text}: no such file in {home}", text)
    return resolve_scenario(text, folder)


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
