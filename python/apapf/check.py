"""An independent collision check of plans: shapely geometry built from the
scenario's obstacle and vehicle dicts alone, never from the core's collision code.

Used by the tests (a plan reported valid must pass it) and by ``apapf bench peers``
(every output of every planner, ours and OMPL's, is checked). Needs shapely (the
``test`` extra).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["collisions", "densify", "footprint_polygon", "obstacle_geometry"]


def obstacle_geometry(shape: dict[str, Any]):
    """shapely geometry of one obstacle dict, built from the dict alone."""
    from shapely.affinity import rotate
    from shapely.geometry import Point, Polygon, box
    from shapely.ops import unary_union

    kind = shape["type"]
    if kind == "circle":
        return Point(*shape["center"]).buffer(shape["radius"], quad_segs=64)
    if kind == "rectangle":
        (cx, cy), (w, h) = shape["center"], shape["size"]
        r = box(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
        return rotate(r, shape.get("angle", 0.0), origin=(cx, cy), use_radians=True)
    if kind == "polygon":
        return Polygon(shape["points"])
    if kind == "compound":
        return unary_union([obstacle_geometry(p) for p in shape["parts"]])
    raise ValueError(f"obstacle: unknown shape type {kind!r}")


def footprint_polygon(vehicle: dict[str, Any], x: float, y: float, theta: float):
    """The vehicle's footprint rectangle for a rear-axle pose, from the vehicle dict alone."""
    from shapely.geometry import Polygon

    rear, length, width = vehicle["rear_overhang"], vehicle["length"], vehicle["width"]
    c, s = math.cos(theta), math.sin(theta)
    local = [(-rear, -width / 2), (length - rear, -width / 2), (length - rear, width / 2), (-rear, width / 2)]
    return Polygon([(x + c * u - s * v, y + s * u + c * v) for u, v in local])


def collisions(scenario, poses) -> list[int]:
    """Indices of poses whose footprint overlaps an obstacle or leaves the bounds
    (independent of the core: shapely only)."""
    from shapely.geometry import box
    from shapely.strtree import STRtree

    obstacles = [obstacle_geometry(o) for o in scenario.obstacles]
    tree = STRtree(obstacles)
    x0, y0, x1, y1 = scenario.bounds
    world = box(x0, y0, x1, y1).buffer(1e-9)
    bad = []
    for i, (x, y, th) in enumerate(np.asarray(poses)[:, :3]):
        fp = footprint_polygon(scenario.vehicle, x, y, th)
        # A hair of slack so touching at round-off distance is not called a collision.
        if not world.contains(fp):
            bad.append(i)
            continue
        hits = tree.query(fp, predicate="intersects")
        if any(obstacles[j].intersection(fp).area > 1e-9 for j in hits):
            bad.append(i)
    return bad


def densify(poses, spacing: float = 0.25) -> np.ndarray:
    """``(M, 3)`` poses with at most ``spacing`` metres between neighbours: positions
    interpolated along each chord, headings along the shorter turn. Independent of the
    core's arc resampling, so the shapely check also sees between sparse vertices
    (e.g. RRT polylines)."""
    p = np.asarray(poses, dtype=np.float64)[:, :3]
    if len(p) < 2:
        return p.copy()
    out = [p[:1]]
    for a, b in zip(p[:-1], p[1:]):
        n = max(1, math.ceil(math.hypot(b[0] - a[0], b[1] - a[1]) / spacing))
        t = np.arange(1, n + 1)[:, None] / n
        dth = (b[2] - a[2] + math.pi) % (2 * math.pi) - math.pi
        out.append(
            np.column_stack([a[0] + t[:, 0] * (b[0] - a[0]), a[1] + t[:, 0] * (b[1] - a[1]), a[2] + t[:, 0] * dth])
        )
    return np.vstack(out)
