"""Issue 14, the dashboard's edges: reads need a token unless anonymous viewing is opted in
(the API, the websocket and the audit log with its user names and client IPs), only the
configured Host names are served, spans must be finite, log-ins are rate-limited, and a
binary websocket hello is closed with a policy code. FastAPI's TestClient for the API; a
live uvicorn on 127.0.0.1 with the `websockets` client for the websocket."""

import asyncio
import concurrent.futures
import json
import logging
import socket
import threading

import httpx
import pytest
from fastapi.testclient import TestClient
from websockets.asyncio.client import connect
from typer.testing import CliRunner
from websockets.exceptions import ConnectionClosed

from drilltwin.cli import app as cli
from drilltwin.web.app import create_app
from drilltwin.web.auth import AuthConfig
from drilltwin.web.server import WebServer

BASE = "http://127.0.0.1"
READS = [("/api/tracks", {}), ("/api/snapshot", {}), ("/api/history", {"channels": "wob"}),
         ("/api/depth_history", {"channels": "hole_depth"})]


@pytest.fixture
def fed(hub, runtime, drilling):
    """The hub with 30 frames of the runtime's well (1 cm of hole each)."""
    for i in range(30):
        hub.publish_frame(runtime.well, *drilling(100.0 + i, i))
    return hub


@pytest.fixture
def client(fed, make_auth, clock):
    return TestClient(create_app(fed, make_auth(clock=clock)), base_url=BASE)


def login(client, credentials, **kwargs):
    user, password = credentials
    return client.post("/api/login", json={"username": user, "password": password}, **kwargs)


def bearer(client, credentials):
    reply = login(client, credentials)
    assert reply.status_code == 200, reply.text
    return {"Authorization": f"Bearer {reply.json()['token']}"}


def audit_of(hub, action):
    return [a for a in hub.snapshot()["audit"] if a["action"] == action]


# --- reading needs a token ---------------------------------------------------------------------
def test_anonymous_viewing_is_off_unless_opted_in():
    assert AuthConfig().anonymous_read is False


@pytest.mark.parametrize("path, params", READS)
def test_every_read_needs_a_valid_token(client, fed, credentials, path, params):
    none = client.get(path, params=params)
    forged = client.get(path, params=params, headers={"Authorization": "Bearer forged-token"})
    assert (none.status_code, forged.status_code) == (401, 401)
    assert "log in first" in none.json()["detail"] and "unknown or has expired" in forged.json()["detail"]
    assert none.headers["www-authenticate"] == "Bearer"
    assert client.get(path, params=params, headers=bearer(client, credentials)).status_code == 200
    action = path.rsplit("/", 1)[1]
    assert [a["status"] for a in audit_of(fed, action)] == ["unauthorized"] * 2


def test_the_session_route_tells_the_page_whether_it_may_read(fed, make_auth, credentials):
    """GET /api/session is never refused (so the page asks it, not a read that would fail)."""
    closed = TestClient(create_app(fed, make_auth()), base_url=BASE)
    assert closed.get("/api/session").json() == {"user": None, "anonymous_read": False}
    assert closed.get("/api/session", headers={"Authorization": "Bearer forged"}).json()["user"] is None
    assert closed.get("/api/session", headers=bearer(closed, credentials)).json() == {"user": "driller",
                                                                                   "anonymous_read": False}
    opened = TestClient(create_app(fed, make_auth(anonymous_read=True)), base_url=BASE)
    assert opened.get("/api/session").json() == {"user": None, "anonymous_read": True}


def test_the_audit_log_is_withheld_from_anonymous_viewers(fed, make_auth, credentials):
    """With anonymous viewing opted in, the wells are shown, but not who did what from where."""
    client = TestClient(create_app(fed, make_auth(anonymous_read=True)), base_url=BASE)
    assert login(client, (credentials[0], "wrong")).status_code == 401   # an audit event with a client IP
    anonymous = client.get("/api/snapshot").json()
    assert anonymous["wells"] and anonymous["audit"] == []
    audit = client.get("/api/snapshot", headers=bearer(client, credentials)).json()["audit"]
    assert [(a["action"], a["user"], a["accepted"], a["request"]["client"]) for a in audit] == [
        ("login", "driller", False, "testclient"), ("login", "driller", True, "testclient")]


# --- websocket ---------------------------------------------------------------------------------
async def _hello(url, **hello):
    ws = await connect(url.replace("http", "ws") + "/ws", open_timeout=5)
    await ws.send(json.dumps({"type": "hello"} | hello))
    return ws, json.loads(await asyncio.wait_for(ws.recv(), 5.0))


async def _closed(ws):
    """The close frame the server sends next (skipping pushes)."""
    try:
        async with asyncio.timeout(5.0):
            while True:
                await ws.recv()
    except ConnectionClosed as exc:
        return exc.rcvd


