"""The documentation states what the code does: numbers in docs/ that the code
defines are read back from the code and compared."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from apapf import _core, list_vehicles

DOC = Path(__file__).resolve().parents[2] / "docs" / "scenario-format.md"


def _preset_table() -> tuple[list[str], dict[str, list[str]]]:
    """Preset names (the table's column heads) and field -> cells of the vehicle table."""
    lines = DOC.read_text(encoding="utf-8").splitlines()
    head = next(i for i, line in enumerate(lines) if re.match(r"\| field \| unit \|", line))
    cells = lambda line: [c.strip() for c in line.strip().strip("|").split("|")]  # noqa: E731
    names = cells(lines[head])[2:-1]
    rows: dict[str, list[str]] = {}
    for line in lines[head + 2 :]:
        if not line.startswith("|"):
            break
        row = cells(line)
        rows[row[0].strip("`")] = row[2:-1]
    return names, rows


def test_docs_vehicle_presets_match_the_code():
    """Regression: the docs gave the paper car 35 deg and 1.0 rad/s, the code 40 deg
    and 1.5 rad/s. Every preset's every documented number is the code's."""
    names, rows = _preset_table()
    assert sorted(names) == sorted(n for n, _ in list_vehicles())
    checked = 0
    for k, name in enumerate(names):
        preset = _core.vehicle_preset(name)
        for field, values in rows.items():
            if field not in preset:
                continue
            cell = values[k]
            if isinstance(preset[field], str):
                assert cell.strip("`") == preset[field], (name, field, cell)
                continue
            number = re.match(r"-?[0-9.]+", cell)
            assert number, (name, field, cell)
            decimals = len(number.group().partition(".")[2])
            assert float(number.group()) == pytest.approx(preset[field], abs=0.5 * 10**-decimals), (name, field, cell)
            degrees = re.search(r"\(([0-9.]+) deg\)", cell)
            if degrees:
                assert float(degrees.group(1)) == pytest.approx(math.degrees(preset[field]), abs=0.5), (name, field)
            checked += 1
    assert checked >= 2 * 7  # length, width, wheelbase, rear_overhang, max_steer, max_steer_rate, speed, dt


def test_every_status_is_documented_in_the_cli_docs_and_the_readme():
    import apapf

    root = Path(__file__).resolve().parents[2]
    for doc in ("docs/cli.md", "README.md"):
        text = (root / doc).read_text()
        missing = [s for s in apapf.STATUS_NAMES if f"`{s}`" not in text]
        assert not missing, f"{doc} does not list {missing}"
