"""Group-aware robot navigation: the ``simcrowd/GroupNav-v0`` gymnasium environment.

:mod:`.env` (the environment), :mod:`.vector` (many episodes stepped together, the id's
vector entry point; :mod:`.sb3vec` as a stable-baselines3 ``VecEnv``), :mod:`.config`
(:class:`NavConfig`, its settings), :mod:`.features` and :mod:`.perception`
(observations), :mod:`.actions`, :mod:`.groupspace` (group spaces, intrusion and
cut-through tests), :mod:`.rewards` (:class:`RewardConfig`), :mod:`.metrics` (episode
metrics); :mod:`.policies` (policies that need no learning), :mod:`.oracle` (a planner that
knows the crowd's future, for evaluation), the learned policy (:mod:`.learned`,
:mod:`.training`, :mod:`.residual`) and :mod:`.evaluate`. Importing
this package loads none of them; the names below load on first use.
"""

_LAZY = {
    "GroupNavEnv": "env",
    "GroupNavVectorEnv": "vector",
    "NavConfig": "config",
    "NavConfigError": "config",
    "load_nav_config": "config",
    "ActionError": "actions",
    "load_nav_scenario": "env",
    "discrete_actions": "env",
    "NAV_SCENARIOS_DIR": "env",
    "GroupSpace": "groupspace",
    "group_spaces": "groupspace",
    "RewardConfig": "rewards",
    "REWARD_TERMS": "rewards",
    "EpisodeRecorder": "metrics",
    "METRIC_NAMES": "metrics",
}

#: The registered environment id.
ENV_ID = "simcrowd/GroupNav-v0"


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def register() -> None:
    """Register :data:`ENV_ID` with gymnasium (string entry point: nothing heavy is imported)."""
    import gymnasium

    if ENV_ID not in gymnasium.registry:
        gymnasium.register(
            id=ENV_ID,
            entry_point="simcrowd.nav.env:GroupNavEnv",
            vector_entry_point="simcrowd.nav.vector:GroupNavVectorEnv",
        )


__all__ = ["ENV_ID", "register", *_LAZY]
