"""The dashboard's HTTP API (FastAPI TestClient) and its websocket (a live uvicorn on
127.0.0.1 with the `websockets` client), over a hub fed by fake publishers."""

import asyncio
import base64
import json
import re
import threading
import time

import pytest
from fastapi.testclient import TestClient
from pydantic import ValidationError
from websockets.asyncio.client import connect
from websockets.exceptions import ConnectionClosed

from drilltwin.io.channels import TRACKS, Frame
from drilltwin.web.app import PLOTLY_JS, PUSH_INTERVAL_S, STATIC, create_app
from drilltwin.web.auth import AuthConfig, hash_password, verify_password

BASE = "http://127.0.0.1"
"""The clients' base URL: the app serves only its configured Host names (loopback by default)."""


@pytest.fixture
def client(hub, runtime, make_auth, clock, drilling):
    for i in range(5):
        hub.publish_frame(runtime.well, *drilling(100.0 + i, i))
    return TestClient(create_app(hub, make_auth(clock=clock, token_ttl_s=60.0)), base_url=BASE)


def token_of(app, credentials):
    reply = TestClient(app, base_url=BASE).post("/api/login", json=dict(zip(("username", "password"), credentials)))
    assert reply.status_code == 200, reply.text
    return reply.json()["token"]


def login(client, credentials):
    user, password = credentials
    reply = client.post("/api/login", json={"username": user, "password": password})
    assert reply.status_code == 200, reply.text
    return {"Authorization": f"Bearer {reply.json()['token']}"}


def audit_of(hub, action):
    return [a for a in hub.snapshot()["audit"] if a["action"] == action]


# --- page and assets ---------------------------------------------------------------------------
def test_page_and_plotly_are_served_from_this_server(client):
    page = client.get("/")
    assert page.status_code == 200 and "text/html" in page.headers["content-type"]
    assert "default-src 'self'" in page.headers["content-security-policy"]
    assert '<script src="/vendor/plotly.min.js"' in page.text and '<script src="/static/app.js"' in page.text
    plotly = client.get("/vendor/plotly.min.js")
    assert plotly.status_code == 200 and plotly.content == PLOTLY_JS.read_bytes()
    for name in ("app.js", "app.css"):
        assert client.get(f"/static/{name}").status_code == 200


def test_static_files_name_no_other_host():
    """No CDN, no absolute URL: everything the page loads comes from where it was loaded."""
    for path in STATIC.iterdir():
        text = path.read_text()
        assert not re.search(r"(https?:)?//[a-z0-9.-]+\.[a-z]{2,}", text, re.IGNORECASE), path.name


# --- reading -----------------------------------------------------------------------------------
def test_snapshot_is_in_si(client, runtime, credentials):
    headers = login(client, credentials)
    snap = client.get("/api/snapshot", headers=headers).json()
    latest = snap["wells"][runtime.well]["latest"]
    assert latest["wob"]["time_s"] == 104.0
    assert snap["tracks"]["standpipe_pressure"]["unit"] == "Pa" and latest["standpipe_pressure"]["value"] == 180e5
    assert client.get("/api/snapshot", params={"well": "nope"}, headers=headers).status_code == 404


def test_tracks_endpoint_serves_the_registry_with_display_units(client, runtime, credentials):
    """GET /api/tracks is the registry (what the page converts with); 1 bar = 1e5 Pa and
    1 m/h = 1/3600 m/s by definition (NIST SP 811); reads need a token as the others do."""
    assert client.get("/api/tracks").status_code == 401
    tracks = client.get("/api/tracks", headers=login(client, credentials)).json()["tracks"]
    assert list(tracks) == list(TRACKS)
    spp = tracks["standpipe_pressure"]
    assert (spp["unit"], spp["display_unit"], spp["display_factor"]) == ("Pa", "bar", 1e-5)
    assert tracks["rop"]["display_unit"] == "m/h" and tracks["rop"]["display_factor"] * (1 / 3600) == pytest.approx(1.0)
    assert tracks["mse"]["high"] is None and tracks["mse"]["producer"] == "drilltwin.twin.derived"


