"""The well-operations modules on the real-time twin: per frame, the tracks and advisories of
pore pressure, equivalent circulating density, kick detection, solids control, surge and swab
while tripping, heave, and the expert-system advisor. SI in, SI out; nothing here does I/O.

Tracks (WELL_OPS_TRACKS), each present only when its inputs are (the reason otherwise is
counted in `skipped`):
- dc_exponent: Jorden & Shirley's d-exponent with Rehm & McClendon's correction for the mud
  density in (physics.pore_pressure), on bottom;
- pore_density, fracture_density: Eaton's pore and fracture pressure from dc, as equivalent
  densities of the deepest completed depth bin (twin._pore_stream). The dc method is a shale
  method (Bourgoyne et al. 1986, ch. 6): only frames whose gamma ray reads shale
  (≥ `shale_gamma_api`) go into it; a feed without gamma ray gives none unless
  `assume_shale` (a softer sandstone would read as overpressure);
- bottom_hole_pressure, ecd: the managed-pressure-drilling balance at the bit (physics.mpd),
  p = ρ_in·g·z + ΔP_ann + p_choke, and the equivalent density p/(g·z): ΔP_ann the annular
  friction of the flow in around the string (the mud's Bingham or power-law rheology),
  p_choke the surface back-pressure (choke_pressure; 0, open returns, when the feed has none),
  z the true vertical depth (tvd if the feed has it, else the bit depth: a vertical well);
- kick_score: the kick detector's vote (an alarm at 2) at its latest evaluation (twin._kick_stream);
- drilled_solids_rate, dilution_rate, sce_efficiency: drilled solids made by the bit, the
  solids-control efficiency E measured from the shaker-discharge sensor (hourly windows,
  twin._solids_stream; thesis Eq. 3) and the clean-fluid rate that holds drilled solids at
  the target fraction with that E (the settings' E until one is measured; physics.solids);
- trip_density: while the pipe moves off bottom, the surge (running in: the highest) or swab
  (pulling out: the lowest) equivalent density over the whole open hole (physics.surge_swab,
  closed-end pipe), since the weakest point may be anywhere;
- heave_height: significant heave 4σ of the rig's heave over the last `heave_window_s`.

Advisories: KICK (alarm) when the kick detector alarms; SOLIDS_EFFICIENCY_DROP (warning) when
the efficiency's CUSUM alarms (a torn screen, a formation the equipment cannot handle);
DRILLED_SOLIDS_HIGH (warning) while the suction-pit sensor reads above the target;
UNDERBALANCED / ECD_NEAR_FRACTURE
(alarm) when the ECD comes within `trip_margin_kg_m3` of the latest pore (or fracture) density
estimate; a pore estimate above the ECD follows `physics.pore_pressure.balance_flag` on the flow
and pit data of the last `influx_window_s` (`influx_seen`): with an influx, or without the
channels to look for one ("cannot be checked", said in the advisory), it is UNDERBALANCED; with
flow and pit data that show none it is PORE_ESTIMATE_INCONSISTENT (warning: a well drilled
underbalanced flows, so the estimate, not the well, is wrong); SWAB_RISK / SURGE_RISK (alarm) when the trip density does so at any depth of the open
hole; each once until its condition clears; and the knowledge base's advisories (code
ADVISOR_<TYPE>) on a sliding window of the frames (twin._advisor_stream).
"""

from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import dataclass, field

import numpy as np

from ..advisory import Context, KnowledgeBase, knowledge_base
from ..config import Scenario
from ..estimate.kick import KickDetectorSettings
from ..io.channels import WELL_OPS, Channel, Frame, produced_by
from ..physics import power_law as pl
from ..physics._checks import require_between, require_nonnegative, require_positive
from ..physics.hydraulics import BinghamMud
from ..physics.mpd import annular_friction_pa
from ..physics.pore_pressure import G0, balance_flag, corrected_d_exponent, d_exponent, influx_seen
from ..physics.solids import (
    DEFAULT_TARGET,
    dilution_rate_m3_s,
    drilled_solids_rate_m3_s,
)
from ..physics.surge_swab import HoleSection, TripWell, surge_profile
from ._advisor_stream import AdvisorStream
from ._kick_stream import KickStream
from ._pore_stream import PoreStream
from ._solids_stream import SolidsStream

