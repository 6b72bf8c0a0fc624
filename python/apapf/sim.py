"""Closed-loop driving simulation (paper section V): run it, write
``sim.json``, and animate it into ``sim.gif`` (or ``sim.mp4`` when ffmpeg exists).

The simulation itself is the core's (``apapf::sim``): scripted events, a range
sensor revealing hidden obstacles, per-cycle planning, re-rooting, safety stop.
This module only converts its log and draws it.

Example:
    >>> import apapf.sim
    >>> log = apapf.sim.simulate("street-drive", seed=1, max_time=3.0, record_timing=False)
    >>> log["status"], log["time_s"] >= 3.0
    ('timeout', True)
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from ._atomic import write_text_atomic
from ._core import StopToken
from .cli_common import EXIT_OK, EXIT_PLANNING_FAILED, interruption_of, out_dir, scenario_from_args
from .inputs import input_kind, load_scenario
from .scenario import Scenario

#: Keys every sim.json has.
SIM_JSON_KEYS = (
    "scenario",
    "seed",
    "settings",
    "vehicle",
    "status",
    "reason",
    "time_s",
    "cycles",
    "distance_m",
    "stopped_cycles",
    "trajectory",
    "events",
    "replans",
    "plans",
    "hidden",
    "sightings",
    "speeds",
    "final_obstacles",
    "planner_progress",
)

HIDDEN_COLOR = "#ff7f0e"
TRAFFIC_COLOR = "#9467bd"
SENSOR_COLOR = "#17becf"
TRACE_COLOR = "#2ca02c"


def list_sim_scenarios() -> list[tuple[str, str]]:
    """The scripted driving scenarios (with events and hidden obstacles)."""
    return _core.list_sim_scenarios()


def simulate(
    scenario: str | os.PathLike[str] | Scenario,
    *,
    seed: int = 0,
    cycle_s: float = 0.2,
    generations: int = 2,
    wall_clock: float | None = None,
    sensor_range: float = 25.0,
    sensor_fov: float = 2.1,
    sensor_occlusion: bool = True,
    max_time: float = 300.0,
    stuck_cycles: int = 25,
    population: int = 40,
    record_timing: bool = True,
    script: str | os.PathLike[str] | None = None,
    stop: StopToken | None = None,
    prior: str = "auto",
) -> dict[str, Any]:
    """Runs the simulation and returns the log (the sim.json document) as a dict.

    Args:
        scenario: a scripted built-in (``street-drive``, ``city-drive:seed=N``), a
            scenario file whose ``[[events]]`` are the script, any built-in, or a
            :class:`apapf.Scenario` (no events).
        generations: GA generations per cycle (deterministic mode); ignored when
            ``wall_clock`` (seconds of planning per cycle) is given.
        record_timing: ``False`` writes ``latency_ms: null`` so two runs in
            generations mode give identical logs.
        sensor_occlusion: whether obstacles hide what is behind them from the
            sensor (rays every 0.25 degrees); ``False`` sees through buildings.
        script: with a :class:`apapf.Scenario`, a spec (scripted built-in or scenario
            file) whose events and hidden obstacles the run uses.
        stop: a :class:`apapf.StopToken`; setting it ends the run at once with status
            ``interrupted`` (the log up to then is returned). Ctrl-C without a token
            raises KeyboardInterrupt within milliseconds.
        prior: APA-APF's prior-path generator, one of :data:`apapf.PRIOR_KINDS`
            (default ``auto``: routes on the clearance map when it fits its memory
            budget, else RRT-Connect).

    Raises:
        InvalidInputError: bad scenario or parameter.
    """
    if isinstance(scenario, Scenario):
        source: Any = scenario._inner
    else:
        source = os.fspath(scenario)
    text = _core.simulate(
        source,
        seed=seed,
        cycle_s=cycle_s,
        generations=generations,
        wall_clock=wall_clock,
        sensor_range=sensor_range,
        sensor_fov=sensor_fov,
        sensor_occlusion=bool(sensor_occlusion),
        max_time=max_time,
        stuck_cycles=stuck_cycles,
        population=population,
        record_timing=record_timing,
        script=None if script is None else os.fspath(script),
        stop=stop,
        prior=prior,
    )
    return json.loads(text)


def scenario_of(spec: str | os.PathLike[str] | Scenario) -> Scenario:
    """The scenario (prior map) a simulation of ``spec`` runs on."""
    return load_scenario(spec)


def sim_json_text(log: dict[str, Any]) -> str:
    """sim.json text: indented, one trajectory row per line."""
    rest = {k: v for k, v in log.items() if k != "trajectory"}
    text = json.dumps(rest, indent=1)
    rows = ",\n".join("  " + json.dumps(r) for r in log["trajectory"])
    return text[:-2] + ',\n "trajectory": [\n' + rows + "\n ]\n}\n"


def write_sim_json(log: dict[str, Any], path: str | os.PathLike[str]) -> None:
    """Writes sim.json whole or not at all."""
    write_text_atomic(path, sim_json_text(log))


# --- animation -------------------------------------------------------------


def _obstacles_at(log: dict[str, Any], t: float) -> tuple[list[dict], list[dict], list[dict]]:
    """(event obstacles known at ``t``, hidden obstacles revealed by ``t``, hidden not yet seen)."""
    scripted: dict[int, dict] = {}
    for e in log["events"]:
        if e["time"] > t + 1e-9 or e.get("error"):
            continue
        if e["action"] == "remove":
            scripted.pop(e["id"], None)
        elif e["obstacle"] is not None:
            scripted[e["id"]] = e["obstacle"]
    seen, unseen = [], []
    for h in log["hidden"]:
        o = scripted.get(h["obstacle"]["id"], h["obstacle"])
        (seen if h["revealed_at"] is not None and h["revealed_at"] <= t + 1e-9 else unseen).append(o)
    hidden_ids = {h["obstacle"]["id"] for h in log["hidden"]}
    return [o for i, o in scripted.items() if i not in hidden_ids], seen, unseen


def _sensor_polygon(log: dict[str, Any], x: float, y: float, theta: float) -> np.ndarray:
    v, s = log["vehicle"], log["settings"]["sensor"]
    front = v["length"] - v["rear_overhang"]
    ox, oy = x + front * math.cos(theta), y + front * math.sin(theta)
    fov, r = s["fov_rad"], s["range_m"]
    angles = np.linspace(theta - 0.5 * fov, theta + 0.5 * fov, 40)
    arc = np.column_stack([ox + r * np.cos(angles), oy + r * np.sin(angles)])
    return np.vstack([[ox, oy], arc]) if fov < 2 * math.pi - 1e-9 else arc


def frame_times(log: dict[str, Any], max_frames: int) -> list[float]:
    """The simulated times drawn: the cycle boundaries (where plans were logged) and
    the end, thinned evenly to at most ``max_frames``."""
    times = [p["time"] for p in log["plans"]] + [log["time_s"]]
    times = sorted(set(times))
    if len(times) > max_frames:
        idx = np.linspace(0, len(times) - 1, max_frames).round().astype(int)
        times = [times[i] for i in sorted(set(idx.tolist()))]
    return times


@contextlib.contextmanager
def _atomic_media(target: Path) -> Iterator[Path]:
    """A temporary file with the target's suffix (writers pick the format by it),
    renamed over ``target`` on success and removed on failure."""
    fd, name = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=target.suffix, dir=target.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


def _animator(log: dict[str, Any], scenario: Scenario) -> tuple[Any, Any]:
    """The figure and a ``draw(t)`` that puts the simulation's state at ``t`` on it."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Polygon

    from . import plotting

    plt = plotting.plt
    x0, y0, x1, y1 = scenario.bounds
    width = 7.0
    fig, ax = plt.subplots(figsize=(width, max(2.5, width * (y1 - y0) / (x1 - x0))), layout="constrained")
    plotting.draw_scenario(ax, scenario)
    traj = np.asarray(log["trajectory"], dtype=float).reshape(-1, 4)
    plans = log["plans"]
    plan_times = np.array([p["time"] for p in plans]) if plans else np.zeros(0)
    v = log["vehicle"]
    (trace,) = ax.plot([], [], "-", color=TRACE_COLOR, lw=2.0, label="driven")
    (plan_line,) = ax.plot([], [], "-", color=plotting.PLAN_COLOR, lw=1.4, label="plan")
    (old_line,) = ax.plot([], [], "-", color=plotting.PLAN_COLOR, lw=1.0, alpha=0.3, label="replaced plan")
    sensor = Polygon(np.zeros((3, 2)), closed=True, facecolor=SENSOR_COLOR, alpha=0.15, edgecolor=SENSOR_COLOR, lw=0.6)
    car = Polygon(np.zeros((4, 2)), closed=True, facecolor="#d62728", edgecolor="black", lw=0.8, zorder=5)
    ax.add_patch(sensor)
    ax.add_patch(car)
    title = ax.set_title("")
    ax.legend(loc="upper left", fontsize=7)
    dynamic: list[Any] = []

    def draw(t: float) -> None:
        for artist in dynamic:
            artist.remove()
        dynamic.clear()
        known, seen, unseen = _obstacles_at(log, t)
        for shapes, style in (
            (known, {"facecolor": plotting.OBSTACLE_COLOR, "edgecolor": "black", "lw": 0.5}),
            (seen, {"facecolor": HIDDEN_COLOR, "edgecolor": "black", "lw": 0.5}),
            (unseen, {"facecolor": "none", "edgecolor": HIDDEN_COLOR, "lw": 0.8, "linestyle": ":"}),
        ):
            patches = [p for o in shapes for p in plotting.shape_patches(o)]
            if patches:
                dynamic.append(ax.add_collection(PatchCollection(patches, zorder=3, **style)))
        tracked = {s["id"] for s in log.get("sightings", []) if s["time"] <= t + 1e-9}
        cars = scenario.moving_at(t) if scenario.moving_count else []
        for group, style in (
            ([o for o in cars if o["id"] in tracked], {"facecolor": TRAFFIC_COLOR, "edgecolor": "black", "lw": 0.5}),
            ([o for o in cars if o["id"] not in tracked], {"facecolor": "none", "edgecolor": TRAFFIC_COLOR, "lw": 0.8}),
        ):
            patches = [p for o in group for p in plotting.shape_patches(o)]
            if patches:
                dynamic.append(ax.add_collection(PatchCollection(patches, zorder=4, **style)))
        done = traj[traj[:, 0] <= t + 1e-9]
        row = done[-1] if len(done) else traj[0]
        trace.set_data(done[:, 1], done[:, 2])
        k = int(np.searchsorted(plan_times, t + 1e-9)) - 1
        for line, i in ((plan_line, k), (old_line, k - 1)):
            pts = np.asarray(plans[i]["points"], dtype=float) if 0 <= i < len(plans) else np.zeros((0, 2))
            line.set_data(pts[:, 0] if len(pts) else [], pts[:, 1] if len(pts) else [])
        sensor.set_xy(_sensor_polygon(log, row[1], row[2], row[3]))
        car.set_xy(plotting.footprint_corners(v, row[1], row[2], row[3]))
        title.set_text(f"{log['scenario']}  t = {t:5.1f} s  ({log['status']} at {log['time_s']:.1f} s)")

    return fig, draw


