"""Config base model and field types for physical quantities: a number (SI) or a string
with a unit.

Each type is defined once, through drilltwin.units.parse_quantity, and stores an SI float
within its valid range (`Bounds`, the plausible range of the quantity on a drilling rig).
The generic types (Length, Force, ...) are only bounded below: > 0, or >= 0 for the
"NonNegative" variants.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Any, get_args

from pydantic import BaseModel, BeforeValidator, ConfigDict, ValidationInfo, WithJsonSchema
from pydantic.fields import FieldInfo

from drilltwin.units import KINDS, QuantityError, parse_quantity, to_unit

__all__ = [
    "AngularAcceleration", "AngularSpeed", "BitRadius", "Bounds", "ConfigModel", "Density", "Depth", "DepthInterval",
    "Duration", "Force", "ForceRate", "FormationGradient", "HoleDiameter", "HookLoad", "Length", "LinearWeight",
    "MaterialDensity", "Modulus", "MudDensity", "NonNegativeForce", "NonNegativeHookLoad", "NonNegativeLength",
    "NonNegativePressure", "NonNegativeWob", "PlasticViscosity", "Pressure", "PressureGradient", "RockStrength",
    "RotarySpeed", "SurfaceTorque", "Time", "TimeStep", "Torque", "TubeDiameter", "TubeWeight", "Viscosity",
    "WearFlat", "Wob", "YieldPoint", "YieldStrength", "bounds_of", "quantity", "with_field_unit",
]


class ConfigModel(BaseModel):
    """Base of every config model: unknown keys, NaN and infinity are refused; instances are
    immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


@dataclass(frozen=True)
class Bounds:
    """The valid range of a quantity field: low < x (or low <= x with low_inclusive) and
    x <= high, in the SI unit of kind; unit: the field unit shown beside SI in messages."""

    kind: str
    low: float = 0.0
    low_inclusive: bool = False
    high: float = math.inf
    unit: str | None = None

    def __contains__(self, si_value: float) -> bool:
        above = si_value >= self.low if self.low_inclusive else si_value > self.low
        return above and si_value <= self.high

    def _value(self, si_value: float) -> str:
        si = f"{si_value:.6g} {KINDS[self.kind].si}"
        if self.unit is None or si_value == 0:
            return si
        return f"{si} ({to_unit(si_value, self.unit, self.kind):.6g} {self.unit})"

    def text(self) -> str:
        """The range for messages, e.g. '>= 0.0762 m (3 in) and <= 0.9144 m (36 in)'."""
        low = f"{'>=' if self.low_inclusive else '>'} {self._value(self.low)}"
        return low if math.isinf(self.high) else f"{low} and <= {self._value(self.high)}"


def quantity(kind: str, *, allow_zero: bool = False, low: float | None = None, high: float = math.inf,
             unit: str | None = None) -> Any:
    """An annotated float field of the given units kind within Bounds: > 0 (>= 0 with allow_zero),
    or >= low when low is given, and <= high [SI]; unit: the field unit shown in messages."""
    bounds = Bounds(kind, 0.0, allow_zero, high, unit) if low is None else Bounds(kind, low, True, high, unit)
    si = KINDS[kind].si

    def validate(value: object, info: ValidationInfo) -> float:
        field = info.field_name or kind
        try:
            si_value = parse_quantity(value, kind, field)
        except QuantityError as exc:
            raise QuantityError(field, value, f"{exc.reason}; valid range {bounds.text()}") from None
        if si_value not in bounds:
            where = f"{si_value:.6g} {si} is out of range" if isinstance(value, str) else "out of range"
            raise QuantityError(field, value, f"{where}; valid range {bounds.text()}")
        return si_value + 0.0  # -0.0 as 0.0

    number: dict[str, Any] = {"type": "number", "minimum" if bounds.low_inclusive else "exclusiveMinimum": bounds.low}
    if not math.isinf(high):
        number["maximum"] = high
    schema = {"anyOf": [number, {"type": "string", "description": f"{KINDS[kind].label} with a unit"}]}
    return Annotated[float, BeforeValidator(validate), WithJsonSchema(schema), bounds]


def bounds_of(field: FieldInfo | Any) -> Bounds | None:
    """The Bounds of a quantity field (its FieldInfo) or annotation, also inside X | None and
    list[X]; None for a field that is not a quantity."""
    own = field.metadata if isinstance(field, FieldInfo) else getattr(field, "__metadata__", ())
    inner = get_args(field.annotation if isinstance(field, FieldInfo) else field)
    return next((b for b in (*own, *map(bounds_of, inner)) if isinstance(b, Bounds)), None)


def with_field_unit(value_si: float, si: str, field_unit: str) -> str:
    """An SI value with its field-unit equivalent for messages, e.g. '0.127 m (5 in)'."""
    return f"{value_si:.6g} {si} ({to_unit(value_si, field_unit):.6g} {field_unit})"


