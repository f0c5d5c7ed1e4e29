"""The feed's clock: which frames the twin may take, and which it quarantines (issue 14, a
feed that cannot be poisoned by one frame stamped in 2098).

WITS0 time is the rig's clock, and a replayed file is legitimately in the past, so the one
absolute test is the future: a frame more than MAX_AHEAD_S (a day, io/wits0.py) ahead of the
twin's clock is no rig's data (a date or a year typed wrong). The relative test is the feed's
recent clock: the time of the last frame taken, plus the time since it arrived on the twin's
clock (a feed back after an outage has not jumped), plus a window, CLOCK_WINDOW_S or CADENCE
intervals of the feed's recent frame interval, whichever is longer (a sparse log has not jumped).

The rule, frame by frame in order of arrival:
- a time that is not finite, or more than MAX_AHEAD_S ahead of the twin's clock: quarantined
  (QUARANTINED_AHEAD), whatever follows;
- the first frame, or one after the feed's clock and within the window: taken; frames held
  (below) are then quarantined (QUARANTINED_JUMP): the feed went back to its clock, they were
  an outlier;
- at or before the last frame taken, by less than the window: skipped as a repeat
  (NOT_AFTER), no alarm;
- before the last frame taken by more than the window: quarantined (QUARANTINED_BEHIND). A jump
  back is never taken: its frames would be stored among, or over, those already stored. The
  rig clock must be put right; a restart resumes after the last stored index;
- after the window: held. Held frames that go on, each after the one before, for CONFIRM_FRAMES
  frames are the feed's new clock: all of them are taken (FEED_CLOCK_ACCEPTED), none is lost. A
  frame that breaks the run starts a new one, and the old one is quarantined.
An episode, from the first frame quarantined or held to the next frame taken, raises one
FEED_CLOCK_JUMP alarm. Frames still held are counted as HELD. A restart of the twin takes the
feed's clock as it then is: the operator's restart is the other way to accept a new clock. For
a recording sorted in time (watch_jumps=False) there is no jump to watch, only frames ahead of
the clock and repeats.
"""

from __future__ import annotations

import math
import statistics
import time
from collections import Counter, deque
from dataclasses import dataclass, field

from ..io.channels import Frame
from ..io.wits0 import MAX_AHEAD_S

CLOCK_WINDOW_S = 300.0
"""How far a frame may be ahead of the feed's recent clock, or behind it, before it is a jump [s]."""
CADENCE = 10
"""... or this many of the feed's recent frame intervals, if that is longer [-]."""
CONFIRM_FRAMES = 10
"""Frames in a row, each after the one before, that make a jumped clock the feed's new clock [-]."""
QUARANTINED_AHEAD = "quarantined: ahead of the twin's clock"
QUARANTINED_JUMP = "quarantined: feed clock jump not confirmed"
QUARANTINED_BEHIND = "quarantined: feed clock jumped back"
NOT_AFTER = "not after the previous frame"
HELD = "held: feed clock jump not yet confirmed"


def when(t: float) -> str:
    """A UNIX time [s] as 'YYYY-MM-DD HH:MM:SS UTC' (the number itself if it is no date)."""
    try:
        return time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(t))
    except (OverflowError, OSError, ValueError):
        return f"{t!r} s"


def span(seconds: float) -> str:
    """A duration [s] in s, min, h, days or years."""
    for unit, size in (("years", 365.25 * 86400.0), ("days", 86400.0), ("h", 3600.0), ("min", 60.0)):
        if seconds >= 2 * size:
            return f"{seconds / size:.3g} {unit}"
    return f"{seconds:.3g} s"


@dataclass
class Verdict:
    """What to do with one frame: the frames to take now, in order (this one, or a confirmed
    run of held ones), frames quarantined or skipped (by reason), and the advisories to raise
    (severity, code, message)."""

    take: list[Frame] = field(default_factory=list)
    skipped: Counter = field(default_factory=Counter)
    notices: list[tuple[str, str, str]] = field(default_factory=list)


class FeedClock:
    """The feed's recent clock and the frames held after a jump (see the module docstring)."""

    def __init__(self, watch_jumps: bool = True) -> None:
        self.watch_jumps = watch_jumps
        self.last: float | None = None           # time of the last frame taken [s]
        self._arrived = 0.0                      # the twin's clock when it came [s]
        self._intervals: deque[float] = deque(maxlen=16)
        self._held: list[Frame] = []
        self._episode = False                    # an alarm was raised since the last frame taken

    def window_s(self) -> float:
        """The window of a jump now [s]."""
        if not self._intervals:
            return CLOCK_WINDOW_S
        return max(CLOCK_WINDOW_S, CADENCE * statistics.median(self._intervals))

    def check(self, frame: Frame, now: float) -> Verdict:
        """The verdict on `frame`, arrived at `now` on the twin's clock [s]."""
        out, t = Verdict(), frame.time_s
        if not (math.isfinite(t) and t <= now + MAX_AHEAD_S):
            out.skipped[QUARANTINED_AHEAD] += 1
            self._alarm(out, f"frame time {t!r} is not a time: quarantined, not stored" if not math.isfinite(t) else
                        f"frame stamped {when(t)} is {span(t - now)} ahead of the twin's clock ({when(now)}): "
                        f"quarantined, not stored (no rig's data is more than {span(MAX_AHEAD_S)} ahead; "
                        "check the rig clock)")
            return out
        if self.last is None:
            self._take(out, [frame], now)
            return out
        window, expected = self.window_s(), self.last + max(0.0, now - self._arrived)
        if self.last < t and (t <= expected + window or not self.watch_jumps):
            self._drop_held(out)
            self._take(out, [frame], now)
        elif t <= self.last:
            if self.last - t <= window or not self.watch_jumps:
                out.skipped[NOT_AFTER] += 1
            else:
                out.skipped[QUARANTINED_BEHIND] += 1
                self._alarm(out, f"feed clock jumped {span(self.last - t)} back, to {when(t)} (last frame taken "
                                 f"{when(self.last)}): such frames are quarantined, never stored over the stored "
                                 "ones; put the rig clock right")
        else:
            if self._held and t <= self._held[-1].time_s:
                self._drop_held(out)
            self._held.append(frame)
            if len(self._held) == 1:
                self._alarm(out, f"feed clock jumped {span(t - expected)} ahead of its recent clock "
                                 f"({when(expected)}), to {when(t)}: its frames are held, and taken only if "
                                 f"{CONFIRM_FRAMES} in a row go on from there")
            elif len(self._held) >= CONFIRM_FRAMES:
                held, self._held = self._held, []
                out.notices.append(("info", "FEED_CLOCK_ACCEPTED",
                                    f"feed clock taken at {when(held[0].time_s)}: {len(held)} frames in a row went "
                                    f"on from there; they are stored"))
                self._take(out, held, now)
        return out

    def held(self) -> dict[str, int]:
        """{HELD: frames held now}, or {} if none are."""
        return {HELD: len(self._held)} if self._held else {}

    def _take(self, out: Verdict, frames: list[Frame], now: float) -> None:
        for f in frames:
            if self.last is not None:
                self._intervals.append(f.time_s - self.last)
            self.last = f.time_s
        self._arrived, self._episode = now, False
        out.take.extend(frames)

    def _drop_held(self, out: Verdict) -> None:
        if self._held:
            out.skipped[QUARANTINED_JUMP] += len(self._held)
            self._held = []

    def _alarm(self, out: Verdict, message: str) -> None:
        if not self._episode:
            self._episode = True
            out.notices.append(("alarm", "FEED_CLOCK_JUMP", message))
