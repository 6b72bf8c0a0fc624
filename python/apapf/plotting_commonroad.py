"""Drawing of CommonRoad scenarios (:func:`apapf.commonroad.load`): the lanelets as
roads, moving traffic over time, the plan's footprints in the same time colours,
cropped to the planning problem. Built on :mod:`apapf.plotting`."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import matplotlib
import numpy as np
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.patches import Polygon

from .plotting import (
    draw_attempt,
    draw_obstacles,
    draw_plan,
    draw_task,
    draw_traffic,
    figure_size,
    plan_title,
    plt,
    save_figure,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from . import PlanResult, Scenario

OFFROAD_COLOR = "#e3e8dc"
ROAD_COLOR = "#a7abb0"


def planning_area(scenario: Scenario, result: PlanResult | None = None, *, margin: float = 15.0) -> tuple[float, ...]:
    """``(x0, y0, x1, y1)``: the box around the start, the goal region and the plan,
    grown by ``margin`` metres and kept inside the scenario's bounds."""
    sx, sy, _ = scenario.start
    g = scenario.goal
    xs = [sx, g["x"] - g["tolerance"], g["x"] + g["tolerance"]]
    ys = [sy, g["y"] - g["tolerance"], g["y"] + g["tolerance"]]
    if result is not None and len(result.poses):
        xs += [float(result.poses[:, 0].min()), float(result.poses[:, 0].max())]
        ys += [float(result.poses[:, 1].min()), float(result.poses[:, 1].max())]
    b = scenario.bounds
    return (
        max(b[0], min(xs) - margin),
        max(b[1], min(ys) - margin),
        min(b[2], max(xs) + margin),
        min(b[3], max(ys) + margin),
    )


def draw_lanelets(ax: Axes, lanelets: Sequence[dict[str, Any]]) -> None:
    """Lanelets as road: asphalt between the left and right borders, borders as white lines."""
    patches, borders = [], []
    for ln in lanelets:
        left, right = np.asarray(ln["left"], dtype=float), np.asarray(ln["right"], dtype=float)
        patches.append(Polygon(np.vstack([left, right[::-1]]), closed=True))
        borders += [left, right]
    ax.add_collection(PatchCollection(patches, facecolor=ROAD_COLOR, edgecolor=ROAD_COLOR, linewidth=0.5, zorder=0.5))
    ax.add_collection(LineCollection(borders, colors="white", linewidths=0.8, zorder=0.6))


def commonroad_figure(
    scenario: Scenario,
    result: PlanResult,
    info: dict[str, Any],
    *,
    margin: float = 15.0,
    snapshots: int = 8,
) -> Figure:
    """A plan on a CommonRoad scenario (from :func:`apapf.commonroad.load`), cropped to
    the planning problem's area plus ``margin`` metres: lanelets drawn as roads on the
    off-road ground, static obstacles, moving traffic at ``snapshots`` times over the
    plan's duration coloured by time and fading as time goes on, and the ego
    footprints in the same time colours, so meeting points are visible."""
    x0, y0, x1, y1 = planning_area(scenario, result, margin=margin)
    fig, ax = plt.subplots(figsize=figure_size(x1 - x0, y1 - y0, legend=False), layout="constrained")
    ax.set_facecolor(OFFROAD_COLOR)
    draw_lanelets(ax, info.get("lanelets", []))
    ids = info.get("ids", {})
    draw_obstacles(ax, [o for o in scenario.obstacles if ids.get(o["id"]) != "road"])
    t0 = info.get("initial_time_step", 0) * info.get("dt", 0.1)
    norm = draw_traffic(ax, scenario, result, snapshots=snapshots, time_offset=t0)
    if norm is None:
        draw_plan(ax, scenario, result.poses)
    draw_attempt(ax, scenario, result, poses=False)
    draw_task(ax, scenario)
    if norm is not None:
        fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap="viridis"), ax=ax, shrink=0.6, label="time (s)")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(plan_title(scenario, result), fontsize=10)
    fig.legend(*ax.get_legend_handles_labels(), loc="outside lower center", ncol=4, fontsize=8)
    return fig


def save_commonroad_png(
    scenario: Scenario, result: PlanResult, info: dict[str, Any], path: str | os.PathLike[str]
) -> None:
    save_figure(commonroad_figure(scenario, result, info), path)
