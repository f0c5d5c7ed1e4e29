"""WITS level 0 (ASCII) ingest: frame parser, incremental decoder, encoder and channel map.

A level-0 frame is a line "&&", one data line per item -- a 4-digit code (record + item) and the
value, e.g. "0108" + "6707.1" -- and a line "!!". A `ChannelMap` (YAML, default
io/data/wits0_channels.yaml) gives each code its canonical channel (io/channels.py) and the unit
the rig sends; values come out in SI. The frame time (UNIX s, UTC) is built from the record's
date/time items.

Nothing in the input is fatal and nothing is guessed: garbage lines, unknown items, non-numeric
or out-of-range values, duplicated items, truncated frames, frames without time and frames whose
time goes backwards are counted per reason in a `ParseReport` and logged (the first of each reason
as a warning, the rest at debug level). A value is never replaced by a zero or a NaN; a rejected
line or frame simply does not reach the output, and every input line and every frame is
accounted for in the report.
"""

from __future__ import annotations

import ast
import datetime as dt
import functools
import logging
import math
import re
import time
from collections import Counter
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from importlib import resources
from itertools import islice
from pathlib import Path

import yaml

from drilltwin.io.channels import Channel, Frame, channel
from drilltwin.units import affine_conversion

__all__ = ["MAX_AHEAD_S", "MAX_CAPTURE_ROW_CHARS", "ChannelMap", "ItemSpec", "ParseReport", "Wits0Decoder",
           "channel_map_from_dict", "default_channel_map", "encode_frame", "load_channel_map", "parse_lines",
           "read_capture_lines"]

log = logging.getLogger(__name__)

START, END = "&&", "!!"
MAX_AHEAD_S = 86400.0
"""The furthest a frame time may be ahead of the clock of a live feed [s]: a day covers a rig
clock set to local time in any zone, not a date or year typed wrong (a frame stamped 2098)."""
MAX_CAPTURE_ROW_CHARS = 1 << 20
"""The longest row of a capture file [characters]; a longer one is a bad record."""
# Kinds of item; the ints index the per-frame line counts of the decoder.
VALUE, HEADER, UNMAPPED, DATE, TIME, DATETIME = range(6)
_KIND_NAMES = ("value", "header", "unmapped", "date", "time", "datetime")
_ROLES = {"well": HEADER, "datetime": DATETIME, "date": DATE, "time": TIME}


# ---------------------------------------------------------------- channel map

@dataclass(frozen=True)
class ItemSpec:
    """One WITS item: its 4-digit code, kind (VALUE, HEADER, UNMAPPED, DATE, TIME or DATETIME), and
    for a value its channel, rig unit and the conversion si = value * scale + offset (offset is
    nonzero only for temperatures)."""

    code: str
    kind: int
    channel: Channel | None = None
    unit: str | None = None
    scale: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True)
class ChannelMap:
    """Code → item for every code the parser knows; well/date/time item numbers common to all
    records; the rig clock's offset from UTC [s]."""

    items: Mapping[str, ItemSpec]
    roles: Mapping[str, str | None]
    utc_offset_s: float = 0.0

    def records(self) -> list[str]:
        """The record numbers ('01', '11', ...) that have items in the map."""
        return sorted({code[:2] for code in self.items})

    @functools.cached_property
    def _value_items(self) -> dict[tuple[str, str], ItemSpec]:
        return {(s.code[:2], s.channel.name): s for s in self.items.values() if s.kind == VALUE}

    def value_item(self, record: str, channel_name: str) -> ItemSpec:
        """The value item of `record` that carries `channel_name`; KeyError naming the valid ones."""
        try:
            return self._value_items[record, channel_name]
        except KeyError:
            valid = sorted(name for rec, name in self._value_items if rec == record)
            raise KeyError(f"channel {channel_name!r} has no item in WITS record {record!r}; "
                           f"valid: {', '.join(valid) or 'none'}") from None


def _code(value: object, field: str) -> str:
    if not (isinstance(value, str) and len(value) == 2 and value.isdigit()):
        raise ValueError(f"{field} = {value!r}: expected a 2-digit item number as a quoted string, e.g. '08'")
    return value


