"""Config base model and field types for physical quantities: a number (SI) or a string
with a unit.

Each type is defined once, through drilltwin.units.parse_quantity, and stores an SI float.
Every quantity in a config is positive; the "NonNegative" variants also admit zero.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, ValidationInfo, WithJsonSchema

from drilltwin.units import KINDS, QuantityError, parse_quantity, to_unit

__all__ = [
    "AngularAcceleration", "AngularSpeed", "ConfigModel", "Density", "Force", "ForceRate", "Length",
    "LinearWeight", "NonNegativeForce", "NonNegativeLength", "NonNegativePressure", "Pressure", "PressureGradient", "Time",
    "Torque", "Viscosity", "quantity", "with_field_unit",
]


class ConfigModel(BaseModel):
    """Base of every config model: unknown keys, NaN and infinity are refused; instances are
    immutable."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def quantity(kind: str, *, allow_zero: bool = False) -> Any:
    """An annotated float field of the given units kind, > 0 (or >= 0 with allow_zero)."""
    si = KINDS[kind].si
    bound = ">= 0" if allow_zero else "> 0"

    def validate(value: object, info: ValidationInfo) -> float:
        field = info.field_name or kind
        try:
            si_value = parse_quantity(value, kind, field)
        except QuantityError as exc:
            raise QuantityError(field, value, f"{exc.reason}; valid range {bound} {si}") from None
        if si_value < 0 or (si_value == 0 and not allow_zero):
            where = f"{si_value:.6g} {si} is out of range" if isinstance(value, str) else "out of range"
            raise QuantityError(field, value, f"{where}; valid range {bound} {si}")
        return si_value

    schema = {"anyOf": [{"type": "number", "minimum" if allow_zero else "exclusiveMinimum": 0},
                        {"type": "string", "description": f"{KINDS[kind].label} with a unit"}]}
    return Annotated[float, BeforeValidator(validate), WithJsonSchema(schema)]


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
