"""Units at the edge, SI inside: parse field-unit quantities to SI floats and back.

A physical input is either a number, taken as already SI, or a string with a unit
("6.5 in", "19.5 lbf/ft", "150 kN", "120 rpm", "10 ppg", "20 t"). The text is read by a small
grammar (a number, unit names, products, quotients and powers up to 3, at most
MAX_QUANTITY_CHARS characters), never evaluated, so no input can hang; pint does the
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

__all__ = ["KINDS", "MAX_POWER", "MAX_QUANTITY_CHARS", "QuantityError", "UnitKind", "convert", "parse_quantity",
           "to_unit"]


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
        super().__init__(f"{field} = {shown(value)}: {reason}")


MAX_QUANTITY_CHARS = 80
"""Longest quantity or unit text read [characters] (the longest spelling in use has 15)."""
MAX_POWER = 3
"""Largest power of a unit ("m**3", "rad/s^2", "ft2"): a small integer, |n| <= MAX_POWER."""


def shown(value: object, limit: int = MAX_QUANTITY_CHARS) -> str:
    """repr of a value for a message, cut after `limit` characters (a 400-digit number, a long
    string) with its length said."""
    try:
        text = repr(value)
    except ValueError:                  # an integer beyond Python's digit limit for str()
        return "<an integer of more than 4300 digits>"
    return text if len(text) <= limit + 20 else f"{text[:limit]}... ({len(text)} characters)"


_TOKENS = re.compile(r"""\s*(?:
      (?P<number>(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)
    | (?P<name>[^\W\d]+)(?P<suffix>[\d.]*)   # a unit name; "cm3", "ft2": a power written as a suffix
    | (?P<op>\*\*|[-+*/^()])
    )""", re.VERBOSE)
_NAMED_NUMBERS = {"inf", "infinity", "nan"}


class _Unreadable(ValueError):
    """Text outside the quantity grammar; the message says where."""


@dataclass(frozen=True)
class _Value:
    """A magnitude times a unit, as the grammar evaluates it."""

    magnitude: float
    units: pint.Unit


class _Reader:
    """Recursive descent over the grammar, tightest first:
    atom = number | name | "(" expr ")";  power = atom [("**" | "^") [sign] integer];
    group = power {power} (juxtaposed: "100ft2", "15 lbf" bind before "/");
    expr = [sign] group {("*" | "/") group}.  No evaluation of user text: only unit look-ups,
    products, quotients and powers up to MAX_POWER, so no input can hang."""

    def __init__(self, ureg: pint.UnitRegistry, text: str):
        if len(text) > MAX_QUANTITY_CHARS:
            raise _Unreadable(f"longer than {MAX_QUANTITY_CHARS} characters")
        # "ft-lbf", "kN.m", "kN·m": a product of two unit names
        text = re.sub(r"(?<=[^\W\d])[-.·](?=[^\W\d])", "*", text)
        self.ureg, self.tokens, pos, end = ureg, [], 0, len(text.rstrip())
        while pos < end:
            match = _TOKENS.match(text, pos)
            if match is None or match.end() == pos:
                raise _Unreadable(f"unexpected {text[pos:].strip()[:10]!r}")
            pos = match.end()
            if match["name"] and match["name"].lower() in _NAMED_NUMBERS and not match["suffix"]:
                self.tokens.append(("number", match["name"]))
            elif match["name"]:
                self.tokens.append(("name", match["name"]))
                if match["suffix"]:
                    if match["suffix"] not in ("2", "3"):
                        raise _Unreadable(f"unit name {match[0].strip()!r} ends in {match['suffix']!r} "
                                          "(only a power 2 or 3 may follow a name)")
                    self.tokens += [("op", "**"), ("number", match["suffix"])]
            else:
                kind = "number" if match["number"] else "op"
                self.tokens.append((kind, match[kind]))
        self.at = 0

    def read(self) -> _Value:
        value = self._expr()
        if self.at < len(self.tokens):
            raise _Unreadable(f"unexpected {self.tokens[self.at][1]!r}")
        return value

    def _peek(self) -> tuple[str, str] | None:
        return self.tokens[self.at] if self.at < len(self.tokens) else None

    def _take(self) -> tuple[str, str]:
        token = self._peek()
        if token is None:
            raise _Unreadable("it ends too early")
        self.at += 1
        return token

    def _expr(self) -> _Value:
        sign = 1.0
        if self._peek() in (("op", "-"), ("op", "+")):
            sign = -1.0 if self._take()[1] == "-" else 1.0
        value = self._group()
        value = _Value(sign * value.magnitude, value.units)
        while self._peek() in (("op", "*"), ("op", "/")):
            op, right = self._take()[1], self._group()
            if op == "*":
                value = _Value(value.magnitude * right.magnitude, value.units * right.units)
            elif right.magnitude == 0:
                raise _Unreadable("a division by zero")
            else:
                value = _Value(value.magnitude / right.magnitude, value.units / right.units)
        return value

    def _group(self) -> _Value:
        value = self._power()
        while (token := self._peek()) is not None and (token[0] != "op" or token[1] == "("):
            right = self._power()
            value = _Value(value.magnitude * right.magnitude, value.units * right.units)
        return value

    def _power(self) -> _Value:
        kind, text = self._take()
        if kind == "number":
            value = _Value(float(text), self.ureg.dimensionless)
        elif kind == "name":
            value = _Value(1.0, self.ureg.Unit(text))
        elif text == "(":
            value = self._expr()
            if self._take() != ("op", ")"):
                raise _Unreadable("a '(' is not closed")
        else:
            raise _Unreadable(f"unexpected {text!r}")
        if self._peek() not in (("op", "**"), ("op", "^")):
            return value
        self._take()
        if kind == "number":
            raise _Unreadable("a power of a number; write 1e3 for a thousand")
        sign = 1
        if self._peek() == ("op", "-"):
            self._take()
            sign = -1
        exp_kind, exp = self._take()
        if exp_kind != "number" or not exp.isdigit() or int(exp) > MAX_POWER:
            raise _Unreadable(f"power {exp!r} out of range; valid: an integer -{MAX_POWER} .. {MAX_POWER}")
        n = sign * int(exp)
        try:
            magnitude = value.magnitude ** n
        except OverflowError:
            magnitude = math.inf
        except ZeroDivisionError:
            raise _Unreadable("a division by zero") from None
        return _Value(magnitude, value.units ** n)


def _read(text: str) -> _Value:
    """text read by the grammar (_Reader); pint.UndefinedUnitError for an unknown unit name,
    _Unreadable for anything else outside the grammar."""
    ureg = _registry()
    try:
        return _Reader(ureg, text).read()
    except (_Unreadable, pint.UndefinedUnitError):
        raise
    except (pint.PintError, AssertionError, AttributeError, KeyError, SyntaxError, TypeError, ValueError,
            tokenize.TokenError) as exc:        # a name pint cannot take as a unit
        raise _Unreadable(f"not a unit ({type(exc).__name__})") from None


@functools.cache
def _registry() -> pint.UnitRegistry:
    ureg = pint.UnitRegistry()
    ureg.define("ppg = pound / gallon")          # pint's gallon is the US liquid gallon
    ureg.define("gpm = gallon / minute")
    ureg.define("sg = gram / centimeter ** 3")   # specific gravity of a mud
    return ureg


def _convert(q: pint.Quantity, unit: str, weight: bool) -> float | None:
    """Magnitude of q in unit, or None if the dimensions do not match; with weight, a mass
    (or mass-based) quantity is taken as its weight under g0 and the other way round."""
    ureg = _registry()
    g0 = ureg.Quantity(1, "standard_gravity")
    for scale in (None, g0, 1 / g0) if weight else (None,):
        try:
            return float((q if scale is None else q * scale).to(unit).magnitude)
        except (pint.DimensionalityError, pint.OffsetUnitCalculusError):   # e.g. degC times g0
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
        try:
            read = _read(value)
        except pint.UndefinedUnitError as exc:
            raise QuantityError(field, value, f"unknown unit {exc.args[0]!r}; expected {expected}") from None
        except _Unreadable as exc:
            raise QuantityError(field, value, f"cannot read it as a quantity: {exc}; expected {expected}") from None
        q = _registry().Quantity(read.magnitude, read.units)
        try:
            unitless = q.unitless
            si = None if unitless else _convert(q, kind.si, kind.weight)
            found = None if unitless or si is not None else _kind_of(q)
        except (pint.PintError, ValueError):     # an offset unit (degC) in a product: "1e degC"
            raise QuantityError(field, value, f"cannot convert it (a temperature scale in a product?); "
                                              f"expected {expected}") from None
        if unitless:
            raise QuantityError(field, value, f"no unit given; add a unit: {expected} (a config file also "
                                              f"takes a bare number, in SI: {kind.si})")
        if si is None:
            what = found.label if found else f"of dimension {q.dimensionality}"
            raise QuantityError(field, value, f"this is {what}, expected {expected}")
    else:
        try:
            si = float(value)
        except OverflowError:
            raise QuantityError(field, value, "too large a number") from None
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
    target = ureg.Quantity(1, _read(unit).units)
    found = KINDS[kind] if kind else _kind_of(target)
    if found is None:
        raise ValueError(f"unit = {unit!r}: no known physical kind has its dimension "
                         f"{target.dimensionality}")
    value = _convert(ureg.Quantity(value_si, found.si), target.units, found.weight)
    if value is None:
        raise ValueError(f"unit = {unit!r}: not {found.label} unit ({found.examples})")
    return value


def convert(value: float, unit: str, target: str) -> float:
    """value [unit] expressed in target, e.g. convert(150, "kN", "klbf"); a mass stands for its
    weight under g0 (convert(20, "t", "klbf")). ValueError if the dimensions differ."""
    source, goal = _read(unit), _read(target)
    out = _convert(_registry().Quantity(value * source.magnitude, source.units), goal.units, weight=True)
    if out is None:
        raise ValueError(f"unit = {unit!r}: cannot be expressed in {target!r}")
    return out / goal.magnitude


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
def _scaled_unit(text: str) -> tuple[float, pint.Unit]:
    """A unit that may carry a factor, e.g. "10 kN" (the WITS kDaN): (factor, units)."""
    read = _read(text)
    if _registry().Quantity(1, read.units).unitless:
        raise ValueError("a number, not a unit")
    return read.magnitude, read.units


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
        factor, units = _scaled_unit(text)
        at0, at1 = (_convert(ureg.Quantity(x * factor, units), si_unit, weight=si_unit == "N") for x in (0.0, 1.0))
    except (pint.PintError, AttributeError, AssertionError, SyntaxError, TypeError, ValueError,
            tokenize.TokenError):
        raise ValueError(f"unknown unit {unit!r}; expected a unit convertible to {si_unit}") from None
    if at0 is None or at1 is None:
        raise ValueError(f"unit {unit!r} cannot be converted to {si_unit}")
    return at1 - at0, at0
