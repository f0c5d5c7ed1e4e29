"""The expert-system advisor (drilltwin.advisory) on a live feed: a sliding window of frames.

Every `every_s` the last `window_s` of frames become an advisory Window: a channel goes in
when at least `min_coverage` of the window's frames carry it, its missing samples filled by
linear interpolation in time (a dropped sample is not a zero); the others are left out, and
the facts that need them are unknown. The knowledge base's advisories for the window are
returned when they are new: not reported by the previous evaluation (an advisory that stays
true is said once, and again after it has cleared). An advisor that fails (an internal error)
goes to the log and is counted in `skipped`; the frames go on without its advice.
"""

from __future__ import annotations

import logging
import math
from collections import Counter, deque

import numpy as np

from ..advisory import Conclusion, Context, KnowledgeBase, Window, advise, derive_facts
from ..advisory.facts import DERIVED_TRACKS
from ..io.channels import CHANNELS
from ..physics._checks import require_between, require_positive
from ._hub_buffers import Ring

MIN_FRAMES = 9
"""The advisor's shortest window [frames] (advisory.facts.Window)."""

log = logging.getLogger(__name__)

NAMES = (*CHANNELS, *DERIVED_TRACKS)
_COLUMN = {name: j for j, name in enumerate(NAMES)}


class AdvisorStream:
    """See the module docstring. context: what the tracks do not carry (default Context());
    window_s, every_s [s]; min_coverage [-] in (0, 1]."""

    def __init__(self, kb: KnowledgeBase, context: Context | None = None, window_s: float = 1200.0,
                 every_s: float = 30.0, min_coverage: float = 0.9):
        require_positive("window_s", window_s)
        require_positive("every_s", every_s)
        require_between("min_coverage", min_coverage, 1e-9, 1.0)
        self.kb, self.context = kb, Context() if context is None else context
        self.window_s, self.every_s, self.min_coverage = window_s, every_s, min_coverage
        self._times: deque[float] = deque()                   # the window's frame times [s]
        self._rows = Ring(1024, len(NAMES))                   # their tracks (NaN: absent), in step
        self._last_run: float | None = None
        self._active: set[str] = set()
        self.skipped: Counter = Counter()
        self.runs = 0

    def add(self, t_s: float, values: dict[str, float]) -> list[Conclusion] | None:
        """One frame's canonical channels and derived tracks (SI); the new advisories when the
        advisor ran on it (None when it did not)."""
        row = np.full(len(NAMES), math.nan)
        for name, value in values.items():
            if name in _COLUMN:
                if not math.isfinite(value):
                    raise ValueError(f"track {name!r} = {value!r} at t = {t_s:g} s: must be finite")
                row[_COLUMN[name]] = value
        times = self._times
        times.append(t_s)
        while t_s - times[0] > self.window_s:
            times.popleft()
        self._rows.append_keeping(t_s, row, times[0])
        if len(times) < MIN_FRAMES or (self._last_run is not None and t_s - self._last_run < self.every_s):
            return None
        self._last_run = t_s
        try:
            window = self._window()
        except ValueError as exc:
            self.skipped[f"window refused: {exc}"] += 1
            return None
        self.runs += 1
        try:
            reported = advise(self.kb, derive_facts(window))
        except Exception:   # the advisor's own failure: the log's, never an advisory; drilling goes on
            log.exception("the advisor failed on the window ending at t = %.6g s", t_s)
            self.skipped["advisor failed (internal error, logged)"] += 1
            return None
        new = [a for a in reported if a.type not in self._active]
        self._active = {a.type for a in reported}
        return new

    def _window(self) -> Window:
        t, data = self._rows.since(self._times[0])
        present = ~np.isnan(data)
        tracks = {}
        for j in np.flatnonzero(present.any(axis=0) & (present.sum(axis=0) >= self.min_coverage * t.size)):
            have, column = present[:, j], data[:, j]
            tracks[NAMES[j]] = column if have.all() else np.interp(t, t[have], column[have])
        return Window(t, tracks, self.context)