def test_history_returns_the_published_rows_with_null_for_absent(hub, runtime, make_auth, credentials):
    for t in range(10):
        hub.publish_frame("B-2", Frame(float(t), {"wob": 1000.0 * t} | ({"rop": 0.001 * t} if t % 2 == 0 else {})))
    client = TestClient(create_app(hub, make_auth()), base_url=BASE)
    reply = client.get("/api/history", params={"channels": "wob,rop", "seconds": 4, "well": "B-2"},
                       headers=login(client, credentials))
    assert reply.status_code == 200
    assert reply.json() == {"well": "B-2", "time_s": [5.0, 6.0, 7.0, 8.0, 9.0], "seq": 10,
                            "values": {"wob": [5e3, 6e3, 7e3, 8e3, 9e3], "rop": [None, 0.006, None, 0.008, None]}}


def test_depth_history_rows_are_means_over_each_drilled_step(hub, drilling, make_auth, credentials):
    for i in range(25):   # 1 cm of hole per frame from 2000.00 m; the first frame only sets the start
        hub.publish_frame("D-4", *drilling(float(i), i))
    client = TestClient(create_app(hub, make_auth()), base_url=BASE)
    reply = client.get("/api/depth_history", params={"channels": "hole_depth,rop", "metres": 1.0, "well": "D-4"},
                       headers=login(client, credentials))
    body = reply.json()
    assert body["depth_m"] == pytest.approx([2000.1, 2000.2])
    # frames 1..10 (2000.01..2000.10 m) and 11..20: means 2000.055 and 2000.155 m
    assert body["values"]["hole_depth"] == pytest.approx([2000.055, 2000.155])
    assert body["values"]["rop"] == pytest.approx([30 / 3600] * 2)


@pytest.mark.parametrize("params, status, text", [
    ({"channels": "wob,weight"}, 400, "unknown track 'weight'; valid: hole_depth"),
    ({"channels": " , "}, 400, "name at least one track"),
    ({"channels": "wob", "seconds": 0}, 422, "greater than 0"),
    ({"channels": "wob", "seconds": "nan"}, 422, "finite number"),
    ({"channels": "wob", "seconds": "inf"}, 422, "finite number"),
    ({"channels": "wob", "well": "Z-9"}, 404, "well 'Z-9' unknown"),
])
def test_history_bad_requests_say_what_is_wrong(client, credentials, params, status, text):
    reply = client.get("/api/history", params=params, headers=login(client, credentials))
    assert reply.status_code == status
    assert text in reply.text


# --- log-in and acting --------------------------------------------------------------------------
def test_login_then_engage_disengage_and_set_points(client, hub, runtime, credentials):
    headers = login(client, credentials)
    engaged = client.post("/api/autodriller/engage", json={}, headers=headers)
    assert engaged.status_code == 200
    assert engaged.json() == {"well": runtime.well, "accepted": True, "status": "accepted", "reasons": [],
                              "command": {"wob_n": 150e3, "omega_rad_s": 12.0}}
    refused = client.post("/api/setpoints", json={"wob_n": 300e3, "omega_rad_s": 13.0}, headers=headers).json()
    assert refused["accepted"] is False and refused["status"] == "refused"
    assert refused["reasons"] == ["rig WOB limit: WOB 300000 N above 250000 N"]
    accepted = client.post("/api/setpoints", json={"wob_n": 160e3, "omega_rad_s": 13.0, "well": runtime.well},
                           headers=headers).json()
    assert accepted["accepted"] and accepted["command"] == {"wob_n": 160e3, "omega_rad_s": 13.0}
    disengaged = client.post("/api/autodriller/disengage", headers=headers).json()
    assert disengaged["status"] == "disengaged"
    assert runtime.calls == [("engage", "driller"), ("setpoints", 300e3, 13.0, "driller"),
                             ("setpoints", 160e3, 13.0, "driller"), ("disengage", "driller")]
    assert [a["accepted"] for a in audit_of(hub, "setpoints")] == [False, True]
    assert hub.snapshot()["wells"][runtime.well]["controller"]["engaged"] is False


@pytest.mark.parametrize("path, body", [("/api/autodriller/engage", {}), ("/api/autodriller/disengage", {}),
                                        ("/api/setpoints", {"wob_n": 150e3, "omega_rad_s": 12.0})])
