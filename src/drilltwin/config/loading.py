"""Read a scenario from YAML; report every problem with the file and the field path.

The YAML reader (`read_yaml`) refuses, as a ConfigError naming the file, what a config never
is and what would otherwise end in a traceback, a hang or a silently wrong value: a file that
cannot be read, more than MAX_FILE_BYTES, text that is not UTF-8, nesting deeper than
MAX_NESTING, more than MAX_VALUES values (aliases counted each time they are used), and a key
given twice in one mapping (YAML would keep the last one silently).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, get_args

import yaml
from pydantic import BaseModel, ValidationError
from pydantic.fields import FieldInfo
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from drilltwin.config.models import Scenario
from drilltwin.config.types import bounds_of
from drilltwin.units import QuantityError, shown

__all__ = ["ConfigError", "MAX_FILE_BYTES", "MAX_NESTING", "MAX_VALUES", "load_scenario", "read_mapping",
           "read_yaml"]

MAX_FILE_BYTES = 1_000_000
"""Largest config file read [bytes] (the shipped ones are a few kB)."""
MAX_NESTING = 20
"""Deepest nesting of mappings and lists in a config (a scenario nests five deep)."""
MAX_VALUES = 200_000
"""Most values (mapping keys and values, list items) in a config."""
SHOWN_CHARS = 60
"""Longest value repr quoted in a message [characters]; longer ones are cut."""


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


def _cut(text: str) -> str:
    return text if len(text) <= SHOWN_CHARS else f"{text[:SHOWN_CHARS - 20]}... ({len(text)} characters)"


def _shown(value: object) -> str:
    return shown(value, SHOWN_CHARS - 20)


def describe_error(error: dict[str, Any]) -> str:
    """One pydantic error as 'path = value: message', with the field's unit and range."""
    path = _path(error["loc"])
    cause = error.get("ctx", {}).get("error")
    if isinstance(cause, QuantityError):
        return f"{path} = {_shown(cause.value)}: {cause.reason}"
    if cause is not None:
        return f"{path}: {cause}"
    info = _field(error["loc"])
    bounds = None if info is None else bounds_of(info)
    about = ", ".join(([info.description] if info is not None and info.description else [])
                      + ([f"valid range {bounds.text()}"] if bounds is not None else []))
    about = f" ({about})" if about else ""
    if error["type"] == "missing":
        return f"{path}: required field is missing{about}"
    if error["type"] == "extra_forbidden":
        return f"{path}: unknown field"
    value = error["input"]
    given = "" if isinstance(value, (dict, list)) else f" = {_shown(value)}"
    return f"{path}{given}: {error['msg']}{about}"


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing nesting deeper than MAX_NESTING while it composes (its
    composer recurses once per level)."""

    def __init__(self, stream: str):
        super().__init__(stream)
        self._nesting = 0

    def compose_node(self, parent: Node | None, index: object) -> Node | None:
        self._nesting += 1
        try:
            if self._nesting > MAX_NESTING:
                mark = self.peek_event().start_mark
                raise yaml.composer.ComposerError(f"nested deeper than {MAX_NESTING} levels at line {mark.line + 1}, "
                                                  f"column {mark.column + 1}")
            return super().compose_node(parent, index)
        finally:
            self._nesting -= 1


def _key_path(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _check_nodes(root: Node) -> str | None:
    """The first problem of the composed document: a key repeated in a mapping (with its field
    path and lines), or more than MAX_VALUES values; None if there is none."""
    stack, count = [(root, "")], 0
    while stack:
        node, path = stack.pop()
        count += 1
        if count > MAX_VALUES:
            return f"more than {MAX_VALUES} values (aliases count each time they are used)"
        if isinstance(node, MappingNode):
            seen: dict[tuple[str, str], int] = {}
            for key, value in node.value:
                if not isinstance(key, ScalarNode):
                    stack += [(key, path), (value, path)]
                    continue
                line, where = key.start_mark.line + 1, _key_path(path, key.value)
                if (key.tag, key.value) in seen:
                    return (f"{_cut(where)}: given twice (lines {seen[key.tag, key.value]} and {line}); "
                            "keep one (YAML would silently use the last)")
                seen[key.tag, key.value] = line
                stack.append((value, where))
        elif isinstance(node, SequenceNode):
            stack += [(item, f"{path}[{i}]") for i, item in enumerate(node.value)]
    return None


def read_yaml(path: str | Path) -> Any:
    """The YAML document in the file at `path` (None if empty); ConfigError naming the file for
    one that cannot be read, is too large, is not UTF-8, is not valid YAML, nests too deep, has
    too many values or repeats a key (see the module docstring)."""
    source = str(path)
    try:
        with open(path, "rb") as file:
            raw = file.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ConfigError(source, [f"cannot read the file: {exc.strerror or exc}"]) from None
    if len(raw) > MAX_FILE_BYTES:
        raise ConfigError(source, [f"larger than {MAX_FILE_BYTES} bytes: not a config file"])
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(source, [f"not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start}); "
                                   "save the file as UTF-8"]) from None
    loader = data = None
    try:
        loader = _Loader(text)  # its reader refuses control characters here
        loader.name = Path(path).name
        root = loader.get_single_node()
        problem = None if root is None else _check_nodes(root)
        if root is not None and problem is None:
            data = loader.construct_document(root)
    except (yaml.YAMLError, ValueError) as exc:  # ValueError: e.g. an integer of more than 4300 digits
        problem = f"not valid YAML: {' '.join(str(exc).split())}"
    finally:
        if loader is not None:
            loader.dispose()
    if problem is not None:
        raise ConfigError(source, [problem])
    return data


def read_mapping(path: str | Path) -> dict:
    """The YAML file at `path` as a mapping of scenario fields (read_yaml); ConfigError naming
    the file if it cannot be read, is not valid YAML or is not a mapping."""
    source = str(path)
    data = read_yaml(path)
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
