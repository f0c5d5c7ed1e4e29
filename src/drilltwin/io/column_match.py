"""Recognise CSV columns from their header text: a name (WITSML/LAS/WITS mnemonic, Volve USROP
long name, Pason/FORGE snake_case) and a unit written after it — `WOB (klbf)`, `WOB [kkgf]`,
`ROP ft/h`, `Torque_kNm`, `hole_depth_ft`, `Weight on Bit kkgf`. Names compare case- and
punctuation-blind; units go through `drilltwin.units` (pint). A user's channel map overrides.
"""

from __future__ import annotations

import re
import zoneinfo
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from drilltwin.io._log_vocab import channel_conversion
from drilltwin.io.channel_map import TIME, MapEntry, mapping_line
from drilltwin.io.channels import CHANNELS

__all__ = ["ColumnMatch", "HeaderMatch", "mapping_hint", "match_header", "name_key"]

# channel -> (names, unit the name implies or None). Earlier names win when a file has several.
_VOCABULARY: dict[str, tuple[tuple[str, ...], str | None]] = {
    TIME: (("time", "datetime", "timestamp", "DTIM", "TIME_UTC"), None),
    "hole_depth": (("DMEA", "Measured Depth", "Hole Depth", "Depth", "DEPT", "MD", "HDTH",
                    "DEPTH_HOLE", "Hole Depth (MD)"), None),
    "bit_depth": (("DBTM", "Bit Depth", "BITDEP", "DEPTH_BIT", "Bit Depth (MD)"), None),
    "tvd": (("TVD", "DVER", "Hole Depth (TVD)", "True Vertical Depth", "TVDE"), None),
    "block_position": (("BPOS", "Block Position", "Block Height", "BLOCKCOMP"), None),
    "rop": (("ROPA", "ROP", "Rate of Penetration", "ROP_AVG", "Penetration Rate", "ROPI"), None),
    "wob": (("SWOB", "WOBA", "WOB", "Weight on Bit", "WOB_AVG", "Bit Weight", "Surface WOB"), None),
    "hook_load": (("HKLA", "HKLD", "Hook Load", "Average Hookload", "HKLD_AVG"), None),
    "rotary_speed": (("RPMA", "RPM", "Average Rotary Speed", "Rotary Speed", "SURF_RPM", "Surface RPM",
                      "Top Drive RPM", "TD_RPM"), "rpm"),
    "surface_torque": (("TQA", "TORQUE", "Average Surface Torque", "Surface Torque", "TORQUE_AVG", "TQ",
                        "Top Drive Torque", "TD_TORQUE"), None),
    "bit_speed": (("BIT_RPM", "BIT_RPM_AVG", "Downhole RPM"), "rpm"),
    "standpipe_pressure": (("SPPA", "SPP", "Average Standpipe Pressure", "Standpipe Pressure",
                            "Pump Pressure", "PUMP"), None),
    "differential_pressure": (("diff_pressure", "Differential Pressure", "DIFF_PRESS", "DIFP"), None),
    "choke_pressure": (("CHKP", "Choke Pressure", "CHOKE_PRESS"), None),
    "flow_in": (("TFLO", "MFIA", "MFI", "Mud Flow In", "Flow In", "flow", "Flow Rate"), None),
    "flow_out": (("MFOA", "MFO", "Mud Flow Out", "Flow Out"), None),
    "pit_volume": (("TVA", "Pit Volume", "Active Pit Volume", "PITTOT", "Total Pit Volume"), None),
    "pit_gain": (("TVCA", "Pit Gain", "Gain Loss", "GAINLOSSTOT"), None),
    "trip_tank": (("TTVA", "Trip Tank", "TRIPPVT", "Trip Tank Volume"), None),
    "mud_density_in": (("MDIA", "MDI", "Mud Density In", "Mud Weight In", "MWIN", "Mud Weight", "MW"), None),
    "mud_density_out": (("MDOA", "MDO", "Mud Density Out", "Mud Weight Out", "MWOUT"), None),
    "mud_temperature_in": (("MTIA", "MTI", "Mud Temperature In", "temp_in", "MTIN", "Temperature In"), None),
    "mud_temperature_out": (("MTOA", "MTO", "Mud Temperature Out", "temp_out", "MTOUT", "Temperature Out"),
                            None),
    "pump_rate": (("SPMT", "Total SPM", "STRATESUM"), "1/min"),
    "gamma_ray": (("GR", "GAMMA", "Gamma Ray", "USROP Gamma", "GRC"), "gAPI"),
    "bit_diameter": (("BS", "Bit Size", "Bit Diameter", "Diameter"), None),
    "heave": (("HEAVE", "Rig Heave"), None),
    "rig_activity_code": (("RigActivityCode", "ACTC"), "unitless"),
}


