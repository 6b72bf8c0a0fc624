"""All of apapf's drawing: scenarios, plans with vehicle footprints, force fields.

Algorithms never draw; they return data, and these functions turn it into
matplotlib figures (Agg backend, so they work without a display). Every
``save_*`` helper writes its file whole or not at all.
"""

from __future__ import annotations

import math
import os
import re
import textwrap
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection, PatchCollection  # noqa: E402
from matplotlib.patches import Circle, Polygon  # noqa: E402

from ._atomic import atomic_path  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from . import PlanResult, Scenario

OBSTACLE_COLOR = "#6b6b6b"
PLAN_COLOR = "#1f77b4"
FOOTPRINT_COLOR = "#ff7f0e"
START_COLOR = "#2ca02c"
GOAL_COLOR = "#d62728"
TREE_COLOR = "#9a9a9a"
PRIOR_COLOR = "#8c564b"

#: Why a run stopped short of the goal, in words (statuses of :attr:`apapf.PlanResult.status`).
STATUS_REASONS: dict[str, str] = {
    "local_minimum": "the forces cancel here: no progress toward the goal",
    "collision": "the rollout touched an obstacle here",
    "step_limit": "the rollout used up its steps before the goal",
    "timeout": "no valid plan within the time budget",
    "no_prior_path": "no prior path (for the directive force) was found in the budget",
    "not_drivable": "the plan turns tighter than the vehicle can",
    "unreachable": "the goal cannot be reached by this vehicle",
    "blocked_start": "the vehicle cannot drive forward out of its start",
    "interrupted": "stopped by the user; the best plan so far",
    "invalid_start": "the start pose collides (also with a moving obstacle at t = 0) or leaves the bounds",
    "invalid_goal": "the goal region lies in an obstacle or outside the bounds",
}


def arrow_style(step: float, length: float = 0.85, width: float = 0.0035) -> dict:
    """Quiver settings of the field figures: unit arrows ``length`` of the grid step long."""
    return dict(
        angles="xy",
        scale_units="xy",
        scale=1.0 / (length * step),
        pivot="mid",
        width=width,
        headwidth=3.5,
        headlength=4.0,
        headaxislength=3.5,
    )


def shape_patches(shape: dict[str, Any]) -> list[Any]:
    """Matplotlib patches (unstyled) for one obstacle dict (``type`` circle, rectangle,
    polygon or compound, as in :attr:`apapf.Scenario.obstacles`)."""
    kind = shape["type"]
    if kind == "circle":
        return [Circle(tuple(shape["center"]), shape["radius"])]
    if kind == "rectangle":
        return [Polygon(rectangle_corners(shape["center"], shape["size"], shape.get("angle", 0.0)), closed=True)]
    if kind == "polygon":
        return [Polygon(np.asarray(shape["points"], dtype=float), closed=True)]
    if kind == "compound":
        return [p for part in shape["parts"] for p in shape_patches(part)]
    raise ValueError(f"obstacle: unknown shape type {kind!r}")


def rectangle_corners(center: Sequence[float], size: Sequence[float], angle: float) -> np.ndarray:
    """The 4 corners (counter-clockwise) of a ``size = [width, height]`` rectangle
    around ``center`` rotated by ``angle`` radians."""
    hx, hy = 0.5 * size[0], 0.5 * size[1]
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[c, -s], [s, c]])
    return local @ rot.T + np.asarray(center, dtype=float)


def footprint_corners(vehicle: dict[str, Any], x: float, y: float, theta: float) -> np.ndarray:
    """Corners of the vehicle's footprint rectangle for the rear-axle pose ``(x, y, theta)``."""
    rear = vehicle["rear_overhang"]
    length, width = vehicle["length"], vehicle["width"]
    offset = 0.5 * length - rear  # rear axle -> rectangle centre, along the heading
    centre = (x + offset * math.cos(theta), y + offset * math.sin(theta))
    return rectangle_corners(centre, (length, width), theta)


def footprint_indices(poses: np.ndarray, spacing: float) -> list[int]:
    """Indices of poses about ``spacing`` metres apart along the path (first and last included)."""
    if len(poses) == 0:
        return []
    steps = np.hypot(np.diff(poses[:, 0]), np.diff(poses[:, 1]))
    arc = np.concatenate([[0.0], np.cumsum(steps)])
    picked = [0]
    next_at = spacing
    for i, s in enumerate(arc):
        if s >= next_at:
            picked.append(i)
            next_at = s + spacing
    if picked[-1] != len(poses) - 1:
        picked.append(len(poses) - 1)
    return picked


