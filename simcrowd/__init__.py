"""simcrowd: a pymunk crowd simulator with labelled social groups, sensors that turn the
world into bounding-box tracks, and datasets and environments built on them.

Data flows one way: scenario -> world -> sensors -> tracks -> detector (:mod:`groupdet`),
and the subpackages follow it: :mod:`.scenario` (YAML scenario files), :mod:`.crowd` (the
pymunk world, people, forces, groups, the simulation loop), :mod:`.sensors` (camera
projection, occlusion, detector noise), :mod:`.datasets` (run folders, generated datasets,
randomisation, calibration), :mod:`.robustness` (scenario checks and stress tests),
:mod:`.nav` (the navigation environment and policies), :mod:`.render` and
:mod:`.commands` (the ``simcrowd`` command line).
Importing the package registers the gymnasium environment ``simcrowd/GroupNav-v0``
(:mod:`simcrowd.nav`; nothing of the simulator is imported until one is made).
"""

__version__ = "0.1.0"

#: Names importable from the package itself, loaded on first use (``import simcrowd`` stays
#: light: it registers the environment and imports nothing of the simulator).
_LAZY = {
    "Simulation": "simcrowd.crowd.simulation",
    "Scenario": "simcrowd.scenario",
    "load_scenario": "simcrowd.scenario",
    "open_scenario": "simcrowd.scenario",
    "parse_scenario": "simcrowd.scenario",
    "SensorConfig": "simcrowd.sensors.config",
    "GroupNavEnv": "simcrowd.nav.env",
}

__all__ = ["__version__", *_LAZY]


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'simcrowd' has no attribute {name!r}")


def _register() -> None:
    try:
        import gymnasium
    except ImportError:  # pragma: no cover - gymnasium is a dependency
        return
    if "simcrowd/GroupNav-v0" not in gymnasium.registry:
        gymnasium.register(
            id="simcrowd/GroupNav-v0",
            entry_point="simcrowd.nav.env:GroupNavEnv",
            vector_entry_point="simcrowd.nav.vector:GroupNavVectorEnv",
        )


_register()
