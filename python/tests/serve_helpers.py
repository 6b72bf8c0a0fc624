"""Helpers of the viewer tests: run ``apapf serve`` as a user would (a separate
process on a free port of 127.0.0.1) and talk to its JSON API with the standard library."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
from typing import Any

import pytest


def need_serve_extra() -> None:
    pytest.importorskip("starlette", reason="the serve extra (starlette, uvicorn) is not installed")
    pytest.importorskip("uvicorn", reason="the serve extra (starlette, uvicorn) is not installed")


class ServerProcess:
    """``python -m apapf serve ARGS --port 0``; ``url`` once it listens."""

    def __init__(self, *args: str, timeout: float = 60):
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "apapf", "serve", *args, "--port", "0"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env={**os.environ, "MPLBACKEND": "Agg"},
        )
        self.lines: list[str] = []
        self.url = ""
        ready = threading.Event()

        def read() -> None:
            assert self.proc.stdout is not None
            for line in self.proc.stdout:
                self.lines.append(line)
                if not self.url and " on http://" in line:
                    self.url = line.split(" on ", 1)[1].split()[0]
                    ready.set()
            ready.set()

        threading.Thread(target=read, daemon=True).start()
        if not ready.wait(timeout) or not self.url:
            self.proc.kill()
            err = self.proc.stderr.read() if self.proc.stderr else ""
            raise RuntimeError(f"apapf serve did not start: {''.join(self.lines)} {err}")

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, sig: int = signal.SIGINT, timeout: float = 20) -> int:
        if self.alive():
            self.proc.send_signal(sig)
        try:
            return self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
            raise

    def request(self, method: str, path: str, body: Any = None, raw: bytes | None = None) -> tuple[int, Any]:
        """(status, JSON body) of one request; ``raw`` sends bytes as they are."""
        data = raw if raw is not None else None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.url.rstrip("/") + path, data=data, method=method)
        req.add_header("Content-Type", "application/json")
        try:
            with urllib.request.urlopen(req, timeout=30) as resp:
                return resp.status, json.loads(resp.read() or b"null")
        except urllib.error.HTTPError as e:
            text = e.read()
            try:
                return e.code, json.loads(text)
            except ValueError:
                return e.code, text.decode(errors="replace")

    def state(self) -> dict[str, Any]:
        status, doc = self.request("GET", "/api/state")
        assert status == 200, doc
        return doc

    def wait_plan(self, version: int, timeout: float = 20) -> dict[str, Any]:
        """The state once its plan is valid and made for ``version`` or later."""
        deadline = time.monotonic() + timeout
        while True:
            doc = self.state()
            plan = doc["plan"]
            if plan is not None and plan["valid"] and plan["world_version"] >= version:
                return doc
            if time.monotonic() > deadline:
                raise AssertionError(f"no valid plan for world version {version}: {plan and plan['status']}")
            time.sleep(0.02)

    def __enter__(self) -> ServerProcess:
        return self

    def __exit__(self, *exc: Any) -> None:
        if self.alive():
            self.stop()