def draw_scenario(ax: Axes, scenario: Scenario, *, show_task: bool = True) -> None:
    """Bounds, obstacles and (optionally) the start pose and goal tolerance circle."""
    x0, y0, x1, y1 = scenario.bounds
    ax.add_patch(Polygon([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], closed=True, fill=False, edgecolor="black", lw=1.0))
    draw_obstacles(ax, scenario.obstacles)
    if show_task:
        draw_task(ax, scenario)
    pad = 0.02 * max(x1 - x0, y1 - y0)
    ax.set_xlim(x0 - pad, x1 + pad)
    ax.set_ylim(y0 - pad, y1 + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def draw_obstacles(ax: Axes, obstacles: Iterable[dict[str, Any]], *, color: str = OBSTACLE_COLOR) -> None:
    """Obstacles, opaque. The parts of a compound are outlined in their own colour, so
    the cuts between convex parts (a decomposition, not geometry) leave no seams."""
    patches = [p for o in obstacles for p in shape_patches(o)]
    if patches:
        ax.add_collection(PatchCollection(patches, facecolor=color, edgecolor=color, linewidth=0.6))


def draw_task(ax: Axes, scenario: Scenario) -> None:
    """Start footprint with a heading arrow; goal point with its tolerance circle."""
    sx, sy, st = scenario.start
    v = scenario.vehicle
    ax.add_patch(
        Polygon(footprint_corners(v, sx, sy, st), closed=True, facecolor=START_COLOR, alpha=0.6, edgecolor=START_COLOR)
    )
    arrow = max(v["length"], 1e-3)
    ax.annotate(
        "",
        xy=(sx + arrow * math.cos(st), sy + arrow * math.sin(st)),
        xytext=(sx, sy),
        arrowprops={"arrowstyle": "->", "color": START_COLOR, "lw": 1.5},
    )
    ax.plot([sx], [sy], "o", color=START_COLOR, ms=4, label="start")
    g = scenario.goal
    ax.add_patch(Circle((g["x"], g["y"]), g["tolerance"], fill=False, edgecolor=GOAL_COLOR, lw=1.5, ls="--"))
    ax.plot([g["x"]], [g["y"]], "*", color=GOAL_COLOR, ms=10, label="goal")


def draw_plan(
    ax: Axes,
    scenario: Scenario,
    poses: np.ndarray,
    *,
    footprint_spacing: float | None = None,
    color: str = PLAN_COLOR,
    label: str | None = "plan",
) -> None:
    """The plan's rear-axle path with the vehicle footprint every ``footprint_spacing``
    metres (default: 1.5 vehicle lengths, at most ~60 footprints)."""
    if len(poses) == 0:
        return
    v = scenario.vehicle
    ax.plot(poses[:, 0], poses[:, 1], "-", color=color, lw=1.5, label=label)
    length = float(np.sum(np.hypot(np.diff(poses[:, 0]), np.diff(poses[:, 1]))))
    spacing = footprint_spacing or max(1.5 * v["length"], length / 60.0, 1e-6)
    prints = [Polygon(footprint_corners(v, *poses[i, :3]), closed=True) for i in footprint_indices(poses, spacing)]
    ax.add_collection(PatchCollection(prints, facecolor="none", edgecolor=FOOTPRINT_COLOR, lw=0.8))


def figure_size(width: float, height: float, *, legend: bool = True) -> tuple[float, float]:
    """Inches for a map of ``width x height`` metres: 7.5 in of map width (plus the
    legend column), the height to scale within 3.5..9 in."""
    aspect = height / max(width, 1e-9)
    return (7.5 + (2.0 if legend else 0.0), float(np.clip(7.5 * aspect + 1.4, 3.5, 9.0)))


def _name_in_metres(name: str) -> str:
    """The scenario name without a trailing ``(col,row)->(col,row)`` of grid cells
    (MovingAI task names): the title gives the start and goal in metres instead."""
    return re.sub(r"\s*\(\d+,\s*\d+\)\s*->\s*\(\d+,\s*\d+\)\s*$", "", name)


def status_text(result: PlanResult) -> str:
    """``reached`` or why not, with where in metres (``local minimum at (55.5, 30.0) m``)."""
    words = result.status.replace("_", " ")
    if result.status_location is not None:
        x, y = result.status_location
        words += f" at ({x:.1f}, {y:.1f}) m"
    return words


def plan_title(scenario: Scenario, result: PlanResult) -> str:
    """Two lines: scenario, planner, seed, status and length; start and goal in metres."""
    length = result.metrics.get("length")
    extra = f", length {length:.1f} m" if isinstance(length, (int, float)) and len(result.poses) else ""
    sx, sy, _ = scenario.start
    g = scenario.goal
    return (
        f"{_name_in_metres(scenario.name)}: {result.planner}, seed {result.seed}: {status_text(result)}{extra}\n"
        f"start ({sx:.1f}, {sy:.1f}) m, goal ({g['x']:.1f}, {g['y']:.1f}) m within {g['tolerance']:.1f} m"
    )


def draw_priors(ax: Axes, priors: Sequence[np.ndarray], *, label: str | None = "prior paths tried") -> None:
    """Prior paths (polylines, e.g. APA-APF's bank) as thin dashed lines."""
    for k, p in enumerate(priors):
        p = np.asarray(p, dtype=float)
        ax.plot(
            p[:, 0], p[:, 1], "--", color=PRIOR_COLOR, lw=0.9, alpha=0.75, zorder=2, label=label if k == 0 else None
        )


def emptiest_corner(bounds: Sequence[float], marks: Sequence[Sequence[float]]) -> tuple[float, float, str, str]:
    """The corner of the axes (as axes fractions and text alignment) farthest from the
    ``marks`` (start, goal, where a run stopped), so a box of text there hides none of
    them; the lower left when all are equally far."""
    x0, y0, x1, y1 = bounds
    w, h = max(x1 - x0, 1e-9), max(y1 - y0, 1e-9)
    fractions = [((mx - x0) / w, (my - y0) / h) for mx, my in marks]
    corners = [
        (0.01, 0.01, "left", "bottom"),
        (0.99, 0.01, "right", "bottom"),
        (0.01, 0.99, "left", "top"),
        (0.99, 0.99, "right", "top"),
    ]
    if not fractions:
        return corners[0]
    return max(corners, key=lambda c: min((c[0] - fx) ** 2 + (c[1] - fy) ** 2 for fx, fy in fractions))


def draw_attempt(ax: Axes, scenario: Scenario, result: PlanResult, *, poses: bool = True) -> None:
    """The plan (unless ``poses`` is False: drawn by the caller); for a run that did not
    reach its goal also what it tried (the search tree, the prior paths of the bank),
    where it stopped and why."""
    failed = result.status != "reached"
    if getattr(result, "tree", None) is not None:
        draw_tree(ax, result.tree)
    priors = getattr(result, "priors", None)
    if failed and priors:
        # The bank is seeded with the straight start -> goal segment (naive APF).
        label = f"prior paths tried ({len(priors)}" + (", the straight seed only)" if len(priors) == 1 else ")")
        draw_priors(ax, priors, label=label)
    if poses:
        draw_plan(ax, scenario, result.poses, label="best attempt" if failed else "plan")
    if result.status_location is not None:
        ax.plot(*result.status_location, "x", color="black", ms=12, mew=2, zorder=6, label=status_text(result))
    # The planner's own account (e.g. no speed profile among the traffic) is more exact
    # than the status's generic reason.
    reason = getattr(result, "status_detail", None) or STATUS_REASONS.get(result.status)
    if failed and reason:
        marks = [scenario.start[:2], (scenario.goal["x"], scenario.goal["y"])]
        if result.status_location is not None:
            marks.append(tuple(result.status_location))
        x, y, ha, va = emptiest_corner(scenario.bounds, marks)
        ax.text(
            x,
            y,
            # Wrapped, so a long account (component sizes, generator) stays inside the axes.
            textwrap.fill(f"{result.status.replace('_', ' ')}: {reason}", width=70),
            transform=ax.transAxes,
            fontsize=8,
            va=va,
            ha=ha,
            bbox={"boxstyle": "round", "facecolor": "white", "alpha": 0.85, "edgecolor": "#999999"},
            zorder=7,
        )


def plan_duration(result: PlanResult) -> float:
    """Seconds from the plan's first pose to its last (its time column; 0 without one)."""
    poses = result.poses
    return float(poses[-1, 3] - poses[0, 3]) if len(poses) and poses.shape[1] > 3 else 0.0


def draw_traffic(
    ax: Axes, scenario: Scenario, result: PlanResult, *, snapshots: int = 8, time_offset: float = 0.0
) -> matplotlib.colors.Normalize | None:
    """The moving obstacles at ``snapshots`` times over the plan's duration, coloured
    by time and fading as time goes on, and the plan with its footprints at the same
    times in the same colours, so where the car meets each one is visible. Times are
    shown plus ``time_offset`` (e.g. CommonRoad's initial time). Returns the colour
    scale, or None (nothing drawn) without moving obstacles or a timed plan."""
    duration = plan_duration(result)
    if scenario.moving_count == 0 or duration <= 0.0:
        return None
    poses = result.poses
    cmap = plt.get_cmap("viridis")
    norm = matplotlib.colors.Normalize(time_offset, time_offset + duration)
    times = np.linspace(0.0, duration, max(snapshots, 2))
    labelled = False
    for j, t in enumerate(times):
        fade = 0.85 - 0.65 * j / (len(times) - 1)
        patches = [p for o in scenario.moving_at(float(t)) for p in shape_patches(o)]
        if not patches:
            continue  # none on the road at that time
        colour = cmap(norm(time_offset + t))
        ax.add_collection(PatchCollection(patches, facecolor=colour, edgecolor="black", lw=0.4, alpha=fade, zorder=3))
        if not labelled:
            ax.plot([], [], "s", color=colour, label="traffic (colour: time)")
            labelled = True
    v = scenario.vehicle
    ax.plot(poses[:, 0], poses[:, 1], "-", color=PLAN_COLOR, lw=1.2, zorder=4)
    for t in times:
        i = int(np.argmin(np.abs(poses[:, 3] - poses[0, 3] - t)))
        corners = footprint_corners(v, *poses[i, :3])
        ax.add_patch(Polygon(corners, closed=True, fill=False, lw=1.3, ec=cmap(norm(time_offset + t)), zorder=5))
    ax.plot([], [], "-", color=PLAN_COLOR, label="plan (footprints: colour = time)")
    return norm


def plan_figure(scenario: Scenario, result: PlanResult) -> Figure:
    """Scenario, plan with footprints, start and goal; status, length, start and goal
    in metres in the title; a failed run also shows what it tried (:func:`draw_attempt`).
    Among moving obstacles the plan is drawn with them over time (:func:`draw_traffic`)."""
    x0, y0, x1, y1 = scenario.bounds
    fig, ax = plt.subplots(figsize=figure_size(x1 - x0, y1 - y0))
    draw_scenario(ax, scenario)
    norm = draw_traffic(ax, scenario, result) if result.status == "reached" else None
    if norm is None and scenario.moving_count:
        # No timed plan to meet them along: the traffic where it starts.
        patches = [p for o in scenario.moving_at(0.0) for p in shape_patches(o)]
        if patches:
            colour = plt.get_cmap("viridis")(0.0)
            ax.add_collection(PatchCollection(patches, facecolor=colour, edgecolor="black", lw=0.4, zorder=3))
            ax.plot([], [], "s", color=colour, label="traffic at t = 0")
    draw_attempt(ax, scenario, result, poses=norm is None)
    if norm is not None:
        scale = matplotlib.cm.ScalarMappable(norm=norm, cmap="viridis")
        fig.colorbar(scale, ax=ax, location="bottom", shrink=0.5, aspect=40, pad=0.3, label="time (s)")
    ax.set_title(plan_title(scenario, result), fontsize=10)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, borderaxespad=0.0)
    fig.tight_layout()
    return fig


