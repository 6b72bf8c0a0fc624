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
    PLAN_COLOR,
    draw_attempt,
    draw_obstacles,
    draw_plan,
    draw_task,
    figure_size,
    footprint_corners,
    plan_title,
    plt,
    save_figure,
    shape_patches,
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
    poses = result.poses
    t_end = t0 + (float(poses[-1, 3]) if len(poses) and poses.shape[1] > 3 else 0.0)
    t_end = max(t_end, t0 + info.get("dt", 0.1))
    cmap = plt.get_cmap("viridis")
    norm = matplotlib.colors.Normalize(t0, t_end)
    times = np.linspace(t0, t_end, snapshots)
    for k, d in enumerate(info.get("dynamic", [])):
        states = d["states"]
        state_times = np.array([st["time"] for st in states])
        for j, t in enumerate(times):
            i = int(np.argmin(np.abs(state_times - t)))
            if abs(state_times[i] - t) > info.get("dt", 0.1):
                continue  # not on the road at that time
            fade = 0.85 - 0.65 * j / max(len(times) - 1, 1)
            patches = shape_patches(states[i]["shape"])
            label = "traffic (colour: time)" if k == 0 and j == 0 else None
            ax.add_collection(
                PatchCollection(patches, facecolor=cmap(norm(t)), edgecolor="black", lw=0.4, alpha=fade, zorder=3)
            )
            if label:
                ax.plot([], [], "s", color=cmap(0.0), label=label)
    if len(poses) and poses.shape[1] > 3:
        v = scenario.vehicle
        ax.plot(poses[:, 0], poses[:, 1], "-", color=PLAN_COLOR, lw=1.2, zorder=4)
        for t in times:
            i = int(np.argmin(np.abs(t0 + poses[:, 3] - t)))
            ax.add_patch(
                Polygon(
                    footprint_corners(v, *poses[i, :3]), closed=True, fill=False, lw=1.3, ec=cmap(norm(t)), zorder=5
                )
            )
        ax.plot([], [], "-", color=PLAN_COLOR, label="plan (footprints: colour = time)")
    else:
        draw_plan(ax, scenario, poses)
    draw_attempt(ax, scenario, result, poses=False)
    draw_task(ax, scenario)
    fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, shrink=0.6, label="time (s)")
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
