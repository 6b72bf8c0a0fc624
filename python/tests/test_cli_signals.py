"""SIGINT and SIGTERM, sent to real processes: commands stop promptly, write the best
result so far with status ``interrupted`` and exit 130 / 143 without a traceback;
the Python API raises KeyboardInterrupt promptly, and a StopToken stops a solve.

Bounds on the time to exit are loose (a loaded 2-core machine); the target of
0.2 s is checked by measurement (docs/cli.md), not here.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from test_maps_cli import street  # noqa: F401  (fixture)

import apapf
import apapf.sim

#: Seconds a stopped process may take to exit in these tests.
EXIT_BOUND_S = 2.0
#: Seconds to let a command start (import, load the scenario) before the signal.
STARTUP_S = 4.0


def start(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )


def stop_after(proc: subprocess.Popen, sig: int, delay: float = STARTUP_S) -> tuple[float, str, str]:
    """Sends ``sig`` after ``delay`` s; returns (seconds from the signal to the exit, stdout, stderr)."""
    time.sleep(delay)
    assert proc.poll() is None, ("ended before the signal", proc.communicate())
    sent = time.monotonic()
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    return time.monotonic() - sent, out, err


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_plan_writes_the_best_plan_so_far(tmp_path, sig, code):
    out = tmp_path / "plan"
    proc = start("-m", "apapf", "plan", "trap", "--planner", "apa-apf", "--time", "60", "--out", str(out))
    took, stdout, stderr = stop_after(proc, sig)
    assert proc.returncode == code, (stdout, stderr)
    assert took < EXIT_BOUND_S, took
    assert "Traceback" not in stderr and "Panic" not in stderr, stderr
    doc = json.loads((out / "plan.json").read_text())
    assert doc["status"] == "interrupted"
    assert len(doc["poses"]) > 10, "APA-APF has a plan on trap within milliseconds"
    assert doc["metrics"]["length"] > 0
    assert (out / "progress.csv").exists()


def stopped_sim(out: Path, sig: int, code: int, *args: str) -> dict:
    """Runs ``apapf sim street-drive ARGS``, stops it with ``sig``; its sim.json after
    checking the exit ``code``, the time to exit and that no animation was written."""
    proc = start("-m", "apapf", "sim", "street-drive", *args, "--out", str(out))
    took, stdout, stderr = stop_after(proc, sig)
    assert proc.returncode == code, (stdout, stderr)
    assert took < EXIT_BOUND_S, took
    assert not (out / "sim.gif").exists(), "no animation after a stop"
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == [], "no temporary file left"
    return json.loads((out / "sim.json").read_text())


def test_sim_writes_the_log_so_far(tmp_path):
    log = stopped_sim(tmp_path / "sim", signal.SIGTERM, 143, "--wall-clock", "0.2")
    assert log["status"] == "interrupted" and log["cycles"] >= 1


def test_a_signal_during_the_animation_stops_it(tmp_path):
    # The 10 s drive is simulated in about a second; drawing it takes several.
    log = stopped_sim(tmp_path / "sim", signal.SIGINT, 130, "--max-time", "10")
    assert log["trajectory"]


def test_batch_writes_what_finished(street, tmp_path):  # noqa: F811
    m, scen = street
    out = tmp_path / "batch"
    # Four tasks of 30 s on one worker: the first is still running at the signal.
    proc = start("-m", "apapf", "batch", str(m), "--scen", str(scen), "--time", "30", "--out", str(out))
    took, stdout, stderr = stop_after(proc, signal.SIGINT)
    assert proc.returncode == 130, (stdout, stderr)
    assert took < EXIT_BOUND_S, took
    assert "Traceback" not in stderr, stderr
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["task"] for r in rows] == ["0", "1", "2", "3"], "every task is listed"
    assert {r["status"] for r in rows} <= {"interrupted", "no_scenario"}
    assert "interrupted" in stderr


def stopped_command(out: Path, *args: str) -> str:
    """Runs ``apapf ARGS --out out``, stops it with SIGINT; its stdout, after checking
    the exit code, the time to exit and the last line of stderr."""
    proc = start("-m", "apapf", *args, "--out", str(out))
    took, stdout, stderr = stop_after(proc, signal.SIGINT)
    assert proc.returncode == 130, (stdout, stderr)
    assert took < EXIT_BOUND_S, took
    assert stderr.strip().splitlines()[-1] == "apapf: interrupted by SIGINT", stderr
    assert "Traceback" not in stderr
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == [], "no temporary file left"
    return stdout


def test_an_experiment_writes_the_runs_that_finished(tmp_path):
    out = tmp_path / "fig11"
    # 8 seeds x 3 methods of up to 0.5 s each: some have finished at the signal, not all.
    stdout = stopped_command(
        out, "experiment", "fig11", "--seeds", "0,1,2,3,4,5,6,7", "--time", "0.5", "--samples", "5"
    )
    assert "of 24 runs finished" in stdout
    with open(out / "fig11.csv") as f:
        rows = list(csv.DictReader(f))
    per_run = {}
    for r in rows:
        per_run.setdefault((r["method"], r["seed"]), []).append(r)
    assert len(per_run) < 24
    assert all(len(v) == 5 for v in per_run.values()), "only whole runs are written"
    assert not (out / "fig11.png").exists(), "no figure of a partial experiment"


def csv_rows(path: Path) -> list[dict[str, str]]:
    with open(path) as f:
        return list(csv.DictReader(f))


def test_fig10_writes_the_trials_that_finished(tmp_path):
    out = tmp_path / "fig10"
    stdout = stopped_command(out, "experiment", "fig10", "--trials", "400")
    assert "of 400 runs finished" in stdout
    rows = csv_rows(out / "fig10.csv")
    trials = {r["trial"] for r in rows}
    assert 0 < len(trials) < 400
    assert sorted(r["method"] for r in rows) == sorted(["apa-apf", "rrt"] * len(trials)), "whole trials only"
    assert not (out / "fig10.png").exists()


def test_fig7_writes_the_runs_that_finished(tmp_path):
    out = tmp_path / "fig7"
    stdout = stopped_command(out, "experiment", "fig7", "--runs", "2000", "--iterations", "4")
    assert "of 2000 runs finished" in stdout
    elliptic, restarts = csv_rows(out / "fig7.csv"), csv_rows(out / "fig7_restarts.csv")
    runs = {r["run"] for r in elliptic}
    assert 0 < len(runs) < 2000
    assert {r["run"] for r in restarts} == runs, "a run is written with both kinds or not at all"
    assert len(elliptic) == 4 * len(runs)
    assert not (out / "fig7.png").exists() and not (out / "fig7_summary.md").exists()


def test_fig8_writes_the_panels_that_finished(tmp_path):
    out = tmp_path / "fig8"
    # APA-APF's 60 s budget is running at the signal: panels c, d and e are done.
    stopped_command(out, "experiment", "fig8", "--time", "60")
    assert [r["panel"] for r in csv_rows(out / "fig8.csv")] == ["c", "d", "e"]
    assert not (out / "fig8.png").exists()


def test_a_benchmark_writes_the_runs_that_finished(tmp_path):
    out = tmp_path / "bench"
    stopped_command(
        out, "bench", "peers", "--suite", "paper-city", "--planners", "apa-apf", "--runs", "3", "--time", "20"
    )
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["task"] for r in rows] == ["paper-city:seed=0", "paper-city:seed=1", "paper-city:seed=2"], rows
    assert {r["status"] for r in rows} == {"interrupted"}, "every 20 s run was stopped or never started"
    assert "Interrupted by a signal: 0 of 3 runs finished" in (out / "summary.md").read_text()


@pytest.mark.parametrize(
    "code",
    [
        "apapf.plan('paper-city', planner='apa-apf', time=60)",
        "p = apapf.AnytimePlanner('paper-city'); p.start(time=60); p.join()",
        "import apapf.sim; apapf.sim.simulate('street-drive', wall_clock=0.2)",
    ],
    ids=["plan", "anytime", "simulate"],
)
def test_python_raises_keyboard_interrupt_promptly(code):
    proc = start("-c", f"import apapf\n{code}")
    took, _, stderr = stop_after(proc, signal.SIGINT)
    assert took < EXIT_BOUND_S, took
    assert proc.returncode != 0
    assert stderr.strip().splitlines()[-1] == "KeyboardInterrupt", stderr
    assert "PanicException" not in stderr


def test_stop_token_ends_a_solve_with_the_best_plan(trap):
    token = apapf.StopToken()
    threading.Timer(0.5, token.stop).start()
    started = time.monotonic()
    result = apapf.plan(trap, planner="apa-apf", time=60, stop=token)
    assert time.monotonic() - started < 0.5 + EXIT_BOUND_S
    assert result.status == "interrupted" and len(result.poses) > 10
    assert token.is_set
    token.reset()
    assert not token.is_set
    assert apapf.plan(trap, planner="naive-apf", stop=token).status != "interrupted"
    with pytest.raises(apapf.InvalidInputError, match="stop"):
        apapf.plan(trap, stop=True)


def test_stop_token_ends_a_simulation():
    token = apapf.StopToken()
    token.stop()
    log = apapf.sim.simulate("street-drive", stop=token)
    assert log["status"] == "interrupted" and log["cycles"] == 0
