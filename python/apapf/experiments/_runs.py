"""Helpers the figure experiments share: CSV text, a progress bar over runs,
polylines as poses for the evaluator, and argument checks."""

from __future__ import annotations

import csv
import io
import math
import sys
from collections.abc import Iterable, Iterator, Sequence
from typing import Any, TypeVar

import numpy as np

from ..cli_common import SignalInterrupt
from ..cli_common import out_dir as out_dir  # the experiments and the peer bench write through it

T = TypeVar("T")


def csv_text(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """CSV with ``header``; floats with 6 significant digits, None (undefined) as an
    empty field, never ``inf``/``nan``."""

    def cell(v: Any) -> Any:
        if v is None:
            return ""
        if isinstance(v, bool):
            return str(v).lower()
        if isinstance(v, float):
            return f"{v:.6g}" if math.isfinite(v) else ""
        return v

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        w.writerow([cell(v) for v in r])
    return buf.getvalue()


def progress(items: Sequence[T], desc: str) -> Iterator[T]:
    """Iterates ``items`` with a tqdm bar on a terminal (if tqdm is installed)."""
    try:
        from tqdm import tqdm
    except ImportError:  # the optional `progress` extra is not installed
        tqdm = None
    if tqdm is None or not sys.stderr.isatty():
        yield from items
        return
    yield from tqdm(items, desc=desc, unit="run", leave=False)


def polyline_poses(points: np.ndarray, start_theta: float) -> np.ndarray:
    """``(M, 3)`` poses along a polyline, headings along the segments (the start keeps
    ``start_theta``), as the core's ``Plan::from_polyline`` builds RRT plans."""
    pts = np.asarray(points, dtype=np.float64)
    d = np.diff(pts, axis=0)
    heading = np.arctan2(d[:, 1], d[:, 0])
    theta = np.concatenate([[start_theta], heading[1:], [heading[-1]]]) if len(pts) > 1 else np.array([start_theta])
    return np.column_stack([pts, theta])


def seed_list(text: str) -> list[int]:
    """``"0,1,2"`` -> ``[0, 1, 2]``; each a non-negative integer."""
    try:
        seeds = [int(s) for s in text.split(",") if s.strip() != ""]
    except ValueError:
        raise ValueError(f"--seeds: must be comma-separated non-negative integers, got {text!r}") from None
    if not seeds or any(s < 0 for s in seeds):
        raise ValueError(f"--seeds: must be comma-separated non-negative integers, got {text!r}")
    return seeds


def positive(name: str, value: float) -> float:
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name}: must be a positive number, got {value}")
    return value


def gather(runs: Iterable[T]) -> tuple[list[T], SignalInterrupt | None]:
    """The results of ``runs`` (an iterator that computes one run per item) until it
    ends or SIGINT / SIGTERM stops it: (the results so far, the stop or None)."""
    done: list[T] = []
    try:
        for item in runs:
            done.append(item)
    except SignalInterrupt as stop:
        return done, stop
    return done, None


def report_stop(stop: SignalInterrupt, finished: int, total: int, written: str) -> int:
    """Says what a stopped experiment wrote; its exit code (130 / 143)."""
    import signal

    print(f"wrote {written} ({finished} of {total} runs finished; no figure)")
    print(f"apapf: interrupted by {signal.Signals(stop.signum).name}", file=sys.stderr)
    return stop.exit_code
