"""Faults over real loopback sockets: the WITS0 feed cut and restored, stale data, a controller
proposing outside the envelope, bad OPC UA credentials, and the twin killed with SIGKILL and
restarted without losing an acknowledged sample.

One virtual rig side (RigSide: VirtualRig + OPC UA server + WITS0 server, 10× real time) serves
the module; its event loop runs in a thread and every call into it is bounded by a timeout.
Each test runs its own twin (store, hub) against it, with a simple stepping controller.
"""

import json
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from asyncua import ua

from drilltwin.config import load_scenario
from drilltwin.control.envelope import Command, EnvelopeLimits
from drilltwin.io.opcua_rig import RigClient, make_certificates
from drilltwin.io.store import open_store
from drilltwin.io.wits0_net import Wits0Client
from drilltwin.twin import RigSettings
from drilltwin.twin.hub import TwinHub
from drilltwin.twin.rig_side import RigSide, RigSideSettings
from drilltwin.twin.runtime import ScaledClock, Twin, TwinSettings, running
from step_policy import StepPolicy

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
USER, PASSWORD = "twin", "a long test password"
SPEEDUP = 10.0
DATA_DEADLINE_S = 5.0            # rig seconds: 0.5 s of wall time at 10×
CLI = "from drilltwin.cli.common import cli; import drilltwin.cli.twin; cli()"


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(EXAMPLES / "thesis_layers.yaml")


@pytest.fixture(scope="module")
def certs(tmp_path_factory):
    return make_certificates(tmp_path_factory.mktemp("pki"))


@pytest.fixture(scope="module")
def side(loop, scenario, certs):
    rig_side = RigSide(scenario, certs, {USER: PASSWORD}, RigSideSettings(speedup=SPEEDUP, heartbeat_timeout_s=3.0),
                       RigSettings(epoch_s=float(int(time.time())), seed=2))
    loop.run(rig_side.start())
    yield rig_side
    loop.run(rig_side.stop())


class Session:
    """A twin against the module's rig side, on the loop thread: connect, engage, run, stop."""

    def __init__(self, loop, side, scenario, certs, tmp_path, controller, endpoint=None):
        self.loop, self.side = loop, side
        url = f"sqlite:///{tmp_path / 'twin.db'}"
        limits = EnvelopeLimits.from_scenario(scenario, data_deadline_s=DATA_DEADLINE_S, control_deadline_s=20.0)
        self.client = RigClient(endpoint or side.endpoint, username=USER, password=PASSWORD, certificates=certs,
                                watchdog_s=0.5)
        clock = ScaledClock(SPEEDUP, side.rig.settings.epoch_s + side.rig.time_s)
        self.feed = Wits0Client("127.0.0.1", side.wits_port, wall_clock=clock, backoff_initial_s=0.05,
                                backoff_max_s=0.2, idle_timeout_s=10.0)

        async def start():   # the twin's store lives on the loop's thread (SQLite connections do not move)
            await self.client.connect()
            self.twin_store = open_store(url)
            self.twin = Twin(scenario, self.twin_store, TwinHub(),
                             TwinSettings("F-1", control_period_s=2.0, watch_period_s=0.02),
                             rig=self.client, controller=controller, limits=limits, clock=clock)
            self.client.on_link = self.twin.rig_link_changed
            self._ctx = running(self.twin, self.feed)
            await self._ctx.__aenter__()

        loop.run(start())
        self.store = open_store(url)   # the test's own reader

    def wait_for(self, condition, timeout_s=10.0, what="condition"):
        deadline = time.monotonic() + timeout_s
        while not condition():
            assert time.monotonic() < deadline, f"timed out waiting for {what}"
            time.sleep(0.02)

    def engage(self):
        self.wait_for(lambda: self.twin.frames >= 2, what="frames")
        decision = self.loop.run(self.twin.engage("tester"))
        assert decision.accepted, decision.reasons
        return decision

    def status(self):
        return self.loop.run(self.client.status())

    def close(self):
        self.side.unmute()

        async def stop():
            await self.side.restore_feed()
            await self._ctx.__aexit__(None, None, None)
            await self.client.disconnect()
            self.twin_store.close()

        self.loop.run(stop())
        self.store.close()


