"""Read WITSML 1.4.1.x `log` objects (namespace http://www.witsml.org/schemas/1series) from
files into `ChannelLog`s, streaming with `xml.etree.ElementTree.iterparse`.

Supported: time logs (indexType "date time", ISO 8601 times with a UTC offset) and depth logs
("measured depth", converted to m), increasing or decreasing; `logCurveInfo` (mnemonic, unit,
nullValue, curveDescription); `logData` with `mnemonicList`, `unitList` and comma-separated
`<data>` rows. A cell is absent when empty or equal to its curve's nullValue or the log's.
Mnemonics map to canonical channels by `drilltwin.io.logs.MNEMONICS` (or `mnemonics=`), units
to SI by pint; every `<data>` row is accounted for (see `drilltwin.io.logs`).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import numpy as np

from drilltwin.io.channel_map import MapEntry, apply_channel_map, load_channel_map
from drilltwin.io.logs import (
    ChannelLog,
    Column,
    InvalidCells,
    assemble_log,
    pick_columns,
    resolve_mnemonics,
    unit_conversion,
)

__all__ = ["NAMESPACE", "read_witsml", "read_witsml_logs"]

NAMESPACE = "http://www.witsml.org/schemas/1series"
_NS = "{" + NAMESPACE + "}"
_INDEX_KINDS = {"date time": "time", "measured depth": "depth"}
_LOG_FIELDS = {"name", "nameWell", "nameWellbore", "indexType", "indexCurve", "direction", "nullValue",
               "serviceCompany"}
_CURVE_FIELDS = {"mnemonic", "unit", "nullValue", "curveDescription"}


@dataclass
class _RawLog:
    """One `log` element as text: its fields, curves (mnemonic -> fields), data lists, rows."""

    uid: str
    fields: dict[str, str] = field(default_factory=dict)
    curves: dict[str, dict[str, str]] = field(default_factory=dict)
    mnemonic_list: str | None = None
    unit_list: str | None = None
    rows: list[str] = field(default_factory=list)


def _parse(path: Path) -> list[_RawLog]:
    """The `log` elements of a WITSML file, streamed (parsed `<data>` elements are freed)."""
    logs: list[_RawLog] = []
    stack: list[str] = []
    current: _RawLog | None = None
    curve: dict[str, str] = {}
    log_data = root = None
    try:
        for event, elem in ET.iterparse(path, events=("start", "end")):
            local = elem.tag[len(_NS):] if elem.tag.startswith(_NS) else None
            if event == "start":
                if root is None:
                    root = elem
                    if elem.tag != _NS + "logs":
                        raise ValueError(f"{path}: not a WITSML 1.4.1 log file: root element is "
                                         f"{elem.tag!r}, expected '{_NS}logs'")
                    version = elem.get("version", "")
                    if not version.startswith("1.4.1"):
                        raise ValueError(f"{path}: WITSML version {version!r}; only 1.4.1.x is supported")
                elif local == "log" and stack == ["logs"]:
                    current = _RawLog(elem.get("uid", ""))
                elif local == "logCurveInfo":
                    curve = {}
                elif local == "logData":
                    log_data = elem
                stack.append(local or "")
                continue
            stack.pop()
            parent = stack[-1] if stack else None
            text = (elem.text or "").strip()
            if current is None:
                continue
            if parent == "log" and local in _LOG_FIELDS:
                current.fields[local] = text
            elif parent == "logCurveInfo" and local in _CURVE_FIELDS:
                curve[local] = text
            elif local == "logCurveInfo":
                current.curves[curve.get("mnemonic", "")] = curve
            elif parent == "logData" and local in ("mnemonicList", "unitList"):
                attr = "mnemonic_list" if local == "mnemonicList" else "unit_list"
                if getattr(current, attr) not in (None, text):
                    raise ValueError(f"{path}: log {current.uid!r} has logData blocks with different "
                                     f"{local}s; not supported")
                setattr(current, attr, text)
            elif parent == "logData" and local == "data":
                current.rows.append(elem.text or "")
                log_data.clear()
            elif local == "log":
                logs.append(current)
                current = None
                root.clear()
    except ET.ParseError as exc:
        raise ValueError(f"{path}: not well-formed XML: {exc}") from None
    if not logs:
        raise ValueError(f"{path}: WITSML file contains no log")
    return logs


def _times(cells: Sequence[str]) -> np.ndarray:
    """UNIX seconds of ISO 8601 date-times; NaN for a cell that is not one or has no offset."""
    out = np.full(len(cells), np.nan)
    for i, cell in enumerate(cells):
        try:
            stamp = datetime.fromisoformat(cell.strip())
        except ValueError:
            continue
        if stamp.tzinfo is not None:
            out[i] = stamp.timestamp()
    return out


def _to_channel_log(raw: _RawLog, path: Path, mnemonics: Mapping[str, Sequence[str]] | None,
                    invalid_cells: InvalidCells, channel_map: Mapping[str, MapEntry],
                    collapse_repeats: bool | None) -> ChannelLog:
    name = raw.fields.get("name", raw.uid)
    where = f"{path}: log {name!r}"
    kind = _INDEX_KINDS.get(raw.fields.get("indexType", ""))
    if kind is None:
        raise ValueError(f"{where}: indexType {raw.fields.get('indexType')!r}; supported: "
                         f"{', '.join(_INDEX_KINDS)}")
    if raw.mnemonic_list is None:
        raise ValueError(f"{where}: logData has no mnemonicList")
    names = [m.strip() for m in raw.mnemonic_list.split(",")]
    units = ([u.strip() for u in raw.unit_list.split(",")] if raw.unit_list is not None
             else [raw.curves.get(m, {}).get("unit", "") for m in names])
    if len(units) != len(names):
        raise ValueError(f"{where}: unitList has {len(units)} units for {len(names)} mnemonics")
    index_name = raw.fields.get("indexCurve", "")
    if index_name not in names:
        raise ValueError(f"{where}: indexCurve {index_name!r} is not in the mnemonicList")
    direction = raw.fields.get("direction", "increasing")
    if direction not in ("increasing", "decreasing"):
        raise ValueError(f"{where}: direction {direction!r}; expected increasing or decreasing")

    mapping, unmapped = resolve_mnemonics([m for m in names if kind == "depth" or m != index_name], mnemonics,
                                          where)
    unit_of = dict(zip(names, units))
    apply_channel_map(mapping, unmapped, unit_of, channel_map, where)
    wanted = [m for m in names if m == index_name or m in mapping]
    table, wrong = pick_columns((row.split(",") for row in raw.rows), len(names),
                                [names.index(m) for m in wanted])
    text = dict(zip(wanted, table))
    log_null = raw.fields.get("nullValue", "")

    def column(mnemonic: str) -> Column:
        nulls = [v for v in (raw.curves.get(mnemonic, {}).get("nullValue", ""), log_null) if v]
        return Column.from_text(mnemonic, unit_of[mnemonic], text[mnemonic], nulls)

    if kind == "time":
        index = _times(text[index_name])
    else:
        try:
            scale, offset = unit_conversion(unit_of[index_name], "m")
        except ValueError as exc:
            raise ValueError(f"{where}: index curve {index_name!r}: {exc}") from None
        index = column(index_name).values * scale + offset
    for mnemonic in unmapped:
        about = raw.curves.get(mnemonic, {}).get("curveDescription", "")
        unmapped[mnemonic] += f" [{unit_of[mnemonic]}]" + (f" {about}" if about else "")
    metadata = {key: raw.fields[f] for key, f in (("well", "nameWell"), ("wellbore", "nameWellbore"),
                                                    ("name", "name"), ("service_company", "serviceCompany"))
                if f in raw.fields}
    return assemble_log(source=f"{path.name}:{name}", index_kind=kind, index=index,
                        columns=[column(m) for m in names if m in mapping], mapping=mapping,
                        unmapped=unmapped, index_text=text[index_name], wrong_cell_count=wrong,
                        decreasing=direction == "decreasing", invalid_cells=invalid_cells,
                        metadata={**metadata, "uid": raw.uid, "index_column": index_name},
                        collapse_repeats=kind == "depth" if collapse_repeats is None else collapse_repeats)


def read_witsml_logs(path: str | Path, *, mnemonics: Mapping[str, Sequence[str]] | None = None,
                     invalid_cells: InvalidCells = "mask", channels: str | Path | Mapping | None = None,
                     collapse_repeats: bool | None = None) -> list[ChannelLog]:
    """Every `log` in a WITSML 1.4.1.x file, in file order. `channels`, a user's channel map,
    overrides the mnemonics; forward-filled rows of a depth log are collapsed unless
    collapse_repeats=False. FileNotFoundError for a missing file; ValueError for a file that
    is not a WITSML log or a log that cannot be read."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"WITSML file not found: {path}")
    channel_map = load_channel_map(channels)
    return [_to_channel_log(raw, path, mnemonics, invalid_cells, channel_map, collapse_repeats)
            for raw in _parse(path)]


def read_witsml(path: str | Path, *, log: str | None = None,
                mnemonics: Mapping[str, Sequence[str]] | None = None,
                invalid_cells: InvalidCells = "mask", channels: str | Path | Mapping | None = None,
                collapse_repeats: bool | None = None) -> ChannelLog:
    """The one `log` of a WITSML file, or the one whose uid or name is `log` when it holds
    several (ValueError listing them otherwise); channels, collapse_repeats: as read_witsml_logs."""
    logs = read_witsml_logs(path, mnemonics=mnemonics, invalid_cells=invalid_cells, channels=channels,
                            collapse_repeats=collapse_repeats)
    if log is None and len(logs) == 1:
        return logs[0]
    chosen = [x for x in logs if log in (x.metadata.get("uid"), x.metadata.get("name"))]
    if len(chosen) != 1:
        listed = ", ".join(f"{x.metadata.get('name')!r} (uid {x.metadata.get('uid')!r})" for x in logs)
        raise ValueError(f"{path}: {'choose one with log=' if log is None else f'log={log!r} matches {len(chosen)}'}"
                         f"; logs in the file: {listed}")
    return chosen[0]
