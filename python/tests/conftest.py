"""Shared helpers: run the CLI as a user would, build shapely geometry independently
of the core (for collision checks; from apapf.check), read PNG headers."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def run_cli(*args: str, cwd: Path | None = None, timeout: float = 120) -> subprocess.CompletedProcess:
    """Runs ``python -m apapf ARGS`` (the same entry point as the console script)."""
    return subprocess.run(
        [sys.executable, "-m", "apapf", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=timeout,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )


def is_png(path: Path) -> bool:
    data = path.read_bytes()
    return len(data) > 100 and data[:8] == b"\x89PNG\r\n\x1a\n" and b"IEND" in data[-16:]


# The shapely checker lives in the package (apapf.check) so `apapf bench peers` checks
# every output with it too; the tests import it from here as before.
from apapf.check import collisions, footprint_polygon, obstacle_geometry  # noqa: E402,F401


@pytest.fixture(scope="session")
def trap():
    import apapf

    return apapf.load_scenario("trap")


@pytest.fixture(scope="session")
def open_scenario():
    import apapf

    return apapf.load_scenario("open")
