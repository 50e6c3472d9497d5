"""The actions of ``simcrowd/GroupNav-v0``: CrowdNav's 81 discrete actions and the nearest
of them to a continuous action.

A holonomic robot's action is ``[v_forward, v_left]`` (m/s, robot frame), a unicycle's
``[v, omega]`` (m/s, rad/s, positive omega turns left). The discrete space indexes the rows of
:func:`discrete_actions`, the table the environment steps with.

:func:`check_box_action` and :func:`check_discrete_action` are the environment's checks of
an action before a step: a continuous action is two numbers, not NaN (values beyond the box,
infinities included, are clipped to it, as CrowdNav does), a discrete one an integer in
``[0, 81)``.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import SimcrowdError

__all__ = [
    "ROBOT_KINDS",
    "N_SPEEDS",
    "N_HEADINGS",
    "ActionError",
    "discrete_actions",
    "to_discrete",
    "check_box_action",
    "check_discrete_action",
]

ROBOT_KINDS = ("holonomic", "unicycle")
N_SPEEDS, N_HEADINGS = 5, 16
"""The discrete action space: action 0 = stop, then 5 speeds x 16 headings (81 actions)."""


def discrete_actions(kind: str, v_max: float, w_max: float) -> np.ndarray:
    """CrowdNav's 81 actions as ``float64[81, 2]`` continuous actions.

    Row 0 is stop; row ``1 + 16 * i + j`` is speed ``i`` (of 5, exponentially spaced up to
    ``v_max``: ``v_max * (exp((i + 1) / 5) - 1) / (e - 1)``) with heading ``j`` (of 16): for a
    holonomic robot the direction ``2 pi j / 16`` in the robot frame, the row being
    ``[v_forward, v_left]``; for a unicycle the turn rate ``linspace(-w_max, w_max, 16)[j]``,
    the row being ``[v, omega]``.
    """
    speeds = v_max * (np.exp((np.arange(N_SPEEDS) + 1) / float(N_SPEEDS)) - 1.0) / (math.e - 1.0)
    out = [(0.0, 0.0)]
    if kind == "holonomic":
        angles = np.linspace(0.0, 2 * np.pi, N_HEADINGS, endpoint=False)
        out += [(s * math.cos(a), s * math.sin(a)) for s in speeds for a in angles]
    else:
        rates = np.linspace(-w_max, w_max, N_HEADINGS)
        out += [(s, w) for s in speeds for w in rates]
    return np.array(out, np.float64)


def to_discrete(action: np.ndarray, robot: str, v_max: float, w_max: float) -> int:
    """The index of the :func:`discrete_actions` row nearest to a continuous ``action``
    (holonomic: Euclidean in m/s; unicycle: with ``v / v_max`` and ``omega / w_max`` scaled
    to the same range)."""
    table = discrete_actions(robot, v_max, w_max)
    scale = (
        np.array([1.0, 1.0])
        if robot == "holonomic"
        else np.array([1.0 / max(v_max, 1e-9), 1.0 / max(w_max, 1e-9)])
    )
    d = (((table - np.asarray(action, dtype=np.float64)[None]) * scale) ** 2).sum(axis=1)
    return int(np.argmin(d))


class ActionError(SimcrowdError, ValueError):
    """An action that is not in the environment's action space; the message names the
    action and the space."""


def _shown(action) -> str:
    text = repr(action)
    return text if len(text) <= 80 else text[:77] + "..."


def check_box_action(action, space) -> np.ndarray:
    """A continuous action as ``float64[2]``: two numbers, not NaN (any shape of 2
    elements; values beyond ``space``, infinities included, are clipped to it by the step).

    Raises:
        ActionError: not numbers, not 2 of them, or NaN (naming the action and ``space``).
    """
    try:
        a = np.asarray(action, np.float64)
    except (TypeError, ValueError):
        a = None
    if a is None or a.size != 2 or np.isnan(a).any():
        raise ActionError(
            f"action {_shown(action)}: expected 2 numbers (not NaN) for {space}; "
            "values beyond the box are clipped to it"
        )
    return a.reshape(2)


def check_discrete_action(action, space) -> int:
    """A discrete action as an ``int``: an integer (Python or numpy, or a one-element integer
    array) in ``[0, space.n)``.

    Raises:
        ActionError: a float, a bool, another type or an index out of range.
    """
    a = action
    if isinstance(a, np.ndarray) and a.size == 1 and np.issubdtype(a.dtype, np.integer):
        a = a.reshape(()).item()
    ok = isinstance(a, (int, np.integer)) and not isinstance(a, (bool, np.bool_))
    if not ok or not 0 <= int(a) < space.n:
        raise ActionError(
            f"action {_shown(action)}: expected an integer in [0, {space.n}) ({space})"
        )
    return int(a)