def field_figure(scenario: Scenario, samples: dict[str, np.ndarray], *, streamlines: bool = False) -> Figure:
    """The attractive and repulsive force fields side by side, like the paper's
    Fig. 8(a) and 8(b) (plus the directive field, Fig. 8(e), when it is non-zero).

    Arrows show direction only; colour shows the magnitude on a log scale, since
    the repulsive force spans many orders of magnitude (1/d^3)."""
    panels = [("attractive", "attractive force (Fig. 8a)"), ("repulsive", "repulsive force (Fig. 8b)")]
    if np.any(samples["directive"] != 0.0):
        panels.append(("directive", "directive force (Fig. 8e)"))
    fig, axes = plt.subplots(1, len(panels), figsize=(6.5 * len(panels), 6.5))
    xs, ys, free = samples["xs"], samples["ys"], samples["free"]
    X, Y = np.meshgrid(xs, ys)
    for ax, (key, title) in zip(np.atleast_1d(axes), panels):
        draw_scenario(ax, scenario, show_task=False)
        draw_task(ax, scenario)
        F = samples[key]
        U, V = F[..., 0], F[..., 1]
        mag = np.hypot(U, V)
        shown = free & (mag > 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            Un = np.where(shown, U / mag, 0.0)
            Vn = np.where(shown, V / mag, 0.0)
            logmag = np.where(shown, np.log10(np.where(mag > 0, mag, 1.0)), np.nan)
        if streamlines and np.count_nonzero(shown) > 4:
            ax.streamplot(
                xs,
                ys,
                np.where(shown, Un, np.nan),
                np.where(shown, Vn, np.nan),
                color="#4c72b0",
                density=1.2,
                linewidth=0.6,
                arrowsize=0.7,
            )
        step = min(xs[1] - xs[0], ys[1] - ys[0])
        q = ax.quiver(
            X[shown],
            Y[shown],
            Un[shown],
            Vn[shown],
            logmag[shown],
            cmap="viridis",
            **arrow_style(step),
        )
        if np.any(shown):
            fig.colorbar(q, ax=ax, shrink=0.7, label="log10 |F|")
        ax.set_title(title)
    fig.suptitle(f"{scenario.name}: force fields")
    fig.tight_layout()
    return fig


def save_figure(fig: Figure, path: str | os.PathLike[str], *, dpi: int = 120) -> None:
    """Saves ``fig`` as PNG to ``path`` whole or not at all, then closes it."""
    try:
        with atomic_path(path) as tmp:
            # Tight bounds: legends placed beside the axes stay inside the picture.
            fig.savefig(tmp, format="png", dpi=dpi, bbox_inches="tight", pad_inches=0.15)
    finally:
        plt.close(fig)


def save_plan_png(scenario: Scenario, result: PlanResult, path: str | os.PathLike[str]) -> None:
    save_figure(plan_figure(scenario, result), path)


def save_field_png(scenario: Scenario, samples: dict[str, np.ndarray], path: str | os.PathLike[str]) -> None:
    save_figure(field_figure(scenario, samples), path)


def overlay_plans(scenario: Scenario, plans: Iterable[tuple[str, np.ndarray]]) -> Figure:
    """Several plans over one scenario (e.g. naive APF vs APA-APF), one colour each."""
    fig, ax = plt.subplots(figsize=(9.5, 8))
    draw_scenario(ax, scenario)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (label, poses) in enumerate(plans):
        draw_plan(ax, scenario, poses, color=colors[k % len(colors)], label=label)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, borderaxespad=0.0)
    fig.tight_layout()
    return fig


