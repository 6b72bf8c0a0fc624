"""The viewer's web server: one Starlette application on uvicorn, serving the page
(``static/``, shipped in the package) and the JSON API over a :class:`Session`.

| route | what |
|---|---|
| ``GET /`` | the page |
| ``GET /api/state`` | ``{scenario, obstacles, plan: {status, poses, metrics, world_version, valid}, world_version, progress, priors, history, ...}`` |
| ``POST /api/task`` | ``{"start": [x, y, theta], "goal": [x, y]}`` -> ``{"world_version"}`` |
| ``POST /api/update`` | an :meth:`apapf.AnytimePlanner.update` event -> ``{"world_version", "id"}`` |
| ``GET /api/stream`` | server-sent events: one ``frame`` event per new frame (plan, obstacles, priors only when changed) |
| ``GET /api/field?n=40`` | the force field of the plan on screen (its weights, its prior path) on an n x n grid |

Bad requests get status 400 and ``{"error": "...", "field": "..."}``; nothing a
client sends stops the server (an unexpected error is a 500 with a JSON error).
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
from collections.abc import AsyncIterator, Callable
from pathlib import Path
from typing import Any

from starlette.applications import Starlette
from starlette.concurrency import run_in_threadpool
from starlette.exceptions import HTTPException
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse, Response, StreamingResponse
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from .._core import InvalidInputError
from .session import RequestError, Session, field_of

__all__ = ["MAX_BODY_BYTES", "STATIC_DIR", "create_app"]

STATIC_DIR = Path(__file__).with_name("static")
#: Largest request body accepted.
MAX_BODY_BYTES = 1 << 20
#: Largest refused body still read to its end before the 400 goes out; beyond it the
#: connection is dropped without reading on.
MAX_DRAINED_BYTES = 16 << 20
#: Seconds between keep-alive comments on an idle stream.
KEEPALIVE_S = 10.0

log = logging.getLogger("apapf.serve")


def _error(status: int, message: str, field: str | None = None) -> JSONResponse:
    body: dict[str, Any] = {"error": message}
    if field is not None:
        body["field"] = field
    return JSONResponse(body, status_code=status)


def _reject_constant(name: str) -> float:
    raise ValueError(f"{name} is not a number JSON allows")


async def _discard_rest(request: Request, already: int) -> None:
    """Reads and drops what is left of a refused body, up to :data:`MAX_DRAINED_BYTES`
    in all: a client still sending when the answer goes out would otherwise see a
    broken pipe instead of the 400 (the connection closes under it)."""
    async for chunk in request.stream():
        already += len(chunk)
        if already > MAX_DRAINED_BYTES:
            return


async def _json_body(request: Request) -> Any:
    """The request's JSON body; RequestError (field ``body``) when it is too large,
    not UTF-8 or not JSON (NaN and Infinity are refused)."""
    too_large = RequestError("body", f"at most {MAX_BODY_BYTES} bytes")
    declared = request.headers.get("content-length")
    if declared is not None and (not declared.isdigit() or int(declared) > MAX_BODY_BYTES):
        if declared.isdigit() and int(declared) <= MAX_DRAINED_BYTES:
            await _discard_rest(request, 0)
        raise too_large
    chunks, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > MAX_BODY_BYTES:
            await _discard_rest(request, size)
            raise too_large
        chunks.append(chunk)
    raw = b"".join(chunks)
    try:
        return json.loads(raw.decode("utf-8"), parse_constant=_reject_constant)
    except UnicodeDecodeError:
        raise RequestError("body", "not UTF-8 text") from None
    except (ValueError, RecursionError) as e:
        raise RequestError("body", f"not valid JSON ({e})") from None


def _dumps(doc: Any) -> str:
    return json.dumps(doc, allow_nan=False, separators=(",", ":"))


def create_app(session: Session, should_exit: Callable[[], bool] = lambda: False) -> Starlette:
    """The application over ``session`` (started on startup, closed on shutdown).
    ``should_exit`` tells the streams that the server is stopping."""

    async def index(request: Request) -> Response:
        return FileResponse(STATIC_DIR / "index.html", headers={"Cache-Control": "no-cache"})

    async def state(request: Request) -> Response:
        return JSONResponse(await run_in_threadpool(session.state))

    async def change(request: Request, apply: Callable[[Any], dict[str, Any]]) -> Response:
        try:
            body = await _json_body(request)
            return JSONResponse(await run_in_threadpool(apply, body))
        except InvalidInputError as e:
            field = field_of(e)
            message = e.reason if isinstance(e, RequestError) else str(e)
            return _error(400, message, field)

    async def task(request: Request) -> Response:
        return await change(request, session.task)

    async def update(request: Request) -> Response:
        return await change(request, session.update)

    async def field(request: Request) -> Response:
        text = request.query_params.get("n", "40")
        try:
            n = int(text) if text.isdigit() and len(text) < 6 else text
            return JSONResponse(await run_in_threadpool(session.field, n))
        except InvalidInputError as e:
            return _error(400, e.reason if isinstance(e, RequestError) else str(e), field_of(e, "n"))

    async def stream(request: Request) -> Response:
        loop = asyncio.get_running_loop()
        woken = asyncio.Event()

        def wake() -> None:
            with contextlib.suppress(RuntimeError):  # the loop has closed
                loop.call_soon_threadsafe(woken.set)

        async def events() -> AsyncIterator[str]:
            unsubscribe = session.subscribe(wake)
            seen: dict[str, int] = {}
            last_seq = -1
            idle = 0.0
            try:
                yield "retry: 1000\n\n"
                while not should_exit():
                    seq, frame = session.frame()
                    if seq != last_seq:
                        last_seq = seq
                        doc = dict(frame)
                        doc.update(session.stream_extras(seen))
                        yield f"event: frame\ndata: {_dumps(doc)}\n\n"
                        idle = 0.0
                    woken.clear()
                    with contextlib.suppress(asyncio.TimeoutError):
                        await asyncio.wait_for(woken.wait(), timeout=0.05)
                    idle += 0.05
                    if idle >= KEEPALIVE_S:
                        idle = 0.0
                        yield ": keep-alive\n\n"
            finally:
                unsubscribe()

        headers = {"Cache-Control": "no-cache", "X-Accel-Buffering": "no"}
        return StreamingResponse(events(), media_type="text/event-stream", headers=headers)

    async def not_found(request: Request, exc: HTTPException) -> Response:
        if request.url.path.startswith("/api/"):
            return _error(exc.status_code, exc.detail or "not found")
        return Response(exc.detail or "not found", status_code=exc.status_code, media_type="text/plain")

    async def internal(request: Request, exc: Exception) -> Response:
        log.exception("error answering %s %s", request.method, request.url.path)
        return _error(500, f"internal error (a bug in apapf): {type(exc).__name__}: {exc}")

    @contextlib.asynccontextmanager
    async def lifespan(app: Starlette) -> AsyncIterator[None]:
        await run_in_threadpool(session.start)
        try:
            yield
        finally:
            # Stopping on a signal: the process exits next, the planner need not finish its iteration.
            await run_in_threadpool(session.close, not should_exit())

    routes = [
        Route("/", index),
        Route("/api/state", state),
        Route("/api/task", task, methods=["POST"]),
        Route("/api/update", update, methods=["POST"]),
        Route("/api/stream", stream),
        Route("/api/field", field),
        Mount("/static", StaticFiles(directory=STATIC_DIR), name="static"),
    ]
    return Starlette(
        routes=routes,
        exception_handlers={HTTPException: not_found, Exception: internal},
        lifespan=lifespan,
    )


def serve(
    session: Session,
    host: str = "127.0.0.1",
    port: int = 8765,
    on_ready: Callable[[str], None] | None = None,
) -> None:
    """Runs the server in this thread until SIGINT / SIGTERM (uvicorn's handlers,
    which re-raise the signal once the server has stopped). ``on_ready(url)`` is
    called once the socket listens (with the real port when ``port`` is 0)."""
    import uvicorn

    server: uvicorn.Server | None = None

    def stopping() -> bool:
        return server is not None and server.should_exit

    app = create_app(session, should_exit=stopping)
    # uvicorn logs only what is fatal: a failed start is reported once, as an OSError
    # (the command's one line); errors inside a request are the application's (a 500, logged).
    config = uvicorn.Config(
        app, host=host, port=port, log_level="critical", timeout_graceful_shutdown=1, lifespan="on", access_log=False
    )
    server = uvicorn.Server(config)

    async def run() -> None:
        assert server is not None
        task = asyncio.ensure_future(_serve(server))
        while not server.started and not task.done():
            await asyncio.sleep(0.01)
        if server.started and on_ready is not None:
            sock = server.servers[0].sockets[0]
            bound_host, bound_port = sock.getsockname()[:2]
            shown = f"[{bound_host}]" if ":" in bound_host else bound_host
            on_ready(f"http://{shown}:{bound_port}/")
        await task

    asyncio.run(run())
    if not server.started and not server.should_exit:
        raise OSError(f"--host {host} --port {port}: cannot listen there (in use, or not an address of this machine)")


async def _serve(server: Any) -> None:
    # uvicorn ends a failed start (port in use, bad address) with sys.exit(1).
    with contextlib.suppress(SystemExit):
        await server.serve()
