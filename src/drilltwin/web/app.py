"""The RTOC dashboard server: a FastAPI app over a TwinHub (SI in the API; the page shows
driller units).

    app = create_app(hub, Authenticator(AuthConfig(users={"driller": hash_password("...")})))
    uvicorn.run(app, host="127.0.0.1", port=8000)

Routes:
  GET  /                       the dashboard page; /static/* its files; no external requests
  GET  /vendor/plotly.min.js   plotly's JavaScript bundled with the installed plotly package
  GET  /api/tracks             the track registry: per track its SI unit, display unit and
                               factor (display = SI × factor), description and range
  GET  /api/snapshot[?well=]   hub.snapshot(): track units, latest values, set points,
                               controller, advisories, stability map, audit events
  GET  /api/history?channels=wob,rop&seconds=600[&well=]    time-based rows (null: absent)
  GET  /api/depth_history?channels=wob,rop&metres=100[&well=] depth-based rows
  GET  /api/session            {user (null: no live token), anonymous_read}: never refused, so
                               the page knows whether to show the log-in form
  POST /api/login {username, password} → {token, user, ttl_s} (429 + Retry-After: too many
                               failed log-ins);  POST /api/logout
  POST /api/autodriller/engage | /api/autodriller/disengage  {well?}
  POST /api/autodriller/manual {well?}   the driller drives by hand: auto-driller off, the
                               twin writes only /api/setpoints (through the envelope)
  POST /api/setpoints {wob_n [N], omega_rad_s [rad/s], well?}  → the runtime's decision
  WS   /ws  client: {"type": "hello", "token"?, "well"?, "seconds"?, "metres"?, "tracks"?};
            server: {"type": "hello", user, well, snapshot, history, depth_history}, then
            {"type": "batch", "messages": [...]} at most every PUSH_INTERVAL_S, the frames of
            a batch merged per well into {"type": "frames", well, seq, time_s, values: {...}}
            (seq: the frames' numbers; those up to history.seq are in the hello already).
Acting always needs a bearer token; so does reading, unless auth.config.anonymous_read (an
opt-in; anonymous viewers get no audit events, which name users and client addresses). A
request without a valid token gets 401 (the websocket: an error message and close code
4401, and a live websocket is closed so when its token expires or is revoked); too many
failed log-ins get 429 with Retry-After; each refusal is logged and published as a hub audit
event. Only requests whose Host names this server (DEFAULT_HOST_NAMES and `host_names`) are
served, and websockets only from such an Origin: others get 400 (a websocket: 403).
"""

from __future__ import annotations

import asyncio
import functools
import json
import logging
import math
import re
from collections.abc import Awaitable, Callable, Sequence
from pathlib import Path

import plotly
from fastapi import Depends, FastAPI, HTTPException, Query, Request, WebSocket
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, Field
from starlette.datastructures import Headers
from starlette.websockets import WebSocketDisconnect

from ..control.envelope import Decision
from ..twin.hub import (
    TRACKS,
    History,
    TwinHub,
    UpdateQueue,
    decision_dict,
    track_column,
)
from .auth import Authenticator, RateLimited

log = logging.getLogger(__name__)

STATIC = Path(__file__).with_name("static")
PLOTLY_JS = Path(plotly.__file__).parent / "package_data" / "plotly.min.js"
PUSH_INTERVAL_S = 0.1
"""Least time between two websocket pushes [s]: at most 10 updates a second."""
HELLO_TIMEOUT_S = 10.0
RECHECK_S = 1.0
"""Longest time a websocket is served after its token has expired or been revoked [s]."""
DEFAULT_HOST_NAMES = ("127.0.0.1", "localhost")
"""Host names always served (the server listens on loopback only)."""
_HOST = re.compile(r"(\[[0-9a-f:.]+\]|[a-z0-9](?:[a-z0-9.-]{0,251}[a-z0-9])?)(?::[0-9]{1,5})?")
DEFAULT_SECONDS, DEFAULT_METRES = 600.0, 100.0
CSP = ("default-src 'self'; img-src 'self' data:; style-src 'self' 'unsafe-inline'; object-src 'none'; "
       "base-uri 'none'; frame-ancestors 'none'")