def _affine(unit: object, target: Channel, field: str) -> tuple[float, float]:
    """(scale, offset) with target_SI = value * scale + offset for a value in `unit`."""
    if not isinstance(unit, str) or not unit.strip():
        raise ValueError(f"{field} = {unit!r}: expected a unit string, e.g. 'm', 'kkgf', 'kN.m'")
    try:
        return affine_conversion(unit, target.unit)
    except ValueError as exc:
        raise ValueError(f"{field}: {exc} (channel {target.name})") from None


def _mapping(value: object, keys: set[str], field: str) -> Mapping:
    """value as a mapping whose keys are all in `keys` (None is an empty mapping)."""
    value = {} if value is None else value
    if not isinstance(value, Mapping):
        raise ValueError(f"{field} = {value!r}: expected a mapping with keys {', '.join(sorted(keys))}")
    unknown = sorted(str(k) for k in value if k not in keys)
    if unknown:
        raise ValueError(f"{field}: unknown key(s) {', '.join(unknown)}; valid: {', '.join(sorted(keys))}")
    return value


def channel_map_from_dict(data: Mapping, origin: str = "channel map") -> ChannelMap:
    """Validate a channel map given as nested dicts (the YAML layout) and build a ChannelMap."""
    data = _mapping(data, {"utc_offset_hours", "common", "records"}, origin)
    offset_h = data.get("utc_offset_hours", 0)
    if isinstance(offset_h, bool) or not isinstance(offset_h, (int, float)) or not -14 <= offset_h <= 14:
        raise ValueError(f"{origin}: utc_offset_hours = {offset_h!r}: expected a number of hours in [-14, 14]")
    common = _mapping(data.get("common"), {*_ROLES, "header"}, f"{origin}: common")
    roles: dict[str, str | None] = {}
    for role in _ROLES:
        value = common.get(role)
        roles[role] = None if value is None else _code(value, f"{origin}: common.{role}")
    header = [_code(v, f"{origin}: common.header") for v in common.get("header") or []]
    records = data.get("records")
    if not isinstance(records, Mapping) or not records:
        raise ValueError(f"{origin}: records = {records!r}: expected a mapping of record numbers")
    items: dict[str, ItemSpec] = {}

    def add(spec: ItemSpec, field: str) -> None:
        if spec.code in items:
            raise ValueError(f"{origin}: {field}: item {spec.code} is listed twice")
        items[spec.code] = spec

    for record, given in records.items():
        rec = _code(record, f"{origin}: records key")
        body = _mapping(given, {"title", "channels", "unmapped"}, f"{origin}: records.{rec}")
        for role, item in roles.items():
            if item is not None:
                add(ItemSpec(rec + item, _ROLES[role]), f"records.{rec} ({role})")
        for item in header:
            add(ItemSpec(rec + item, HEADER), f"records.{rec} (header)")
        seen: dict[str, str] = {}
        for key, entry in (body.get("channels") or {}).items():
            where = f"records.{rec}.channels.{key}"
            item = _code(key, f"{origin}: {where}")
            if not isinstance(entry, Mapping) or "channel" not in entry or "unit" not in entry:
                raise ValueError(f"{origin}: {where} = {entry!r}: expected {{channel: NAME, unit: UNIT}}")
            try:
                target = channel(entry["channel"])
            except KeyError as exc:
                raise ValueError(f"{origin}: {where}.channel: {exc.args[0]}") from None
            if target.name in seen:
                raise ValueError(f"{origin}: {where}: channel {target.name!r} already carried by item "
                                 f"{seen[target.name]} of record {rec}")
            seen[target.name] = item
            scale, off = _affine(entry["unit"], target, f"{origin}: {where}.unit")
            add(ItemSpec(rec + item, VALUE, target, entry["unit"], scale, off), where)
        for item in body.get("unmapped") or []:
            add(ItemSpec(rec + _code(item, f"{origin}: records.{rec}.unmapped"), UNMAPPED),
                f"records.{rec}.unmapped")
    return ChannelMap(items, roles, offset_h * 3600.0)


