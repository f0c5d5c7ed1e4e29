"""Fuzzing the dashboard's HTTP API (hypothesis, 2,600 cases in all, each under 2 s) through
FastAPI's TestClient on an app over a real TwinHub with a well's frames and a runtime's actions:
random query strings, JSON and raw bodies, tokens, Host headers and client addresses.

Properties: no request raises in the app (TestClient re-raises it) and none is answered 500;
every answer is JSON or the page's own files; an action is only taken with the right token.
"""

import json
import math
import time

import pytest
from fastapi.testclient import TestClient
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drilltwin.control.envelope import Command, Decision, Status
from drilltwin.io.channels import TRACKS, Frame
from drilltwin.twin.hub import Actions, TwinHub
from drilltwin.web.app import create_app
from drilltwin.web.auth import AuthConfig, Authenticator, hash_password

CASE = dict(deadline=2000, derandomize=True, database=None,
            suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
WELL, USER, PASSWORD = "A-1", "driller", "fuzz password"
BUDGET_S = 2.0
MAX_WOB_N = 250e3

PRINTABLE = st.characters(min_codepoint=0x20, max_codepoint=0x7E)
HEADER_TEXT = st.text(PRINTABLE, max_size=60)
ANY_TEXT = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=40)
EDGE_NUMBERS = st.sampled_from(["inf", "-inf", "Infinity", "nan", "NaN", "1e309", "-1e309", "0", "-0", "1e-320",
                                "5e-324", "1e308", " 5", "0x10", "1_0", "1e", "", "10**10**10", "1" * 5000, "600"])
NUMBER_TEXT = st.one_of(EDGE_NUMBERS, st.floats().map(repr), st.integers().map(str),
                        st.integers(min_value=10 ** 300).map(str))
CHANNELS = st.one_of(
    st.lists(st.sampled_from(list(TRACKS)), min_size=1, max_size=4).map(",".join),
    st.lists(st.sampled_from(list(TRACKS) + ["weight", "", " ", "wob,", "__class__", "wob " * 200]),
             max_size=5).map(",".join))
WELL_TEXT = st.sampled_from([WELL, "Z-9", "A-1\x00", ""]) | ANY_TEXT
QUERY = st.one_of(
    st.fixed_dictionaries({}, optional={"channels": CHANNELS, "seconds": NUMBER_TEXT, "metres": NUMBER_TEXT,
                                        "well": WELL_TEXT}),
    st.dictionaries(st.sampled_from(["channels", "seconds", "metres", "well", "tracks", "x"]) | ANY_TEXT,
                    st.one_of(NUMBER_TEXT, ANY_TEXT, CHANNELS, WELL_TEXT), max_size=4))
READ_PATHS = st.sampled_from(["/api/tracks", "/api/snapshot", "/api/history", "/api/depth_history", "/api/session",
                              "/", "/static/app.js", "/static/../auth.py", "/static/%2e%2e/auth.py", "/api/nothing",
                              "/ws", "/api/login"])
ACT_PATHS = st.sampled_from(["/api/login", "/api/logout", "/api/autodriller/engage", "/api/autodriller/disengage",
                             "/api/autodriller/manual", "/api/setpoints"])
JSON_VALUE = st.recursive(st.none() | st.booleans() | st.floats() | st.integers() | ANY_TEXT,
                          lambda inner: st.lists(inner, max_size=4) | st.dictionaries(ANY_TEXT, inner, max_size=4),
                          max_leaves=12)
NUMBER = st.one_of(st.floats(), st.integers(), st.integers(min_value=10 ** 300), NUMBER_TEXT, st.none())
SHAPED = st.one_of(
    st.fixed_dictionaries({"wob_n": NUMBER, "omega_rad_s": NUMBER}, optional={"well": st.none() | ANY_TEXT}),
    st.fixed_dictionaries({"username": st.sampled_from([USER, "", "nobody"]) | ANY_TEXT,
                           "password": st.sampled_from([PASSWORD, ""]) | ANY_TEXT}),
    st.fixed_dictionaries({}, optional={"well": st.sampled_from([WELL, None, "Z-9", 5, [], {}])}))
RAW_BODY = st.one_of(st.binary(max_size=200),
                     st.sampled_from([b"[" * 100_000, b"{" * 5000, b'{"wob_n": 1' + b"0" * 5000, b"\xff\xfe", b"null",
                                      b'"x"', b"NaN", b""]))


def decision(wob_n: float = 150e3, omega_rad_s: float = 12.0) -> Decision:
    return Decision(True, Command(wob_n, omega_rad_s), (), Status.ACCEPTED)


class Runtime:
    """The well's actions: engage, disengage and manual accepted, a WOB above MAX_WOB_N refused."""

    def __init__(self):
        self.calls = 0

    def act(self, user: str) -> Decision:
        self.calls += 1
        return decision()

    def propose(self, wob_n: float, omega_rad_s: float, user: str) -> Decision:
        self.calls += 1
        if not (math.isfinite(wob_n) and math.isfinite(omega_rad_s)):
            raise AssertionError(f"a non-finite set point reached the runtime: {wob_n!r}, {omega_rad_s!r}")
        if wob_n > MAX_WOB_N:
            return Decision(False, Command(150e3, 12.0), (f"WOB {wob_n:g} N above {MAX_WOB_N:g} N",), Status.REFUSED)
        return decision(wob_n, omega_rad_s)


