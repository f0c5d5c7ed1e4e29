"""The dashboard items of issue 14, at the API and the page: default track scales from the
registry (GET /api/tracks) and a per-track fix/unfix control remembered in localStorage; flow
in/out and pit tracks; an alarm banner that the driller acknowledges and that comes back on a
new alarm; one clock (rig time, UTC) for audit and advisories; a disengage in the audit list
reads as done, not refused; an internal error goes to the log, not into an advisory.

Page tests in a real headless Chromium as in test_browser.py (skipped without it unless
DRILLTWIN_REQUIRE_BROWSER=1), at 1366×768, logged in; every wait bounded (10 s; the first page
load 30 s, as test_manual_driving's). The clock test starts the live demo (bounded: 60 s).
"""

import asyncio
import contextlib
import logging
import math
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from fastapi.testclient import TestClient
from test_browser import browser, wait_until  # noqa: F401  (browser: the fixture)
from test_manual_driving import open_dashboard

from drilltwin.cli.twin import DEMO_WELL
from drilltwin.config import load_scenario
from drilltwin.control.envelope import EnvelopeLimits
from drilltwin.control.policy import BasePolicy, Proposal
from drilltwin.io.advisory import Advisory
from drilltwin.io.channels import TRACKS, Channel
from drilltwin.io.store import open_store
from drilltwin.live import DemoOptions, demo_twin
from drilltwin.sim.stability_map import StabilityMap
from drilltwin.twin import RigSettings, VirtualRig
from drilltwin.twin._advisor_stream import AdvisorStream
from drilltwin.twin.hub import TwinHub
from drilltwin.twin.runtime import Twin, TwinSettings
from drilltwin.web.app import create_app

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
RPM = 60 / (2 * math.pi)
WELL = "A-1"


def token(client: TestClient, credentials) -> dict:
    reply = client.post("/api/login", json=dict(zip(("username", "password"), credentials)))
    assert reply.status_code == 200, reply.text
    return {"Authorization": f"Bearer {reply.json()['token']}"}


# --- scales ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("name, low, high, factor", [
    ("wob", 0, 300, 1e-3),                     # kN
    ("rotary_speed", 0, 250, RPM),             # rpm
    ("surface_torque", 0, 40, 1e-3),           # kN·m
    ("rop", 0, 100, 3600),                     # m/h
    ("standpipe_pressure", 0, 350, 1e-5),      # bar
    ("flow_in", 0, 4000, 60_000),              # L/min
    ("flow_out", 0, 4000, 60_000),
])
def test_api_tracks_serves_the_default_scale_of_each_track_in_si(hub, make_auth, credentials, name, low, high,
                                                                 factor):
    client = TestClient(create_app(hub, make_auth()), base_url="http://127.0.0.1")
    served = client.get("/api/tracks", headers=token(client, credentials)).json()["tracks"][name]
    assert served["scale"] == pytest.approx([low / factor, high / factor], rel=1e-12)


def test_pit_tracks_have_a_scale_in_cubic_metres_and_a_track_without_one_autoscales():
    assert TRACKS["pit_gain"].display_unit == TRACKS["pit_volume"].display_unit == "m³"
    assert TRACKS["pit_gain"].scale[0] < 0 < TRACKS["pit_gain"].scale[1]
    assert TRACKS["pit_volume"].scale[0] == 0 and TRACKS["pit_volume"].scale[1] > 0
    assert TRACKS["gamma_ray"].scale is None and TRACKS["gamma_ray"].to_dict()["scale"] is None


@pytest.mark.parametrize("scale, message", [
    ((10.0, 5.0), r"track 'x' scale = \(10.0, 5.0\): needs finite low < high inside the range \[0.0, 100.0\]"),
    ((0.0, math.nan), "track 'x' scale"),
    ((-1.0, 50.0), "inside the range"),
    ((0.0, 200.0), "inside the range"),
])
def test_a_scale_that_is_not_a_range_inside_the_physical_one_is_refused(scale, message):
    with pytest.raises(ValueError, match=message):
        Channel("x", "m", "test", 0.0, 100.0, scale=scale)


# --- internal errors ------------------------------------------------------------------------------

class FailingPolicy(BasePolicy):
    """Starts; fails on its first proposal with an internal error."""

    name = "failing"

    def propose(self, now, reading):
        raise ZeroDivisionError("float division by zero in the solver")


class Clock:
    def __init__(self, t):
        self.t = t

    def __call__(self):
        return self.t


