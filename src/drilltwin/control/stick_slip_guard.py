"""Stick-slip supervisor for the NMPC: the driller's cure (take WOB off when the string winds
up and slips, or the torque runs into its limit; put it back slowly once the bit turns
smoothly, Dwars SPE/IADC-173037; the thesis's stick-slip map: stick-slip grows with WOB), on
what the surface sensors show, not on the model's belief.

Why: the NMPC plans from an observer whose bit speed is inferred through the lumped model.
With the plant's torsional chain and top drive (model mismatch) the estimate is out of phase
or wrong while the bit sticks (it reads 20-40 rad/s on a bit at rest), so the plan takes a
measured torque above its limit for a transient that unwinds and ramps WOB to the rig's
maximum, where the bit stalls. The surface torque is measured directly and shows it.

Detection, each fresh sample, over a window of one torsional period P = 2π√(I/K_t) of the
controller's lumped string (`LumpedString`): an event is
- a torsional oscillation: the RMS of the surface torque after a straight-line fit (a WOB or
  speed ramp is a line, an oscillation is not), less the sensor noise in quadrature, above
  `severity`·Z·Ω0/√2, Z = √(K_t·I) the string's torsional impedance [N·m·s]: a free torsional
  oscillation whose bit-speed amplitude is `severity` × the rotary speed Ω0 has that torque
  RMS (the bit stops at severity 1);
- the torque limit: the window's mean torque above the rig's torque limit (the top drive's
  motor limit and the envelope's; the NMPC plans a margin below it, so a smooth plan riding
  its own torque bound is no event): the string is wound beyond what the drive holds, the
  bit near a stall (the auto-driller's torque limiter);
- an observer reset (its estimate diverged, as it does when the bit sticks).
On an event (at most one per period, the time a cut needs to act), the WOB ceiling goes to
(1 − cut) × the applied WOB, never below the rig's minimum. With no event for `smooth_periods`
periods it rises again by cut × the rig's maximum WOB per `relax_periods` periods, and the
guard is inactive once it is back at the rig's maximum.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, fields

import numpy as np

from ..physics.drillstring import LumpedString
from .nmpc import Limits


@dataclass(frozen=True)
class GuardSettings:
    """severity: bit-speed amplitude / rotary speed [-] taken as stick-slip, 0.5 (halfway to
    the bit stopping: a driller acts before it sticks); cut: WOB taken off per event [-],
    0.15 (the 10-20 % a driller takes off against stick-slip); smooth_periods: event-free
    torsional periods before the ceiling relaxes [-], 3 (a stick-slip cycle lasts about one
    period, so three calm ones are not a pause between slips); relax_periods: periods over
    which the ceiling regains one cut of the rig's maximum WOB [-], 10 (slow against the
    cycle: a recurrence is caught a cut below the WOB that stuck)."""

    severity: float = 0.5
    cut: float = 0.15
    smooth_periods: float = 3.0
    relax_periods: float = 10.0

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"GuardSettings.{f.name} = {value!r}: must be a finite number > 0")
        if not self.cut < 1:
            raise ValueError(f"GuardSettings.cut = {self.cut!r}: valid range is 0 < cut < 1")


class StickSlipGuard:
    """The WOB ceiling [N] (`ceiling_n`, None when inactive) from the surface torque [N·m], the
    rotary speed command [rad/s], the applied WOB [N] and the observer's reset count.

    string: the controller's lumped string (I [kg·m²], K_t [N·m/rad]); limits: the NMPC's
    (its WOB range [N]); torque_limit_nm: the rig's surface torque limit [N·m];
    torque_noise_nm: the torque sensor's standard deviation [N·m]."""

    def __init__(self, string: LumpedString, limits: Limits, torque_limit_nm: float, torque_noise_nm: float,
                 settings: GuardSettings = GuardSettings()):
        if not (math.isfinite(torque_limit_nm) and torque_limit_nm > 0):
            raise ValueError(f"torque_limit_nm = {torque_limit_nm!r}: must be a finite number > 0 N·m")
        if not (math.isfinite(torque_noise_nm) and torque_noise_nm >= 0):
            raise ValueError(f"torque_noise_nm = {torque_noise_nm!r}: must be a finite number >= 0 N·m")
        self.limits, self.settings, self.noise_nm = limits, settings, float(torque_noise_nm)
        self.torque_limit_nm = float(torque_limit_nm)
        self.period_s = 2 * math.pi * math.sqrt(string.inertia_kg_m2 / string.k_torsion_nm_rad)
        self.impedance_nms = math.sqrt(string.k_torsion_nm_rad * string.inertia_kg_m2)
        self._window: deque[tuple[float, float]] = deque()
        self._ceiling = limits.wob_max_n
        self._last_event_s = -math.inf
        self._last_t_s, self._first_t_s = -math.inf, math.nan
        self._resets = 0
        self.events: dict[str, int] = {"oscillation": 0, "torque": 0, "observer": 0}

    @property
    def last_t_s(self) -> float:
        """The time of the last sample taken [s] (−inf before the first)."""
        return self._last_t_s

    @property
    def ceiling_n(self) -> float | None:
        """The WOB ceiling [N] below the rig's maximum, or None (inactive)."""
        return self._ceiling if self._ceiling < self.limits.wob_max_n else None

    def update(self, t_s: float, torque_nm: float, speed_rad_s: float, wob_n: float, observer_resets: int) -> None:
        """One fresh sample at t_s [s]: surface torque [N·m], rotary-speed command [rad/s],
        applied WOB [N], the observer's resets so far."""
        values = {"t_s": t_s, "torque_nm": torque_nm, "speed_rad_s": speed_rad_s, "wob_n": wob_n}
        for name, value in values.items():
            if not math.isfinite(value):
                raise ValueError(f"{name} = {value!r}: must be finite")
        if t_s <= self._last_t_s:
            raise ValueError(f"t_s = {t_s!r}: must be later than the last sample's {self._last_t_s!r} s")
        if math.isfinite(self._last_t_s) and self._last_event_s + self.settings.smooth_periods * self.period_s < t_s:
            s = self.settings
            rate = s.cut * self.limits.wob_max_n / (s.relax_periods * self.period_s)
            self._ceiling = min(self.limits.wob_max_n, self._ceiling + rate * (t_s - self._last_t_s))
        self._last_t_s = t_s
        if not math.isfinite(self._first_t_s):
            self._first_t_s = t_s
        self._window.append((t_s, torque_nm))
        while self._window[0][0] < t_s - self.period_s:
            self._window.popleft()
        kind = self._event(t_s, speed_rad_s, observer_resets)
        self._resets = observer_resets
        if kind is not None and t_s >= self._last_event_s + self.period_s:
            self.events[kind] += 1
            self._last_event_s = t_s
            self._ceiling = min(self._ceiling, max(self.limits.wob_min_n, (1 - self.settings.cut) * wob_n))

    def _event(self, t_s: float, speed_rad_s: float, observer_resets: int) -> str | None:
        if observer_resets > self._resets:
            return "observer"
        if t_s - self._first_t_s < self.period_s or len(self._window) < 3:
            return None  # less than one period seen
        t, torque = np.array(self._window).T
        line = np.polyval(np.polyfit(t - t[-1], torque, 1), t - t[-1])
        swing = math.sqrt(max(float(np.mean((torque - line) ** 2)) - self.noise_nm ** 2, 0.0))
        if swing > self.settings.severity * self.impedance_nms * abs(speed_rad_s) / math.sqrt(2):
            return "oscillation"
        if float(torque.mean()) > self.torque_limit_nm:
            return "torque"
        return None

    def report(self) -> dict:
        return {"guard_events": dict(self.events), "guard_ceiling_n": self.ceiling_n}
