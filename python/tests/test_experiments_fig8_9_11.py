"""apapf experiment fig8 / fig9 / fig11 with tiny budgets: files, headers, row
counts, values the code guarantees, exit codes."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest

import apapf
from apapf import _core
from apapf.cli import main

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def read_csv(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with open(path, newline="") as f:
        r = csv.DictReader(f)
        return list(r.fieldnames or []), list(r)


def is_png(path: Path) -> bool:
    return path.is_file() and path.read_bytes()[:8] == PNG_MAGIC


def num(s: str) -> float:
    return float(s) if s != "" else math.nan


def test_fig8_writes_six_panels_and_a_row_per_result(tmp_path):
    assert main(["experiment", "fig8", "--out", str(tmp_path), "--time", "0.5", "--grid", "12"]) == 0
    assert is_png(tmp_path / "fig8.png")
    for p in "abcdef":
        assert is_png(tmp_path / f"fig8{p}.png"), p
    header, rows = read_csv(tmp_path / "fig8.csv")
    assert header == ["panel", "status", "length", "min_clearance", "smoothness", "cost"]
    by_panel = {r["panel"]: r for r in rows}
    assert sorted(by_panel) == ["c", "d", "e", "f"]
    # The trap catches naive APF (Fig. 8c); APA-APF reaches the goal (Fig. 8f).
    assert by_panel["c"]["status"] == "local_minimum"
    assert by_panel["f"]["status"] == "reached"
    for r in rows:
        for k in ("length", "min_clearance", "smoothness", "cost"):
            assert math.isfinite(num(r[k])), (r["panel"], k)
    # Simplification only shortens (Fig. 8d -> 8e).
    assert num(by_panel["e"]["length"]) <= num(by_panel["d"]["length"]) + 1e-6
    assert num(by_panel["f"]["min_clearance"]) > 0


def test_fig9_rows_per_scenario_and_seed(tmp_path):
    assert (
        main(["experiment", "fig9", "--out", str(tmp_path), "--seeds", "1", "--distances", "3", "--max-time", "5"]) == 0
    )
    assert is_png(tmp_path / "fig9.png")
    header, rows = read_csv(tmp_path / "fig9.csv")
    assert header == ["scenario", "distance_m", "rrt_ms", "apa_apf_ms"]
    assert len(rows) == 3
    d = [num(r["distance_m"]) for r in rows]
    assert d == sorted(d) and d[0] >= 49.0 and len(set(r["scenario"] for r in rows)) == 3
    scn = apapf.load_scenario("paper-city")
    far = math.dist(scn.start[:2], (scn.goal["x"], scn.goal["y"]))
    assert d[-1] == pytest.approx(far, abs=1e-3)
    for r in rows:  # exit code 0 means every run found a plan
        assert num(r["rrt_ms"]) > 0 and num(r["apa_apf_ms"]) > 0


def test_fig11_rows_per_method_seed_and_time(tmp_path):
    assert main(["experiment", "fig11", "--out", str(tmp_path), "--seeds", "0", "--time", "0.5", "--samples", "5"]) == 0
    assert is_png(tmp_path / "fig11.png")
    header, rows = read_csv(tmp_path / "fig11.csv")
    assert header == ["method", "seed", "time_s", "cost", "length", "safety", "smoothness"]
    assert len(rows) == 3 * 5
    assert {r["method"] for r in rows} == {"apa-apf", "naive-apf", "rrt"}
    apa = [r for r in rows if r["method"] == "apa-apf"]
    assert [num(r["time_s"]) for r in apa] == pytest.approx([0.1, 0.2, 0.3, 0.4, 0.5])
    costs = [num(r["cost"]) for r in apa]
    # Exit 0 means APA-APF has a valid plan at the end; the anytime cost never rises.
    assert math.isfinite(costs[-1])
    finite = [c for c in costs if math.isfinite(c)]
    assert all(b <= a + 1e-12 for a, b in zip(finite, finite[1:]))
    for r in rows:
        if r["cost"] != "":
            parts = [num(r[k]) for k in ("length", "safety", "smoothness")]
            assert num(r["cost"]) == pytest.approx(sum(parts), rel=1e-4), r
    naive = {r["cost"] for r in rows if r["method"] == "naive-apf"}
    assert len(naive) == 1, "naive APF is deterministic: one constant cost (or none)"


def test_bad_arguments_exit_1(tmp_path, capsys):
    assert main(["experiment", "fig11", "--out", str(tmp_path), "--seeds", "a,b"]) == 1
    assert "--seeds" in capsys.readouterr().err
    assert main(["experiment", "fig9", "--out", str(tmp_path), "--max-time", "0"]) == 1


def test_sample_anytime_binding_reads_rrt_at_each_time():
    scn = apapf.load_scenario("trap")
    samples = _core.sample_anytime(scn._inner, "rrt", [0.0, 0.05, 0.1], 1)
    assert [s["time_s"] for s in samples] == [0.0, 0.05, 0.1]
    assert all(s["elapsed_s"] >= s["time_s"] for s in samples)
    # A geometric path: its status is the validity checker's verdict for the car.
    assert samples[-1]["status"] in {"reached", "collision", "not_drivable"}
    assert samples[-1]["poses"].shape[0] >= 2 and samples[-1]["poses"].shape[1] == 4
    with pytest.raises(apapf.InvalidInputError, match="sample_times"):
        _core.sample_anytime(scn._inner, "rrt", [0.1, 0.0])
    with pytest.raises(apapf.InvalidInputError, match="margin"):
        _core.sample_anytime(scn._inner, "naive-apf", [0.1], 0, 1, 1.0)


def test_rrt_prior_path_is_deterministic_and_simplified():
    scn = apapf.load_scenario("trap")
    r = _core.rrt_prior_path(scn._inner, 4, 1.0)
    assert r["raw_path"].shape[1] == 2 and r["length"] <= r["raw_length"] + 1e-9
    np.testing.assert_allclose(r["raw_path"][0], scn.start[:2])
    again = _core.rrt_prior_path(scn._inner, 4, 1.0)
    np.testing.assert_array_equal(r["path"], again["path"])
    first = _core.time_to_first_solution(scn._inner, "apa-apf", 0, 5.0)
    assert first["solved"] and first["solve_s"] > 0
