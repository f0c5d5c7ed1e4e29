"""The time-series store: wells, channels with units (canonical and derived), samples indexed
by time or depth, advisories and the set-point audit log; one interface, two backends:
SQLite (embedded, the default) and PostgreSQL (many rigs writing to one server).

    store = open_store("sqlite:///twin.db")      # or "postgresql://user:pw@127.0.0.1:5432/db"
    store.add_well("15/9-F-11")
    store.append("15/9-F-11", frames)            # buffered in memory, nothing written yet
    n = store.flush()                            # one transaction: these n samples are acknowledged
    tracks = store.samples("15/9-F-11", ["wob", "rop"], start, end)
    resume_from = store.last_index("15/9-F-11", before=time.time() + 86400)

Acknowledgement: a sample is durable once the `flush()` that wrote it has returned; a crash or
kill at any moment loses no such sample, and loses buffered ones as a whole batch. SQLite runs
in WAL mode with synchronous=FULL (the WAL is fsynced at each commit); PostgreSQL commits with
synchronous_commit=on.

Schema: a narrow table samples(series_id, idx, value) with primary key (series_id, idx), where a
series is one (well, channel, index kind). Narrow, not wide (one column per channel), because
the channel set is open (derived tracks are added while drilling), sources send different and
changing subsets (an absent value stays absent instead of a NULL column), no schema change is
ever needed, and a per-channel range query is one index range scan. The cost (one row per
value) is paid back by batching: a flush is a single executemany (SQLite) or COPY (PostgreSQL).

Values are SI floats in the unit of their channel, as the track registry (io/channels.py
TRACKS) gives it: a derived track is declared with `define_channel(name)` from the registry,
and a name that is not in it is refused; indices are UNIX seconds (UTC) for "time"
and metres of measured depth for "depth". NaN, ±inf and values outside a channel's range are
refused, never stored. Writing the same (well, channel, index) again replaces the value.
"""

from __future__ import annotations

import abc
import math
import sys
from collections.abc import Iterable, Sequence
from contextlib import AbstractContextManager
from dataclasses import dataclass
from typing import Any, Literal
from urllib.parse import urlsplit, urlunsplit

import numpy as np

from .advisory import SEVERITIES, Advisory, _finite, _text
from .channels import CHANNELS, TRACKS, Frame

IndexKind = Literal["time", "depth"]
INDEX_KINDS: tuple[str, ...] = ("time", "depth")
VALID_URLS = "sqlite:///relative/path.db, sqlite:////absolute/path.db, sqlite:///:memory:, " \
             "postgresql://user[:password]@host:port/dbname"

# The tables, in SQL that both SQLite and PostgreSQL read; {id} is the backend's auto-increment
# primary key, {clustered} what makes samples a clustered (index-organised) table if it can.
# samples.series_id has no foreign key on purpose: PostgreSQL checks one per inserted row, a large
# part of the cost of a batch (benchmarks/bench_store.py, `pg_write_paths`); series rows are
# only created by the store, before their samples, and never deleted. advisories.confidence holds
# Advisory.certainty (the column keeps its first name, for databases made before); an advisory's
# `why` is in advisory_reasons, one row per reason in order.
SCHEMA = """
CREATE TABLE IF NOT EXISTS wells (
    id {id}, name TEXT NOT NULL UNIQUE, description TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS channels (
    name TEXT PRIMARY KEY, unit TEXT NOT NULL, description TEXT NOT NULL, producer TEXT,
    low DOUBLE PRECISION, high DOUBLE PRECISION);
CREATE TABLE IF NOT EXISTS series (
    id {id}, well_id BIGINT NOT NULL REFERENCES wells (id), channel TEXT NOT NULL REFERENCES channels (name),
    kind TEXT NOT NULL CHECK (kind IN ('time', 'depth')), UNIQUE (well_id, channel, kind));
CREATE TABLE IF NOT EXISTS samples (
    series_id BIGINT NOT NULL, idx DOUBLE PRECISION NOT NULL,
    value DOUBLE PRECISION NOT NULL CHECK (value BETWEEN -1.7976931348623157e308 AND 1.7976931348623157e308),
    PRIMARY KEY (series_id, idx)){clustered};
CREATE TABLE IF NOT EXISTS advisories (
    id {id}, well_id BIGINT NOT NULL REFERENCES wells (id), time_s DOUBLE PRECISION NOT NULL,
    severity TEXT NOT NULL, code TEXT NOT NULL, message TEXT NOT NULL, confidence DOUBLE PRECISION NOT NULL);
CREATE INDEX IF NOT EXISTS advisories_by_time ON advisories (well_id, time_s);
CREATE TABLE IF NOT EXISTS advisory_reasons (
    advisory_id BIGINT NOT NULL REFERENCES advisories (id), position INTEGER NOT NULL, reason TEXT NOT NULL,
    PRIMARY KEY (advisory_id, position));
CREATE TABLE IF NOT EXISTS setpoints (
    id {id}, well_id BIGINT NOT NULL REFERENCES wells (id), time_s DOUBLE PRECISION NOT NULL,
    name TEXT NOT NULL, value DOUBLE PRECISION NOT NULL, unit TEXT NOT NULL, reason TEXT NOT NULL,
    actor TEXT NOT NULL, accepted BOOLEAN NOT NULL, envelope_reason TEXT NOT NULL);
CREATE INDEX IF NOT EXISTS setpoints_by_time ON setpoints (well_id, time_s);
"""
# writing a sample again for the same (series, index) replaces its value
UPSERT_SAMPLES = "ON CONFLICT (series_id, idx) DO UPDATE SET value = excluded.value"


