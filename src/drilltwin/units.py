"""Units at the edge, SI inside: parse field-unit quantities to SI floats and back.

A physical input is either a number, taken as already SI, or a string with a unit
("6.5 in", "19.5 lbf/ft", "150 kN", "120 rpm", "10 ppg", "20 t"). pint does the
conversion; oilfield units it lacks are defined here (ppg = lb/US gal, gpm = US gal/min,
sg = g/cm³; rpm = rev/min and tf = tonne-force come with pint).

Where a weight is expected (force, linear weight, pressure gradient) a mass-based unit
means its weight under standard gravity g0 = 9.80665 m/s²: "20 t" is 20 tonne-force =
196 133 N, "91 lb/ft" and "91 lbf/ft" are the same nominal weight, "9 ppg" as a pore-pressure
gradient is the hydrostatic gradient of a 9 ppg fluid. Linear weights are kept in SI as
linear mass [kg/m], which is what the drill-string model needs.

Caveat: pint treats radians as dimensionless, so "1 Hz" converts to 1 rad/s; write
angular speeds in rad/s or rpm.
"""

from __future__ import annotations

import functools
import math
import re
import tokenize
from dataclasses import dataclass

import pint

__all__ = ["KINDS", "QuantityError", "UnitKind", "parse_quantity", "to_unit"]


@dataclass(frozen=True)
class UnitKind:
    """A physical kind of input: its SI unit, the field units usually met, and whether a
    mass-based unit stands for its weight under standard gravity."""

    name: str
    si: str
    examples: str
    weight: bool = False

    @property
    def label(self) -> str:
        """The kind with its article, e.g. 'an angular speed'."""
        words = self.name.replace("_", " ")
        return f"{'an' if words[0] in 'aeiou' else 'a'} {words}"


KINDS: dict[str, UnitKind] = {k.name: k for k in (
    UnitKind("length", "m", "m, ft, in"),
    UnitKind("force", "N", "N, kN, lbf, klbf, t (tonne-force)", weight=True),
    UnitKind("pressure", "Pa", "Pa, MPa, GPa, psi, ksi, bar"),
    UnitKind("pressure_gradient", "Pa/m", "Pa/m, kPa/m, psi/ft, ppg (equivalent density)", weight=True),
    UnitKind("angular_speed", "rad/s", "rad/s, rpm"),
    UnitKind("density", "kg/m**3", "kg/m3, g/cm3, sg, ppg"),
    UnitKind("linear_weight", "kg/m", "kg/m, lb/ft, lbf/ft", weight=True),
    UnitKind("viscosity", "Pa*s", "Pa*s, cP"),
    UnitKind("torque", "N*m", "N*m, kN*m, ft*lbf"),
    UnitKind("time", "s", "s, ms, min, h"),
    UnitKind("speed", "m/s", "m/s, m/h, ft/h"),
    UnitKind("flow_rate", "m**3/s", "m3/s, L/min, gpm"),
    UnitKind("force_rate", "N/s", "N/s, kN/s, klbf/s, t/s (tonne-force per second)", weight=True),
    UnitKind("angular_acceleration", "rad/s**2", "rad/s^2, rpm/s"),
)}


class QuantityError(ValueError):
    """A physical input that cannot be used: names the field, the value given and why."""

    def __init__(self, field: str, value: object, reason: str):
        self.field, self.value, self.reason = field, value, reason
        super().__init__(f"{field} = {value!r}: {reason}")


def _preprocess(text: str) -> str:
    """Accept common oilfield spellings: lbf/100ft2, cm3 (cm**3), ft-lbf / kN.m / kN·m."""
    text = re.sub(r"lbf\s*/\s*100\s*ft(?:\*\*2|\^2|2)", "(lbf/(100*ft**2))", text)
    text = re.sub(r"(?<![\d.A-Za-z])([A-Za-z]+)([23])\b", r"\1**\2", text)
    return re.sub(r"(?<=[A-Za-z])[-.·](?=[A-Za-z])", "*", text)