def _draw_result_panel(ax: Axes, scenario: Scenario, title: str, result: PlanResult) -> None:
    draw_scenario(ax, scenario)
    draw_plan(ax, scenario, result.poses, label=result.planner)
    if result.status_location is not None:
        ax.plot(*result.status_location, "x", color="black", ms=12, mew=2, label=status_text(result))
    length = result.metrics.get("length")
    extra = f", {length:.1f} m" if isinstance(length, (int, float)) else ""
    ax.set_title(f"{title}\n{status_text(result)}{extra}", fontsize=10)


def overview_figure(scenario: Scenario, panels: Sequence[tuple[str, PlanResult]]) -> Figure:
    """One panel per plan, side by side over the same scenario (e.g. naive APF, the
    RRT prior path and APA-APF), each titled with its status and length."""
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 5.8), squeeze=False)
    for ax, (title, result) in zip(axes[0], panels):
        _draw_result_panel(ax, scenario, title, result)
        ax.legend(loc="lower right", fontsize=7)
    fig.suptitle(scenario.name)
    fig.tight_layout()
    return fig


def convergence_figure(
    history: np.ndarray, columns: Sequence[str], *, title: str = "APA-APF: best cost over time"
) -> Figure:
    """The anytime curve (paper Fig. 11): best plan cost against solve time, as a step
    plot of the finite records; the first valid plan is marked."""
    col = {name: i for i, name in enumerate(columns)}
    t = history[:, col["time_s"]] if len(history) else np.empty(0)
    cost = history[:, col["best_cost"]] if len(history) else np.empty(0)
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    finite = np.isfinite(cost)
    if np.any(finite):
        ax.step(t[finite], cost[finite], where="post", color=PLAN_COLOR, lw=1.5, label="best cost")
        ax.plot(t[finite], cost[finite], ".", color=PLAN_COLOR, ms=3)
        first = int(np.argmax(finite))
        ax.axvline(t[first], color=START_COLOR, ls="--", lw=1.0, label=f"first valid plan ({t[first]:.3f} s)")
    else:
        ax.text(0.5, 0.5, "no valid plan in the budget", transform=ax.transAxes, ha="center", va="center")
    ax.set_xlabel("solve time (s)")
    ax.set_ylabel("best cost (lower is better)")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


