"""The twin's registry of tracks, the one place a track is declared: each track's name, SI
unit, description, physically possible range (SI), display unit (what a driller reads, with
display value = SI value × display_factor), the dashboard's default track scale (SI) and producer.

- The canonical channels (CHANNELS, producer None): every reader (WITS0, WITSML, LAS, CSV) maps
  its mnemonics onto these names and converts to their SI units; the store, the estimators, the
  controllers and the dashboard only ever see these.
- The tracks the twin derives (TRACKS, with a producer: the code that makes them): derived
  drilling tracks, the rock-strength estimate, the well-operations tracks, the rig state, the
  set points in force, and the tracks a model gives the advisor. The store (define_channel),
  the hub, the replay and the dashboard (GET /api/tracks) read them from here.

A `Frame` is one time stamp with the channel values that arrived for it. A value that a source
did not send is absent from `values`; it is never a zero or a NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Channel:
    """One track: its name, SI unit, description, the physically possible range [low, high]
    (SI), its display unit and factor (display value = SI value × display_factor), its producer
    (the code that makes it; None for a measured, canonical channel) and scale: the dashboard's
    default track range (low, high) (SI) inside the possible range, or None to autoscale."""

    name: str
    unit: str
    description: str
    low: float = -math.inf
    high: float = math.inf
    display_unit: str = ""
    display_factor: float = 1.0
    producer: str | None = None
    scale: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if math.isnan(self.low) or math.isnan(self.high) or not self.low < self.high:
            raise ValueError(f"track {self.name!r} range [low, high] = [{self.low!r}, {self.high!r}]: "
                             "needs low < high (±inf allowed)")
        if not (math.isfinite(self.display_factor) and self.display_factor > 0):
            raise ValueError(f"track {self.name!r} display_factor = {self.display_factor!r}: must be a finite "
                             "number > 0")
        if self.scale is not None and not (len(self.scale) == 2 and all(map(math.isfinite, self.scale))
                                           and self.low <= self.scale[0] < self.scale[1] <= self.high):
            raise ValueError(f"track {self.name!r} scale = {self.scale!r}: needs finite low < high inside the "
                             f"range [{self.low!r}, {self.high!r}]")

    def to_dict(self) -> dict:
        """JSON-able (an infinite range end is None)."""
        return {"unit": self.unit, "description": self.description,
                "low": self.low if math.isfinite(self.low) else None,
                "high": self.high if math.isfinite(self.high) else None,
                "display_unit": self.display_unit or self.unit, "display_factor": self.display_factor,
                "producer": self.producer, "scale": None if self.scale is None else list(self.scale)}


_RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)
# display units: (unit, factor from SI)
_M = ("m", 1.0)
_M_PER_H = ("m/h", 3600.0)
_KN = ("kN", 1e-3)
_RPM = ("rpm", _RPM_PER_RAD_S)
_KNM = ("kN·m", 1e-3)
_BAR = ("bar", 1e-5)
_MPA = ("MPa", 1e-6)
_L_MIN = ("L/min", 60_000.0)
_M3 = ("m³", 1.0)
_SG = ("sg", 1e-3)
_DEGC = ("°C", 1.0)
_PERCENT = ("%", 100.0)
_ONE = ("1", 1.0)
_CODE = ("code", 1.0)


def _track(name: str, unit: str, description: str, low: float, high: float, display: tuple[str, float],
           producer: str | None = None, scale: tuple[float, float] | None = None) -> Channel:
    """A Channel; scale (low, high) in the display unit, kept in SI."""
    si_scale = None if scale is None else (scale[0] / display[1], scale[1] / display[1])
    return Channel(name, unit, description, low, high, display[0], display[1], producer, si_scale)


# The dashboard's default track scales, in the display unit (issue 14).
_WOB_KN, _RPM_SCALE, _FLOW_L_MIN, _DENSITY_SG, _ENERGY_MPA = (0, 300), (0, 250), (0, 4000), (0.8, 2.4), (0, 1000)


CHANNELS: dict[str, Channel] = {c.name: c for c in (
    _track("hole_depth", "m", "measured depth of the hole", 0.0, 20_000.0, _M),
    _track("bit_depth", "m", "measured depth of the bit", 0.0, 20_000.0, _M),
    _track("block_position", "m", "travelling-block height above the rig floor", -5.0, 60.0, _M),
    _track("rop", "m/s", "rate of penetration", -0.1, 0.5, _M_PER_H, scale=(0, 100)),
    _track("wob", "N", "weight on bit (surface estimate)", -5e5, 2e6, _KN, scale=_WOB_KN),
    _track("hook_load", "N", "hook load", 0.0, 1e7, _KN, scale=(0, 3000)),
    _track("rotary_speed", "rad/s", "surface rotary speed", -50.0, 100.0, _RPM, scale=_RPM_SCALE),
    _track("surface_torque", "N*m", "surface (top-drive) torque", -1e5, 2e5, _KNM, scale=(0, 40)),
    _track("bit_speed", "rad/s", "downhole bit rotary speed (MWD or model)", -50.0, 150.0, _RPM,
           scale=_RPM_SCALE),
    _track("standpipe_pressure", "Pa", "standpipe pressure", 0.0, 1e8, _BAR, scale=(0, 350)),
    _track("choke_pressure", "Pa", "surface back-pressure on the annulus (MPD choke)", 0.0, 1e8, _BAR),
    _track("flow_in", "m^3/s", "mud flow rate in", 0.0, 0.5, _L_MIN, scale=_FLOW_L_MIN),
    _track("flow_out", "m^3/s", "mud flow rate out", 0.0, 0.5, _L_MIN, scale=_FLOW_L_MIN),
    _track("pit_volume", "m^3", "active pit volume", 0.0, 1000.0, _M3, scale=(0, 100)),
    _track("pit_gain", "m^3", "pit gain (+) or loss (-)", -100.0, 100.0, _M3, scale=(-10, 10)),
    _track("trip_tank", "m^3", "trip-tank volume", 0.0, 100.0, _M3),
    _track("mud_density_in", "kg/m^3", "mud density in", 500.0, 3000.0, _SG),
    _track("mud_density_out", "kg/m^3", "mud density out", 500.0, 3000.0, _SG),
    _track("mud_temperature_in", "degC", "mud temperature in", -50.0, 300.0, _DEGC),
    _track("mud_temperature_out", "degC", "mud temperature out", -50.0, 300.0, _DEGC),
    _track("shaker_discharge_solids", "m^3/s", "drilled solids discarded by the shakers (sensor)", 0.0, 0.1, _L_MIN),
    _track("suction_solids_fraction", "1", "drilled-solids volume fraction in the suction pit (sensor)", 0.0, 1.0,
           _PERCENT),
    _track("pump_rate", "1/s", "total pump strokes per second", 0.0, 20.0, ("spm", 60.0)),
    _track("gamma_ray", "gAPI", "gamma ray", 0.0, 2000.0, ("gAPI", 1.0)),
    _track("tvd", "m", "true vertical depth of the hole", 0.0, 20_000.0, _M),
    _track("bit_diameter", "m", "bit diameter", 0.01, 1.5, ("in", 1.0 / 0.0254)),
    _track("heave", "m", "vessel heave (record 24)", -30.0, 30.0, _M),
    _track("differential_pressure", "Pa", "mud-motor differential pressure as logged (standpipe minus its "
           "off-bottom reference; negative when the pumps stop)", -2e7, 1e8, _BAR),
    _track("rig_activity_code", "1", "the logging contractor's own rig-activity code (e.g. Baker Hughes "
           "RigActivityCode), kept as logged", 0.0, 1e4, _CODE),
)}
"""The canonical (measured) channels: what the readers map onto."""

DERIVED = "drilltwin.twin.derived"
EKF = "drilltwin.estimate.ekf"
WELL_OPS = "drilltwin.twin.well_ops"
RIG_STATE = "drilltwin.estimate.rig_state"
SETPOINTS = "drilltwin.twin.runtime"
SCENARIOS = "drilltwin.advisory.scenarios"
"""Producers of the tracks that are not measured: the code that makes them."""

RIG_STATE_CODES = 12
"""The largest rig-state code (drilltwin.estimate.rig_state.RigState)."""

TRACKS: dict[str, Channel] = {**CHANNELS, **{c.name: c for c in (
    _track("mse", "Pa", "mechanical specific energy (Teale) from surface WOB, torque and speed", 0.0, math.inf, _MPA,
           DERIVED, scale=_ENERGY_MPA),
    _track("hmse", "Pa", "hydro-mechanical specific energy (thesis Eq. 2)", 0.0, math.inf, _MPA, DERIVED,
           scale=_ENERGY_MPA),
    _track("msi", "Pa*s/m", "mechanical specific impulse MSE/ROP", 0.0, math.inf, ("MPa·h/m", 1e-6 / 3600.0),
           DERIVED, scale=(0, 20)),
    _track("depth_of_cut", "m", "depth of cut per revolution 2π·ROP/Ω", 0.0, math.inf, ("mm/rev", 1e3), DERIVED),
    _track("bit_speed_swing", "rad/s", "bit-speed swing amplitude estimated from the surface torque range",
           0.0, math.inf, _RPM, DERIVED),
    _track("epsilon", "Pa", "rock-strength estimate: intrinsic specific energy ε (EKF)", 0.0, math.inf, _MPA, EKF,
           scale=_ENERGY_MPA),
    _track("epsilon_low", "Pa", "lower end of the ε interval (EKF)", 0.0, math.inf, _MPA, EKF, scale=_ENERGY_MPA),
    _track("epsilon_high", "Pa", "upper end of the ε interval (EKF)", 0.0, math.inf, _MPA, EKF, scale=_ENERGY_MPA),
    _track("dc_exponent", "1", "corrected d-exponent (Jorden & Shirley; Rehm & McClendon)", 0.0, math.inf, _ONE,
           WELL_OPS),
    _track("pore_density", "kg/m^3", "pore pressure as equivalent density (Eaton from dc)", 0.0, math.inf, _SG,
           WELL_OPS, scale=_DENSITY_SG),
    _track("fracture_density", "kg/m^3", "fracture pressure as equivalent density (Eaton 1969)", 0.0, math.inf,
           _SG, WELL_OPS, scale=_DENSITY_SG),
    _track("bottom_hole_pressure", "Pa", "bottom-hole pressure: hydrostatic + annular friction + choke",
           0.0, math.inf, _BAR, WELL_OPS),
    _track("ecd", "kg/m^3", "equivalent circulating density at the bit", 0.0, math.inf, _SG, WELL_OPS,
           scale=_DENSITY_SG),
    _track("kick_score", "1", "kick detector vote at its latest evaluation (alarm at 2)", 0.0, math.inf,
           ("votes", 1.0), WELL_OPS, scale=(0, 4)),
    _track("drilled_solids_rate", "m^3/s", "drilled solids made by the bit", 0.0, math.inf, _L_MIN, WELL_OPS),
    _track("dilution_rate", "m^3/s", "clean fluid that holds drilled solids at the target", 0.0, math.inf, _L_MIN,
           WELL_OPS),
    _track("sce_efficiency", "1", "solids-control efficiency from the shaker discharge (hourly)", 0.0, math.inf,
           _PERCENT, WELL_OPS),
    _track("trip_density", "kg/m^3", "surge/swab equivalent density, extreme over the open hole", 0.0, math.inf,
           _SG, WELL_OPS, scale=_DENSITY_SG),
    _track("heave_height", "m", "significant heave 4σ of the rig's heave", 0.0, math.inf, _M, WELL_OPS),
    _track("rig_state", "1", "rig state (drilltwin.estimate.rig_state.RigState code)", 0.0, RIG_STATE_CODES, _CODE,
           RIG_STATE),
    _track("wob_setpoint", "N", "WOB set point in force", 0.0, CHANNELS["wob"].high, _KN, SETPOINTS, scale=_WOB_KN),
    _track("rotary_speed_setpoint", "rad/s", "surface rotary-speed set point in force", 0.0,
           CHANNELS["rotary_speed"].high, _RPM, SETPOINTS, scale=_RPM_SCALE),
    _track("downhole_wob", "N", "weight on bit at the bit (MWD, or the model)", CHANNELS["wob"].low,
           CHANNELS["wob"].high, _KN, SCENARIOS, scale=_WOB_KN),
    _track("compensator_stroke", "m", "heave-compensator stroke, hook minus rig position", -math.inf, math.inf, _M,
           SCENARIOS),
)}}
"""Every track: the canonical channels, then the tracks made by a producer (DERIVED, EKF,
WELL_OPS, RIG_STATE; SETPOINTS: the set point in force, the hub's; SCENARIOS: what a model or
downhole tool gives the advisor, that no reader maps yet). Add a track here and nowhere else."""


def produced_by(producer: str) -> dict[str, Channel]:
    """The tracks of one producer; ValueError naming the producers if it has none."""
    found = {name: c for name, c in TRACKS.items() if c.producer == producer}
    if not found:
        producers = sorted({c.producer for c in TRACKS.values() if c.producer is not None})
        raise ValueError(f"producer = {producer!r}: no track in the registry; producers: {', '.join(producers)}")
    return found


def track(name: str) -> Channel:
    """The registry's track `name`; KeyError naming the valid names otherwise."""
    try:
        return TRACKS[name]
    except KeyError:
        raise KeyError(f"unknown track {name!r}: not in the track registry (drilltwin.io.channels.TRACKS); "
                       f"valid: {', '.join(TRACKS)}") from None


def channel(name: str) -> Channel:
    """The canonical channel `name`; KeyError naming the valid names otherwise."""
    try:
        return CHANNELS[name]
    except KeyError:
        raise KeyError(f"unknown channel {name!r}; valid: {', '.join(sorted(CHANNELS))}") from None


@dataclass
class Frame:
    """Values of canonical channels (SI) at one time stamp (UNIX seconds, UTC) or depth index."""

    time_s: float
    values: dict[str, float] = field(default_factory=dict)
    source: str = ""
