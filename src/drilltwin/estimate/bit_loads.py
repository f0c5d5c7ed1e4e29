"""Bit WOB and bit torque separated from the drill string's friction, per log row (SI).

Surface torque is the bit's torque plus the string's friction torque; rock strength (E–S
diagram, MSE) needs the bit's. Per row, the first method that applies is used:

1. DOWNHOLE: the log's downhole WOB and torque (MWD/drilling-dynamics sub) where both are valid;
2. OFF_BOTTOM: bit torque = surface torque − the torque of the last off-bottom rotating row
   before it at a similar rotary speed (the driller's "off-bottom torque"); WOB as logged;
3. SOFT_STRING: bit torque = surface torque − the Johancsik soft-string friction torque of the
   rotating string along the well path (drilltwin.physics.torque_drag), with the bit on bottom;
4. NONE: not separated (no downhole channels, no reference, no survey or string): bit loads NaN.

A rotating string has no axial drag in the soft-string model (Johancsik et al. 1984: drag is
given relative to the rotating string weight), and the logged WOB is the rig's hook-load
difference against that weight: so methods 2 and 3 keep the logged WOB as the bit's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from numpy.typing import ArrayLike

from ..config.models import StringSectionConfig
from ..config.types import MAX_DEPTH_M
from ..physics._checks import require_between, require_finite, require_positive
from ..physics.torque_drag import StringSections, buoyed_sections, friction_torque_nm

__all__ = ["BitLoadMethod", "BitLoads", "DEFAULT_FRICTION_FACTOR", "Survey", "bit_loads_from_channels", "default_string",
           "off_bottom_torque_reference", "separate_bit_loads", "survey_from_depths"]

DEFAULT_FRICTION_FACTOR = 0.25
"""Soft-string friction factor [-]: the low end of the 0.25-0.40 that Johancsik, Friesen &
Dawson (1984, SPE 11380) back-calculated for water-base mud from field torque and hook loads."""


class BitLoadMethod(IntEnum):
    """How a row's bit loads were obtained (see the module docstring)."""

    NONE = 0
    DOWNHOLE = 1
    OFF_BOTTOM = 2
    SOFT_STRING = 3


@dataclass(frozen=True)
class Survey:
    """A well path: stations md_m [m] from 0 (surface), inclination_rad, azimuth_rad [rad]."""

    md_m: np.ndarray
    inclination_rad: np.ndarray
    azimuth_rad: np.ndarray


SLOPE_SLACK = 0.02
"""A fitted ΔTVD/ΔMD up to 1 + SLOPE_SLACK is read as vertical (noise of a logged TVD)."""
MIN_STATION_ROWS = 10


def survey_from_depths(md_m: ArrayLike, tvd_m: ArrayLike, station_m: float = 30.0) -> Survey:
    """A survey from a log's measured and true vertical depths [m]: a surface tie-in at (0, 0)
    with the mean inclination arccos(TVD/MD) above the first row, then one station at the base
    of each station_m [m] interval of MD, inclination = arccos(slope of the least-squares line
    of TVD on MD over the interval's rows). The fit averages the row-to-row noise of a logged
    TVD. An interval with fewer than MIN_STATION_ROWS rows, rows over less than a third of it,
    or a slope beyond 1 + SLOPE_SLACK (a TVD held flat over a gap and then caught up in a jump:
    Volve USROP F-9 A, 848-899 m MD) gets no station: the path bridges it. Azimuth constant:
    MD/TVD carry no azimuth, so the friction of turns is not seen."""
    md, tvd = np.asarray(require_finite("md_m", md_m), float), np.asarray(require_finite("tvd_m", tvd_m), float)
    require_positive("station_m", station_m)
    if md.shape != tvd.shape or md.size < 2:
        raise ValueError(f"md_m, tvd_m: need two arrays of one length >= 2 (got {md.shape}, {tvd.shape})")
    order = np.argsort(md, kind="stable")
    md, tvd = md[order], tvd[order]
    if not (md[0] > 0 and 0 <= tvd[0] <= md[0] * (1 + SLOPE_SLACK)):
        raise ValueError(f"md_m, tvd_m: the first point (MD {md[0]:g} m, TVD {tvd[0]:g} m) needs 0 <= TVD <= MD")
    stations, slopes = [0.0, md[0]], [min(tvd[0] / md[0], 1.0)] * 2
    for top in np.arange(md[0], md[-1], station_m):
        base = min(top + station_m, md[-1])
        rows = (md >= top) & (md <= base)
        if rows.sum() < MIN_STATION_ROWS or np.ptp(md[rows]) < (base - top) / 3:
            continue
        slope = np.polyfit(md[rows], tvd[rows], 1)[0]
        if abs(slope) <= 1 + SLOPE_SLACK:
            stations.append(float(base))
            slopes.append(float(np.clip(slope, -1.0, 1.0)))
    inclination = np.arccos(np.array(slopes))
    return Survey(np.array(stations), inclination, np.zeros_like(inclination))


