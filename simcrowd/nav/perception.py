"""Perceived observations of ``simcrowd/GroupNav-v0``: the people as a robot-mounted panorama
camera, a detector and a ground-plane tracker see them, grouped by a
:class:`groupdet.grouper.Grouper`.

Each environment step :class:`Perception` does what a robot would do with one new image:

1. **Detect.** The sensor model (:func:`simcrowd.sensors.pipeline.sense`) turns the current
   frame into noisy boxes (misses, jitter of the scenario's noise preset; its tracker model
   is left out: the tracking is step 3), and its false positives, static phantoms that live
   a few steps, are kept from step to step here (:meth:`Perception._phantoms`).
2. **Range.** Each box is back-projected to the ground along its centre column's bearing,
   at the range :func:`box_ranges` fuses from what the box can tell: its width (the body
   radius, :class:`BodyPrior`: the scenario's mean), its height (both edges inside the
   image: the mean body height) and its bottom row, the feet, only when that edge lies
   visibly inside the image (farther than the detector's jitter from the bottom edge: a box
   of someone nearer than about 2.7 m is cut off there and its bottom row says nothing).
   Each estimate carries its spread, so the position measurement has a covariance (range
   less sure than bearing).
3. **Track.** A constant-velocity Kalman tracker (:class:`~simcrowd.nav.tracker.PeopleTracker`)
   filters positions and velocities, reports a track once seen over its birth delay
   (seconds), and keeps it through misses of up to ``max_coast`` s at its predicted position
   with its age (s since its last detection).
4. **Group.** The grouper labels the window of the last :data:`WINDOW_STEPS` steps of the
   reported tracks' boxes.

:func:`with_truth` swaps parts of a perceived observation for the truth (missed people,
false people, positions, velocities, grouping): what each part costs a policy
(``benchmarks/nav_perception.py``).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace

import numpy as np

from ..crowd.state import FrameState
from .tracker import PeopleTracker, TrackerSettings

__all__ = [
    "PERCEIVED_RADIUS",
    "PERCEIVED_HEIGHT",
    "WINDOW_STEPS",
    "TRUTH_PARTS",
    "BodyPrior",
    "Perceived",
    "Perception",
    "box_ranges",
    "with_truth",
]

#: The body radius (m) assumed for perceived people (the simulator's mean) and its spread.
PERCEIVED_RADIUS = 0.23
RADIUS_SPREAD = 0.02
#: The body height (m) assumed for perceived people (the simulator's mean) and its spread.
PERCEIVED_HEIGHT = 1.70
HEIGHT_SPREAD = 0.09
#: Steps of the track window given to the grouper.
WINDOW_STEPS = 8
#: Parts of a perceived observation :func:`with_truth` can replace by the truth.
TRUTH_PARTS = ("missed", "false", "position", "velocity", "grouping")
#: An edge nearer than this many of the detector's edge jitters (sd) to the image border
#: counts as cut off.
EDGE_SIGMAS = 3.0


@dataclass(frozen=True)
class Perceived:
    """The people as perceived at one step (world frame; ``k`` reported tracks).

    Attributes:
        pos: ``float64[k, 2]`` m. vel: ``float64[k, 2]`` m/s. radius: ``float64[k]`` m.
        group: ``int64[k]`` group labels (-1 alone). standing: ``bool[k]``.
        confidence: ``float64[k]`` grouping confidences in [0, 1].
        age: ``float64[k]`` s since the track's last detection (0: detected now).
        person: ``int64[k]`` the identity behind each track (-1 a false positive), for
            evaluation only.
    """

    pos: np.ndarray
    vel: np.ndarray
    radius: np.ndarray
    group: np.ndarray
    standing: np.ndarray
    confidence: np.ndarray
    age: np.ndarray
    person: np.ndarray

    @classmethod
    def empty(cls) -> Perceived:
        z = np.zeros(0)
        return cls(np.zeros((0, 2)), np.zeros((0, 2)), z, np.zeros(0, np.int64),
                   np.zeros(0, bool), z, z, np.zeros(0, np.int64))  # fmt: skip

    def people(self) -> tuple:
        """``(pos, vel, radius, group, standing, confidence)``, as the layout builds them."""
        return self.pos, self.vel, self.radius, self.group, self.standing, self.confidence


@dataclass(frozen=True)
class BodyPrior:
    """What the robot assumes of people's bodies: radius and height, m, mean and sd (the
    simulator's defaults; :meth:`of` reads a scenario's ``people`` distributions)."""

    radius: float = PERCEIVED_RADIUS
    radius_sd: float = RADIUS_SPREAD
    height: float = PERCEIVED_HEIGHT
    height_sd: float = HEIGHT_SPREAD

    @classmethod
    def of(cls, people) -> BodyPrior:
        """From a :class:`~simcrowd.scenario.spec.PeopleSpec`."""
        r, h = people.radius, people.height
        return cls(float(r.mean), float(r.std), float(h.mean), float(h.std))


def box_ranges(
    boxes: np.ndarray, cam, det, body: BodyPrior | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Ground range of each panorama box, fused from its width, height and feet row.

    Args:
        boxes: ``float[k, 4]`` xyxy pixels (a panorama's, ``x2`` may pass the width).
        cam: the :class:`~simcrowd.sensors.config.PanoramaCamera`.
        det: the detector's noise model (:class:`~simcrowd.sensors.config.DetectorNoise`):
            its jitter sets how far an edge must be from the border to count as inside,
            and the spread of each estimate. body: the body sizes assumed (default
            :class:`BodyPrior`: :data:`PERCEIVED_RADIUS`, :data:`PERCEIVED_HEIGHT`).

    Returns:
        ``(rho float64[k] m, sigma float64[k])``: the range and its relative spread (sd of
        ``log rho``). The estimates, each ``log``-averaged with weight ``1 / sd^2``:

        - width: ``radius / sin(w / 2f)``, always;
        - height: ``f * height / h``, when top and bottom edges are both inside;
        - feet: ``f * mount_height / (y2 - cy)``, when the bottom edge is inside.
    """
    b = np.asarray(boxes, np.float64).reshape(-1, 4)
    body = body or BodyPrior()
    W, H = cam.image_size
    f = W / (2 * math.pi)
    cy = H / 2 if cam.cy is None else cam.cy
    w = np.maximum(b[:, 2] - b[:, 0], 1e-3)
    h = np.maximum(b[:, 3] - b[:, 1], 1e-3)
    size_sd = math.hypot(det.scale_sigma, det.aspect_sigma / 2)
    edge_sd = math.hypot(det.center_sigma, det.scale_sigma / 2) * h + 0.5  # px
    inside_bottom = b[:, 3] < H - 1.0 - EDGE_SIGMAS * edge_sd
    inside_top = b[:, 1] > 1.0 + EDGE_SIGMAS * edge_sd
    feet = b[:, 3] - cy
    est, var = [], []
    est.append(np.log(body.radius / np.maximum(np.sin(np.minimum(w / (2 * f), 1.5)), 1e-6)))
    var.append(np.full(len(b), size_sd**2 + (body.radius_sd / body.radius) ** 2))
    ok_h = inside_top & inside_bottom
    est.append(np.log(f * body.height / h))
    var.append(np.where(ok_h, size_sd**2 + (body.height_sd / body.height) ** 2, np.inf))
    ok_f = inside_bottom & (feet > 1.0)
    est.append(np.log(f * cam.mount_height / np.maximum(feet, 1.0)))
    var.append(np.where(ok_f, (edge_sd / np.maximum(feet, 1.0)) ** 2 + 1e-6, np.inf))
    est, wgt = np.stack(est), 1.0 / np.stack(var)
    total = wgt.sum(0)
    return np.exp((est * wgt).sum(0) / total), np.sqrt(1.0 / total)


