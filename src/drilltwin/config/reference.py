"""A Markdown reference of a config model's fields: path, unit, valid range, default and meaning,
generated from the pydantic models (the types' Bounds, the Field constraints and descriptions),
so that it cannot drift from what the loader checks. scripts/config_reference.py writes
docs/config_reference.md with it."""

from __future__ import annotations

import enum
import re
import types
import typing
from collections.abc import Iterator

import annotated_types
from pydantic import BaseModel
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

from drilltwin.config.types import Bounds, bounds_of
from drilltwin.units import KINDS

__all__ = ["model_table"]

HEADER = "| Field | Unit | Valid range | Default | Meaning |\n|---|---|---|---|---|"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _without_none(annotation: typing.Any) -> tuple[typing.Any, bool]:
    """(annotation without None, whether None was allowed)."""
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(annotation) if a is not type(None)]
        if len(args) < len(typing.get_args(annotation)):
            return (args[0] if len(args) == 1 else typing.Union[tuple(args)]), True
    return annotation, False


def _models(annotation: typing.Any) -> list[type[BaseModel]]:
    """The models an annotation holds (a model, a list or dict of models, a union of models)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [m for arg in typing.get_args(annotation) for m in _models(arg)]


def _number_range(metadata: list, integer: bool) -> str:
    signs = {annotated_types.Gt: ">", annotated_types.Ge: ">=", annotated_types.Lt: "<", annotated_types.Le: "<="}
    parts = [f"{signs[type(m)]} {getattr(m, next(iter(m.__dataclass_fields__))):g}"
             for m in metadata if type(m) in signs]
    return " and ".join(parts) + (", an integer" if integer else "")


def _length_range(metadata: list, what: str) -> str:
    low = next((m.min_length for m in metadata if isinstance(m, annotated_types.MinLen)), 0)
    high = next((m.max_length for m in metadata if isinstance(m, annotated_types.MaxLen)), None)
    return f"{low} to {high} {what}" if high is not None else f"at least {low} {what}"


def _unit_and_range(annotation: typing.Any, metadata: list, description: str) -> tuple[str, str]:
    bounds = next((m for m in metadata if isinstance(m, Bounds)), None) or bounds_of(annotation)
    origin = typing.get_origin(annotation)
    if origin is list:
        unit, item = _unit_and_range(typing.get_args(annotation)[0], [], description)
        return unit, f"{_length_range(metadata, 'items')}{f'; each {item}' if item else ''}"
    if bounds is not None:
        kind = KINDS[bounds.kind]
        return f"{kind.si} ({kind.examples})", bounds.text()
    if origin is typing.Literal:
        return "choice", ", ".join(repr(a) for a in typing.get_args(annotation))
    if isinstance(annotation, type) and issubclass(annotation, enum.Enum):
        return "choice", ", ".join(repr(m.value) for m in annotation)
    if annotation is bool:
        return "true or false", ""
    if annotation is str:
        return "text", _length_range(metadata, "characters")
    unit = re.search(r"\[([^\]]+)\]", description)
    if annotation in (int, float):
        return (unit.group(1) if unit else "-"), _number_range(metadata, annotation is int)
    return "", ""


def _default(info: FieldInfo, bounds: Bounds | None) -> str:
    if info.is_required():
        return "required"
    value = info.default
    if value is PydanticUndefined or isinstance(value, BaseModel):
        return "see below"
    if isinstance(value, enum.Enum):
        value = value.value
    if bounds is not None and value is not None:
        return f"{value:.6g} {KINDS[bounds.kind].si}"
    return "none" if value is None else repr(value)


def _doc(model: type[BaseModel]) -> str:
    return " ".join((model.__doc__ or "").strip().split("\n\n")[0].split())


def _variant(model: type[BaseModel]) -> str:
    """The tag of one model of a discriminated union: its one-value Literal field."""
    return next(repr(typing.get_args(f.annotation)[0]) for f in model.model_fields.values()
                if typing.get_origin(f.annotation) is typing.Literal and len(typing.get_args(f.annotation)) == 1)


def _rows(model: type[BaseModel], prefix: str) -> Iterator[str]:
    for name, info in model.model_fields.items():
        annotation, _ = _without_none(info.annotation)
        path = f"{prefix}{name}"
        submodels = _models(annotation)
        if submodels:
            inner = {list: "[]", dict: ".<name>"}.get(typing.get_origin(annotation), "")
            count = _length_range(info.metadata, "items") if inner == "[]" else ""
            about = info.description or (_doc(submodels[0]) if len(submodels) == 1 else "")
            yield f"| `{_cell(path + inner)}` | section | {_cell(count)} | {_default(info, None)} | {_cell(about)} |"
            for sub in submodels:
                tag = f" ({_variant(sub)})" if len(submodels) > 1 else ""
                yield from _rows(sub, f"{path}{inner}{tag}.")
            continue
        description = info.description or _doc(model)
        unit, valid = _unit_and_range(annotation, info.metadata, description)
        bounds = next((m for m in info.metadata if isinstance(m, Bounds)), None) or bounds_of(annotation)
        yield (f"| `{_cell(path)}` | {_cell(unit)} | {_cell(valid)} | {_cell(_default(info, bounds))} | "
               f"{_cell(description)} |")


def model_table(model: type[BaseModel], prefix: str = "") -> str:
    """The Markdown table of every field of model and of the sections inside it, one row each;
    field paths start with prefix (e.g. 'training.')."""
    return "\n".join([HEADER, *_rows(model, prefix)])