PRODUCER = WELL_OPS

WELL_OPS_TRACKS: dict[str, Channel] = produced_by(PRODUCER)
"""This module's tracks, as the registry (drilltwin.io.channels.TRACKS) declares them."""

ALARM_TYPES = frozenset({"kick", "losses"})
"""Knowledge-base advisory types raised as alarms (the others as warnings)."""

KICK_CERTAINTY = 0.9
"""Certainty factor given to a kick-detector alarm [-]: a judgement (the detector's false-alarm
rate on simulated drilling is in benchmarks/results/kick.json), not a measured probability."""

WINDOW_CERTAINTY = 0.8
"""Certainty factor of a pressure-window advisory (ECD, swab, surge) [-]: a judgement; the pore
and fracture estimates it compares with are from dc and carry its uncertainty."""


@dataclass(frozen=True)
class WellOpsSettings:
    """What the feed and the scenario do not say (SI).

    normal_density_kg_m3, overburden_density_kg_m3: normal pore-pressure and overburden
    gradients as equivalent densities (defaults: sea water; 1.0 psi/ft = 2309 kg/m³, the usual
    rule of thumb); poisson: for Eaton's fracture pressure; shale_gamma_api: the gamma ray
    from which a frame is taken as shale [gAPI] (a common cut-off; set it per area);
    assume_shale: take every frame as shale when the feed has no gamma ray; trend_length_m: the normally
    pressured interval at the top of the watched section; sce_efficiency, solids_target:
    solids-control efficiency E and the drilled-solids target fraction [-]; shoe_m: casing
    shoe depth (open hole below); trip_margin_kg_m3: the margin against pore and fracture
    (ECD, tripping); min_trip_speed_m_s: slower pipe is not tripping; heave_window_s;
    influx_window_s: the flow and pit history a pore estimate above the ECD is checked against;
    advisor_window_s, advisor_every_s, kick_every_s, kick_history_s: see the streams."""

    normal_density_kg_m3: float = 1030.0
    overburden_density_kg_m3: float = 2309.0
    poisson: float = 0.25
    shale_gamma_api: float = 75.0
    assume_shale: bool = False
    trend_length_m: float = 100.0
    sce_efficiency: float = 0.6
    solids_target: float = DEFAULT_TARGET
    shoe_m: float = 0.0
    trip_margin_kg_m3: float = 12.0
    min_trip_speed_m_s: float = 0.05
    heave_window_s: float = 600.0
    influx_window_s: float = 1800.0
    advisor_window_s: float = 1200.0
    advisor_every_s: float = 30.0
    kick_every_s: float = 10.0
    kick_history_s: float = 4 * 3600.0

    def __post_init__(self) -> None:
        for name in ("normal_density_kg_m3", "overburden_density_kg_m3", "shale_gamma_api", "trend_length_m",
                     "trip_margin_kg_m3", "min_trip_speed_m_s", "heave_window_s", "influx_window_s",
                     "advisor_window_s",
                     "advisor_every_s", "kick_every_s", "kick_history_s"):
            require_positive(name, getattr(self, name))
        for name, low, high in (("sce_efficiency", 0.0, 1.0), ("solids_target", 0.0, 1.0), ("poisson", 0.0, 0.5)):
            require_between(name, getattr(self, name), low, high)
        require_nonnegative("shoe_m", self.shoe_m)


@dataclass(frozen=True)
class Notice:
    """An advisory for the twin to publish: severity, code, message, certainty [-], why."""

    severity: str
    code: str
    message: str
    certainty: float
    why: tuple[str, ...] = ()


@dataclass
class WellOpsUpdate:
    """One frame's well-operations tracks [SI] (WELL_OPS_TRACKS) and the notices to publish."""

    tracks: dict[str, float] = field(default_factory=dict)
    notices: list[Notice] = field(default_factory=list)