_DEFAULT_BHA = {True: "DC 8 x 2-13/16", False: "DC 6-1/2 x 2-13/16 NC50"}
DEFAULT_COLLARS_M, DEFAULT_HWDP_M = 120.0, 140.0


def default_string(bit_diameter_m: float, mud_density_kg_m3: float) -> tuple[StringSections, str]:
    """A stated default string when the scenario gives none, buoyed in the mud [kg/m³]:
    120 m of collars (8-in above a 10-in bit, else 6.5-in), 140 m of 5-in HWDP, then 5-in
    19.5 lb/ft drill pipe to surface (catalogue items). Returns (sections, description)."""
    require_positive("bit_diameter_m", bit_diameter_m)
    collar = _DEFAULT_BHA[bit_diameter_m > 10 * 0.0254]
    items = ((collar, DEFAULT_COLLARS_M), ("HWDP 5 x 3", DEFAULT_HWDP_M), ("DP 5 19.5 S-135", MAX_DEPTH_M))   # pipe to surface from any depth
    sections = [StringSectionConfig(item=name, length=length).section_si() for name, length in items]
    text = f"default string: {DEFAULT_COLLARS_M:g} m {collar}, {DEFAULT_HWDP_M:g} m HWDP 5 x 3, DP 5 19.5 to surface"
    return buoyed_sections(sections, mud_density_kg_m3), text


def off_bottom_torque_reference(surface_torque_nm: ArrayLike, rotary_speed_rad_s: ArrayLike,
                                off_bottom_rotating: ArrayLike, speed_tolerance: float = 0.2) -> np.ndarray:
    """Per row, the surface torque [N·m] of the last earlier off-bottom rotating row whose rotary
    speed is within ±speed_tolerance (relative) of the row's; NaN where there is none."""
    torque = np.asarray(surface_torque_nm, float)
    speed = np.asarray(rotary_speed_rad_s, float)
    mask = np.asarray(off_bottom_rotating, bool)
    if not (torque.shape == speed.shape == mask.shape and torque.ndim == 1):
        raise ValueError(f"surface_torque_nm, rotary_speed_rad_s, off_bottom_rotating: one value per row each "
                         f"(got {torque.shape}, {speed.shape}, {mask.shape})")
    require_between("speed_tolerance", speed_tolerance, 0.01, 1.0)
    ref = np.isfinite(torque) & (speed > 0) & mask
    out = np.full(torque.shape, np.nan)
    if not ref.any():
        return out
    width = math.log1p(speed_tolerance)
    with np.errstate(divide="ignore", invalid="ignore"):
        band = np.floor(np.log(np.where(speed > 0, speed, np.nan)) / width)
    rows = np.arange(torque.size)
    best_row = np.full(torque.size, -1)
    for b in np.unique(band[ref]):
        in_band = ref & (band == b)
        last = np.maximum.accumulate(np.where(in_band, rows, -1))     # last reference row so far
        last = np.concatenate([[-1], last[:-1]])                        # strictly before the row
        near = np.abs(band - b) <= 1
        candidate = np.where(near & (last >= 0), last, -1)
        ok = candidate >= 0
        ok[ok] = np.abs(speed[candidate[ok]] - speed[ok]) <= speed_tolerance * speed[ok]
        best_row = np.where(ok & (candidate > best_row), candidate, best_row)
    found = best_row >= 0
    out[found] = torque[best_row[found]]
    return out