"""Content-Security-Policy of the page: nothing but this server (plotly sets inline styles)."""

_dumps = functools.partial(json.dumps, allow_nan=False, separators=(",", ":"))


class Credentials(BaseModel):
    username: str = Field(min_length=1, max_length=200)
    password: str = Field(min_length=1, max_length=1000)


class WellRequest(BaseModel):
    well: str | None = None


class SetpointRequest(WellRequest):
    """A proposal: WOB [N] and surface rotary speed [rad/s]; the runtime's envelope judges it."""

    wob_n: float = Field(allow_inf_nan=False)
    omega_rad_s: float = Field(allow_inf_nan=False)


def bearer_token(request: Request) -> str | None:
    """The bearer token of an `Authorization: Bearer <token>` header, or None."""
    scheme, _, token = request.headers.get("authorization", "").partition(" ")
    if scheme.lower() != "bearer" or not token.strip():
        return None
    return token.strip()


def coalesce(messages: list[dict]) -> list[dict]:
    """Other messages in order, then the frames merged per well into columns (None: absent)."""
    others, blocks = [], {}
    for message in messages:
        if message["type"] != "frame":
            others.append(message)
            continue
        block = blocks.setdefault(message["well"], {"type": "frames", "well": message["well"], "seq": [],
                                                    "time_s": [], "values": {}})
        n = len(block["time_s"])
        block["seq"].append(message["seq"])
        block["time_s"].append(message["time_s"])
        columns = block["values"]
        for name, value in message["values"].items():
            columns.setdefault(name, [None] * n).append(value)
        for column in columns.values():
            if len(column) == n:
                column.append(None)
    return others + list(blocks.values())


def _span(hello: dict, name: str, default: float) -> float:
    value = hello.get(name, default)
    if not (isinstance(value, (int, float)) and not isinstance(value, bool) and 0 < value < float("inf")):
        raise ValueError(f"hello {name} = {value!r}: must be a number > 0")
    return float(value)


def host_name(value: str | None) -> str | None:
    """The lower-case name of a Host header value ("name[:port]"), or None if it is not one."""
    match = _HOST.fullmatch((value or "").lower())
    return match.group(1) if match else None


class HostGuard:
    """ASGI middleware: pass on only requests whose Host header, and a websocket's Origin if
    it has one, name one of `names`; others get 400 naming the value (a websocket: 403)."""

    def __init__(self, app, names: tuple[str, ...]):
        self.app, self.names = app, names

    def _problem(self, scope) -> str | None:
        headers = Headers(scope=scope)
        valid = f"not served here; valid host names: {', '.join(self.names)}"
        host = headers.get("host", "")
        if host_name(host) not in self.names:
            return f"Host {host!r}: {valid}"
        origin = headers.get("origin")
        if scope["type"] == "websocket" and origin is not None:
            scheme, _, rest = origin.partition("://")
            if scheme.lower() not in ("http", "https") or host_name(rest) not in self.names:
                return f"Origin {origin!r}: {valid}"
        return None

    async def __call__(self, scope, receive, send) -> None:
        problem = self._problem(scope) if scope["type"] in ("http", "websocket") else None
        if problem is None:
            await self.app(scope, receive, send)
            return
        log.warning("refused %s %s: %s", scope["type"], scope.get("path"), problem)
        if scope["type"] == "http":
            await JSONResponse({"detail": problem}, status_code=400)(scope, receive, send)
        else:  # closing before accepting: the handshake is answered 403
            await send({"type": "websocket.close", "code": 1008, "reason": problem[:120]})