@pytest.fixture
def session(loop, side, scenario, certs, tmp_path):
    made = []

    def make(controller=None):
        s = Session(loop, side, scenario, certs, tmp_path, controller or StepPolicy())
        made.append(s)
        return s

    yield make
    for s in made:
        s.close()


def test_bad_opc_ua_credentials_are_refused(loop, side, certs):
    before = side.rig.target
    for user, password in ((USER, "not the password"), ("intruder", PASSWORD)):
        client = RigClient(side.endpoint, username=user, password=password, certificates=certs, timeout_s=5.0)
        with pytest.raises(ua.UaStatusCodeError, match="BadUserAccessDenied"):
            loop.run(client.connect())
        assert any(f"login refused for user {user!r}" in r for r in side.server.refusals)
    assert side.rig.target == before


def test_out_of_envelope_proposal_is_refused_logged_and_the_rig_is_unchanged(session, side, scenario):
    too_high = Command(1.5 * scenario.rig.max_wob, 15.0)
    s = session(StepPolicy(fixed=too_high))
    s.engage()
    target = s.status().target_wob_n
    s.wait_for(lambda: s.twin.proposals >= 2, what="two proposals")
    log = s.store.setpoint_log("F-1")
    assert log and not any(r.accepted for r in log)
    wob = [r for r in log if r.name == "wob"]
    assert wob[0].value == too_high.wob_n and "rig WOB limit" in wob[0].envelope_reason
    assert s.status().target_wob_n == target
    assert s.twin.engaged        # a refusal holds the last safe command; it does not disengage


def test_stale_feed_stops_commanding_within_the_deadline_and_the_rig_holds(session, side):
    s = session()
    s.engage()
    s.wait_for(lambda: s.twin.accepted >= 2, what="accepted set points")
    side.mute()
    muted_at = s.twin.clock()
    s.wait_for(lambda: not s.twin.engaged, timeout_s=5.0, what="the watchdog")
    tripped_at = s.twin.clock()
    # the last frame arrived at most one frame interval (1 rig-s) before the mute
    assert tripped_at - muted_at <= DATA_DEADLINE_S + 1.0 + SPEEDUP * 0.2
    held = s.status()
    assert not held.auto_driller_enabled
    time.sleep(0.5)                                  # 5 rig-s: nothing more is written
    assert s.status().target_wob_n == held.target_wob_n
    after = [r for r in s.store.setpoint_log("F-1", start=tripped_at) if r.accepted]
    assert after == []
    stopped = [a for a in s.store.advisories("F-1") if a.code == "AUTODRILLER_STOPPED"]
    assert len(stopped) == 1 and "stale data" in stopped[0].message


def test_feed_cut_and_restored_reconnects_and_records_the_gap(session, side, loop):
    s = session()
    s.wait_for(lambda: s.twin.frames >= 3, what="frames")
    loop.run(side.cut_feed())
    s.wait_for(lambda: s.feed.gaps, what="the gap to open")
    time.sleep(0.3)
    frames_during = s.twin.frames
    loop.run(side.restore_feed())
    s.wait_for(lambda: s.feed.gaps[-1].restored_at is not None, what="the reconnection")
    s.wait_for(lambda: s.twin.frames >= frames_during + 3, what="frames after the reconnection")
    s.wait_for(lambda: {"FEED_LOST", "FEED_RESTORED"} <= {a.code for a in s.store.advisories("F-1")},
               what="the gap advisories")
    gap = s.feed.gaps[-1]
    assert gap.reason == "closed" and gap.duration_s > 0
    assert s.feed.connections >= 2


