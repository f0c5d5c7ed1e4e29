"""Read a scenario from YAML; report every problem with the file and the field path."""

from __future__ import annotations

from pathlib import Path
from typing import Any, get_args

import yaml
from pydantic import BaseModel, ValidationError
from pydantic.fields import FieldInfo

from drilltwin.config.models import Scenario
from drilltwin.units import QuantityError

__all__ = ["ConfigError", "load_scenario"]


class ConfigError(ValueError):
    """A config file that cannot be used: source is the file, problems one line per error,
    each 'field.path: what is wrong'."""

    def __init__(self, source: str, problems: list[str]):
        self.source, self.problems = source, problems
        if len(problems) == 1:
            super().__init__(f"{source}: {problems[0]}")
        else:
            super().__init__(f"{source}: {len(problems)} problems\n  " + "\n  ".join(problems))


def _path(loc: tuple[str | int, ...]) -> str:
    """('drill_string', 'sections', 1, 'id') -> 'drill_string.sections[1].id'."""
    text = ""
    for part in loc:
        text += f"[{part}]" if isinstance(part, int) else f".{part}" if text else part
    return text or "(top level)"


def _model_in(annotation: Any) -> type[BaseModel] | None:
    """The config model inside an annotation such as Formation, list[FormationLayer], X | None."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    return next((m for arg in get_args(annotation) if (m := _model_in(arg)) is not None), None)


def _field(loc: tuple[str | int, ...]) -> FieldInfo | None:
    """The Scenario field at loc, for its description (unit and valid range)."""
    model, info = Scenario, None
    for part in loc:
        if isinstance(part, int):
            continue
        if model is None or part not in model.model_fields:
            return None
        info = model.model_fields[part]
        model = _model_in(info.annotation)
    return info


def describe_error(error: dict[str, Any]) -> str:
    """One pydantic error as 'path = value: message', with the field's unit and range."""
    path = _path(error["loc"])
    cause = error.get("ctx", {}).get("error")
    if isinstance(cause, QuantityError):
        return f"{path} = {cause.value!r}: {cause.reason}"
    if cause is not None:
        return f"{path}: {cause}"
    info = _field(error["loc"])
    about = f" ({info.description})" if info is not None and info.description else ""
    if error["type"] == "missing":
        return f"{path}: required field is missing{about}"
    if error["type"] == "extra_forbidden":
        return f"{path}: unknown field"
    value = error["input"]
    shown = "" if isinstance(value, (dict, list)) else f" = {value!r}"
    return f"{path}{shown}: {error['msg']}{about}"


def read_mapping(path: str | Path) -> dict:
    """The YAML file at `path` as a mapping of scenario fields; ConfigError naming the file if it
    is not valid YAML or not a mapping."""
    source = str(path)
    try:
        data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise ConfigError(source, [f"not valid YAML: {exc}"]) from None
    if not isinstance(data, dict):
        raise ConfigError(source, [f"expected a mapping of scenario fields, got {type(data).__name__}"])
    return data


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file; ConfigError naming the file and field paths."""
    source = str(path)
    data = read_mapping(path)
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(source, [describe_error(e) for e in exc.errors()]) from exc