def name_key(text: str) -> str:
    """A name compared case- and punctuation-blind: 'Weight on Bit' -> 'weightonbit'."""
    return re.sub(r"[^a-z0-9]", "", text.lower())


_NAMES: dict[str, tuple[str, int]] = {}
for _channel, (_names, _) in _VOCABULARY.items():
    for _rank, _name in enumerate(_names):
        assert name_key(_name) not in _NAMES, _name
        _NAMES[name_key(_name)] = (_channel, _rank)

# Unit spellings of headers that pint does not read (upper-cased, punctuation kept).
_HEADER_UNITS = {"KNM": "kN.m", "NM": "N.m", "FTLBF": "ft.lbf", "KFTLBF": "kft.lbf", "KLBFT": "kft.lbf",
                 "FPH": "ft/h", "FTH": "ft/h", "MH": "m/h", "MHR": "m/h", "LPM": "L/min", "KLBS": "klbf",
                 "KLB": "klbf", "SPM": "1/min", "API": "gAPI", "GAPI": "gAPI", "M3MIN": "m3/min"}
_TEMPERATURE_UNITS = {"F": "degF", "C": "degC", "DEGF": "degF", "DEGC": "degC", "K": "K"}
# A field unit to show in a suggested map line (the user puts the column's real unit).
_EXAMPLE_UNITS = {"rop": "m/h", "wob": "klbf", "hook_load": "klbf", "surface_torque": "kN.m", "rotary_speed": "rpm",
                  "standpipe_pressure": "psi", "flow_in": "gpm", "flow_out": "gpm", "mud_density_in": "sg",
                  "mud_density_out": "sg", "bit_diameter": "in"}


def mapping_hint(header: str, channel: str) -> str:
    """A map-file line for `header`, with a unit to replace by the column's real one."""
    unit = _EXAMPLE_UNITS.get(channel, CHANNELS[channel].unit)
    return f"{mapping_line(header, channel, unit)} (with the column's real unit)"


@dataclass(frozen=True)
class ColumnMatch:
    """A source column recognised as `channel` (canonical, or "time" for a time index) in `unit`
    (the source symbol; '' for time); `how`: "name", "name (implied unit)" or "channel map"
    (a preset's columns too); a time column's strptime `time_format` (None: ISO 8601) and
    `time_zone`."""

    column: str
    channel: str
    unit: str
    how: str
    time_format: str | None = None
    time_zone: str | None = None


@dataclass(frozen=True)
class HeaderMatch:
    """The columns recognised (column -> ColumnMatch) and the others with the reason."""

    matched: dict[str, ColumnMatch]
    unmapped: dict[str, str]


def _unit_for(text: str, channel: str) -> str | None:
    """The unit symbol `text` as understood for `channel`, or None if it is not one of its units."""
    key = text.strip().upper()
    if CHANNELS[channel].unit == "degC":
        text = _TEMPERATURE_UNITS.get(key, text)
    text = _HEADER_UNITS.get(re.sub(r"[^A-Z0-9/]", "", key), text).strip()
    try:
        channel_conversion(text, channel, "")
    except ValueError:
        return None
    return text


def _splits(header: str) -> list[tuple[str, str | None]]:
    """(name, unit text) readings of a header, unit-bearing ones first, then the whole name."""
    text = header.strip()
    out = []
    bracket = re.fullmatch(r"(.*?)\s*[(\[]\s*([^()\[\]]*?)\s*[)\]]", text)
    if bracket:
        out.append((bracket[1], bracket[2]))
    if " " in text:
        out.append(tuple(text.rsplit(None, 1)))
    parts = text.split("_")
    if len(parts) >= 3:
        out.append(("_".join(parts[:-2]), "/".join(parts[-2:])))
    if len(parts) >= 2:
        out.append(("_".join(parts[:-1]), parts[-1]))
    return out + [(text, None)]


def _time_zone(text: str) -> str | None:
    try:
        zoneinfo.ZoneInfo(text.strip())
    except (zoneinfo.ZoneInfoNotFoundError, ValueError):
        return None
    return text.strip()