@pytest.mark.parametrize("token", [None, "forged-token"])
def test_websocket_needs_a_valid_token(fed, make_auth, serve, token):
    async def scenario(url):
        ws, first = await _hello(url, token=token)
        return first, await _closed(ws)

    with serve(create_app(fed, make_auth())) as url:
        first, close = asyncio.run(scenario(url))
    assert first["type"] == "error" and first["status"] == 401
    assert close.code == 4401
    assert [a["status"] for a in audit_of(fed, "view")] == ["unauthorized"]


def test_websocket_with_a_token_is_served_until_the_token_is_revoked(fed, make_auth, serve, credentials):
    app = create_app(fed, make_auth())
    client = TestClient(app, base_url=BASE)
    headers = bearer(client, credentials)

    async def scenario(url):
        ws, first = await _hello(url, token=headers["Authorization"].split()[1])
        assert client.post("/api/logout", headers=headers).json()["revoked"] is True
        return first, await _closed(ws)

    with serve(app) as url:
        first, close = asyncio.run(scenario(url))
    assert first["type"] == "hello" and first["user"] == "driller" and len(first["history"]["time_s"]) == 30
    assert (close.code, close.reason) == (4401, "the token is unknown or has expired: log in again")


def test_anonymous_websocket_viewers_get_no_audit_events(fed, make_auth, serve, credentials, drilling):
    """With anonymous viewing opted in: frames for everyone, audit events only with a token."""
    app = create_app(fed, make_auth(anonymous_read=True))
    client = TestClient(app, base_url=BASE)
    token = bearer(client, credentials)["Authorization"].split()[1]

    async def types_after_a_refusal(url, token):
        ws, first = await _hello(url, token=token)
        assert login(client, (credentials[0], "wrong")).status_code == 401      # an audit event
        fed.publish_frame("A-1", *drilling(200.0, 30))                          # then a frame
        seen = set()
        try:
            async with asyncio.timeout(5.0):
                while "frames" not in seen:
                    seen |= {m["type"] for m in json.loads(await ws.recv())["messages"]}
        finally:
            await ws.close()
        return first, seen

    with serve(app) as url:
        anonymous, anonymous_seen = asyncio.run(types_after_a_refusal(url, None))
        driller, driller_seen = asyncio.run(types_after_a_refusal(url, token))
    assert anonymous["user"] is None and anonymous["snapshot"]["audit"] == [] and "audit" not in anonymous_seen
    assert driller["user"] == "driller" and driller["snapshot"]["audit"] and "audit" in driller_seen


def test_a_binary_websocket_hello_is_closed_with_a_policy_code(fed, make_auth, serve, caplog):
    async def scenario(url):
        ws = await connect(url.replace("http", "ws") + "/ws", open_timeout=5)
        await ws.send(b'{"type": "hello"}')
        return await _closed(ws)

    with caplog.at_level(logging.WARNING), serve(create_app(fed, make_auth())) as url:
        close = asyncio.run(scenario(url))
    assert (close.code, close.reason) == (1008, "expected a hello message as JSON text, got binary data")
    assert [r.getMessage() for r in caplog.records if r.levelno >= logging.ERROR] == []


# --- Host names --------------------------------------------------------------------------------
@pytest.mark.parametrize("host", ["127.0.0.1", "127.0.0.1:8000", "localhost:8000", "LOCALHOST", "rtoc.example:443"])
def test_loopback_and_configured_host_names_are_served(fed, make_auth, host):
    client = TestClient(create_app(fed, make_auth(), host_names=("rtoc.example",)), base_url=BASE)
    assert client.get("/", headers={"Host": host}).status_code == 200


@pytest.mark.parametrize("host", ["evil.example", "evil.example:8000", "127.0.0.1.evil.example", "", "[::1"])
def test_other_host_names_are_refused(client, host):
    for path in ("/", "/api/login", "/static/app.js"):
        reply = client.get(path, headers={"Host": host})
        assert reply.status_code == 400, (path, host)
        assert reply.json()["detail"] == f"Host {host!r}: not served here; valid host names: 127.0.0.1, localhost"


def _handshake(url: str, host: str, origin: str | None = None) -> str:
    """The status line the server answers a websocket upgrade of /ws with (a raw socket: the
    `websockets` client sets Host itself)."""
    address = url.removeprefix("http://").split(":")
    lines = ["GET /ws HTTP/1.1", f"Host: {host}", "Upgrade: websocket", "Connection: Upgrade",
             "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==", "Sec-WebSocket-Version: 13"]
    lines += [f"Origin: {origin}"] if origin else []
    with socket.create_connection((address[0], int(address[1])), timeout=5.0) as sock:
        sock.sendall(("\r\n".join(lines) + "\r\n\r\n").encode())
        return sock.recv(4096).decode("latin-1").split("\r\n", 1)[0]