def create_app(hub: TwinHub, auth: Authenticator, host_names: Sequence[str] = ()) -> FastAPI:
    """The dashboard app serving `hub`, with log-in and tokens from `auth`; `host_names`: names
    (besides DEFAULT_HOST_NAMES) under which it is reached, e.g. through a tunnel."""
    if not PLOTLY_JS.is_file():
        raise FileNotFoundError(f"plotly's bundled JavaScript is missing at {PLOTLY_JS}; reinstall plotly")
    for name in host_names:
        if host_name(name) != name.lower() or ":" in name:
            raise ValueError(f"host name {name!r}: expected a DNS name or IP address, without port or scheme")
    names = tuple(dict.fromkeys(DEFAULT_HOST_NAMES + tuple(n.lower() for n in host_names)))
    app = FastAPI(title="drilltwin RTOC dashboard", docs_url=None, redoc_url=None)
    app.add_middleware(HostGuard, names=names)

    @app.exception_handler(RequestValidationError)
    async def invalid_request(request: Request, exc: RequestValidationError) -> JSONResponse:
        """422 naming each bad field, without echoing the input (it may be a NaN or a password)."""
        return JSONResponse({"detail": [{"loc": list(e["loc"]), "msg": e["msg"], "type": e["type"]}
                                        for e in exc.errors()]}, status_code=422)

    def client_of(request: Request | WebSocket) -> str:
        return request.client.host if request.client else "unknown"

    def refuse(request: Request | WebSocket, action: str, reason: str, claimed: str | None = None,
               retry_after_s: float | None = None) -> HTTPException:
        """401 (429 with Retry-After [s] if given), logged and audited."""
        client = client_of(request)
        log.warning("refused %s %s from %s: %s", action, request.url.path, client, reason)
        status = "unauthorized" if retry_after_s is None else "rate-limited"
        hub.audit(action, claimed, False, status, [reason], request={"path": request.url.path, "client": client})
        if retry_after_s is None:
            return HTTPException(401, reason, headers={"WWW-Authenticate": "Bearer"})
        return HTTPException(429, reason, headers={"Retry-After": str(math.ceil(retry_after_s))})

    def user_of(request: Request | WebSocket, token: str | None, action: str) -> str:
        user = auth.user(token)
        if user is None:
            raise refuse(request, action, "log in first: a bearer token is needed" if token is None
                         else "the token is unknown or has expired: log in again")
        return user

    def actor(action: str) -> Callable[[Request], str]:
        def dependency(request: Request) -> str:
            return user_of(request, bearer_token(request), action)
        return dependency

    def viewer(action: str) -> Callable[[Request], str | None]:
        def dependency(request: Request) -> str | None:
            token = bearer_token(request)
            user = auth.user(token)
            return user if user is not None or auth.config.anonymous_read else user_of(request, token, action)
        return dependency

    def rows(fetch: Callable[[str, list[str], float], History], channels: str, span: float,
             well: str | None) -> JSONResponse:
        names = [c.strip() for c in channels.split(",") if c.strip()]
        if not names:
            raise HTTPException(400, "channels: name at least one track, comma-separated")
        try:
            for name in names:
                track_column(name)
        except KeyError as exc:
            raise HTTPException(400, exc.args[0]) from None
        try:
            name = hub.resolve_well(well)
            return JSONResponse({"well": name, **fetch(name, names, span).to_dict()})
        except KeyError as exc:
            raise HTTPException(404, exc.args[0]) from None

    async def act(well: str | None, call: Callable[[str], Awaitable[Decision]]) -> dict:
        try:
            name = hub.resolve_well(well)
        except KeyError as exc:
            raise HTTPException(404, exc.args[0]) from None
        try:
            return {"well": name, **decision_dict(await call(name))}
        except TimeoutError:
            raise HTTPException(504, f"well {name!r}: the runtime did not answer within "
                                f"{hub.settings.action_timeout_s:g} s") from None
        except LookupError as exc:
            raise HTTPException(503, exc.args[0]) from None
        except Exception as exc:  # noqa: BLE001  (any failure of the runtime's own: audited, reported as 502)
            raise HTTPException(502, f"the runtime failed: {type(exc).__name__}: {exc}") from None

    # --- page ----------------------------------------------------------------------------------
    @app.get("/", include_in_schema=False)
    def page() -> FileResponse:
        return FileResponse(STATIC / "index.html", headers={"Content-Security-Policy": CSP, "Cache-Control": "no-cache"})

    @app.get("/vendor/plotly.min.js", include_in_schema=False)
    def plotly_js() -> FileResponse:
        return FileResponse(PLOTLY_JS, media_type="text/javascript", headers={"Cache-Control": "max-age=86400"})

    app.mount("/static", StaticFiles(directory=STATIC), name="static")

    # --- reading -------------------------------------------------------------------------------
    @app.get("/api/tracks")
    def tracks(_: str | None = Depends(viewer("tracks"))) -> dict:
        return {"tracks": {name: c.to_dict() for name, c in TRACKS.items()}}

    @app.get("/api/snapshot")
    def snapshot(well: str | None = None, user: str | None = Depends(viewer("snapshot"))) -> JSONResponse:
        try:
            return JSONResponse(visible(hub.snapshot(well), user))
        except KeyError as exc:
            raise HTTPException(404, exc.args[0]) from None

    @app.get("/api/history")
    def history(channels: str, seconds: float = Query(DEFAULT_SECONDS, gt=0, allow_inf_nan=False),
                well: str | None = None,
                _: str | None = Depends(viewer("history"))) -> JSONResponse:
        return rows(hub.history, channels, seconds, well)

    @app.get("/api/depth_history")
    def depth_history(channels: str, metres: float = Query(DEFAULT_METRES, gt=0, allow_inf_nan=False),
                      well: str | None = None,
                      _: str | None = Depends(viewer("depth_history"))) -> JSONResponse:
        return rows(hub.depth_history, channels, metres, well)

    # --- log-in (sync: scrypt runs in the thread pool, off the event loop) ---------------------
    @app.get("/api/session")
    def session_of(request: Request) -> dict:
        return {"user": auth.user(bearer_token(request)), "anonymous_read": auth.config.anonymous_read}

    @app.post("/api/login")
    def login(body: Credentials, request: Request) -> dict:
        try:
            session = auth.login(body.username, body.password, client_of(request))
        except RateLimited as exc:
            raise refuse(request, "login", f"{exc} (per user name and per client address)", body.username,
                         exc.retry_after_s) from None
        if session is None:
            raise refuse(request, "login", "wrong user name or password", body.username)
        hub.audit("login", session.user, True, "accepted", [], request={"path": request.url.path,
                                                                        "client": client_of(request)})
        return {"token": session.token, "user": session.user, "ttl_s": session.ttl_s}

    @app.post("/api/logout")
    def logout(request: Request, user: str = Depends(actor("logout"))) -> dict:
        return {"user": user, "revoked": auth.logout(bearer_token(request))}

    # --- acting --------------------------------------------------------------------------------
    @app.post("/api/autodriller/engage")
    async def engage(body: WellRequest | None = None, user: str = Depends(actor("engage"))) -> dict:
        return await act((body or WellRequest()).well, lambda well: hub.engage(well, user))

    @app.post("/api/autodriller/disengage")
    async def disengage(body: WellRequest | None = None, user: str = Depends(actor("disengage"))) -> dict:
        return await act((body or WellRequest()).well, lambda well: hub.disengage(well, user))

    @app.post("/api/autodriller/manual")
    async def manual(body: WellRequest | None = None, user: str = Depends(actor("manual"))) -> dict:
        return await act((body or WellRequest()).well, lambda well: hub.manual(well, user))

    @app.post("/api/setpoints")
    async def setpoints(body: SetpointRequest, user: str = Depends(actor("setpoints"))) -> dict:
        return await act(body.well, lambda well: hub.propose_setpoints(well, body.wob_n, body.omega_rad_s, user))

    # --- live updates --------------------------------------------------------------------------
    def greeting(hello: dict, user: str | None) -> dict:
        seconds, metres = _span(hello, "seconds", DEFAULT_SECONDS), _span(hello, "metres", DEFAULT_METRES)
        tracks = hello.get("tracks", list(TRACKS))
        if not (isinstance(tracks, list) and tracks):
            raise ValueError(f"hello tracks = {tracks!r}: must be a non-empty list of track names")
        for name in tracks:
            track_column(name)
        try:
            well = hub.resolve_well(hello.get("well"))
            past = hub.history(well, tracks, seconds).to_dict(), hub.depth_history(well, tracks, metres).to_dict()
        except KeyError:  # no such well yet, or none with data: the page waits for its first frames
            well, past = hello.get("well"), (None, None)
        return {"type": "hello", "user": user, "well": well, "snapshot": visible(hub.snapshot(), user),
                "history": past[0], "depth_history": past[1]}

    async def session(ws: WebSocket) -> None:
        try:
            message = await asyncio.wait_for(ws.receive(), HELLO_TIMEOUT_S)
        except TimeoutError:
            await _close(ws, 1008, "expected a hello message")
            return
        if message["type"] == "websocket.disconnect":
            return
        if message.get("text") is None:
            await _close(ws, 1008, "expected a hello message as JSON text, got binary data")
            return
        try:
            hello = json.loads(message["text"])
        except (ValueError, RecursionError):
            await _close(ws, 1008, "expected a hello message as JSON text")
            return
        hello = hello if isinstance(hello, dict) else {}
        token = hello.get("token") if isinstance(hello.get("token"), str) else None
        user = auth.user(token)
        if user is None and not auth.config.anonymous_read:
            error = refuse(ws, "view", "log in first: a token is needed" if token is None
                           else "the token is unknown or has expired: log in again")
            await ws.send_text(_dumps({"type": "error", "status": 401, "detail": error.detail}))
            await _close(ws, 4401, "unauthorized")
            return
        queue = hub.subscribe()
        try:
            try:  # history can be large: build and encode it off the event loop
                first = await asyncio.to_thread(lambda: _dumps(greeting(hello, user)))
            except (KeyError, ValueError) as exc:
                await ws.send_text(_dumps({"type": "error", "status": 400, "detail": str(exc.args[0])}))
                await _close(ws, 1008, "bad hello")
                return
            await ws.send_text(first)
            await _stream(ws, queue, lambda: user is None or auth.user(token) is not None, user is not None)
        finally:
            hub.unsubscribe(queue)

    @app.websocket("/ws")
    async def updates(ws: WebSocket) -> None:
        await ws.accept()
        try:
            await session(ws)
        except WebSocketDisconnect:  # the viewer left
            pass

    return app