@functools.cache
def _registry() -> pint.UnitRegistry:
    ureg = pint.UnitRegistry(preprocessors=[_preprocess])
    ureg.define("ppg = pound / gallon")          # pint's gallon is the US liquid gallon
    ureg.define("gpm = gallon / minute")
    ureg.define("sg = gram / centimeter ** 3")   # specific gravity of a mud
    return ureg


def _convert(q: pint.Quantity, unit: str, weight: bool) -> float | None:
    """Magnitude of q in unit, or None if the dimensions do not match; with weight, a mass
    (or mass-based) quantity is taken as its weight under g0 and the other way round."""
    ureg = _registry()
    g0 = ureg.Quantity(1, "standard_gravity")
    for candidate in (q, q * g0, q / g0) if weight else (q,):
        try:
            return float(candidate.to(unit).magnitude)
        except pint.DimensionalityError:
            continue
    return None


def _kind_of(q: pint.Quantity) -> UnitKind | None:
    """The kind whose SI unit has the dimension of q (direct match before weight match)."""
    ureg = _registry()
    direct = [k for k in KINDS.values() if ureg.Quantity(1, k.si).dimensionality == q.dimensionality]
    return (direct or [k for k in KINDS.values() if k.weight and _convert(q, k.si, True) is not None]
            or [None])[0]


def parse_quantity(value: object, unit_kind: str, field: str) -> float:
    """Convert a number (SI) or a string with a unit to an SI float of kind unit_kind.

    unit_kind is a key of KINDS ("length", "force", ...); field names the input in errors.
    Raises QuantityError (a ValueError) naming the field, the value and what was expected,
    for an unknown unit, a wrong dimension, a string without unit, NaN or infinity.
    """
    try:
        kind = KINDS[unit_kind]
    except KeyError:
        raise ValueError(f"unit_kind = {unit_kind!r}: expected one of {', '.join(KINDS)}") from None
    expected = f"{kind.label} in {kind.examples}"
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise QuantityError(field, value, f"expected a number in {kind.si} (SI) or a string with a unit, "
                                          f"{expected}")
    if isinstance(value, str):
        if "," in value:
            raise QuantityError(field, value, "use a decimal point, not a comma")
        ureg = _registry()
        try:
            q = ureg.Quantity(value)
        except pint.UndefinedUnitError as exc:
            raise QuantityError(field, value, f"unknown unit {exc.args[0]!r}; expected {expected}") from None
        except (pint.PintError, AssertionError, ValueError, SyntaxError, TypeError, tokenize.TokenError):
            raise QuantityError(field, value, f"cannot read it as a quantity; expected {expected}") from None
        if not isinstance(q, pint.Quantity) or q.unitless:
            raise QuantityError(field, value, f"no unit given; write a bare number for SI ({kind.si}) "
                                              f"or add a unit: {expected}")
        si = _convert(q, kind.si, kind.weight)
        if si is None:
            found = _kind_of(q)
            what = found.label if found else f"of dimension {q.dimensionality}"
            raise QuantityError(field, value, f"this is {what}, expected {expected}")
    else:
        si = float(value)
    if not math.isfinite(si):
        raise QuantityError(field, value, f"not a finite number; expected {expected}")
    return si


def to_unit(value_si: float, unit: str, kind: str | None = None) -> float:
    """Express an SI value in unit, e.g. to_unit(rop_m_s, "ft/h"), to_unit(w_n, "klbf").

    The SI unit of value_si is that of the kind with unit's dimension (a linear weight in
    "lbf/ft" is read from kg/m, a force in "t" from N); pass kind to choose another,
    e.g. to_unit(g_pa_m, "ppg", kind="pressure_gradient").
    """
    ureg = _registry()
    target = ureg.Quantity(1, unit)
    found = KINDS[kind] if kind else _kind_of(target)
    if found is None:
        raise ValueError(f"unit = {unit!r}: no known physical kind has its dimension "
                         f"{target.dimensionality}")
    value = _convert(ureg.Quantity(value_si, found.si), unit, found.weight)
    if value is None:
        raise ValueError(f"unit = {unit!r}: not {found.label} unit ({found.examples})")
    return value


