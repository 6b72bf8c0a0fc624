"""OMPL 2.x planners on apapf scenarios, with apapf's collision model.

One call of :func:`solve` sets up an OMPL problem for a scenario and runs one of
OMPL's planners on it:

- **State space**: ``ReedsSheppStateSpace`` (forward and reverse) or
  ``DubinsStateSpace`` (forward only) with the vehicle's minimum turning radius
  ``wheelbase / tan(max_steer)`` (3.46 m for the paper car), position bounds = the
  world's bounds.
- **Validity**: the core's footprint check ``World::collides`` through
  :class:`apapf._core.FootprintChecker` -- the same model our planners and the
  evaluator use (rectangle footprint, bounds count as walls). Every call of OMPL's
  validity callback is counted.
- **Motion validation**: OMPL's discrete motion validator along the Reeds-Shepp /
  Dubins curve, one state every ``resolution_m`` metres (default 0.5 m, the
  evaluator's resampling step): ``setStateValidityCheckingResolution(resolution_m /
  maximum extent)``.
- **Goal**: our goal region -- rear axle within ``tolerance`` of the goal point
  (threshold ``0.999 * tolerance`` so round-off never puts the end pose outside our
  region); heading free unless the goal has one, then within its tolerance. For
  planners that sample goal states (BIT*, goal bias, informed sampling),
  ``goal_samples`` valid goal poses are drawn from the region with the run's seed.
- **Objective**: path length in the state space's metric (OMPL's default; the
  optimising planners run until their budget).
- **Planners**: RRTConnect, RRTstar, InformedRRTstar, BITstar with OMPL's defaults
  (documented there as the recommended settings; ranges chosen by the planner from
  the space's extent), which :attr:`OmplRun.settings` records.
- **Budget**: ``(1 - simplify_share) * time`` seconds of planning, then OMPL's
  ``PathSimplifier.simplify`` for the rest (default share 10 %).
- **Output**: the solution interpolated to one state every ``interpolation_m``
  (0.1 m) along the curve. Not 0.5 m: OMPL's curves turn at exactly the vehicle's
  limit, and our evaluator's pose-pair arc fit overshoots their curvature at the
  joints between arcs by ~3 % at 0.5 m, ~1.1 % at 0.25 m, 0.02 % at 0.1 m (its
  drivability tolerance is 1 %), as ``(N, 4)`` ``[x, y, theta, t]`` poses, ``t`` = arc
  length / vehicle speed. Score it with :func:`apapf.evaluate` like any plan.

Timing: the planner runs in segments that end at each of ``snapshot_times`` and at
its first exact solution (a termination condition polls the planner's
``bestCost()`` or the problem definition every iteration); after each segment the
planner's current solution is read, and the next ``solve`` call continues the same
search. So :attr:`OmplRun.first_solution_s` is the time of the first exact
solution, and :attr:`OmplRun.snapshots` holds the raw (unsimplified) solution at
each fixed time.

OMPL's random seed is process-wide and can be set only before its first random
draw (``ompl.util.RNG.setSeed``): :func:`solve` sets it from ``seed`` on the first
call of the process and later runs continue that stream, so OMPL runs are not
reproducible one by one -- unlike ours.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import InvalidInputError, Scenario, _core, load_scenario

__all__ = ["OMPL_PLANNERS", "SPACES", "OmplRun", "available", "ompl_version", "solve", "turning_radius"]

#: OMPL planners the adapter runs (class names in ``ompl.geometric``).
OMPL_PLANNERS: tuple[str, ...] = ("RRTConnect", "RRTstar", "InformedRRTstar", "BITstar")
#: State spaces: name -> OMPL class name in ``ompl.base``.
SPACES: dict[str, str] = {"reeds-shepp": "ReedsSheppStateSpace", "dubins": "DubinsStateSpace"}

_seeded = False


def available() -> bool:
    """True if the ``ompl`` package (the ``peers`` extra) can be imported."""
    try:
        import ompl.base  # noqa: F401
        import ompl.geometric  # noqa: F401
    except ImportError:
        return False
    return True


def ompl_version() -> str:
    try:
        from importlib.metadata import version

        return version("ompl")
    except Exception:  # metadata missing: an unpackaged build
        return "unknown"


def _modules():
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError as e:
        raise InvalidInputError(
            f"OMPL is not installed ({e}); install the peers extra: pip install 'apapf[peers]'"
        ) from None
    return ob, og, ou


def turning_radius(vehicle: dict[str, Any]) -> float:
    """Minimum turning radius of the rear axle, ``wheelbase / tan(max_steer)`` (m)."""
    return float(vehicle["wheelbase"]) / math.tan(float(vehicle["max_steer"]))


@dataclass
class OmplRun:
    """The outcome of one OMPL run (see the module docs for how each is measured).

    Attributes:
        planner, space, seed, budget_s: what ran.
        poses: final solution, simplified and interpolated, ``(N, 4)``; empty ``(0, 4)``
            without an exact solution.
        status: OMPL's status of the last planning segment (``Exact solution``, ``Timeout``, ...).
        plan_s, simplify_s: wall time of planning and of simplification (s).
        first_solution_s: time of the first exact solution (s), None without one.
        first_poses: that first solution, interpolated, unsimplified.
        snapshots: fixed time -> the raw solution at that time (None: none yet).
        progress: ``(time_s, ompl_cost)`` after each segment (cost in the space metric, inf: none).
        validity_checks: calls of the validity callback (planning and simplification).
        validity_s: time spent inside the callback (Python and core, not OMPL's call overhead).
        settings: the planner's and the setup's settings.
    """

    planner: str
    space: str
    seed: int
    budget_s: float
    poses: np.ndarray
    status: str
    plan_s: float
    simplify_s: float
    first_solution_s: float | None
    first_poses: np.ndarray | None
    snapshots: dict[float, np.ndarray | None] = field(default_factory=dict)
    progress: list[tuple[float, float]] = field(default_factory=list)
    validity_checks: int = 0
    validity_s: float = 0.0
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def name(self) -> str:
        """``ompl-<planner>-<space>``, e.g. ``ompl-RRTConnect-reeds-shepp``."""
        return f"ompl-{self.planner}-{self.space}"


def _goal_poses(checker, goal: dict[str, Any], count: int, rng: np.random.Generator, max_tries: int = 100_000):
    """``count`` valid goal poses drawn uniformly from the goal disc (shrunk by 0.1 %),
    headings free or within the goal's heading tolerance."""
    out: list[tuple[float, float, float]] = []
    radius = 0.999 * float(goal["tolerance"])
    heading = goal.get("heading")
    tol = float(goal.get("heading_tolerance", math.pi / 4))
    for _ in range(max_tries):
        if len(out) >= count:
            break
        r = radius * math.sqrt(rng.random())
        a = rng.uniform(-math.pi, math.pi)
        x, y = goal["x"] + r * math.cos(a), goal["y"] + r * math.sin(a)
        th = rng.uniform(-math.pi, math.pi) if heading is None else heading + 0.999 * tol * rng.uniform(-1, 1)
        if checker.is_valid(x, y, th):
            out.append((x, y, th))
    return out


def _path_poses(path, spacing: float, speed: float) -> np.ndarray:
    """The path interpolated to one state per ``spacing`` metres, as (N, 4) poses."""
    length = path.length()
    path.interpolate(max(2, int(math.ceil(length / spacing)) + 1))
    states = [path.getState(i) for i in range(path.getStateCount())]
    xyz = np.array([[s.getX(), s.getY(), s.getYaw()] for s in states], dtype=np.float64)
    step = np.hypot(np.diff(xyz[:, 0]), np.diff(xyz[:, 1]))
    t = np.concatenate([[0.0], np.cumsum(step)]) / max(speed, 1e-9)
    return np.column_stack([xyz, t])


def solve(
    scenario: Scenario | str,
    planner: str = "RRTConnect",
    space: str = "reeds-shepp",
    time: float = 1.0,
    seed: int = 0,
    simplify_share: float = 0.1,
    resolution_m: float = 0.5,
    interpolation_m: float = 0.1,
    snapshot_times: tuple[float, ...] = (0.1, 0.5, 1.0),
    goal_samples: int = 64,
) -> OmplRun:
    """Runs OMPL's ``planner`` on ``scenario`` in the ``space`` state space for ``time``
    seconds in all (planning + simplification). See the module docs.

    Raises:
        InvalidInputError: unknown planner or space, bad numbers, or OMPL not installed.
    """
    if planner not in OMPL_PLANNERS:
        raise InvalidInputError(f"planner: must be one of {', '.join(OMPL_PLANNERS)}, got {planner!r}")
    if space not in SPACES:
        raise InvalidInputError(f"space: must be one of {', '.join(SPACES)}, got {space!r}")
    for name, v in (("time", time), ("resolution_m", resolution_m), ("interpolation_m", interpolation_m)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise InvalidInputError(f"{name}: must be a positive number, got {v!r}")
    if not (0.0 <= simplify_share < 1.0):
        raise InvalidInputError(f"simplify_share: must be in [0, 1), got {simplify_share!r}")
    ob, og, ou = _modules()
    global _seeded
    if not _seeded:
        ou.setLogLevel(ou.LOG_ERROR)
        ou.RNG.setSeed(int(seed) + 1)  # OMPL refuses seed 0
        _seeded = True

    scn = load_scenario(scenario)
    vehicle, goal = scn.vehicle, scn.goal
    x0, y0, x1, y1 = scn.bounds
    radius = turning_radius(vehicle)
    state_space = getattr(ob, SPACES[space])(radius)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, x0)
    bounds.setHigh(0, x1)
    bounds.setLow(1, y0)
    bounds.setHigh(1, y1)
    state_space.setBounds(bounds)
    extent = state_space.getMaximumExtent()

    checker = _core.FootprintChecker(scn._inner)
    spent = [0.0]
    clock = _time.perf_counter

    def is_valid(state) -> bool:
        t = clock()
        ok = checker.is_valid(state.getX(), state.getY(), state.getYaw())
        spent[0] += clock() - t
        return ok

    si = ob.SpaceInformation(state_space)
    si.setStateValidityChecker(is_valid)
    si.setStateValidityCheckingResolution(resolution_m / extent)
    si.setup()

    rng = np.random.default_rng(seed)
    goals = _goal_poses(checker, goal, goal_samples, rng)
    if not goals:
        raise InvalidInputError(f"{scn.name}: goal: no collision-free pose found in the goal region")
    gx, gy, tol = float(goal["x"]), float(goal["y"]), float(goal["tolerance"])
    heading, heading_tol = goal.get("heading"), float(goal.get("heading_tolerance", math.pi / 4))

    class GoalRegion(ob.GoalSampleableRegion):
        """Our goal region: distance of the rear axle to the goal point; a heading
        outside the tolerance adds a large penalty (never satisfied)."""

        def __init__(self, si_):
            super().__init__(si_)
            self.setThreshold(0.999 * tol)
            self.next = 0

        def distanceGoal(self, s):
            d = math.hypot(s.getX() - gx, s.getY() - gy)
            if heading is not None:
                dth = abs((s.getYaw() - heading + math.pi) % (2 * math.pi) - math.pi)
                if dth > 0.999 * heading_tol:
                    d += 1e6
            return d

        def sampleGoal(self, s):
            x, y, th = goals[self.next % len(goals)]
            self.next += 1
            s.setX(x)
            s.setY(y)
            s.setYaw(th)

        def maxSampleCount(self):
            return len(goals)

    pdef = ob.ProblemDefinition(si)
    start = state_space.allocState()
    start.setX(scn.start[0])
    start.setY(scn.start[1])
    start.setYaw(scn.start[2])
    pdef.addStartState(start)
    goal_region = GoalRegion(si)
    pdef.setGoal(goal_region)
    objective = ob.PathLengthOptimizationObjective(si)
    pdef.setOptimizationObjective(objective)

    p = getattr(og, planner)(si)
    p.setProblemDefinition(pdef)
    p.setup()
    settings: dict[str, Any] = {
        "turning_radius_m": radius,
        "resolution_m": resolution_m,
        "resolution_fraction": resolution_m / extent,
        "interpolation_m": interpolation_m,
        "simplify_share": simplify_share,
        "goal_samples": len(goals),
        "goal_threshold_m": 0.999 * tol,
    }
    for getter in (
        "getRange",
        "getGoalBias",
        "getRewireFactor",
        "getDelayCC",
        "getTreePruning",
        "getSamplesPerBatch",
        "getUseKNearest",
        "getPruning",
        "getIntermediateStates",
    ):
        if hasattr(p, getter):
            settings[getter[3:4].lower() + getter[4:]] = getattr(p, getter)()

    plan_budget = (1.0 - simplify_share) * float(time)
    has_best = hasattr(p, "bestCost")
    checker.reset()
    t0 = clock()
    first: list[float | None] = [None]

    def has_solution() -> bool:
        return (has_best and math.isfinite(p.bestCost().value())) or pdef.hasExactSolution()

    def segment(end: float):
        def stop() -> bool:
            t = clock() - t0
            if first[0] is None and has_solution():
                first[0] = t
                return True
            return t >= end

        return ob.PlannerTerminationCondition(stop)

    def current_path():
        return og.PathGeometric(pdef.getSolutionPath()) if pdef.hasExactSolution() else None

    first_poses = None
    snapshots: dict[float, np.ndarray | None] = {}
    progress: list[tuple[float, float]] = []
    status = "Unknown status"
    ends = sorted({t for t in snapshot_times if t < plan_budget} | {plan_budget})
    stop_early = planner == "RRTConnect"  # not anytime: it returns at its first solution
    speed = float(vehicle.get("speed", 1.0))
    done = False
    for end in ends:
        while not done and clock() - t0 < end:
            status = p.solve(segment(end)).asString()
            t = clock() - t0
            if first[0] is None and pdef.hasExactSolution():
                first[0] = t
            path = current_path()
            progress.append((t, path.length() if path is not None else math.inf))
            if first_poses is None and path is not None:
                first_poses = _path_poses(path, interpolation_m, speed)
            if status in ("Invalid start", "Invalid goal", "Unrecognized goal type", "Crash", "Infeasible"):
                done = True
            if stop_early and path is not None:
                done = True
        t = clock() - t0
        for ts in snapshot_times:
            if ts not in snapshots and (t >= ts or done):
                path = current_path()
                # A planner that stopped early keeps its solution for every later time.
                snapshots[ts] = (
                    _path_poses(path, interpolation_m, speed) if path is not None and (first[0] or 0) <= ts else None
                )
        if done:
            break
    for ts in snapshot_times:
        snapshots.setdefault(ts, None)
    plan_s = clock() - t0

    poses = np.zeros((0, 4))
    simplify_s = 0.0
    path = current_path()
    if path is not None:
        t = clock()
        if simplify_share > 0:
            simplifier = og.PathSimplifier(si, goal_region)
            remaining = max(1e-3, float(time) - (clock() - t0))
            simplifier.simplify(path, remaining)
        simplify_s = clock() - t
        poses = _path_poses(path, interpolation_m, speed)
        # From the end of simplification on, the final solution is the one at hand.
        for ts in snapshot_times:
            if ts >= plan_s + simplify_s:
                snapshots[ts] = poses
    return OmplRun(
        planner=planner,
        space=space,
        seed=seed,
        budget_s=float(time),
        poses=poses,
        status=status,
        plan_s=plan_s,
        simplify_s=simplify_s,
        first_solution_s=first[0],
        first_poses=first_poses,
        snapshots=snapshots,
        progress=progress,
        validity_checks=checker.checks,
        validity_s=spent[0],
        settings=settings,
    )
