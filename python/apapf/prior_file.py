"""The prior path of ``apapf field --prior``: planned by RRT, or read from a CSV or
JSON file of ``x, y`` points (errors name the option, the file and the line)."""

from __future__ import annotations

import json
from pathlib import Path

import apapf


def read_prior_path(scn: apapf.Scenario, spec: str, seed: int):
    """The ``--prior`` path as an (M, 2) float64 array: planned by RRT for ``rrt``,
    else read from a CSV or JSON file of x, y points."""
    import numpy as np

    if spec == "rrt":
        result = apapf.plan(scn, planner="rrt", seed=seed, time=1.0)
        if len(result.poses) < 2:
            raise ValueError(f"--prior rrt: RRT found no path on {scn.name} (status {result.status})")
        return np.ascontiguousarray(result.poses[:, :2])
    path = Path(spec)
    try:
        text = path.read_text()
    except OSError as e:
        raise ValueError(f"--prior {spec}: cannot read the file: {e.strerror or e}") from None
    points = _json_points(spec, text) if path.suffix.lower() == ".json" else _csv_points(spec, text)
    if len(points) < 2:
        raise ValueError(f"--prior {spec}: a prior path needs at least 2 points, got {len(points)}")
    arr = np.array(points, dtype=np.float64)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"--prior {spec}: every coordinate must be finite")
    return arr


def _csv_points(spec: str, text: str) -> list[tuple[float, float]]:
    points = []
    for number, line in enumerate(text.splitlines(), start=1):
        cells = [c.strip() for c in line.split(",")]
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        try:
            x, y = (float(c) for c in cells)
        except ValueError:
            if number == 1 and not points:
                continue  # a header such as "x,y"
            raise ValueError(f"--prior {spec}: line {number}: expected two numbers x,y, got {line.strip()!r}") from None
        points.append((x, y))
    return points


def _json_points(spec: str, text: str) -> list[tuple[float, float]]:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as e:
        raise ValueError(f"--prior {spec}: not valid JSON: {e}") from None
    if isinstance(doc, dict):
        doc = doc.get("points", doc.get("prior"))
    if not isinstance(doc, list):
        raise ValueError(f'--prior {spec}: expected a list of [x, y] points (or {{"points": [...]}})')
    points = []
    for i, p in enumerate(doc):
        if isinstance(p, dict):
            p = [p.get("x"), p.get("y")]
        ok = (
            isinstance(p, list)
            and len(p) == 2
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in p)
        )
        if not ok:
            raise ValueError(f"--prior {spec}: point {i}: expected [x, y] numbers, got {p!r}")
        points.append((float(p[0]), float(p[1])))
    return points
