"""One viewer session: a running :class:`apapf.AnytimePlanner`, the world changes the
page (or a script) sends it, and the frames the page draws.

Versions: every accepted change (a world update or a new task) increments
``world_version``. A plan carries the version it was made for: the newest world
version in which the shared evaluator found it valid (a plan never valid carries the
version it appeared in). While the world has changed under a plan that is no longer
valid, the plan's ``world_version`` is older than the session's and its status reads
``replanning`` until the planner publishes a plan for the new world.

A watcher thread polls the planner every ``poll_s`` seconds (it never waits for the
solver: reading the best plan is a pointer copy in the core), publishes a new frame
when the plan, the world or the progress changed, and wakes whoever waits for one.
"""

from __future__ import annotations

import collections
import contextlib
import math
import threading
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from .. import sample_field as apapf_sample_field
from .._core import InvalidInputError
from ..anytime import AnytimePlanner
from ..result import json_safe
from ..scenario import Scenario

__all__ = ["RequestError", "Session"]

#: Most obstacles the world may hold; adds beyond are refused.
MAX_OBSTACLES = 20_000
#: Samples of the best cost kept for the cost-over-time chart.
HISTORY_LENGTH = 2000
#: Largest id a page can hold exactly (JavaScript's safe integers).
MAX_ID = 2**53 - 1


class RequestError(InvalidInputError):
    """A change a client sent that the session refuses; ``field`` names the culprit."""

    def __init__(self, field: str, message: str):
        super().__init__(f"{field}: {message}")
        self.field = field
        self.reason = message


def field_of(error: Exception, default: str = "body") -> str:
    """The field an error message of the core names: ``update.id: ...`` -> ``id``,
    ``update: radius: ...`` -> ``radius``."""
    if isinstance(error, RequestError):
        return error.field
    text = str(error)
    for prefix in ("update.", "update: "):
        if text.startswith(prefix):
            text = text[len(prefix) :]
            break
    head = text.split(":", 1)[0].strip() if ":" in text else ""
    return head if head and " " not in head else default


def _round(a: np.ndarray, digits: int) -> list:
    return np.round(a, digits).tolist()


def _poses_json(poses: np.ndarray) -> list[list[float]]:
    """Poses for the page: 0.1 mm, 1e-4 rad, 1 ms."""
    if len(poses) == 0:
        return []
    p = np.asarray(poses, dtype=np.float64)
    out = np.column_stack([np.round(p[:, :2], 4), np.round(p[:, 2], 4), np.round(p[:, 3], 3)])
    return out.tolist()


