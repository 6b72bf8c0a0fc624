"""A long session against ``apapf serve``: obstacles added (at most 30 at a time), moved
and removed and the task changed a few times a second for ``--seconds``, a stream open
as the page keeps one, the server's resident memory read
from /proc every ``--every`` seconds. Prints one line per sample and a summary (first,
last, peak RSS; range and slope over the second half), so a session that grows memory shows it.

    python scripts/serve_soak.py --seconds 600 --scenario paper-city
    python scripts/serve_soak.py --seconds 600 --probe probe.jsonl   # + malloc / Python figures
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import random
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

from rss import rss_mb, summarize

#: Obstacles the session has added and not yet removed, at most.
MAX_OBSTACLES = 30


def post(url: str, path: str, body: dict) -> dict:
    req = urllib.request.Request(url + path, data=json.dumps(body).encode(), method="POST")
    req.add_header("Content-Type", "application/json")
    with urllib.request.urlopen(req, timeout=30) as resp:
        return json.loads(resp.read())


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=600.0)
    p.add_argument("--every", type=float, default=30.0)
    p.add_argument("--scenario", default="paper-city")
    p.add_argument("--rate", type=float, default=5.0, help="changes per second (default 5)")
    p.add_argument(
        "--probe",
        metavar="FILE",
        help="run the server under scripts/serve_memory_probe.py, its samples (malloc, Python) into FILE",
    )
    args = p.parse_args()
    server = [sys.executable, "-m", "apapf"]
    env = None
    if args.probe:
        server = [sys.executable, str(Path(__file__).with_name("serve_memory_probe.py"))]
        env = dict(os.environ, APAPF_PROBE_OUT=args.probe, APAPF_PROBE_EVERY=str(args.every))
    proc = subprocess.Popen(
        [*server, "serve", args.scenario, "--port", "0"],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    url = ""
    assert proc.stdout is not None
    for line in proc.stdout:
        if " on http://" in line:
            url = line.split(" on ", 1)[1].split()[0].rstrip("/")
            break
    if not url:
        proc.kill()
        print("apapf serve did not start", file=sys.stderr)
        return 1
    # The page keeps a stream open all along: so does the soak (its frames are read and dropped).
    frames = [0]

    def read_stream() -> None:
        with contextlib.suppress(OSError), urllib.request.urlopen(url + "/api/stream", timeout=60) as resp:
            for line in resp:
                if line.startswith(b"event: frame"):
                    frames[0] += 1

    threading.Thread(target=read_stream, daemon=True).start()
    rng = random.Random(0)
    with urllib.request.urlopen(url + "/api/state", timeout=30) as resp:
        state = json.loads(resp.read())
    x0, y0, x1, y1 = state["scenario"]["bounds"]
    samples: list[tuple[float, float]] = []
    added: list[int] = []
    changes = 0
    started = time.monotonic()
    next_sample = 0.0
    try:
        while (now := time.monotonic() - started) < args.seconds:
            if now >= next_sample:
                samples.append((now, rss_mb(proc.pid)))
                print(f"{now:7.1f} s  RSS {samples[-1][1]:7.1f} MB  changes {changes}  frames {frames[0]}", flush=True)
                next_sample += args.every
            pick = rng.random()
            point = [rng.uniform(x0, x1), rng.uniform(y0, y1)]
            try:
                # At most MAX_OBSTACLES added ones at a time, so the world itself stays
                # the same size and any growth is the server's.
                if not added or (pick < 0.35 and len(added) < MAX_OBSTACLES):
                    r = post(url, "/api/update", {"action": "add", "type": "circle", "center": point, "radius": 1.0})
                    added.append(r["id"])
                elif pick < 0.65:
                    post(url, "/api/update", {"action": "move", "id": rng.choice(added), "to": point})
                elif pick < 0.95:
                    post(url, "/api/update", {"action": "remove", "id": added.pop(rng.randrange(len(added)))})
                else:
                    post(url, "/api/task", {"goal": point})
            except urllib.error.HTTPError:
                pass  # a change the server refused (e.g. an obstacle on the start) is fine
            changes += 1
            time.sleep(1.0 / args.rate)
        samples.append((time.monotonic() - started, rss_mb(proc.pid)))
    finally:
        proc.terminate()
        proc.wait(timeout=30)
    for line in summarize(samples, f"{changes} changes"):
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
