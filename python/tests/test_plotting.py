"""Pictures people can read: titles and axes in metres, failed runs show what was
tried and why they stopped, CommonRoad plots cropped to the planning problem with
roads and traffic over time, obstacles drawn without decomposition seams."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from matplotlib.collections import PatchCollection

import apapf
from apapf import PlanResult, plotting, plotting_commonroad

REPO = Path(__file__).resolve().parents[2]
CR = Path(os.environ.get("APAPF_DATA") or REPO.parent / "shared" / "data") / "commonroad" / "ZAM_Tutorial-1_2_T-1.xml"


def _texts(fig) -> str:
    ax = fig.axes[0]
    legend = ax.get_legend() or (fig.legends[0] if fig.legends else None)
    # The reason box is wrapped to the axes: its lines are read as one sentence.
    boxes = (t.get_text().replace("\n", " ") for t in ax.texts)
    parts = [ax.get_title(), ax.get_xlabel(), ax.get_ylabel(), *boxes]
    if legend is not None:
        parts += [t.get_text() for t in legend.get_texts()]
    return "\n".join(parts)


def test_failed_run_shows_where_it_stopped_and_why(trap):
    result = apapf.plan(trap, "naive-apf", seed=0, time=1.0)
    assert result.status == "local_minimum"
    fig = plotting.plan_figure(trap, result)
    text = _texts(fig)
    x, y = result.status_location
    assert f"local minimum at ({x:.1f}, {y:.1f}) m" in text
    assert "the forces cancel here" in text and "best attempt" in text
    assert "x (m)" in text and "y (m)" in text and "local_minimum" not in fig.axes[0].get_title()
    plotting.plt.close(fig)


def test_the_reason_box_covers_neither_start_nor_goal():
    bounds = (0.0, 0.0, 100.0, 50.0)
    # Start in the lower left corner, goal in the upper right one.
    x, y, ha, va = plotting.emptiest_corner(bounds, [(2.0, 3.0), (95.0, 48.0)])
    assert (ha, va) in {("right", "bottom"), ("left", "top")}
    assert plotting.emptiest_corner(bounds, [(2.0, 3.0), (95.0, 2.0), (50.0, 49.0)])[2:] in {
        ("left", "top"),
        ("right", "top"),
    }
    assert plotting.emptiest_corner(bounds, [(90.0, 45.0)])[2:] == ("left", "bottom")


def test_a_plan_blocked_in_time_says_so_and_draws_the_traffic():
    """A path the traffic blocks is not an obstacle touched: the picture gives the
    planner's reason and shows the car that blocks it."""
    tunnel = apapf.Scenario.from_dict(
        {
            "name": "tunnel",
            "bounds": {"min": [0, 0], "max": [200, 40]},
            "vehicle": "paper-car",
            "start": [10, 20, 0],
            "goal": {"x": 90, "y": 20, "tolerance": 2.0},
            "obstacles": [
                {"type": "rectangle", "center": [100, 10], "size": [200, 17]},
                {"type": "rectangle", "center": [100, 31], "size": [200, 17]},
            ],
            "moving": [
                {
                    "shape": {"type": "rectangle", "center": [0, 0], "size": [4.5, 2]},
                    "start": [50, 20, 0],
                    "velocity": [0, 0],
                }
            ],
        }
    )
    result = apapf.plan(tunnel, "apa-apf", seed=0, time=1.0)
    assert result.status == "collision" and "speed profile" in result.status_detail
    fig = plotting.plan_figure(tunnel, result)
    text = _texts(fig)
    assert "no speed profile" in text and "touched an obstacle" not in text
    assert "traffic at t = 0" in text
    plotting.plt.close(fig)


