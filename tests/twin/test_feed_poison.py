"""Issue 14, the poisoned feed: one WITS0 frame stamped in 2098 was stored, the good frames after
it were dropped as "not after the previous frame" with no alarm, and a restart resumed from the
2098 index and dropped every frame.

Over a real loopback TCP socket (Wits0Server → Wits0Client → Twin, SQLite store in tmp_path):
the 2098 frame is quarantined, counted and alarmed, every good frame is stored, and a restart
on a store that holds a 2098 sample (as the unfixed twin left it) resumes from the last
plausible index. Without sockets (Twin.ingest, a fake clock): the rule of twin/feed_clock.py
for jumps within a day of the clock: an outlier is quarantined, a sustained jump is taken
after CONFIRM_FRAMES frames with nothing lost, an outage is no jump, a jump back is refused.
"""

import asyncio
import time

import pytest

from drilltwin.io.channels import Frame
from drilltwin.io.store import open_store
from drilltwin.io.wits0 import encode_frame
from drilltwin.io.wits0_net import Wits0Client, Wits0Server
from drilltwin.twin.feed_clock import (CLOCK_WINDOW_S, CONFIRM_FRAMES, HELD, NOT_AFTER, QUARANTINED_AHEAD,
                                       QUARANTINED_BEHIND, QUARANTINED_JUMP)
from drilltwin.twin.hub import TwinHub
from drilltwin.twin.runtime import Twin, TwinSettings, running

WELL = "P-1"
Y2098 = 4_052_419_200.0          # 2098-06-01 00:00:00 UTC
TIMEOUT_S = 20.0


def _frame(t, i):
    return Frame(float(t), {"bit_depth": 3000.0 + 0.01 * i, "hole_depth": 3000.0 + 0.01 * i, "rop": 0.01})


def _twin(store, clock=time.time, live_feed=True):
    return Twin(None, store, TwinHub(), TwinSettings(WELL, flush_every=5, watch_period_s=0.02, live_feed=live_feed),
                clock=clock)


async def _until(condition, what):
    deadline = time.monotonic() + TIMEOUT_S
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        await asyncio.sleep(0.01)


async def _serve(store, frames):
    """The frames over a loopback WITS0 feed into a fresh twin on store; the twin's summary."""
    twin = _twin(store)
    async with Wits0Server() as server:
        feed = Wits0Client("127.0.0.1", server.port, backoff_initial_s=0.05, backoff_max_s=0.2, idle_timeout_s=10.0)
        async with running(twin, feed):
            await _until(lambda: server.client_count == 1, "the twin to connect")
            for f in frames:
                server.broadcast(encode_frame(f))
            rep = feed.report
            await _until(lambda: rep.frames + sum(rep.frames_dropped.values()) == len(frames), "every frame decoded")
    return twin, feed


def test_a_2098_frame_is_quarantined_and_a_restart_resumes_from_the_last_plausible_index(tmp_path):
    t0 = float(int(time.time())) - 300
    good = [_frame(t0 + i, i) for i in range(40)]
    poisoned = [*good[:10], _frame(Y2098, 10), *good[10:]]
    db = f"sqlite:///{tmp_path / 'twin.db'}"

    async def first():
        with open_store(db) as store:
            twin, feed = await _serve(store, poisoned)
            return twin.summary(), feed.report, store.last_index(WELL), store.count(WELL)

    summary, report, last, count = asyncio.run(asyncio.wait_for(first(), 60))
    assert report.frames == 41 and not report.frames_dropped       # the decoder passes it on, unharmed
    assert summary.frames == 40 and summary.skipped[QUARANTINED_AHEAD] == 1
    assert "not after the previous frame" not in summary.skipped
    assert summary.advisories["FEED_CLOCK_JUMP"] == 1
    assert any(a.startswith("FEED_CLOCK_JUMP: ") and "2098-06-01" in a for a in summary.alarms)
    assert last == good[-1].time_s and count == 40 * 3

    with open_store(db) as store:        # the store as the unfixed twin left it: a sample in 2098
        store.append(WELL, [_frame(Y2098, 99)])
        store.flush()
    more = [_frame(t0 + i, i) for i in range(37, 50)]       # three already stored, ten new

    async def second():
        with open_store(db) as store:
            twin, _ = await _serve(store, more)
            return twin, store.samples(WELL, "hole_depth", start=good[-1].time_s + 0.5, end=Y2098)["hole_depth"]

    twin, after = asyncio.run(asyncio.wait_for(second(), 60))
    summary = twin.summary()
    assert twin.resume_after == good[-1].time_s
    assert summary.advisories["STORE_AHEAD"] == 1
    assert summary.skipped["already in the store (resumed)"] == 3 and summary.frames == 10
    assert after.index.tolist() == [f.time_s for f in more[3:]]


class FakeClock:
    def __init__(self, t):
        self.t = t

    def __call__(self):
        return self.t


def _ingest(twin, clock, frames, step_s=1.0):
    for f in frames:
        twin.ingest(f)
        clock.t += step_s


T0 = 1_700_000_000.0