def test_a_websocket_with_another_host_or_origin_is_refused(fed, make_auth, serve):
    with serve(create_app(fed, make_auth())) as url:
        here = url.removeprefix("http://")
        assert _handshake(url, here) == "HTTP/1.1 101 Switching Protocols"
        assert _handshake(url, here, url) == "HTTP/1.1 101 Switching Protocols"
        assert _handshake(url, "evil.example:" + here.split(":")[1]).startswith("HTTP/1.1 403")
        assert _handshake(url, here, "http://evil.example").startswith("HTTP/1.1 403")
        assert _handshake(url, here, "null").startswith("HTTP/1.1 403")


# --- spans must be finite ----------------------------------------------------------------------
@pytest.mark.parametrize("path, span, channel", [("/api/history", "seconds", "wob"),
                                                 ("/api/depth_history", "metres", "hole_depth")])
@pytest.mark.parametrize("value", ["inf", "-inf", "Infinity", "nan", "1e309"])
def test_an_infinite_span_is_422_naming_it(client, credentials, path, span, channel, value):
    reply = client.get(path, params={"channels": channel, span: value}, headers=bearer(client, credentials))
    assert reply.status_code == 422, reply.text
    (error,) = reply.json()["detail"]
    assert error["loc"] == ["query", span] and "finite" in error["msg"]


# --- log-in rate limit -------------------------------------------------------------------------
def test_wrong_passwords_are_rate_limited_per_user_and_then_the_right_one_too(client, fed, clock, credentials):
    """5 tries at once, then one more every 12 s (AuthConfig's defaults): 429 with Retry-After,
    for the right password as well, until the window has passed."""
    user = credentials[0]
    answers = [client.post("/api/login", json={"username": user, "password": f"guess {i}"}).status_code
               for i in range(30)]
    assert answers == [401] * 5 + [429] * 25
    limited = login(client, credentials)
    assert limited.status_code == 429 and limited.headers["retry-after"] == "12"
    assert "too many failed log-ins" in limited.json()["detail"]
    clock.now = 11.9
    assert login(client, credentials).status_code == 429
    other_ip = TestClient(client.app, base_url=BASE, client=("10.0.0.7", 40000))
    assert login(other_ip, credentials).status_code == 429           # the user name is limited from anywhere
    clock.now = 12.0
    assert login(client, credentials).status_code == 200
    assert [a["status"] for a in audit_of(fed, "login")].count("rate-limited") == 28


def test_wrong_log_ins_are_rate_limited_per_client_ip(client, clock):
    names = [f"nobody{i}" for i in range(7)]
    answers = [client.post("/api/login", json={"username": n, "password": "x"}).status_code for n in names]
    assert answers == [401] * 5 + [429] * 2
    other_ip = TestClient(client.app, base_url=BASE, client=("10.0.0.7", 40000))
    assert other_ip.post("/api/login", json={"username": "nobody", "password": "x"}).status_code == 401


def test_parallel_wrong_log_ins_are_limited_too(client, credentials):
    def attempt(i):
        return client.post("/api/login", json={"username": credentials[0], "password": f"guess {i}"}).status_code

    with concurrent.futures.ThreadPoolExecutor(8) as pool:
        answers = list(pool.map(attempt, range(30)))
    assert sorted(answers) == [401] * 5 + [429] * 25


def test_a_forwarded_for_header_does_not_dodge_the_per_ip_limit(fed, make_auth):
    """Through the real server (drilltwin.web.server.WebServer on 127.0.0.1): every client is
    on loopback, so X-Forwarded-For must not be taken as the client's address."""
    loop = asyncio.new_event_loop()
    thread = threading.Thread(target=loop.run_forever, daemon=True)
    thread.start()
    server = WebServer(create_app(fed, make_auth()), 0)
    try:
        url = asyncio.run_coroutine_threadsafe(server.start(), loop).result(10.0)
        with httpx.Client(base_url=url, timeout=5.0) as http:
            answers = [http.post("/api/login", json={"username": f"nobody{i}", "password": "x"},
                                 headers={"X-Forwarded-For": f"198.51.100.{i}"}).status_code for i in range(7)]
    finally:
        asyncio.run_coroutine_threadsafe(server.stop(), loop).result(10.0)
        loop.call_soon_threadsafe(loop.stop)
        thread.join(5.0)
    assert answers == [401] * 5 + [429] * 2
    assert {a["request"]["client"] for a in audit_of(fed, "login")} == {"127.0.0.1"}


def test_serve_refuses_a_bad_host_name_in_one_line(tmp_path):
    result = CliRunner().invoke(cli, ["serve", "--wits", "127.0.0.1:9", "--host-name", "evil.example/x", "--port", "0",
                                      "--out", str(tmp_path), "--duration", "1"])
    assert result.exit_code == 2, result.output
    assert "host name 'evil.example/x': expected a DNS name or IP address" in " ".join(result.output.split())
