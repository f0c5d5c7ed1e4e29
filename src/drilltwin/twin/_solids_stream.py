"""Solids-control efficiency on a live feed (thesis ch. 2, drilling fluids: the volumetric
method, Eq. 3): E = ∫ solids discarded / ∫ solids excavated over consecutive windows of
`window_s`, from the shaker-discharge sensor and the ROP (physics.solids), and a lower
one-sided CUSUM (Page 1954, physics.solids.cusum_drop) of the estimates against the
efficiency of the first `reference_windows` windows (the equipment as it was working):
S = max(0, S + E_ref − E − slack), an alarm when S exceeds `threshold`. The defaults (one-hour
windows, slack 0.075, threshold 0.3) flag a fall from 0.8 to 0.5 within three windows with no
false alarm in a day at 10 % sensor noise (tests/physics/test_solids.py).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..physics._checks import require_nonnegative, require_positive
from ..physics.solids import drilled_solids_rate_m3_s


@dataclass(frozen=True)
class SolidsWindow:
    """A completed window: its end [s], the efficiency E [-], the CUSUM S [-], the reference
    E_ref [-] (None while it is being learnt) and whether S crossed the threshold at it."""

    end_s: float
    efficiency: float
    statistic: float
    reference: float | None
    alarm: bool


class SolidsStream:
    """See the module docstring. window_s [s]; reference_windows [-]; slack, threshold [-]."""

    def __init__(self, window_s: float = 3600.0, reference_windows: int = 3, slack: float = 0.075,
                 threshold: float = 0.3):
        for name, value in (("window_s", window_s), ("slack", slack), ("threshold", threshold)):
            require_positive(name, value)
        if not (isinstance(reference_windows, int) and reference_windows >= 1):
            raise ValueError(f"reference_windows = {reference_windows!r}: valid range integer >= 1")
        self.window_s, self.reference_windows = window_s, reference_windows
        self.slack, self.threshold = slack, threshold
        self._start: float | None = None
        self._last: tuple[float, float, float] | None = None      # time, excavated rate, discharge rate
        self._dug = self._discarded = 0.0
        self._learnt: list[float] = []
        self.reference: float | None = None
        self.statistic = 0.0
        self.latest: SolidsWindow | None = None

    def add(self, t_s: float, rop_m_s: float, bit_diameter_m: float, discharge_m3_s: float) -> SolidsWindow | None:
        """One sample: time [s], ROP [m/s], bit diameter [m], shaker-discharge solids [m³/s];
        the window it completes, if any (trapezoid integrals between samples)."""
        require_nonnegative("shaker_discharge_solids", discharge_m3_s)
        dug = float(drilled_solids_rate_m3_s(max(rop_m_s, 0.0), bit_diameter_m))
        last, self._last = self._last, (t_s, dug, discharge_m3_s)
        if last is None:
            self._start = t_s
            return None
        dt = t_s - last[0]
        self._dug += 0.5 * (dug + last[1]) * dt
        self._discarded += 0.5 * (discharge_m3_s + last[2]) * dt
        if t_s - self._start < self.window_s:
            return None
        window = self._close(t_s) if self._dug > 0 else None
        self._start, self._dug, self._discarded = t_s, 0.0, 0.0
        return window

    def _close(self, t_s: float) -> SolidsWindow:
        efficiency = self._discarded / self._dug
        alarm = False
        if self.reference is None:
            self._learnt.append(efficiency)
            if len(self._learnt) == self.reference_windows:
                self.reference = sum(self._learnt) / len(self._learnt)
        else:
            was = self.statistic > self.threshold
            self.statistic = max(0.0, self.statistic + self.reference - efficiency - self.slack)
            alarm = self.statistic > self.threshold and not was
        self.latest = SolidsWindow(t_s, efficiency, self.statistic, self.reference, alarm)
        return self.latest
