"""Figures for people, in SI drilling units (kN, rpm, kN·m, m/h, MPa) or oilfield units (klbf,
ft/h, ft·lbf, psi, ppg, gpm): each figure's unit is read from its label, "mean ROP (m/h)", or
from its key's suffix, "rop_m_s", "torque_on_bit_knm". Below the command line (no cli imports);
the physics stays SI, only what is printed or written for people changes.

    figure("mean ROP (m/h)", 20.0, "field")      -> ("mean ROP (ft/h)", 65.6...)
    figure("surface_wob_n", 150e3, "field")      -> ("surface_wob_klbf", 33.7...)
"""

from __future__ import annotations

import functools
import math
import re
from collections.abc import Iterable, Mapping

from .units import convert

SYSTEMS = ("si", "field")
"""Unit systems for display: si (drilling SI: kN, rpm, kN·m, MPa, m/h) and field (oilfield)."""

# a unit in a label's trailing "(...)": (its pint spelling, the field unit's label, its pint spelling)
_LABEL_UNITS: dict[str, tuple[str, str, str]] = {
    "N": ("N", "lbf", "lbf"), "kN": ("kN", "klbf", "klbf"), "t": ("t", "klbf", "klbf"),
    "m": ("m", "ft", "ft"), "mm": ("mm", "in", "in"), "km": ("km", "ft", "ft"),
    "m/h": ("m/h", "ft/h", "ft/h"), "m/min": ("m/min", "ft/min", "ft/min"), "m/s": ("m/s", "ft/s", "ft/s"),
    "N·m": ("N*m", "ft·lbf", "ft*lbf"), "kN·m": ("kN*m", "kft·lbf", "kft*lbf"),
    "Pa": ("Pa", "psi", "psi"), "kPa": ("kPa", "psi", "psi"), "MPa": ("MPa", "psi", "psi"),
    "bar": ("bar", "psi", "psi"), "GPa": ("GPa", "ksi", "ksi"),
    "sg": ("sg", "ppg", "ppg"), "kg/m³": ("kg/m**3", "ppg", "ppg"),
    "L/min": ("L/min", "gpm", "gpm"), "m³/s": ("m**3/s", "gpm", "gpm"), "m³": ("m**3", "bbl", "oil_barrel"),
    "mm/rev": ("mm", "in/rev", "in"), "mm/blade": ("mm", "in/blade", "in"),
    "rad/s": ("rad/s", "rpm", "rpm"), "rpm": ("rpm", "rpm", "rpm"), "kN/s": ("kN/s", "klbf/s", "klbf/s"),
    "1/m": ("1/m", "1/ft", "1/ft"), "MPa·s/m": ("MPa*s/m", "psi·h/ft", "psi*h/ft"), "°C": ("degC", "°F", "degF"),
}
# a key's suffix: (its pint spelling, the field suffix, its pint spelling); None: not converted
# (it ends like a convertible one but is another quantity, e.g. a stiffness in N/m)
_KEY_SUFFIXES: dict[str, tuple[str, str, str] | None] = {
    "_n": ("N", "_klbf", "klbf"), "_kn": ("kN", "_klbf", "klbf"),
    "_m": ("m", "_ft", "ft"), "_mm": ("mm", "_in", "in"),
    "_m_s": ("m/s", "_ft_h", "ft/h"), "_m_h": ("m/h", "_ft_h", "ft/h"), "_m_min": ("m/min", "_ft_min", "ft/min"),
    "_nm": ("N*m", "_ft_lbf", "ft*lbf"), "_knm": ("kN*m", "_kft_lbf", "kft*lbf"),
    "_pa": ("Pa", "_psi", "psi"), "_kpa": ("kPa", "_psi", "psi"), "_mpa": ("MPa", "_psi", "psi"),
    "_bar": ("bar", "_psi", "psi"),
    "_kg_m3": ("kg/m**3", "_ppg", "ppg"), "_sg": ("sg", "_ppg", "ppg"),
    "_m3_s": ("m**3/s", "_gpm", "gpm"), "_l_min": ("L/min", "_gpm", "gpm"), "_lpm": ("L/min", "_gpm", "gpm"),
    "_m3": ("m**3", "_bbl", "oil_barrel"), "_m3_h": ("m**3/h", "_bbl_h", "oil_barrel/h"),
    "_rad_s": ("rad/s", "_rpm", "rpm"),
    "_mm_per_rev": ("mm", "_in_per_rev", "in"), "_mm_per_blade": ("mm", "_in_per_blade", "in"),
    "_n_s": ("N/s", "_klbf_s", "klbf/s"),
    "_pa_s_m": ("Pa*s/m", "_psi_h_ft", "psi*h/ft"), "_degc": ("degC", "_degf", "degF"),
    "_n_m": None, "_s_m": None, "_per_m": None,
}
_BY_LENGTH = sorted(_KEY_SUFFIXES, key=len, reverse=True)
_LABEL = re.compile(r"^(?P<head>.*)\((?P<unit>[^()]+)\)(?P<tail>\s*)$")


