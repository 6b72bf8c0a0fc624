"""The ``apapf serve`` command: options and run. Imports the web server only when it runs."""

from __future__ import annotations

import argparse
import ctypes
import sys
import threading
from typing import Any

from ..cli_common import EXIT_OK, interruption_of, nonneg_int, positive_int, scenario_from_args
from .session import Session

NAME = "serve"
HELP = "browser viewer with live replanning (http://127.0.0.1:8765/)"
DEFAULT_SCENARIO = "paper-city"


def _port(text: str) -> int:
    v = nonneg_int(text)
    if v > 65535:
        raise argparse.ArgumentTypeError(f"expected a port from 0 to 65535, got {text!r}")
    return v


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "scenario",
        metavar="SCENARIO",
        nargs="?",
        default=DEFAULT_SCENARIO,
        help=f"any scenario input, as for plan (default {DEFAULT_SCENARIO})",
    )
    p.add_argument("--port", type=_port, default=8765, help="TCP port (default 8765; 0: any free port)")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: only this machine)")
    p.add_argument("--planner", default="apa-apf", help="planner name (default apa-apf, which replans on updates)")
    p.add_argument("--seed", type=nonneg_int, default=0, help="random seed (default 0)")
    p.add_argument("--threads", type=positive_int, default=1, help="worker threads (default 1)")
    p.add_argument("--record", metavar="FILE", help="record the session as ROS 2 MCAP into FILE (written at the end)")


#: glibc's ``mallopt`` parameters: the most malloc arenas, the size from which
#: allocations are mapped on their own (and unmapped when freed).
_M_ARENA_MAX = -8
_M_MMAP_THRESHOLD = -3
#: Arenas and mmap threshold for a long-running server (see :func:`steady_malloc`).
SERVER_ARENAS = 2
SERVER_MMAP_THRESHOLD = 1 << 20


def steady_malloc() -> bool:
    """Keeps a long-running server's memory flat under glibc; True if it could (a
    no-op elsewhere).

    The server starts a planner per task while the old one winds down. glibc gives
    each new thread an arena of its own and raises its mmap threshold after a large
    block is freed, so a planner's big buffers (route search, clearance map) then
    come from an arena and stay there when freed: a 10-minute session grew from 62
    to ~230 MB. A fixed 1 MiB threshold maps them on their own (returned at once when
    freed) and two arenas bound the rest (``scripts/serve_soak.py``, docs/cli.md)."""
    try:
        mallopt = ctypes.CDLL(None).mallopt
    except (OSError, AttributeError):  # not glibc
        return False
    return bool(mallopt(_M_MMAP_THRESHOLD, SERVER_MMAP_THRESHOLD)) and bool(mallopt(_M_ARENA_MAX, SERVER_ARENAS))


#: Seconds between two returns of free heap memory to the system while serving.
TRIM_EVERY_S = 5.0


def release_free_memory() -> bool:
    """Returns the free pages inside glibc's heaps to the system (``malloc_trim(0)``);
    True if any were (False also where it is not glibc).

    A serving process frees as much as it allocates (each task builds a planner and
    drops the old one; every rollout allocates and frees), yet glibc only gives back
    the top of a heap: free chunks between live ones stay resident. Measured over a
    10-minute soak, the memory in use stayed at 60-85 MB while the free memory held in
    the heaps grew to ~70 MB, and RSS with it (``scripts/serve_soak.py``, docs/cli.md)."""
    try:
        trim = ctypes.CDLL(None).malloc_trim
    except (OSError, AttributeError):  # not glibc
        return False
    return bool(trim(0))


def _release_periodically(stop: threading.Event, every_s: float) -> None:
    while not stop.wait(every_s):
        release_free_memory()


def run(args: Any) -> int:
    """Serves until SIGINT / SIGTERM; exits 130 / 143 then (0 if the server ended by itself)."""
    interruption = interruption_of(args)
    # uvicorn handles the signals while it serves and raises the signal again once it
    # has stopped: that second delivery only sets the token here.
    interruption.graceful()
    steady_malloc()
    try:
        from .app import serve
    except ImportError as e:
        raise ValueError(f"serve: needs the serve extra (pip install 'apapf[serve]'): {e}") from None
    scenario = scenario_from_args(args)
    recorder = None
    if args.record:
        from ..mcap_export import McapRecorder

        recorder = McapRecorder(args.record)
    try:
        session = Session(scenario, planner=args.planner, seed=args.seed, threads=args.threads, recorder=recorder)
    except BaseException:
        if recorder is not None:
            recorder.discard()
        raise

    def ready(url: str) -> None:
        print(f"apapf serve: {scenario.name} with {args.planner} on {url} (Ctrl-C stops)", flush=True)

    stop_releasing = threading.Event()
    releaser = threading.Thread(
        target=_release_periodically, args=(stop_releasing, TRIM_EVERY_S), name="apapf-serve-trim", daemon=True
    )
    releaser.start()
    try:
        serve(session, host=args.host, port=args.port, on_ready=ready)
    finally:
        stop_releasing.set()
        session.close(wait=False)
    if args.record:
        print(f"wrote {args.record}", flush=True)
    sys.stdout.flush()
    return interruption.exit_code if interruption.exit_code is not None else EXIT_OK