class Perception:
    """The perceived people of one episode, step by step (see the module doc).

    Args:
        sensor: the scenario's :class:`~simcrowd.sensors.config.SensorConfig` (a
            robot-mounted panorama camera). dt: s, the environment step. grouper: a
            :class:`groupdet.grouper.Grouper`. settings: the tracker's. body: the body
            sizes assumed (default :class:`BodyPrior`; the env passes its scenario's).
    """

    def __init__(
        self,
        sensor,
        dt: float,
        grouper,
        settings: TrackerSettings | None = None,
        body: BodyPrior | None = None,
    ):
        from ..sensors.config import TrackerNoise

        # the detector model without its tracker (ours is step 3) and without its phantoms,
        # which live within one call: they are kept here, from step to step (_phantoms)
        self.phantom_model = sensor.noise.detector
        det = replace(sensor.noise.detector, fp_rate=0.0)
        self.sensor = replace(
            sensor, noise=replace(sensor.noise, detector=det, tracker=TrackerNoise())
        )
        self.dt = float(dt)
        self.body = body or BodyPrior()
        self.grouper = grouper
        self.tracker = PeopleTracker(settings)
        self.reset()

    def reset(self) -> None:
        self.tracker.reset()
        # the last WINDOW_STEPS steps: (frame, track ids int64[k] in increasing order, their
        # boxes float64[k, 4] px and scores float64[k]) of the detections that went to a track
        self._seen: deque[tuple] = deque(maxlen=WINDOW_STEPS)
        self._steps = 0
        # phantoms: ground position (m), radius, height (m), steps left
        self._ph = (np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.zeros(0, np.int64))

    def _phantoms(self, robot, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """This step's false positives: ``(boxes float64[g, 4] px, scores float64[g])``.

        As the sensor model's (:mod:`simcrowd.sensors.noise`), but alive from step to step:
        ``Poisson(fp_rate)`` new static person-sized phantoms a step, 2 m to the camera's
        range away in any direction, each living ``Geometric(1 / fp_length)`` steps,
        projected through the moving camera and jittered like people."""
        from ..sensors.cameras import project_rows
        from ..sensors.noise import jitter_boxes
        from ..sensors.pipeline import BOX_DECIMALS, _normalize_x
        from ..sensors.visibility import visibility

        det, cam, vcfg = self.phantom_model, self.sensor.camera, self.sensor.visibility
        pos, rad, hgt, left = self._ph
        k = int(rng.poisson(det.fp_rate)) if det.fp_rate > 0 else 0
        if k:
            u = rng.random((k, 4))
            az = robot.yaw + (2 * u[:, 0] - 1) * math.pi
            rho = 2.0 + u[:, 1] * max(vcfg.max_range - 2.0, 0.5)
            new = np.array([robot.x, robot.y]) + rho[:, None] * np.stack(
                [np.cos(az), np.sin(az)], 1
            )
            pos = np.concatenate([pos, new])
            rad = np.concatenate([rad, 0.2 + 0.1 * u[:, 2]])
            hgt = np.concatenate([hgt, 1.5 + 0.4 * u[:, 3]])
            left = np.concatenate([left, rng.geometric(1.0 / det.fp_length, size=k)])
        live = left > 0
        pos, rad, hgt, left = pos[live], rad[live], hgt[live], left[live]
        self._ph = (pos, rad, hgt, left - 1)
        if not len(pos):
            return np.zeros((0, 4)), np.zeros(0)
        proj = project_rows(cam, pos, rad, hgt, robot.x, robot.y, robot.yaw)
        vis = visibility(proj, cam.image_size, cam.wrap, False, vcfg)
        keep = vis.keep & (np.asarray(proj.range) <= vcfg.max_range)
        W, H = cam.image_size
        boxes = _normalize_x(np.round(vis.boxes[keep], BOX_DECIMALS), W, cam.wrap, H)
        noisy = _normalize_x(np.round(jitter_boxes(boxes, det, rng), BOX_DECIMALS), W, True, H)
        score = 0.05 + (det.fp_score_max - 0.05) * rng.random(len(noisy))
        ok = (noisy[:, 2] - noisy[:, 0] > 1.0) & (noisy[:, 3] - noisy[:, 1] > 1.0)
        return noisy[ok], score[ok]

    def observe(self, frame: FrameState, rng: np.random.Generator) -> Perceived:
        """Take the image of ``frame`` (the robot's pose in ``frame.robot``) and report the
        tracked people. ``rng`` draws the sensor's noise."""
        seen = self.observe_tracks(frame, rng)
        if isinstance(seen, Perceived):
            return seen
        return self.grouped(seen, self.grouper.predict(seen[0]))

    def grouped(self, pending: tuple, pred) -> Perceived:
        """The people :meth:`observe_tracks` left to group (``pending``), with ``pred`` the
        grouper's prediction of its window."""
        _, pos, vel, age, person = pending
        labels = np.asarray(pred.labels, np.int64)
        size = np.bincount(labels)[labels]
        return Perceived(
            pos=pos,
            vel=vel,
            radius=np.full(len(pos), self.body.radius),
            group=np.where(size >= 2, labels, -1),
            standing=np.hypot(*vel.T) < 0.3,
            confidence=np.asarray(pred.scores, np.float64),
            age=age,
            person=person,
        )

    def measure(self, frame: FrameState, rng: np.random.Generator) -> tuple:
        """The image of ``frame`` as the tracker takes it: this step's detections and kept
        phantoms, ``(boxes float64[k, 4] px, scores float64[k], person int64[k] (-1 for a
        phantom), z float64[k, 2] m, R float64[k, 2, 2] m^2)``, each box placed on the ground
        at its bearing and :func:`box_ranges` range, with that range's spread along the
        bearing and 5 cm across it. ``rng`` draws the sensor's noise."""
        from ..sensors.pipeline import detect_frame

        cam = self.sensor.camera
        det_boxes, det_score, det_person = detect_frame(frame, self.sensor, rng)
        robot = frame.robot
        W, _ = cam.image_size
        f = W / (2 * math.pi)
        cx = W / 2 if cam.cx is None else cam.cx
        ph_boxes, ph_scores = self._phantoms(robot, rng)
        b = np.concatenate([det_boxes, ph_boxes])
        scores = np.concatenate([det_score, ph_scores])
        person = np.concatenate([det_person, np.full(len(ph_boxes), -1, np.int64)])
        rho, sig = box_ranges(b, cam, self.sensor.noise.detector, self.body)
        az = robot.yaw + (cx - 0.5 * (b[:, 0] + b[:, 2])) / f
        u = np.stack([np.cos(az), np.sin(az)], axis=1)
        z = np.array([robot.x, robot.y]) + rho[:, None] * u
        sd_r = sig * rho + 0.02
        sd_t = 0.05 + 0.0 * rho
        n_ = np.stack([-u[:, 1], u[:, 0]], axis=1)
        R = (sd_r**2)[:, None, None] * u[:, :, None] * u[:, None, :]
        R += (sd_t**2)[:, None, None] * n_[:, :, None] * n_[:, None, :]
        return b, scores, person, z, R

    def observe_tracks(self, frame: FrameState, rng: np.random.Generator):
        """:meth:`observe` up to the grouper: the Perceived when nobody is reported, else
        ``(window, pos, vel, age, person)``: the window of the reported tracks' boxes for the
        grouper and what :meth:`grouped` needs (the tracks' positions ``float64[k, 2]`` m,
        velocities m/s, ages s and person ids)."""
        time = self._steps * self.dt
        self._steps += 1
        b, scores, person, z, R = self.measure(frame, rng)
        rows = self.tracker.step(time, z, R, person)
        trk = self.tracker
        # (a detection whose track was merged into another in this step, row -1, has none)
        went = np.flatnonzero(rows >= 0)
        went = went[np.argsort(trk.ids[rows[went]])]  # (ids sorted once, searched per window)
        self._seen.append((frame.frame, trk.ids[rows[went]], b[went], scores[went]))
        rep = np.flatnonzero(trk.confirmed())
        if not rep.size:
            return Perceived.empty()
        pos, vel = trk.x[rep, :2].copy(), trk.x[rep, 2:].copy()
        window = self._window(trk.ids[rep], pos, frame)
        return window, pos, vel, trk.age()[rep], trk.person[rep].copy()

    def _window(self, tids: np.ndarray, pos: np.ndarray, frame: FrameState):
        """The grouper's window (a TrackWindow) of the reported tracks ``tids`` (at ``pos``,
        m); a track missed now enters it with the box of its predicted position at the
        current frame."""
        from groupdet.tracks import TrackWindow

        from ..sensors.cameras import project_rows
        from ..sensors.pipeline import _normalize_x

        cam = self.sensor.camera
        frames = [step[0] for step in self._seen]
        T, k = len(frames), len(tids)
        boxes = np.full((k, T, 4), np.nan, np.float32)
        present = np.zeros((k, T), bool)
        scores = np.full((k, T), np.nan, np.float32)
        # every step's (step, track id) keys are sorted (ids increase within a step): one
        # search finds each reported track's row in every step
        counts = [len(step[1]) for step in self._seen]
        if k and sum(counts):
            ids = np.concatenate([step[1] for step in self._seen])
            span = int(max(ids.max(), tids.max())) + 1
            keys = np.repeat(np.arange(T, dtype=np.int64) * span, counts) + ids
            want = (np.arange(T, dtype=np.int64) * span)[None, :] + tids[:, None]  # [k, T]
            row = np.minimum(np.searchsorted(keys, want), keys.size - 1)
            hit = keys[row] == want
            at = row[hit]
            boxes[hit] = np.concatenate([step[2] for step in self._seen])[at]
            scores[hit] = np.concatenate([step[3] for step in self._seen])[at]
            present[hit] = True
        coast = np.flatnonzero(~present[:, -1])
        if coast.size:
            r = frame.robot
            proj = project_rows(
                cam, pos[coast], np.full(coast.size, self.body.radius),
                np.full(coast.size, self.body.height), r.x, r.y, r.yaw,
            )  # fmt: skip
            W, H = cam.image_size
            boxes[coast, -1] = _normalize_x(proj.boxes, W, True, H)
            present[coast, -1] = True
            last = np.nanmax(np.where(present[coast], scores[coast], -np.inf), axis=1)
            scores[coast, -1] = np.where(np.isfinite(last), last, 0.5)
        window = TrackWindow(
            boxes=boxes,
            present=present,
            person_ids=tids.astype(np.int64),
            frames=np.array(frames, np.int64),
            scores=scores,
            image_size=tuple(int(v) for v in cam.image_size),
            wrap=True,
            units="pixels",
            fps=1.0 / self.dt,
            source="simcrowd",
            sequence="nav",
        )
        return window


def with_truth(
    seen: Perceived, parts, ids, pos, vel, group, standing, robot_xy, max_range: float
) -> Perceived:
    """``seen`` with some parts replaced by the truth (the cost of each part of perception).

    Args:
        seen: the perceived people. parts: names from :data:`TRUTH_PARTS`:

            - ``missed``: everybody within ``max_range`` m of ``robot_xy`` whom no track
              reports is added at their true position and velocity (alone, unless
              ``grouping`` too; age 0);
            - ``false``: tracks of false positives are dropped;
            - ``position`` / ``velocity``: each track of a real person gets that person's
              true position / velocity (``velocity`` also their true standing);
            - ``grouping``: the true groups (false positives alone), confidence 1.
        ids, pos, vel, group, standing: the world's people now (``int[n]`` person ids, m,
            m/s, labels -1 alone, ``bool[n]``). robot_xy: m. max_range: m.
    """
    parts = set(parts)
    if not parts:
        return seen
    ids = np.asarray(ids, np.int64)
    row_of = {int(p): i for i, p in enumerate(ids.tolist())}
    d = {k: np.array(getattr(seen, k)) for k in seen.__dataclass_fields__}
    if "false" in parts:
        real = d["person"] >= 0
        d = {k: v[real] for k, v in d.items()}
    if "missed" in parts:
        near = np.hypot(*(pos - np.asarray(robot_xy)).T) <= max_range if len(ids) else []
        add = [i for i in np.flatnonzero(near) if int(ids[i]) not in set(d["person"].tolist())]
        add = np.asarray(add, np.int64)
        m = add.size
        if m:
            d["pos"] = np.concatenate([d["pos"], pos[add]])
            d["vel"] = np.concatenate([d["vel"], vel[add]])
            d["radius"] = np.concatenate([d["radius"], np.full(m, PERCEIVED_RADIUS)])
            d["group"] = np.concatenate([d["group"], np.full(m, -1, np.int64)])
            d["standing"] = np.concatenate([d["standing"], standing[add]])
            d["confidence"] = np.concatenate([d["confidence"], np.ones(m)])
            d["age"] = np.concatenate([d["age"], np.zeros(m)])
            d["person"] = np.concatenate([d["person"], ids[add]])
    rows = np.array([row_of.get(int(p), -1) for p in d["person"]], np.int64)
    real = rows >= 0
    if "position" in parts:
        d["pos"][real] = pos[rows[real]]
    if "velocity" in parts:
        d["vel"][real] = vel[rows[real]]
        d["standing"][real] = standing[rows[real]]
    if "grouping" in parts:
        g = np.full(len(rows), -1, np.int64)
        g[real] = group[rows[real]]
        # labels are per person group; a label seen on one row only is somebody alone here
        if g.size:
            lab, inv, cnt = np.unique(g, return_inverse=True, return_counts=True)
            g = np.where((g >= 0) & (cnt[inv] >= 2), g, -1)
        d["group"], d["confidence"] = g, np.ones(len(rows))
    return Perceived(**d)
