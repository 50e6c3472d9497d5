"""The end of one navigation step that the single environment and the batched one share.

:meth:`simcrowd.nav.env.GroupNavEnv.finish_step` and the stacked step of
:mod:`simcrowd.nav.stacked` compute a step's collisions, goal distances and group spaces
their own ways (one world, or all worlds' arrays at once); from there on the step is one
function of the environment, :func:`step_outcome`, so that both keep the same reward,
metrics and info.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .groupspace import GroupSpace, space_events
from .rewards import reward_terms

__all__ = ["step_outcome"]


def step_outcome(
    env: Any,
    spaces: Sequence[GroupSpace],
    before: np.ndarray,
    after: np.ndarray,
    *,
    collision: bool,
    outside: bool,
    success: bool,
    timeout: bool,
    d_min: float,
    goal_before: float,
    goal_after: float,
    moved: float,
    slowdown: tuple[float, int],
) -> tuple[float, dict]:
    """What the outcome of a step of ``env`` (a :class:`~simcrowd.nav.env.GroupNavEnv`) makes
    of the robot's move from ``before`` to ``after`` (xy, m) among the group ``spaces``
    (:class:`~simcrowd.nav.groupspace.GroupSpace`): the intrusions and new cut-throughs (kept
    on ``env`` for its next step), the reward terms, the recorder's step (``moved`` m,
    ``slowdown`` the people's) and the info's ``time``, ``reward_terms`` and ``events``.

    Returns:
        ``(reward, info)``.
    """
    inside, cutting = space_events(spaces, before, after)
    new_cuts = len(cutting - env._cutting)
    env._cutting = cutting
    terms = reward_terms(
        env.reward_config,
        dt=env.dt,
        collision=collision or outside,
        success=success,
        timeout=timeout,
        d_min=d_min,
        intrusions=inside,
        new_cut_throughs=new_cuts,
        goal_before=goal_before,
        goal_after=goal_after,
    )
    env.recorder.add_step(
        moved=moved,
        velocity=env.velocity,
        heading=env.yaw,
        d_min=d_min,
        intruding=inside > 0,
        new_cut_throughs=new_cuts,
        slowdown=slowdown,
    )
    info = {
        "time": round(env.steps * env.dt, 9),
        "reward_terms": terms,
        "events": {
            "collision": bool(collision),
            "success": bool(success),
            "timeout": bool(timeout),
            "out_of_bounds": bool(outside),
            "cut_through": new_cuts > 0,
            "intrusion": inside > 0,
        },
    }
    return float(sum(terms.values())), info