def load_channel_map(path: str | Path) -> ChannelMap:
    """Read and validate a channel-map YAML file (layout of io/data/wits0_channels.yaml)."""
    text = Path(path).read_text()
    return channel_map_from_dict(yaml.safe_load(text), str(path))


@functools.cache
def default_channel_map() -> ChannelMap:
    """drilltwin's default map (io/data/wits0_channels.yaml): records 01, 02, 08, 11, 12, 24."""
    source = resources.files("drilltwin.io").joinpath("data/wits0_channels.yaml")
    return channel_map_from_dict(yaml.safe_load(source.read_text()), "wits0_channels.yaml")


# ---------------------------------------------------------------- time items

_EPOCH_ORDINAL = dt.date(1970, 1, 1).toordinal()


@functools.lru_cache(maxsize=64)
def _date_s(text: str) -> float | None:
    """Seconds from 1970-01-01 to the date YYYYMMDD or YYMMDD (YY < 70 → 20YY); None if invalid or
    outside 1970-2099."""
    if not (text.isascii() and text.isdigit()) or len(text) not in (6, 8):
        return None
    if len(text) == 6:
        yy = int(text[:2])
        year, rest = (2000 + yy if yy < 70 else 1900 + yy), text[2:]
    else:
        year, rest = int(text[:4]), text[4:]
    try:
        day = dt.date(year, int(rest[:2]), int(rest[2:]))
    except ValueError:
        return None
    return (day.toordinal() - _EPOCH_ORDINAL) * 86400.0 if 1970 <= year < 2100 else None


def _time_s(text: str) -> float | None:
    """Seconds after midnight of HHMMSS (leading zeros may be missing); None if invalid."""
    if not (text.isascii() and text.isdigit()) or len(text) > 6:
        return None
    v = int(text)
    h, m, s = v // 10000, v // 100 % 100, v % 100
    return None if h > 23 or m > 59 or s > 59 else h * 3600.0 + m * 60.0 + s


def _datetime_s(text: str, utc_offset_s: float) -> float | None:
    """UNIX time of 'YYYY-MM-DD HH:MM:SS[.f][±HH:MM]' (T or space; naive means rig time); None if
    invalid or outside 1970-2099."""
    if len(text) < 19 or text[4] != "-" or text[7] != "-" or text[10] not in "T " or text[13] != ":":
        return None
    try:
        stamp = dt.datetime.fromisoformat(text)
        if stamp.tzinfo is None:
            t = stamp.replace(tzinfo=dt.UTC).timestamp() - utc_offset_s
        else:
            t = stamp.timestamp()
    except (ValueError, OverflowError, OSError):
        return None
    return t if 1970 <= stamp.year < 2100 else None


# ---------------------------------------------------------------- report

@dataclass
class ParseReport:
    """Where every input line and frame went.

    lines_accepted counts lines by kind: start/end markers, value (in emitted frames), header,
    unmapped, time items, blank. lines_rejected counts rejected lines by reason; lines of dropped
    frames that were not rejected themselves are in lines_in_dropped_frames. Every '&&' starts a
    frame that is emitted or dropped (frames_dropped, by reason) once its stream has ended.
    """

    lines: int = 0
    frames_started: int = 0
    frames: int = 0
    lines_accepted: Counter = field(default_factory=Counter)
    lines_rejected: Counter = field(default_factory=Counter)
    frames_dropped: Counter = field(default_factory=Counter)
    lines_in_dropped_frames: int = 0
    clock_resets: int = 0

    @property
    def values(self) -> int:
        """Values in emitted frames."""
        return self.lines_accepted["value"]

    def unaccounted(self) -> tuple[int, int]:
        """(lines, frames) not yet accounted for: both 0 once the stream has ended."""
        lines = (sum(self.lines_accepted.values()) + sum(self.lines_rejected.values())
                 + self.lines_in_dropped_frames)
        return self.lines - lines, self.frames_started - self.frames - sum(self.frames_dropped.values())

    def as_dict(self) -> dict:
        """Plain-dict copy for JSON and printing."""
        return {"lines": self.lines, "frames_started": self.frames_started, "frames": self.frames,
                "values": self.values, "lines_accepted": dict(self.lines_accepted),
                "lines_rejected": dict(self.lines_rejected), "frames_dropped": dict(self.frames_dropped),
                "lines_in_dropped_frames": self.lines_in_dropped_frames, "clock_resets": self.clock_resets}