def test_failed_apa_apf_run_draws_its_prior_paths(trap):
    """What APA-APF tried is the bank of prior paths that plan() now returns."""
    raw = apapf.plan(trap, "apa-apf", seed=0, time=0.2)
    assert raw.priors and all(p.ndim == 2 and p.shape[1] == 2 for p in raw.priors)
    failed = PlanResult(
        poses=raw.poses[: len(raw.poses) // 2],
        status="timeout",
        status_location=None,
        metrics=raw.metrics,
        planner="apa-apf",
        seed=0,
        timing=raw.timing,
        priors=raw.priors,
    )
    fig = plotting.plan_figure(trap, failed)
    text = _texts(fig)
    assert f"prior paths tried ({len(raw.priors)}" in text and "no valid plan within the time budget" in text
    dashed = [ln for ln in fig.axes[0].get_lines() if ln.get_linestyle() == "--"]
    assert len(dashed) == len(raw.priors)
    plotting.plt.close(fig)
    # A reached plan is not cluttered with what was tried.
    fig = plotting.plan_figure(trap, raw)
    assert "prior paths tried" not in _texts(fig)
    plotting.plt.close(fig)


def test_title_gives_metres_never_grid_cells():
    scn = apapf.Scenario.from_dict(
        {
            "name": "maze512-32-9 bucket 50 (319,239)->(455,346)",
            "bounds": {"min": [0, 0], "max": [100, 100]},
            "start": [10, 10, 0],
            "goal": [90, 90],
        }
    )
    result = apapf.plan(scn, "naive-apf", seed=0, time=1.0)
    title = plotting.plan_title(scn, result)
    assert "(319,239)" not in title and "->(" not in title
    assert "start (10.0, 10.0) m" in title and "goal (90.0, 90.0) m" in title


def test_compound_obstacles_are_drawn_without_seams():
    scn = apapf.Scenario.from_dict(
        {
            "bounds": {"min": [0, 0], "max": [20, 20]},
            "start": [2, 2, 0],
            "goal": [18, 18],
            "obstacles": [
                {"type": "polygon", "points": [[5, 5], [15, 5], [15, 15], [12, 15], [12, 8], [8, 8], [8, 15], [5, 15]]}
            ],
        }
    )
    fig, ax = plotting.plt.subplots()
    plotting.draw_obstacles(ax, scn.obstacles)
    (coll,) = [c for c in ax.collections if isinstance(c, PatchCollection)]
    assert np.allclose(coll.get_edgecolor(), coll.get_facecolor()) and coll.get_linewidth()[0] > 0
    plotting.plt.close(fig)


@pytest.mark.skipif(not CR.is_file(), reason=f"{CR} not present (set APAPF_DATA)")
def test_commonroad_plot_is_cropped_with_roads_and_traffic_over_time(tmp_path):
    pytest.importorskip("commonroad")
    from apapf import commonroad

    scn, info = commonroad.load(CR)
    result = apapf.plan(scn, "naive-apf", seed=0, time=1.0)
    fig = plotting_commonroad.commonroad_figure(scn, result, info, margin=10.0)
    ax = fig.axes[0]
    x0, x1 = ax.get_xlim()
    b = scn.bounds
    area = plotting_commonroad.planning_area(scn, result, margin=10.0)
    assert (x0, x1) == pytest.approx((area[0], area[2]))
    assert x1 - x0 < 0.8 * (b[2] - b[0]), "cropped, not the whole road network"
    collections = [c for c in ax.collections if isinstance(c, PatchCollection)]
    road = collections[0]
    assert len(road.get_paths()) == len(info["lanelets"])
    traffic = [c for c in collections if c.get_alpha() is not None]
    assert len(traffic) >= 2 and len({round(c.get_alpha(), 3) for c in traffic}) >= 2, "fading over time"
    assert "time (s)" in [a.get_ylabel() for a in fig.axes]
    plotting.plt.close(fig)
    plotting_commonroad.save_commonroad_png(scn, result, info, tmp_path / "cr.png")
    assert (tmp_path / "cr.png").stat().st_size > 10_000