class Rig:
    """The twin's rig link, answering at once."""

    class Status:
        target_wob_n, target_rotary_speed_rad_s = 150e3, 15.0

    async def write_set_point(self, wob_n=None, rotary_speed_rad_s=None):
        pass

    async def heartbeat(self):
        pass

    async def engage(self):
        pass

    async def disengage(self):
        pass

    async def status(self):
        return self.Status()


class MapPolicy(BasePolicy):
    """Proposes the command it started at, with a regime map the hub refuses (a NaN severity)."""

    name = "mapping"

    def start(self, now, reading, command):
        self.command = command
        wob, omega = np.array([100e3, 150e3]), np.array([10.0, 12.0])
        severity = np.array([[0.1, math.nan], [0.2, 0.3]])
        self.stability_map = (StabilityMap(wob, omega, np.zeros((2, 2), int), severity, *[np.zeros((2, 2))] * 3),
                              None)

    def propose(self, now, reading):
        return Proposal(self.command, "test: hold")


def run_twin(policy) -> Twin:
    """A twin on 8 s of the virtual rig (1-s frames), engaged by alice after 4, with `policy`."""
    scenario = load_scenario(EXAMPLES / "thesis_8.5in.yaml")
    clock = Clock(1.7e9)
    rig = VirtualRig(scenario, RigSettings(epoch_s=clock.t, seed=5))
    frames = [rig.advance(1.0) for _ in range(8)]
    limits = EnvelopeLimits.from_scenario(scenario, data_deadline_s=5.0, control_deadline_s=10.0)
    twin = Twin(scenario, open_store("sqlite:///:memory:"), TwinHub(),
                TwinSettings(WELL, control_period_s=2.0, flush_every=4), rig=Rig(), controller=policy,
                limits=limits, clock=clock)

    async def run():
        await twin.start()
        for i, frame in enumerate(frames):
            clock.t = frame.time_s
            twin.ingest(frame)
            if i == 3:
                assert (await twin.engage("alice")).accepted
            await asyncio.sleep(0.02)
        await twin.stop()

    asyncio.run(asyncio.wait_for(run(), 30.0))
    return twin


def test_a_failing_policy_is_logged_with_its_traceback_and_the_advisory_stays_neutral(caplog):
    with caplog.at_level(logging.ERROR, logger="drilltwin.twin.runtime"):
        advisories = run_twin(FailingPolicy()).store.advisories(WELL)
    stopped = [a for a in advisories if a.code == "AUTODRILLER_STOPPED"]
    assert len(stopped) == 1 and "failing policy failed" in stopped[0].message, stopped
    assert "ZeroDivisionError" not in stopped[0].message and "division by zero" not in stopped[0].message
    assert not any("ZeroDivisionError" in a.message or "Traceback" in a.message for a in advisories)
    failed = [r for r in caplog.records if "policy failing failed" in r.getMessage()]
    assert failed and failed[0].exc_info and failed[0].exc_info[0] is ZeroDivisionError


def test_a_regime_map_the_hub_refuses_goes_to_the_log_not_to_the_advisories(caplog):
    with caplog.at_level(logging.ERROR, logger="drilltwin.twin.runtime"):
        twin = run_twin(MapPolicy())
    assert twin.summary().proposals > 0                        # the policy ran, and its map was offered
    advisories = twin.store.advisories(WELL)
    assert not any("stability map" in a.message or "regime map" in a.message for a in advisories), advisories
    refused = [r for r in caplog.records if "regime map was not published" in r.getMessage()]
    assert refused and refused[0].exc_info[0] is ValueError and "severity" in str(refused[0].exc_info[1])


# --- the page -------------------------------------------------------------------------------------

class Feed(threading.Thread):
    """Frames of conftest's drilling record with flow out and the pits at 5 Hz on the hub, from
    a thread of its own (the hub is thread-safe), until stopped."""

    def __init__(self, hub: TwinHub, drilling):
        super().__init__(daemon=True)
        self.hub, self.drilling, self.stopped = hub, drilling, threading.Event()

    def run(self) -> None:
        i = 0
        while not self.stopped.is_set():
            frame, derived = self.drilling(time.time(), i)
            frame.values |= {"flow_out": 0.0320, "pit_volume": 61.5, "pit_gain": 1.5}
            self.hub.publish_frame(WELL, frame, derived)
            i += 1
            self.stopped.wait(0.2)