async def _close(ws: WebSocket, code: int, reason: str) -> None:
    try:
        await ws.close(code, reason)
    except (RuntimeError, WebSocketDisconnect):  # the client has already gone
        pass


def visible(snapshot: dict, user: str | None) -> dict:
    """The snapshot as `user` may see it: an anonymous viewer (None) gets no audit events."""
    return snapshot if user is not None else snapshot | {"audit": []}


async def _stream(ws: WebSocket, queue: UpdateQueue, allowed: Callable[[], bool], audit: bool) -> None:
    """Push the queue's messages in batches, at most one every PUSH_INTERVAL_S, until the client
    goes, or close with 4401 once allowed() is false (checked every RECHECK_S at least);
    audit: whether audit events are pushed."""
    async def push() -> None:
        while True:
            try:
                batch = [await asyncio.wait_for(queue.get(), RECHECK_S)]
            except TimeoutError:
                batch = []
            if not allowed():
                await _close(ws, 4401, "the token is unknown or has expired: log in again")
                return
            while not queue.empty():
                batch.append(queue.get_nowait())
            batch = [m for m in batch if audit or m["type"] != "audit"]
            if not batch:
                continue
            await ws.send_text(_dumps({"type": "batch", "messages": coalesce(batch)}))
            await asyncio.sleep(PUSH_INTERVAL_S)

    async def listen() -> None:
        while (await ws.receive())["type"] != "websocket.disconnect":
            pass

    tasks = [asyncio.create_task(push()), asyncio.create_task(listen())]
    try:
        done, _ = await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
    finally:
        for task in tasks:
            task.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)
    for task in done:
        error = None if task.cancelled() else task.exception()
        if error is not None and not isinstance(error, WebSocketDisconnect):
            raise error