@dataclass(frozen=True)
class BitLoads:
    """Per row: bit WOB [N], bit torque [N·m], the friction torque taken off [N·m] (NaN where
    not separated), the BitLoadMethod code, and notes (the string and friction factor used)."""

    wob_n: np.ndarray
    torque_nm: np.ndarray
    friction_torque_nm: np.ndarray
    method: np.ndarray
    notes: tuple[str, ...]

    @property
    def usable(self) -> np.ndarray:
        """Rows whose bit WOB and bit torque are finite and > 0 (a friction torque at or above the
        surface torque leaves none for the bit: the row cannot be used)."""
        with np.errstate(invalid="ignore"):
            return np.isfinite(self.wob_n) & np.isfinite(self.torque_nm) & (self.wob_n > 0) & (self.torque_nm > 0)

    def method_counts(self) -> dict[str, int]:
        """Rows per method, by name (methods used by no row left out)."""
        return {m.name.lower(): int(np.sum(self.method == m)) for m in BitLoadMethod if np.any(self.method == m)}


def _rows(name: str, values: ArrayLike | None, n: int) -> np.ndarray | None:
    if values is None:
        return None
    arr = np.asarray(values, float)
    if arr.shape != (n,):
        raise ValueError(f"{name}: {arr.shape} values for {n} rows; give one per row (NaN where absent)")
    return arr


def separate_bit_loads(*, surface_wob_n: ArrayLike, surface_torque_nm: ArrayLike, rotary_speed_rad_s: ArrayLike,
                       downhole_wob_n: ArrayLike | None = None, downhole_torque_nm: ArrayLike | None = None,
                       off_bottom_rotating: ArrayLike | None = None, bit_depth_m: ArrayLike | None = None,
                       survey: Survey | None = None, string: StringSections | None = None,
                       friction_factor: float = DEFAULT_FRICTION_FACTOR, speed_tolerance: float = 0.2) -> BitLoads:
    """Bit WOB [N] and torque [N·m] per row, by the first method of the module docstring that applies.

    Rows in acquisition order; arrays in SI with NaN where a sample is absent, None where the log
    lacks the channel. off_bottom_rotating: rows in the ROTATING_OFF_BOTTOM rig state; the
    soft-string method needs bit_depth_m [m], survey and string (buoyed, bit upward).
    """
    wob = np.asarray(surface_wob_n, float)
    n = wob.size
    torque = _rows("surface_torque_nm", surface_torque_nm, n)
    speed = _rows("rotary_speed_rad_s", rotary_speed_rad_s, n)
    out_wob, out_torque, friction = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
    method = np.full(n, int(BitLoadMethod.NONE))
    notes: list[str] = []
    rotating = np.isfinite(torque) & (speed > 0)

    dh_wob, dh_torque = _rows("downhole_wob_n", downhole_wob_n, n), _rows("downhole_torque_nm", downhole_torque_nm, n)
    if dh_wob is not None and dh_torque is not None:
        take = np.isfinite(dh_wob) & np.isfinite(dh_torque)
        out_wob[take], out_torque[take] = dh_wob[take], dh_torque[take]
        friction[take] = torque[take] - dh_torque[take]
        method[take] = int(BitLoadMethod.DOWNHOLE)

    if off_bottom_rotating is not None:
        reference = off_bottom_torque_reference(torque, speed, _rows("off_bottom_rotating", off_bottom_rotating, n),
                                                speed_tolerance)
        take = (method == BitLoadMethod.NONE) & rotating & np.isfinite(reference)
        friction[take] = reference[take]
        method[take] = int(BitLoadMethod.OFF_BOTTOM)
        if take.any():
            notes.append(f"off-bottom torque: last off-bottom rotating torque within ±{speed_tolerance:.0%} rotary speed")

    depth = _rows("bit_depth_m", bit_depth_m, n)
    if survey is not None and string is not None and depth is not None:
        take = (method == BitLoadMethod.NONE) & rotating & np.isfinite(depth) & (depth > 0) & np.isfinite(wob)
        take &= depth <= survey.md_m[-1]
        if take.any():
            friction[take] = friction_torque_nm(survey.md_m, survey.inclination_rad, survey.azimuth_rad,
                                                string.weight_n_per_m, string.od_m, depth[take],
                                                np.maximum(wob[take], 0.0), friction_factor=friction_factor,
                                                section_lengths_m=string.lengths_m)
            method[take] = int(BitLoadMethod.SOFT_STRING)
            notes.append(f"soft string (Johancsik 1984), friction factor {friction_factor:g}")

    by_surface = (method == BitLoadMethod.OFF_BOTTOM) | (method == BitLoadMethod.SOFT_STRING)
    out_wob[by_surface] = wob[by_surface]
    out_torque[by_surface] = torque[by_surface] - friction[by_surface]
    return BitLoads(out_wob, out_torque, friction, method, tuple(notes))