@pytest.mark.parametrize("token", [None, "forged-token"])
def test_acting_without_a_valid_token_is_refused_logged_and_audited(client, hub, runtime, path, body, token, caplog):
    headers = {"Authorization": f"Bearer {token}"} if token else {}
    with caplog.at_level("WARNING", logger="drilltwin.web.app"):
        reply = client.post(path, json=body, headers=headers)
    assert reply.status_code == 401 and reply.headers["www-authenticate"] == "Bearer"
    assert ("log in first" if token is None else "unknown or has expired") in reply.json()["detail"]
    assert runtime.calls == []
    action = path.rsplit("/", 1)[1]
    (event,) = audit_of(hub, action)
    assert (event["accepted"], event["status"], event["request"]["path"]) == (False, "unauthorized", path)
    assert any(action in r.getMessage() and "refused" in r.getMessage() for r in caplog.records)


def test_wrong_password_is_refused_and_audited(client, hub, credentials):
    reply = client.post("/api/login", json={"username": credentials[0], "password": "guess"})
    assert reply.status_code == 401
    assert client.post("/api/login", json={"username": "nobody", "password": "guess"}).status_code == 401
    assert [(a["user"], a["status"]) for a in audit_of(hub, "login")] == [("driller", "unauthorized"),
                                                                         ("nobody", "unauthorized")]


def test_tokens_expire_and_log_out_revokes(client, clock, credentials):
    headers = login(client, credentials)              # at t = 0 s, valid for 60 s
    clock.now = 59.0
    assert client.post("/api/autodriller/engage", headers=headers).status_code == 200
    clock.now = 60.5
    assert client.post("/api/autodriller/engage", headers=headers).status_code == 401
    headers = login(client, credentials)
    assert client.post("/api/logout", headers=headers).json() == {"user": "driller", "revoked": True}
    assert client.post("/api/autodriller/engage", headers=headers).status_code == 401


def test_set_point_body_must_be_finite_numbers(client, credentials, runtime):
    headers = login(client, credentials) | {"Content-Type": "application/json"}
    reply = client.post("/api/setpoints", content=b'{"wob_n": NaN, "omega_rad_s": 12}', headers=headers)
    assert reply.status_code == 422 and "wob_n" in reply.text
    assert client.post("/api/setpoints", json={"wob_n": 150e3}, headers=headers).status_code == 422
    assert runtime.calls == []


def test_a_well_without_runtime_gives_503(hub, make_auth, credentials):
    hub.publish_frame("C-3", Frame(0.0, {"wob": 1.0}))
    client = TestClient(create_app(hub, make_auth()), base_url=BASE)
    reply = client.post("/api/autodriller/engage", json={"well": "C-3"}, headers=login(client, credentials))
    assert reply.status_code == 503 and "no runtime has registered actions" in reply.text


def test_reading_needs_a_token_by_default(hub, runtime, make_auth, credentials):
    client = TestClient(create_app(hub, make_auth()), base_url=BASE)
    assert client.get("/api/snapshot").status_code == 401
    assert client.get("/api/history", params={"channels": "wob"}).status_code == 401
    assert client.get("/").status_code == 200        # the page itself, to log in from
    assert client.get("/api/snapshot", headers=login(client, credentials)).status_code == 200
    assert [a["status"] for a in audit_of(hub, "snapshot")] == ["unauthorized"]


# --- password hashes ---------------------------------------------------------------------------
def test_scrypt_hash_format_reproduces_rfc7914_test_vector():
    """RFC 7914 section 12: scrypt(P="password", S="NaCl", N=1024, r=8, p=16, dkLen=64)."""
    key = bytes.fromhex("fdbabe1c9d3472007856e7190d01e9fe7c6ad7cbc8237830e77376634b3731622eaf30d92e22a3886ff109279d9830"
                        "dac727afb94a83ee6d8360cbdfa2cc0640")
    stored = f"scrypt$1024$8$16${base64.b64encode(b'NaCl').decode()}${base64.b64encode(key).decode()}"
    assert verify_password("password", stored)
    assert not verify_password("Password", stored)


