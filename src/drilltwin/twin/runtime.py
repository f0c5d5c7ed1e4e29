"""The real-time twin: the loop of thesis Figure 2-15 between a rig's data feed and its
control system (see /work/shared/DESIGN.md, "Data flow").

    feed (WITS0 over TCP, or a replayed log)                     one Frame at a time
      → store (batched: `flush_every` frames or `flush_period_s`; acknowledged samples counted;
        while engaged a due flush waits for the end of the next control step)
      → what the frame tells (twin.frame_tracks): derived tracks (MSE, HMSE, MSI, depth of
        cut, stick-slip swing: twin.derived), the rock estimate (estimate.ekf), the well
        operations (pore pressure, ECD, kick detection, solids, surge/swab, heave and the
        expert-system advisor: twin.well_ops), and the advisories they raise
      → estimator (ε, σ, μ, wear flat: estimate.ekf.RockBitEKF, one estimate per window)
      → policy (drilltwin.control.policy: the NMPC on the rig's 10-Hz samples, or the static
        optimum every `control_period_s`), asked in a worker thread, off the event loop
      → safety envelope (control.envelope: limits, ramps, watchdog, driller override)
      → rig (OPC UA: io.opcua_rig.RigClient.write_set_point, heartbeat)
    and everything to the hub (twin.hub.TwinHub) that the dashboard reads and acts through.

Every proposal, the controller's or a driller's, is written to the store's set-point audit log
(what, when, why, by whom, accepted or refused and the reason), one record per set point (wob
[N], rotary_speed [rad/s]). A proposal the envelope accepts but the rig refuses is logged as
refused with the rig's reason, and disengages the twin.

Clock: `clock()` is the process clock [s] that the envelope's limits are in: UNIX time for a
live feed; for a virtual rig running at k × real time, a `ScaledClock` (k × wall time), so
that ramp rates and deadlines keep their physical meaning in rig seconds. The envelope judges
the age of data by when the twin received it (frames are re-stamped with the arrival time
for it), not by the source's time stamps; the store keeps the source's.

Safety: the auto-driller starts disengaged. `engage` (a user, via the dashboard or the CLI)
arms the envelope at the rig's current set point, tells the rig to take remote set points and
starts heartbeats. A watchdog trip (stale data, missed control deadline), a driller override,
a refused write or a lost rig link disengages it: no more set points, the rig is told to hold
(`RigLink.disengage`), heartbeats stop (so the rig's own watchdog holds it even if that
message is lost), and an alarm advisory says why. Only a new `engage` re-arms it.

Restart: on start the twin reads the store's `last_index` of the well and skips frames up to
it (already stored), so a restarted twin resumes without duplicates. Only an index at most
MAX_AHEAD_S ahead of the clock is trusted (STORE_AHEAD alarm otherwise).

Feed clock: a frame far ahead of the clock, or after a jump of the feed's clock, is quarantined
(counted in the summary's `skipped`, FEED_CLOCK_JUMP alarm), never stored as the high-water
mark; the rule is in twin/feed_clock.py.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import contextlib
import logging
import math
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Protocol

import numpy as np

from ..app import build_case
from ..config import Scenario
from ..control.envelope import (
    NEEDED,
    Command,
    Decision,
    EnvelopeLimits,
    SafetyEnvelope,
    Status,
)
from ..control.policy import Policy, Proposal
from ..control.sensors import Reading
from ..estimate.ekf import Estimate, RockBitEKF
from ..io.channels import Frame
from ..io.advisory import Advisory
from ..io.store import SetPointRecord, Store
from ..io.wits0_net import Wits0Client
from ..io.wits0 import MAX_AHEAD_S
from .derived import DerivedSettings, StickSlipMonitor
from .feed_clock import FeedClock, span, when
from .frame_tracks import FrameTracks
from .hub import DERIVED as HUB_DERIVED
from .hub import Actions, ControllerState, TwinHub
from .well_ops import WellOps

log = logging.getLogger(__name__)

REFUSALS_ALARM = 3
"""Consecutive refused proposals that raise an alarm (once, until one is accepted)."""

FLUSH_DEFER_LIMIT = 5
"""While engaged, a due flush waits for the next control step, but never past this many times
flush_every frames."""

POLICY_INPUTS = ("wob", "surface_torque", "rotary_speed")
"""The channels a policy's reading cannot do without (a dropped sensor value skips the step)."""
RIG_REQUEST_TIMEOUT_S = 5.0
"""Wall time after which a request to the rig counts as failed [s]."""