# --- RRT trees and the elliptic limit (paper Fig. 6, 7) ---


def draw_tree(
    ax: Axes, edges: np.ndarray, *, color: str = TREE_COLOR, lw: float = 0.4, label: str | None = "search tree"
) -> None:
    """A search tree as thin lines under everything else; ``edges`` is ``(E, 2, 2)``
    (``[parent, child]`` points, as :attr:`apapf.PlanResult.tree`)."""
    edges = np.asarray(edges, dtype=float).reshape(-1, 2, 2)
    if len(edges) == 0:
        return
    ax.add_collection(LineCollection(edges, colors=color, linewidths=lw, zorder=1.5, label=label))


def draw_ellipse(
    ax: Axes,
    f1: Sequence[float],
    f2: Sequence[float],
    major_axis: float,
    *,
    color: str = GOAL_COLOR,
    label: str | None = None,
) -> None:
    """The ellipse ``|p - f1| + |p - f2| <= major_axis`` (the sampling limit E_k, paper Fig. 3)."""
    from matplotlib.patches import Ellipse

    f1, f2 = np.asarray(f1, dtype=float), np.asarray(f2, dtype=float)
    a = 0.5 * major_axis
    c = 0.5 * float(np.hypot(*(f2 - f1)))
    b = math.sqrt(max(a * a - c * c, 0.0))
    angle = math.degrees(math.atan2(f2[1] - f1[1], f2[0] - f1[0]))
    ax.add_patch(
        Ellipse(
            tuple(0.5 * (f1 + f2)),
            2 * a,
            2 * b,
            angle=angle,
            fill=False,
            edgecolor=color,
            lw=1.3,
            ls="--",
            zorder=3,
            label=label,
        )
    )