@contextlib.contextmanager
def feeding(hub: TwinHub, drilling):
    feed = Feed(hub, drilling)
    feed.start()
    try:
        yield feed
    finally:
        feed.stopped.set()
        feed.join(5.0)


def alarm(code: str, message: str) -> Advisory:
    return Advisory(time.time(), "alarm", code, message, 1.0, ("test",))


@pytest.fixture
def dashboard(browser, hub, runtime, make_auth, serve, drilling, credentials):  # noqa: F811
    """(page, hub, runtime): a page at 1366×768, logged in, on a server fed by Feed; runtime
    answers the actions."""
    with feeding(hub, drilling), serve(create_app(hub, make_auth())) as url:
        context = browser.new_context(viewport={"width": 1366, "height": 768})
        try:
            page = open_dashboard(context, url, credentials)
            wait_until(page, "(document.querySelector('#ro-wob .value')?.textContent ?? '–') !== '–'")
            yield page, hub, runtime
        finally:
            context.close()


AXIS = "(name) => { const gd = document.getElementById('time-tracks'); " \
       "const t = (gd.data || []).find(t => t.name === name); " \
       "return t ? gd._fullLayout[t.xaxis.replace('x', 'xaxis')] : null; }"
"""The time log's x axis (plotly's full layout) of the panel that draws the trace `name`, or null."""


def axis(page, trace: str) -> dict:
    """The time log's x axis (range, autorange, title) of the panel that draws `trace`."""
    return page.evaluate(f"(n => {{ const a = ({AXIS})(n); return {{range: a.range, autorange: a.autorange, "
                         f"title: a.title.text}}; }})('{trace}')")


def test_the_tracks_have_fixed_default_scales_and_a_driller_unfixes_one_for_good(dashboard):
    page = dashboard[0]
    page.select_option("#force-unit", "kN")
    wait_until(page, f"({AXIS})('WOB').title.text.includes('[kN]')")
    assert axis(page, "WOB")["range"] == pytest.approx([0, 300]) and axis(page, "WOB")["autorange"] is False
    assert axis(page, "surface")["range"] == pytest.approx([0, 250])      # rpm
    assert axis(page, "torque")["range"] == pytest.approx([0, 40])        # kN·m
    assert axis(page, "ROP")["range"] == pytest.approx([0, 100])          # m/h
    assert axis(page, "SPP")["range"] == pytest.approx([0, 350])          # bar
    button = "#time-scales button[data-track='wob']"
    assert page.inner_text(button) == "fixed"
    page.click(button)
    wait_until(page, f"({AXIS})('WOB').autorange === true")
    assert page.inner_text(button) == "auto" and page.inner_text("#depth-scales button[data-track='wob']") == "auto"
    lo, hi = axis(page, "WOB")["range"]
    assert 100 < lo < hi < 250                                            # autoscaled round 145-155 kN
    assert axis(page, "SPP")["autorange"] is False                        # the other tracks keep theirs
    page.reload()                                                         # remembered (localStorage)
    wait_until(page, "document.getElementById('conn').dataset.state === 'live'")
    wait_until(page, f"({AXIS})('WOB') && Math.abs(({AXIS})('SPP').range[1] - 350) < 1e-9")
    assert axis(page, "WOB")["autorange"] is True and page.inner_text(button) == "auto"
    page.click(button)
    wait_until(page, f"({AXIS})('WOB').autorange === false")
    assert axis(page, "WOB")["range"] == pytest.approx([0, 300])
    assert page.errors == []


def test_flow_in_out_and_pit_tracks_and_readouts(dashboard):
    page = dashboard[0]
    wait_until(page, f"({AXIS})('flow out')")
    flow, pits = axis(page, "flow in"), axis(page, "pit gain")
    assert flow == axis(page, "flow out") and "[L/min]" in flow["title"] and flow["range"] == pytest.approx([0, 4000])
    assert "[m³]" in pits["title"] and pits["range"][0] < 0 < pits["range"][1]
    wait_until(page, "document.querySelector('#ro-pit_volume .value').textContent !== '–'")
    assert page.inner_text("#ro-flow_in .value") == "1890" and page.inner_text("#ro-flow_in .unit") == "L/min"
    assert page.inner_text("#ro-flow_out .value") == "1920"               # 0.032 m³/s
    assert page.inner_text("#ro-pit_volume .value") == "61.5" and page.inner_text("#ro-pit_volume .unit") == "m³"
    assert page.inner_text("#ro-pit_gain .value") == "1.50"


