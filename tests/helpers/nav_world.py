"""A toy world for navigation-policy tests: GroupNav-v0 observation dicts built by hand.

People move at constant velocity (or stand); the robot integrates the policy's actions
as the environment does (holonomic: robot-frame velocity, the heading turning to the motion; unicycle: turn by omega dt, then
move v dt along the new heading). Observations follow ``NAV_SPEC``: robot frame, rows sorted
by distance, padding rows 0 with masks, groups of >= 2 members with extent = max member
distance from the centre + body radius + 0.3 m. Walls (``ToyWorld.walls``, world segments)
are listed as ``NAV_SPEC``'s ``walls`` rows: each segment's part within ``WALL_RANGE`` m of the
robot, as its two end points in the robot frame, nearest first (a plain per-segment loop,
written apart from the environment's vectorised code so that the two can be compared).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

MAX_HUMANS, MAX_GROUPS, MAX_WALLS, WALL_RANGE = 20, 8, 8, 5.0


def clipped_walls(walls, robot, heading, max_walls=MAX_WALLS, wall_range=WALL_RANGE):
    """(rows float32[max_walls, 4], mask int8[max_walls]) for world segments ``walls``."""
    c, s = math.cos(heading), math.sin(heading)
    found = []
    for a, b in walls:
        a, b = np.asarray(a, float) - robot, np.asarray(b, float) - robot
        a = np.array([c * a[0] + s * a[1], -s * a[0] + c * a[1]])
        b = np.array([c * b[0] + s * b[1], -s * b[0] + c * b[1]])
        ts = np.linspace(0.0, 1.0, 20001)  # dense sampling: slow but obviously right
        pts = a[None] + ts[:, None] * (b - a)[None]
        d = np.hypot(pts[:, 0], pts[:, 1])
        inside = np.flatnonzero(d <= wall_range)
        if not inside.size:
            continue
        found.append((float(d.min()), pts[inside[0]], pts[inside[-1]]))
    found.sort(key=lambda f: f[0])
    rows = np.zeros((max_walls, 4), np.float32)
    mask = np.zeros(max_walls, np.int8)
    for k, (_, p0, p1) in enumerate(found[:max_walls]):
        rows[k] = [*p0, *p1]
        mask[k] = 1
    return rows, mask


def wall_gap(walls, point, radius):
    """Smallest distance (m) from a body of ``radius`` at ``point`` to the segments (inf without)."""
    best = math.inf
    for a, b in walls:
        a, b = np.asarray(a, float), np.asarray(b, float)
        t = np.clip(np.dot(point - a, b - a) / max(np.dot(b - a, b - a), 1e-12), 0, 1)
        best = min(best, float(np.linalg.norm(point - (a + t * (b - a)))) - radius)
    return best


@dataclass
class Person:
    pos: tuple[float, float]
    vel: tuple[float, float] = (0.0, 0.0)
    group: int = -1
    radius: float = 0.3


@dataclass
class ToyWorld:
    robot: np.ndarray
    goal: np.ndarray
    heading: float = 0.0
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(2))  # world frame
    people: list[Person] = field(default_factory=list)
    radius: float = 0.3
    v_max: float = 1.0
    w_max: float = 1.0
    dt: float = 0.25
    kind: str = "holonomic"
    walls: list = field(default_factory=list)  # [((x0, y0), (x1, y1)), ...] world frame, m

    def __post_init__(self):
        self.robot = np.asarray(self.robot, float)
        self.goal = np.asarray(self.goal, float)
        self.pos = np.array([p.pos for p in self.people], float).reshape(-1, 2)
        self.vel = np.array([p.vel for p in self.people], float).reshape(-1, 2)

    # --- frames ---
    def _to_robot(self, v: np.ndarray) -> np.ndarray:
        c, s = math.cos(self.heading), math.sin(self.heading)
        return v @ np.array([[c, -s], [s, c]])  # R^T v for row vectors

    def groups(self) -> list[dict]:
        out = []
        ids = sorted({p.group for p in self.people if p.group >= 0})
        for g in ids:
            idx = [i for i, p in enumerate(self.people) if p.group == g]
            if len(idx) < 2:
                continue
            c = self.pos[idx].mean(0)
            v = self.vel[idx].mean(0)
            ext = max(np.linalg.norm(self.pos[i] - c) + self.people[i].radius for i in idx) + 0.3
            out.append(
                {
                    "id": g,
                    "members": idx,
                    "c": c,
                    "v": v,
                    "extent": ext,
                    "walking": float(np.hypot(*v) > 0.1),
                }
            )
        return out

    def obs(self) -> dict:
        rel = self.pos - self.robot
        d = np.linalg.norm(rel, axis=1)
        order = np.argsort(d, kind="stable")[:MAX_HUMANS]
        humans = np.zeros((MAX_HUMANS, 7), np.float32)
        hmask = np.zeros(MAX_HUMANS, np.int8)
        hgroup = np.full(MAX_HUMANS, -1, np.int64)
        groups = self.groups()
        gd = [np.linalg.norm(g["c"] - self.robot) for g in groups]
        gorder = list(np.argsort(gd, kind="stable")[:MAX_GROUPS])
        grows = np.zeros((MAX_GROUPS, 8), np.float32)
        gmask = np.zeros(MAX_GROUPS, np.int8)
        row_of = {}
        for row, k in enumerate(gorder):
            g = groups[k]
            row_of[g["id"]] = row
            grows[row] = [
                *self._to_robot(g["c"] - self.robot),
                *self._to_robot(g["v"]),
                len(g["members"]),
                g["extent"],
                g["walking"],
                1.0,
            ]
            gmask[row] = 1
        sizes = {g["id"]: len(g["members"]) for g in groups}
        for row, i in enumerate(order):
            p = self.people[i]
            humans[row] = [
                *self._to_robot(rel[i]),
                *self._to_robot(self.vel[i]),
                p.radius,
                d[i],
                sizes.get(p.group, 1),
            ]
            hmask[row] = 1
            hgroup[row] = row_of.get(p.group, -1)
        gl = self._to_robot(self.goal - self.robot)
        robot = np.array(
            [
                gl[0],
                gl[1],
                np.hypot(*gl),
                *self._to_robot(self.velocity),
                math.cos(self.heading),
                math.sin(self.heading),
                self.radius,
                self.v_max,
            ],
            np.float32,
        )
        walls, wmask = clipped_walls(self.walls, self.robot, self.heading)
        return {
            "robot": robot,
            "humans": humans,
            "humans_mask": hmask,
            "groups": grows,
            "groups_mask": gmask,
            "human_group": hgroup,
            "walls": walls,
            "walls_mask": wmask,
        }

    def step(self, action) -> None:
        a = np.asarray(action, float)
        if self.kind == "holonomic":
            c, s = math.cos(self.heading), math.sin(self.heading)
            self.velocity = np.array([c * a[0] - s * a[1], s * a[0] + c * a[1]])
            if np.hypot(*self.velocity) > 1e-6:  # the heading follows the motion, as in the env
                self.heading = math.atan2(self.velocity[1], self.velocity[0])
        else:
            self.heading += a[1] * self.dt
            self.velocity = a[0] * np.array([math.cos(self.heading), math.sin(self.heading)])
        self.robot = self.robot + self.velocity * self.dt
        self.pos = self.pos + self.vel * self.dt


def drive(world: ToyWorld, policy, steps: int = 80, tol: float = 0.2) -> dict:
    """Run ``policy`` in ``world`` until the goal (``tol`` m) or ``steps``; the path, the
    actions, the closest body gap to any person (m), to any wall (m, negative = through it)
    and each group's closest approach of the robot's body to its disc (m, negative = inside)."""
    path, actions = [world.robot.copy()], []
    min_gap = math.inf
    min_wall = wall_gap(world.walls, world.robot, world.radius)
    disc_gap = {g["id"]: math.inf for g in world.groups()}
    for _ in range(steps):
        a = policy.act(world.obs())
        actions.append(np.asarray(a, float))
        world.step(a)
        path.append(world.robot.copy())
        min_wall = min(min_wall, wall_gap(world.walls, world.robot, world.radius))
        if len(world.pos):
            min_gap = min(
                min_gap,
                float((np.linalg.norm(world.pos - world.robot, axis=1) - world.radius - 0.3).min()),
            )
        for g in world.groups():
            disc_gap[g["id"]] = min(
                disc_gap[g["id"]],
                float(np.linalg.norm(world.robot - g["c"]) - g["extent"] - world.radius),
            )
        if np.linalg.norm(world.goal - world.robot) < tol:
            break
    return {
        "path": np.array(path),
        "actions": np.array(actions),
        "reached": bool(np.linalg.norm(world.goal - world.robot) < tol),
        "min_gap": min_gap,
        "disc_gap": disc_gap,
        "min_wall": min_wall,
    }