class RigLink(Protocol):
    """What the twin needs of the rig's control system (drilltwin.io.opcua_rig.RigClient)."""

    async def write_set_point(self, wob_n: float | None = None, rotary_speed_rad_s: float | None = None) -> None: ...
    async def heartbeat(self) -> None: ...
    async def engage(self) -> None: ...
    async def disengage(self) -> None: ...
    async def status(self): ...


class ScaledClock:
    """Process time [s] running at `speedup` × wall time from `start_s` (UNIX s) now."""

    def __init__(self, speedup: float, start_s: float):
        _positive("speedup", speedup)
        self.speedup, self.start_s, self._wall0 = speedup, start_s, time.monotonic()

    def __call__(self) -> float:
        return self.start_s + self.speedup * (time.monotonic() - self._wall0)


CONTROL_PERIOD_WALL_S, DATA_DEADLINE_WALL_S, CONTROL_DEADLINE_WALL_S = 0.25, 1.5, 3.0
"""The twin's control period and envelope deadlines in wall seconds (see `scaled_timing`)."""


def scaled_timing(speedup: float, frame_interval_s: float) -> dict[str, float]:
    """Control period and envelope deadlines [rig s] for frames every frame_interval_s [rig s]
    from a rig at `speedup` × real time: a few frames at least, and the wall times above ×
    speedup, so that a loaded machine's hiccups do not trip a fast virtual rig."""
    _positive("speedup", speedup)
    _positive("frame_interval_s", frame_interval_s)
    return {"control_period_s": max(frame_interval_s, CONTROL_PERIOD_WALL_S * speedup),
            "data_deadline_s": max(3 * frame_interval_s, DATA_DEADLINE_WALL_S * speedup),
            "control_deadline_s": max(6 * frame_interval_s, CONTROL_DEADLINE_WALL_S * speedup)}


def _positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r}: valid range > 0")


@dataclass(frozen=True)
class TwinSettings:
    """well: the store's and the hub's name of the well; control_period_s: between two
    proposals [s of the process clock]; flush_every: frames per store flush [-];
    flush_period_s, watch_period_s, heartbeat_period_s: wall time between flushes of a
    slow feed, watchdog checks and rig heartbeats [s]; epsilon_level: probability of the ε
    interval [-]; actor: who the controller's proposals are logged as; description: of the
    well in the store (default: the scenario's name); live_feed: frames come as the rig sends
    them, so a jump of their clock is watched (twin/feed_clock.py; False for a recording sorted
    in time, where only frames far ahead of the clock are quarantined)."""

    well: str
    control_period_s: float = 5.0
    flush_every: int = 10
    flush_period_s: float = 1.0
    watch_period_s: float = 0.1
    heartbeat_period_s: float = 0.5
    epsilon_level: float = 0.95
    actor: str = "auto-driller"
    description: str = ""
    live_feed: bool = True

    def __post_init__(self) -> None:
        if not (isinstance(self.well, str) and self.well.strip()):
            raise ValueError(f"well = {self.well!r}: a non-empty name is needed")
        for name in ("control_period_s", "flush_period_s", "watch_period_s", "heartbeat_period_s"):
            _positive(name, getattr(self, name))
        if not (isinstance(self.flush_every, int) and self.flush_every >= 1):
            raise ValueError(f"flush_every = {self.flush_every!r}: valid range integer >= 1")
        if not 0.5 <= self.epsilon_level < 1.0:
            raise ValueError(f"epsilon_level = {self.epsilon_level!r}: valid range 0.5 <= level < 1")


@dataclass
class TwinSummary:
    """What the twin did: frames ingested and skipped (by reason), samples acknowledged by the
    store, metres drilled (deepest hole depth less the first) and mean ROP [m/s] over the
    process time between the first and last frame [s], stick-slip time [s], proposals and how
    many were accepted (written), refused and changed the set point, alarms (messages),
    advisories raised (count per code), feed gaps, latency from frame arrival to the set point written [wall s], the last ε estimate [Pa]."""

    well: str
    frames: int
    skipped: dict[str, int]
    acknowledged_samples: int
    metres_drilled: float
    elapsed_s: float
    mean_rop_m_s: float | None
    stick_slip_s: float
    proposals: int
    accepted: int
    refused: int
    changes: int
    alarms: list[str]
    advisories: dict[str, int]
    feed_gaps: int
    latency_p50_s: float | None
    latency_p99_s: float | None
    epsilon_pa: float | None
    engaged: bool

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass
class _Received:
    frame: Frame          # as sent (source time stamp)
    stamped: Frame        # re-stamped with the arrival time on the process clock, for the envelope
    wall_s: float         # time.perf_counter() at arrival


