"""``--executor``: batch runs on a Dask cluster started here give the same results as
local processes; bad specs, a missing dask and an unreachable scheduler are clear errors."""

from __future__ import annotations

import csv
import socket
import sys

import pytest
from conftest import run_cli
from test_maps_cli import street  # noqa: F401  (the fixture: a tiny MovingAI map + scen)

distributed = pytest.importorskip("distributed")

# Timing columns differ run to run; everything else must match.
TIMING = {"solve_s", "first_solution_s"}


@pytest.fixture(scope="module")
def scheduler():
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        yield cluster.scheduler_address


def _untimed(path):
    with open(path) as f:
        return [{k: v for k, v in row.items() if k not in TIMING} for row in csv.DictReader(f)]


def test_batch_on_dask_matches_local(street, scheduler, tmp_path):  # noqa: F811
    m, scen = street
    outs = {}
    for name, executor in (("local", "local"), ("dask", scheduler)):
        outs[name] = tmp_path / name
        # naive-apf: one deterministic rollout, whatever the machine's load. (Regression:
        # with rrt, an anytime planner here too, a loaded machine ran fewer elliptic
        # iterations within 0.2 s on one side and the best paths differed.)
        r = run_cli(
            "batch",
            str(m),
            "--scen",
            str(scen),
            "--planner",
            "naive-apf",
            "--time",
            "0.2",
            "--jobs",
            "2",
            "--executor",
            executor,
            "--out",
            str(outs[name]),
        )
        assert r.returncode == 0, r.stderr
    local, dask = _untimed(outs["local"] / "results.csv"), _untimed(outs["dask"] / "results.csv")
    assert [row["task"] for row in dask] == ["0", "1", "2", "3"]
    assert dask == local
    assert sum(row["valid"] == "true" for row in dask) >= 2  # real plans, not only no_scenario rows


def test_bench_peers_on_dask_matches_local(scheduler, tmp_path):
    outs = {}
    for name, executor in (("local", "local"), ("dask", scheduler)):
        outs[name] = tmp_path / name
        r = run_cli(
            "bench",
            "peers",
            "--planners",
            "naive-apf,rrt",
            "--runs",
            "2",
            "--time",
            "0.2",
            "--executor",
            executor,
            "--out",
            str(outs[name]),
        )
        assert r.returncode == 0, r.stderr
    keep = ("task", "seed", "planner", "solved", "cost", "length", "min_clearance", "poses", "status")
    rows = {}
    for name, out in outs.items():
        with open(out / "results.csv") as f:
            rows[name] = [tuple(row[k] for k in keep) for row in csv.DictReader(f)]
    assert [(r[0], r[2]) for r in rows["dask"]] == [
        ("paper-city:seed=0", "naive-apf"),
        ("paper-city:seed=0", "rrt"),
        ("paper-city:seed=1", "naive-apf"),
        ("paper-city:seed=1", "rrt"),
    ]
    # naive-apf is one deterministic rollout; rrt is anytime (its best path depends on
    # how many iterations fit in 0.2 s on a loaded machine), so only its identity counts.
    same = [r if r[2] == "naive-apf" else r[:3] for r in rows["dask"]]
    assert same == [r if r[2] == "naive-apf" else r[:3] for r in rows["local"]]


def test_make_executor_keeps_submission_order(scheduler):
    from apapf.executor import make_executor

    done = []
    with make_executor(scheduler) as map_runs:
        assert map_runs(abs, [-3, 2, -1, 0], done.append) == [3, 2, 1, 0]
    assert sorted(done) == [0, 1, 2, 3]
    with make_executor("local", 2) as map_runs:
        assert map_runs(abs, [-5, 4]) == [5, 4]


@pytest.mark.parametrize("spec", ["dask", "tcp://", "tcp://host", "tcp://host:99999", "http://host:8786", ""])
def test_bad_spec_is_named(spec, street, tmp_path):  # noqa: F811
    m, scen = street
    r = run_cli("batch", str(m), "--scen", str(scen), "--executor", spec, "--out", str(tmp_path / "o"))
    assert r.returncode == 1
    assert f"--executor: expected 'local' or tcp://host:port, got {spec!r}" in r.stderr


def test_bench_rejects_a_bad_spec(tmp_path):
    r = run_cli("bench", "peers", "--planners", "ours", "--executor", "dask", "--out", str(tmp_path / "o"))
    assert r.returncode == 1 and "--executor: expected 'local' or tcp://host:port, got 'dask'" in r.stderr


def test_missing_dask_names_the_extra(monkeypatch):
    from apapf.executor import make_executor

    monkeypatch.setitem(sys.modules, "distributed", None)  # import fails as if not installed
    with pytest.raises(ValueError, match=r"apapf\[dask\]"), make_executor("tcp://127.0.0.1:8786"):
        pass


def test_unreachable_scheduler_names_the_address(monkeypatch):
    from apapf import executor

    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        address = f"tcp://127.0.0.1:{s.getsockname()[1]}"
    monkeypatch.setattr(executor, "CONNECT_TIMEOUT_S", 1.0)
    with pytest.raises(ValueError, match=f"no Dask scheduler reachable at {address}"), executor.make_executor(address):
        pass