# ---------------------------------------------------------------- decoder

class _Open:
    """A frame between its '&&' and its '!!'."""

    __slots__ = ("counts", "date", "datetime", "line", "poisoned", "record", "time", "time_conflict", "values")

    def __init__(self, line: int):
        self.record: str | None = None
        self.values: dict[str, float | None] = {}
        self.counts = [0] * len(_KIND_NAMES)
        self.poisoned = 0                      # channels rejected for conflicting duplicates
        self.date = self.time = self.datetime = None
        self.time_conflict = False
        self.line = line


class Wits0Decoder:
    """Incremental WITS0 decoder: feed it lines or raw bytes (split anywhere, e.g. by TCP reads),
    get Frames. One decoder keeps one ParseReport and, per record, the last emitted time, across
    feeds and across streams (`end_stream` between two connections).

    clock: called for the time of a frame that has no usable date/time items (e.g. time.time for
    a live feed); without it such frames are dropped ('no_time'). A frame whose time is before the
    record's last emitted frame is dropped ('out_of_order'), an exact repeat ('duplicate_frame');
    after `clock_reset_frames` consecutive out-of-order frames of one record its clock is taken to
    have been reset and the frame is emitted (report.clock_resets). A frame more than MAX_AHEAD_S
    ahead of `clock` is emitted (the twin quarantines it) but does not become its record's last
    time, so that the good frames after it are not dropped as out of order.
    """

    def __init__(self, channel_map: ChannelMap | None = None, *, report: ParseReport | None = None,
                 clock: Callable[[], float] | None = None, source: str = "wits0",
                 clock_reset_frames: int = 5, max_line_bytes: int = 4096):
        if clock_reset_frames < 1:
            raise ValueError(f"clock_reset_frames = {clock_reset_frames!r}: expected an integer >= 1")
        if max_line_bytes < 16:
            raise ValueError(f"max_line_bytes = {max_line_bytes!r}: expected >= 16")
        self.map = channel_map or default_channel_map()
        self.report = report if report is not None else ParseReport()
        self.clock, self.source = clock, source
        self.clock_reset_frames, self.max_line_bytes = clock_reset_frames, max_line_bytes
        self._items = {code: (s.kind, s.channel.name if s.channel else None, s.scale, s.offset,
                              s.channel.low if s.channel else 0.0, s.channel.high if s.channel else 0.0,
                              code[:2])
                       for code, s in self.map.items.items()}
        self._open: _Open | None = None
        self._pending = ""                      # bytes (latin-1) after the last newline
        self._skipping = False                  # inside an over-long line, until its newline
        self._line = 0
        self._last: dict[str, list] = {}        # record -> [time, values, consecutive out-of-order]
        self._warned: set[str] = set()

    # -- feeding

    def feed(self, data: bytes) -> list[Frame]:
        """Decode a chunk of the byte stream; a line split across chunks is joined first. A line
        longer than max_line_bytes is rejected whole ('line_too_long'), up to its newline."""
        text = data.decode("latin-1")
        if self._skipping:
            cut = text.find("\n")
            if cut < 0:
                return []
            text, self._skipping = text[cut + 1:], False
        parts = (self._pending + text).split("\n")
        self._pending = parts.pop()
        out = self.feed_lines(parts)
        if len(self._pending) > self.max_line_bytes:
            self._line += 1
            self.report.lines += 1
            self._reject("line_too_long", self._pending)
            self._pending, self._skipping = "", True
        return out

    def end_stream(self) -> list[Frame]:
        """The stream has ended (EOF, connection lost): decode the last unterminated line and drop
        a frame left open ('truncated_at_eof'). The decoder can then take a new stream."""
        out = self.feed_lines([self._pending]) if self._pending else []
        self._pending, self._skipping = "", False
        if self._open is not None:
            self._drop(self._open, "truncated_at_eof", ended=False)
            self._open = None
        return out

    def feed_lines(self, lines: Iterable[str]) -> list[Frame]:
        """Decode lines (one line each, trailing whitespace and CR/LF allowed); a line longer than
        max_line_bytes characters is rejected ('line_too_long')."""
        items, reject, out = self._items, self._reject, []
        op = self._open
        values = op.values if op else None
        record = op.record if op else None
        n = n0 = self._line
        cap = self.max_line_bytes
        for raw in lines:
            n += 1
            if len(raw) > cap:
                self._line = n
                reject("line_too_long", raw)
                continue
            line = raw.strip()
            entry = items.get(line[:4])
            if entry is not None:
                if values is None:
                    self._line = n
                    reject("outside_frame", line)
                    continue
                kind, ch, scale, offset, lo, hi, rec = entry
                if rec != record:
                    if record is None:
                        record = op.record = rec
                    else:
                        self._line = n
                        reject("wrong_record", line)
                        continue
                if kind == VALUE:
                    text = line[4:]
                    try:
                        v = float(text) * scale + offset
                    except ValueError:
                        self._line = n
                        reject("non_numeric", line)
                        continue
                    if not lo <= v <= hi or "_" in text:
                        self._line = n
                        reject("non_numeric" if "_" in text else
                               "out_of_range" if math.isfinite(v) else "not_finite", line)
                        continue
                    prev = values.setdefault(ch, v)
                    if prev is not v:
                        self._line = n
                        self._repeated(op, ch, v, prev, line)
                    continue
                if kind == HEADER or kind == UNMAPPED:
                    op.counts[kind] += 1
                else:
                    self._line = n
                    self._time_item(op, kind, line)
                continue
            self._line = n
            if line == START:
                if op is not None:
                    self._drop(op, "truncated", ended=False)
                self.report.frames_started += 1
                op = self._open = _Open(n)
                values, record = op.values, None
            elif line == END:
                if op is None:
                    reject("stray_end", line)
                    continue
                frame = self._close(op)
                if frame is not None:
                    out.append(frame)
                op = self._open = None
                values = record = None
            elif not line:
                self.report.lines_accepted["blank"] += 1
            elif op is None:
                reject("outside_frame", line)
            elif len(line) >= 4 and line[:4].isascii() and line[:4].isdigit():
                reject("unknown_item", line)
            else:
                reject("garbage", line)
        self.report.lines += n - n0
        self._line = n
        return out

    # -- bookkeeping (off the hot path)

    def _reject(self, reason: str, line: str) -> None:
        self.report.lines_rejected[reason] += 1
        self._note(reason, f"line {self._line}: {line[:60]!r}")

    def _note(self, reason: str, where: str) -> None:
        if reason in self._warned:
            log.debug("wits0 %s at %s", reason, where)
        else:
            self._warned.add(reason)
            log.warning("wits0 %s at %s (further ones are counted in the parse report)", reason, where)

    def _repeated(self, op: _Open, ch: str, v: float, prev: float | None, line: str) -> None:
        """A channel seen twice in one frame: an identical repeat is dropped; differing values are
        both rejected, since which one is right cannot be known."""
        if prev is not None and prev == v:
            self._reject("duplicate_item", line)
            return
        if prev is not None:
            op.values[ch] = None
            op.poisoned += 1
            self.report.lines_rejected["conflicting_item"] += 1      # the first occurrence
        self._reject("conflicting_item", line)

    def _time_item(self, op: _Open, kind: int, line: str) -> None:
        text = line[4:].strip()
        if kind == DATE:
            value = _date_s(text)
        elif kind == TIME:
            value = _time_s(text)
        else:
            value = _datetime_s(text, self.map.utc_offset_s)
        if value is None:
            self._reject("bad_time", line)
            return
        slot = _KIND_NAMES[kind]
        previous = getattr(op, slot)
        if previous is not None and previous != value:
            op.time_conflict = True
        setattr(op, slot, value)
        op.counts[kind] += 1

    def _frame_time(self, op: _Open) -> tuple[float | None, str]:
        if op.time_conflict:
            return None, "conflicting_time"
        t = None
        if op.date is not None and op.time is not None:
            t = op.date + op.time - self.map.utc_offset_s
        if op.datetime is not None:
            if t is not None and abs(t - op.datetime) >= 1.0:
                return None, "conflicting_time"
            t = op.datetime if t is None else t
        if t is None and self.clock is not None:
            t = float(self.clock())
        return t, "no_time"

    def _close(self, op: _Open) -> Frame | None:
        """The frame's '!!': emit it, or drop it with a reason."""
        values = op.values
        if op.poisoned:
            values = {k: v for k, v in values.items() if v is not None}
        if not values:
            return self._drop(op, "no_values", ended=True)
        t, why = self._frame_time(op)
        if t is None:
            return self._drop(op, why, ended=True)
        ahead = self.clock is not None and t > self.clock() + MAX_AHEAD_S
        last = None if ahead else self._last.get(op.record)
        if last is not None:
            if t < last[0]:
                last[2] += 1
                if last[2] < self.clock_reset_frames:
                    return self._drop(op, "out_of_order", ended=True)
                self.report.clock_resets += 1
                log.warning("wits0 record %s: clock went back %.0f s for %d frames; taking it as reset",
                            op.record, last[0] - t, last[2])
            elif t == last[0] and values == last[1]:
                return self._drop(op, "duplicate_frame", ended=True)
        if not ahead:
            self._last[op.record] = [t, dict(values), 0]
        rep = self.report
        rep.frames += 1
        acc = rep.lines_accepted
        acc["start"] += 1
        acc["end"] += 1
        acc["value"] += len(values)
        for kind in (HEADER, UNMAPPED, DATE, TIME, DATETIME):
            if op.counts[kind]:
                acc[_KIND_NAMES[kind]] += op.counts[kind]
        return Frame(t, values, f"{self.source}:{op.record}")

    def _drop(self, op: _Open, reason: str, ended: bool) -> None:
        kept = sum(1 for v in op.values.values() if v is not None)
        self.report.frames_dropped[reason] += 1
        # its '&&', its '!!' if it had one, its values, its header/unmapped/time lines
        self.report.lines_in_dropped_frames += 1 + ended + kept + sum(op.counts[HEADER:])
        self._note(reason, f"frame starting at line {op.line}")


