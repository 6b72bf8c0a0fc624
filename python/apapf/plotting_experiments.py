"""Figures of the paper's experiments (Figs. 8, 9, 11), drawn from the data the
experiment modules compute (:mod:`apapf.experiments`). Every ``save_*`` writes
its files whole or not at all."""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from . import plotting as pl
from .plotting import plt, save_figure

APA_COLOR = "#d62728"  # red, as in the paper's Fig. 9
RRT_COLOR = "#2ca02c"  # green, as in the paper's Fig. 9
NAIVE_COLOR = "#1f77b4"
TERM_COLORS = {"length": "#1f77b4", "safety": "#ff7f0e", "smoothness": "#9467bd"}


def _draw_field(ax: Any, scenario: Any, samples: Mapping[str, np.ndarray], key: str) -> None:
    """Unit arrows of one force component over the free grid points; colour is
    log10 of the magnitude (the repulsion spans many orders of magnitude)."""
    pl.draw_scenario(ax, scenario)
    xs, ys, free = samples["xs"], samples["ys"], samples["free"]
    X, Y = np.meshgrid(xs, ys)
    F = samples[key]
    mag = np.hypot(F[..., 0], F[..., 1])
    shown = free & (mag > 0)
    if not np.any(shown):
        return
    U = F[..., 0][shown] / mag[shown]
    V = F[..., 1][shown] / mag[shown]
    step = min(xs[1] - xs[0], ys[1] - ys[0])
    ax.quiver(
        X[shown],
        Y[shown],
        U,
        V,
        np.log10(mag[shown]),
        cmap="viridis",
        **pl.arrow_style(step, length=0.8, width=0.004),
    )


def _fmt(v: Any, spec: str = ".1f", unit: str = "") -> str:
    return f"{v:{spec}}{unit}" if isinstance(v, (int, float)) and math.isfinite(v) else "n/a"


def _fig8_panels(res: Mapping[str, Any]) -> list[tuple[str, Callable[[Any], None]]]:
    scn = res["scenario"]
    naive, rrt, apa = res["naive"], res["rrt"], res["apa"]

    def a(ax: Any) -> None:
        _draw_field(ax, scn, res["fields"], "attractive")
        ax.set_title("(a) attractive force")

    def b(ax: Any) -> None:
        _draw_field(ax, scn, res["fields"], "repulsive")
        ax.set_title("(b) repulsive force")

    def c(ax: Any) -> None:
        pl.draw_scenario(ax, scn)
        pl.draw_plan(ax, scn, naive.poses, label="naive APF")
        if naive.status_location is not None:
            ax.plot(*naive.status_location, "x", color="black", ms=12, mew=2, label=naive.status.replace("_", " "))
        ax.set_title(f"(c) naive APF: {naive.status.replace('_', ' ')}")

    def d(ax: Any) -> None:
        pl.draw_scenario(ax, scn)
        p = rrt["raw_path"]
        ax.plot(p[:, 0], p[:, 1], ".-", color=RRT_COLOR, lw=1.2, ms=3, label="RRT tree path")
        ax.set_title(f"(d) RRT path: {_fmt(rrt['raw_length'], unit=' m')}, {rrt['nodes']} nodes")

    def e(ax: Any) -> None:
        _draw_field(ax, scn, res["directive"], "directive")
        p = rrt["path"]
        ax.plot(p[:, 0], p[:, 1], "o-", color=APA_COLOR, lw=1.8, ms=4, label="simplified path")
        ax.set_title(f"(e) simplified path {_fmt(rrt['length'], unit=' m')}\nand directive force")

    def f(ax: Any) -> None:
        pl.draw_scenario(ax, scn)
        if apa["prior"] is not None:
            q = apa["prior"]
            ax.plot(q[:, 0], q[:, 1], "--", color=APA_COLOR, lw=1.0, label="prior path used")
        pl.draw_plan(ax, scn, apa["poses"], label="APA-APF")
        cost = apa["metrics"]["cost"] if apa["metrics"] else None
        ax.set_title(f"(f) APA-APF: {apa['status'].replace('_', ' ')}, cost {_fmt(cost, '.3f')}")

    return [("a", a), ("b", b), ("c", c), ("d", d), ("e", e), ("f", f)]


def save_fig8(
    res: Mapping[str, Any], combined: str | os.PathLike[str], separate: Mapping[str, str | os.PathLike[str]]
) -> None:
    """Fig. 8 as one 2 x 3 figure and one PNG per panel."""
    panels = _fig8_panels(res)
    fig, axes = plt.subplots(2, 3, figsize=(16, 8.5))
    for ax, (_, draw) in zip(axes.ravel(), panels):
        draw(ax)
        ax.title.set_fontsize(10)
    fig.suptitle(f"Fig. 8 on {res['scenario'].name}")
    fig.tight_layout()
    save_figure(fig, combined)
    for key, draw in panels:
        fig, ax = plt.subplots(figsize=(7, 4.8))
        draw(ax)
        ax.legend(loc="lower right", fontsize=7)
        fig.tight_layout()
        save_figure(fig, separate[key])


