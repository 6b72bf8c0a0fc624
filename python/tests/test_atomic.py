"""Whole-or-nothing output files."""

from __future__ import annotations

import pytest

from apapf import plotting
from apapf._atomic import atomic_path, write_text_atomic


def test_replaces_whole_and_leaves_no_temp(tmp_path):
    target = tmp_path / "plan.json"
    write_text_atomic(target, "first")
    write_text_atomic(target, "second")
    assert target.read_text() == "second"
    assert [p.name for p in tmp_path.iterdir()] == ["plan.json"]
    assert target.stat().st_mode & 0o777 == 0o644


def test_failure_keeps_old_file_and_removes_temp(tmp_path):
    target = tmp_path / "plan.json"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("crash mid-write")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["plan.json"]


def test_failed_figure_leaves_nothing(tmp_path, trap):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])

    class Boom(Exception):
        pass

    def exploding_savefig(*args, **kwargs):
        raise Boom()

    fig.savefig = exploding_savefig
    with pytest.raises(Boom):
        plotting.save_figure(fig, tmp_path / "plan.png")
    assert list(tmp_path.iterdir()) == []
