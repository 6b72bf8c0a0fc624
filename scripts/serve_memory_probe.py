"""Runs ``apapf serve ARGS`` with a probe of its memory: every ``APAPF_PROBE_EVERY``
seconds (default 30) one JSON line to ``APAPF_PROBE_OUT``: RSS and threads (/proc),
glibc's ``mallinfo2`` (heap bytes from the system, mapped bytes, bytes in use, free
bytes kept in the heaps), the count of Python objects and, with
``APAPF_PROBE_TRACE=1``, the Python heap (tracemalloc). Tells a leak (in use grows)
from memory the allocator keeps (free grows). ``scripts/serve_soak.py --probe FILE``
runs the server this way.

    APAPF_PROBE_OUT=probe.jsonl python scripts/serve_memory_probe.py serve paper-city --port 0
"""

from __future__ import annotations

import ctypes
import gc
import json
import os
import sys
import threading
import time
import tracemalloc


class MallInfo2(ctypes.Structure):
    _fields_ = [
        (name, ctypes.c_size_t)
        for name in [
            "arena",
            "ordblks",
            "smblks",
            "hblks",
            "hblkhd",
            "usmblks",
            "fsmblks",
            "uordblks",
            "fordblks",
            "keepcost",
        ]
    ]


def _proc_status() -> dict[str, str]:
    with open("/proc/self/status") as f:
        return dict(line.rstrip("\n").split(":\t", 1) for line in f if ":\t" in line)


def _sample(started: float, mallinfo2) -> dict:
    status = _proc_status()
    mb = 1 / 2**20
    row = {
        "t": round(time.monotonic() - started, 1),
        "rss_mb": round(int(status["VmRSS"].split()[0]) / 1024, 1),
        "threads": int(status["Threads"]),
        "python_objects": len(gc.get_objects()),
    }
    if mallinfo2 is not None:
        m = mallinfo2()
        row.update(
            heap_mb=round(m.arena * mb, 1),
            mapped_mb=round(m.hblkhd * mb, 1),
            in_use_mb=round(m.uordblks * mb, 1),
            free_in_heap_mb=round(m.fordblks * mb, 1),
        )
    if tracemalloc.is_tracing():
        row["python_heap_mb"] = round(tracemalloc.get_traced_memory()[0] * mb, 1)
    return row


def _probe(out: str, every: float) -> None:
    try:
        mallinfo2 = ctypes.CDLL(None).mallinfo2
        mallinfo2.restype = MallInfo2
    except (OSError, AttributeError):  # not glibc 2.33+
        mallinfo2 = None
    started = time.monotonic()
    while True:
        time.sleep(every)
        with open(out, "a") as f:
            f.write(json.dumps(_sample(started, mallinfo2)) + "\n")


def main() -> int:
    out = os.environ.get("APAPF_PROBE_OUT", "serve-memory.jsonl")
    every = float(os.environ.get("APAPF_PROBE_EVERY", "30"))
    if os.environ.get("APAPF_PROBE_TRACE") == "1":
        tracemalloc.start()
    threading.Thread(target=_probe, args=(out, every), name="memory-probe", daemon=True).start()
    from apapf.cli import main as apapf_main

    return apapf_main(sys.argv[1:])


if __name__ == "__main__":
    sys.exit(main())
