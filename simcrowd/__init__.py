"""simcrowd: a pymunk crowd simulator with labelled social groups, sensors that turn the
world into bounding-box tracks, and datasets and environments built on them.

Data flows one way: scenario -> world -> sensors -> tracks -> detector (:mod:`groupdet`).
Importing the package registers the gymnasium environment ``simcrowd/GroupNav-v0``
(:mod:`simcrowd.nav`; nothing of the simulator is imported until one is made).
"""

__version__ = "0.1.0"


def _register() -> None:
    try:
        import gymnasium
    except ImportError:  # pragma: no cover - gymnasium is a dependency
        return
    if "simcrowd/GroupNav-v0" not in gymnasium.registry:
        gymnasium.register(id="simcrowd/GroupNav-v0", entry_point="simcrowd.nav.env:GroupNavEnv")


_register()