def _serve(port, db, name="K-1"):
    cmd = [sys.executable, "-c", CLI, "serve", "--wits", f"127.0.0.1:{port}", "--store", f"sqlite:///{db}",
           "--name", name, "--no-web", "--json", "--well", str(EXAMPLES / "thesis_layers.yaml")]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _events(proc, want, timeout_s=45.0):
    """JSON events from proc's stdout until want(events) holds (bounded by a watchdog timer)."""
    events = []
    timer = threading.Timer(timeout_s, proc.kill)
    timer.start()
    try:
        for line in proc.stdout:
            events.append(json.loads(line))
            if want(events):
                return events
    finally:
        timer.cancel()
    raise AssertionError(f"serve ended before the expected events: {events}\n{proc.stderr.read()}")


def test_sigkill_loses_no_acknowledged_sample_and_the_restart_resumes(side, tmp_path):
    db = tmp_path / "kill.db"
    first = _serve(side.wits_port, db)
    try:
        events = _events(first, lambda ev: sum(e["event"] == "flush" for e in ev) >= 2)
        first.send_signal(signal.SIGKILL)
        first.wait(10)
    finally:
        if first.poll() is None:
            first.kill()
    acked = [e for e in events if e["event"] == "flush"][-1]
    with open_store(f"sqlite:///{db}") as store:
        assert store.count("K-1") >= acked["acknowledged"]
        resume = store.last_index("K-1")
    assert resume >= acked["last_index"]
    second = _serve(side.wits_port, db)
    try:
        events = _events(second, lambda ev: sum(e["event"] == "flush" for e in ev) >= 2)
        second.send_signal(signal.SIGTERM)
        rest, _ = second.communicate(timeout=20)
    finally:
        if second.poll() is None:
            second.kill()
    assert events[0] == {"event": "started", "well": "K-1", "resume_after": resume}
    summary = json.loads(rest.strip().splitlines()[-1])
    assert summary["event"] == "summary" and second.returncode == 0
    with open_store(f"sqlite:///{db}") as store:
        after = store.samples("K-1", "hole_depth", start=resume + 1e-6)["hole_depth"]
        assert after.index.size >= 2 and after.index[0] > resume
        assert store.count("K-1") >= acked["acknowledged"] + summary["acknowledged_samples"]


def test_a_lost_rig_link_stops_commanding_and_only_a_driller_re_engages(loop, side, scenario, certs, tmp_path,
                                                                         loopback_relay):
    """Issue 13: the twin's OPC UA link to the rig is cut (a relay on loopback closes its
    connections and refuses new ones): the client sees it, the twin stops commanding and says so,
    nothing is written while it is down; the link comes back and the client reconnects, yet the
    twin writes nothing until a driller engages again."""
    relay = loopback_relay(int(side.endpoint.rsplit(":", 1)[1].split("/")[0]))
    loop.run(relay.start())
    port = side.endpoint.rsplit(":", 1)[1].split("/")[0]
    endpoint = side.endpoint.replace(f":{port}/", f":{relay.port}/")
    s = Session(loop, side, scenario, certs, tmp_path, StepPolicy(), endpoint=endpoint)
    try:
        s.engage()
        s.wait_for(lambda: s.twin.accepted >= 2, 20.0, "set points before the loss")
        relay.cut()
        s.wait_for(lambda: not s.client.link_up, 10.0, "the link seen down")
        s.wait_for(lambda: s.twin.summary().advisories.get("RIG_LINK_LOST") == 1, 5.0, "the twin to say so")
        assert not s.twin.engaged
        written = s.twin.accepted
        time.sleep(1.0)
        assert s.twin.accepted == written                    # nothing written while down
        relay.restore()
        s.wait_for(lambda: s.client.link_up, 30.0, "the reconnect")
        time.sleep(1.0)                                      # several control periods
        s.wait_for(lambda: s.twin.summary().advisories.get("RIG_LINK_RESTORED") == 1, 5.0, "the twin to say so")
        assert not s.twin.engaged and s.twin.accepted == written
        s.engage()                                           # the driller's action
        s.wait_for(lambda: s.twin.accepted > written, 20.0,
                   f"set points after re-engaging (rig t {side.rig.time_s}, sent {side.sent}, {s.twin.summary()})")
    finally:
        s.close()
        loop.run(relay.stop())
