"""Navigation policies that need no learning, for ``simcrowd/GroupNav-v0``.

Every policy acts from the observation dict alone (:func:`parse_observation`), so the same
policy runs on ground-truth and on perceived observations; ``act(obs)`` returns an action of
the environment's action space:

* holonomic: ``float32 [v_forward, v_left]`` in m/s in the robot frame, speed <= ``v_max``;
* unicycle: ``float32 [v, omega]``, ``v`` in ``[0, v_max]`` m/s, ``omega`` in
  ``[-w_max, w_max]`` rad/s (positive = turn left);
* discrete (``discrete=True``): an ``int`` in ``[0, 81)``, the entry of :func:`discrete_actions`
  nearest to the continuous action the policy wanted (:func:`to_discrete`).

Frames: the observation is robot-centric (x forward, y left, metres); people's and groups'
velocities are world velocities expressed in the robot frame (m/s). A rollout (in
:class:`SamplingMPC`) happens in the robot frame of the current step, which is inertial over
the rollout (the robot's own turning is integrated explicitly).

Policies:

* :class:`StraightToGoal`: head for the goal at ``v_max`` (a floor).
* :class:`SocialForce`: Helbing-style goal attraction plus exponential repulsion from people,
  integrated as a velocity update that is stable at dt 0.25 s.
* :class:`GroupAwareSocialForce`: the same plus repulsion from group spaces (each group's disc
  of radius ``extent`` around its centre), stronger for standing groups.
* :class:`SamplingMPC`: after G-MPC: constant candidate actions rolled out for about 1 s
  against constant-velocity people and groups; cost = group-space proximity + personal
  space + collision + distance to goal; the cheapest candidate is taken.

The observation is read in :mod:`.observation`, the action tables are :mod:`.actions`' (the
environment's own), the base class and the floors live in :mod:`.policy`, the social forces
in :mod:`.social_force`, the MPC in :mod:`.mpc`; this module gathers them.

Build one for an environment with ``Policy.from_env(env, seed=...)`` (reads
``env.unwrapped.robot_kind``, ``v_max``, ``w_max``, ``dt`` and whether the action space is
discrete), or by name with :func:`make_policy`.
"""

from __future__ import annotations

from typing import Any

from .actions import N_HEADINGS, N_SPEEDS, ROBOT_KINDS, discrete_actions, to_discrete
from .mpc import SamplingMPC
from .observation import NavObservation, PolicyError, closest_points, parse_observation
from .policy import Policy, RandomPolicy, StraightToGoal
from .social_force import GroupAwareSocialForce, SocialForce

__all__ = [
    "PolicyError",
    "NavObservation",
    "parse_observation",
    "closest_points",
    "discrete_actions",
    "to_discrete",
    "ROBOT_KINDS",
    "N_SPEEDS",
    "N_HEADINGS",
    "Policy",
    "StraightToGoal",
    "SocialForce",
    "GroupAwareSocialForce",
    "SamplingMPC",
    "POLICIES",
    "make_policy",
    "RandomPolicy",
]


POLICIES: dict[str, type[Policy]] = {
    "random": RandomPolicy,
    "straight": StraightToGoal,
    "social-force": SocialForce,
    "group-sf": GroupAwareSocialForce,
    "mpc": SamplingMPC,
}
"""The shipped policies by name (``simcrowd nav-eval --policy NAME``)."""


def make_policy(name: str, env: Any, seed: int | None = None, **kwargs: Any) -> Policy:
    """The shipped policy ``name`` (a key of :data:`POLICIES`) for ``env``.

    Raises:
        PolicyError: an unknown name (the message lists the known ones).
    """
    if name not in POLICIES:
        raise PolicyError(
            f"unknown policy {name!r}; known: {', '.join(POLICIES)} (or oracle in nav-eval, learned, learned:PATH, MODULE:CLASS, or sb3:PATH.zip)"
        )
    return POLICIES[name].from_env(env, seed=seed, **kwargs)
