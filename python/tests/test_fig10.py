"""`apapf experiment fig10`: the obstacle-on-plan replanning experiment (paper Fig. 10)."""

import csv

from apapf.cli import main


def test_fig10_writes_csv_png_and_table(tmp_path):
    out = tmp_path / "f10"
    rc = main(
        [
            "experiment",
            "fig10",
            "--trials",
            "2",
            "--population",
            "10",
            "--warm-generations",
            "0",
            "--scenario",
            "paper-city:seed=1",
            "--out",
            str(out),
        ]
    )
    assert rc == 0
    with open(out / "fig10.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["trial", "method", "latency_ms", "valid"]
    body = rows[1:]
    assert len(body) == 4
    assert sorted(r[1] for r in body) == ["apa-apf", "apa-apf", "rrt", "rrt"]
    for r in body:
        assert float(r[2]) >= 0.0
        assert r[3] in ("true", "false")
    assert (out / "fig10.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    md = (out / "fig10.md").read_text()
    assert "| apa-apf |" in md and "| rrt |" in md and "median" in md


def test_fig10_rejects_bad_arguments(tmp_path, capsys):
    assert main(["experiment", "fig10", "--trials", "0", "--out", str(tmp_path)]) == 1
    assert "--trials" in capsys.readouterr().err