class Session:
    """A planner running for the viewer; thread-safe.

    Args:
        scenario: the scenario (world + task) to start with.
        planner: planner name. Planners that take world updates (apa-apf) get them
            while they run; the others are rebuilt on the changed world.
        seed, threads: as for :class:`apapf.AnytimePlanner`.
        recorder: an :class:`apapf.mcap_export.McapRecorder` that gets the session's
            map, obstacles, prior paths, plans and start poses; closed by :meth:`close`.
        poll_s: how often the watcher reads the planner.
    """

    def __init__(
        self,
        scenario: Scenario,
        planner: str = "apa-apf",
        seed: int = 0,
        threads: int = 1,
        recorder: Any = None,
        poll_s: float = 0.01,
    ):
        self._base = scenario
        self._planner_name = planner
        self._seed, self._threads = seed, threads
        self._recorder = recorder
        self._poll_s = poll_s
        self._lock = threading.RLock()
        self._changed = threading.Condition(threading.Lock())
        self._listeners: list[Callable[[], None]] = []
        x0, y0, x1, y1 = scenario.bounds
        diagonal = math.hypot(x1 - x0, y1 - y0)
        #: Numbers beyond this are no place or size in this world.
        self.number_limit = 10.0 * diagonal + max(abs(x0), abs(y0), abs(x1), abs(y1))
        self._started_at = time.monotonic()
        self._version = 0
        self._task_version = 0
        self._seq = 0
        self._frame: dict[str, Any] = {}
        self._plan_key: Any = None
        self._plan: dict[str, Any] | None = None
        #: The field (weights, prior path) the plan on screen was made in, if it has one.
        self._plan_field: dict[str, Any] | None = None
        self._plan_seq = 0
        self._plan_versions: dict[Any, tuple[int, bool]] = {}
        self._priors: list[list[list[float]]] = []
        self._priors_seq = 0
        self._history: collections.deque = collections.deque(maxlen=HISTORY_LENGTH)
        self._scenario = scenario
        self._planner, self._keeper = self._build(scenario)
        self._obstacles = self._keeper.obstacles
        self._next_id = max((int(o["id"]) for o in self._obstacles), default=-1) + 1
        self._field_cache: tuple[Any, dict[str, Any]] | None = None
        self._stop = threading.Event()
        self._watcher: threading.Thread | None = None
        self._record_map_at = -math.inf

    # --- life -----------------------------------------------------------------

    def start(self) -> None:
        """Starts the planner (until :meth:`close`) and the watcher thread."""
        with self._lock:
            self._planner.start(None)
            self._record_world(force_map=True)
            self._record_task()
        self._watcher = threading.Thread(target=self._watch, name="apapf-serve-watcher", daemon=True)
        self._watcher.start()

    def close(self, wait: bool = True) -> None:
        """Stops the planner and the watcher; closes the recording (the file is put in
        place). ``wait``: also wait for the planner to end its iteration (a process about
        to exit need not)."""
        self._stop.set()
        if self._watcher is not None:
            self._watcher.join(timeout=5)
        with self._lock:
            self._planner.stop()
            if wait:
                self._planner.wait(5)
            if self._recorder is not None:
                self._recorder.close()
                self._recorder = None
        self._notify()

    # --- changes --------------------------------------------------------------

    def update(self, event: Any) -> dict[str, Any]:
        """Applies a world update (the event JSON of :meth:`AnytimePlanner.update`;
        ``add`` without ``id`` gets the next free id). Returns ``{"world_version", "id"}``.

        Raises:
            RequestError / InvalidInputError: a malformed or refused update; the world
                is unchanged then.
        """
        if not isinstance(event, Mapping):
            raise RequestError("body", f"expected an object like {{'action': 'remove', 'id': 7}}, got {_kind(event)}")
        event = dict(event)
        action = event.get("action")
        if action not in ("add", "move", "remove"):
            raise RequestError("action", f"expected one of add, move, remove, got {_short(action)}")
        self._check_numbers(event, "")
        with self._lock:
            if action == "add":
                if "id" not in event:
                    event["id"] = self._next_id
                if len(self._obstacles) >= MAX_OBSTACLES:
                    raise RequestError("action", f"the world holds {MAX_OBSTACLES} obstacles, the most it may")
            oid = event.get("id")
            if isinstance(oid, bool) or not isinstance(oid, int) or not 0 <= oid <= MAX_ID:
                raise RequestError("id", f"expected an integer from 0 to {MAX_ID}, got {_short(oid)}")
            self._keeper.update(event)
            if self._keeper is not self._planner:
                self._rebuild(self._scenario_now())
            self._version += 1
            self._obstacles = self._keeper.obstacles
            self._next_id = max(self._next_id, oid + 1)
            self._field_cache = None
            if not self._planner.running:
                # A run that ended (e.g. a start inside an obstacle) starts again in the new world.
                self._restart()
            self._record_world()
            version = self._version
        self._publish()
        return {"world_version": version, "id": oid}

    def task(self, body: Any) -> dict[str, Any]:
        """A new task ``{"start": [x, y, theta], "goal": [x, y] | [x, y, heading]}``
        (either may be left out) in the current world: the planner starts afresh.
        Returns ``{"world_version"}``."""
        if not isinstance(body, Mapping):
            raise RequestError("body", f"expected an object with start and/or goal, got {_kind(body)}")
        unknown = sorted(set(body) - {"start", "goal"})
        if unknown:
            raise RequestError(unknown[0], "unknown field (expected start, goal)")
        if "start" not in body and "goal" not in body:
            raise RequestError("body", "expected start and/or goal")
        start = self._pose_field(body, "start", (3,)) if "start" in body else None
        goal = self._pose_field(body, "goal", (2, 3)) if "goal" in body else None
        with self._lock:
            scenario = self._scenario_now().with_task(start=start, goal=goal)
            old = self._planner
            self._scenario = scenario
            self._rebuild(scenario)
            old.stop()
            self._version += 1
            self._task_version = self._version
            self._field_cache = None
            self._plan_key = None
            self._plan = None
            self._plan_field = None
            self._plan_seq += 1
            self._plan_versions.clear()
            self._history.clear()
            self._record_task()
            version = self._version
        self._publish()
        return {"world_version": version}

    # --- reading --------------------------------------------------------------

    def state(self) -> dict[str, Any]:
        """The whole state: scenario, obstacles, plan, versions, progress, prior paths,
        cost history (what ``GET /api/state`` returns)."""
        with self._lock:
            frame = dict(self._frame) if self._frame else self._make_frame()
            frame["plan"] = self._plan
            frame["obstacles"] = self._obstacles
            frame["scenario"] = self._scenario_info()
            frame["priors"] = self._priors
            frame["history"] = list(self._history)
            return frame

    @property
    def world_version(self) -> int:
        return self._version

    @property
    def plan_field(self) -> dict[str, Any] | None:
        """The field (weights, prior path; :attr:`apapf.PlanResult.field`) the plan on
        screen was made in; None before a plan or for planners without one."""
        with self._lock:
            return self._plan_field

    def frame(self) -> tuple[int, dict[str, Any]]:
        """The latest frame and its sequence number (frames without obstacles)."""
        with self._lock:
            return self._seq, self._frame

    def stream_extras(self, seen: dict[str, int]) -> dict[str, Any]:
        """What a stream client has not had yet: ``obstacles`` and ``scenario`` after
        a world change, ``priors`` after the bank changed; ``seen`` is updated."""
        out: dict[str, Any] = {}
        with self._lock:
            if seen.get("world") != self._version:
                out["obstacles"] = self._obstacles
                out["scenario"] = self._scenario_info()
                seen["world"] = self._version
            if seen.get("task") != self._task_version:
                out["history"] = list(self._history)
                seen["task"] = self._task_version
            if seen.get("plan") != self._plan_seq:
                out["plan"] = self._plan
                seen["plan"] = self._plan_seq
            if seen.get("priors") != self._priors_seq:
                out["priors"] = self._priors
                seen["priors"] = self._priors_seq
        return out

    def subscribe(self, wake: Callable[[], None]) -> Callable[[], None]:
        """Calls ``wake()`` (from the watcher thread) after every new frame; returns
        the function that unsubscribes."""
        with self._changed:
            self._listeners.append(wake)

        def unsubscribe() -> None:
            with self._changed:
                if wake in self._listeners:
                    self._listeners.remove(wake)

        return unsubscribe

    def wait_frame(self, after: int, timeout: float) -> int:
        """Waits up to ``timeout`` seconds for a frame newer than ``after``; returns the latest sequence number."""
        deadline = time.monotonic() + timeout
        with self._changed:
            while self._seq <= after and not self._stop.is_set():
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                self._changed.wait(left)
            return self._seq

    def field(self, n: int = 40) -> dict[str, Any]:
        """The force field on an ``n`` x ``n`` grid (at most 120) in the current world,
        with the weights and prior path the plan on screen was made with (the GA's
        current best; the default weights and the shortest bank path before a plan or
        for planners without a field): ``xs``, ``ys``, ``force`` (attractive + repulsive
        + directive), ``free`` (the car fits there heading +x), ``plan_seq`` (the plan
        it is for), ``weights`` (``directive``, ``repulsive`` mean / min / max, or None
        for the defaults)."""
        if isinstance(n, bool) or not isinstance(n, int) or not 2 <= n <= 120:
            raise RequestError("n", f"expected an integer from 2 to 120, got {_short(n)}")
        with self._lock:
            plan_field = self._plan_field
            key = (self._version, n, self._plan_seq if plan_field is not None else -len(self._priors))
            if self._field_cache is not None and self._field_cache[0] == key:
                return self._field_cache[1]
            scenario = self._scenario_now()
            plan_seq = self._plan_seq
            prior = next((np.asarray(p, dtype=np.float64) for p in self._priors if len(p) > 2), None)
        if plan_field is not None:
            f = apapf_sample_field(scenario, n, n, field=plan_field)
            betas = list(plan_field["repulsive"].values()) or [plan_field["default_repulsive"]]
            weights = {
                "directive": plan_field["directive"],
                "repulsive_mean": float(np.mean(betas)),
                "repulsive_min": float(np.min(betas)),
                "repulsive_max": float(np.max(betas)),
            }
        else:
            f = apapf_sample_field(scenario, n, n, prior=prior)
            weights = None
        force = f["attractive"] + f["repulsive"] + f["directive"]
        out = {
            "world_version": key[0],
            "plan_seq": plan_seq,
            "weights": json_safe(weights),
            "xs": _round(f["xs"], 3),
            "ys": _round(f["ys"], 3),
            "force": json_safe(_round(force, 4)),
            "free": f["free"].tolist(),
        }
        with self._lock:
            self._field_cache = (key, out)
        return out

    # --- inside ---------------------------------------------------------------

    def _build(self, scenario: Scenario) -> tuple[AnytimePlanner, Any]:
        planner = AnytimePlanner(scenario, planner=self._planner_name, seed=self._seed, threads=self._threads)
        if self._takes_updates(planner):
            return planner, planner
        # Planners without world updates: an idle apa-apf planner keeps the world (the
        # core checks and applies the updates), and the planner is rebuilt on it.
        return planner, AnytimePlanner(scenario, planner="apa-apf", seed=self._seed)

    @staticmethod
    def _takes_updates(planner: AnytimePlanner) -> bool:
        return planner.planner == "apa-apf"

    def _rebuild(self, scenario: Scenario) -> None:
        """A fresh planner on ``scenario`` (which holds the current world), started."""
        old = self._planner
        old.stop()
        planner = AnytimePlanner(scenario, planner=self._planner_name, seed=self._seed, threads=self._threads)
        if self._takes_updates(planner):
            self._keeper = planner
        self._planner = planner
        # Its plans are new, even where they repeat an old planner's.
        self._plan_versions.clear()
        planner.start(None)
        self._obstacles = self._keeper.obstacles

    def _restart(self) -> None:
        # RuntimeError: another thread restarted it meanwhile.
        with contextlib.suppress(RuntimeError):
            self._planner.start(None)

    def _scenario_now(self) -> Scenario:
        """The current task in the current world, as a scenario."""
        doc = self._scenario.to_dict()
        doc["obstacles"] = self._keeper.obstacles
        return Scenario.from_dict(doc, origin="the viewer's world")

    def _scenario_info(self) -> dict[str, Any]:
        s = self._scenario
        return {
            "name": s.name,
            "bounds": list(s.bounds),
            "start": list(s.start),
            "goal": s.goal,
            "vehicle": s.vehicle,
            "planner": self._planner_name,
        }

    def _pose_field(self, body: Mapping[str, Any], name: str, sizes: tuple[int, ...]) -> tuple[float, ...]:
        v = body[name]
        shape = " or ".join({2: "[x, y]", 3: "[x, y, theta]"}[n] for n in sizes)
        if not isinstance(v, (list, tuple)) or len(v) not in sizes:
            raise RequestError(name, f"expected {shape}, got {_short(v)}")
        out = []
        for i, x in enumerate(v):
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                raise RequestError(f"{name}[{i}]", f"expected a finite number, got {_short(x)}")
            out.append(float(x))
        x0, y0, x1, y1 = self._base.bounds
        if not (x0 <= out[0] <= x1 and y0 <= out[1] <= y1):
            raise RequestError(name, f"({out[0]:g}, {out[1]:g}) is outside the bounds {x0:g}..{x1:g} x {y0:g}..{y1:g}")
        if len(out) == 3 and abs(out[2]) > 1e3:
            raise RequestError(f"{name}[2]", f"a heading in radians, got {out[2]:g}")
        return tuple(out)

    def _check_numbers(self, value: Any, path: str) -> None:
        """Every number finite and within :attr:`number_limit` (ids apart)."""
        if isinstance(value, Mapping):
            for k, v in value.items():
                if k != "id":
                    self._check_numbers(v, f"{path}.{k}" if path else str(k))
        elif isinstance(value, (list, tuple)):
            if len(value) > 100_000:
                raise RequestError(path or "body", f"at most 100000 entries, got {len(value)}")
            for i, v in enumerate(value):
                self._check_numbers(v, f"{path}[{i}]")
        elif (
            isinstance(value, (int, float))
            and not isinstance(value, bool)
            and (not math.isfinite(value) or abs(value) > self.number_limit)
        ):
            limit = self.number_limit
            raise RequestError(path or "body", f"expected a finite number within +-{limit:g}, got {_short(value)}")

    def _notify(self) -> None:
        with self._changed:
            listeners = list(self._listeners)
            self._changed.notify_all()
        for wake in listeners:
            with contextlib.suppress(Exception):  # a listener whose loop has closed
                wake()

    def _make_frame(self) -> dict[str, Any]:
        """The frame for the planner's state now (under the lock); a changed plan goes
        to ``self._plan`` (and bumps ``self._plan_seq``)."""
        planner = self._planner
        best = planner.best()
        progress = planner.progress()
        if best is not None:
            key = (len(best.poses), hash(best.poses.tobytes()))
            valid = bool(best.metrics.get("valid"))
            # (the version it was made for, whether it was ever valid)
            if valid:
                self._plan_versions[key] = (self._version, True)
            else:
                self._plan_versions.setdefault(key, (self._version, False))
            made_for, was_valid = self._plan_versions[key]
            status = best.status
            if was_valid and not valid:
                status = "replanning"
            plan_key = (key, made_for, status, valid)
            if plan_key != self._plan_key:
                self._plan_key = plan_key
                self._plan_seq += 1
                self._plan_field = best.field
                self._plan = {
                    "status": status,
                    "planner_status": best.status,
                    "valid": valid,
                    "world_version": made_for,
                    "poses": _poses_json(best.poses),
                    "metrics": json_safe({k: v for k, v in best.metrics.items() if k != "objectives"}),
                    "status_location": None if best.status_location is None else list(best.status_location),
                }
            if len(self._plan_versions) > 256:
                self._plan_versions = {key: (made_for, was_valid)}
        return {
            "seq": self._seq,
            "world_version": self._version,
            "task_version": self._task_version,
            "plan_seq": self._plan_seq,
            "progress": json_safe(progress),
            "running": planner.running,
            "status": planner.status,
            "elapsed": round(time.monotonic() - self._started_at, 3),
            "cost": None,
        }

    def _publish(self) -> None:
        """A new frame now (after a change)."""
        with self._lock:
            self._seq += 1
            self._frame = self._make_frame()
        self._notify()

    def _watch(self) -> None:
        tick = 0
        last_progress: Any = None
        last_cost_t = last_published = -math.inf
        while not self._stop.wait(self._poll_s):
            tick += 1
            try:
                with self._lock:
                    before = (self._plan_seq, self._version)
                    frame = self._make_frame()
                    now = frame["elapsed"]
                    cost = frame["progress"].get("best cost")
                    changed = (self._plan_seq, self._version) != before
                    if cost is not None and (changed or now - last_cost_t >= 0.25):
                        self._history.append([now, cost])
                        frame["cost"] = [now, cost]
                        last_cost_t = now
                    if tick % 5 == 0 or changed:
                        self._refresh_priors(now)
                    progress = (frame["progress"], frame["running"])
                    # Progress alone is published at most ten times a second.
                    if changed or (progress != last_progress and now - last_published >= 0.1):
                        self._seq += 1
                        frame["seq"] = self._seq
                        self._frame = frame
                        last_progress, last_published = progress, now
                        if changed and self._plan is not None and self._recorder is not None:
                            self._recorder.plan(np.asarray(self._plan["poses"]).reshape(-1, 4), now)
                    else:
                        continue
                self._notify()
            except Exception as e:  # keep watching; a failed read is reported in the frame
                with self._lock:
                    self._frame = dict(self._frame, error=f"{type(e).__name__}: {e}")

    def _refresh_priors(self, now: float) -> None:
        priors = [np.round(p, 3).tolist() for p in self._planner.priors()]
        if priors != self._priors:
            self._priors = priors
            self._priors_seq += 1
            if self._recorder is not None:
                self._recorder.prior_paths(priors, now)

    def _record_world(self, force_map: bool = False) -> None:
        if self._recorder is None:
            return
        now = time.monotonic() - self._started_at
        self._recorder.obstacles(self._obstacles, now)
        # The raster of a big world is large: at most one /map a second.
        if force_map or now - self._record_map_at >= 1.0:
            self._recorder.map(self._scenario_now(), now)
            self._record_map_at = now

    def _record_task(self) -> None:
        if self._recorder is None:
            return
        now = time.monotonic() - self._started_at
        x, y, theta = self._scenario.start
        self._recorder.vehicle(x, y, theta, now)


def _kind(v: Any) -> str:
    return {dict: "an object", list: "an array", str: "a string"}.get(type(v), type(v).__name__)


def _short(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."
