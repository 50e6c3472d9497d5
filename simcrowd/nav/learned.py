"""A learned navigation policy that sees people and groups: one token per entity, attention.

The network (:class:`TokenPolicyNet`) reads a ``simcrowd/GroupNav-v0`` observation as tokens,
all in the robot frame (x forward, y left) and scaled to about unit size
(:data:`LENGTH_SCALE` m, :data:`SPEED_SCALE` m/s):

* the robot: goal (x, y, distance, unit direction), its velocity, heading, radius, ``v_max``;
* each person (a real row of ``humans``): position, velocity, radius, distance, group size,
  and its distance beyond the robot's and its own bodies (m);
* each group (a real row of ``groups``, ground truth or the detector's): centre, velocity,
  size, the extent of its group space (the disc's radius, :mod:`.groupspace`), walking,
  confidence, and the gap from the robot's body to the disc (m, negative inside);
* each wall segment (a real row of ``walls``): its end points, its closest point and gap.

Each kind has its own embedding (an MLP to ``d_model``); the robot token then attends over
all tokens in ``layers`` blocks of multi-head attention (the robot token queries, every
token keys and values) with the observation's masks as the key padding mask, so a masked
row changes nothing (its features are never read). The result, joined with the robot's
embedding, is the feature vector (``features_dim``); a linear head gives the action mean:

* holonomic: ``[v_forward, v_left]`` m/s (the environment clips the speed to ``v_max``);
* unicycle: ``[v, omega]`` m/s and rad/s (clipped to the box by :class:`LearnedPolicy`).

The same :class:`TokenEncoder` is stable-baselines3's features extractor in PPO
(:mod:`.training`); the weights of a checkpoint are the encoder's and the action head's
(:func:`save_checkpoint`, :func:`load_checkpoint`: a dict of tensors and plain values, read
with ``torch.load(weights_only=True)``), with the recipe that trained them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from .observation import PolicyError

__all__ = [
    "LENGTH_SCALE",
    "SPEED_SCALE",
    "NetConfig",
    "TokenEncoder",
    "TokenPolicyNet",
    "LearnedPolicy",
    "SHIPPED_WEIGHTS",
    "save_checkpoint",
    "load_checkpoint",
    "obs_to_tensors",
    "BASE_KEY",
    "RESIDUAL_BASES",
    "base_policy",
]

#: m: positions and distances are divided by this.
LENGTH_SCALE = 4.0
#: m/s: velocities are divided by this.
SPEED_SCALE = 1.5
#: Scaled features are clipped to +-this (a person 40 m away reads as 40 m / 4 = 10).
CLIP = 10.0
#: The shipped policy's checkpoint (package data).
SHIPPED_WEIGHTS = Path(__file__).resolve().parent / "weights" / "learned.pt"
#: The checkpoint format.
FORMAT = "simcrowd-nav-learned-1"

OBS_KEYS = ("robot", "humans", "humans_mask", "groups", "groups_mask", "walls", "walls_mask")


#: The observation key of a residual network's base action (m/s, rad/s; the base policy's).
BASE_KEY = "base_action"
#: Hand-made policies a residual network may correct (``NetConfig.residual``).
RESIDUAL_BASES = ("mpc", "group-sf")


@dataclass(frozen=True)
class NetConfig:
    """The network's sizes: ``d_model`` (token width), ``heads`` (attention heads, dividing
    ``d_model``), ``layers`` (attention blocks); ``residual``: None, or the hand-made policy
    (:data:`RESIDUAL_BASES`) whose action the network corrects: its output is added to that
    policy's action, which the robot token also reads (observation key :data:`BASE_KEY`), and
    its action head starts at zero, so the untrained network is exactly the base policy."""

    d_model: int = 64
    heads: int = 4
    layers: int = 2
    residual: str | None = None

    @property
    def features_dim(self) -> int:
        """Width of the features (robot embedding + attended context)."""
        return 2 * self.d_model


def _mlp(n_in: int, d: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(n_in, d), nn.ReLU(), nn.Linear(d, d))


def _gap_to_segments(a: torch.Tensor, b: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Closest points ``(..., 2)`` of segments ``a -> b`` to the origin and their distances."""
    d = b - a
    dd = (d * d).sum(-1).clamp_min(1e-9)
    t = (-(a * d).sum(-1) / dd).clamp(0.0, 1.0)
    q = a + t[..., None] * d
    return q, q.norm(dim=-1)


