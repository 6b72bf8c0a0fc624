"""`apapf demo`: runs end to end, writes every file, and its summary states the
numbers of the run (parsed back from summary.md and compared with results.json)."""

from __future__ import annotations

import json
import math

import pytest
from conftest import is_png, run_cli

from apapf.demo import COLUMNS, RUNS


def _cell(text: str):
    if text in ("yes", "no"):
        return text == "yes"
    if text == "n/a":
        return None
    try:
        return float(text)
    except ValueError:
        return text


@pytest.fixture(scope="module")
def demo_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    r = run_cli("demo", "--out", str(out), "--budget", "1")
    assert r.returncode == 0, r.stderr
    return out


def test_demo_writes_every_file(demo_out):
    for name in ("naive.png", "rrt.png", "apa_apf.png", "overview.png", "convergence.png", "drive.png"):
        assert is_png(demo_out / name), name
    assert (demo_out / "drive.gif").read_bytes()[:4] == b"GIF8"
    assert json.loads((demo_out / "sim.json").read_text())["status"] in ("reached", "timeout")
    for name in ("summary.md", "index.html", "results.json"):
        assert (demo_out / name).stat().st_size > 0, name
    assert not [p.name for p in demo_out.iterdir() if p.name.startswith(".")], "temporary files left behind"


def test_summary_table_matches_results(demo_out):
    results = json.loads((demo_out / "results.json").read_text())
    text = (demo_out / "summary.md").read_text()
    rows = {}
    for line in text.splitlines():
        if line.startswith("| ") and not line.startswith("| run"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            rows[cells[0]] = cells[1:]
    assert set(rows) == {label for _, label in RUNS}
    for key, label in RUNS:
        run = results["runs"][key]
        for (col, _), text_value in zip(COLUMNS, rows[label]):
            got, want = _cell(text_value), run[col]
            if isinstance(want, float):
                assert math.isclose(got, want, rel_tol=1e-3, abs_tol=1e-4), f"{label} {col}: {got} vs {want}"
            else:
                assert got == want, f"{label} {col}: {got!r} vs {want!r}"
    fv = results["runs"]["apa_apf"]["first_valid_plan_s"]
    assert f"first valid plan: {float(fv):.4g} s" in text
    drive = results["drive"]
    assert f"the car drove {float(drive['distance_m']):.4g} m" in text
    for r in drive["replans"]:
        assert f"after {float(r['latency_ms']):.4g} ms ({r['method']})" in text
    html = (demo_out / "index.html").read_text()
    for name in ("overview.png", "convergence.png", "naive.png"):
        assert f'src="{name}"' in html
    assert results["runs"]["naive"]["status"] in html


def test_demo_story_is_the_papers(demo_out):
    # The point of the demo: naive APF is caught, APA-APF reaches the goal with a drivable plan.
    runs = json.loads((demo_out / "results.json").read_text())["runs"]
    assert runs["naive"]["status"] in ("local_minimum", "collision")
    assert runs["apa_apf"]["status"] == "reached" and runs["apa_apf"]["drivable"] is True
    assert runs["apa_apf"]["first_valid_plan_s"] <= runs["apa_apf"]["solve_s"]
    drive = json.loads((demo_out / "results.json").read_text())["drive"]
    assert drive["status"] != "collision"
    assert drive["replans"] and all(r["valid"] for r in drive["replans"]), "the car that appears is answered"


def test_regression_a_path_rrt_found_but_the_car_cannot_drive_is_not_called_no_path(demo_out):
    # The story said "RRT did not find a prior path" when RRT's path was only undrivable.
    from apapf import demo

    results = json.loads((demo_out / "results.json").read_text())
    results["runs"]["rrt"].update(status="not_drivable", length=636.75, solve_s=0.2, drivable=False)
    story = " ".join(demo._story(results))
    assert "RRT found a geometric path of 636.8 m in 0.2 s that the car cannot drive" in story
    assert "did not find" not in story
    results["runs"]["rrt"].update(status="timeout", length=None)
    assert "RRT did not find a prior path" in " ".join(demo._story(results))


def test_demo_bad_input_exits_1(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = run_cli("demo", "--out", str(blocker))
    assert r.returncode == 1 and "error" in r.stderr
    r = run_cli("demo", "--out", str(tmp_path / "d"), "--budget", "-1")
    assert r.returncode == 1