@dataclass(frozen=True)
class ChannelInfo:
    """A channel as the store knows it; producer is None for a measured (canonical) channel."""

    name: str
    unit: str
    description: str
    producer: str | None
    low: float
    high: float


@dataclass(frozen=True)
class Track:
    """Samples of one channel: index [s UNIX UTC, or m MD] ascending, values in `unit` (SI)."""

    channel: str
    unit: str
    index: np.ndarray
    values: np.ndarray


@dataclass(frozen=True)
class SetPointRecord:
    """One set-point request in the audit log: time [s UNIX UTC], which set point (`name`, e.g.
    "wob"), the value in `unit`, why it was asked for, by whom, and whether the safety envelope
    accepted or refused it with its reason (required when refused)."""

    time_s: float
    name: str
    value: float
    unit: str
    reason: str
    actor: str
    accepted: bool
    envelope_reason: str = ""

    def __post_init__(self):
        _finite("setpoint.time_s", self.time_s)
        _text("setpoint.name", self.name)
        _finite("setpoint.value", self.value)
        _text("setpoint.unit", self.unit)
        _text("setpoint.reason", self.reason)
        _text("setpoint.actor", self.actor)
        if not isinstance(self.accepted, bool):
            raise ValueError(f"setpoint.accepted = {self.accepted!r}: must be True or False")
        if not isinstance(self.envelope_reason, str) or (not self.accepted and not self.envelope_reason.strip()):
            raise ValueError(f"setpoint.envelope_reason = {self.envelope_reason!r}: a refused set point "
                             "needs the envelope's reason")


def _kind(index: str) -> str:
    if index not in INDEX_KINDS:
        raise ValueError(f"index = {index!r}: must be one of {', '.join(INDEX_KINDS)}")
    return index


def _bound(field: str, value: float | None, default: float) -> float:
    """A query bound: a number (±inf allowed), or default for None; NaN is refused."""
    if value is None:
        return default
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = math.nan
    if math.isnan(v):
        raise ValueError(f"{field} = {value!r}: give a number, or None for no bound")
    return v


def _limits(info: ChannelInfo) -> tuple[float, float]:
    """A channel's range as finite limits, so that `low <= v <= high` also refuses NaN and ±inf."""
    big = sys.float_info.max
    return max(info.low, -big), min(info.high, big)


def masked(url: str) -> str:
    """url with its password replaced by '***', for messages."""
    parts = urlsplit(url)
    if parts.password is None:
        return url
    netloc = parts.netloc.rsplit("@", 1)
    user = netloc[0].split(":", 1)[0]
    return urlunsplit(parts._replace(netloc=f"{user}:***@{netloc[1]}"))


