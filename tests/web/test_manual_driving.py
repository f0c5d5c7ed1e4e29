"""Manual driving and the auto-driller panel in a real headless Chromium (issue 13).

The live demo (drilltwin.live.demo_twin: virtual rig → WITS0 and OPC UA → twin → safety
envelope → OPC UA set points → rig, with the dashboard, all on 127.0.0.1) with the fixed
policy at 10× real time: a driller logs in, takes over, sends WOB and RPM, and the virtual
rig's target follows and the page shows it; a WOB above the rig's limit is refused on screen
with the envelope's reason in driller units; a disengage reads as done, not refused. The plan
plot and the operating point on the stability map are checked on the fake publisher's hub.

Chromium as in test_browser.py (skipped without it unless DRILLTWIN_REQUIRE_BROWSER=1).
Bounded: the demo starts within 60 s, every page wait within 10 s (the whole module < 90 s).
"""

import dataclasses
import math
import time

import pytest
from fastapi.testclient import TestClient
from test_browser import TIMEOUT_MS, browser, log_in, wait_until  # noqa: F401  (browser: the fixture)

from drilltwin.cli.twin import DEMO_WELL
from drilltwin.config import load_scenario
from drilltwin.control.envelope import Command, Decision, Status
from drilltwin.live import DemoOptions, demo_twin
from drilltwin.twin.hub import ControllerState
from drilltwin.web.app import create_app

RPM = 60 / (2 * math.pi)
SPEEDUP = 10.0
START_TIMEOUT_S = 60.0
PAGE_LOAD_TIMEOUT_MS = 30_000
"""The page's load: plotly (4.6 MB) alone took 7.6-9.9 s to load and run in headless Chromium
on this 2-core machine at a load average of 13, over test_browser's 10 s."""
RESULT = "document.getElementById('action-result')"


@pytest.fixture
def demo(loop, tmp_path):
    """The live demo with the fixed policy, running on the module's background event loop."""
    options = DemoOptions(policy="fixed", speedup=SPEEDUP, port=0, out=tmp_path)
    context = demo_twin(load_scenario(DEMO_WELL), options)
    running = loop.run(context.__aenter__(), START_TIMEOUT_S)
    try:
        yield running
    finally:
        loop.run(context.__aexit__(None, None, None), 30.0)


def open_dashboard(context, url, credentials):
    """test_browser.open_page, with PAGE_LOAD_TIMEOUT_MS for the first load, logged in with
    credentials (user, password)."""
    page = context.new_page()
    page.set_default_timeout(TIMEOUT_MS)
    page.errors = []
    page.on("console", lambda m: page.errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: page.errors.append(str(e)))
    page.goto(url + "/", timeout=PAGE_LOAD_TIMEOUT_MS)
    wait_until(page, "document.getElementById('conn').dataset.state === 'login'", PAGE_LOAD_TIMEOUT_MS / 1000)
    log_in(page, *credentials)
    wait_until(page, "document.getElementById('conn').dataset.state === 'live'")
    return page


def rig_target(loop, demo) -> tuple[float, float]:
    """The virtual rig's target (WOB [N], rotary speed [rad/s]), read in the rig's own thread."""
    return loop.call(lambda: demo.side.rig.target)


def outcome(page, outcome_now: str) -> str:
    """The action result's text once its outcome is `outcome_now`."""
    wait_until(page, f"{RESULT}.dataset.outcome === '{outcome_now}'")
    return page.inner_text("#action-result")


def send(page, wob_kn: float, rpm: float) -> None:
    page.fill("#propose-wob", f"{wob_kn:g}")
    page.fill("#propose-rpm", f"{rpm:g}")
    page.evaluate(f"{RESULT}.dataset.outcome = 'none'")
    page.click("#send-setpoint")


def test_the_manual_route_needs_a_log_in_and_returns_the_runtime_decision(hub, runtime, make_auth, credentials):
    taken = []

    def manual(user: str) -> Decision:
        taken.append(user)
        return Decision(True, Command(150e3, 12.0), (), Status.ACCEPTED)

    hub.register_actions(runtime.well, dataclasses.replace(runtime.actions(), manual=manual))
    client = TestClient(create_app(hub, make_auth()), base_url="http://127.0.0.1")
    refused = client.post("/api/autodriller/manual", json={})
    assert refused.status_code == 401 and taken == []
    assert [a["status"] for a in hub.snapshot()["audit"] if a["action"] == "manual"] == ["unauthorized"]
    token = client.post("/api/login", json=dict(zip(("username", "password"), credentials))).json()["token"]
    reply = client.post("/api/autodriller/manual", json={}, headers={"Authorization": f"Bearer {token}"})
    assert reply.status_code == 200, reply.text
    assert reply.json() == {"well": runtime.well, "accepted": True, "status": "accepted", "reasons": [],
                            "command": {"wob_n": 150e3, "omega_rad_s": 12.0}}
    assert taken == [credentials[0]]


