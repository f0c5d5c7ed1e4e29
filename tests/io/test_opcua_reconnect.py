"""The RigClient's link watch over real loopback sockets: the rig server stopped (its sockets
close) and a link that goes silent (a relay that swallows every byte, sockets open) are seen
within ~3 s, every request is then refused at once with ConnectionError, the client reconnects
with jitter-free exponential backoff (0.2 s doubling to 5 s) to a server restarted on the same
port with the same certificates, re-creates its surface subscription, and samples flow again.
disconnect() ends the reconnecting at once.
"""

import itertools
import logging
import re
import time

import pytest

from drilltwin.io.opcua_rig import SURFACE_CHANNELS, RigClient, RigServer, backoff_delays
from drilltwin.twin import RigSettings, VirtualRig

USER, PASSWORD = "twin", "a long test password"
LINK_DOWN_WITHIN_S = 3.0      # issue 13
ATTEMPTS_S = 5.0              # what the reconnect attempts themselves may take: the refused ones take
                              # milliseconds, the good one a secure session, a browse and a subscription
                              # (0.3-2.3 s measured at load 10 on 2 cores; each request is bounded by 4 s)
REFUSED_WITHIN_S = 0.1        # "at once": no request is sent (the loop thread's round trip only)


@pytest.fixture
def rig(scenario):
    return VirtualRig(scenario, RigSettings(epoch_s=float(int(time.time())), seed=7))


def new_server(rig, certs, port=0):
    return RigServer(rig, certs, {USER: PASSWORD}, port=port, update_period_s=0.1, frame_every=10,
                     stamp_rig_time=True)


def port_of(endpoint):
    return int(re.search(r":(\d+)/", endpoint).group(1))


def wait_for(condition, timeout_s, what):
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, f"timed out after {timeout_s} s waiting for {what}"
        time.sleep(0.01)


class Link:
    """A RigClient with its on_link events [(monotonic s, up, reason)] and its surface samples."""

    def __init__(self, loop, endpoint, certs, **options):
        self.loop, self.events, self.samples = loop, [], []
        self.client = RigClient(endpoint, username=USER, password=PASSWORD, certificates=certs,
                                on_link=lambda up, reason: self.events.append((time.monotonic(), up, reason)),
                                **options)
        loop.run(self.client.connect())
        self.sub = loop.run(self.client.subscribe_surface(self.samples.append))

    def refuses_everything_at_once(self):
        c = self.client
        for request in (c.write_set_point(wob_n=150e3), c.heartbeat(), c.engage(), c.disengage(), c.read_frame(),
                        c.status(), c.surface_rate_hz()):
            t0 = time.monotonic()
            with pytest.raises(ConnectionError, match="refused: the rig link is down"):
                self.loop.run(request)
            assert time.monotonic() - t0 < REFUSED_WITHIN_S

    def flows_again(self, after_t_s):
        """Five new complete samples newer than after_t_s arrive within 5 s."""
        start = len(self.samples)
        wait_for(lambda: len(self.samples) >= start + 5, 5.0, "samples after the reconnect")
        new = self.samples[start:]
        assert all(s.t_s > after_t_s for s in new)
        assert all(s.missing == () and set(s.values) == set(SURFACE_CHANNELS) for s in new[1:])

    def close(self):
        self.loop.run(self.client.disconnect())


def test_backoff_doubles_from_0_2_s_to_5_s_without_jitter():
    assert list(itertools.islice(backoff_delays(), 8)) == [0.2, 0.4, 0.8, 1.6, 3.2, 5.0, 5.0, 5.0]
    with pytest.raises(ValueError, match="initial_s, max_s = 0, 5"):
        next(backoff_delays(0, 5.0))


