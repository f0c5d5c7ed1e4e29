"""High-rate surface measurements over OPC UA, on real loopback sockets: a RigSide at real
time (speedup 1) writes the surface channels at 10 Hz of rig time with one SourceTimestamp per
step; a RigClient finds the nodes by browse name (the server's node ids are opaque numbers),
learns the rate from MinimumSamplingInterval and receives one SurfaceSample per time stamp;
a rig configured at 1 Hz is told apart. WITS0 stays at one frame per rig second.
"""

import math
import time

import pytest
from asyncua import ua

from drilltwin.io.channels import CHANNELS
from drilltwin.io.opcua_rig import (
    MEASUREMENTS, NAMESPACE, SURFACE_CHANNELS, RigClient, SurfaceSubscription,
)
from drilltwin.twin import RigSettings
from drilltwin.twin.rig_side import RigSide, RigSideSettings

USER, PASSWORD = "twin", "a long test password"
WINDOW_S = 2.5           # wall time of a measurement (>= 2 s, as issue 13 asks)
STAMP_RESOLUTION_S = 1e-6  # SourceTimestamps pass through datetime: microseconds


def start_side(loop, scenario, certs, dropout=0.0, **settings):
    side = RigSide(scenario, certs, {USER: PASSWORD}, RigSideSettings(speedup=1.0, **settings),
                   RigSettings(epoch_s=float(int(time.time())), seed=5, dropout_probability=dropout))
    loop.run(side.start())
    client = RigClient(side.endpoint, username=USER, password=PASSWORD, certificates=certs)
    loop.run(client.connect())
    return side, client


def stop_side(loop, side, client):
    loop.run(client.disconnect())
    loop.run(side.stop())


@pytest.fixture(scope="module")
def fast(loop, scenario, certs):
    side, client = start_side(loop, scenario, certs)
    yield side, client
    stop_side(loop, side, client)


def collect(loop, client, seconds):
    """Subscribe to the surface channels for `seconds` of wall time: (samples, their arrival
    times [monotonic s], the handle)."""
    got, arrived = [], []

    def on_sample(sample):
        got.append(sample)
        arrived.append(time.monotonic())

    sub = loop.run(client.subscribe_surface(on_sample, period_s=0.1))
    time.sleep(seconds)
    loop.run(sub.cancel())
    return got, arrived, sub


def test_surface_channels_arrive_at_10_hz_with_one_time_stamp_per_step(loop, fast):
    """At speedup 1: the advertised rate is 10 Hz; over >= 2 s of wall time every step's
    sample arrives complete (all eight channels of one SourceTimestamp), the time stamps are
    0.1 s apart with no gap (within their microsecond resolution), so the measured rate is
    10 Hz, and they arrive in real time (at most one 0.1-s publishing interval missing at
    either end of the window)."""
    side, client = fast
    assert loop.run(client.surface_rate_hz()) == pytest.approx(10.0, rel=1e-12)
    got, arrived, sub = collect(loop, client, WINDOW_S)
    wall = arrived[-1] - arrived[0]
    steps = [b.t_s - a.t_s for a, b in zip(got, got[1:])]
    print(f"surface samples: {len(got)} in {wall:.3f} s wall, measured {sub.measured_rate_hz():.6f} Hz "
          f"(source time), {(len(got) - 1) / wall:.3f} Hz (arrival), steps {min(steps):.6f}..{max(steps):.6f} s")
    assert wall >= 2.0
    assert all(s.missing == () and set(s.values) == set(SURFACE_CHANNELS) for s in got)
    assert max(abs(d - 0.1) for d in steps) <= 2 * STAMP_RESOLUTION_S
    assert sub.measured_rate_hz() >= 10.0 * (1 - 2 * STAMP_RESOLUTION_S / (got[-1].t_s - got[0].t_s))
    assert len(got) >= 10.0 * WINDOW_S - 2
    assert sub.incomplete == 0 and sub.samples == len(got)
    for s in got:
        for name, value in s.values.items():
            assert CHANNELS[name].low <= value <= CHANNELS[name].high, (name, value)


def test_rig_time_stamps_and_the_1_hz_channels_and_wits0(loop, fast):
    """SourceTimestamps are the rig's UNIX time (epoch + simulated time, whole tenths of a
    second); the channels outside the surface set advertise 1000 ms; WITS0 sends one frame
    per ten surface steps."""
    side, client = fast
    deadline = time.monotonic() + 5.0
    while side.server.updates < 20 and time.monotonic() < deadline:   # two frames at least
        time.sleep(0.1)

    async def read():
        dvs = [await client.node(f"Measurements.{name}").read_attribute(ua.AttributeIds.MinimumSamplingInterval)
               for name in ("HookLoad", "FlowIn")]
        value = await client.node("Measurements.HookLoad").read_data_value()
        return ([dv.Value.Value for dv in dvs], value.SourceTimestamp.timestamp(), side.rig.time_s,
                side.server.updates, side.sent + side.not_sent)
    intervals, stamp, now, updates, frames = loop.run(read())
    assert intervals == [100.0, 1000.0]
    rig_time = stamp - side.rig.settings.epoch_s
    assert rig_time == pytest.approx(round(rig_time, 1), abs=STAMP_RESOLUTION_S)
    assert abs(rig_time - now) <= STAMP_RESOLUTION_S     # the newest step's time stamp
    assert updates >= 20 and frames == updates // 10


