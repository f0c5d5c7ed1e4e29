"""The twin's one advisory type: what the store keeps, the hub publishes, the dashboard shows
and the advisory engine's conclusions become (drilltwin.advisory.engine.Conclusion.advisory).

    a = Advisory(t, "warning", "STICK_SLIP", "raise rotary speed", 0.8, ("torque swing 6 kN·m",))
    store.add_advisory("A-1", a); hub.publish_advisory("A-1", a)
    Advisory.from_dict(json.loads(json.dumps(a.to_dict()))) == a
"""

from __future__ import annotations

import math
from dataclasses import dataclass

SEVERITIES: tuple[str, ...] = ("info", "warning", "alarm")     # increasing


def _text(field: str, value: object) -> str:
    if not isinstance(value, str) or not value.strip():
        raise ValueError(f"{field} = {value!r}: must be a non-empty string")
    return value


def _finite(field: str, value: object) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{field} = {value!r}: must be a finite number") from None
    if not math.isfinite(v) or isinstance(value, bool):
        raise ValueError(f"{field} = {value!r}: must be a finite number")
    return v


@dataclass(frozen=True)
class Advisory:
    """An advisory or alarm: time_s [s UNIX UTC]; severity, one of SEVERITIES; code, a short
    stable identifier; message, the advice; certainty [-] in [0, 1], the certainty factor of
    the rule or detector behind it; why, the facts and rules behind it (non-empty strings)."""

    time_s: float
    severity: str
    code: str
    message: str
    certainty: float
    why: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        _finite("advisory.time_s", self.time_s)
        if self.severity not in SEVERITIES:
            raise ValueError(f"advisory.severity = {self.severity!r}: must be one of {', '.join(SEVERITIES)}")
        _text("advisory.code", self.code)
        _text("advisory.message", self.message)
        if not 0.0 <= _finite("advisory.certainty", self.certainty) <= 1.0:
            raise ValueError(f"advisory.certainty = {self.certainty!r}: must be in [0, 1]")
        if isinstance(self.why, str):
            raise ValueError(f"advisory.why = {self.why!r}: must be a sequence of strings, not one string")
        object.__setattr__(self, "why", tuple(_text("advisory.why", w) for w in self.why))

    def to_dict(self) -> dict:
        """JSON-able."""
        return {"time_s": float(self.time_s), "severity": self.severity, "code": self.code, "message": self.message,
                "certainty": float(self.certainty), "why": list(self.why)}

    @classmethod
    def from_dict(cls, d: dict) -> Advisory:
        """The inverse of to_dict (extra keys, such as a hub message's "type" and "well", are ignored)."""
        missing = [k for k in ("time_s", "severity", "code", "message", "certainty") if k not in d]
        if missing:
            raise ValueError(f"advisory: missing field(s) {', '.join(missing)}")
        return cls(d["time_s"], d["severity"], d["code"], d["message"], d["certainty"], tuple(d.get("why", ())))