# how a message shows an SI value of each kind: (label, pint spelling) in drilling units
_MESSAGE_UNITS = {"force": ("kN", "kN"), "angular_speed": ("rpm", "rpm"), "torque": ("kN·m", "kN*m"),
                  "force_rate": ("kN/s", "kN/s"), "angular_acceleration": ("rpm/s", "rpm/s"),
                  "length": ("m", "m"), "speed": ("m/h", "m/h"), "pressure": ("MPa", "MPa")}
_SI = {"force": "N", "angular_speed": "rad/s", "torque": "N*m", "force_rate": "N/s",
       "angular_acceleration": "rad/s**2", "length": "m", "speed": "m/s", "pressure": "Pa"}


@functools.cache
def _message_factor(kind: str) -> float:
    return convert(1.0, _SI[kind], _MESSAGE_UNITS[kind][1])


def amount(value_si: float, kind: str, digits: int = 4) -> str:
    """An SI value as a message shows it, in drilling units: amount(150e3, "force") -> "150 kN",
    amount(15.0, "angular_speed") -> "143.2 rpm"; kinds: force, angular_speed, torque,
    force_rate, angular_acceleration, length, speed, pressure."""
    return f"{value_si * _message_factor(kind):.{digits}g} {_MESSAGE_UNITS[kind][0]}"


def distinct(value_si: float, bound_si: float, kind: str) -> tuple[str, str]:
    """value and bound as `amount` shows them, with the fewest digits (4 or more) that tell them
    apart, so that a limit comparison never reads "235.8 kN above 235.8 kN"."""
    for digits in range(4, 16):
        shown = amount(value_si, kind, digits), amount(bound_si, kind, digits)
        if shown[0] != shown[1]:
            return shown
    return shown


def check_system(system: str) -> str:
    """system, if it is one of SYSTEMS; ValueError naming it otherwise."""
    if system not in SYSTEMS:
        raise ValueError(f"--units = {system!r}: valid are {', '.join(SYSTEMS)}")
    return system


def _conversion(name: str) -> tuple[str, str, str] | None:
    """(new name, pint unit of the value, pint unit shown) for a label or key that field units
    change; None if the name stays."""
    label = _LABEL.match(name)
    if label is not None:
        found = _LABEL_UNITS.get(label["unit"].strip())
        if found is None:
            return None
        unit, field_label, field_unit = found
        return f"{label['head']}({field_label}){label['tail']}", unit, field_unit
    suffix = next((s for s in _BY_LENGTH if name.lower().endswith(s)), None)
    if suffix is None or _KEY_SUFFIXES[suffix] is None:
        return None
    unit, field_suffix, field_unit = _KEY_SUFFIXES[suffix]
    return name[: -len(suffix)] + field_suffix, unit, field_unit


