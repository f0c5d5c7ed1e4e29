"""The one track registry (drilltwin.io.channels.TRACKS) and the one Advisory type
(drilltwin.io.advisory): what the twin stores and publishes is declared there, with a display
unit; the store and the hub refuse a track that is not; an advisory goes store -> hub -> JSON
and back unchanged."""

import asyncio
import json
import math
import re
from pathlib import Path

import pytest

from drilltwin.advisory.facts import DERIVED_TRACKS
from drilltwin.config import load_scenario
from drilltwin.estimate.rig_state import RigState
from drilltwin.io.advisory import Advisory
from drilltwin.io.channels import CHANNELS, TRACKS, Frame, produced_by, track
from drilltwin.io.store import open_store
from drilltwin.twin import RigSettings, VirtualRig, derived, well_ops
from drilltwin.twin.hub import TwinHub
from drilltwin.twin.replay import TRACK_COLUMNS
from drilltwin.twin.runtime import Twin, TwinSettings

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
T0 = 1.7e9   # s, UNIX time


@pytest.fixture(scope="module")
def twin_run():
    """A twin (store, hub, derived tracks, estimator, well operations) fed 40 s of the virtual rig."""
    scenario = load_scenario(EXAMPLES / "thesis_8.5in.yaml")
    store, hub = open_store("sqlite:///:memory:"), TwinHub()
    rig = VirtualRig(scenario, RigSettings(epoch_s=T0, seed=5))
    twin = Twin(scenario, store, hub, TwinSettings("A-1", flush_every=10))
    for _ in range(40):
        twin.ingest(rig.advance(1.0))
    twin.flush()
    return store, hub


def test_every_track_the_twin_stores_or_publishes_is_in_the_registry_with_a_display_unit(twin_run):
    store, hub = twin_run
    stored = store.latest("A-1")
    published = hub.snapshot("A-1")["wells"]["A-1"]["latest"]
    assert {"wob", "mse", "msi", "epsilon", "depth_of_cut", "ecd"} <= set(stored)
    assert set(stored) <= set(published)                # the hub publishes every track the twin stores
    channels = store.channels()
    for name in set(stored) | set(published) | set(channels):
        t = track(name)
        assert t.display_unit.strip() and math.isfinite(t.display_factor) and t.display_factor > 0, name
    for name, info in channels.items():     # the store's declaration is the registry's
        t = TRACKS[name]
        assert (info.unit, info.producer, info.low, info.high) == (t.unit, t.producer, t.low, t.high), name
    assert set(TRACK_COLUMNS) <= set(TRACKS)


def test_the_registry_is_consistent():
    """Names as the store accepts them; producers are the producing modules'; the rig-state
    range is RigState's; the facts' extra tracks are in it."""
    assert all(re.fullmatch(r"[a-z][a-z0-9_]*", name) and TRACKS[name].name == name for name in TRACKS)
    assert set(CHANNELS) == {n for n, t in TRACKS.items() if t.producer is None}
    assert (TRACKS["rig_state"].low, TRACKS["rig_state"].high) == (0, max(RigState))
    assert set(DERIVED_TRACKS) <= set(TRACKS)
    # the tracks these modules still declare themselves must agree with the registry (to be removed)
    for producer, own in ((derived.PRODUCER, derived.TRACKS), (well_ops.PRODUCER, well_ops.WELL_OPS_TRACKS)):
        assert list(produced_by(producer)) == list(own)
        for name, c in own.items():
            assert (c.unit, c.low, c.high) == (TRACKS[name].unit, TRACKS[name].low, TRACKS[name].high), name
    with pytest.raises(ValueError, match="producer = 'nobody': no track in the registry; producers: .*twin.derived"):
        produced_by("nobody")


@pytest.mark.parametrize("name, si_value, shown", [
    ("rotary_speed", 2 * math.pi / 60, 1.0),      # 1 rpm
    ("rop", 1 / 3600, 1.0),                       # 1 m/h
    ("standpipe_pressure", 1e5, 1.0),             # 1 bar
    ("mse", 1e6, 1.0),                            # 1 MPa
    ("mud_density_in", 1000.0, 1.0),              # sg 1: the density of water at 4 °C, 1000 kg/m³
    ("flow_in", 1e-3 / 60, 1.0),                  # 1 L/min
    ("bit_diameter", 8.5 * 0.0254, 8.5),          # 8½ in (1 in = 0.0254 m exactly)
    ("wob", 150e3, 150.0),                        # 150 kN
    ("surface_torque", 12e3, 12.0),               # 12 kN·m
    ("msi", 3600e6, 1.0),                         # 1 MPa·h/m
])
def test_display_factors_are_the_unit_definitions(name, si_value, shown):
    """Display value = SI × factor; the units' definitions (NIST SP 811), tolerance 1e-12."""
    assert si_value * TRACKS[name].display_factor == pytest.approx(shown, rel=1e-12)


def test_the_store_and_the_hub_refuse_a_track_not_in_the_registry():
    store, hub = open_store("sqlite:///:memory:"), TwinHub()
    with pytest.raises(ValueError, match=r"channel name = 'rock_strength': not in the track registry "
                                         r"\(drilltwin.io.channels.TRACKS\)"):
        store.define_channel("rock_strength")
    with pytest.raises(KeyError, match=r"derived: unknown track 'rock_strength'.*declared in the registry"):
        hub.publish_frame("A-1", Frame(T0, {"wob": 1e5}), {"rock_strength": 1e8})
    with pytest.raises(KeyError, match=r"frame: unknown track 'mse'"):     # a derived track is not a frame channel
        hub.publish_frame("A-1", Frame(T0, {"mse": 1e8}))
    with pytest.raises(KeyError, match="unknown track 'rock_strength': not in the track registry"):
        track("rock_strength")


def test_one_advisory_round_trips_store_to_hub_json():
    original = Advisory(T0 + 5.5, "alarm", "KICK", "flow out above flow in: shut in", 0.9,
                        ("flow out 8 % above flow in for 60 s", "pit gain 1.2 m³"))
    store, hub = open_store("sqlite:///:memory:"), TwinHub()
    store.add_well("A-1")
    store.add_advisory("A-1", original)
    (stored,) = store.advisories("A-1")
    assert stored == original

    async def publish():
        queue = hub.subscribe()
        hub.publish_advisory("A-1", stored)
        return queue.get_nowait()
    message = json.loads(json.dumps(asyncio.run(publish()), allow_nan=False))
    assert message["type"] == "advisory" and Advisory.from_dict(message) == original
    snapshot = json.loads(json.dumps(hub.snapshot("A-1"), allow_nan=False))
    assert [Advisory.from_dict(a) for a in snapshot["wells"]["A-1"]["advisories"]] == [original]
    with pytest.raises(ValueError, match="advisory: missing field"):
        Advisory.from_dict({"time_s": T0})
    with pytest.raises(ValueError, match="must be a drilltwin.io.advisory.Advisory"):
        hub.publish_advisory("A-1", message)