@pytest.fixture(scope="module")
def api():
    """(app, a valid token, the runtime) over a hub with 200 frames of one well."""
    hub = TwinHub()
    for i in range(200):
        hub.publish_frame(WELL, Frame(1000.0 + i, {"hole_depth": 2000.0 + 0.01 * i, "bit_depth": 2000.0 + 0.01 * i,
                                                   "wob": 150e3, "rotary_speed": 12.0, "rop": 0.008}))
    runtime = Runtime()
    hub.register_actions(WELL, Actions(runtime.act, runtime.act, runtime.propose, runtime.act))
    auth = Authenticator(AuthConfig(users={USER: hash_password(PASSWORD, n=2 ** 10)}, login_burst=1000))
    app = create_app(hub, auth, host_names=("rtoc.example",))
    token = TestClient(app, base_url="http://127.0.0.1").post(
        "/api/login", json={"username": USER, "password": PASSWORD}).json()["token"]
    return app, token, runtime


def headers_of(data, token: str) -> dict[str, str]:
    auth = data.draw(st.sampled_from(["right", "right", "none", "wrong", "junk"]))
    headers = {"right": {"Authorization": f"Bearer {token}"}, "wrong": {"Authorization": "Bearer forged"},
               "junk": {"Authorization": data.draw(HEADER_TEXT)}, "none": {}}[auth]
    host = data.draw(st.sampled_from(["127.0.0.1", "127.0.0.1:8000", "localhost", "rtoc.example", None]) | HEADER_TEXT)
    if host is not None:
        headers["Host"] = host
    if data.draw(st.booleans()):
        headers[data.draw(st.sampled_from(["Content-Type", "Origin", "X-Forwarded-For", "Accept", "Cookie"]))] = \
            data.draw(HEADER_TEXT)
    return headers


def client_of(app, data) -> TestClient:
    address = data.draw(st.sampled_from(["127.0.0.1", "10.0.0.1", "10.0.0.2", "::1", "testclient"]))
    return TestClient(app, base_url="http://127.0.0.1", client=(address, 50000))


def check(call, head: bool = False) -> None:
    """call() answers within BUDGET_S, not with a 500, as JSON (or a file of the page's own);
    head: a HEAD request (no body)."""
    start = time.monotonic()
    reply = call()
    elapsed = time.monotonic() - start
    assert elapsed < BUDGET_S, f"answered after {elapsed:.2f} s"
    assert reply.status_code < 500 or reply.status_code == 503, reply.text[:500]
    kind = reply.headers.get("content-type", "")
    assert kind.startswith(("application/json", "text/html", "text/javascript", "text/css")), (reply.status_code, kind)
    if kind.startswith("application/json") and not head:
        json.loads(reply.text)


@settings(max_examples=800, **CASE)
@given(data=st.data())
def test_reads_with_any_query_and_headers(api, data):
    app, token, _ = api
    path, query, headers = data.draw(READ_PATHS), data.draw(QUERY), headers_of(data, token)
    check(lambda: client_of(app, data).get(path, params=query, headers=headers))


@settings(max_examples=400, **CASE)
@given(data=st.data())
def test_history_spans_with_a_token(api, data):
    """The rows routes past the token and Host checks, with any span (finite or not)."""
    app, token, _ = api
    path, span = data.draw(st.sampled_from([("/api/history", "seconds"), ("/api/depth_history", "metres")]))
    query = {"channels": data.draw(CHANNELS), span: data.draw(NUMBER_TEXT)}
    if data.draw(st.booleans()):
        query["well"] = data.draw(WELL_TEXT)
    check(lambda: client_of(app, data).get(path, params=query, headers={"Authorization": f"Bearer {token}"}))


@settings(max_examples=700, **CASE)
@given(data=st.data())
def test_actions_with_any_json_body(api, data):
    app, token, runtime = api
    path, headers = data.draw(ACT_PATHS), headers_of(data, token)
    body = data.draw(SHAPED | JSON_VALUE)
    content = json.dumps(body, allow_nan=True).encode()
    headers.setdefault("Content-Type", "application/json")
    calls = runtime.calls
    check(lambda: client_of(app, data).post(path, content=content, headers=headers))
    if headers.get("Authorization") != f"Bearer {token}":
        assert runtime.calls == calls, "an action was taken without the right token"


@settings(max_examples=700, **CASE)
@given(data=st.data())
def test_any_method_path_and_raw_body(api, data):
    app, token, _ = api
    method = data.draw(st.sampled_from(["GET", "POST", "PUT", "DELETE", "PATCH", "OPTIONS", "HEAD"]))
    path = data.draw(READ_PATHS | ACT_PATHS | st.text(PRINTABLE, max_size=40).map(lambda p: "/" + p.lstrip("/")))
    headers = headers_of(data, token)
    body = data.draw(RAW_BODY)
    check(lambda: client_of(app, data).request(method, path, content=body, headers=headers), method == "HEAD")