def elliptic_trees_figure(scenario: Scenario, panels: Sequence[dict[str, Any]]) -> Figure:
    """Trees of several elliptic-limit iterations side by side (paper Fig. 6): each
    panel dict has ``iteration`` (1-based), ``tree`` ((E, 2, 2)), ``path`` ((M, 2) or None),
    ``nodes``, ``major_axis`` (the ellipse it sampled in, None for the whole map),
    ``path_length`` and optionally ``coverage`` (share of the map inside the ellipse)."""
    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 5.6), squeeze=False)
    sx, sy, _ = scenario.start
    goal = (scenario.goal["x"], scenario.goal["y"])
    for ax, panel in zip(axes[0], panels):
        draw_scenario(ax, scenario, show_task=False)
        draw_tree(ax, panel["tree"], lw=0.5, color="#5a7fa8")
        if panel.get("major_axis") is not None:
            draw_ellipse(ax, (sx, sy), goal, panel["major_axis"], label="sampling ellipse")
        if panel.get("path") is not None:
            p = np.asarray(panel["path"])
            ax.plot(p[:, 0], p[:, 1], "-", color=FOOTPRINT_COLOR, lw=2.0, zorder=4, label="path (simplified)")
        ax.plot([sx], [sy], "o", color=START_COLOR, ms=6, zorder=5)
        ax.plot([goal[0]], [goal[1]], "*", color=GOAL_COLOR, ms=12, zorder=5)
        length = panel.get("path_length")
        extra = f", path {length:.0f} m" if isinstance(length, (int, float)) else ", no path"
        region = "whole map" if panel.get("major_axis") is None else f"ellipse {panel['major_axis']:.0f} m"
        if panel.get("coverage") is not None:
            region += f" ({100 * panel['coverage']:.0f} % of the map)"
        ax.set_title(
            f"iteration {panel['iteration']}: {panel['nodes']} nodes{extra}\nsampled in: {region}", fontsize=10
        )
        ax.legend(loc="lower right", fontsize=7)
    fig.suptitle(f"{scenario.name}: RRT with elliptic sampling limits (Fig. 6)")
    fig.tight_layout()
    return fig