SEAWATER_KG_M3 = 1030.0
"""Mud density assumed for buoyancy when the log has none [kg/m³]."""


def _median(values: np.ndarray | None, default: float) -> float:
    return float(np.nanmedian(values)) if values is not None and np.isfinite(values).any() else default


def bit_loads_from_channels(channels: dict[str, np.ndarray], *, off_bottom_rotating: np.ndarray | None = None,
                            string: StringSections | None = None,
                            friction_factor: float = DEFAULT_FRICTION_FACTOR) -> BitLoads:
    """separate_bit_loads on a log's canonical channels (SI arrays, NaN where absent; the keys of
    drilltwin.io.channels: wob, surface_torque, rotary_speed, and where present hole_depth,
    bit_depth, tvd, bit_diameter, mud_density_in, downhole_wob, downhole_torque), one bit size
    (hole section) at a time: an off-bottom torque is not carried across a bit change. The
    survey comes from hole_depth and tvd; the bit depth is bit_depth, else hole_depth (a depth
    log's rows are on bottom); without string, default_string for each bit size, buoyed in
    that section's median mud density in (seawater when not logged)."""
    get = channels.get
    n = np.asarray(channels["wob"]).size
    hole, tvd = get("hole_depth"), get("tvd")
    notes: list[str] = []
    survey = None
    if hole is not None and tvd is not None:
        both = np.isfinite(hole) & np.isfinite(tvd)
        if both.sum() >= 2 and np.ptp(hole[both]) > 0:
            survey = survey_from_depths(hole[both], tvd[both])
            notes.append(f"survey from MD/TVD: {survey.md_m.size} stations, constant azimuth, tie-in at surface")
    diameter = get("bit_diameter")
    size_mm = np.round(np.asarray(diameter, float) * 1e3) if diameter is not None else np.full(n, np.nan)
    depth = get("bit_depth") if get("bit_depth") is not None else hole
    wob, torque, friction = np.full(n, np.nan), np.full(n, np.nan), np.full(n, np.nan)
    method = np.full(n, int(BitLoadMethod.NONE))
    for size in np.unique(size_mm):               # one NaN entry (numpy >= 1.21) for rows without a bit size
        rows = np.isnan(size_mm) if np.isnan(size) else size_mm == size
        section_string = string
        if section_string is None and survey is not None and not np.isnan(size):
            mud = _median(get("mud_density_in")[rows] if get("mud_density_in") is not None else None, SEAWATER_KG_M3)
            bit_m = float(np.median(np.asarray(diameter, float)[rows]))
            section_string, text = default_string(bit_m, mud)
            notes.append(f"{bit_m / 0.0254:.4g}-in bit: {text}, buoyed in {mud:.0f} kg/m³ mud")
        pick = {k: (v[rows] if v is not None else None) for k, v in (
            ("wob", channels["wob"]), ("torque", channels["surface_torque"]), ("speed", channels["rotary_speed"]),
            ("dh_wob", get("downhole_wob")), ("dh_torque", get("downhole_torque")),
            ("off", off_bottom_rotating), ("depth", depth))}
        part = separate_bit_loads(surface_wob_n=pick["wob"], surface_torque_nm=pick["torque"],
                                  rotary_speed_rad_s=pick["speed"], downhole_wob_n=pick["dh_wob"],
                                  downhole_torque_nm=pick["dh_torque"], off_bottom_rotating=pick["off"],
                                  bit_depth_m=pick["depth"], survey=survey, string=section_string,
                                  friction_factor=friction_factor)
        wob[rows], torque[rows], friction[rows], method[rows] = (part.wob_n, part.torque_nm, part.friction_torque_nm,
                                                                 part.method)
        notes.extend(note for note in part.notes if note not in notes)
    return BitLoads(wob, torque, friction, method, tuple(notes))
