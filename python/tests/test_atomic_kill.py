"""Outputs are whole or absent even when the writing process is SIGKILLed mid-write:
a child process writes through ``apapf._atomic`` (a large payload, and a slow
chunked writer) or runs ``apapf plan ... --out`` with fsync slowed down by a test
hook; the parent kills it while the temporary file is being written and checks that
the final name holds the complete old version (or the complete new one, if the
write won the race), never a partial file."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(os.name != "posix", reason="SIGKILL is POSIX")

OLD = b"old version, complete\n"


def _wait_for_temp(folder: Path, name: str, proc: subprocess.Popen, timeout: float = 60.0) -> bool:
    """True once a non-empty temporary file for ``name`` exists in ``folder``."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        for p in folder.iterdir():
            if p.name.startswith(f".{name}.") and p.name.endswith(".tmp"):
                try:
                    if p.stat().st_size > 0:
                        return True
                except FileNotFoundError:
                    pass
        if proc.poll() is not None:
            return False
        time.sleep(0.002)
    return False


def _kill(proc: subprocess.Popen) -> None:
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL


def _child(code: str, *args: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", code, *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


SLOW_WRITER = """
import sys, time
from apapf._atomic import atomic_path
with atomic_path(sys.argv[1]) as tmp:
    with open(tmp, "wb") as f:
        for i in range(100000):
            f.write(b"new chunk %06d\\n" % i)
            f.flush()
            time.sleep(0.001)
"""

BIG_WRITER = """
import sys
from apapf._atomic import write_bytes_atomic
write_bytes_atomic(sys.argv[1], b"x" * (int(sys.argv[2]) - 1) + b"\\n")
"""


def test_killed_slow_writer_leaves_the_complete_old_file(tmp_path):
    target = tmp_path / "plan.json"
    target.write_bytes(OLD)
    proc = _child(SLOW_WRITER, str(target))
    assert _wait_for_temp(tmp_path, "plan.json", proc), proc.stderr.read().decode() if proc.stderr else ""
    time.sleep(0.05)  # well inside the ~100 s write
    _kill(proc)
    assert target.read_bytes() == OLD
    # Only the hidden temporary may be left behind; nothing partial under the final name.
    others = [p.name for p in tmp_path.iterdir() if p.name != "plan.json"]
    assert all(n.startswith(".plan.json.") and n.endswith(".tmp") for n in others), others


@pytest.mark.parametrize("existing", [True, False])
def test_killed_big_write_leaves_old_or_absent_never_partial(tmp_path, existing):
    size = 256 * 1024 * 1024
    target = tmp_path / "big.bin"
    if existing:
        target.write_bytes(OLD)
    killed_mid_write = 0
    for _ in range(3):
        proc = _child(BIG_WRITER, str(target), str(size))
        if _wait_for_temp(tmp_path, "big.bin", proc):
            _kill(proc)
            killed_mid_write += 1
        else:
            proc.wait(timeout=60)
        if target.exists():
            data_size = target.stat().st_size
            assert data_size in (len(OLD), size), data_size
            if data_size == len(OLD):
                assert target.read_bytes() == OLD
            else:
                with open(target, "rb") as f:
                    f.seek(size - 1)
                    assert f.read() == b"\n"
        else:
            assert not existing, "the old file vanished"
        for p in tmp_path.iterdir():
            if p.name.endswith(".tmp"):
                p.unlink()
        if killed_mid_write:
            break
    assert killed_mid_write, "the 256 MB write never was caught in progress"


# The CLI with fsync slowed down (a test hook in the child only): every output is
# written into its temporary file, then blocks before the rename.
SLOW_CLI = """
import os, sys, time
real_fsync = os.fsync
def slow_fsync(fd):
    time.sleep(120)
    real_fsync(fd)
os.fsync = slow_fsync
from apapf.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_killed_cli_plan_leaves_previous_outputs_whole(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    old_doc = {"planner": "previous run", "complete": True}
    (out / "plan.json").write_text(json.dumps(old_doc))
    proc = _child(SLOW_CLI, "plan", "trap", "--planner", "naive-apf", "--out", str(out), "--no-png")
    end = time.monotonic() + 120
    caught = False
    while time.monotonic() < end and proc.poll() is None:
        temps = [p for p in out.iterdir() if p.name.startswith(".") and p.name.endswith(".tmp")]
        if any(p.stat().st_size > 0 for p in temps if p.exists()):
            caught = True
            break
        time.sleep(0.005)
    err = b"" if caught else (proc.stderr.read() if proc.stderr else b"")
    assert caught, f"the CLI wrote no temporary output (exit {proc.poll()}): {err.decode()[-2000:]}"
    _kill(proc)
    for p in out.iterdir():
        if p.name.startswith("."):
            assert p.name.endswith(".tmp"), p.name
            continue
        text = p.read_text()
        if p.name == "plan.json":
            doc = json.loads(text)  # whole JSON: old or new, never cut
            assert doc == old_doc or "metrics" in doc, doc
    assert json.loads((out / "plan.json").read_text()) == old_doc, "plan.json replaced although fsync never returned"
