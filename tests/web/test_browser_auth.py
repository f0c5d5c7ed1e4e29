"""Issue 14 in a real headless Chromium (as test_browser.py: Debian's /usr/bin/chromium, driven by
playwright; skipped without it unless DRILLTWIN_REQUIRE_BROWSER=1): the dashboard refuses reads
without a token, the page shows its log-in form and no data, and once logged in it reads with
its token (fetch and websocket); logging out stops the reads."""

import pytest
from test_browser import LAST_TIME, browser, log_in, wait_until  # noqa: F401  (browser: the fixture)

from drilltwin.web.app import create_app

STATE = "document.getElementById('conn').dataset.state"
FETCH = ("async ([path, token]) => "
         "(await fetch(path, token ? {headers: {Authorization: `Bearer ${token}`}} : {})).status")
WS_HELLO = """token => new Promise(resolve => {
  const ws = new WebSocket(`ws://${location.host}/ws`);
  ws.onopen = () => ws.send(JSON.stringify({type: "hello", token}));
  ws.onmessage = event => {
    const m = JSON.parse(event.data);
    if (m.type === "hello") { ws.close(); resolve(["hello", m.user]); }
  };
  ws.onclose = event => resolve(["closed", event.code]);
})"""


@pytest.fixture
def url(hub, make_auth, serve, publish):
    """A server whose hub gets 20 frames a second; anonymous viewing is not opted in."""
    with publish(hub, 20.0), serve(create_app(hub, make_auth())) as base:
        yield base


@pytest.fixture
def context(browser):
    context = browser.new_context()
    yield context
    context.close()


def fresh_page(context, url):
    page = context.new_page()
    page.errors, page.api = [], []
    page.on("console", lambda m: page.errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: page.errors.append(str(e)))
    page.on("request", lambda r: page.api.append((r.url, r.headers.get("authorization")))
            if "/api/" in r.url else None)
    page.goto(url + "/")
    return page


def test_without_a_token_the_page_shows_the_log_in_form_and_no_data(context, url):
    page = fresh_page(context, url)
    wait_until(page, f"{STATE} === 'login'")
    page.wait_for_timeout(1500)                                  # frames arrive at 20 Hz meanwhile
    assert page.evaluate(STATE) == "login" and page.inner_text("#conn") == "log in to view"
    assert page.is_visible("#login-form") and not page.is_visible("#session")
    assert page.evaluate("document.getElementById('time-tracks').data") is None
    assert page.evaluate("document.getElementById('audit').children.length") == 0
    assert [u for u, _ in page.api if "/api/tracks" in u] == []   # it asked /api/session, read nothing
    assert page.errors == []
    # the server itself refuses the reads: the API without or with a forged token, the websocket
    for path in ("/api/snapshot", "/api/tracks", "/api/history?channels=wob"):
        assert page.evaluate(FETCH, [path, None]) == 401
        assert page.evaluate(FETCH, [path, "forged-token"]) == 401
    assert page.evaluate(WS_HELLO, None) == ["closed", 4401]
    assert page.evaluate(WS_HELLO, "forged-token") == ["closed", 4401]


def test_a_dead_token_held_by_the_page_is_dropped_for_the_log_in_form(context, url):
    page = fresh_page(context, url)
    page.evaluate("sessionStorage.setItem('drilltwin.token', 'expired-token'); "
                  "sessionStorage.setItem('drilltwin.user', 'driller')")
    page.reload()
    wait_until(page, f"{STATE} === 'login'")
    assert page.is_visible("#login-form")
    assert page.evaluate("sessionStorage.getItem('drilltwin.token')") is None


def test_after_logging_in_the_page_reads_with_its_token(context, url, credentials):
    page = fresh_page(context, url)
    log_in(page, *credentials)
    wait_until(page, f"{STATE} === 'live'")
    count0 = wait_until(page, LAST_TIME)[0]
    wait_until(page, f"({LAST_TIME})()[0] > {count0}")          # the websocket pushes frames
    token = page.evaluate("sessionStorage.getItem('drilltwin.token')")
    assert token and page.evaluate(FETCH, ["/api/snapshot", token]) == 200
    assert page.evaluate(WS_HELLO, token) == ["hello", "driller"]
    reads = [(u, auth) for u, auth in page.api if "/api/tracks" in u]
    assert reads and all(auth == f"Bearer {token}" for _, auth in reads)
    assert page.errors == []

    page.click("#logout-button")                                # the server closes the websocket
    wait_until(page, f"{STATE} === 'login'")
    assert page.is_visible("#login-form")
    assert page.evaluate(FETCH, ["/api/snapshot", token]) == 401
