"""Scenarios: what a scene holds (:mod:`.spec`), how a YAML file becomes one
(:mod:`.parse`), and the shipped ones (:mod:`.catalog`).

Configuration sits at the bottom of the data flow: importing this package loads the
scenario records and the sensor configuration records (:mod:`simcrowd.sensors.config`),
none of the simulator's or the sensor pipeline's code. ``docs/scenarios.md`` is the
annotated schema.
"""

from ..errors import ScenarioError, ScenarioNotFoundError
from .catalog import SCENARIOS_DIR, available_scenarios, open_scenario, resolve_scenario
from .parse import load_scenario, parse_scenario
from .spec import (
    DEFAULT_GROUP_SIZES,
    Distribution,
    Formation,
    NavSpec,
    PeopleSpec,
    Queue,
    Rect,
    RobotSpec,
    Scenario,
    Sink,
    Source,
    Waypoint,
)

__all__ = [
    "ScenarioError",
    "Distribution",
    "Rect",
    "Waypoint",
    "Sink",
    "Source",
    "Formation",
    "Queue",
    "RobotSpec",
    "NavSpec",
    "PeopleSpec",
    "Scenario",
    "load_scenario",
    "parse_scenario",
    "SCENARIOS_DIR",
    "ScenarioNotFoundError",
    "available_scenarios",
    "resolve_scenario",
    "open_scenario",
    "DEFAULT_GROUP_SIZES",
]