def save_animation(
    log: dict[str, Any],
    scenario: Scenario,
    path: str | os.PathLike[str],
    *,
    max_frames: int = 120,
    fps: int = 8,
    dpi: int = 80,
    progress: bool = False,
) -> Path:
    """Animates a simulation log: prior-map and scripted obstacles in grey, hidden
    obstacles in orange once revealed (dotted before), moving obstacles where they are
    in purple once the sensor has tracked them (outlined before), the sensor sector,
    the current plan (the plan it replaced faded), the driven trace and the car
    footprint.

    ``path`` ending in ``.mp4`` needs ffmpeg; anything else is written as a GIF
    (Pillow). Written whole or not at all. Returns the path written.
    """
    from matplotlib.animation import FFMpegWriter, PillowWriter

    from . import plotting

    plt = plotting.plt
    target = Path(path)
    if target.suffix.lower() == ".mp4":
        if shutil.which("ffmpeg") is None:
            raise ValueError(f"{target}: writing mp4 needs ffmpeg on PATH")
        writer: Any = FFMpegWriter(fps=fps)
    else:
        writer = PillowWriter(fps=fps)
    fig, draw = _animator(log, scenario)
    times = frame_times(log, max_frames)

    bar = None
    if progress:
        try:
            from tqdm import tqdm

            bar = tqdm(total=len(times), unit="frame", desc=target.name, leave=False)
        except ImportError:
            bar = None
    try:
        with _atomic_media(target) as tmp, writer.saving(fig, str(tmp), dpi):
            for t in times:
                draw(t)
                writer.grab_frame()
                if bar is not None:
                    bar.update(1)
            # Hold the last frame a moment.
            for _ in range(max(1, fps // 2)):
                writer.grab_frame()
    finally:
        if bar is not None:
            bar.close()
        plt.close(fig)
    return target


def save_final_png(log: dict[str, Any], scenario: Scenario, path: str | os.PathLike[str]) -> None:
    """The last state of the simulation (whole driven trace, final plan) as a PNG."""
    from . import plotting

    fig, draw = _animator(log, scenario)
    draw(log["time_s"])
    plotting.save_figure(fig, path)


# --- ROS 2 recording (apapf.mcap_export) -------------------------------------


def obstacles_at(log: dict[str, Any], scenario: Scenario, t: float) -> list[dict[str, Any]]:
    """The obstacles of a simulated world at ``t``: the prior map with the scripted
    events up to ``t`` applied, the hidden obstacles revealed by ``t``, and the moving
    cars the sensor has tracked by ``t``, where they truly are then."""
    known, seen, _ = _obstacles_at(log, t)
    touched = {e["id"] for e in log["events"] if e["time"] <= t + 1e-9 and not e.get("error")}
    tracked = {s["id"] for s in log.get("sightings", []) if s["time"] <= t + 1e-9}
    cars = [o for o in scenario.moving_at(t) if o["id"] in tracked] if tracked else []
    return [o for o in scenario.obstacles if o["id"] not in touched] + known + seen + cars


def write_sim_mcap(log: dict[str, Any], scenario: Scenario, path: str | os.PathLike[str]) -> Path:
    """A simulated drive as a ROS 2 MCAP file (the ``mcap`` extra; topics in
    :mod:`apapf.mcap_export`): ``/map`` (the prior map) at t = 0, ``/obstacles`` at
    t = 0 and whenever an event, a sensor reveal or a sighting of a moving car changes
    the world (tracked cars where they truly are), ``/plan`` at each
    logged plan, ``/vehicle`` and ``/tf`` at every trajectory row. sim.json keeps no
    prior paths, so there is no ``/prior_paths``. Written whole or not at all."""
    from .mcap_export import McapRecorder

    changes = {0.0}
    changes.update(float(e["time"]) for e in log["events"] if not e.get("error"))
    changes.update(float(h["revealed_at"]) for h in log["hidden"] if h["revealed_at"] is not None)
    # Tracked moving cars move: the obstacles again at every cycle they were seen in.
    changes.update(float(s["time"]) for s in log.get("sightings", []))
    with McapRecorder(path) as rec:
        rec.map(scenario, 0.0)
        for t in sorted(changes):
            rec.obstacles(obstacles_at(log, scenario, t), t)
        for p in log["plans"]:
            rec.plan(np.asarray(p["points"], dtype=np.float64).reshape(-1, 2), float(p["time"]))
        for t, x, y, theta in log["trajectory"]:
            rec.vehicle(x, y, theta, float(t))
    return Path(path)


def run_sim_command(args: Any) -> int:
    """``apapf sim``: simulate, write DIR/sim.json and the animation; exit 0 when the
    goal is reached, 2 otherwise (the status says why), 130 / 143 after SIGINT /
    SIGTERM (sim.json up to then, status ``interrupted``, no animation)."""
    import sys

    interruption = interruption_of(args)
    stop = interruption.graceful()
    spec = args.scenario
    scn = scenario_from_args(args)
    # Scripted built-ins and scenario files keep their events and hidden obstacles
    # under a replaced task or vehicle; other inputs have none.
    script = spec if input_kind(spec) in ("builtin", "file") else None
    out = out_dir(args.out)
    log = simulate(
        scn,
        script=script,
        stop=stop,
        seed=args.seed,
        cycle_s=args.cycle,
        generations=args.cycles_generations,
        wall_clock=args.wall_clock,
        sensor_range=args.sensor_range,
        sensor_fov=args.sensor_fov,
        sensor_occlusion=not args.no_occlusion,
        max_time=args.max_time,
        population=args.population,
        record_timing=not args.no_timing,
        prior=args.prior,
    )
    if interruption.signum is not None:
        log["status"] = "interrupted"
    write_sim_json(log, out / "sim.json")
    written = [out / "sim.json"]
    if getattr(args, "export", None) == "mcap":
        written.append(write_sim_mcap(log, scn, out / "sim.mcap"))
    if interruption.exit_code is not None:
        # Drawing the animation takes far longer than a stopped command may.
        print(f"{log['scenario']}: interrupted at t = {log['time_s']:.1f} s; wrote {out / 'sim.json'}")
        return interruption.exit_code
    interruption.immediate()
    if not args.no_animation:
        written.append(save_animation(log, scn, out / "sim.gif", max_frames=args.frames, progress=sys.stderr.isatty()))
        save_final_png(log, scn, out / "sim.png")
        written.append(out / "sim.png")
        if shutil.which("ffmpeg") is not None and args.mp4:
            written.append(save_animation(log, scn, out / "sim.mp4", max_frames=args.frames))
    lat = [r["latency_ms"] for r in log["replans"] if r["latency_ms"] is not None and r["cause"] != "re-root"]
    summary = (
        f"{log['scenario']}: {log['status']} ({log['reason']}); {log['cycles']} cycles, "
        f"{log['distance_m']:.1f} m in {log['time_s']:.1f} s, {len(log['replans'])} replans"
    )
    if lat:
        summary += f", world-change replans median {float(np.median(lat)):.2f} ms, max {max(lat):.2f} ms"
    print(summary)
    print("wrote " + ", ".join(str(p) for p in written))
    return EXIT_OK if log["status"] == "reached" else EXIT_PLANNING_FAILED