def _recognise(header: str, where: str) -> tuple[ColumnMatch, int] | None:
    """The header's channel, unit and name rank, None if its name is unknown; ValueError when
    the name is known but no unit can be had from the header or the name."""
    bad_unit = None
    for name, unit in _splits(header):
        known = _NAMES.get(name_key(name))
        if known is None:
            continue
        channel, rank = known
        if channel == TIME:
            zone = None if unit is None else _time_zone(unit)
            if unit is None or zone:
                return ColumnMatch(header, TIME, "", "name", time_zone=zone), rank
            continue
        if unit is None:
            implied = _VOCABULARY[channel][1]
            if implied:
                return ColumnMatch(header, channel, implied, "name (implied unit)"), rank
            raise ValueError(f"{where}: column {header!r} looks like {channel} but its header gives no unit; "
                             f"add a line to a --channels map file: {mapping_hint(header, channel)}")
        symbol = _unit_for(unit, channel)
        if symbol is not None:
            return ColumnMatch(header, channel, symbol, "name"), rank
        bad_unit = bad_unit or (channel, unit)
    if bad_unit is None:
        return None
    channel, unit = bad_unit
    raise ValueError(f"{where}: column {header!r}: unit {unit!r} is not a unit of {channel} "
                     f"({CHANNELS[channel].unit}); add a line to a --channels map file: {mapping_hint(header, channel)}")


def _mapped(header: str, entry: MapEntry, where: str) -> ColumnMatch:
    """A column as the user's map says."""
    if entry.channel == TIME:
        return ColumnMatch(header, TIME, "", "channel map", entry.time_format, entry.time_zone)
    if entry.unit is not None:
        symbol = _unit_for(entry.unit, entry.channel)
        if symbol is None:
            raise ValueError(f"{where}: channel map gives column {header!r} unit {entry.unit!r}, not a unit of "
                             f"{entry.channel} ({CHANNELS[entry.channel].unit}); fix that line of the map")
        return ColumnMatch(header, entry.channel, symbol, "channel map")
    found = _recognise(header, where) if name_key(header) else None
    if found is None or found[0].channel != entry.channel:
        for _, unit in _splits(header):
            symbol = None if unit is None else _unit_for(unit, entry.channel)
            if symbol:
                return ColumnMatch(header, entry.channel, symbol, "channel map")
        raise ValueError(f"{where}: channel map maps column {header!r} to {entry.channel} without a unit and "
                         f"the header gives none; write {mapping_hint(header, entry.channel)}")
    return ColumnMatch(header, entry.channel, found[0].unit, "channel map")


def match_header(header: Sequence[str], where: str, channel_map: Mapping[str, MapEntry] | None = None
                 ) -> HeaderMatch:
    """Recognise every column of a CSV header (`where` names the file in errors). A channel
    recognised in several columns is taken from the map, else from the earliest name of the
    vocabulary; the others are unmapped with the reason. Two columns of that earliest name
    (`WOB (kN)`, `WOB (klbf)`) are refused: which one is meant cannot be told."""
    channel_map = channel_map or {}
    seen: dict[str, str] = {}
    for i, name in enumerate(header):
        if i == 0 and not name.strip():
            continue
        if name.strip().lower() in seen:
            raise ValueError(f"{where}: column {name!r} appears twice in the header (also as "
                             f"{seen[name.strip().lower()]!r}); rename one of them so that each column has one name")
        seen[name.strip().lower()] = name
    candidates: dict[str, list[tuple[tuple[int, int, int], ColumnMatch]]] = {}
    unmapped: dict[str, str] = {}
    for i, name in enumerate(header):
        entry = channel_map.get(name)
        if entry is not None and entry.channel is None:
            unmapped[name] = "ignored by the channel map"
            continue
        if entry is not None:
            match, priority = _mapped(name, entry, where), (0, 0, i)
        elif not name.strip():
            unmapped[name] = "unnamed column (a row number)" if i == 0 else "unnamed column"
            continue
        else:
            found = _recognise(name, where)
            if found is None:
                unmapped[name] = "name not recognised"
                continue
            match, priority = found[0], (1, found[1], i)
        candidates.setdefault(match.channel, []).append((priority, match))
    matched = {}
    for ch, options in candidates.items():
        options.sort(key=lambda pm: pm[0])
        if len(options) > 1 and options[1][0][0] == 0:
            raise ValueError(f"{where}: columns {options[0][1].column!r} and {options[1][1].column!r} both map to "
                             f"{ch} in the channel map or preset; map only one of them")
        named = [m for p, m in options if p[0] == 1 and p[1] == options[0][0][1]]
        if options[0][0][0] == 1 and len(named) > 1:
            raise ValueError(f"{where}: column {named[1].column!r} gives {ch} under the same name as "
                             f"{named[0].column!r}; keep one of them, or say which one to read in a --channels "
                             f"map file: {mapping_hint(named[0].column, ch)}")
        matched[options[0][1].column] = options[0][1]
        unmapped.update({m.column: f"{ch} is taken from {options[0][1].column!r}" for _, m in options[1:]})
    return HeaderMatch({h: matched[h] for h in header if h in matched},
                       {h: unmapped[h] for h in header if h in unmapped})
