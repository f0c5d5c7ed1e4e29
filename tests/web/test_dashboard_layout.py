"""The dashboard at 1366×768 in a real headless Chromium (as test_browser.py; skipped without
it unless DRILLTWIN_REQUIRE_BROWSER=1): no horizontal scroll, and the time and depth logs, the
set-point panel and the advisory list inside the viewport, with the alarm banner showing. The
screenshot is saved to tmp_path; the assertions are on element bounding boxes, not pixels."""

import time

from test_browser import browser, wait_until  # noqa: F401  (browser: the fixture)
from test_dashboard_items import WELL, alarm, feeding
from test_manual_driving import open_dashboard

from drilltwin.io.advisory import Advisory
from drilltwin.web.app import create_app

WIDTH, HEIGHT = 1366, 768
INSIDE = ("#time-tracks", "#depth-tracks", "#autodriller", "#setpoint-form", "#send-setpoint", "#action-result",
          "#advisories", "#alarm-banner", "#readouts", "header")


def box(page, selector: str) -> dict:
    return page.evaluate(f"(() => {{ const r = document.querySelector({selector!r}).getBoundingClientRect(); "
                         "return {left: r.left, top: r.top, right: r.right, bottom: r.bottom}; })()")


def test_the_dashboard_fits_1366_by_768(browser, hub, runtime, make_auth, serve, drilling, credentials,  # noqa: F811
                                        tmp_path):
    with feeding(hub, drilling), serve(create_app(hub, make_auth())) as url:
        context = browser.new_context(viewport={"width": WIDTH, "height": HEIGHT})
        try:
            page = open_dashboard(context, url, credentials)
            for i in range(6):
                hub.publish_advisory(WELL, Advisory(time.time(), "warning", "STICK_SLIP", f"raise rotary speed {i}",
                                                    0.8, ("bit speed reaches 0 every torsional period",)))
            hub.publish_advisory(WELL, alarm("KICK", "kick alarm: flow-check the well (vote 2.4, alarm at 2)"))
            page.wait_for_selector("#alarm-banner", state="visible")
            wait_until(page, "document.querySelectorAll('#advisories li').length >= 7")
            wait_until(page, "(document.getElementById('time-tracks').data || []).some(t => t.x.length > 5)")
            wait_until(page, "(document.getElementById('depth-tracks').data || []).length > 0")
            page.wait_for_timeout(1500)            # the logs' next redraws, at the viewport's size
            page.screenshot(path=str(tmp_path / "dashboard_1366x768.png"))
            assert (tmp_path / "dashboard_1366x768.png").stat().st_size > 10_000

            width = page.evaluate("[document.documentElement.scrollWidth, document.documentElement.clientWidth]")
            assert width[0] <= width[1] == WIDTH, f"horizontal scroll: content {width[0]} px wide in {width[1]} px"
            for selector in INSIDE:
                b = box(page, selector)
                assert b["left"] >= 0 and b["top"] >= 0 and b["right"] <= WIDTH and b["bottom"] <= HEIGHT, (selector, b)
                assert b["right"] - b["left"] > 0 and b["bottom"] - b["top"] > 0, (selector, b)
            logs = box(page, "#time-tracks"), box(page, "#depth-tracks")
            assert all(b["bottom"] - b["top"] >= 400 for b in logs), logs        # the logs keep most of the height
            assert box(page, "#time-tracks")["right"] <= box(page, "#depth-tracks")["left"] <= \
                box(page, "#autodriller")["left"]                                 # three columns side by side
            first = box(page, "#advisories li")
            assert first["bottom"] <= box(page, "#advisories")["bottom"] <= HEIGHT   # the newest advisory shows
            assert page.errors == []
        finally:
            context.close()
