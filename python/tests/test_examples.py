"""Every examples/*.py runs to completion and writes its figures."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from conftest import REPO, is_png

EXAMPLES = sorted((REPO / "examples").glob("*.py"))


def test_there_are_examples():
    assert len(EXAMPLES) >= 3


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(script, tmp_path):
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, str(script), str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert proc.returncode == 0, proc.stderr
    pngs = list(out.glob("*.png"))
    assert pngs and all(is_png(p) for p in pngs)