def robot_tokens(robot: torch.Tensor, base: torch.Tensor | None = None) -> torch.Tensor:
    """``(B, 11)`` robot token features from ``robot`` ``(B, 9)``; ``(B, 13)`` with a base
    action ``(B, 2)`` (a residual network's)."""
    goal = robot[:, 0:2]
    dist = robot[:, 2:3]
    unit = goal / dist.clamp_min(1e-6)
    parts = [
        goal / LENGTH_SCALE,
        dist / LENGTH_SCALE,
        unit,
        robot[:, 3:5] / SPEED_SCALE,
        robot[:, 5:7],
        robot[:, 7:8] / LENGTH_SCALE,
        robot[:, 8:9] / SPEED_SCALE,
    ]
    if base is not None:
        parts.append(base / SPEED_SCALE)
    return torch.cat(parts, dim=-1).clamp(-CLIP, CLIP)


def human_tokens(humans: torch.Tensor, robot: torch.Tensor) -> torch.Tensor:
    """``(B, M, 8)`` from ``humans`` ``(B, M, 7)``: scaled features plus the gap between
    bodies (m, scaled)."""
    gap = humans[..., 5:6] - humans[..., 4:5] - robot[:, None, 7:8]
    return torch.cat(
        [
            humans[..., 0:2] / LENGTH_SCALE,
            humans[..., 2:4] / SPEED_SCALE,
            humans[..., 4:5] / LENGTH_SCALE,
            humans[..., 5:6] / LENGTH_SCALE,
            humans[..., 6:7] / 4.0,
            gap / LENGTH_SCALE,
        ],
        dim=-1,
    ).clamp(-CLIP, CLIP)


def group_tokens(groups: torch.Tensor, robot: torch.Tensor) -> torch.Tensor:
    """``(B, G, 9)`` from ``groups`` ``(B, G, 8)``: centre, velocity, size, extent, walking,
    confidence and the gap from the robot's body to the group-space disc (scaled)."""
    centre_dist = groups[..., 0:2].norm(dim=-1, keepdim=True)
    gap = centre_dist - groups[..., 5:6] - robot[:, None, 7:8]
    return torch.cat(
        [
            groups[..., 0:2] / LENGTH_SCALE,
            groups[..., 2:4] / SPEED_SCALE,
            groups[..., 4:5] / 4.0,
            groups[..., 5:6] / LENGTH_SCALE,
            groups[..., 6:8],
            gap / LENGTH_SCALE,
        ],
        dim=-1,
    ).clamp(-CLIP, CLIP)


def wall_tokens(walls: torch.Tensor, robot: torch.Tensor) -> torch.Tensor:
    """``(B, W, 7)`` from ``walls`` ``(B, W, 4)``: end points, closest point and the gap from
    the robot's body (scaled)."""
    q, dist = _gap_to_segments(walls[..., 0:2], walls[..., 2:4])
    gap = dist[..., None] - robot[:, None, 7:8]
    return torch.cat([walls / LENGTH_SCALE, q / LENGTH_SCALE, gap / LENGTH_SCALE], dim=-1).clamp(
        -CLIP, CLIP
    )


class _Block(nn.Module):
    """The robot token attends over all tokens (masked); residual, layer norm, MLP."""

    def __init__(self, d: int, heads: int):
        super().__init__()
        self.attn = nn.MultiheadAttention(d, heads, batch_first=True)
        self.norm1 = nn.LayerNorm(d)
        self.ff = nn.Sequential(nn.Linear(d, 2 * d), nn.ReLU(), nn.Linear(2 * d, d))
        self.norm2 = nn.LayerNorm(d)

    def forward(self, query: torch.Tensor, tokens: torch.Tensor, pad: torch.Tensor):
        out, _ = self.attn(query, tokens, tokens, key_padding_mask=pad, need_weights=False)
        x = self.norm1(query + out)
        return self.norm2(x + self.ff(x))