@dataclass(frozen=True)
class _Pipe:
    length_m: float
    od_m: float
    id_m: float


class WellOps:
    """The well-operations tracks and advisories of one well (see the module docstring).

    scenario: the hole size, string and mud (None: only the advisor and, with a bit_diameter
    channel, the dc-exponent and solids tracks); kb: the knowledge base (default: packaged)."""

    def __init__(self, scenario: Scenario | None, settings: WellOpsSettings = WellOpsSettings(),
                 kb: KnowledgeBase | None = None):
        self.settings, s = settings, settings
        self.skipped: Counter = Counter()
        self.hole_m = self._sections = self._mud = self._trip_mud = None
        kick_settings = None
        if scenario is not None:
            mud = scenario.well.mud
            self.hole_m = scenario.well.hole_size
            self._sections = [_Pipe(x.length_m, x.od_m, x.id_m) for x in scenario.drill_string.sections_si()]
            if mud.plastic_viscosity is not None:
                self._mud = BinghamMud(mud.density, mud.plastic_viscosity, mud.yield_point)
                self._trip_mud = pl.PowerLawMud.from_bingham(mud.density, mud.plastic_viscosity, mud.yield_point)
            if mud.flow_index is not None:
                self._mud = self._trip_mud = pl.PowerLawMud(mud.density, mud.flow_index, mud.consistency_index)
            top = self._sections[-1]
            kick_settings = KickDetectorSettings(math.pi / 4 * (self.hole_m ** 2 - top.od_m ** 2 + top.id_m ** 2))
        self.kick = None if kick_settings is None else KickStream(kick_settings, s.kick_history_s, s.kick_every_s)
        self.pore = PoreStream(s.normal_density_kg_m3, s.overburden_density_kg_m3, s.poisson, s.trend_length_m)
        context = Context(bit_diameter_m=self.hole_m, normal_pore_density_kg_m3=s.normal_density_kg_m3,
                          solids_target=s.solids_target)
        self.advisor = AdvisorStream(knowledge_base() if kb is None else kb, context, s.advisor_window_s,
                                     s.advisor_every_s)
        self.solids = SolidsStream()
        self._heave: deque[tuple[float, float]] = deque()
        self._flows: deque[tuple[float, float, float, float]] = deque()   # time, flow in, flow out, pit volume
        self._kick_score: float | None = None
        self._last_bit: tuple[float, float, float] | None = None   # time, bit depth, pipe velocity
        self._active: set[str] = set()           # window advisories raised and not cleared

    def update(self, frame: Frame, derived: dict[str, float]) -> WellOpsUpdate:
        """The tracks and notices of one frame (derived: the twin's other tracks of it)."""
        v, out = frame.values, WellOpsUpdate()
        diameter = v.get("bit_diameter", self.hole_m)
        on_bottom = self._on_bottom(v)
        self._dc_and_pore(v, diameter, on_bottom, out)
        self._remember_flows(frame)
        self._ecd(v, out)
        self._kick(frame, out)
        self._solids(frame.time_s, v, diameter, out)
        self._trip(frame, on_bottom, out)
        self._heave_height(frame, out)
        new = self.advisor.add(frame.time_s, v | derived | out.tracks)
        for a in new or ():
            out.notices.append(Notice("alarm" if a.type in ALARM_TYPES else "warning", f"ADVISOR_{a.type.upper()}",
                                      f"{a.title}: {a.action}", float(a.certainty),
                                      tuple(a.explain().splitlines()[1:])))
        return out

    @staticmethod
    def _on_bottom(v: dict[str, float]) -> bool | None:
        if "hole_depth" not in v or "bit_depth" not in v:
            return None
        return v["hole_depth"] - v["bit_depth"] < 0.5 and v.get("rop", 0.0) > 0

    def _dc_and_pore(self, v: dict[str, float], diameter: float | None, on_bottom: bool | None,
                     out: WellOpsUpdate) -> None:
        needed = [k for k in ("rop", "rotary_speed", "wob", "mud_density_in", "hole_depth") if k not in v]
        if diameter is None:
            needed.append("bit diameter")
        if needed:
            self.skipped[f"dc_exponent: no {', '.join(needed)}"] += 1
            return
        if on_bottom is False or not (v["rop"] > 0 and v["rotary_speed"] > 0 and v["wob"] > 0):
            self.skipped["dc_exponent: off bottom or not drilling"] += 1
            return
        dc = float(corrected_d_exponent(d_exponent(v["rop"], v["rotary_speed"], v["wob"], diameter),
                                        self.settings.normal_density_kg_m3, v["mud_density_in"]))
        if not (math.isfinite(dc) and dc > 0):
            self.skipped["dc_exponent: outside its domain (ROP/60N or 12W/10⁶D not below 1)"] += 1
            return
        out.tracks["dc_exponent"] = dc
        if "gamma_ray" in v:
            if v["gamma_ray"] < self.settings.shale_gamma_api:
                self.skipped["pore pressure: not shale (gamma ray below shale_gamma_api)"] += 1
                return
        elif not self.settings.assume_shale:
            self.skipped["pore pressure: no gamma ray to pick shale (dc is a shale method; see assume_shale)"] += 1
            return
        self.pore.add(v["hole_depth"], dc)
        if self.pore.latest is not None:
            out.tracks["pore_density"], out.tracks["fracture_density"] = self.pore.latest

    def _depth(self, v: dict[str, float]) -> float | None:
        return v.get("tvd", v.get("bit_depth"))

    def _string_to(self, depth_m: float) -> list[_Pipe]:
        """The string from the bit up to the surface with the bit at depth_m [m]: cut at the
        surface, or its top section lengthened to reach it (the scenario's sections may model
        only the string that is in the hole at the start)."""
        pipes, left = [], depth_m
        for p in self._sections:
            pipes.append(_Pipe(min(p.length_m, left), p.od_m, p.id_m))
            left -= pipes[-1].length_m
            if left <= 0:
                return pipes
        pipes[-1] = _Pipe(pipes[-1].length_m + left, pipes[-1].od_m, pipes[-1].id_m)
        return pipes

    def _ecd(self, v: dict[str, float], out: WellOpsUpdate) -> None:
        depth = self._depth(v)
        if self._mud is None or depth is None or "flow_in" not in v or "mud_density_in" not in v:
            self.skipped["ecd: no scenario mud, depth, flow_in or mud_density_in"] += 1
            return
        if not depth > 0 or v["flow_in"] < 0:
            self.skipped["ecd: bit at the surface or negative flow"] += 1
            return
        friction = annular_friction_pa(self._mud, v["flow_in"], self.hole_m, self._string_to(depth))
        bhp = v["mud_density_in"] * G0 * depth + friction + v.get("choke_pressure", 0.0)
        ecd = bhp / (G0 * depth)
        out.tracks["bottom_hole_pressure"], out.tracks["ecd"] = bhp, ecd
        window = self.pore.latest
        if window is None:
            return
        margin = self.settings.trip_margin_kg_m3
        flag = balance_flag(window[0], ecd, self._influx())
        inconsistent = flag is not None and flag.startswith("inconsistent")
        self._once("PORE_ESTIMATE_INCONSISTENT", inconsistent, out, lambda: Notice(
            "warning", "PORE_ESTIMATE_INCONSISTENT", f"at {depth:.0f} m, {flag}: the estimate is not a result "
            "(read dc against the lithology)", WINDOW_CERTAINTY,
            (f"flow in/out and pit volume of the last {self.settings.influx_window_s:g} s (physics.pore_pressure."
             "influx_seen)", "pore pressure from the dc-exponent (Eaton)")))
        checked = () if flag is None else (flag,)
        balance = math.inf if inconsistent else ecd - window[0]          # inconsistent: no UNDERBALANCED alarm
        for code, short, limit, what in (("UNDERBALANCED", balance, window[0], "pore"),
                                         ("ECD_NEAR_FRACTURE", window[1] - ecd, window[1], "fracture")):
            self._once(code, short < margin, out, lambda code=code, what=what, limit=limit: Notice(
                "alarm", code, f"ECD {ecd:.0f} kg/m³ against a {what} estimate of {limit:.0f} kg/m³ at "
                f"{depth:.0f} m (margin {margin:g} kg/m³): "
                f"{'raise the bottom-hole pressure (choke or mud weight)' if what == 'pore' else 'lower the ECD (flow rate, choke)'}",
                WINDOW_CERTAINTY, ("bottom-hole pressure = hydrostatic + annular friction + choke (physics.mpd)",
                                   f"{what} pressure from the dc-exponent (Eaton)", *checked)))

    def _remember_flows(self, frame: Frame) -> None:
        """Keep flow in, flow out and pit volume (NaN where absent) of the circulating frames of the
        last influx_window_s (pumps off, transfers and trips move the pits without an influx)."""
        v, nan = frame.values, math.nan
        if v.get("flow_in", 0.0) > 0 and any(k in v for k in ("flow_out", "pit_volume")):
            self._flows.append((frame.time_s, v.get("flow_in", nan), v.get("flow_out", nan), v.get("pit_volume", nan)))
        while self._flows and self._flows[0][0] < frame.time_s - self.settings.influx_window_s:
            self._flows.popleft()

    def _influx(self) -> bool | None:
        if not self._flows:
            return None
        _, q_in, q_out, pit = (np.array(c, dtype=float) for c in zip(*self._flows))
        return influx_seen(q_in, q_out, pit)

    def _once(self, code: str, active: bool, out: WellOpsUpdate, notice) -> None:
        """Raise notice() when `code` becomes active; again only after it has cleared."""
        if not active:
            self._active.discard(code)
        elif code not in self._active:
            self._active.add(code)
            out.notices.append(notice())

    def _kick(self, frame: Frame, out: WellOpsUpdate) -> None:
        if self.kick is None:
            return
        update = self.kick.add(frame.time_s, frame.values)
        if update is not None:
            self._kick_score = update.score
            for alarm in update.alarms:
                out.notices.append(Notice(
                    "alarm", "KICK", f"kick alarm at {alarm.time_s:.6g} s: flow-check the well (vote "
                    f"{alarm.score:.2f}, alarm at {self.kick.settings.alarm_score:g})", KICK_CERTAINTY,
                    (f"indicators at their level: {', '.join(alarm.indicators) or 'none alone (combined vote)'}",
                     "CUSUMs on flow-out, pit-volume, standpipe-pressure, return-density and drilling-break "
                     "residuals (estimate.kick)")))
        if self._kick_score is not None:
            out.tracks["kick_score"] = self._kick_score

    def _solids(self, t_s: float, v: dict[str, float], diameter: float | None, out: WellOpsUpdate) -> None:
        if diameter is None or "rop" not in v:
            return
        s, rop = self.settings, max(v["rop"], 0.0)      # a negative reading: the bit is not drilling
        if "shaker_discharge_solids" in v:
            window = self.solids.add(t_s, rop, diameter, v["shaker_discharge_solids"])
            if window is not None and window.alarm:
                out.notices.append(Notice(
                    "warning", "SOLIDS_EFFICIENCY_DROP", f"solids-control efficiency {window.efficiency:.2f}, "
                    f"against {window.reference:.2f} as the equipment was working: check the shaker screens "
                    f"(torn?) and the hydrocyclones", 0.8,
                    (f"CUSUM of hourly efficiencies {window.statistic:.2f} above {self.solids.threshold:g} "
                     "(twin._solids_stream)", "efficiency = solids discarded / solids excavated (thesis Eq. 3)")))
        measured = self.solids.latest
        efficiency = s.sce_efficiency if measured is None else measured.efficiency
        if measured is not None:
            out.tracks["sce_efficiency"] = measured.efficiency
        out.tracks["drilled_solids_rate"] = float(drilled_solids_rate_m3_s(rop, diameter))
        if not 0.0 <= efficiency <= 1.0:
            self.skipped["dilution_rate: measured efficiency outside 0..1 (discharge sensor calibration?)"] += 1
            return
        out.tracks["dilution_rate"] = dilution_rate_m3_s(rop, diameter, efficiency, s.solids_target)
        if "suction_solids_fraction" in v:
            fraction, code = v["suction_solids_fraction"], "DRILLED_SOLIDS_HIGH"
            high = fraction > s.solids_target or (code in self._active and fraction > 0.9 * s.solids_target)
            self._once(code, high, out, lambda: Notice(
                "warning", "DRILLED_SOLIDS_HIGH", f"drilled solids {fraction:.1%} of the active system, above the "
                f"{s.solids_target:.0%} target: dilute at {out.tracks['dilution_rate'] * 3600:.2f} m³/h or more "
                "and check the solids-control equipment", 0.9,
                ("suction-pit solids sensor (cleared below 90 % of the target)",
                 "dilution for the target at the measured efficiency (physics.solids)")))

    def _trip(self, frame: Frame, on_bottom: bool | None, out: WellOpsUpdate) -> None:
        v = frame.values
        if on_bottom is None or self._trip_mud is None:
            return
        bit = v["bit_depth"]
        last, self._last_bit = self._last_bit, None
        if on_bottom or not bit > 0 or last is None or frame.time_s <= last[0]:
            self._last_bit = (frame.time_s, bit, 0.0)
            return
        dt = frame.time_s - last[0]
        speed = (bit - last[1]) / dt
        self._last_bit = (frame.time_s, bit, speed)
        if abs(speed) < self.settings.min_trip_speed_m_s:
            return
        td = max(v["hole_depth"], bit)
        if self.settings.shoe_m >= td:
            self.skipped["trip_density: the casing shoe is not above the hole depth (no open hole)"] += 1
            return
        well = TripWell([HoleSection(td, self.hole_m)], self.settings.shoe_m, self._string_to(td), self._trip_mud)
        profile = surge_profile(well, bit, speed, (speed - last[2]) / dt)
        density = profile.equivalent_density(v.get("mud_density_in", self._trip_mud.density_kg_m3))
        open_hole = well.open_hole
        pore, frac = self.pore.profile_at(well.depth_m)
        pulling = speed < 0
        margin = density - pore if pulling else frac - density
        out.tracks["trip_density"] = float(density[open_hole].min() if pulling else density[open_hole].max())
        self._squeeze(pulling, margin, open_hole, well.depth_m, density, pore if pulling else frac, speed, out)

    def _squeeze(self, pulling: bool, margin: np.ndarray, open_hole: np.ndarray, depth: np.ndarray,
                 density: np.ndarray, limit: np.ndarray, speed: float, out: WellOpsUpdate) -> None:
        code = "SWAB_RISK" if pulling else "SURGE_RISK"
        m = np.where(open_hole, margin, np.inf)
        i = int(np.argmin(m))
        what = "pore" if pulling else "fracture"
        self._once(code, m[i] < self.settings.trip_margin_kg_m3, out, lambda: Notice(
            "alarm", code, f"{'pulling' if pulling else 'running'} at {abs(speed):.2f} m/s gives "
            f"{density[i]:.0f} kg/m³ at {depth[i]:.0f} m against a {what} estimate of {limit[i]:.0f} kg/m³ "
            f"(margin {self.settings.trip_margin_kg_m3:g} kg/m³): slow the trip", WINDOW_CERTAINTY,
            (f"{'swab' if pulling else 'surge'} pressure of the power-law mud at every depth of the open hole "
             "(physics.surge_swab, closed-end pipe)", f"{what} pressure from the dc-exponent (Eaton)")))

    def _heave_height(self, frame: Frame, out: WellOpsUpdate) -> None:
        if "heave" not in frame.values:
            return
        buf = self._heave
        buf.append((frame.time_s, frame.values["heave"]))
        while frame.time_s - buf[0][0] > self.settings.heave_window_s:
            buf.popleft()
        if len(buf) >= 30 and frame.time_s - buf[0][0] >= 0.5 * self.settings.heave_window_s:
            out.tracks["heave_height"] = 4.0 * float(np.std([h for _, h in buf]))