class Store(AbstractContextManager, abc.ABC):
    """The store interface; the backends supply the connection, the DDL and the bulk write.

    Writes of samples are batched: `append` validates and buffers, `flush` commits. Wells must
    be added with `add_well` before use; derived channels declared with `define_channel`.
    Advisories and set-point records are committed when their call returns. Use one Store per
    thread; several processes (rigs) may share one database.
    """

    def __init__(self, conn: Any):
        self._conn = conn
        self._buffer: dict[tuple[int, float], float] = {}
        self._wells: dict[str, int] = {}
        self._series: dict[tuple[int, str, str], int] = {}
        self._channels: dict[str, ChannelInfo] = {}
        self._create_schema()
        self._register_canonical_channels()

    # -- backend hooks ---------------------------------------------------------------------
    @abc.abstractmethod
    def _create_schema(self) -> None:
        """Create the tables if they do not exist (idempotent, safe against concurrent openers)."""

    @abc.abstractmethod
    def _transaction(self) -> AbstractContextManager:
        """A context manager: one transaction, committed on normal exit, rolled back otherwise."""

    @abc.abstractmethod
    def _write_samples(self, rows: list[tuple[int, float, float]]) -> None:
        """Upsert (series_id, idx, value) rows and commit, in one transaction."""

    def _q(self, sql: str) -> str:
        """The shared SQL (qmark placeholders) in the backend's parameter style."""
        return sql

    def _rows(self, sql: str, params: Sequence[Any] = ()) -> list[tuple]:
        return self._conn.execute(self._q(sql), params).fetchall()

    def _write(self, sql: str, params: Sequence[Any] | Sequence[Sequence[Any]] = (), many: bool = False) -> None:
        with self._transaction():
            cur = self._conn.cursor()
            if many:
                cur.executemany(self._q(sql), params)
            else:
                cur.execute(self._q(sql), params)

    # -- channels ----------------------------------------------------------------------------
    def _register_canonical_channels(self) -> None:
        """Insert the canonical channels, refusing a database whose units differ from ours."""
        self._reload_channels()
        for c in CHANNELS.values():
            have = self._channels.get(c.name)
            if have is not None and (have.unit != c.unit or have.producer is not None):
                raise ValueError(f"channel {c.name!r} is stored with unit {have.unit!r} and producer "
                                 f"{have.producer!r}, but the canonical channel has unit {c.unit!r}: "
                                 "this database was written with another channel vocabulary")
        rows = [(c.name, c.unit, c.description, None, *self._range_columns(c.low, c.high)) for c in CHANNELS.values()]
        self._write("INSERT INTO channels (name, unit, description, producer, low, high) VALUES (?, ?, ?, ?, ?, ?) "
                    "ON CONFLICT (name) DO UPDATE SET description = excluded.description, low = excluded.low, "
                    "high = excluded.high", rows, many=True)
        self._reload_channels()

    @staticmethod
    def _range_columns(low: float, high: float) -> tuple[float | None, float | None]:
        return (None if math.isinf(low) else low), (None if math.isinf(high) else high)

    def _reload_channels(self) -> None:
        self._channels = {
            name: ChannelInfo(name, unit, description, producer,
                              -math.inf if low is None else low, math.inf if high is None else high)
            for name, unit, description, producer, low, high in
            self._rows("SELECT name, unit, description, producer, low, high FROM channels")}

    def _channel(self, name: str) -> ChannelInfo:
        if name not in self._channels:
            self._reload_channels()      # another process may have defined it
        try:
            return self._channels[name]
        except KeyError:
            raise KeyError(f"unknown channel {name!r}; valid: {', '.join(sorted(self._channels))} "
                           "(declare a derived channel with define_channel)") from None

    def channels(self) -> dict[str, ChannelInfo]:
        """Every channel the store knows: the canonical ones and the derived ones."""
        self._reload_channels()
        return dict(self._channels)

    def define_channel(self, name: str) -> ChannelInfo:
        """Declare the derived track `name` (MSE, HMSE, MSI, rock strength, ...) with the SI
        unit, producer, description and range that the track registry (io/channels.py TRACKS)
        gives it. ValueError for a name that is not in the registry, or is a canonical
        channel (known already); declaring it again is a no-op; a database that has it with
        another unit, producer or range (an older registry) is refused."""
        if name in CHANNELS:
            raise ValueError(f"channel name = {name!r}: is a canonical measured channel, in the store already; "
                             "define_channel declares the derived tracks")
        c = TRACKS.get(name) if isinstance(name, str) else None
        if c is None:
            derived = [n for n, t in TRACKS.items() if t.producer is not None]
            raise ValueError(f"channel name = {name!r}: not in the track registry (drilltwin.io.channels.TRACKS); "
                             f"declare a new track there. Derived tracks: {', '.join(derived)}")
        self._write("INSERT INTO channels (name, unit, description, producer, low, high) VALUES (?, ?, ?, ?, ?, ?) "
                    "ON CONFLICT (name) DO NOTHING", (name, c.unit, c.description, c.producer,
                                                      *self._range_columns(c.low, c.high)))
        self._reload_channels()
        have = self._channels[name]
        if (have.unit, have.producer, have.low, have.high) != (c.unit, c.producer, c.low, c.high):
            raise ValueError(f"channel {name!r} is already defined with unit {have.unit!r}, producer "
                             f"{have.producer!r}, range [{have.low}, {have.high}]; the track registry has unit "
                             f"{c.unit!r}, producer {c.producer!r}, range [{c.low}, {c.high}]")
        return have

    # -- wells -------------------------------------------------------------------------------
    def add_well(self, name: str, description: str = "") -> None:
        """Create the well `name` (no-op if it exists)."""
        _text("well", name)
        if not isinstance(description, str):
            raise ValueError(f"description = {description!r}: must be a string")
        self._write("INSERT INTO wells (name, description) VALUES (?, ?) ON CONFLICT (name) DO NOTHING",
                    (name, description))

    def wells(self) -> list[str]:
        return [name for (name,) in self._rows("SELECT name FROM wells ORDER BY name")]

    def _well_id(self, name: str) -> int:
        if name not in self._wells:
            found = self._rows("SELECT id FROM wells WHERE name = ?", (name,))
            if not found:
                known = self.wells()
                raise KeyError(f"unknown well {name!r}; known wells: {', '.join(map(repr, known)) or 'none'} "
                               "(create it with add_well)")
            self._wells[name] = found[0][0]
        return self._wells[name]

    def _series_id(self, well_id: int, channel: str, kind: str, create: bool) -> int | None:
        key = (well_id, channel, kind)
        if key not in self._series:
            self._channel(channel)
            if create:
                self._write("INSERT INTO series (well_id, channel, kind) VALUES (?, ?, ?) ON CONFLICT DO NOTHING", key)
            found = self._rows("SELECT id FROM series WHERE well_id = ? AND channel = ? AND kind = ?", key)
            if not found:
                return None
            self._series[key] = found[0][0]
        return self._series[key]

    # -- samples: write ----------------------------------------------------------------------
    def append(self, well: str, frames: Iterable[Frame], index: IndexKind = "time") -> int:
        """Validate frames and buffer their values for the next flush; nothing is written yet.

        Each frame's time_s is its index (s UNIX UTC, or m MD when index="depth"). All or nothing:
        on a bad value (NaN, ±inf, outside the channel's range, not a number), an unknown channel
        or a non-finite index, ValueError/KeyError names it and nothing of this call is buffered.
        Returns the number of samples now buffered.
        """
        well_id, kind = self._well_id(well), _kind(index)
        staged: dict[tuple[int, float], float] = {}
        per_channel: dict[str, tuple[int, float, float]] = {}
        for frame in frames:
            idx = _finite(f"frame index ({index})", frame.time_s)
            for name, value in frame.values.items():
                entry = per_channel.get(name)
                if entry is None:
                    sid = self._series_id(well_id, name, kind, create=True)
                    entry = per_channel[name] = (sid, *_limits(self._channels[name]))
                sid, low, high = entry
                try:
                    v = float(value)
                except (TypeError, ValueError):
                    raise ValueError(f"channel {name!r} value {value!r} at {index} {idx!r}: not a number") from None
                if not low <= v <= high:
                    info = self._channels[name]
                    why = ("NaN is never stored; leave a missing value out of Frame.values" if math.isnan(v) else
                           f"valid range is [{info.low:g}, {info.high:g}] {info.unit}, finite")
                    raise ValueError(f"channel {name!r} value {v!r} {info.unit} at {index} {idx!r}: {why}")
                staged[sid, idx] = v
        self._buffer.update(staged)
        return len(self._buffer)

    @property
    def pending(self) -> int:
        """Samples buffered and not yet flushed (not acknowledged)."""
        return len(self._buffer)

    def flush(self) -> int:
        """Write every buffered sample in one transaction and commit. Returns how many samples
        this flush wrote: they are acknowledged (durable) once it returns. A sample buffered
        twice for the same (well, channel, index) counts once, the later value wins. On a
        database error the buffer is kept, so flush may be retried."""
        if not self._buffer:
            return 0
        rows = [(sid, idx, v) for (sid, idx), v in self._buffer.items()]
        self._write_samples(rows)
        self._buffer.clear()
        return len(rows)

    # -- samples: read -----------------------------------------------------------------------
    def samples(self, well: str, channels: str | Sequence[str], start: float | None = None,
                end: float | None = None, index: IndexKind = "time") -> dict[str, Track]:
        """Stored samples of each channel with start <= index < end (None: unbounded), ascending.
        A channel with no samples in this well gives empty arrays."""
        well_id, kind = self._well_id(well), _kind(index)
        lo, hi = _bound("start", start, -math.inf), _bound("end", end, math.inf)
        out = {}
        for name in [channels] if isinstance(channels, str) else channels:
            info = self._channel(name)
            sid = self._series_id(well_id, name, kind, create=False)
            rows = [] if sid is None else self._rows(
                "SELECT idx, value FROM samples WHERE series_id = ? AND idx >= ? AND idx < ? ORDER BY idx",
                (sid, lo, hi))
            arr = np.array(rows, dtype=float).reshape(-1, 2)
            out[name] = Track(name, info.unit, arr[:, 0].copy(), arr[:, 1].copy())
        return out

    def latest(self, well: str, channels: Sequence[str] | None = None, index: IndexKind = "time",
               before: float | None = None) -> dict[str, tuple[float, float]]:
        """(index, value) of the last stored sample of each channel (all channels with samples
        when channels is None), below index `before` if given; channels without samples are
        left out."""
        well_id, kind = self._well_id(well), _kind(index)
        hi = _bound("before", before, math.inf)
        if channels is None:
            series = self._rows("SELECT channel, id FROM series WHERE well_id = ? AND kind = ? ORDER BY channel",
                                (well_id, kind))
        else:
            series = [(name, self._series_id(well_id, name, kind, create=False)) for name in channels]
        out = {}
        for name, sid in series:
            row = [] if sid is None else self._rows(
                "SELECT idx, value FROM samples WHERE series_id = ? AND idx < ? ORDER BY idx DESC LIMIT 1", (sid, hi))
            if row:
                out[name] = (float(row[0][0]), float(row[0][1]))
        return out

    def last_index(self, well: str, index: IndexKind = "time", before: float | None = None) -> float | None:
        """The largest stored index of the well, or None; with `before`, the largest below it
        (the resume point after a restart: the twin trusts no index far ahead of its clock)."""
        return max((i for i, _ in self.latest(well, index=index, before=before).values()), default=None)

    def count(self, well: str, index: IndexKind = "time") -> int:
        """Number of stored samples of the well, all channels."""
        well_id, kind = self._well_id(well), _kind(index)
        return int(self._rows("SELECT count(*) FROM samples JOIN series ON series.id = samples.series_id "
                              "WHERE series.well_id = ? AND series.kind = ?", (well_id, kind))[0][0])

    # -- advisories and the set-point audit log ----------------------------------------------
    def add_advisory(self, well: str, advisory: Advisory) -> None:
        """Store an advisory with its reasons (`why`); committed when this returns."""
        if not isinstance(advisory, Advisory):
            raise ValueError(f"advisory = {advisory!r}: must be a drilltwin.io.advisory.Advisory")
        a, well_id = advisory, self._well_id(well)
        with self._transaction():
            cur = self._conn.cursor()
            cur.execute(self._q("INSERT INTO advisories (well_id, time_s, severity, code, message, confidence) "
                                "VALUES (?, ?, ?, ?, ?, ?) RETURNING id"),
                        (well_id, float(a.time_s), a.severity, a.code, a.message, float(a.certainty)))
            advisory_id = cur.fetchone()[0]
            if a.why:
                cur.executemany(self._q("INSERT INTO advisory_reasons (advisory_id, position, reason) "
                                        "VALUES (?, ?, ?)"), [(advisory_id, i, why) for i, why in enumerate(a.why)])

    def advisories(self, well: str, start: float | None = None, end: float | None = None,
                   min_severity: str = "info") -> list[Advisory]:
        """Advisories with start <= time_s < end and severity >= min_severity, in time order."""
        if min_severity not in SEVERITIES:
            raise ValueError(f"min_severity = {min_severity!r}: must be one of {', '.join(SEVERITIES)}")
        levels = SEVERITIES[SEVERITIES.index(min_severity):]
        where = (f"WHERE a.well_id = ? AND a.time_s >= ? AND a.time_s < ? "
                 f"AND a.severity IN ({', '.join('?' * len(levels))})")
        params = (self._well_id(well), _bound("start", start, -math.inf), _bound("end", end, math.inf), *levels)
        rows = self._rows(f"SELECT a.id, a.time_s, a.severity, a.code, a.message, a.confidence FROM advisories a "
                          f"{where} ORDER BY a.time_s, a.id", params)
        why: dict[int, list[str]] = {}
        for advisory_id, reason in self._rows(
                f"SELECT r.advisory_id, r.reason FROM advisory_reasons r JOIN advisories a ON a.id = r.advisory_id "
                f"{where} ORDER BY r.advisory_id, r.position", params):
            why.setdefault(advisory_id, []).append(reason)
        return [Advisory(*row, tuple(why.get(advisory_id, ()))) for advisory_id, *row in rows]

    def log_setpoint(self, well: str, record: SetPointRecord) -> None:
        """Append a set-point request and the envelope's decision to the audit log; committed
        when this returns."""
        r = record
        self._write("INSERT INTO setpoints (well_id, time_s, name, value, unit, reason, actor, accepted, "
                    "envelope_reason) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (self._well_id(well), float(r.time_s), r.name, float(r.value), r.unit, r.reason, r.actor,
                     r.accepted, r.envelope_reason))

    def setpoint_log(self, well: str, start: float | None = None, end: float | None = None,
                     accepted: bool | None = None) -> list[SetPointRecord]:
        """Audit-log entries with start <= time_s < end, in time order; accepted=True/False keeps
        only the accepted/refused ones."""
        sql = ("SELECT time_s, name, value, unit, reason, actor, accepted, envelope_reason FROM setpoints "
               "WHERE well_id = ? AND time_s >= ? AND time_s < ?")
        params: list[Any] = [self._well_id(well), _bound("start", start, -math.inf), _bound("end", end, math.inf)]
        if accepted is not None:
            sql += " AND accepted = ?"
            params.append(bool(accepted))
        rows = self._rows(sql + " ORDER BY time_s, id", params)
        return [SetPointRecord(t, n, v, u, why, who, bool(ok), er) for t, n, v, u, why, who, ok, er in rows]

    # -- closing -----------------------------------------------------------------------------
    def close(self) -> int:
        """Flush, then close the connection. Returns the count of that last flush."""
        try:
            return self.flush()
        finally:
            self._conn.close()

    def __exit__(self, exc_type, exc, tb) -> None:
        """On normal exit flush and close; after an exception close without flushing (the
        buffered samples were never acknowledged)."""
        if exc_type is None:
            self.close()
        else:
            self._buffer.clear()
            self._conn.close()


def open_store(url: str) -> Store:
    """Open (and create the tables of) the store at url: "sqlite:///path.db" (relative path;
    "sqlite:////abs/path.db" for an absolute one, "sqlite:///:memory:" in memory) or
    "postgresql://user[:password]@host:port/dbname" (the database must exist)."""
    if not isinstance(url, str):
        raise ValueError(f"store URL = {url!r}: must be a string like {VALID_URLS}")
    scheme, sep, rest = url.partition("://")
    if not sep:
        raise ValueError(f"store URL {masked(url)!r}: no scheme; valid URLs: {VALID_URLS}")
    scheme = scheme.lower()
    if scheme == "sqlite":
        if not rest.startswith("/") or rest == "/":
            raise ValueError(f"store URL {url!r}: a SQLite URL is sqlite:/// followed by the file path "
                             f"(no host); valid URLs: {VALID_URLS}")
        from .store_sqlite import SQLiteStore
        return SQLiteStore(rest[1:])
    if scheme in ("postgresql", "postgres"):
        from .store_postgres import PostgresStore
        return PostgresStore(url)
    raise ValueError(f"store URL {masked(url)!r}: unknown scheme {scheme!r}; valid schemes: sqlite, "
                     f"postgresql (URLs: {VALID_URLS})")