def _number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def figure(name: str, value: object, system: str) -> tuple[str, object]:
    """(name, value) as shown in system: in field units a number (or numbers, or None: not
    known) whose label or key names a convertible unit is converted and the name changed;
    anything else (text, a label without a unit) is kept."""
    if check_system(system) == "si":
        return name, value
    found = _conversion(name)
    if found is None:
        return name, value
    new_name, unit, field_unit = found
    if value is None:
        return new_name, None
    if _number(value):
        return new_name, convert(float(value), unit, field_unit) if math.isfinite(value) else value
    if isinstance(value, (list, tuple)) and all(v is None or _number(v) for v in value):
        return new_name, [None if v is None else convert(float(v), unit, field_unit) for v in value]
    return name, value


def rows(values: Mapping[str, object], system: str) -> dict[str, object]:
    """A table's rows in system; of rows that become the same (kN and t both in klbf), the first."""
    out: dict[str, object] = {}
    for name, value in values.items():
        new_name, new_value = figure(name, value, system)
        out.setdefault(new_name, new_value)
    return out


def record(data: object, system: str) -> object:
    """A JSON-ready record in system: with field units every key with a convertible suffix is
    renamed (surface_wob_n -> surface_wob_klbf) and its numbers converted, nested alike; with
    si it is returned unchanged."""
    if check_system(system) == "si":
        return data
    if isinstance(data, Mapping):
        out = {}
        for key, value in data.items():
            new_key, new_value = figure(str(key), value, system) if not isinstance(value, Mapping) else (key, value)
            out[new_key] = record(new_value, system) if isinstance(new_value, (Mapping, list)) else new_value
        return out
    if isinstance(data, list):
        return [record(v, system) for v in data]
    return data


def columns(names: Iterable[str], system: str) -> list[tuple[str, float, float]]:
    """For CSV columns and table headers: (shown name, factor, offset) per column, value_shown =
    factor × value + offset (the offset is not 0 only for °C to °F)."""
    out = []
    for name in names:
        found = None if check_system(system) == "si" else _conversion(name)
        if found is None:
            out.append((name, 1.0, 0.0))
        else:
            offset = convert(0.0, found[1], found[2])
            out.append((found[0], convert(1.0, found[1], found[2]) - offset, offset))
    return out


def in_unit(value_si: float, si_unit: str, unit: str, system: str) -> tuple[float, str]:
    """(value, unit label): value_si [si_unit, pint spelling: "N", "Pa*s/m"] in unit, a label's
    unit ("kN", "mm", "MPa"), or with field units in its field twin ("klbf", "in", "psi");
    in_unit(150e3, "N", "kN", "field") -> (33.72, "klbf")."""
    if unit not in _LABEL_UNITS:
        raise ValueError(f"unit = {unit!r}: valid are {', '.join(_LABEL_UNITS)}")
    label, value = figure(f"({unit})", convert(value_si, si_unit, _LABEL_UNITS[unit][0]), system)
    return value, label[1:-1]


# an SI unit as the store spells it -> (field unit label, its pint spelling)
_SI_FIELD = {"N": ("klbf", "klbf"), "N*m": ("ft·lbf", "ft*lbf"), "Pa": ("psi", "psi"), "kg/m^3": ("ppg", "ppg"),
             "m": ("ft", "ft"), "m/s": ("ft/h", "ft/h"), "m^3": ("bbl", "oil_barrel"), "m^3/s": ("gpm", "gpm"),
             "rad/s": ("rpm", "rpm")}


def in_system(si_unit: str, system: str) -> tuple[str, float]:
    """(unit label, factor) to write a column held in si_unit (the store's spelling: "N",
    "m^3/s") in system: value_shown = factor × value; SI and units without a field twin (°C,
    gAPI) are kept."""
    if check_system(system) == "si" or si_unit not in _SI_FIELD:
        return si_unit, 1.0
    label, unit = _SI_FIELD[si_unit]
    return label, convert(1.0, si_unit.replace("^", "**"), unit)