# Spellings pint lacks or misreads ("M" is molar, "F" farad, "S" siemens, "bbl" a 31.5-gal
# barrel), keyed by the upper-cased source unit. A cycle or stroke counts as one event ...
_UNIT_ALIASES = {
    "M": "m", "FT": "ft", "F": "ft", "MM": "mm", "IN": "in",
    "S": "s", "SEC": "s", "MIN": "min", "HR": "h",
    "M/S": "m/s", "M/H": "m/h", "M/HR": "m/h", "FT/H": "ft/h", "FT/HR": "ft/h",
    "N": "N", "KN": "kN", "LBF": "lbf", "KLBF": "klbf", "KGF": "kgf", "KKGF": "kkgf",
    "N.M": "N*m", "KN.M": "kN*m", "FT.LBF": "ft*lbf", "KFT.LBF": "kft*lbf",
    "PA": "Pa", "KPA": "kPa", "MPA": "MPa", "PSI": "psi", "BAR": "bar",
    "M3": "m**3", "L": "L", "BBL": "oil_barrel",
    "M3/S": "m**3/s", "M3/MIN": "m**3/min", "L/MIN": "L/min", "GPM": "gpm", "GALUS/MIN": "gpm",
    "BBL/MIN": "oil_barrel/min",
    "KG/M3": "kg/m**3", "G/CM3": "g/cm**3", "G/CC": "g/cm**3", "PPG": "ppg", "SG": "sg",
    "DEGC": "degC", "DEGF": "degF", "K": "K",
    "RPM": "rpm", "RAD/S": "rad/s", "1/S": "1/s", "1/MIN": "1/min", "HZ": "Hz",
    "C/S": "1/s", "C/MIN": "1/min", "SPM": "1/min",
}
# ... except for a rotary speed, where a cycle is one revolution (pint takes Hz as 1 rad/s).
_ANGULAR_ALIASES = {"C/S": "revolution/second", "C/MIN": "revolution/minute",
                    "HZ": "revolution/second", "RPS": "revolution/second"}
_DIMENSIONLESS = {"", "UNITLESS", "EUC", "NONE"}
_GAMMA_UNITS = {"GAPI", "API"}


@functools.cache
def _scaled_unit(ureg: pint.UnitRegistry, text: str) -> tuple[float, object]:
    """A unit that may carry a factor, e.g. "10 kN" (the WITS kDaN): (factor, units)."""
    q = ureg.parse_expression(text)
    if not isinstance(q, pint.Quantity):
        raise ValueError("a number, not a unit")
    return float(q.magnitude), q.units


def affine_conversion(unit: str, si_unit: str) -> tuple[float, float]:
    """(scale, offset) such that value_si = scale * value + offset, from the source `unit` to
    `si_unit`; a mass unit converts to a force (N) as its weight under g0 = 9.80665 m/s²,
    and for rad/s a cycle (c/s, Hz) is one revolution. ValueError naming the unit otherwise."""
    key = unit.strip().upper()
    if si_unit == "gAPI":
        if key in _GAMMA_UNITS:
            return 1.0, 0.0
        raise ValueError(f"unit {unit!r} is not a gamma-ray unit; expected gAPI")
    if key in _DIMENSIONLESS:
        raise ValueError(f"unit {unit!r} is dimensionless; expected a unit convertible to {si_unit}")
    text = (_ANGULAR_ALIASES.get(key) if si_unit == "rad/s" else None) or _UNIT_ALIASES.get(key, unit.strip())
    ureg = _registry()
    try:
        factor, units = _scaled_unit(ureg, text)
        at0, at1 = (_convert(ureg.Quantity(x * factor, units), si_unit, weight=si_unit == "N") for x in (0.0, 1.0))
    except (pint.PintError, AttributeError, AssertionError, SyntaxError, TypeError, ValueError,
            tokenize.TokenError):
        raise ValueError(f"unknown unit {unit!r}; expected a unit convertible to {si_unit}") from None
    if at0 is None or at1 is None:
        raise ValueError(f"unit {unit!r} cannot be converted to {si_unit}")
    return at1 - at0, at0
