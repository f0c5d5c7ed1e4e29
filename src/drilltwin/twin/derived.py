"""Derived drilling tracks from the surface channels of one frame, and a stick-slip indicator
from the surface torque. SI in, SI out; nothing here does I/O.

Per frame, from canonical channels (drilltwin.io.channels), with A = πD²/4 the bit area (D the
frame's bit_diameter, else DerivedSettings.bit_diameter_m):

- MSE = W/A + Ω·T/(A·ROP) [Pa] (Teale 1965; thesis Eq. 1 in SI) with the surface WOB, surface
  torque and surface rotary speed: the string's friction torque is included, so this is an
  upper bound of the MSE at the bit;
- HMSE = W/A + (Ω·T + η·ΔP_b·Q)/(A·ROP) [Pa] (thesis Eq. 2), ΔP_b = ρQ²/(2C_d²A_n²) the
  bit-nozzle pressure drop (Bourgoyne et al. 1986, §4.6) from the flow in Q, the mud density
  in ρ and the nozzles' total flow area A_n; only when A_n is known and ΔP_b is at most the
  standpipe pressure (a larger one means the inputs disagree);
- MSI = MSE/ROP [Pa·s/m] (thesis, before Eq. 3-6);
- depth of cut per revolution d = 2π·ROP/Ω [m].

A track whose inputs are absent, or not in its domain (ROP <= 0 off bottom, Ω <= 0, a negative
WOB reading), is absent from the result and the reason is counted in `DerivedTracks.skipped`;
it is never a zero or a NaN.

StickSlipMonitor: the string's first torsional mode as a pendulum of stiffness K_t and
inertia I. Surface torque T = K_t·(θs − Φ) gives dT/dt = K_t·(Ω − ω), so a harmonic bit-speed
swing ω = Ω + A_ω·sin(ω_n t) at ω_n = √(K_t/I) shows at surface as a torque swing of half
range A_T = K_t·A_ω/ω_n. The monitor estimates A_ω = ω_n·A_T/K_t from the torque range over
the last few torsional periods, and the severity A_ω/Ω (the stick-slip index (ω_max − ω_min)/2Ω
of a harmonic swing; 1 when the bit's speed reaches zero). Sampled torque (e.g. 1 Hz against a
~4-s period) underestimates the range, so the estimate is a lower bound of the swing, and at
1 Hz a full stick-slip cycle often reads below 1: the monitor flags stick-slip from
`threshold` (default 0.5, a strong torsional oscillation, at or near stick-slip; a convention
of this module, not a published limit).
"""

from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import dataclass, field

from ..io.channels import DERIVED, Channel, Frame, produced_by
from ..physics.hydraulics import bit_pressure_drop
from ..physics.specific_energy import hmse, mse, msi_from_mse

PRODUCER = DERIVED

TRACKS: dict[str, Channel] = produced_by(PRODUCER)
"""This module's tracks, as the registry (drilltwin.io.channels.TRACKS) declares them."""


def _positive_or_none(name: str, value: float | None) -> float | None:
    if value is not None and not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r}: valid range > 0 (or None: unknown)")
    return value


@dataclass(frozen=True)
class DerivedSettings:
    """bit_diameter_m: used when a frame has no bit_diameter [m]; nozzle_area_m2: total flow
    area of the bit nozzles [m²] (None: HMSE is not derived); mud_density_kg_m3: used when a
    frame has no mud_density_in [kg/m³]; eta: fraction of the bit's hydraulic power acting on
    the rock [-] (1: thesis Eq. 2 as printed)."""

    bit_diameter_m: float | None = None
    nozzle_area_m2: float | None = None
    mud_density_kg_m3: float | None = None
    eta: float = 1.0

    def __post_init__(self) -> None:
        for name in ("bit_diameter_m", "nozzle_area_m2", "mud_density_kg_m3"):
            _positive_or_none(name, getattr(self, name))
        if not (math.isfinite(self.eta) and 0.0 <= self.eta <= 1.0):
            raise ValueError(f"eta = {self.eta!r}: valid range 0 <= eta <= 1")