def test_a_driller_takes_over_and_drives_the_rig_from_the_page(browser, demo, loop):  # noqa: F811
    started = time.monotonic()
    max_wob_n = demo.twin.limits.max_wob_n
    context = browser.new_context()
    try:
        page = open_dashboard(context, demo.url, (demo.web_user, demo.web_password))
        page.select_option("#force-unit", "kN")
        page.select_option("#window", "120")          # a short log: less for a loaded machine to draw
        # the rig streams (the readouts are built once the page has the track registry)
        wait_until(page, "(document.querySelector('#ro-wob .value')?.textContent ?? '–') !== '–'")

        page.click("#manual")
        text = outcome(page, "accepted")
        assert text.startswith("Take over: accepted; rig set point"), text
        wait_until(page, "document.getElementById('ad-engaged').textContent === 'MANUAL'")
        assert page.inner_text("#ad-mode") == "fixed"

        # inside the envelope: the rig's target follows, the page shows set point and actual
        send(page, 100, 180)
        text = outcome(page, "accepted")
        assert text.startswith("Set point: accepted; rig set point 100 kN, 180 rpm"), text
        wob, omega = rig_target(loop, demo)
        assert wob == pytest.approx(100e3, rel=1e-9) and omega * RPM == pytest.approx(180, rel=1e-9)
        wait_until(page, "document.getElementById('sp-wob').textContent === '100' && "
                         "document.getElementById('sp-rpm').textContent === '180'")
        # the rig ramps at 0.5 rad/s² (4.8 rpm/s) of rig time: at 10× 13.5 rpm take 0.3 s
        wait_until(page, "Math.abs(Number(document.getElementById('act-rpm').textContent) - 180) < 2")

        # above the rig's WOB limit: refused on screen with the reason in kN, the rig holds
        send(page, 150, 180)
        text = outcome(page, "refused")
        limit_kn = f"{max_wob_n / 1e3:.4g}"
        assert text.startswith("Set point: refused; the rig holds 100 kN, 180 rpm"), text
        assert f"rig WOB limit: WOB 150 kN above {limit_kn} kN" in text, text
        assert "Decision(" not in text and " N " not in text and "rad/s" not in text, text
        assert rig_target(loop, demo) == (wob, omega)
        wait_until(page, f"(document.querySelector('#audit li')?.textContent ?? '').includes('above {limit_kn} kN')")

        page.evaluate(f"{RESULT}.dataset.outcome = 'none'")
        page.click("#disengage")
        text = outcome(page, "accepted")
        assert text.startswith("Disengage: done (disengaged)"), text
        wait_until(page, "document.getElementById('ad-engaged').textContent === 'DISENGAGED'")
        assert "no plan" in page.evaluate("JSON.stringify(document.getElementById('ad-plan').layout.annotations)")
        assert page.errors == []
    finally:
        context.close()
    assert time.monotonic() - started < 90, "the brief bounds this test to 90 s"


def test_the_panel_plots_the_plan_and_the_map_the_operating_point_now(browser, hub, make_auth, serve,  # noqa: F811
                                                                       publish, example_map, credentials):
    t0 = time.time()
    plan = ((t0, t0 + 0.1, t0 + 0.2), (150e3, 160e3, 170e3), (12.0, 13.0, 14.0))
    with publish(hub, 20.0) as publisher, serve(create_app(hub, make_auth())) as url:
        context = browser.new_context()
        try:
            page = open_dashboard(context, url, credentials)
            page.select_option("#force-unit", "kN")
            hub.publish_controller_state(publisher.well, ControllerState(t0, True, "nmpc", 0.0123, 2, "ok", plan))
            # the map's own point is an old one: the page marks where the rig is now (12 rad/s)
            hub.publish_stability_map(publisher.well, example_map, (100e3, 6.0))
            traces = wait_until(page, "(() => { const gd = document.getElementById('ad-plan'); "
                                      "return gd.data && gd.data.length === 2 && gd.layout.yaxis.title.text === 'WOB [kN]' "
                                      "? gd.data.map(t => [t.x, t.y]) : null; })()")
            (x_wob, y_wob), (x_rpm, y_rpm) = traces
            assert x_wob == x_rpm == pytest.approx([0.0, 0.1, 0.2], abs=1e-6)
            assert y_wob == pytest.approx([150, 160, 170]) and y_rpm == pytest.approx([w * RPM for w in plan[2]])
            assert page.inner_text("#ad-mode") == "nmpc" and page.inner_text("#ad-solve") == "12.3 ms"
            assert page.inner_text("#ad-fallbacks") == "2"
            point = ("(() => { const d = document.getElementById('stability-map').data; "
                     "const p = d && d.find(t => t.name === 'operating point'); return p ? [p.x[0], p.y[0]] : null; })()")
            wait_until(page, f"(() => {{ const p = {point}; return p && Math.abs(p[0] - {12.0 * RPM}) < 1e-6; }})()")
            _, wob_kn = page.evaluate(point)
            assert 145 <= wob_kn <= 155          # the fake frames' WOB: 150 ± 5 kN
            assert page.errors == []
        finally:
            context.close()