def test_nodes_are_found_by_browse_name_and_their_ids_are_opaque(loop, fast):
    """Every variable's node id is numeric (server-assigned); the D-WIS-style names are browse
    names under Objects/DrillingRig/Measurements; a node id built from the name does not exist;
    the node found by browsing carries the value read_frame reports."""
    side, client = fast

    async def browse():
        raw = client._client      # the asyncua client underneath: browse as any OPC UA client would
        idx = await raw.get_namespace_index(NAMESPACE)
        folder = await raw.nodes.objects.get_child([f"{idx}:DrillingRig", f"{idx}:Measurements"])
        names = {d.BrowseName.Name: d.NodeId for d in await folder.get_children_descriptions()}
        built = await raw.get_node(ua.NodeId("Measurements.HookLoad", idx)).read_attribute(
            ua.AttributeIds.Value, raise_on_bad_status=False)
        return idx, names, built.StatusCode
    idx, names, built = loop.run(browse())
    assert set(MEASUREMENTS) <= set(names)
    assert {"HookLoad", "SurfaceTorque", "SurfaceRotarySpeed", "BlockPosition", "StandpipePressure"} <= set(names)
    for path in ("Measurements.HookLoad", "SetPoints.DesiredWOB", "Status.SimulationTime", "Limits.RigWOBMax"):
        nodeid = client.node(path).nodeid
        assert nodeid.NamespaceIndex == idx and isinstance(nodeid.Identifier, int), (path, nodeid)
    assert client.node("Measurements.HookLoad").nodeid == names["HookLoad"]
    assert built.value == ua.StatusCodes.BadNodeIdUnknown
    side.server.pause()
    try:
        time.sleep(0.2)
        frame = loop.run(client.read_frame())
        hook = loop.run(client.node("Measurements.HookLoad").read_value())
    finally:
        side.server.resume()
    assert frame.values["hook_load"] == hook
    with pytest.raises(KeyError, match="offers no node 'Measurements.Nothing'"):
        client.node("Measurements.Nothing")


def test_a_rig_that_offers_only_1_hz_is_detected(loop, scenario, certs):
    """A rig side configured at 1 Hz: it advertises 1 Hz and delivers it (measured over >= 2 s)."""
    side, client = start_side(loop, scenario, certs, surface_rate_hz=1.0)
    try:
        advertised = loop.run(client.surface_rate_hz())
        got, _, sub = collect(loop, client, WINDOW_S + 0.6)
    finally:
        stop_side(loop, side, client)
    print(f"1-Hz rig: advertised {advertised} Hz, {len(got)} samples, measured {sub.measured_rate_hz()} Hz")
    assert advertised == pytest.approx(1.0, rel=1e-12)
    assert len(got) >= 3 and all(s.missing == () for s in got)
    assert sub.measured_rate_hz() == pytest.approx(1.0, abs=2 * STAMP_RESOLUTION_S)
    assert math.isclose(got[1].t_s - got[0].t_s, 1.0, abs_tol=2 * STAMP_RESOLUTION_S)


def test_subscribe_surface_refuses_bad_arguments(loop, fast):
    _, client = fast
    with pytest.raises(ValueError, match="period_s = 0"):
        loop.run(client.subscribe_surface(print, period_s=0))
    with pytest.raises(ValueError, match="channels = \\('gamma_ray',\\)"):
        loop.run(client.subscribe_surface(print, channels=("gamma_ray",)))


def test_samples_are_assembled_per_time_stamp_and_gaps_marked_missing(caplog):
    """The grouping alone, fed as the server's notifications come (each channel in time order,
    one channel's queue after another's): complete time stamps as soon as the last channel
    comes; a channel that skipped a time stamp marks it missing once it reports a later one;
    a value not finite is missing (and logged); an old time stamp again is dropped."""
    got = []
    never_connected = RigClient("opc.tcp://127.0.0.1:4840/x", mode="None")
    sub = SurfaceSubscription(never_connected, got.append, 0.1, ("wob", "hook_load"))
    for t, wob in ((1.0, 1e5), (1.1, 1.1e5), (1.2, 1.2e5)):
        sub.add("wob", t, wob)
    assert got == []                               # hook_load has not reported yet
    sub.add("hook_load", 1.0, 5e5)
    sub.add("hook_load", 1.2, float("nan"))        # skipped 1.1; 1.2 not finite
    assert [(s.t_s, s.values, s.missing) for s in got] == [
        (1.0, {"wob": 1e5, "hook_load": 5e5}, ()),
        (1.1, {"wob": 1.1e5}, ("hook_load",)),
        (1.2, {"wob": 1.2e5}, ("hook_load",))]
    assert "hook_load = nan" in caplog.text
    sub.add("wob", 1.1, 9.9e5)                     # an old time stamp (a new subscription's first value)
    assert len(got) == 3 and sub.samples == 3 and sub.incomplete == 2
    assert sub.measured_rate_hz() == pytest.approx(10.0)


def test_dropped_sensor_values_arrive_marked_missing(loop, scenario, certs):
    """A rig dropping 30 % of its values: the server marks them BadSensorFailure with the
    step's time stamp, so every sample still comes whole in time, with those channels missing."""
    side, client = start_side(loop, scenario, certs, dropout=0.3)
    try:
        got, _, sub = collect(loop, client, 1.5)
    finally:
        stop_side(loop, side, client)
    assert len(got) >= 10
    assert all(set(s.values) | set(s.missing) == set(SURFACE_CHANNELS) for s in got)
    assert all(not set(s.values) & set(s.missing) for s in got)
    assert sub.incomplete == sum(bool(s.missing) for s in got) > 0
    assert max(abs(b.t_s - a.t_s - 0.1) for a, b in zip(got, got[1:])) <= 2 * STAMP_RESOLUTION_S