@dataclass
class DerivedTracks:
    """Derives the tracks of frames (see the module docstring); `skipped` counts, per
    'track: reason', the frames where a track could not be derived."""

    settings: DerivedSettings = DerivedSettings()
    skipped: Counter = field(default_factory=Counter)

    def __call__(self, frame: Frame) -> dict[str, float]:
        """The derived tracks of one frame [SI]; absent ones are left out."""
        v, out = frame.values, {}
        diameter = v.get("bit_diameter", self.settings.bit_diameter_m)
        rop, speed, wob, torque = (v.get(k) for k in ("rop", "rotary_speed", "wob", "surface_torque"))
        if rop is not None and speed is not None:
            if rop > 0 and speed > 0:
                out["depth_of_cut"] = 2 * math.pi * rop / speed
            else:
                self.skipped["depth_of_cut: ROP or rotary speed <= 0"] += 1
        missing = [k for k, x in (("bit diameter", diameter), ("rop", rop), ("rotary_speed", speed),
                                  ("wob", wob), ("surface_torque", torque)) if x is None]
        if missing:
            self.skipped[f"mse: no {', '.join(missing)}"] += 1
            return out
        if not (rop > 0 and speed >= 0 and wob >= 0 and torque >= 0):
            self.skipped["mse: off bottom or not drilling (ROP <= 0, or negative WOB, torque or speed)"] += 1
            return out
        area = math.pi * diameter ** 2 / 4
        out["mse"] = float(mse(wob, torque, speed, rop, area))
        out["msi"] = float(msi_from_mse(out["mse"], rop))
        drop = self._bit_pressure_drop(v)
        if drop is not None:
            out["hmse"] = float(hmse(wob, torque, speed, rop, area, drop, v["flow_in"], self.settings.eta))
        return out

    def _bit_pressure_drop(self, v: dict[str, float]) -> float | None:
        """ΔP_b [Pa] from the flow in, the mud density and the nozzle area; None if unknown or
        above the standpipe pressure."""
        s = self.settings
        density = v.get("mud_density_in", s.mud_density_kg_m3)
        missing = [k for k, x in (("nozzle area", s.nozzle_area_m2), ("flow_in", v.get("flow_in")),
                                  ("mud density", density), ("standpipe_pressure", v.get("standpipe_pressure")))
                   if x is None]
        if missing:
            self.skipped[f"hmse: no {', '.join(missing)}"] += 1
            return None
        drop = bit_pressure_drop(density, v["flow_in"], s.nozzle_area_m2)
        if drop > v["standpipe_pressure"]:
            self.skipped["hmse: bit pressure drop above the standpipe pressure"] += 1
            return None
        return drop


class StickSlipMonitor:
    """Stick-slip from surface torque (see the module docstring).

    k_torsion_nm_rad K_t [N·m/rad] and inertia_kg_m2 I [kg·m²] of the lumped string; window of
    `periods` torsional periods 2π/ω_n [s]; threshold: severity A_ω/Ω that flags stick-slip
    [-]. `add` returns the swing estimate A_ω [rad/s] once the window spans at least one
    period, else None; `stuck` says whether A_ω >= threshold·Ω."""

    def __init__(self, k_torsion_nm_rad: float, inertia_kg_m2: float, periods: float = 3.0,
                 threshold: float = 0.5):
        for name, value in (("k_torsion_nm_rad", k_torsion_nm_rad), ("inertia_kg_m2", inertia_kg_m2),
                            ("periods", periods), ("threshold", threshold)):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} = {value!r}: valid range > 0")
        self.k_t, self.threshold = k_torsion_nm_rad, threshold
        self.omega_n = math.sqrt(k_torsion_nm_rad / inertia_kg_m2)
        self.period_s = 2 * math.pi / self.omega_n
        self.window_s = periods * self.period_s
        self._samples: deque[tuple[float, float]] = deque()
        self.stuck = False

    def add(self, t_s: float, torque_nm: float, omega_rad_s: float) -> float | None:
        """One sample: time [s], surface torque [N·m], surface rotary speed [rad/s]."""
        for name, value in (("t_s", t_s), ("torque_nm", torque_nm), ("omega_rad_s", omega_rad_s)):
            if not math.isfinite(value):
                raise ValueError(f"{name} = {value!r}: must be a finite number")
        samples = self._samples
        samples.append((t_s, torque_nm))
        while t_s - samples[0][0] > self.window_s:
            samples.popleft()
        if t_s - samples[0][0] < self.period_s:
            self.stuck = False
            return None
        torques = [tq for _, tq in samples]
        swing = self.omega_n * (max(torques) - min(torques)) / (2 * self.k_t)
        self.stuck = omega_rad_s > 0 and swing >= self.threshold * omega_rad_s
        return swing
