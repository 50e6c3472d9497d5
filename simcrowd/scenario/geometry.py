"""Where things may be in a scenario's world: points clear of obstacles, areas clear of
walls, inside the bounds. The parser (:mod:`.parse`) and the records' own check
(:meth:`.spec.Scenario.check`) ask the same questions; each answer is the problem in words,
or None.

All lengths are meters.
"""

from __future__ import annotations

from typing import Protocol


class Rect(Protocol):
    """An axis-aligned rectangle (:class:`.spec.Rect`)."""

    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def center(self) -> tuple[float, float]: ...

    def contains(self, x: float, y: float) -> bool: ...


__all__ = ["WorldShape", "segments_intersect", "point_in_polygon", "rect_crosses_segment"]

Point = tuple[float, float]


def segments_intersect(a: Point, b: Point, c: Point, d: Point) -> bool:
    """Whether segments ``a-b`` and ``c-d`` cross (touching does not count)."""

    def orient(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    o1, o2, o3, o4 = orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b)
    return (o1 * o2 < 0) and (o3 * o4 < 0)


def point_in_polygon(x: float, y: float, poly) -> bool:
    """Whether ``(x, y)`` lies inside the closed polygon ``poly`` ``((x, y), ...)``."""
    inside = False
    n = len(poly)
    for i in range(n):
        (x0, y0), (x1, y1) = poly[i], poly[(i + 1) % n]
        if (y0 > y) != (y1 > y) and x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
            inside = not inside
    return inside


def rect_crosses_segment(r: Rect, a: Point, b: Point) -> bool:
    """Whether the segment ``a-b`` has an end inside ``r`` or crosses one of its edges."""
    if r.contains(*a) or r.contains(*b):
        return True
    corners = [(r.x0, r.y0), (r.x1, r.y0), (r.x1, r.y1), (r.x0, r.y1)]
    return any(segments_intersect(a, b, corners[i], corners[(i + 1) % 4]) for i in range(4))


class WorldShape:
    """A world's bounds, walls (polylines) and obstacles (closed polygons)."""

    def __init__(self, bounds: Rect, walls, obstacles):
        self.bounds, self.obstacles = bounds, obstacles
        self.segments: list[tuple[Point, Point]] = []
        for line in walls:
            self.segments += list(zip(line[:-1], line[1:]))
        for poly in obstacles:
            self.segments += list(zip(poly, poly[1:] + poly[:1]))

    def inside(self, x: float, y: float, what: str) -> str | None:
        """``(x, y)`` outside the bounds, or None."""
        if not self.bounds.contains(x, y):
            return f"{what} ({x:g}, {y:g}) lies outside world.bounds"
        return None

    def free_point(self, x: float, y: float, what: str) -> str | None:
        """``(x, y)`` outside the bounds or inside an obstacle, or None."""
        problem = self.inside(x, y, what)
        if problem:
            return problem
        for k, poly in enumerate(self.obstacles):
            if point_in_polygon(x, y, poly):
                return f"{what} ({x:g}, {y:g}) lies inside world.obstacles[{k}]"
        return None

    def rect_inside(self, r: Rect, what: str) -> str | None:
        """``r`` not within the bounds, or None."""
        if not (self.bounds.contains(r.x0, r.y0) and self.bounds.contains(r.x1, r.y1)):
            return f"{what} lies outside world.bounds"
        return None

    def free_area(self, r: Rect, what: str) -> str | None:
        """``r`` not within the bounds, inside an obstacle or crossing a wall, or None."""
        problem = self.rect_inside(r, what)
        if problem:
            return problem
        for k, poly in enumerate(self.obstacles):
            if point_in_polygon(*r.center, poly):
                return f"{what} lies inside world.obstacles[{k}]"
        for a, b in self.segments:
            if rect_crosses_segment(r, a, b):
                return f"{what} crosses the wall segment ({a[0]:g}, {a[1]:g})-({b[0]:g}, {b[1]:g})"
        return None
