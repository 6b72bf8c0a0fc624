"""Checks of the arguments the Python API takes, shared by its modules: each
raises :class:`apapf.InvalidInputError` naming the argument and the reason."""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from ._core import MAX_TIME_S, InvalidInputError

__all__ = [
    "MAX_TIME_S",
    "available_cores",
    "check_budget",
    "check_int",
    "check_number",
    "check_seconds",
    "check_threads",
]


def check_number(name: str, value: Any, *, positive: bool = False) -> float:
    """``value`` as a finite float (``positive``: and > 0)."""
    try:
        f = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name}: must be a number, got {value!r}") from None
    if not math.isfinite(f) or (positive and f <= 0):
        raise InvalidInputError(f"{name}: must be a {'positive' if positive else 'finite'} number, got {value!r}")
    return f


def check_int(name: str, value: Any, minimum: int) -> int:
    """``value`` as an int >= ``minimum`` (bools are refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or int(value) < minimum:
        raise InvalidInputError(f"{name}: must be an integer >= {minimum}, got {value!r}")
    return int(value)


def available_cores() -> int:
    """Cores this process may run on (its CPU affinity where the OS tells it), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def check_threads(name: str, value: Any) -> int:
    """Worker threads: an int >= 1, or None for one per available core. The plan does
    not depend on the count (each individual of the GA has its own random stream)."""
    return available_cores() if value is None else check_int(name, value, 1)


def check_budget(name: str, value: Any) -> float:
    """A time budget: a positive number of seconds (not a bool), at most :data:`MAX_TIME_S`."""
    if isinstance(value, bool):
        raise InvalidInputError(f"{name}: must be a number of seconds, got {value!r}")
    seconds = check_number(name, value, positive=True)
    if seconds > MAX_TIME_S:
        raise InvalidInputError(f"{name}: at most {MAX_TIME_S:g} seconds, got {value!r}")
    return seconds


def check_seconds(name: str, value: Any, *, allow_zero: bool) -> float | None:
    """None, or a non-negative (``allow_zero``) / positive number of seconds."""
    if value is None:
        return None
    if isinstance(value, bool):
        raise InvalidInputError(f"{name}: must be a number of seconds or None, got {value!r}")
    try:
        seconds = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name}: must be a number of seconds or None, got {value!r}") from None
    if not math.isfinite(seconds) or seconds < 0 or (seconds == 0 and not allow_zero):
        bound = "non-negative" if allow_zero else "positive"
        raise InvalidInputError(f"{name}: must be a {bound} number of seconds or None, got {value!r}")
    return seconds


#: Help of every ``--prior`` option (plan, batch, sim, bench peers, the experiments).
PRIOR_HELP = (
    "APA-APF's prior-path generator: auto (grid when the clearance map keeps cells of at most half a vehicle "
    "width within its memory budget, else rrt-connect), grid (routes on the clearance map), rrt (the paper's "
    "RRT with elliptic limits), rrt-connect"
)


def add_prior_option(parser: Any, default: str = "auto") -> None:
    """Adds ``--prior`` (APA-APF's prior-path generator) with ``default``."""
    from . import PRIOR_KINDS

    parser.add_argument("--prior", choices=PRIOR_KINDS, default=default, help=f"{PRIOR_HELP} (default {default})")