def test_an_alarm_shows_a_red_banner_until_acknowledged_and_a_new_alarm_brings_it_back(dashboard):
    page, hub, _ = dashboard
    assert page.is_hidden("#alarm-banner")
    hub.publish_advisory(WELL, Advisory(time.time(), "warning", "STICK_SLIP", "raise rotary speed", 0.8))
    wait_until(page, "[...document.querySelectorAll('#advisories li')].some(li => li.innerText.includes('rotary'))")
    assert page.is_hidden("#alarm-banner")                                # a warning is no alarm
    hub.publish_advisory(WELL, alarm("KICK", "kick alarm: flow-check the well"))
    page.wait_for_selector("#alarm-banner", state="visible")
    assert "KICK" in page.inner_text("#alarm-text") and "flow-check the well" in page.inner_text("#alarm-text")
    assert page.evaluate("getComputedStyle(document.getElementById('alarm-banner')).backgroundColor") == \
        "rgb(214, 69, 61)"                                                # --alarm
    page.click("#alarm-ack")
    page.wait_for_selector("#alarm-banner", state="hidden")
    hub.publish_advisory(WELL, alarm("RIG_LINK_LOST", "rig link lost; nothing can be written to the rig"))
    page.wait_for_selector("#alarm-banner", state="visible")
    assert "RIG_LINK_LOST" in page.inner_text("#alarm-text") and "KICK" not in page.inner_text("#alarm-text")


def test_a_disengage_reads_as_done_in_the_audit_list_and_times_are_on_one_labelled_clock(dashboard):
    page = dashboard[0]
    page.click("#disengage")
    wait_until(page, "document.getElementById('action-result').dataset.outcome === 'accepted'")
    assert page.inner_text("#action-result").startswith("Disengage: done (disengaged)")
    entry = "[...document.querySelectorAll('#audit li')].find(li => li.textContent.includes('disengage'))"
    wait_until(page, entry)
    assert page.evaluate(f"getComputedStyle({entry}).borderLeftColor") == "rgb(46, 157, 79)"   # --ok, not --alarm
    assert "refused" not in page.evaluate(f"{entry}.textContent")
    assert "rig time (UTC)" in page.inner_text("#advisory-panel h2")
    assert "rig time (UTC)" in page.inner_text("section:has(#audit) h2")


def test_the_demo_stamps_audit_events_and_advisories_on_one_clock_the_rig_time(loop, tmp_path):
    """At 10× real time the rig's clock runs away from the wall clock: an advisory (the twin's
    stamp) and an audit event (the hub's) made together carry the same time, to 0.5 s."""
    context = demo_twin(load_scenario(DEMO_WELL), DemoOptions(policy=None, speedup=10.0, port=0, out=tmp_path))
    demo = loop.run(context.__aenter__(), 60.0)
    try:
        time.sleep(2.0)                                   # 20 s of rig time

        def together():
            twin = demo.twin
            twin.advise("info", "CLOCK_CHECK", "the one clock", 1.0)
            audited = twin.hub.audit("clock-check", None, True, "accepted", [], twin.well)["time_s"]
            advised = twin.hub.snapshot(twin.well)["wells"][twin.well]["advisories"][-1]
            return advised, audited

        advised, audited = loop.call(together)
        assert advised["code"] == "CLOCK_CHECK"
        assert audited == pytest.approx(advised["time_s"], abs=0.5), (audited - advised["time_s"])
    finally:
        loop.run(context.__aexit__(None, None, None), 30.0)


def test_an_advisor_that_fails_is_logged_and_counted_not_raised_into_the_twin(caplog):
    """A broken knowledge base (an object that is none) stands for an internal error of the
    advisor: it must not stop the frames (ingest would raise) nor become an advisory."""
    stream = AdvisorStream(object(), window_s=60.0, every_s=5.0)
    with caplog.at_level(logging.ERROR, logger="drilltwin.twin._advisor_stream"):
        said = [stream.add(1.7e9 + t, {"wob": 150e3, "rotary_speed": 12.0, "rop": 0.01}) for t in range(12)]
    assert said == [None] * 12 and stream.runs == 1
    assert stream.skipped == {"advisor failed (internal error, logged)": 1}
    failed = [r for r in caplog.records if "the advisor failed" in r.getMessage()]
    assert len(failed) == 1 and failed[0].exc_info is not None