def parse_lines(lines: Iterable[str], channel_map: ChannelMap | None = None, *,
                report: ParseReport | None = None, clock: Callable[[], float] | None = None,
                source: str = "wits0") -> Iterator[Frame]:
    """Frames (SI values, UNIX-time stamps) from a stream of WITS0 lines; the end of the iterable
    is the end of the stream. Pass a ParseReport to see where every line went."""
    decoder = Wits0Decoder(channel_map, report=report, clock=clock, source=source)
    it = iter(lines)
    while batch := list(islice(it, 4096)):
        yield from decoder.feed_lines(batch)
    yield from decoder.end_stream()


# ---------------------------------------------------------------- encoder

def _fmt(value: float) -> str:
    """15 significant digits: 0.31 stays '0.31' after SI → kkgf, and the round trip is within 1e-15."""
    return f"{value:.15g}"


def encode_frame(frame: Frame, channel_map: ChannelMap | None = None, record: str = "01", *,
                 well: str | None = None) -> str:
    """The WITS0 text of `frame` as record `record`: '&&', the well item (if `well` is given), the
    date/time items of the map, one line per value in the rig's unit, '!!'; CRLF line ends.

    The frame time must be a whole second (WITS time items have 1-s resolution); a value must be
    finite, inside its channel's range and have an item in the record, else ValueError.
    """
    cmap = channel_map or default_channel_map()
    if record not in cmap.records():
        raise ValueError(f"record = {record!r}: not in the channel map; valid: {', '.join(cmap.records())}")
    t = frame.time_s
    if not math.isfinite(t) or abs(t - round(t)) > 1e-3:
        raise ValueError(f"frame.time_s = {t!r}: WITS0 time items carry whole seconds; round the time first")
    stamp = time.gmtime(round(t) + cmap.utc_offset_s)
    lines = [START]
    roles = cmap.roles
    if well is not None:
        if roles["well"] is None or "\n" in well or "\r" in well:
            raise ValueError(f"well = {well!r}: needs a 'well' item in the map and no line breaks")
        lines.append(f"{record}{roles['well']}{well}")
    if roles["datetime"] is not None:
        lines.append(f"{record}{roles['datetime']}{time.strftime('%Y-%m-%d %H:%M:%S', stamp)}")
    if roles["date"] is not None:
        lines.append(f"{record}{roles['date']}{time.strftime('%Y%m%d', stamp)}")
    if roles["time"] is not None:
        lines.append(f"{record}{roles['time']}{time.strftime('%H%M%S', stamp)}")
    for name, v in frame.values.items():
        try:
            spec = cmap.value_item(record, name)
        except KeyError as exc:
            raise ValueError(f"frame.values[{name!r}]: {exc.args[0]}") from None
        ch = spec.channel
        if not (math.isfinite(v) and ch.low <= v <= ch.high):
            raise ValueError(f"frame.values[{name!r}] = {v!r} {ch.unit}: outside [{ch.low}, {ch.high}]")
        lines.append(spec.code + _fmt((v - spec.offset) / spec.scale))
    lines.append(END)
    return "\r\n".join(lines) + "\r\n"