def nodes_per_iteration_figure(curves: Sequence[tuple[str, np.ndarray]], *, title: str) -> Figure:
    """Mean tree nodes per iteration with a mean +- std band and the quartiles (paper
    Fig. 7). Each curve is ``(label, nodes)`` with ``nodes`` of shape (runs, iterations)."""
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (label, nodes) in enumerate(curves):
        nodes = np.asarray(nodes, dtype=float)
        it = np.arange(1, nodes.shape[1] + 1)
        mean, std = nodes.mean(axis=0), nodes.std(axis=0)
        q1, q3 = np.percentile(nodes, [25, 75], axis=0)
        color = colors[k % len(colors)]
        # Later curves dashed and beneath, so identical curves stay visible.
        style = {"ls": "-" if k == 0 else "--", "marker": "o" if k == 0 else "s", "zorder": 3 - 0.1 * k}
        ax.plot(
            it,
            mean,
            color=color,
            lw=1.8 if k == 0 else 1.4,
            ms=4 if k == 0 else 6,
            mfc="none" if k else color,
            label=f"{label}: mean",
            **style,
        )
        ax.fill_between(it, mean - std, mean + std, color=color, alpha=0.15, label=f"{label}: mean ± std")
        ax.plot(it, q1, ":", color=color, lw=1.0)
        ax.plot(it, q3, ":", color=color, lw=1.0, label=f"{label}: quartiles")
    ax.set_xlabel("iteration")
    ax.set_ylabel("tree nodes")
    ax.set_ylim(bottom=0)
    ax.set_xticks(np.arange(1, max(np.asarray(c[1]).shape[1] for c in curves) + 1))
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


# --- directive field of a prior path (apapf field --prior) ---


def directive_figure(scenario: Scenario, samples: dict[str, np.ndarray], prior: np.ndarray) -> Figure:
    """The directive force of a prior path (paper Fig. 8e): at each free sample, the
    direction of the prior-path segment nearest under the elliptic distance of eq. 3
    (its magnitude is the constant weight gamma, eq. 5), with the prior path drawn."""
    x0, y0, x1, y1 = scenario.bounds
    fig, ax = plt.subplots(figsize=(9.5, min(9.0, max(3.5, 7.5 * (y1 - y0) / max(x1 - x0, 1e-9) + 1.0))))
    draw_scenario(ax, scenario, show_task=False)
    xs, ys, free = samples["xs"], samples["ys"], samples["free"]
    X, Y = np.meshgrid(xs, ys)
    U, V = samples["directive"][..., 0], samples["directive"][..., 1]
    mag = np.hypot(U, V)
    shown = free & (mag > 0)
    step = min(xs[1] - xs[0], ys[1] - ys[0])
    ax.quiver(
        X[shown],
        Y[shown],
        U[shown] / mag[shown],
        V[shown] / mag[shown],
        color="#4c72b0",
        **arrow_style(step),
    )
    prior = np.asarray(prior, dtype=float)
    ax.plot(prior[:, 0], prior[:, 1], "-o", color="#c44e52", lw=2.0, ms=4, label="prior path")
    draw_task(ax, scenario)
    ax.set_title(f"{scenario.name}: directive force along the prior path (Fig. 8e)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, borderaxespad=0.0)
    fig.tight_layout()
    return fig


def save_directive_png(
    scenario: Scenario, samples: dict[str, np.ndarray], prior: np.ndarray, path: str | os.PathLike[str]
) -> None:
    save_figure(directive_figure(scenario, samples, prior), path)


def speed_profile_figure(result: PlanResult, *, title: str) -> Figure:
    """A plan's speed over time (its ``speeds`` against the poses' times), with the
    distance driven on a second axis: where it slows or waits for traffic shows."""
    if result.speeds is None or len(result.speeds) != len(result.poses):
        raise ValueError("speed_profile_figure: the plan has no speed per pose")
    t = result.poses[:, 3]
    driven = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(result.poses[:, :2], axis=0).T))])
    fig, ax = plt.subplots(figsize=(7.5, 4.0))
    ax.plot(t, result.speeds, color="tab:blue", lw=1.8, label="speed")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("speed (m/s)", color="tab:blue")
    ax.set_ylim(bottom=0.0)
    other = ax.twinx()
    other.plot(t, driven, color="tab:gray", lw=1.2, ls="--", label="distance driven")
    other.set_ylabel("distance driven (m)", color="tab:gray")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig
