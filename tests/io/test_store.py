"""The time-series store: every behaviour on both backends (SQLite file, private PostgreSQL).

Expected values are the inputs themselves (a round trip must return exactly what was written)
or a plain dict model of last-write-wins samples; no expected value comes from the store.
"""

import contextlib
import itertools
import math
import re
import socket
import sqlite3
from urllib.parse import parse_qsl, quote, urlencode, urlsplit, urlunsplit

import numpy as np
import psycopg
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from drilltwin.io.channels import CHANNELS, TRACKS, Frame
from drilltwin.io.store import Advisory, SetPointRecord, open_store
from drilltwin.io.store_sqlite import SQLiteStore

T0 = 1.7e9   # s, UNIX time of the first frame (2023-11-14)


@pytest.fixture
def store(store_url):
    s = open_store(store_url)
    s.add_well("A-1")
    yield s
    s.close()


def frames(n, start=0, dt=1.0):
    """n frames at T0 + (start + i)·dt; wob and surface_torque in every frame, rop in every
    other one (a source that sends a channel at half rate)."""
    out = []
    for i in range(start, start + n):
        values = {"wob": 1e5 + 0.1 * i, "surface_torque": 1.2e4 + i / 3}
        if i % 2 == 0:
            values["rop"] = 0.01 + 1e-6 * i
        out.append(Frame(T0 + i * dt, values))
    return out


def expected(fs, channel):
    pairs = [(f.time_s, f.values[channel]) for f in fs if channel in f.values]
    return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])


# -- samples -----------------------------------------------------------------------------------

def test_round_trip_returns_exactly_what_was_flushed(store):
    fs = frames(101)
    assert store.append("A-1", fs) == 101 * 2 + 51
    assert store.flush() == 101 * 2 + 51
    tracks = store.samples("A-1", ["wob", "surface_torque", "rop"])
    for name in ("wob", "surface_torque", "rop"):
        idx, val = expected(fs, name)
        assert tracks[name].unit == CHANNELS[name].unit
        np.testing.assert_array_equal(tracks[name].index, idx)     # bit-exact float64 round trip
        np.testing.assert_array_equal(tracks[name].values, val)
    assert store.count("A-1") == 101 * 2 + 51
    assert store.flush() == 0                                      # nothing left to write


def test_buffered_samples_are_invisible_until_flush(store, store_url):
    other = open_store(store_url)
    try:
        store.append("A-1", frames(10))
        assert store.pending == 25
        assert other.count("A-1") == 0
        assert store.flush() == 25
        assert store.pending == 0
        assert other.count("A-1") == 25
    finally:
        other.close()


def test_range_query_is_half_open_and_sorted(store):
    fs = frames(20)
    store.append("A-1", fs[10:] + fs[:10])          # out of order on purpose
    store.flush()
    t = store.samples("A-1", "wob", start=T0 + 5, end=T0 + 9)["wob"]
    np.testing.assert_array_equal(t.index, T0 + np.arange(5, 9))
    assert store.samples("A-1", "wob", start=T0 + 30)["wob"].index.size == 0
    with pytest.raises(ValueError, match="start = nan"):
        store.samples("A-1", "wob", start=math.nan)


def test_time_and_depth_indices_are_separate(store):
    store.append("A-1", [Frame(1500.0, {"gamma_ray": 80.0}), Frame(1500.5, {"gamma_ray": 95.0})], index="depth")
    store.append("A-1", frames(3))
    store.flush()
    depth = store.samples("A-1", "gamma_ray", index="depth")["gamma_ray"]
    np.testing.assert_array_equal(depth.index, [1500.0, 1500.5])
    np.testing.assert_array_equal(depth.values, [80.0, 95.0])
    assert store.samples("A-1", "gamma_ray")["gamma_ray"].index.size == 0
    assert store.last_index("A-1", index="depth") == 1500.5
    assert store.last_index("A-1") == T0 + 2
    with pytest.raises(ValueError, match="index = 'md'"):
        store.append("A-1", frames(1), index="md")


def test_writing_an_index_again_replaces_the_value(store):
    store.append("A-1", [Frame(T0, {"wob": 1.0e5})])
    store.append("A-1", [Frame(T0, {"wob": 1.5e5})])              # same batch: counted once
    assert store.flush() == 1
    store.append("A-1", [Frame(T0, {"wob": 2.0e5})])              # later batch: replaces
    assert store.flush() == 1
    t = store.samples("A-1", "wob")["wob"]
    np.testing.assert_array_equal(t.values, [2.0e5])
    assert store.count("A-1") == 1


def test_latest_and_resume_point_survive_reopening(store_url):
    s = open_store(store_url)
    s.add_well("A-1")
    assert s.last_index("A-1") is None and s.latest("A-1") == {}
    fs = frames(9)
    s.append("A-1", fs)
    assert s.close() == 9 * 2 + 5                                  # close flushes
    s = open_store(store_url)
    try:
        assert s.last_index("A-1") == T0 + 8
        assert s.latest("A-1") == {"wob": (T0 + 8, fs[8].values["wob"]),
                                   "surface_torque": (T0 + 8, fs[8].values["surface_torque"]),
                                   "rop": (T0 + 8, fs[8].values["rop"])}
        assert s.latest("A-1", ["rop", "hook_load"]) == {"rop": (T0 + 8, fs[8].values["rop"])}
    finally:
        s.close()


def test_leaving_with_an_exception_discards_the_unacknowledged_buffer(store_url):
    with pytest.raises(RuntimeError):
        with open_store(store_url) as s:
            s.add_well("A-1")
            s.append("A-1", frames(4))
            raise RuntimeError("caller failed before flushing")
    with open_store(store_url) as s:
        assert s.count("A-1") == 0


@pytest.mark.parametrize("value, match", [
    (math.nan, "NaN is never stored"),
    (math.inf, r"valid range is \[-500000, 2e\+06\] N"),
    (-math.inf, "valid range"),
    (3e6, r"value 3000000.0 N .*valid range is \[-500000, 2e\+06\] N"),
    ("heavy", "not a number"),
    (None, "not a number"),
])
def test_bad_values_are_refused_naming_the_channel_and_nothing_is_buffered(store, value, match):
    store.append("A-1", frames(2))
    bad = frames(3, start=2)
    bad[1].values["wob"] = value
    with pytest.raises(ValueError, match="channel 'wob'") as err:
        store.append("A-1", bad)
    assert err.match(match)
    assert store.pending == 5                    # only the first call's samples
    assert store.flush() == 5
    assert store.count("A-1") == 5


@pytest.mark.parametrize("index", [math.nan, math.inf, "t"])
def test_a_non_finite_index_is_refused(store, index):
    with pytest.raises(ValueError, match=r"frame index \(time\)"):
        store.append("A-1", [Frame(index, {"wob": 1e5})])
    assert store.pending == 0


def test_unknown_well_is_named_with_the_known_ones(store):
    calls = [lambda: store.append("B-2", frames(1)), lambda: store.samples("B-2", "wob"),
             lambda: store.latest("B-2"), lambda: store.last_index("B-2"), lambda: store.count("B-2"),
             lambda: store.add_advisory("B-2", Advisory(T0, "info", "x", "y", 0.5)),
             lambda: store.advisories("B-2"), lambda: store.setpoint_log("B-2")]
    for call in calls:
        with pytest.raises(KeyError, match=r"unknown well 'B-2'; known wells: 'A-1'"):
            call()


def test_unknown_channel_is_named_with_the_valid_ones(store):
    with pytest.raises(KeyError, match=r"unknown channel 'weight_on_bit'; valid: .*\bwob\b"):
        store.append("A-1", [Frame(T0, {"weight_on_bit": 1e5})])
    assert store.pending == 0
    with pytest.raises(KeyError, match="unknown channel 'torq'"):
        store.samples("A-1", ["wob", "torq"])
    with pytest.raises(KeyError, match="unknown channel 'torq'"):
        store.latest("A-1", ["torq"])


def test_two_writers_share_one_database(store_url):
    """Two rigs (processes) write their own wells into one store; a third connection sees both."""
    a, b = open_store(store_url), open_store(store_url)
    try:
        a.add_well("rig-1")
        b.add_well("rig-2")
        for k in range(3):
            a.append("rig-1", frames(10, start=10 * k))
            b.append("rig-2", frames(10, start=10 * k))
            assert a.flush() == 25 and b.flush() == 25
        with open_store(store_url) as reader:
            assert reader.wells() == ["rig-1", "rig-2"]
            assert reader.count("rig-1") == reader.count("rig-2") == 75
    finally:
        a.close()
        b.close()


@contextlib.contextmanager
def writes_blocked(url):
    """Hold a lock that blocks the store's sample writes: a pending write transaction on SQLite,
    a SHARE lock on the samples table on PostgreSQL."""
    if url.startswith("sqlite"):
        conn = sqlite3.connect(url.removeprefix("sqlite:///"), isolation_level=None)
        conn.execute("BEGIN IMMEDIATE")
    else:
        conn = psycopg.connect(url)
        conn.execute("LOCK TABLE samples IN SHARE MODE")
    try:
        yield
    finally:
        conn.rollback() if isinstance(conn, psycopg.Connection) else conn.execute("ROLLBACK")
        conn.close()


def with_server_option(url, setting):
    """url with `-c setting` added to its libpq `options` parameter."""
    parts = urlsplit(url)
    query = dict(parse_qsl(parts.query))
    query["options"] = f"{query.get('options', '')} -c {setting}".strip()
    return urlunsplit(parts._replace(query=urlencode(query, quote_via=quote)))


def test_a_failed_flush_keeps_the_buffer_for_a_retry(store_url):
    with open_store(store_url) as s:
        s.add_well("A-1")
    # a short wait for locks: SQLite's busy timeout, PostgreSQL's lock_timeout (libpq URL option)
    s = (SQLiteStore(store_url.removeprefix("sqlite:///"), busy_timeout_s=0.2) if store_url.startswith("sqlite")
         else open_store(with_server_option(store_url, "lock_timeout=200")))
    try:
        s.append("A-1", frames(6))
        with writes_blocked(store_url):
            with pytest.raises((sqlite3.OperationalError, psycopg.errors.LockNotAvailable)):
                s.flush()
            assert s.pending == 15
        assert s.flush() == 15
        assert s.count("A-1") == 15
    finally:
        s.close()


_wells = itertools.count()
batches = st.lists(st.lists(st.tuples(st.integers(0, 15), st.sampled_from(["wob", "surface_torque"]),
                                      st.floats(-1e5, 1e5, allow_nan=False)), max_size=25), max_size=4)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(batches=batches)
def test_any_sequence_of_batches_reads_back_as_last_write_wins(store, batches):
    """Model: a dict (channel, index) -> value where a later write replaces an earlier one."""
    well = f"H-{next(_wells)}"
    store.add_well(well)
    model = {}
    for batch in batches:
        store.append(well, [Frame(T0 + i, {ch: v}) for i, ch, v in batch])
        assert store.flush() == len({(ch, i) for i, ch, _ in batch})
        model.update({(ch, i): v for i, ch, v in batch})
    tracks = store.samples(well, ["wob", "surface_torque"])
    for ch in ("wob", "surface_torque"):
        want = sorted((i, v) for (c, i), v in model.items() if c == ch)
        np.testing.assert_array_equal(tracks[ch].index, [T0 + i for i, _ in want])
        np.testing.assert_array_equal(tracks[ch].values, [v for _, v in want])


# -- derived channels --------------------------------------------------------------------------

def test_derived_channels_carry_unit_and_producer(store, store_url):
    info = store.define_channel("mse")                   # unit, producer and range from the track registry
    assert (info.unit, info.producer, info.low, info.high) == ("Pa", "drilltwin.twin.derived", 0.0, math.inf)
    assert info.description == TRACKS["mse"].description
    store.define_channel("mse")                          # same again: fine
    store.append("A-1", [Frame(T0, {"mse": 2.5e8, "wob": 1e5}), Frame(T0 + 1, {"mse": 2.7e8})])
    assert store.flush() == 3
    with open_store(store_url) as other:                 # declared in the database, not only here
        assert other.channels()["mse"].producer == "drilltwin.twin.derived"
        t = other.samples("A-1", "mse")["mse"]
        assert t.unit == "Pa"
        np.testing.assert_array_equal(t.values, [2.5e8, 2.7e8])
        with pytest.raises(ValueError, match=r"channel 'mse' value -1.0 Pa .*valid range is \[0, inf\] Pa"):
            other.append("A-1", [Frame(T0 + 2, {"mse": -1.0})])
        with pytest.raises(ValueError, match="channel 'mse' value inf"):
            other.append("A-1", [Frame(T0 + 2, {"mse": math.inf})])


def test_a_database_with_a_derived_track_unlike_the_registry_is_refused(store):
    """A database written under an older registry (here msi in unit '1') is refused, naming both."""
    store.define_channel("msi")
    store._conn.execute("UPDATE channels SET unit = '1' WHERE name = 'msi'")
    with pytest.raises(ValueError, match=r"channel 'msi' is already defined with unit '1'.*"
                                         r"registry has unit 'Pa\*s/m'"):
        store.define_channel("msi")
    with pytest.raises(ValueError, match="is a canonical measured channel"):
        store.define_channel("wob")


@pytest.mark.parametrize("name", ["rock_strength", "Rock Strength", "", None])
def test_a_track_not_in_the_registry_is_refused(store, name):
    with pytest.raises(ValueError, match=rf"channel name = {re.escape(repr(name))}: not in the track registry.*mse"):
        store.define_channel(name)
    with pytest.raises(KeyError, match="declare a derived channel with define_channel"):
        store.append("A-1", [Frame(T0, {"rock_strength": 1e8})])


def test_a_database_with_other_channel_units_is_refused(store_url):
    with open_store(store_url) as s:
        s._conn.execute("UPDATE channels SET unit = 'ft' WHERE name = 'hole_depth'")
    with pytest.raises(ValueError, match=r"'hole_depth' is stored with unit 'ft'.*canonical channel has unit 'm'"):
        open_store(store_url)


# -- advisories and the set-point audit log ----------------------------------------------------

def test_advisories_round_trip_and_filter(store):
    items = [Advisory(T0 + 30, "warning", "STICK_SLIP", "severity 1.4 for 60 s", 0.8,
                      ("torque range 6 kN·m over 12 s", "first torsional period 4.1 s")),
             Advisory(T0 + 10, "info", "MSE_RISE", "MSE up 20 % in 5 m", 0.55),
             Advisory(T0 + 50, "alarm", "KICK", "pit gain 2 m3 and flow out up", 0.95)]
    for a in items:
        store.add_advisory("A-1", a)
    assert store.advisories("A-1") == sorted(items, key=lambda a: a.time_s)
    assert store.advisories("A-1", min_severity="warning") == [items[0], items[2]]
    assert store.advisories("A-1", start=T0 + 10, end=T0 + 50) == [items[1], items[0]]
    with pytest.raises(ValueError, match="min_severity = 'critical'"):
        store.advisories("A-1", min_severity="critical")


@pytest.mark.parametrize("kwargs, match", [
    ({"severity": "critical"}, "advisory.severity = 'critical': must be one of info, warning, alarm"),
    ({"certainty": 1.5}, r"advisory.certainty = 1.5: must be in \[0, 1\]"),
    ({"certainty": math.nan}, "advisory.certainty = nan: must be a finite number"),
    ({"why": "one string"}, "advisory.why = 'one string': must be a sequence of strings"),
    ({"why": ("ok", " ")}, "advisory.why = ' '"),
    ({"time_s": math.nan}, "advisory.time_s = nan"),
    ({"code": ""}, "advisory.code = ''"),
])
def test_advisory_fields_are_validated(kwargs, match):
    args = {"time_s": T0, "severity": "info", "code": "C", "message": "m", "certainty": 0.5, **kwargs}
    with pytest.raises(ValueError, match=match):
        Advisory(**args)


def test_setpoint_audit_log_round_trip_and_filter(store):
    accepted = SetPointRecord(T0, "wob", 1.6e5, "N", "MSE optimum", "optimizer", True, "within limits")
    refused = SetPointRecord(T0 + 5, "rotary_speed", 25.0, "rad/s", "escape stick-slip", "driller:jdoe", False,
                             "above the 20 rad/s limit of the top drive")
    store.log_setpoint("A-1", refused)
    store.log_setpoint("A-1", accepted)
    assert store.setpoint_log("A-1") == [accepted, refused]
    assert store.setpoint_log("A-1", accepted=False) == [refused]
    assert store.setpoint_log("A-1", start=T0 + 1) == [refused]


@pytest.mark.parametrize("kwargs, match", [
    ({"accepted": False, "envelope_reason": ""}, "a refused set point needs the envelope's reason"),
    ({"value": math.inf}, "setpoint.value = inf"),
    ({"actor": ""}, "setpoint.actor = ''"),
    ({"accepted": 1}, "setpoint.accepted = 1: must be True or False"),
])
def test_setpoint_fields_are_validated(kwargs, match):
    args = {"time_s": T0, "name": "wob", "value": 1e5, "unit": "N", "reason": "r", "actor": "a",
            "accepted": True, **kwargs}
    with pytest.raises(ValueError, match=match):
        SetPointRecord(**args)


# -- URLs --------------------------------------------------------------------------------------

@pytest.mark.parametrize("url, match", [
    ("mysql://u@127.0.0.1/db", "unknown scheme 'mysql'; valid schemes: sqlite, postgresql"),
    ("store.db", "no scheme; valid URLs: sqlite:///"),
    ("sqlite://host/x.db", "a SQLite URL is sqlite:/// followed by the file path"),
    ("sqlite:///", "a SQLite URL is sqlite:/// followed by the file path"),
])
def test_bad_urls_name_the_scheme_and_the_valid_ones(url, match):
    with pytest.raises(ValueError, match=match):
        open_store(url)


def test_sqlite_url_in_a_missing_folder_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="folder .*no_such_dir.* does not exist"):
        open_store(f"sqlite:///{tmp_path}/no_such_dir/x.db")


def test_unreachable_postgresql_is_named_without_its_password():
    with socket.socket() as s:          # a port that nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(ConnectionError, match=rf"postgresql://twin:\*\*\*@127.0.0.1:{port}/db") as err:
        open_store(f"postgresql://twin:s3cret@127.0.0.1:{port}/db")
    assert "s3cret" not in str(err.value)
