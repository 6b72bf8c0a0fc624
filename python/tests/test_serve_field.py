"""The viewer's force-field overlay is the field of the plan on screen: the weights the
genetic algorithm tuned and the prior path that plan followed, not the defaults."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import pytest
from serve_helpers import need_serve_extra

import apapf


def _wait_field(session, ok: Callable[[dict], bool], timeout: float = 60.0) -> dict:
    """The field of the plan on screen once ``ok(field)`` holds for it (and the plan is valid)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        plan, field = session.state()["plan"], session.plan_field
        if plan is not None and plan["valid"] and field is not None and ok(field):
            return field
        time.sleep(0.05)
    pytest.fail("no such plan in time")


def _weights(field: dict) -> tuple:
    return field["directive"], sorted(field["repulsive"].items())


def _overlay_of(scenario, field: dict, n: int) -> np.ndarray:
    f = apapf.sample_field(scenario, n, n, field=field)
    return np.round(f["attractive"] + f["repulsive"] + f["directive"], 4)


def test_the_overlay_is_the_field_of_the_plan_on_screen_and_follows_its_weights():
    need_serve_extra()
    from apapf.serve.session import Session

    trap = apapf.load_scenario("trap")
    session = Session(trap, seed=1)
    session.start()
    try:
        first = _wait_field(session, lambda f: True)
        overlay = session.field(12)
        if _weights(session.plan_field) == _weights(first):  # else a newer plan came meanwhile
            assert np.allclose(np.array(overlay["force"], dtype=float), _overlay_of(trap, first, 12))
            assert overlay["weights"]["directive"] == first["directive"]
        # The genetic algorithm finds other weights: the overlay is then drawn with those.
        tuned = _wait_field(session, lambda f: _weights(f) != _weights(first))
        overlay = session.field(12)
        if _weights(session.plan_field) == _weights(tuned):
            assert np.allclose(np.array(overlay["force"], dtype=float), _overlay_of(trap, tuned, 12))
            assert overlay["weights"]["directive"] == tuned["directive"]
        assert not np.allclose(np.array(overlay["force"], dtype=float), _overlay_of(trap, first, 12))
    finally:
        session.close()
