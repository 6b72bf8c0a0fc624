"""Shared helpers: run the CLI as a user would, build shapely geometry independently
of the core (for collision checks), read PNG headers."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def run_cli(*args: str, cwd: Path | None = None, timeout: float = 120) -> subprocess.CompletedProcess:
    """Runs ``python -m apapf ARGS`` (the same entry point as the console script)."""
    return subprocess.run(
        [sys.executable, "-m", "apapf", *args], capture_output=True, text=True, cwd=cwd, timeout=timeout,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )


def is_png(path: Path) -> bool:
    data = path.read_bytes()
    return len(data) > 100 and data[:8] == b"\x89PNG\r\n\x1a\n" and b"IEND" in data[-16:]


def obstacle_geometry(shape: dict):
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
    raise AssertionError(f"unknown shape {kind}")


def footprint_polygon(vehicle: dict, x: float, y: float, theta: float):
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
    world = box(x0, y0, x1, y1)
    bad = []
    for i, (x, y, th) in enumerate(poses[:, :3]):
        fp = footprint_polygon(scenario.vehicle, x, y, th)
        # A hair of slack so touching at round-off distance is not called a collision.
        if not world.buffer(1e-9).contains(fp):
            bad.append(i)
            continue
        hits = tree.query(fp, predicate="intersects")
        if any(obstacles[j].intersection(fp).area > 1e-9 for j in hits):
            bad.append(i)
    return bad


@pytest.fixture(scope="session")
def trap():
    import apapf

    return apapf.load_scenario("trap")


@pytest.fixture(scope="session")
def open_scenario():
    import apapf

    return apapf.load_scenario("open")
