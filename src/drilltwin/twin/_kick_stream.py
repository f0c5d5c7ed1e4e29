"""Kick detection on a live feed: `estimate.kick.detect_kicks` re-run over a sliding history.

The detector is a set of CUSUMs with baselines and flowline fingerprints learnt from the
record (see its module). On a feed, the samples that carry every required channel (flow in,
flow out, pit volume, ROP) are kept for the last `history_s`; every `every_s` the history is
put on a uniform grid at its median sample interval (linear interpolation between samples:
the detector needs a uniform record, a feed has jitter) and the detector is run over it.
A standpipe-pressure or return-density channel is used when every kept sample has it.

A gap longer than `gap_factor` median intervals, or a sample without a required channel,
starts the history again (the CUSUMs and baselines would otherwise bridge a hole in the
record): the detector re-calibrates before it can alarm. An alarm is new when it comes more
than half the detector's hold time after the last one reported (re-running the same history
finds the same alarms again).
"""

from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import dataclass

import numpy as np

from ..estimate.kick import KickDetectorSettings, detect_kicks
from ..physics._checks import require_positive
from ._hub_buffers import Ring

REQUIRED = ("flow_in", "flow_out", "pit_volume", "rop")
OPTIONAL = ("standpipe_pressure", "mud_density_out")
COLUMNS = REQUIRED + OPTIONAL
MIN_SAMPLES = 100
"""The detector's shortest record [samples]."""


@dataclass(frozen=True)
class KickAlarm:
    """A kick alarm at time_s [s] (the feed's clock), the indicators at or above their level
    then, and the vote score (an alarm at 2 or more) [-]."""

    time_s: float
    indicators: tuple[str, ...]
    score: float


@dataclass(frozen=True)
class KickUpdate:
    """One evaluation: the vote score at the latest sample [-] and the alarms raised since the
    last evaluation."""

    score: float
    alarms: tuple[KickAlarm, ...]


class KickStream:
    """See the module docstring. history_s, every_s: history kept and time between two runs
    of the detector [s]; gap_factor: a gap of more median intervals restarts the history."""

    def __init__(self, settings: KickDetectorSettings, history_s: float = 4 * 3600.0, every_s: float = 10.0,
                 gap_factor: float = 3.0):
        for name, value in (("history_s", history_s), ("every_s", every_s), ("gap_factor", gap_factor)):
            require_positive(name, value)
        self.settings, self.history_s, self.every_s, self.gap_factor = settings, history_s, every_s, gap_factor
        self._times: deque[float] = deque()                   # the kept samples' times [s]
        self._rows = Ring(4096, len(COLUMNS))                 # their values (NaN: absent), in step
        self._last_run: float | None = None
        self._last_alarm = -math.inf
        self.restarts: Counter = Counter()
        self.runs = 0

    def add(self, t_s: float, values: dict[str, float]) -> KickUpdate | None:
        """One sample (canonical channels, SI); an update when the detector ran on it."""
        missing = [k for k in REQUIRED if k not in values]
        if missing:
            self._restart(f"no {', '.join(missing)}")
            return None
        times = self._times
        if len(times) >= 2:
            dt = (times[-1] - times[0]) / (len(times) - 1)
            if t_s - times[-1] > self.gap_factor * dt:
                self._restart("gap in the feed")
        times.append(t_s)
        while t_s - times[0] > self.history_s:
            times.popleft()
        self._rows.append_keeping(t_s, np.array([values.get(k, math.nan) for k in COLUMNS]), times[0])
        if len(times) < MIN_SAMPLES or (self._last_run is not None and t_s - self._last_run < self.every_s):
            return None
        self._last_run = t_s
        return self._run()

    def _restart(self, reason: str) -> None:
        if self._times:
            self.restarts[reason] += 1
        self._times.clear()             # the ring's older rows fall before the next history's start
        self._last_run = None

    def _run(self) -> KickUpdate:
        t, data = self._rows.since(self._times[0])
        dt = float(np.median(np.diff(t)))
        grid = t[0] + dt * np.arange(int((t[-1] - t[0]) / dt + 1e-9) + 1)
        channels = {}
        for j, name in enumerate(COLUMNS):
            column = data[:, j]
            if np.all(np.isfinite(column)):
                channels[name] = np.interp(grid, t, column)
        detection = detect_kicks(grid, channels, self.settings)
        self.runs += 1
        alarms = []
        for at in detection.alarm_s:
            if at > self._last_alarm + 0.5 * self.settings.hold_s:
                i = int(np.searchsorted(grid, at))
                alarms.append(KickAlarm(float(at), detection.indicators_at(at), float(detection.score[i])))
                self._last_alarm = float(at)
        return KickUpdate(float(detection.score[-1]), tuple(alarms))