@dataclass
class _Track:
    """Running figures of the summary."""

    first: tuple[float, float] | None = None   # (time, hole depth) of the first frame with a depth
    last: tuple[float, float] | None = None
    deepest_m: float = -math.inf               # a hole depth re-set back must not count as drilled
    stick_slip_s: float = 0.0
    last_time: float | None = None
    skipped: Counter = field(default_factory=Counter)
    latencies: list[float] = field(default_factory=list)
    alarms: list[str] = field(default_factory=list)
    advisories: Counter = field(default_factory=Counter)


class Twin:
    """The twin of one well (see the module docstring).

    scenario: the well (bit and string for the estimator, the stick-slip monitor and the
    envelope's limits; None for a feed of an unknown well: no estimates, no stick-slip, no
    rig); store, hub: where data goes; rig: the rig's control system (None: advisory only,
    nothing is written); controller: the auto-driller, a drilltwin.control.policy.Policy (None:
    none; one that needs `sample_rate_hz` is stepped on each high-rate `sample`, others every
    control_period_s on the frames); limits: the envelope's
    (default from the scenario); estimator, stick_slip: default from the scenario's case (None:
    none); derived: settings of the derived tracks (default: the scenario's bit diameter);
    well_ops: the well-operations tracks and advisories (default: from the scenario; None: none);
    clock: the process clock [s]; on_flush(acknowledged_total, last_index): called after each
    flush.
    """

    def __init__(self, scenario: Scenario | None, store: Store, hub: TwinHub, settings: TwinSettings, *,
                 rig: RigLink | None = None, controller: Policy | None = None,
                 limits: EnvelopeLimits | None = None, estimator: RockBitEKF | None | str = "default",
                 stick_slip: StickSlipMonitor | None | str = "default", derived: DerivedSettings | None = None,
                 well_ops: WellOps | None | str = "default",
                 clock: Callable[[], float] = time.time, on_flush: Callable[[int, float | None], None] | None = None):
        case = None if scenario is None else build_case(scenario)
        if limits is None and case is not None:
            limits = EnvelopeLimits.from_scenario(scenario, options=case.options)
        if rig is not None and (limits is None or case is None):
            raise ValueError("rig: writing set points needs the well's scenario (its limits and first set point)")
        self.scenario, self.store, self.hub, self.settings = scenario, store, hub, settings
        self.rig, self.controller, self.clock, self.on_flush = rig, controller, clock, on_flush
        self.well, self.limits = settings.well, limits
        self.tracks = FrameTracks(case, scenario, estimator=estimator, stick_slip=stick_slip, derived=derived,
                                  well_ops=well_ops, epsilon_level=settings.epsilon_level)
        self.envelope: SafetyEnvelope | None = None
        self.engaged = False        # the twin commands the rig (its auto-driller, or a driller by hand)
        self.manual = False         # ... by hand: the policy is not asked
        self.frames = self.acknowledged = 0
        self.proposals = self.accepted = self.refused = self.changes = 0
        self.feed: Wits0Client | None = None
        self._latest: _Received | None = None
        self._sample: tuple[float, dict[str, float], float] | None = None   # (t [s], values, wall s)
        self._sample_depth: tuple[float, float] | None = None              # (t [s], bit depth [m])
        self._fresh_sample = False
        self.samples = 0
        self._policy_thread = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="drilltwin-policy")
        self._written: Command | None = None
        self._published_map = None
        self._refused_in_row = 0
        self._last_control: float | None = None
        self._pending_frames, self._flush_due = 0, False
        self._last_flush = time.monotonic()
        self._gaps_reported = (0, 0)       # gaps whose loss / whose return was reported
        self._track = _Track()
        self.feed_clock = FeedClock(watch_jumps=settings.live_feed)
        self._new_frame = asyncio.Event()
        self._tasks: set[asyncio.Task] = set()
        self._prepare_store()
        top = store.last_index(self.well)
        self.resume_after = store.last_index(self.well, before=clock() + MAX_AHEAD_S)   # only plausible ones
        self._stored_ahead = top if top != self.resume_after else None
        hub.register_actions(self.well, Actions(self.engage, self.disengage, self.propose_setpoints, self.take_manual))

    def _prepare_store(self) -> None:
        self.store.add_well(self.well, self.settings.description or getattr(self.scenario, "name", ""))
        self.tracks.define_channels(self.store)

    # --- life -------------------------------------------------------------------------------
    async def start(self) -> None:
        """Start the timers (watchdog and flush, heartbeat) and the control loop."""
        if self.resume_after is not None:
            self.advise("info", "RESUMED", f"resuming well {self.well!r}: samples up to index "
                        f"{self.resume_after:.6g} are in the store; later frames are taken from here", 1.0)
        if self._stored_ahead is not None:
            self.advise("alarm", "STORE_AHEAD", f"the store holds samples of well {self.well!r} up to "
                        f"{when(self._stored_ahead)}, more than {span(MAX_AHEAD_S)} ahead of the twin's clock: "
                        "not trusted as the resume point", 1.0)
        for job in (self._watch_loop(), self._heartbeat_loop(), self._control_loop()):
            self._spawn(job)
        self._publish_controller("disengaged")

    async def run(self, feed: Wits0Client) -> None:
        """Ingest the feed's frames until it stops (feed.stop())."""
        self.feed = feed
        async for frame in feed.frames():
            self.ingest(frame, time.perf_counter())

    async def stop(self) -> None:
        """Stop the control loop and the timers, tell the rig to hold, flush the store, release
        the controller."""
        for task in list(self._tasks):
            task.cancel()
        await asyncio.gather(*self._tasks, return_exceptions=True)
        await self._halt(("the twin is stopping",), "TWIN_STOPPED", "info")
        self.flush()
        if self.controller is not None:
            await self._ask(self.controller.close)
        self._policy_thread.shutdown(wait=False)

    def _spawn(self, job) -> None:
        task = asyncio.get_running_loop().create_task(job)
        self._tasks.add(task)
        task.add_done_callback(self._ended)

    def _ended(self, task: asyncio.Task) -> None:
        self._tasks.discard(task)
        if not task.cancelled() and task.exception() is not None:
            log.error("twin task failed", exc_info=task.exception())
            self._track.alarms.append(f"internal error: {task.exception()!r}")

    # --- ingest -----------------------------------------------------------------------------
    def ingest(self, frame: Frame, received_wall_s: float | None = None) -> None:
        """Take one frame: store it with its derived tracks and estimate, publish it, let the
        envelope see it and wake the control loop; unless the feed's clock (twin.feed_clock)
        quarantines it, or holds it after a jump. received_wall_s: time.perf_counter() when
        it arrived (for the latency figures; default now)."""
        wall = time.perf_counter() if received_wall_s is None else received_wall_s
        track = self._track
        if self.resume_after is not None and frame.time_s <= self.resume_after:
            track.skipped["already in the store (resumed)"] += 1
            return
        verdict = self.feed_clock.check(frame, self.clock())     # a frame ahead or a jumped clock is quarantined
        track.skipped.update(verdict.skipped)
        for severity, code, message in verdict.notices:
            self.advise(severity, code, message, 1.0)
        for taken in verdict.take:
            self._take(taken, wall)

    def _take(self, frame: Frame, wall: float) -> None:
        """Store a frame that the feed's clock allows, with its tracks; publish it; let the
        envelope see it; wake the control loop."""
        track = self._track
        now = self.clock()
        result = self.tracks(frame, track.last_time)
        derived = result.tracks
        track.stick_slip_s += result.stuck_s
        try:
            self.store.append(self.well, [Frame(frame.time_s, frame.values | derived, frame.source)])
        except (ValueError, KeyError) as exc:
            track.skipped["refused by the store"] += 1
            self.advise("warning", "BAD_FRAME", f"frame at {frame.time_s:.6g} s not stored: {exc}", 1.0)
            return
        for n in result.notices:
            self.advise(n.severity, n.code, n.message, n.certainty, n.why)
        self.hub.publish_frame(self.well, frame, {k: v for k, v in derived.items() if k in HUB_DERIVED})
        self.frames += 1
        self._note_depth(frame)
        track.last_time = frame.time_s
        self._latest = _Received(frame, Frame(now, frame.values, frame.source), wall)
        self._pending_frames += 1
        if self._pending_frames >= self.settings.flush_every:
            if self.engaged and self._pending_frames < FLUSH_DEFER_LIMIT * self.settings.flush_every:
                self._flush_due = True      # after the next control step: off the frame-to-set-point path
            else:
                self.flush()
        if self.engaged:
            decision = self.envelope.watch(now, self._latest.stamped)
            if decision.hold and self._stop_commanding(decision.reasons):
                self._spawn(self._tell_rig_to_hold())
                return
        self._new_frame.set()

    def sample(self, time_s: float, values: dict[str, float], received_wall_s: float | None = None) -> None:
        """Take one high-rate surface sample (rig time time_s [s]; canonical channels, SI: wob,
        hook_load, surface_torque, rotary_speed, bit_depth, ...) from the rig's control system:
        not stored (the frames are the record), but the control input of a policy that needs
        `sample_rate_hz`."""
        wall = time.perf_counter() if received_wall_s is None else received_wall_s
        if self._sample is not None and time_s <= self._sample[0]:
            self._track.skipped["sample not after the previous sample"] += 1
            return
        self._sample, self._fresh_sample = (time_s, dict(values), wall), True
        self.samples += 1
        if self.engaged and not self.manual and self._high_rate():
            self._new_frame.set()

    def rig_link_changed(self, up: bool, reason: str) -> None:
        """The rig's control link went down or came back (RigClient.on_link). Down: nothing more
        is written and the alarm says so (the rig's own heartbeat watchdog holds it). Back:
        commanding resumes only when a driller engages again."""
        if not up:
            if not self._stop_commanding((f"rig link lost: {reason}",), "RIG_LINK_LOST"):
                self.advise("alarm", "RIG_LINK_LOST", f"rig link lost: {reason}; nothing can be written to the rig", 1.0)
            return
        self.advise("info", "RIG_LINK_RESTORED", f"rig link back ({reason}); the twin writes again only when a "
                    "driller engages (or takes over)", 1.0)

    def _high_rate(self) -> bool:
        """The policy is stepped on samples: it needs a rate, and samples come."""
        return self.controller is not None and self.controller.sample_rate_hz is not None and self._sample is not None

    def _reading(self) -> tuple[Reading | None, float]:
        """The policy's input now (None if the sample lacks a POLICY_INPUTS channel), and the wall
        time its data arrived: the latest high-rate sample
        if the policy is stepped on samples, else the latest frame; surface torque less the
        string's friction (as for the estimator); ROP from the bit depth's change between
        samples (a frame's own ROP otherwise)."""
        if self._high_rate():
            t, v, wall = self._sample
            fresh, self._fresh_sample = self._fresh_sample, False
            rop = v.get("rop", 0.0)
            if "bit_depth" in v and self._sample_depth is not None and t > self._sample_depth[0]:
                rop = (v["bit_depth"] - self._sample_depth[1]) / (t - self._sample_depth[0])
            if fresh and "bit_depth" in v:
                self._sample_depth = (t, v["bit_depth"])
        else:
            t, v, wall, fresh = self._latest.frame.time_s, self._latest.frame.values, self._latest.wall_s, True
            rop = v.get("rop", 0.0)
        if any(k not in v for k in POLICY_INPUTS):
            self._track.skipped[f"control step: sample lacks one of {', '.join(POLICY_INPUTS)}"] += 1
            return None, wall
        at_bit = self.tracks.at_the_bit(Frame(t, v)).values
        depth = v.get("bit_depth", v.get("hole_depth", math.nan))
        return Reading(t, v["wob"], v.get("hook_load", math.nan), at_bit["surface_torque"], v["rotary_speed"], rop,
                       depth, fresh, self.tracks.estimate), wall

    async def _rig(self, request):
        """A request to the rig that gives up after RIG_REQUEST_TIMEOUT_S (a request lost with its
        link must not hold up the control loop)."""
        task = asyncio.ensure_future(request)
        done, _ = await asyncio.wait({task}, timeout=RIG_REQUEST_TIMEOUT_S)
        if not done:        # cancelled, not awaited: a client that swallows the cancellation must not hang us
            task.cancel()
            task.add_done_callback(lambda t: t.cancelled() or t.exception())
            raise TimeoutError(f"the rig did not answer within {RIG_REQUEST_TIMEOUT_S:g} s")
        return task.result()

    async def _ask(self, method, *args):
        """A policy method called in the policy's worker thread (its solves never block ingest)."""
        return await asyncio.get_running_loop().run_in_executor(self._policy_thread, method, *args)

    def _note_depth(self, frame: Frame) -> None:
        depth = frame.values.get("hole_depth")
        if depth is not None:
            track = self._track
            if track.first is None:
                track.first = (frame.time_s, depth)
            track.last = (frame.time_s, depth)
            track.deepest_m = max(track.deepest_m, depth)

    def flush(self) -> int:
        """Write the buffered samples; returns how many this flush acknowledged."""
        n = self.store.flush()
        self._pending_frames, self._flush_due = 0, False
        self._last_flush = time.monotonic()
        if n:
            self.acknowledged += n
            if self.on_flush is not None:
                self.on_flush(self.acknowledged, self._track.last_time)
        return n

    # --- advisories -------------------------------------------------------------------------
    def advise(self, severity: str, code: str, message: str, certainty: float, why: tuple[str, ...] = ()) -> None:
        """An advisory to the store and the hub (alarms also to the summary)."""
        advisory = Advisory(self.clock(), severity, code, message, certainty, why)
        self.store.add_advisory(self.well, advisory)
        self.hub.publish_advisory(self.well, advisory)
        self._track.advisories[code] += 1
        if severity == "alarm":
            self._track.alarms.append(f"{code}: {message}")
        log.log(logging.WARNING if severity != "info" else logging.INFO, "%s %s: %s", severity, code, message)

    def _check_gaps(self) -> None:
        feed = self.feed
        if feed is None:
            return
        lost, back = self._gaps_reported
        for gap in feed.gaps[lost:]:
            self.advise("warning", "FEED_LOST", f"data feed {feed.host}:{feed.port} lost ({gap.reason}) at "
                        f"{gap.lost_at:.6g} s", 1.0)
            lost += 1
        for gap in feed.gaps[back:]:
            if gap.restored_at is None:
                break
            self.advise("info", "FEED_RESTORED", f"data feed {feed.host}:{feed.port} back at {gap.restored_at:.6g} s "
                        f"after {gap.duration_s:.3g} s without data", 1.0)
            back += 1
        self._gaps_reported = (lost, back)

    # --- timers -----------------------------------------------------------------------------
    async def _watch_loop(self) -> None:
        while True:
            await asyncio.sleep(self.settings.watch_period_s)
            self._check_gaps()
            if self._pending_frames and (self._flush_due or
                                         time.monotonic() - self._last_flush >= self.settings.flush_period_s):
                self.flush()
            if self.engaged and self._latest is not None:
                decision = self.envelope.watch(self.clock(), self._latest.stamped)
                if decision.hold:
                    await self._halt(decision.reasons)

    async def _heartbeat_loop(self) -> None:
        while True:
            await asyncio.sleep(self.settings.heartbeat_period_s)
            if self.engaged and self.rig is not None:
                try:
                    await self._rig(self.rig.heartbeat())
                except Exception as exc:
                    log.warning("rig heartbeat failed: %r", exc)

    async def _control_loop(self) -> None:
        while True:
            await self._new_frame.wait()
            self._new_frame.clear()
            if not self.engaged or self.manual or self.controller is None:
                continue
            now = self.clock()
            period = (1.0 / self.controller.sample_rate_hz if self._high_rate() else self.settings.control_period_s)
            if self._last_control is not None and now - self._last_control < 0.5 * period:
                continue
            self._last_control = now
            reading, wall = self._reading()
            if reading is None:         # a sample without a channel the policy reads: no step on it
                continue
            try:
                proposal = await self._ask(self.controller.propose, now, reading)
            except Exception:   # a failing policy must not leave the rig commanded by nobody
                log.exception("policy %s failed", self.controller.name)   # the traceback: the log's, not the driller's
                await self._halt((f"the {self.controller.name} policy failed (internal error, in the twin's log)",))
                continue
            if not self.engaged or self.manual:        # disengaged (or taken over) while the policy thought
                continue
            await self._decide(proposal, now, self.settings.actor, wall, applied_to_policy=True)
            self._publish_controller(self.controller.status if self.engaged else "disengaged")
            self._publish_map()
            if self._flush_due:
                self.flush()

    def _publish_map(self) -> None:
        smap = self.controller.stability_map
        if smap is not None and smap is not self._published_map:
            self._published_map = smap
            cmd = self.envelope.last_safe
            try:
                self.hub.publish_stability_map(self.well, smap[0], (cmd.wob_n, cmd.rotary_speed_rad_s),
                                               boundary=smap[1])
            except ValueError:   # an internal error; the map is for the dashboard: drilling goes on without it
                log.exception("the regime map was not published")

    # --- deciding and writing ---------------------------------------------------------------
    async def _decide(self, proposal: Proposal, now: float, actor: str, received_wall_s: float | None,
                      applied_to_policy: bool = False) -> Decision:
        """Envelope, rig write, audit log, hub; the envelope's decision. The policy hears what
        the rig runs (accepted: its own proposal went through)."""
        decision = self.envelope.check(proposal.command, now, self._latest.stamped)
        self.proposals += 1
        rig_error = ""
        if decision.accepted:
            cmd = decision.command
            try:
                await self._rig(self.rig.write_set_point(cmd.wob_n, cmd.rotary_speed_rad_s))
            except Exception as exc:
                rig_error = f"the rig refused the write: {type(exc).__name__}: {exc}"
            else:
                if received_wall_s is not None:
                    self._track.latencies.append(time.perf_counter() - received_wall_s)
        ok = decision.accepted and not rig_error
        reasons = [*decision.reasons, *([rig_error] if rig_error else [])]
        for name, value, unit in (("wob", proposal.command.wob_n, "N"),
                                  ("rotary_speed", proposal.command.rotary_speed_rad_s, "rad/s")):
            self._audit(now, name, value, unit, proposal.reason, actor, ok, "; ".join(reasons))
        if ok:
            self.accepted += 1
            cmd = decision.command
            self.changes += cmd != self._written
            self._written = cmd
            self.hub.publish_setpoints(self.well, now, cmd.wob_n, cmd.rotary_speed_rad_s, actor)
            self._refused_in_row = 0
        else:
            self.refused += 1
            self._refused_in_row += 1
            self.hub.audit("setpoints", actor, False, "rig refused" if rig_error else decision.status.value, reasons,
                           self.well, {"wob_n": proposal.command.wob_n, "omega_rad_s": proposal.command.rotary_speed_rad_s})
            if self._refused_in_row == REFUSALS_ALARM:
                self.advise("alarm", "ENVELOPE_REFUSING", f"the envelope refused the last {REFUSALS_ALARM} proposals; "
                            f"the rig holds {decision.command}: {'; '.join(reasons)}", 1.0,
                            ("a held set point may itself be outside a limit; the driller may need to act",))
        if self.controller is not None and self.engaged and not self.manual:
            await self._ask(self.controller.applied, decision.command, ok and applied_to_policy)
        if decision.hold or rig_error:
            await self._halt(reasons)
        return decision

    def _audit(self, now: float, name: str, value: float, unit: str, reason: str, actor: str, accepted: bool,
               envelope_reason: str) -> None:
        if not math.isfinite(value):  # the log holds numbers: a non-finite proposal is kept in the reason
            value, envelope_reason = 0.0, f"proposed value {value!r} (logged as 0); {envelope_reason}"
        self.store.log_setpoint(self.well, SetPointRecord(now, name, value, unit, reason, actor, accepted,
                                                          envelope_reason))

    async def _halt(self, reasons, code: str = "AUTODRILLER_STOPPED", severity: str = "alarm") -> None:
        """Disengage: stop commanding now, say why, then tell the rig to hold."""
        if self._stop_commanding(reasons, code, severity):
            await self._tell_rig_to_hold()

    def _stop_commanding(self, reasons, code: str = "AUTODRILLER_STOPPED", severity: str = "alarm") -> bool:
        """Nothing more is written from now on; False if the twin was not engaged."""
        if not self.engaged:
            return False
        who = "manual driving ended" if self.manual else "auto-driller disengaged"
        self.engaged = self.manual = False
        reason = "; ".join(reasons)
        self.advise(severity, code, f"{who}, the rig holds its set point: {reason}", 1.0)
        self._publish_controller(reason)
        return True

    async def _tell_rig_to_hold(self) -> None:
        if self.rig is not None:
            try:
                await self._rig(self.rig.disengage())
            except Exception as exc:
                log.error("telling the rig to hold failed (%r); its heartbeat watchdog will", exc)

    def _publish_controller(self, status: str) -> None:
        c = self.controller
        self.hub.publish_controller_state(self.well, ControllerState(
            self.clock(), self.engaged, "advisory" if c is None else c.name,
            None if c is None else c.solve_time_s, 0 if c is None else c.fallbacks, status,
            None if c is None else c.plan))

    # --- actions (the dashboard, the CLI) ---------------------------------------------------
    def _refusal(self, reason: str) -> Decision:
        """A refused action; its command is the last safe one (before any, the scenario's set point)."""
        if self.envelope is not None:
            last = self.envelope.last_safe
        elif self.scenario is not None:
            last = Command(self.scenario.simulation.wob, self.scenario.simulation.rotary_speed)
        else:
            reason += " (this twin has no scenario and no rig: the command shown is none, 0)"
            last = Command(0.0, 0.0)
        return Decision(False, last, (reason,), Status.REFUSED)

    async def engage(self, user: str) -> Decision:
        """Arm the envelope at the rig's current set point and hand remote control to the twin's
        auto-driller (from manual driving too)."""
        if self.rig is None or self.controller is None:
            return self._refusal("advisory mode: no rig connection or no controller to engage")
        return await self._arm(user, manual=False)

    async def take_manual(self, user: str) -> Decision:
        """The driller drives from the dashboard: the auto-driller stops proposing; the twin writes
        only the driller's set points (`propose_setpoints`), through the envelope, audited."""
        if self.rig is None:
            return self._refusal("advisory mode: no rig connection to drive")
        if self.engaged:
            self.manual = True
            self.envelope.expect_proposals(self.clock(), False)
            self.advise("info", "MANUAL_DRIVING", f"{user} drives by hand; the auto-driller is off", 1.0)
            self._publish_controller("manual")
            return Decision(True, self.envelope.last_safe, (), Status.ACCEPTED)
        return await self._arm(user, manual=True)

    async def _arm(self, user: str, manual: bool) -> Decision:
        latest, now = self._latest, self.clock()
        if latest is None:
            return self._refusal("no data from the rig yet")
        missing = [k for k in NEEDED if k not in latest.frame.values]
        if missing:
            return self._refusal(f"the latest frame lacks {', '.join(missing)}, which the envelope needs")
        status = await self._rig(self.rig.status())
        command = Command(status.target_wob_n, status.target_rotary_speed_rad_s)
        if self.engaged:
            command = self.envelope.last_safe
        elif self.envelope is None:
            self.envelope = SafetyEnvelope(self.limits, command, now)
        else:
            self.envelope.rearm(now, command)
        decision = self.envelope.watch(now, latest.stamped)
        if decision.status != Status.HOLDING:
            return decision
        if not manual:
            reading, _ = self._reading()
            if reading is None:
                return self._refusal(f"the latest sample lacks one of {', '.join(POLICY_INPUTS)}, which the "
                                     f"{self.controller.name} policy needs to start")
            await self._ask(self.controller.start, now, reading, command)
        if not self.engaged:
            await self._rig(self.rig.engage())
        self.engaged, self.manual, self._last_control, self._written = True, manual, None, command
        self.envelope.expect_proposals(now, not manual)
        who = "manual driving taken" if manual else "auto-driller engaged"
        self.advise("info", "MANUAL_DRIVING" if manual else "AUTODRILLER_ENGAGED",
                    f"{who} by {user} at {command}", 1.0)
        self._publish_controller("manual" if manual else "engaged")
        self.hub.publish_setpoints(self.well, now, command.wob_n, command.rotary_speed_rad_s, "rig")
        return Decision(True, command, (), Status.ACCEPTED)

    async def disengage(self, user: str) -> Decision:
        """The driller takes over at the rig: nothing more is written until engage."""
        if self.envelope is None or not self.engaged:
            return self._refusal("the auto-driller is not engaged")
        decision = self.envelope.driller_override()
        await self._halt((f"driller override by {user}",), "DRILLER_OVERRIDE", "info")
        return decision

    async def propose_setpoints(self, wob_n: float, omega_rad_s: float, user: str) -> Decision:
        """A driller's set point (W [N], Ω [rad/s]), through the same envelope and audit log
        (while the twin commands the rig: auto-driller engaged or manual driving)."""
        if not self.engaged:
            return self._refusal("the twin is not commanding the rig: take over (manual) or engage first")
        return await self._decide(Proposal(Command(wob_n, omega_rad_s), f"requested by {user}"), self.clock(),
                                  user, None)

    # --- figures ----------------------------------------------------------------------------
    @property
    def latencies_s(self) -> list[float]:
        """Wall time from the arrival of a frame to its set point written [s], per write."""
        return list(self._track.latencies)

    def summary(self) -> TwinSummary:
        t = self._track
        drilled = elapsed = 0.0
        if t.first is not None:
            drilled, elapsed = t.deepest_m - t.first[1], t.last[0] - t.first[0]
        lat = np.array(t.latencies)
        gaps = 0 if self.feed is None else len(self.feed.gaps)
        return TwinSummary(
            self.well, self.frames, dict(t.skipped | self.tracks.all_skipped() | self.feed_clock.held()),
            self.acknowledged, drilled, elapsed,
            drilled / elapsed if elapsed > 0 else None, t.stick_slip_s, self.proposals, self.accepted, self.refused,
            self.changes, list(t.alarms), dict(t.advisories), gaps, float(np.median(lat)) if lat.size else None,
            float(np.percentile(lat, 99)) if lat.size else None,
            None if self.estimate is None else self.estimate.epsilon_pa, self.engaged)

    @property
    def estimate(self) -> Estimate | None:
        """The rock estimator's latest estimate (None before the first)."""
        return self.tracks.estimate


@contextlib.asynccontextmanager
async def running(twin: Twin, feed: Wits0Client | None = None):
    """The twin started (and fed by `feed`, if given) for the body; stopped and flushed after."""
    await twin.start()
    task = None
    if feed is not None:
        task = asyncio.get_running_loop().create_task(twin.run(feed))
        task.add_done_callback(twin._ended)
    try:
        yield twin
    finally:
        if feed is not None:
            feed.stop()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await asyncio.wait_for(task, 5.0)
        await twin.stop()