def save_fig9(rows: Sequence[Mapping[str, Any]], path: str | os.PathLike[str]) -> None:
    """Time to the first valid plan against start-goal distance (paper Fig. 9):
    APA-APF in red, RRT in green; median over seeds with the 25-75 % band and the
    single runs as dots, on a log time axis (a run that needs a GA generation is
    ~100x slower than one whose first rollout succeeds; a mean would hide that)."""
    distances = sorted({r["distance_m"] for r in rows})
    fig, ax = plt.subplots(figsize=(8, 4.8))
    for key, label, color in (("apa_apf_ms", "APA-APF (total)", APA_COLOR), ("rrt_ms", "RRT", RRT_COLOR)):
        q = []
        for d in distances:
            v = [r[key] for r in rows if r["distance_m"] == d and r[key] is not None and math.isfinite(r[key])]
            q.append(np.percentile(v, [25, 50, 75]) if v else np.full(3, np.nan))
        q = np.array(q)
        ax.plot(distances, q[:, 1], "o-", color=color, lw=1.8, label=f"{label}, median")
        ax.fill_between(distances, q[:, 0], q[:, 2], color=color, alpha=0.15, lw=0)
        pts = [(r["distance_m"], r[key]) for r in rows if r[key] is not None and math.isfinite(r[key])]
        if pts:
            ax.plot(*zip(*pts), ".", color=color, alpha=0.5, ms=4)
    ax.set_yscale("log")
    ax.set_xlabel("start-goal distance (m)")
    ax.set_ylabel("time to first valid plan (ms, log)")
    ax.set_title("Fig. 9: APA-APF total time vs RRT time")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)


def save_fig11(
    rows: Sequence[Mapping[str, Any]], path: str | os.PathLike[str], failed: Mapping[str, str] | None = None
) -> None:
    """(a) APA-APF's length, safety and smoothness terms over time (mean over
    seeds, band = min..max); (b) best cost over time per method, mean and min..max
    band over the seeds with a valid plan. ``failed`` maps a method to the reason
    it has no valid cost (drawn as text, not as a line)."""
    failed = dict(failed or {})
    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(14, 5))
    times = sorted({r["time_s"] for r in rows})

    def curve(method: str, key: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        mean, lo, hi = [], [], []
        for t in times:
            v = [
                r[key]
                for r in rows
                if r["method"] == method and r["time_s"] == t and r[key] is not None and math.isfinite(r[key])
            ]
            mean.append(np.mean(v) if v else np.nan)
            lo.append(np.min(v) if v else np.nan)
            hi.append(np.max(v) if v else np.nan)
        return np.array(mean), np.array(lo), np.array(hi)

    for term, color in TERM_COLORS.items():
        m, lo, hi = curve("apa-apf", term)
        ax_a.step(times, m, where="post", color=color, lw=1.6, label=f"{term} term")
        ax_a.fill_between(times, lo, hi, step="post", color=color, alpha=0.15, lw=0)
    ax_a.set_xlabel("time (s)")
    ax_a.set_ylabel("objective term of the best plan")
    ax_a.set_title("(a) APA-APF: convergence of the three criteria")
    ax_a.grid(True, alpha=0.3)
    ax_a.legend(fontsize=8)

    labels = {
        "apa-apf": ("APA-APF", APA_COLOR),
        "naive-apf": ("naive APF", NAIVE_COLOR),
        "rrt": ("RRT repeated + shortcuts", RRT_COLOR),
    }
    notes = []
    for method, (label, color) in labels.items():
        m, lo, hi = curve(method, "cost")
        if np.all(np.isnan(m)):
            notes.append(f"{label}: no valid plan" + (f" ({failed[method]})" if method in failed else ""))
            continue
        ax_b.step(times, m, where="post", color=color, lw=1.8, label=label)
        ax_b.fill_between(times, lo, hi, step="post", color=color, alpha=0.15, lw=0)
    for k, n in enumerate(notes):
        ax_b.text(0.02, 0.04 + 0.07 * k, n, transform=ax_b.transAxes, fontsize=9, color="black")
    ax_b.set_xlabel("time (s)")
    ax_b.set_ylabel("cost of the best valid plan (evaluator)")
    ax_b.set_title("(b) best cost over time (mean, band = min..max over seeds)")
    ax_b.grid(True, alpha=0.3)
    ax_b.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path)


def save_fig10(rows: Sequence[Mapping[str, Any]], path: str | os.PathLike[str]) -> None:
    """Replanning latency after an obstacle lands on the plan (paper Fig. 10): the
    distribution per method (box plot with the single trials as dots, log axis),
    valid replans only; invalid ones are counted in the labels."""
    methods = (("apa-apf", "APA-APF reactive", APA_COLOR), ("rrt", "RRT from scratch", RRT_COLOR))
    fig, ax = plt.subplots(figsize=(7, 4.5))
    data, labels = [], []
    for i, (m, label, color) in enumerate(methods):
        v = [r["latency_ms"] for r in rows if r["method"] == m and r["valid"]]
        bad = sum(1 for r in rows if r["method"] == m and not r["valid"])
        data.append(v if v else [math.nan])
        labels.append(f"{label}\n({len(v)} valid, {bad} failed)")
        ax.plot(np.full(len(v), i + 1) + np.linspace(-0.15, 0.15, len(v)) if v else [], v, ".", color=color, alpha=0.7)
    ax.boxplot(data, showfliers=False)
    ax.set_xticks([1, 2], labels)
    ax.set_yscale("log")
    ax.set_ylabel("time until a valid plan exists (ms, log)")
    ax.set_title("Fig. 10: obstacle dropped on the current plan")
    ax.grid(True, which="both", axis="y", alpha=0.3)
    fig.tight_layout()
    save_figure(fig, path)
