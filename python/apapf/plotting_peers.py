"""The peer benchmark figure (``apapf bench peers`` / ``apapf bench plot``): success
rate, time to first valid plan and median cost over time per planner."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .plotting import plt

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def _cost_at(series: list[tuple[float, float]], times: np.ndarray) -> np.ndarray:
    """Best cost held at each time (NaN before the first valid plan)."""
    out = np.full(len(times), np.nan)
    if series:
        ts = np.array([t for t, _ in series])
        cs = np.array([c for _, c in series])
        idx = np.searchsorted(ts, times, side="right") - 1
        ok = idx >= 0
        out[ok] = cs[idx[ok]]
    return out


def peers_figure(data: dict[str, Any]) -> Figure:
    """Three panels from :func:`apapf.peers.plots.load_log` data: success rate (bars),
    time to first valid plan of the solved runs (dots, log scale, median marked),
    and the median evaluator cost of the plans held at the log's fixed times and at
    the end, over the runs that hold a valid plan then (line; thin where fewer than
    half of the runs have one)."""
    planners = list(data["planners"])
    limit = data["time_limit"]
    fig, (ax_s, ax_t, ax_c) = plt.subplots(
        1,
        3,
        figsize=(15, 0.45 * len(planners) + 3.5),
        gridspec_kw={"width_ratios": [1, 1.3, 1.6]},
        layout="constrained",
    )
    y = np.arange(len(planners))
    # APA-APF red, our other planners orange, OMPL's planners shades of blue and green.
    ompl = [p for p in planners if p.startswith("ompl-")]
    shades = plt.get_cmap("viridis")(np.linspace(0.05, 0.75, max(1, len(ompl))))
    colours = [
        "tab:red" if p.startswith("apa-apf") else shades[ompl.index(p)] if p in ompl else "tab:orange" for p in planners
    ]
    rates = [100.0 * np.mean(data["planners"][p]["solved"]) for p in planners]
    ax_s.barh(y, rates, color=colours)
    ax_s.set_yticks(y, planners, fontsize=8)
    ax_s.invert_yaxis()
    ax_s.set_xlim(0, 100)
    ax_s.set_xlabel("success rate (%)")
    for yi, r in zip(y, rates):
        ax_s.text(min(r + 2, 80), yi, f"{r:.0f}%", va="center", fontsize=8)
    for yi, p in zip(y, planners):
        t = [v for v in data["planners"][p]["first_valid"] if v is not None and v > 0]
        if t:
            ax_t.scatter(t, np.full(len(t), yi) + np.linspace(-0.2, 0.2, len(t)), s=10, color=colours[yi], alpha=0.7)
            ax_t.plot([np.median(t)] * 2, [yi - 0.35, yi + 0.35], color="k", lw=1.5)
    ax_t.set_yticks(y, [""] * len(planners))
    ax_t.set_ylim(ax_s.get_ylim())
    ax_t.set_xscale("log")
    shortest = min(
        (v for d in data["planners"].values() for v in d["first_valid"] if v is not None and v > 0), default=1e-3
    )
    ax_t.set_xlim(min(1e-3, 0.8 * shortest), 1.2 * limit)
    ax_t.set_xlabel("time to first valid plan (s), solved runs; bar = median")
    times = np.geomspace(1e-3, limit, 80)
    for p, c in zip(planners, colours):
        runs = data["planners"][p]["progress"]
        if not runs:
            continue
        m = np.vstack([_cost_at(s, times) for s in runs])
        have = np.sum(np.isfinite(m), axis=0)
        med = np.array([np.nanmedian(col) if np.any(np.isfinite(col)) else np.nan for col in m.T])
        half = have >= 0.5 * len(runs)
        style = "-" if p.startswith(("apa-apf", "ompl-")) else ":"
        ax_c.plot(times, med, style, color=c, lw=0.8, alpha=0.6)
        ax_c.plot(times, np.where(half, med, np.nan), style, color=c, lw=2, label=p)
    ax_c.set_xscale("log")
    ax_c.set_xlabel("time (s)")
    ax_c.set_ylabel("median best cost of runs with a valid plan")
    ax_c.legend(fontsize=7, loc="upper right")
    fig.suptitle(
        f"apapf bench peers: {data['experiment']}, {limit:g} s per run "
        "(red: APA-APF, orange: our other planners, blue-green: OMPL)"
    )
    return fig
