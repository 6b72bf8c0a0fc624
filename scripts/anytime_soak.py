"""A long anytime run of ``apapf plan`` (APA-APF by default) with its resident memory
read from /proc every ``--every`` seconds: one line per sample, then the summary of
scripts/rss.py (first, last, peak; range and slope over the second half), so a planner
whose memory grows with the generations shows it.

    python scripts/anytime_soak.py --seconds 600 --every 10 -- paper-city:seed=1 --threads 2
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from rss import rss_mb, summarize


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=600.0)
    p.add_argument("--every", type=float, default=10.0)
    p.add_argument("plan_args", nargs="*", help="arguments after `apapf plan` (default paper-city)")
    args = p.parse_args()
    plan_args = args.plan_args or ["paper-city"]
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "apapf", "plan", *plan_args, "--time", str(args.seconds), "--out", out, "--no-png"]
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        samples: list[tuple[float, float]] = []
        started = time.monotonic()
        while True:
            time.sleep(args.every)
            if proc.poll() is not None:
                break
            now = time.monotonic() - started
            try:
                samples.append((now, rss_mb(proc.pid)))
            except (OSError, RuntimeError):
                break  # the process ended between the poll and the read
            print(f"{now:7.1f} s  RSS {samples[-1][1]:7.1f} MB", flush=True)
        _, err = proc.communicate()
        if proc.returncode != 0:
            print(f"apapf plan failed ({proc.returncode}): {err.strip()}", file=sys.stderr)
            return 1
        with open(Path(out) / "progress.csv", newline="") as f:
            rows = list(csv.DictReader(f))
        done = f"{rows[-1]['generation']} generations, {rows[-1]['evaluations']} evaluations" if rows else "no progress"
    if not samples:
        print("the run ended before the first sample", file=sys.stderr)
        return 1
    for line in summarize(samples, " ".join(["apapf plan", *plan_args]) + f" ({done})"):
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
