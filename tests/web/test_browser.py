"""The dashboard in a real headless Chromium (Debian's /usr/bin/chromium, driven by playwright;
no browser download), served by uvicorn on 127.0.0.1 and fed by a fake publisher at 20 Hz.

Without Chromium these tests skip, unless DRILLTWIN_REQUIRE_BROWSER=1, which makes them fail.
Install it with `apt-get install -y chromium`.
"""

import os
import time
from pathlib import Path
from urllib.parse import urlparse

import httpx
import pytest

from drilltwin.web.app import create_app

CHROMIUM = Path(os.environ.get("DRILLTWIN_CHROMIUM", "/usr/bin/chromium"))
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
TIMEOUT_MS = 10_000


@pytest.fixture(scope="module")
def browser():
    if not CHROMIUM.is_file():
        reason = f"Chromium not found at {CHROMIUM}; install Debian's package: apt-get install -y chromium"
        if os.environ.get("DRILLTWIN_REQUIRE_BROWSER") == "1":
            pytest.fail(reason + " (DRILLTWIN_REQUIRE_BROWSER=1)")
        pytest.skip(reason)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        yield chromium
        chromium.close()


@pytest.fixture
def live(hub, make_auth, serve, publish):
    """(base URL, the fake runtime) of a server whose hub gets 20 frames a second."""
    with publish(hub, 20.0) as publisher, serve(create_app(hub, make_auth())) as url:
        yield url, publisher.runtime


def wait_until(page, expression: str, timeout_s: float = TIMEOUT_MS / 1000):
    """Poll `expression` with page.evaluate until it is truthy (page.wait_for_function would
    compile it with eval, which the page's Content-Security-Policy forbids, rightly)."""
    deadline = time.monotonic() + timeout_s
    while not (value := page.evaluate(expression)):
        if time.monotonic() > deadline:
            raise AssertionError(f"not true within {timeout_s} s: {expression}")
        time.sleep(0.05)
    return value


def log_in(page, user: str, password: str) -> None:
    """Log in through the page's form, which it shows while reads are refused."""
    wait_until(page, "document.getElementById('conn').dataset.state === 'login'")
    page.fill("#username", user)
    page.fill("#password", password)
    page.click("#login-button")
    page.wait_for_selector(f"#session-user:has-text('{user}')")


def open_page(context, url, credentials=None):
    """A page at url that records console errors and every request, once its websocket is live
    (after logging in through the form with credentials, (user, password), if given)."""
    page = context.new_page()
    page.set_default_timeout(TIMEOUT_MS)
    page.errors, page.requests = [], []
    page.on("console", lambda m: page.errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: page.errors.append(str(e)))
    page.on("request", lambda r: page.requests.append(r.url))
    page.on("websocket", lambda ws: page.requests.append(ws.url))
    page.goto(url + "/")
    if credentials:
        log_in(page, *credentials)
    wait_until(page, "document.getElementById('conn').dataset.state === 'live'")
    return page


@pytest.fixture
def page(browser, live, credentials):
    """A fresh page in its own context (no shared session storage), logged in through the form."""
    context = browser.new_context()
    yield open_page(context, live[0], credentials)
    context.close()


LAST_TIME = "() => { const gd = document.getElementById('time-tracks'); const y = gd.data && gd.data[0].y; " \
            "return y && y.length ? [y.length, y[y.length - 1]] : null; }"


def test_page_loads_without_errors_or_external_requests(page):
    wait_until(page, LAST_TIME)
    wait_until(page, "document.querySelectorAll('#advisories li').length > 0")
    wait_until(page, "document.getElementById('stability-map').data.length >= 3")   # map, boundary, point
    assert page.errors == []
    assert page.requests, "no request recorded"
    assert all(urlparse(u).hostname == "127.0.0.1" for u in page.requests), page.requests
    assert any(u.endswith("/vendor/plotly.min.js") for u in page.requests)
    assert any(urlparse(u).scheme == "ws" for u in page.requests)
    assert page.inner_text("#ro-wob .unit") == "t" and page.inner_text("#ro-rop .unit") == "m/h"
    assert page.inner_text("#ro-standpipe_pressure .value") == "180"            # 180e5 Pa in bar


def test_tracks_update_from_the_websocket(page):
    wait_until(page, LAST_TIME)
    count0, last0 = page.evaluate(LAST_TIME)
    page.wait_for_timeout(2000)
    count1, last1 = page.evaluate(LAST_TIME)
    assert count1 > count0 and last1 > last0
    # the time axis is in ms since the epoch (plotly date axis): the newest point is about now
    assert abs(page.evaluate("Date.now()") - last1) < 10_000


def test_engage_without_login_is_refused(browser, hub, make_auth, serve, publish):
    """Anonymous viewing opted in: the page shows the rig without a log-in; acting is refused."""
    context = browser.new_context()
    try:
        with publish(hub, 20.0) as publisher, serve(create_app(hub, make_auth(anonymous_read=True))) as url:
            page = open_page(context, url)
            wait_until(page, LAST_TIME)
            page.click("#engage")
            wait_until(page, "document.getElementById('action-result').dataset.outcome === 'refused'")
            assert "401" in page.inner_text("#action-result") and "log in first" in page.inner_text("#action-result")
            assert httpx.post(url + "/api/autodriller/engage", json={}, timeout=5.0).status_code == 401
            assert publisher.runtime.calls == []
    finally:
        context.close()


def test_engage_after_logging_in_through_the_form(page, live):
    runtime = live[1]
    page.wait_for_selector("#session-user:has-text('driller')")     # logged in by the page fixture
    page.click("#engage")
    wait_until(page, "document.getElementById('action-result').dataset.outcome === 'accepted'")
    assert page.inner_text("#action-result").startswith("Engage: accepted")
    wait_until(page, "document.getElementById('ad-engaged').dataset.engaged === 'true'")  # pushed back
    assert runtime.calls == [("engage", "driller")]
    assert page.errors == []


def test_page_shows_a_lost_connection_and_reconnects(browser, hub, make_auth, serve, publish, credentials):
    app = create_app(hub, make_auth())
    context = browser.new_context()
    try:
        with publish(hub, 20.0):
            with serve(app) as url:
                page = open_page(context, url, credentials)
            # the server is gone: the page says so and keeps trying
            wait_until(page, "document.getElementById('conn').dataset.state === 'reconnecting'")
            assert "reconnecting in" in page.inner_text("#conn")
            with serve(app, port=urlparse(url).port):   # the page retries at most 3 s apart
                wait_until(page, "document.getElementById('conn').dataset.state === 'live'", 20.0)
                count0 = page.evaluate(LAST_TIME)[0]
                wait_until(page, f"({LAST_TIME})()[0] > {count0}")
    finally:
        context.close()