Length = quantity("length")
NonNegativeLength = quantity("length", allow_zero=True)
Force = quantity("force")
NonNegativeForce = quantity("force", allow_zero=True)
ForceRate = quantity("force_rate")
Pressure = quantity("pressure")
NonNegativePressure = quantity("pressure", allow_zero=True)
PressureGradient = quantity("pressure_gradient")
AngularSpeed = quantity("angular_speed")
AngularAcceleration = quantity("angular_acceleration")
Density = quantity("density")
LinearWeight = quantity("linear_weight")
Viscosity = quantity("viscosity")
Torque = quantity("torque")
Time = quantity("time")

# Bounded types: the plausible range of each quantity on a drilling rig (SI; field unit in messages).
IN = 0.0254
"""One inch [m]."""
SG_GRADIENT = 1000.0 * 9.80665
"""The pressure gradient of a 1 sg fluid [Pa/m]."""
MAX_DEPTH_M = 15_000.0
"""Deepest depth of a config [m] (the deepest wells reach about 12 km)."""

Depth = quantity("length", allow_zero=True, high=MAX_DEPTH_M, unit="ft")
"""A depth from surface (measured or vertical), 0 to 15 km [m]."""
DepthInterval = quantity("length", high=MAX_DEPTH_M, unit="ft")
"""A depth or a length along the hole, > 0 and <= 15 km [m]."""
HoleDiameter = quantity("length", low=3 * IN, high=36 * IN, unit="in")
"""A hole, bit or casing-bore diameter, 3 to 36 in [m]."""
BitRadius = quantity("length", high=18 * IN, unit="in")
"""A bit radius, > 0 and <= 18 in (the bit's own check asks for a diameter of at least 3 in) [m]."""
WearFlat = quantity("length", allow_zero=True, high=0.1, unit="mm")
"""A bit's total wear-flat length, 0 to 100 mm [m]."""
TubeDiameter = quantity("length", low=0.5 * IN, high=30 * IN, unit="in")
"""A tubular's outer or inner diameter, 0.5 to 30 in [m]."""
TubeWeight = quantity("linear_weight", low=1.0, high=1000.0, unit="lb/ft")
"""A tubular's nominal weight as linear mass, 1 to 1000 kg/m [kg/m]."""
Modulus = quantity("pressure", low=1e9, high=500e9, unit="GPa")
"""An elastic modulus (Young's or shear), 1 to 500 GPa [Pa]."""
YieldStrength = quantity("pressure", low=100e6, high=2000e6, unit="ksi")
"""A steel's minimum yield strength, 100 to 2000 MPa [Pa]."""
MaterialDensity = quantity("density", low=1000.0, high=20000.0)
"""A tubular material's density, 1000 to 20000 kg/m³ [kg/m³]."""
MudDensity = quantity("density", low=800.0, high=2600.0, unit="sg")
"""A drilling fluid's density, 0.8 to 2.6 sg [kg/m³]."""
PlasticViscosity = quantity("viscosity", low=0.5e-3, high=0.2, unit="cP")
"""A Bingham plastic viscosity, 0.5 to 200 cP [Pa·s]."""
YieldPoint = quantity("pressure", allow_zero=True, high=50.0)
"""A Bingham yield point, 0 to 50 Pa (about 100 lbf/100ft²) [Pa]."""
RockStrength = quantity("pressure", low=0.1e6, high=2000e6, unit="MPa")
"""A rock strength or specific energy, 0.1 to 2000 MPa [Pa]."""
FormationGradient = quantity("pressure_gradient", low=0.5 * SG_GRADIENT, high=3.0 * SG_GRADIENT, unit="sg")
"""A pore or fracture pressure gradient, 0.5 to 3 sg equivalent density [Pa/m]."""
Wob = quantity("force", high=1e6, unit="kN")
"""A weight on bit, > 0 and <= 1000 kN [N]."""
NonNegativeWob = quantity("force", allow_zero=True, high=1e6, unit="kN")
"""A weight on bit, 0 to 1000 kN [N]."""
HookLoad = quantity("force", high=20e6, unit="t")
"""A hook load, > 0 and <= 20 MN (about 2000 t) [N]."""
NonNegativeHookLoad = quantity("force", allow_zero=True, high=20e6, unit="t")
"""A part of the hook load, 0 to 20 MN [N]."""
RotarySpeed = quantity("angular_speed", high=400 * math.pi / 30, unit="rpm")
"""A surface rotary speed, > 0 and <= 400 rpm [rad/s]."""
SurfaceTorque = quantity("torque", high=200e3, unit="kN*m")
"""A surface torque, > 0 and <= 200 kN·m [N·m]."""
Duration = quantity("time", high=1e7, unit="h")
"""A run, bit-life or trip time, > 0 and <= 1e7 s (about 116 days) [s]."""
TimeStep = quantity("time", low=1e-5, high=10.0, unit="ms")
"""An integration step, 1e-5 to 10 s [s]."""
