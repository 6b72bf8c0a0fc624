"""Planning in the background: start a planner for a budget, keep working (or
driving) meanwhile, and read the best plan so far whenever you like (the anytime
use of APA-APF, paper Fig. 4).

The planner runs on a Rust thread that never holds the GIL, so Python threads,
including the one that started it, run at full speed while it solves.

Example:
    >>> import apapf
    >>> with apapf.AnytimePlanner("trap", planner="apa-apf", seed=1) as planner:
    ...     planner.start(time=0.5)
    ...     result = planner.join()
    >>> result.status
    'reached'
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from types import TracebackType
from typing import Any

import numpy as np

from . import _core
from ._core import InvalidInputError
from .arguments import check_budget, check_int, check_seconds, check_threads
from .inputs import load_scenario
from .result import PlanResult, plan_result
from .scenario import Scenario

__all__ = ["AnytimePlanner"]


class AnytimePlanner:
    """A planner solving on a background thread.

    Args:
        scenario: a :class:`~apapf.Scenario` or anything :func:`~apapf.load_scenario` accepts.
        planner: planner name (see :func:`~apapf.list_planners`); ``apa-apf`` by default.
        seed: seed of every random choice.
        threads: worker threads of planners that parallelise (the genetic algorithm);
            None (default): one per core this process may use.
        prior: APA-APF's prior-path generator (see :func:`apapf.plan`; default ``auto``).

    ``start(time)`` returns at once; ``best()`` gives the best plan so far as a
    :class:`~apapf.PlanResult` (None before the first one), ``progress()`` the named
    progress values; ``stop()`` asks it to finish after its current iteration (one
    generation for APA-APF); ``wait()`` and ``join()`` wait for the end. Starting
    again after the end continues the same search. As a context manager it stops
    and joins the run on exit.

    Raises:
        InvalidInputError (a ValueError): bad scenario, planner, seed or threads; the
            message names the argument.
    """

    def __init__(
        self,
        scenario: Scenario | str,
        planner: str = "apa-apf",
        seed: int = 0,
        threads: int | None = None,
        prior: str = "auto",
    ):
        self.scenario = load_scenario(scenario)
        if not isinstance(planner, str):
            raise InvalidInputError(f"planner: must be a planner name, got {planner!r}")
        self.seed = check_int("seed", seed, 0)
        threads = check_threads("threads", threads)
        self._inner = _core.AnytimePlanner(self.scenario._inner, planner, self.seed, threads, prior)

    @property
    def planner(self) -> str:
        return self._inner.planner

    def start(self, time: float | None = None) -> None:
        """Starts solving for ``time`` seconds (None: until :meth:`stop`); returns at once.

        Raises:
            InvalidInputError: ``time`` is not a positive number up to
                :data:`apapf.MAX_TIME_S`, or None.
            RuntimeError: it is already running.
        """
        self._inner.start(None if time is None else check_budget("time", time))

    def best(self) -> PlanResult | None:
        """The best plan so far, scored by the shared evaluator; None before the first.
        ``timing["solve_s"]`` is the time solved so far. Never waits for the solver."""
        return self._result(self._inner.best())

    def progress(self) -> dict[str, float]:
        """Named progress values after the latest slice (``best cost``, ``generations``,
        ``evaluations``, ``bank size``, ... for APA-APF)."""
        return dict(self._inner.progress())

    def priors(self) -> list[np.ndarray]:
        """The planner's prior paths after its latest slice (``apa-apf``: the bank,
        shortest first, each an ``(M, 2)`` float64 polyline); empty before a start."""
        return self._inner.priors()

    @property
    def running(self) -> bool:
        """True while the background thread is solving."""
        return self._inner.running

    @property
    def elapsed(self) -> float:
        """Seconds since the latest start, as of the latest published state."""
        return self._inner.elapsed

    @property
    def status(self) -> str | None:
        """Status of the planner's latest slice (e.g. ``invalid_start``); None before a start."""
        return self._inner.status

    def update(self, event: Mapping[str, Any]) -> None:
        """Changes the world the planner plans in, running or not (APA-APF only; paper
        section V). ``event`` is an event table of the scenario format without
        ``time`` (docs/scenario-format.md): ``{"action": "add", "id": 7, "type":
        "circle", "center": [x, y], "radius": r}``, ``{"action": "move", "id": 7, "to":
        [x, y]}`` (or a new shape), ``{"action": "remove", "id": 7}``. The planner
        replans at once if it runs (else at its next start); until then ``best()``
        is scored in the new world, so it may read as colliding. Safe to call from any
        thread; updates apply in the order of the calls.

        Raises:
            InvalidInputError (a ValueError): a malformed update, a non-finite number,
                an unknown id (move, remove) or a taken id (add), or a planner that
                does not take updates; the world is unchanged then.
        """
        if not isinstance(event, Mapping):
            raise InvalidInputError(f"update: must be a dict like {{'action': 'remove', 'id': 7}}, got {event!r}")
        try:
            text = json.dumps(dict(event), allow_nan=False)
        except ValueError:
            raise InvalidInputError(f"update: every number must be finite, got {dict(event)!r}") from None
        except TypeError as e:
            raise InvalidInputError(f"update: {e}") from None
        self._inner.update(text)

    @property
    def obstacles(self) -> list[dict[str, Any]]:
        """The current world's obstacles (with every update so far), like :attr:`Scenario.obstacles`."""
        return self._inner.obstacles

    def stop(self) -> None:
        """Asks the planner to finish after its current iteration; returns at once."""
        self._inner.stop()

    def wait(self, timeout: float | None = None) -> bool:
        """Waits up to ``timeout`` seconds (None: no limit) for the end; True if it ended."""
        return self._inner.wait(check_seconds("timeout", timeout, allow_zero=True))

    def join(self) -> PlanResult | None:
        """Waits for the end of the run and returns its best plan (None if there is none).

        Raises:
            RuntimeError: the planner failed with an internal error (a bug in apapf).
        """
        return self._result(self._inner.join())

    def _result(self, raw: dict[str, Any] | None) -> PlanResult | None:
        if raw is None:
            return None
        timing = {"solve_s": float(raw["solve_s"]), "evaluate_s": float(raw["evaluate_s"])}
        return plan_result(raw, self.seed, dict(raw["metrics"]), timing)

    def __enter__(self) -> AnytimePlanner:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.stop()
        if exc_type is None:
            self._inner.join()
        else:
            # Do not hide the original exception behind a second one.
            self._inner.wait(None)

    def __repr__(self) -> str:
        return (
            f"AnytimePlanner(scenario={self.scenario.name!r}, planner={self.planner!r}, "
            f"seed={self.seed}, running={self.running})"
        )