# ---------------------------------------------------------------- capture files

# a capture row: a Python list of str reprs; an element is a quoted string with repr's escapes only
_ESCAPE = r"""\\(?:[\\'"tnr]|x[0-9a-fA-F]{2}|u[0-9a-fA-F]{4}|U[0-9a-fA-F]{8})"""
_STR = "|".join(rf"{q}(?:[^{q}\\\r\n]|{_ESCAPE})*{q}" for q in "'\"")
_ROW = re.compile(rf"\[\s*(?:(?:{_STR})\s*(?:,\s*(?:{_STR})\s*)*,?\s*)?\]")
_ELEMENT = re.compile(_STR)


def _capture_row(row: str) -> list[str] | None:
    """The strings of a capture row, or None if it is not a list of string literals."""
    if not _ROW.fullmatch(row):
        return None
    try:
        return [ast.literal_eval(m.group()) for m in _ELEMENT.finditer(row)]
    except (ValueError, SyntaxError):       # e.g. \U beyond U+10FFFF
        return None


def _file_rows(f) -> Iterator[str | None]:
    """The rows of a text file, None for one longer than MAX_CAPTURE_ROW_CHARS (read in pieces)."""
    while row := f.readline(MAX_CAPTURE_ROW_CHARS + 1):
        if len(row) > MAX_CAPTURE_ROW_CHARS and not row.endswith("\n"):
            while (rest := f.readline(MAX_CAPTURE_ROW_CHARS)) and not rest.endswith("\n"):
                pass
            yield None
        else:
            yield row