def test_server_stopped_link_down_writes_refused_then_reconnected_on_the_same_port(loop, rig, certs):
    first = new_server(rig, certs)
    endpoint = loop.run(first.start())
    link = Link(loop, endpoint, certs)
    second = None
    try:
        wait_for(lambda: len(link.samples) >= 5, 5.0, "samples")
        stopped = time.monotonic()
        loop.run(first.stop())
        wait_for(lambda: not link.client.link_up, LINK_DOWN_WITHIN_S, "the link to go down")
        t_down, up, reason = link.events[0]
        print(f"server stopped: link down {t_down - stopped:.3f} s after stop() began ({reason})")
        assert not up and "lost" in reason and t_down - stopped <= LINK_DOWN_WITHIN_S
        link.refuses_everything_at_once()
        last = link.samples[-1].t_s
        time.sleep(max(0.0, t_down + 1.5 - time.monotonic()))     # attempts 1-3 (0.2, 0.6, 1.4 s) are refused
        second = new_server(rig, certs, port=port_of(endpoint))
        loop.run(second.start())
        listening = time.monotonic()
        wait_for(lambda: link.client.link_up, 10.0, "the reconnect")
        t_up, up, reason = link.events[-1]
        attempts = int(re.search(r"after (\d+) attempt", reason).group(1))
        waited = sum(itertools.islice(backoff_delays(), attempts))
        print(f"reconnected {t_up - t_down:.3f} s after the loss, {t_up - listening:.3f} s after the restart, "
              f"attempt {attempts} (backoff waits {waited:.1f} s)")
        assert up and len(link.events) == 2 and link.client.reconnects == 1
        assert attempts >= 4
        assert waited <= t_up - t_down <= waited + ATTEMPTS_S
        link.flows_again(last)
        loop.run(link.client.heartbeat())
        loop.run(link.client.set_limit_high("TorqueLimitHigh", 39e3))
        assert rig.limit_high["torque"] == 39e3
    finally:
        link.close()
        if second is not None:
            loop.run(second.stop())


def test_silent_link_is_seen_by_the_keep_alive_and_recovered(loop, rig, certs, loopback_relay):
    """No socket closes: only the keep-alive read (every watchdog_s, timing out) can see it."""
    server = new_server(rig, certs)
    endpoint = loop.run(server.start())
    relay = loopback_relay(port_of(endpoint))
    loop.run(relay.start())
    link = Link(loop, endpoint.replace(f":{port_of(endpoint)}/", f":{relay.port}/"), certs, timeout_s=2.0,
                watchdog_s=0.5)
    try:
        wait_for(lambda: len(link.samples) >= 5, 5.0, "samples")
        relay.silent = True
        silenced = time.monotonic()
        wait_for(lambda: not link.client.link_up, LINK_DOWN_WITHIN_S, "the link to go down")
        print(f"silent link: down after {link.events[0][0] - silenced:.3f} s ({link.events[0][2]})")
        link.refuses_everything_at_once()
        last = link.samples[-1].t_s
        time.sleep(0.5)
        relay.silent = False
        wait_for(lambda: link.client.link_up, 15.0, "the reconnect")
        print(f"silent link: reconnected {link.events[-1][0] - silenced:.3f} s after it went silent")
        link.flows_again(last)
    finally:
        link.close()
        loop.run(relay.stop())
        loop.run(server.stop())


def test_disconnect_while_down_stops_reconnecting_at_once(loop, rig, certs, caplog):
    caplog.set_level(logging.INFO, logger="drilltwin.io.opcua_rig")
    server = new_server(rig, certs)
    endpoint = loop.run(server.start())
    link = Link(loop, endpoint, certs)
    loop.run(server.stop())
    wait_for(lambda: not link.client.link_up, LINK_DOWN_WITHIN_S, "the link to go down")
    time.sleep(0.3)                                         # attempt 1 (at 0.2 s) has failed
    t0 = time.monotonic()
    link.close()
    assert time.monotonic() - t0 < 1.0
    attempts = caplog.text.count("reconnect attempt")
    time.sleep(1.0)                                         # attempts 2 and 3 would be due
    assert attempts >= 1 and caplog.text.count("reconnect attempt") == attempts
    assert link.client.link_reason == "disconnected by the client" and len(link.events) == 1