class TokenEncoder(nn.Module):
    """Observation tensors -> features ``(B, features_dim)`` (see the module doc).

    ``forward(obs)`` takes a mapping of batched tensors with the observation's keys
    (:data:`OBS_KEYS`; masks as 0/1 of any dtype)."""

    def __init__(self, config: NetConfig = NetConfig()):
        super().__init__()
        d = config.d_model
        if d % config.heads:
            raise PolicyError(f"d_model {d} is not a multiple of heads {config.heads}")
        if config.residual is not None and config.residual not in RESIDUAL_BASES:
            raise PolicyError(
                f"residual: expected one of {', '.join(RESIDUAL_BASES)} or None, got {config.residual!r}"
            )
        self.config = config
        self.robot = _mlp(13 if config.residual else 11, d)
        self.human = _mlp(8, d)
        self.group = _mlp(9, d)
        self.wall = _mlp(7, d)
        self.kind = nn.Parameter(torch.zeros(4, d))  # robot, person, group, wall
        self.blocks = nn.ModuleList(_Block(d, config.heads) for _ in range(config.layers))

    @property
    def features_dim(self) -> int:
        return self.config.features_dim

    def forward(self, obs: Mapping[str, torch.Tensor]) -> torch.Tensor:
        robot = obs["robot"].float()
        humans, groups, walls = obs["humans"].float(), obs["groups"].float(), obs["walls"].float()
        hmask = obs["humans_mask"].float() > 0.5
        gmask = obs["groups_mask"].float() > 0.5
        wmask = obs["walls_mask"].float() > 0.5
        # masked rows are zeroed first: nothing of them reaches the features
        humans = humans * hmask[..., None]
        groups = groups * gmask[..., None]
        walls = walls * wmask[..., None]
        base = obs[BASE_KEY].float() if self.config.residual else None
        r = self.robot(robot_tokens(robot, base)) + self.kind[0]
        tokens = torch.cat(
            [
                r[:, None],
                self.human(human_tokens(humans, robot)) + self.kind[1],
                self.group(group_tokens(groups, robot)) + self.kind[2],
                self.wall(wall_tokens(walls, robot)) + self.kind[3],
            ],
            dim=1,
        )
        keep = torch.cat([torch.ones_like(hmask[:, :1]), hmask, gmask, wmask], dim=1)
        pad = ~keep
        q = r[:, None]
        for block in self.blocks:
            q = block(q, tokens, pad)
        return torch.cat([r, q[:, 0]], dim=-1)


class TokenPolicyNet(nn.Module):
    """The encoder, the linear action head and the linear value head (the critic, used in
    training): ``forward(obs) -> (B, 2)`` action means; :meth:`value` ``-> (B,)``."""

    def __init__(self, config: NetConfig = NetConfig()):
        super().__init__()
        self.encoder = TokenEncoder(config)
        self.action = nn.Linear(config.features_dim, 2)
        self.value_head = nn.Linear(config.features_dim, 1)
        if config.residual:  # a correction that starts at zero: the base policy itself
            nn.init.zeros_(self.action.weight)
            nn.init.zeros_(self.action.bias)

    def action_and_value(self, obs: Mapping[str, torch.Tensor]):
        """``((B, 2) action means, (B,) values)`` from one pass of the encoder."""
        f = self.encoder(obs)
        return self.action(f), self.value_head(f)[:, 0]

    def forward(self, obs: Mapping[str, torch.Tensor]) -> torch.Tensor:
        return self.action(self.encoder(obs))


def obs_to_tensors(
    obs: Mapping[str, Any], batched: bool = False, keys: tuple[str, ...] = OBS_KEYS
) -> dict[str, torch.Tensor]:
    """The observation's arrays (``keys``) as float32 tensors (a batch of one unless
    ``batched``).

    Raises:
        PolicyError: a key the network reads is missing.
    """
    out = {}
    for key in keys:
        if key not in obs:
            raise PolicyError(f"observation has no {key!r} (expected a GroupNav-v0 observation)")
        t = torch.as_tensor(np.asarray(obs[key], np.float32))
        out[key] = t if batched else t[None]
    return out


# --------------------------------------------------------------------- checkpoints
def save_checkpoint(
    path: str | Path,
    net: TokenPolicyNet,
    *,
    robot: str,
    recipe: str,
    extra: Mapping[str, Any] | None = None,
) -> None:
    """Write the network's weights with its sizes, robot kind and the recipe text (YAML)
    that trained it, atomically (a temporary file, then a rename)."""
    path = Path(path)
    doc = {
        "format": FORMAT,
        "net": asdict(net.encoder.config),
        "robot": robot,
        "recipe": recipe,
        "state_dict": {k: v.detach().clone() for k, v in net.state_dict().items()},
        **dict(extra or {}),
    }
    tmp = path.with_name(path.name + ".tmp")
    torch.save(doc, tmp)
    tmp.replace(path)