def read_capture_lines(path: str | Path, report: ParseReport | None = None) -> Iterator[str]:
    """The raw WITS0 line stream of a capture stored as one Python-list repr per frame, each
    followed by a frame-counter line (the layout of ../shared/data/wits0/capture_ZZ-A2.wits).

    A frame list is its raw text split at CRLF, so its trailing '' (the CRLF after '!!') is not a
    line. A row that is not a list of string literals, or longer than MAX_CAPTURE_ROW_CHARS, is
    a bad record: skipped, logged and counted in report.lines_rejected['bad_capture_row'] (and
    report.lines); it still counts as a frame for the counter. A counter that does not count the
    frames read so far raises ValueError.
    """
    frames = bad = 0
    with open(path, newline="", encoding="utf-8", errors="surrogateescape") as f:
        for number, raw in enumerate(_file_rows(f), 1):
            row = "" if raw is None else raw.strip()
            if row.isascii() and row.isdigit():
                if int(row) != frames:
                    raise ValueError(f"{path}:{number}: frame counter {row!r}, expected {frames}")
                continue
            if raw is not None and not row:
                continue
            items = None if raw is None else _capture_row(row)
            frames += 1
            if items is None:
                bad += 1
                log.log(logging.WARNING if bad == 1 else logging.DEBUG, "%s:%d: bad capture row %r (not a Python "
                        "list of strings, or over %d characters); skipped", path, number, row[:60],
                        MAX_CAPTURE_ROW_CHARS)
                if report is not None:
                    report.lines += 1
                    report.lines_rejected["bad_capture_row"] += 1
                continue
            yield from (items[:-1] if items and items[-1] == "" else items)
