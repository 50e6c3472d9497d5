"""The navigation scenes: the shipped ones in ``simcrowd/scenarios/nav/`` and scenario files
with a ``nav:`` section (start and goal regions)."""

from __future__ import annotations

from pathlib import Path

from ..errors import ScenarioError
from ..scenario import SCENARIOS_DIR, Scenario, open_scenario

__all__ = ["NAV_SCENARIOS_DIR", "load_nav_scenario"]

#: The shipped navigation scenes.
NAV_SCENARIOS_DIR = SCENARIOS_DIR / "nav"


def load_nav_scenario(spec: str | Path) -> Scenario:
    """A navigation scenario: ``"plaza"`` / ``"nav-plaza"`` (``simcrowd/scenarios/nav/plaza.yaml``) or a path.

    Raises:
        ScenarioNotFoundError: no such file or shipped navigation scenario.
        ScenarioError: not valid, or without a ``nav:`` section.
    """
    text = str(spec)
    name = text[4:] if text.startswith("nav-") and not Path(text).exists() else text
    sc = open_scenario(name, NAV_SCENARIOS_DIR)
    if sc.nav is None:
        raise ScenarioError(
            sc.path, None, "nav", "a navigation scenario needs a nav: section (start, goal regions)"
        )
    return sc


def _names_a_scenario(spec: str | Path) -> bool:
    """Whether ``spec``, given as the environment's config, names a scenario instead (the
    environment's first argument used to be the scenario): a shipped name (no YAML suffix,
    no such file) or a scenario file (a mapping with a ``world`` key)."""
    path = Path(spec)
    if not path.exists():
        return path.suffix not in (".yaml", ".yml")
    if not path.is_file():
        return False
    import yaml

    try:
        root = yaml.compose(path.read_text(encoding="utf-8"), Loader=yaml.SafeLoader)
    except (yaml.YAMLError, UnicodeDecodeError):
        return False
    return isinstance(root, yaml.MappingNode) and any(
        isinstance(k, yaml.ScalarNode) and k.value == "world" for k, _ in root.value
    )