def test_an_outlier_within_a_day_is_held_then_quarantined_when_the_feed_carries_on():
    store, clock = open_store("sqlite:///:memory:"), FakeClock(T0 + 0.5)
    twin = _twin(store, clock)
    frames = [_frame(T0 + i, i) for i in range(30)]
    _ingest(twin, clock, [*frames[:10], _frame(T0 + 7200, 10), *frames[10:]])
    twin.flush()
    s = twin.summary()
    assert s.frames == 30 and s.skipped[QUARANTINED_JUMP] == 1 and s.advisories["FEED_CLOCK_JUMP"] == 1
    assert store.last_index(WELL) == frames[-1].time_s


def test_a_sustained_jump_is_taken_after_the_confirming_frames_and_nothing_is_lost():
    store, clock = open_store("sqlite:///:memory:"), FakeClock(T0 + 0.5)
    twin = _twin(store, clock)
    before = [_frame(T0 + i, i) for i in range(10)]
    jumped = [_frame(T0 + 7200 + i, 10 + i) for i in range(CONFIRM_FRAMES + 5)]
    _ingest(twin, clock, before)
    _ingest(twin, clock, jumped[:CONFIRM_FRAMES - 1])
    assert twin.frames == 10 and twin.summary().skipped[HELD] == CONFIRM_FRAMES - 1     # held, not yet taken
    _ingest(twin, clock, jumped[CONFIRM_FRAMES - 1:])
    twin.flush()
    s = twin.summary()
    assert s.frames == 10 + len(jumped) and not any(k.startswith("quarantined") for k in s.skipped)
    assert s.advisories["FEED_CLOCK_JUMP"] == 1 and s.advisories["FEED_CLOCK_ACCEPTED"] == 1
    assert store.samples(WELL, "hole_depth")["hole_depth"].index.size == 10 + len(jumped)


def test_frames_after_an_outage_are_no_jump_and_a_sparse_log_is_no_jump():
    store, clock = open_store("sqlite:///:memory:"), FakeClock(T0 + 0.5)
    twin = _twin(store, clock)
    _ingest(twin, clock, [_frame(T0 + i, i) for i in range(5)])
    clock.t += 1200                                                   # 20 min without data
    _ingest(twin, clock, [_frame(T0 + 1205 + i, 5 + i) for i in range(5)])
    # a log with a row every 10 min, replayed as fast as it can be (the clock hardly moves)
    rows = [_frame(T0 + 3000 + 600 * i, 10 + i) for i in range(3 * CONFIRM_FRAMES)]
    _ingest(twin, clock, rows, step_s=1e-3)
    s = twin.summary()
    assert s.frames == 10 + len(rows)
    assert s.advisories.get("FEED_CLOCK_JUMP", 0) <= 1                # at most the first step of the log


def test_a_jump_back_beyond_the_window_is_quarantined_with_an_alarm_a_small_one_is_only_skipped():
    store, clock = open_store("sqlite:///:memory:"), FakeClock(T0 + 0.5)
    twin = _twin(store, clock)
    _ingest(twin, clock, [_frame(T0 + i, i) for i in range(10)])
    _ingest(twin, clock, [_frame(T0 + 5, 5)])                         # a repeat: no alarm
    assert twin.summary().skipped[NOT_AFTER] == 1 and not twin.summary().alarms
    back = [_frame(T0 - 2 * CLOCK_WINDOW_S + i, 20 + i) for i in range(2 * CONFIRM_FRAMES)]
    _ingest(twin, clock, back)
    s = twin.summary()
    assert s.frames == 10 and s.skipped[QUARANTINED_BEHIND] == len(back)
    assert s.advisories["FEED_CLOCK_JUMP"] == 1 and "FEED_CLOCK_JUMP" in s.alarms[0]


@pytest.mark.parametrize("t", [float("nan"), float("inf")])
def test_a_frame_without_a_finite_time_is_quarantined(t):
    store, clock = open_store("sqlite:///:memory:"), FakeClock(T0 + 0.5)
    twin = _twin(store, clock)
    _ingest(twin, clock, [_frame(T0, 0), Frame(t, {"hole_depth": 3000.0}), _frame(T0 + 1, 1)])
    s = twin.summary()
    assert s.frames == 2 and s.advisories["FEED_CLOCK_JUMP"] == 1


def test_a_recording_sorted_in_time_has_gaps_not_jumps_but_a_2098_row_is_still_quarantined():
    store, clock = open_store("sqlite:///:memory:"), FakeClock(T0 + 1e5)
    twin = _twin(store, clock, live_feed=False)
    rows = [_frame(T0 + i, i) for i in range(5)] + [_frame(T0 + 7200 + i, 5 + i) for i in range(3)]
    _ingest(twin, clock, [*rows, _frame(Y2098, 8)], step_s=1e-3)
    s = twin.summary()
    clock_reasons = (QUARANTINED_AHEAD, QUARANTINED_JUMP, QUARANTINED_BEHIND, HELD, NOT_AFTER)
    assert s.frames == len(rows)
    assert {k: s.skipped[k] for k in clock_reasons if k in s.skipped} == {QUARANTINED_AHEAD: 1}
    assert list(s.advisories) == ["FEED_CLOCK_JUMP"] and "2098-06-01" in s.alarms[0]