def test_hashes_are_salted_and_configs_with_bad_hashes_are_refused():
    a, b = hash_password("secret"), hash_password("secret")
    assert a != b and verify_password("secret", a) and verify_password("secret", b)
    with pytest.raises(ValidationError, match=r"users\['driller'\]: not a password hash"):
        AuthConfig(users={"driller": "secret"})
    with pytest.raises(ValidationError, match="n must be a power of 2"):
        AuthConfig(users={"driller": a.replace("$16384$", "$1000$", 1)})
    with pytest.raises(ValidationError, match="token_ttl_s"):
        AuthConfig(token_ttl_s=0)


# --- websocket ---------------------------------------------------------------------------------
async def _hello(url, **hello):
    ws = await connect(url.replace("http", "ws") + "/ws", open_timeout=5)
    await ws.send(json.dumps({"type": "hello"} | hello))
    return ws, json.loads(await asyncio.wait_for(ws.recv(), 5.0))


def test_websocket_hello_then_every_frame_in_batches_at_most_10_per_second(hub, runtime, serve, drilling, make_auth,
                                                                           credentials):
    for i in range(3):
        hub.publish_frame(runtime.well, *drilling(float(i), i))
    published = [3.0 + 0.01 * i for i in range(100)]

    def publish_at_100_hz():
        for i, t in enumerate(published):
            hub.publish_frame(runtime.well, *drilling(t, 3 + i))
            time.sleep(0.01)

    async def scenario(url, token):
        ws, hello = await _hello(url, token=token, seconds=60, metres=10)
        start = time.monotonic()
        worker = threading.Thread(target=publish_at_100_hz)
        worker.start()
        times, seqs, batches = [], [], []
        try:
            async with asyncio.timeout(15.0):
                while len(times) < len(published):
                    message = json.loads(await ws.recv())
                    frames = [m for m in message["messages"] if m["type"] == "frames"]
                    if frames:
                        batches.append(sum(len(f["time_s"]) for f in frames))
                        times += [t for f in frames for t in f["time_s"]]
                        seqs += [s for f in frames for s in f["seq"]]
        finally:
            worker.join(5.0)
            await ws.close()
        return hello, times, seqs, batches, time.monotonic() - start

    app = create_app(hub, make_auth())
    with serve(app) as url:
        hello, times, seqs, batches, elapsed = asyncio.run(scenario(url, token_of(app, credentials)))
    assert hello["type"] == "hello" and hello["well"] == runtime.well and hello["user"] == "driller"
    assert hello["history"]["time_s"] == [0.0, 1.0, 2.0] and hello["history"]["seq"] == 3
    assert hello["snapshot"]["wells"][runtime.well]["latest"]["wob"]["time_s"] == 2.0
    assert times == published                                   # none lost, none repeated, in order
    assert seqs == list(range(4, 104))                          # numbered on after the hello's history
    assert len(batches) <= elapsed / PUSH_INTERVAL_S + 1         # sends are >= 0.1 s apart
    assert max(batches) > 1


def test_websocket_needs_a_token_by_default(hub, runtime, serve, make_auth, credentials):
    app = create_app(hub, make_auth())

    async def scenario(url, token):
        ws, first = await _hello(url, token=token)
        try:
            await asyncio.wait_for(ws.recv(), 5.0)
        except ConnectionClosed as exc:       # closed by the server after the error
            return first, exc.rcvd
        return first, None

    with serve(app) as url:
        refused, close = asyncio.run(scenario(url, None))
        ws_hello = asyncio.run(_hello_and_close(url, token_of(app, credentials)))
    assert refused == {"type": "error", "status": 401, "detail": "log in first: a token is needed"}
    assert close.code == 4401
    assert ws_hello["type"] == "hello" and ws_hello["user"] == "driller"
    assert [a["status"] for a in audit_of(hub, "view")] == ["unauthorized"]


async def _hello_and_close(url, token):
    ws, first = await _hello(url, token=token)
    await ws.close()
    return first


def test_websocket_bad_hello_is_answered_with_the_reason(hub, runtime, serve, make_auth, credentials):
    async def scenario(url, token):
        ws, first = await _hello(url, token=token, seconds=-5)
        await ws.close()
        return first
    app = create_app(hub, make_auth())
    with serve(app) as url:
        assert asyncio.run(scenario(url, token_of(app, credentials))) == {"type": "error", "status": 400,
                                              "detail": "hello seconds = -5: must be a number > 0"}