def load_checkpoint(path: str | Path) -> tuple[TokenPolicyNet, dict[str, Any]]:
    """The network of a checkpoint and the checkpoint's dict (``recipe``, ``robot``, ...),
    read with ``torch.load(weights_only=True)`` (no code is run).

    Raises:
        PolicyError: no such file, or not a learned-policy checkpoint.
    """
    path = Path(path)
    if not path.is_file():
        raise PolicyError(f"no learned-policy checkpoint {path}")
    try:
        doc = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # a truncated or foreign file
        raise PolicyError(f"cannot read the learned-policy checkpoint {path}: {exc}") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        raise PolicyError(f"{path} is not a learned-policy checkpoint ({FORMAT})")
    try:
        net = TokenPolicyNet(NetConfig(**doc["net"]))
        net.load_state_dict(doc["state_dict"])
    except (KeyError, TypeError, RuntimeError) as exc:
        raise PolicyError(f"{path}: the weights do not fit the network: {exc}") from None
    net.eval()
    return net, doc


class LearnedPolicy:
    """A :class:`TokenPolicyNet` as a navigation policy (deterministic: the action mean,
    clipped to the action space's box).

    Args:
        net: the network. robot: ``"holonomic"`` or ``"unicycle"``. v_max: m/s; w_max: rad/s
            (the environment's).
    """

    name = "learned"

    def __init__(
        self,
        net: TokenPolicyNet,
        robot: str,
        v_max: float,
        w_max: float,
        dt: float = 0.25,
        seed: int | None = None,
        robot_visible: bool = False,
    ):
        self.net, self.robot = net.eval(), robot
        self.low, self.high = action_bounds(robot, v_max, w_max)
        self.base = None
        if net.encoder.config.residual:
            self.base = base_policy(
                net.encoder.config.residual, robot, v_max, w_max, dt, seed, robot_visible
            )

    @classmethod
    def from_checkpoint(cls, path: str | Path, env: Any, spec: str = "learned") -> LearnedPolicy:
        """The checkpoint's policy for ``env``.

        Raises:
            PolicyError: a bad checkpoint (see :func:`load_checkpoint`), a discrete action
                space, or a checkpoint trained for the other robot kind.
        """
        net, doc = load_checkpoint(path)
        base = getattr(env, "unwrapped", env)
        if getattr(base, "discrete", False):
            raise PolicyError(
                f"--policy {spec}: the learned policy acts in a Box, not Discrete(81)"
            )
        kind = base.robot_kind
        if doc["robot"] != kind:
            raise PolicyError(
                f"--policy {spec}: trained for a {doc['robot']} robot, the environment's is {kind}"
            )
        torch.set_num_threads(1)  # small network: one thread is fastest on a busy CPU
        return cls(
            net,
            kind,
            float(base.v_max),
            float(base.w_max),
            float(base.dt),
            robot_visible=bool(getattr(base, "robot_visible", False)),
        )

    def reset(self, seed: int | None = None) -> None:
        """Reseed the base policy of a residual network (nothing else is random)."""
        if self.base is not None:
            self.base.reset(seed)

    def act(self, obs: Mapping[str, Any]) -> np.ndarray:
        if self.base is None:
            with torch.no_grad():
                a = self.net(obs_to_tensors(obs))[0].numpy().astype(np.float64)
        else:
            b = np.asarray(self.base.act(obs), np.float64)
            t = obs_to_tensors({**obs, BASE_KEY: b}, keys=OBS_KEYS + (BASE_KEY,))
            with torch.no_grad():
                a = b + self.net(t)[0].numpy().astype(np.float64)
        if not np.all(np.isfinite(a)):
            a = np.zeros(2)
        return np.clip(a, self.low, self.high).astype(np.float32)


def base_policy(
    name: str,
    robot: str,
    v_max: float,
    w_max: float,
    dt: float,
    seed=None,
    robot_visible: bool = False,
):
    """The hand-made policy ``name`` a residual network corrects, for a robot of these limits
    (m/s, rad/s, s) in an environment whose people see the robot or not (``robot_visible``:
    ``mpc``'s ``people_see_robot``)."""
    from .policies import POLICIES, SamplingMPC

    cls = POLICIES[name]
    extra = {"people_see_robot": robot_visible} if issubclass(cls, SamplingMPC) else {}
    return cls(robot=robot, v_max=v_max, w_max=w_max, dt=dt, seed=seed, **extra)


def action_bounds(robot: str, v_max: float, w_max: float) -> tuple[np.ndarray, np.ndarray]:
    """The action box ``(low, high)`` of a robot (as the environment's)."""
    if robot == "holonomic":
        return np.array([-v_max, -v_max]), np.array([v_max, v_max])
    return np.array([0.0, -w_max]), np.array([v_max, w_max])


def count_parameters(net: nn.Module) -> int:
    """Trainable parameters of ``net``."""
    return int(sum(p.numel() for p in net.parameters() if p.requires_grad))
