"""The viewer in a real browser: Playwright drives Debian's chromium (headless) on
``apapf serve paper-city``. Loads the page, drags the goal, adds obstacles on the
plan, and checks that the plan drawn changes and avoids them (by the independent
shapely check). Saves a screenshot and the measured times as artifacts in
``$APAPF_ARTIFACTS`` (default ``target/artifacts``): the time from a world update to
the replanned plan on screen is measured and reported, not asserted."""

from __future__ import annotations

import json
import math
import os
import shutil
import statistics
import tempfile
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, collisions
from serve_helpers import ServerProcess, need_serve_extra

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
ARTIFACTS = Path(os.environ.get("APAPF_ARTIFACTS") or REPO / "target" / "artifacts")


@pytest.fixture(scope="module")
def browser_page():
    need_serve_extra()
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is not installed (the serve-test extra)")
    if not os.access(CHROMIUM, os.X_OK):
        pytest.skip(f"{CHROMIUM} is missing (./dev test installs Debian's chromium with apt-get)")
    profile = tempfile.mkdtemp(prefix="apapf-chromium-")
    server = ServerProcess("paper-city")
    try:
        with sync_api.sync_playwright() as pw:
            context = pw.chromium.launch_persistent_context(
                profile,
                executable_path=CHROMIUM,
                args=CHROMIUM_ARGS,
                headless=True,
                viewport={"width": 1280, "height": 860},
            )
            try:
                page = context.pages[0] if context.pages else context.new_page()
                yield server, page
            finally:
                context.close()
    finally:
        server.stop()
        shutil.rmtree(profile, ignore_errors=True)


def viewer_state(page) -> dict:
    return page.evaluate(
        """() => { const s = apapfViewer.state; return {
            plan: s.drawnPlan, worldVersion: s.worldVersion, scenario: s.scenario, obstacles: s.obstacles,
            latencies: s.latencies, firstDrawMs: s.firstDrawMs, pending: s.pending.length }; }"""
    )


def wait_drawn_plan(page, version: int, timeout_ms: float = 20000) -> dict:
    """The viewer's state once it has drawn a valid plan made for ``version`` or later."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    try:
        page.wait_for_function(
            """(v) => { const s = apapfViewer.state, p = s.drawnPlan;
                        return p && p.valid && p.world_version >= v && s.pending.length === 0; }""",
            arg=version,
            timeout=timeout_ms,
        )
    except PlaywrightTimeout:
        s = viewer_state(page)
        plan = s["plan"] or {}
        error = page.locator("#error").text_content()
        raise AssertionError(
            f"no valid plan for world version {version} drawn: world {s['worldVersion']}, plan "
            f"{plan.get('status')} for {plan.get('world_version')} (valid {plan.get('valid')}), "
            f"{s['pending']} changes pending, page error {error!r}"
        ) from None
    return viewer_state(page)


def screen(page, x: float, y: float) -> tuple[float, float]:
    box = page.locator("#map").bounding_box()
    sx, sy = page.evaluate("([x, y]) => apapfViewer.toScreen(x, y)", [x, y])
    return box["x"] + sx, box["y"] + sy


def drag(page, start: tuple[float, float], end: tuple[float, float]) -> None:
    page.mouse.move(*start)
    page.mouse.down()
    page.mouse.move(*end, steps=8)
    page.mouse.up()


def pose_on(plan: dict, fraction: float) -> list[float]:
    poses = plan["poses"]
    return poses[int(fraction * (len(poses) - 1))]


def test_viewer_replans_on_screen(browser_page):
    server, page = browser_page
    page.goto(server.url)
    state = wait_drawn_plan(page, 0)
    load_ms = page.evaluate("() => apapfViewer.state.firstDrawMs")
    page_load_ms = page.evaluate("() => performance.getEntriesByType('navigation')[0].loadEventEnd")
    first = state["plan"]
    scenario = state["scenario"]
    assert scenario["name"].startswith("paper-city") and len(state["obstacles"]) > 50

    # Drag the goal onto a point of the plan (a place the car fits): a new task.
    gx, gy, *_ = pose_on(first, 0.7)
    goal = scenario["goal"]
    drag(page, screen(page, goal["x"], goal["y"]), screen(page, gx, gy))
    state = wait_drawn_plan(page, 1)
    moved = state["plan"]
    assert state["worldVersion"] == 1
    assert math.hypot(state["scenario"]["goal"]["x"] - gx, state["scenario"]["goal"]["y"] - gy) < 1.5
    assert moved["poses"] != first["poses"], "the plan drawn did not change after the goal moved"
    end = moved["poses"][-1]
    assert math.hypot(end[0] - gx, end[1] - gy) <= state["scenario"]["goal"]["tolerance"] + 1.0

    # Add obstacles on the plan, one at a time; each time the plan drawn must avoid them.
    page.click("#mode-add")
    page.fill("#radius", "1.5")
    added = []
    for fraction in (0.5, 0.3, 0.65, 0.4, 0.55):
        before = state["plan"]
        cx, cy, *_ = pose_on(before, fraction)
        page.mouse.click(*screen(page, cx, cy))
        version = state["worldVersion"] + 1
        state = wait_drawn_plan(page, version)
        after = state["plan"]
        ours = [o for o in state["obstacles"] if o["type"] == "circle" and o["radius"] == 1.5]
        assert len(ours) == len(added) + 1, "the obstacle clicked was not added"
        added = ours
        assert after["poses"] != before["poses"], "the plan drawn did not change with an obstacle on it"
        poses = np.asarray(after["poses"])
        for o in added:
            clearance = np.hypot(poses[:, 0] - o["center"][0], poses[:, 1] - o["center"][1]) - o["radius"]
            assert clearance.min() > 0, f"the plan drawn runs through obstacle {o['id']}"
    # The independent (shapely) check of the whole footprint along the plan drawn.
    import apapf

    world = apapf.Scenario.from_dict(
        {
            "bounds": {"min": scenario["bounds"][:2], "max": scenario["bounds"][2:]},
            "vehicle": scenario["vehicle"]["name"],
            "start": state["scenario"]["start"],
            "goal": [state["scenario"]["goal"]["x"], state["scenario"]["goal"]["y"]],
            "obstacles": state["obstacles"],
        }
    )
    assert collisions(world, np.asarray(state["plan"]["poses"])) == []

    # The overlay is the field of the plan drawn (its weights, its prior path), fetched
    # again whenever a new plan arrives.
    page.click("#show-field")
    page.wait_for_function(
        "() => { const s = apapfViewer.state; return s.field !== null && s.field.plan_seq === s.planSeq; }",
        timeout=10000,
    )
    assert page.evaluate("() => apapfViewer.state.field.weights") is not None, "the plan's weights, not defaults"
    page.wait_for_timeout(150)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "viewer.png"))

    latencies = [round(x["ms"], 1) for x in state["latencies"] if x["kind"] == "add"]
    report = {
        "page_load_ms": round(page_load_ms, 1),
        "page_load_to_first_plan_ms": round(load_ms, 1),
        "update_to_plan_on_screen_ms": latencies,
        "update_to_plan_on_screen_median_ms": statistics.median(latencies),
        "goal_drag_to_plan_on_screen_ms": [round(x["ms"], 1) for x in state["latencies"] if x["kind"] == "goal"],
    }
    (ARTIFACTS / "viewer-timing.json").write_text(json.dumps(report, indent=1) + "\n")
    print(f"\nviewer timing (paper-city): {report}")
    assert len(latencies) == 5
    assert server.alive()
