"""Well logs read from files, for replay and analysis: the `ChannelLog` type that the WITSML,
LAS and CSV readers share, and the LAS and CSV readers.

A `ChannelLog` has one index, time (UNIX seconds, UTC) or depth (m), strictly increasing, and
canonical channels (`drilltwin.io.channels`) as float arrays in SI with a validity mask. A value
that the source did not give, or gave unusable, is masked; it is never handed out as a zero or
a NaN. The source's column names and units are kept per channel. CSV columns are recognised
from their names and units (`drilltwin.io.column_match`); presets and a user's channel map
(`drilltwin.io.channel_map`) override that. `drilltwin.io.read.read_log` is the entry point.

Every data row of the source (numbered from 0 in file order) is accounted for in the log's
`RowReport`: accepted, or rejected for the first of these reasons that applies:

- ``wrong_cell_count``: more or fewer cells than columns;
- ``bad_index``: the index cell is empty, null, or not a number / a date-time;
- ``non_numeric``, ``out_of_range`` (only with ``invalid_cells="reject_row"``): a cell of a
  mapped channel is not a finite number, or its SI value is outside the channel's range;
- ``duplicate_index``, ``index_not_increasing``: the index equals, or is below, that of the
  last accepted row;
- ``forward_filled`` (depth logs, with ``collapse_repeats``): every channel other than the
  depths (hole_depth, bit_depth, tvd) equals, value for value and absent for absent, that of
  the last accepted row: a row that a depth-based export filled forward from the row before
  (72-81 % of the Volve USROP rows). The first row of such a run is kept.

With the default ``invalid_cells="mask"`` a non-numeric or out-of-range cell is masked instead
and counted per channel in `RowReport.cells`, so that one broken sensor does not discard the
rest of the row (the Volve GenTime log reports both mud temperatures as 0 K in every row).
Columns that map to no canonical channel are listed in `RowReport.unmapped` with the reason.
"""

from __future__ import annotations

import csv
import re
import zoneinfo
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from operator import itemgetter
from pathlib import Path
from typing import Literal

import numpy as np
import pandas as pd

from drilltwin.io._log_vocab import MNEMONICS, channel_conversion, resolve_mnemonics, unit_conversion
from drilltwin.io.channel_map import TIME, MapEntry, apply_channel_map, load_channel_map, mapping_line
from drilltwin.io.channels import CHANNELS, Channel, Frame, channel
from drilltwin.io.column_match import ColumnMatch, mapping_hint, match_header

__all__ = ["CSV_PRESETS", "MNEMONICS", "ChannelLog", "Column", "CsvPreset", "RowReport",
           "assemble_log", "channel_conversion", "pick_columns", "read_csv", "read_las", "resolve_mnemonics",
           "unit_conversion"]

IndexKind = Literal["time", "depth"]
InvalidCells = Literal["mask", "reject_row"]
ROW_REASONS = ("wrong_cell_count", "bad_index", "non_numeric", "out_of_range",
               "duplicate_index", "index_not_increasing", "forward_filled")
DEPTH_CHANNELS = ("hole_depth", "bit_depth", "tvd")
HOLE_DEPTH_SLACK_M = 5.0   # a hole depth that falls further below its running maximum is not one
CELL_STATES = ("valid", "null", "non_numeric", "out_of_range")
_EXAMPLES = 3   # messages kept per reason

# ---------------------------------------------------------------------------------------------
# Parsed columns and the row accounting.

def _number(text: str) -> float | None:
    try:
        value = float(text)
    except ValueError:
        return None
    return value if np.isfinite(value) else None


@dataclass(frozen=True)
class Column:
    """One source column as floats in its source unit: `values` (NaN where not usable),
    `null` (absent: empty cell or the null value) and `bad` (present but not a finite number)."""

    name: str
    unit: str
    values: np.ndarray
    null: np.ndarray
    bad: np.ndarray

    @classmethod
    def from_text(cls, name: str, unit: str, cells: Sequence[str], null_values: Sequence[str] = ()) -> Column:
        """Parse text cells; a cell empty or equal to a null value (as text or as a number) is null."""
        numbers = [_number(nv) for nv in null_values]
        try:
            if any("_" in c for c in cells):              # float() would read "1_000"
                raise ValueError
            values = np.array(cells, dtype=float)          # fast path: every cell is a number
            null = np.zeros(values.shape, bool)
        except ValueError:
            text = pd.Series(list(cells), dtype=object).str.strip()
            values = pd.to_numeric(text, errors="coerce").to_numpy(dtype=float)
            null = (text == "").to_numpy(dtype=bool, copy=True)
            for nv in null_values:
                null |= (text == nv.strip()).to_numpy(dtype=bool)
        for number in numbers:
            if number is not None:
                null |= values == number
        return cls._make(name, unit, values, null)

    @classmethod
    def from_floats(cls, name: str, unit: str, values: np.ndarray) -> Column:
        """Wrap floats parsed by another library: NaN is null (its reading of a null value),
        an infinity is bad."""
        values = np.asarray(values, dtype=float)
        return cls._make(name, unit, values, np.isnan(values))

    @classmethod
    def _make(cls, name: str, unit: str, values: np.ndarray, null: np.ndarray) -> Column:
        bad = ~null & ~np.isfinite(values)
        return cls(name, unit, np.where(null | bad, np.nan, values), null, bad)


def pick_columns(rows: Iterable[Sequence[str]], width: int, keep: Sequence[int]
                 ) -> tuple[list[tuple[str, ...]], dict[int, str]]:
    """The cells of columns `keep` (one tuple per column) of rows that should have `width` cells,
    with "" for a row of another width, and {row: message} for those rows."""
    picked, wrong = [], {}
    blank = ("",) * len(keep)
    get = itemgetter(*keep) if len(keep) > 1 else lambda cells: (cells[keep[0]],)
    for i, cells in enumerate(rows):
        if len(cells) == width:
            picked.append(get(cells))
        else:
            picked.append(blank)
            wrong[i] = f"{len(cells)} cells, expected {width}"
    return (list(zip(*picked)) if picked else [()] * len(keep)), wrong


@dataclass(frozen=True)
class RowReport:
    """How the source's data rows were used: `rows` = `accepted` + the `rejected` counts per
    reason (ROW_REASONS); per channel, the CELL_STATES counts over the accepted rows; source
    columns left `unmapped` with the reason; a few `examples` per reason ('row 12: ...');
    `notes` on decisions the reader took (a column remapped, a time zone assumed)."""

    rows: int
    accepted: int
    rejected: dict[str, int]
    cells: dict[str, dict[str, int]]
    unmapped: dict[str, str]
    examples: dict[str, tuple[str, ...]]
    notes: tuple[str, ...] = ()

    def __post_init__(self):
        if self.accepted + sum(self.rejected.values()) != self.rows:
            raise RuntimeError(f"row accounting does not add up: {self.accepted} accepted + "
                               f"{self.rejected} rejected != {self.rows} rows")

    def summary(self) -> str:
        """A few lines of text: the row counts, masked cells per channel, unmapped columns."""
        lines = [f"{self.rows} rows: {self.accepted} accepted"
                 + "".join(f", {n} {r}" for r, n in self.rejected.items() if n)]
        for ch, states in self.cells.items():
            masked = {s: n for s, n in states.items() if s != "valid" and n}
            if masked:
                lines.append(f"  {ch}: {states['valid']} valid, "
                             + ", ".join(f"{n} {s}" for s, n in masked.items()))
        lines += [f"  e.g. {m}" for ms in self.examples.values() for m in ms]
        if self.unmapped:
            lines.append(f"  unmapped: {', '.join(name or repr(name) for name in self.unmapped)}")
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)


# ---------------------------------------------------------------------------------------------
# The log.

@dataclass(frozen=True, eq=False)
class ChannelLog:
    """Canonical channels (SI) over one strictly increasing index: `index_kind` "time" (UNIX s,
    UTC) or "depth" (m). `values[ch]` is NaN where `valid[ch]` is False; read channels with
    `log[ch]` (masked array), `log.valid_points(ch)`, `frames()` or `to_frame()`.
    `source_names` / `source_units` give each channel's source column and unit,
    `source_rows` each entry's data-row number in the source, `report` the row accounting."""

    index_kind: IndexKind
    index: np.ndarray
    values: Mapping[str, np.ndarray]
    valid: Mapping[str, np.ndarray]
    source_names: Mapping[str, str]
    source_units: Mapping[str, str]
    report: RowReport
    source_rows: np.ndarray
    source: str = ""
    metadata: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self):
        if self.index_kind not in ("time", "depth"):
            raise ValueError(f"index_kind = {self.index_kind!r}: expected 'time' or 'depth'")
        index = np.asarray(self.index, dtype=float)
        if index.ndim != 1 or not np.all(np.isfinite(index)) or np.any(np.diff(index) <= 0):
            raise ValueError("index must be a 1-D array of finite, strictly increasing values")
        for ch in self.values:
            channel(ch)
            if self.values[ch].shape != index.shape or self.valid[ch].shape != index.shape:
                raise ValueError(f"channel {ch}: {self.values[ch].shape} values for {index.size} index points")
            if not np.all(np.isfinite(self.values[ch][self.valid[ch]])):
                raise ValueError(f"channel {ch}: a value marked valid is not finite")
        for arr in (index, self.source_rows, *self.values.values(), *self.valid.values()):
            arr.flags.writeable = False
        object.__setattr__(self, "index", index)

    def __len__(self) -> int:
        return self.index.size

    def __repr__(self) -> str:
        unit = "UNIX s" if self.index_kind == "time" else "m"
        span = f"{self.index[0]:.6g}..{self.index[-1]:.6g} {unit}" if len(self) else "empty"
        return (f"ChannelLog({self.source!r}, {self.index_kind} {span}, {len(self)} rows, "
                f"channels: {', '.join(self.channels)})")

    @property
    def well_name(self) -> str:
        """The wellbore name from the source, else the well name (WITSML nameWell, LAS ~Well
        WELL), else the file's stem."""
        return (self.metadata.get("wellbore") or self.metadata.get("well") or self.metadata.get("WELL", "").strip()
                or Path(self.source.split(":")[0]).stem)

    @property
    def channels(self) -> tuple[str, ...]:
        """The channels present, in the order of the canonical vocabulary."""
        return tuple(ch for ch in CHANNELS if ch in self.values)

    def _check(self, name: str) -> None:
        if name not in self.values:
            raise KeyError(f"channel {name!r} is not in this log; it has: {', '.join(self.channels)}")

    def __getitem__(self, name: str) -> np.ma.MaskedArray:
        """Channel `name` (SI) over the index, masked where absent."""
        self._check(name)
        return np.ma.MaskedArray(self.values[name], mask=~self.valid[name], copy=True)

    def valid_points(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(index, values) of channel `name` at the rows where it is valid, SI."""
        self._check(name)
        keep = self.valid[name]
        return self.index[keep], self.values[name][keep]

    def replay_time(self) -> np.ndarray:
        """Time stamps for replay [s]. A time log: its index (UNIX s, UTC). A depth log: the
        drilling time since the first row, t[0] = 0, t[i] = t[i-1] + (z[i] - z[i-1]) / rop[i],
        i.e. the time the bit took to drill each interval at the logged ROP (a depth log's ROP
        is averaged over the interval up to its row). Replayed at a set multiple of real time,
        depth then advances as it was drilled, and ROP derived from depth and time agrees with
        the ROP channel; a row number as time would not. ValueError if a depth log has no
        valid, positive rop at a row after the first."""
        if self.index_kind == "time" or len(self) == 0:
            return self.index.copy()
        if "rop" not in self.values:
            raise ValueError(f"{self.source}: a depth log needs a rop channel for its drilling time; "
                             "pass time_s to frames() instead")
        rop, ok = self.values["rop"][1:], self.valid["rop"][1:]
        bad = np.flatnonzero(~ok | ~(np.where(ok, rop, 0.0) > 0))
        if bad.size:
            i = bad[0] + 1
            raise ValueError(f"{self.source}: rop is {'not positive' if ok[i - 1] else 'absent'} at "
                             f"depth {self.index[i]:.3f} m (row {self.source_rows[i]}); {bad.size} such "
                             "rows; pass time_s to frames() instead")
        return np.concatenate([[0.0], np.cumsum(np.diff(self.index) / rop)])

    def frames(self, time_s: np.ndarray | None = None) -> Iterator[Frame]:
        """One Frame per row in index order, with the channels valid at that row (SI).
        Frame.time_s is `time_s` if given (strictly increasing, one per row), else replay_time()."""
        t = self.replay_time() if time_s is None else np.asarray(time_s, dtype=float)
        if t.shape != self.index.shape or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise ValueError(f"time_s must be {len(self)} finite, strictly increasing times [s]")
        names = self.channels
        for i in range(len(self)):
            values = {ch: float(self.values[ch][i]) for ch in names if self.valid[ch][i]}
            yield Frame(float(t[i]), values, self.source)

    def to_frame(self) -> pd.DataFrame:
        """A DataFrame indexed by `time_s` (UNIX s) or `depth_m`, one nullable Float64 column per
        channel (SI; pd.NA where absent); attrs holds the SI units and the source units."""
        columns = {ch: pd.arrays.FloatingArray(np.where(self.valid[ch], self.values[ch], 0.0), ~self.valid[ch])
                   for ch in self.channels}
        frame = pd.DataFrame(columns, index=pd.Index(self.index, name="time_s" if self.index_kind == "time"
                                                     else "depth_m"))
        frame.attrs = {"units": {ch: CHANNELS[ch].unit for ch in self.channels},
                       "source_units": dict(self.source_units), "source": self.source}
        return frame


def _cell_problem(col: Column, ch: Channel, value_si: float) -> str:
    """'HKLD (hook_load) = 2e+07 N, outside [0, 1e+07]' or '... is not a finite number'."""
    if not np.isfinite(value_si):
        return f"{col.name} ({ch.name}) is not a finite number"
    return f"{col.name} ({ch.name}) = {value_si:.6g} {ch.unit}, outside [{ch.low:g}, {ch.high:g}]"


def _hole_depth_checked(columns: Sequence[Column], mapping: dict[str, str], unmapped: dict[str, str],
                        index: np.ndarray, notes: list[str]) -> list[Column]:
    """The columns, with a time log's hole_depth column remapped to bit_depth (or unmapped, if
    bit_depth is taken) when, in time order, it falls more than HOLE_DEPTH_SLACK_M below its
    running maximum; `mapping`, `unmapped` and `notes` are updated."""
    columns = list(columns)
    col = next((c for c in columns if mapping[c.name] == "hole_depth"), None)
    if col is None:
        return columns
    ch = CHANNELS["hole_depth"]
    try:
        scale, offset = channel_conversion(col.unit, ch.name, col.name)
    except ValueError:
        return columns              # assemble_log refuses the unit, naming the file
    z = col.values * scale + offset
    ok = np.isfinite(z) & np.isfinite(index) & (z >= ch.low) & (z <= ch.high)
    z = z[ok][np.argsort(index[ok], kind="stable")]
    fall = float(np.max(np.maximum.accumulate(z) - z)) if z.size else 0.0
    if fall <= HOLE_DEPTH_SLACK_M:
        return columns
    why = (f"column {col.name!r} falls {fall:.1f} m below its running maximum in time; a hole never "
           "gets shallower, so it is not a hole depth")
    holder = next((name for name, c in mapping.items() if c == "bit_depth"), None)
    if holder is None:
        mapping[col.name] = "bit_depth"
        notes.append(f"{why}: read as bit_depth")
        return columns
    del mapping[col.name]
    unmapped[col.name] = f"{why}; bit_depth is taken from {holder!r}"
    notes.append(unmapped[col.name] + ": left unmapped")
    return [c for c in columns if c is not col]


def assemble_log(*, source: str, index_kind: IndexKind, index: np.ndarray, columns: Sequence[Column],
                 mapping: Mapping[str, str], unmapped: Mapping[str, str], index_text: Sequence[str] | None = None,
                 wrong_cell_count: Mapping[int, str] | None = None, decreasing: bool = False,
                 invalid_cells: InvalidCells = "mask", metadata: Mapping[str, str] | None = None,
                 collapse_repeats: bool = False, notes: Sequence[str] = ()) -> ChannelLog:
    """Apply the row rules (module docstring) to parsed source data and build the log.

    index: SI index per data row (UNIX s or m), NaN where unusable; columns: the mapped source
    columns (`mapping` column name -> channel), one entry per data row; wrong_cell_count: row ->
    message for rows whose cells were not parsed; decreasing: the source's index runs downward
    (the log is returned in increasing order); index_text: raw index cells for messages;
    collapse_repeats: drop forward-filled rows of a depth log; notes: the reader's notes for the
    report. A time log's hole_depth that falls more than HOLE_DEPTH_SLACK_M below its running
    maximum is read as bit_depth (a hole never gets shallower), with a note."""
    if invalid_cells not in ("mask", "reject_row"):
        raise ValueError(f"invalid_cells = {invalid_cells!r}: expected 'mask' or 'reject_row'")
    index = np.asarray(index, dtype=float)
    n = index.size
    reason = np.full(n, -1)
    examples: dict[str, list[str]] = {r: [] for r in ROW_REASONS}

    def reject(rows: np.ndarray, why: str, message) -> None:
        new = rows & (reason < 0)
        reason[new] = ROW_REASONS.index(why)
        examples[why] += [f"row {i}: {message(i)}" for i in np.flatnonzero(new)[:_EXAMPLES - len(examples[why])]]

    wrong = wrong_cell_count or {}
    reject(np.isin(np.arange(n), list(wrong)), "wrong_cell_count", wrong.__getitem__)
    reject(~np.isfinite(index), "bad_index",
           lambda i: f"index {index_text[i]!r} is not usable" if index_text is not None else "index is not usable")

    mapping, unmapped, notes = dict(mapping), dict(unmapped), list(notes)
    if index_kind == "time":
        columns = _hole_depth_checked(columns, mapping, unmapped, index, notes)
    taken: dict[str, str] = {}
    for col in columns:
        if mapping[col.name] in taken:
            raise ValueError(f"columns {taken[mapping[col.name]]!r} and {col.name!r} both map to {mapping[col.name]}")
        taken[mapping[col.name]] = col.name
    si, oor = {}, {}
    for col in columns:
        ch = channel(mapping[col.name])
        try:
            scale, offset = channel_conversion(col.unit, ch.name, col.name)
        except ValueError as exc:
            raise ValueError(f"{source}: {exc}; give its unit in a --channels map file: "
                             f"{mapping_hint(col.name, ch.name)}") from None
        si[col.name] = col.values * scale + offset
        with np.errstate(invalid="ignore"):
            oor[col.name] = (si[col.name] < ch.low) | (si[col.name] > ch.high)
    if invalid_cells == "reject_row":
        for why, flags in (("non_numeric", lambda c: c.bad), ("out_of_range", lambda c: oor[c.name])):
            for col in columns:
                reject(flags(col), why, lambda i, c=col: _cell_problem(c, CHANNELS[mapping[c.name]], si[c.name][i]))

    candidates = np.flatnonzero(reason < 0)
    key = -index[candidates] if decreasing else index[candidates]
    previous = np.concatenate([[-np.inf], np.maximum.accumulate(key)[:-1]])
    direction = "below" if decreasing else "above"
    for rows, why in ((key == previous, "duplicate_index"), (key < previous, "index_not_increasing")):
        mask = np.zeros(n, bool)
        mask[candidates[rows]] = True
        reject(mask, why, lambda i: f"index {index[i]:.9g} is not {direction} the last accepted row's")

    accepted = np.flatnonzero(reason < 0)
    if decreasing:
        accepted = accepted[::-1]
    compared = [c for c in columns if mapping[c.name] not in DEPTH_CHANNELS]
    if collapse_repeats and index_kind == "depth" and compared and accepted.size > 1:
        same = np.ones(accepted.size - 1, bool)
        for col in compared:       # equal: the same SI value, or both null, or both not numbers
            v, state = si[col.name][accepted], (col.null + 2 * col.bad)[accepted]
            same &= (state[1:] == state[:-1]) & ((v[1:] == v[:-1]) | (np.isnan(v[1:]) & np.isnan(v[:-1])))
        keep = np.concatenate([[True], ~same])
        first = dict(zip(accepted, accepted[np.maximum.accumulate(np.where(keep, np.arange(keep.size), 0))]))
        repeats = np.zeros(n, bool)
        repeats[accepted[~keep]] = True
        reject(repeats, "forward_filled", lambda i: f"every non-depth channel equals row {first[i]}'s")
        accepted = accepted[keep]
    values, valid, cells = {}, {}, {}
    for col in columns:
        ch = mapping[col.name]
        null, bad, out = col.null[accepted], col.bad[accepted], oor[col.name][accepted] & ~col.bad[accepted]
        ok = ~null & ~bad & ~out
        values[ch], valid[ch] = np.where(ok, si[col.name][accepted], np.nan), ok
        cells[ch] = {"valid": int(ok.sum()), "null": int(null.sum()), "non_numeric": int(bad.sum()),
                     "out_of_range": int(out.sum())}
        if invalid_cells == "mask":
            for state, rows in (("non_numeric", bad), ("out_of_range", out)):
                examples[state] += [f"row {i}: {_cell_problem(col, CHANNELS[ch], si[col.name][i])}, masked"
                                    for i in accepted[rows][:_EXAMPLES - len(examples[state])]]
    report = RowReport(n, accepted.size, {r: int(np.sum(reason == k)) for k, r in enumerate(ROW_REASONS)},
                       {ch: cells[ch] for ch in CHANNELS if ch in cells}, dict(unmapped),
                       {r: tuple(m) for r, m in examples.items() if m}, tuple(notes))
    return ChannelLog(index_kind, index[accepted], values, valid,
                      {ch: name for name, ch in mapping.items()},
                      {mapping[c.name]: c.unit for c in columns}, report, accepted, source, dict(metadata or {}))


# ---------------------------------------------------------------------------------------------
# CSV with a column map.

@dataclass(frozen=True)
class CsvPreset:
    """How to read one kind of CSV file: the index column and its kind, the mapped columns
    (column -> (channel, unit)), the depth index's unit, or for a time index the strptime
    format and the IANA time zone of its (naive) times."""

    name: str
    index: str
    index_kind: IndexKind
    columns: Mapping[str, tuple[str, str]]
    index_unit: str = "m"
    time_format: str | None = None
    time_zone: str = "UTC"

    def __post_init__(self):
        if self.index_kind not in ("time", "depth"):
            raise ValueError(f"preset {self.name!r}: index_kind = {self.index_kind!r}, expected 'time' or 'depth'")
        if self.index_kind == "time" and self.time_format is None:
            raise ValueError(f"preset {self.name!r}: a time index needs time_format (strptime format)")
        for ch, _ in self.columns.values():
            channel(ch)


USROP = CsvPreset(
    # University of Stavanger ROP dataset (Volve, revision A): one row every 3-5 cm of MD.
    # "kkgf" is kilo-kilogram-force = tonne-force. The first, unnamed column is the row number.
    "volve-usrop", "Measured Depth m", "depth", {
        "Measured Depth m": ("hole_depth", "m"),
        "Weight on Bit kkgf": ("wob", "kkgf"),
        "Average Standpipe Pressure kPa": ("standpipe_pressure", "kPa"),
        "Average Surface Torque kN.m": ("surface_torque", "kN.m"),
        "Rate of Penetration m/h": ("rop", "m/h"),
        "Average Rotary Speed rpm": ("rotary_speed", "rpm"),
        "Mud Flow In L/min": ("flow_in", "L/min"),
        "Mud Density In g/cm3": ("mud_density_in", "g/cm3"),
        "Diameter mm": ("bit_diameter", "mm"),
        "Average Hookload kkgf": ("hook_load", "kkgf"),
        "Hole Depth (TVD) m": ("tvd", "m"),
        "USROP Gamma gAPI": ("gamma_ray", "gAPI"),
    })

FORGE_PASON = CsvPreset(
    # Utah FORGE 16B(78)-32 Pason 1-min extract (pason_trial_1min.csv). diff_pressure_psi, the
    # mud-motor differential pressure, has no canonical channel. The file gives no time zone;
    # Pason rigs log rig-local time, and the pumps-off inlet temperature's daily minimum falls
    # near 06:00 and its maximum near 14:00 of the file's clock, as local time would put them:
    # Mountain Time (MDT, UTC-6, in May 2023).
    "forge-pason", "time", "time", {
        "hole_depth_ft": ("hole_depth", "ft"),
        "bit_depth_ft": ("bit_depth", "ft"),
        "spp_psi": ("standpipe_pressure", "psi"),
        "flow_gpm": ("flow_in", "gpm"),
        "temp_in_F": ("mud_temperature_in", "degF"),
        "temp_out_F": ("mud_temperature_out", "degF"),
        "rop_ft_h": ("rop", "ft/h"),
    }, time_format="%Y-%m-%d %H:%M", time_zone="America/Denver")

CSV_PRESETS: dict[str, CsvPreset] = {p.name: p for p in (USROP, FORGE_PASON)}


def _existing(path: str | Path, what: str) -> Path:
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{what} file not found: {path}")
    return path


def _unix_seconds(cells: Sequence[str], fmt: str | None, zone: str) -> tuple[np.ndarray, bool]:
    """UNIX seconds (UTC) of time strings, ISO 8601 (fmt None) or in strptime format fmt; a time
    with a UTC offset as it says, a naive one in the IANA zone; NaN for an unparseable, ambiguous
    or non-existent local time. Also whether any naive time was read."""
    try:
        zoneinfo.ZoneInfo(zone)
    except (zoneinfo.ZoneInfoNotFoundError, ValueError):
        raise ValueError(f"time_zone = {zone!r}: not an IANA time zone (e.g. 'UTC', 'America/Denver')") from None
    text = pd.Series(list(cells), dtype=object).str.strip()
    seconds = np.full(len(text), np.nan)
    offset = text.str.contains(r"(?:Z|[+-]\d\d:?\d\d)$", regex=True, na=False).to_numpy(dtype=bool)

    def unix(stamps: pd.Series) -> np.ndarray:
        return ((stamps - pd.Timestamp(0, tz="UTC")) / pd.Timedelta(seconds=1)).to_numpy(dtype=float, na_value=np.nan)

    if offset.any():
        seconds[offset] = unix(pd.to_datetime(text[offset], format=fmt or "ISO8601", utc=True, errors="coerce"))
    if (~offset).any():
        stamps = pd.to_datetime(text[~offset], format=fmt or "ISO8601", errors="coerce")
        if stamps.dt.tz is None:
            stamps = stamps.dt.tz_localize(zone, ambiguous="NaT", nonexistent="NaT")
        seconds[~offset] = unix(stamps)
    return seconds, bool(np.isfinite(seconds[~offset]).any())


def _preset_map(preset: CsvPreset) -> dict[str, MapEntry]:
    """A preset as channel-map entries (its index column included)."""
    entries = {name: MapEntry(ch, unit) for name, (ch, unit) in preset.columns.items()}
    if preset.index_kind == "time":
        entries[preset.index] = MapEntry(TIME, time_format=preset.time_format, time_zone=preset.time_zone)
    else:
        entries.setdefault(preset.index, MapEntry("hole_depth", preset.index_unit))
    return entries


def _header_preset(header: Sequence[str]) -> CsvPreset | None:
    """The preset whose every column is in the header, if any."""
    return next((p for p in CSV_PRESETS.values() if {p.index, *p.columns} <= set(header)), None)


def _naive_time_zone(time_zone: str | None, index: ColumnMatch, preset: CsvPreset | None,
                     header: Sequence[str]) -> tuple[str, str]:
    """(IANA zone of naive times, where it came from): the argument, else the channel map's,
    preset's or header's, else that of a preset whose columns the header has, else UTC."""
    if time_zone:
        return time_zone, "time_zone argument"
    if index.time_zone:
        given = f"preset {preset.name!r}" if preset and index.column == preset.index else index.how
        return index.time_zone, f"{given} ({index.column!r})"
    named = _header_preset(header)
    if named:
        return named.time_zone, f"preset {named.name!r}, whose columns the file has"
    return "UTC", "assumed: the file's times carry no zone"


def _no_index(path: Path, header: Sequence[str]) -> ValueError:
    named = [h for h in header if h.strip()] or ["COLUMN"]
    return ValueError(f"{path}: no time or depth column recognised among {', '.join(map(repr, header))}; "
                      f"add a line to a --channels map file naming the index, e.g. "
                      f"{mapping_line(named[0], TIME, None)} or {mapping_line(named[0], 'hole_depth', 'm')}")


def _read_rows(path: Path, keep_columns) -> tuple[list[str], list, dict[int, str], object]:
    """(header, the cells of the chosen columns, wrong-cell-count rows, whatever keep_columns
    returned) of a CSV file; keep_columns(header) -> (column indices, result). One-line
    ValueErrors for a file that is not UTF-8 text or has a line the csv module refuses."""
    with path.open(newline="", encoding="utf-8-sig") as f:
        reader = csv.reader(f)
        try:
            rows = (row for row in reader if row)
            header = next(rows, None)
            if header is None:
                raise ValueError(f"{path}: empty CSV file, expected a header row")
            keep, result = keep_columns(header)
            table, wrong = pick_columns(rows, len(header), keep)
        except csv.Error as exc:
            raise ValueError(f"{path}: line {reader.line_num} cannot be read as CSV ({exc}); a drilling log has "
                             "one record per line: check that this is the right file") from None
        except UnicodeDecodeError as exc:
            raise ValueError(f"{path}: not UTF-8 text (byte {exc.object[exc.start]:#04x}); a CSV log must be text: "
                             "export it as UTF-8 CSV") from None
    return header, table, wrong, result


def read_csv(path: str | Path, preset: str | CsvPreset | None = None, *, time_zone: str | None = None,
             invalid_cells: InvalidCells = "mask", channels: str | Path | Mapping | None = None,
             collapse_repeats: bool | None = None) -> ChannelLog:
    """Read a CSV file with a header row. Columns are recognised from their names and units
    (`drilltwin.io.column_match`); a preset (a CSV_PRESETS name or a CsvPreset) and then the
    user's channel map (`channels`: YAML path or dict, see `drilltwin.io.channel_map`)
    override that. The index is the time column, else the hole_depth column (a depth log,
    whose forward-filled rows are collapsed unless collapse_repeats=False). Naive times are
    in time_zone, else the map's or preset's zone, else the zone of a preset whose columns the
    header has, else taken as UTC, with a note (metadata "time_zone", "time_zone_source").
    Blank lines are skipped; every other line after the header is a data row."""
    if isinstance(preset, str):
        if preset not in CSV_PRESETS:
            raise ValueError(f"preset = {preset!r}: expected one of {', '.join(CSV_PRESETS)} or a CsvPreset")
        preset = CSV_PRESETS[preset]
    path = _existing(path, "CSV")
    overrides = {**(_preset_map(preset) if preset else {}), **load_channel_map(channels)}

    def recognise(header: list[str]):
        broken = next((h for h in header if "\n" in h or "\r" in h), None)
        if broken is not None:
            raise ValueError(f"{path}: the header name {broken[:80]!r} holds a line break; each column name must be "
                             "on the header line")
        if preset:
            for name in (preset.index, *preset.columns):
                if name not in header:
                    raise ValueError(f"{path}: column {name!r} required by preset {preset.name!r} is missing; "
                                     f"columns found: {', '.join(map(repr, header))}")
        found = match_header(header, str(path), overrides)
        matched, unmapped = dict(found.matched), dict(found.unmapped)
        times = [m for m in matched.values() if m.channel == TIME]
        if preset and preset.index_kind == "depth":
            for m in times:
                del matched[m.column]
                unmapped[m.column] = f"a time column; preset {preset.name!r} indexes by depth"
            times = []
        index = times[0] if times else next((m for m in matched.values() if m.channel == "hole_depth"), None)
        if index is None:
            raise _no_index(path, header)
        return [header.index(name) for name in matched], (matched, unmapped, index)

    header, table, wrong, (matched, unmapped, index) = _read_rows(path, recognise)
    text = dict(zip(matched, table))
    kind: IndexKind = "time" if index.channel == TIME else "depth"
    metadata, notes = {"index_column": index.column}, []
    if preset:
        metadata["preset"] = preset.name
    if kind == "time":
        zone, source = _naive_time_zone(time_zone, index, preset, header)
        values, naive = _unix_seconds(text[index.column], index.time_format, zone)
        metadata["time_zone"], metadata["time_zone_source"] = (zone, source) if naive else ("UTC", "UTC offsets in the file")
        if naive and source.startswith("assumed"):
            notes.append(f"column {index.column!r}: times carry no zone, taken as UTC; if they are local, give "
                         f"the zone with time_zone= or {mapping_line(index.column, TIME, None)[:-1]}, time_zone: ZONE}}")
    else:
        scale, offset = channel_conversion(index.unit, "hole_depth", index.column)
        values = Column.from_text(index.column, index.unit, text[index.column]).values * scale + offset
    columns = [Column.from_text(name, m.unit, text[name]) for name, m in matched.items() if m.channel != TIME]
    return assemble_log(
        source=path.name, index_kind=kind, index=values, columns=columns,
        mapping={name: m.channel for name, m in matched.items() if m.channel != TIME},
        unmapped=unmapped, index_text=text[index.column], wrong_cell_count=wrong, invalid_cells=invalid_cells,
        metadata=metadata, collapse_repeats=kind == "depth" if collapse_repeats is None else collapse_repeats,
        notes=notes)


# ---------------------------------------------------------------------------------------------
# LAS via lasio.

LAS_MAX_LINE = 131_072     # bytes in a line, the csv module's field limit
LAS_MAX_NUMBER = 32        # digits and points in a row in the ~A section
_LONG_NUMBER = re.compile(rb"[0-9.]{%d}" % (LAS_MAX_NUMBER + 1))


def _refuse_hostile_las(path: Path) -> None:
    """ValueError naming the line of a LAS file with a line longer than LAS_MAX_LINE bytes, or
    in its ~A section a run of digits and points longer than LAS_MAX_NUMBER: no logger writes
    one, and lasio's run-on substitutions take time quadratic in its length (140,000 digits
    took minutes)."""
    data = False
    with path.open("rb") as f:
        for number, line in enumerate(iter(lambda: f.readline(LAS_MAX_LINE + 2), b""), 1):
            if len(line.rstrip(b"\r\n")) > LAS_MAX_LINE:
                raise ValueError(f"{path}: line {number} is longer than {LAS_MAX_LINE} bytes; a LAS file has one "
                                 "header item or data row per line: check that this is the right file")
            if line.lstrip()[:1] == b"~":
                data = line.lstrip()[1:2] in (b"A", b"a")
            elif data and _LONG_NUMBER.search(line):
                raise ValueError(f"{path}: line {number} holds a number longer than {LAS_MAX_NUMBER} digits and "
                                 "points; not a value of a LAS log")


def _refuse_repeated_curves(las, path: Path) -> None:
    """ValueError for a mnemonic given twice in the ~Curve section (lasio renames the repeats
    WOB:1, WOB:2, which then map to no channel: the data would be lost without a word)."""
    first: dict[str, int] = {}
    for number, curve in enumerate(las.curves, 1):
        key = curve.original_mnemonic.upper()
        if key in first:
            raise ValueError(f"{path}: curve {curve.original_mnemonic!r} appears twice in the ~Curve section "
                             f"(curves {first[key]} and {number}); rename one of them so that each curve has one name")
        first[key] = number


def read_las(path: str | Path, *, mnemonics: Mapping[str, Sequence[str]] | None = None,
             time_origin_s: float | None = None, invalid_cells: InvalidCells = "mask",
             channels: str | Path | Mapping | None = None, collapse_repeats: bool | None = None) -> ChannelLog:
    """Read a LAS 1.2/2.0 file with lasio. The first curve is the index: a length (depth log,
    converted to m) or a time; LAS has no absolute time, so a time index needs time_origin_s,
    the UNIX time (s, UTC) of index 0. Curves map to channels by `mnemonics` (default
    MNEMONICS). A value equal to the ~Well NULL is absent (lasio reads it as NaN); a curve with
    a cell that is not a number comes as text from lasio, and such cells are bad. `channels`, a
    user's channel map, overrides the mnemonics; forward-filled rows of a depth log are
    collapsed unless collapse_repeats=False. Refused (ValueError): a curve given twice, a line
    longer than LAS_MAX_LINE bytes, a number longer than LAS_MAX_NUMBER characters."""
    import lasio  # here, so that the CSV and WITSML readers do not pay for its import
    from lasio.exceptions import LASDataError, LASHeaderError

    path = _existing(path, "LAS")
    _refuse_hostile_las(path)
    try:
        las = lasio.read(str(path))
    except (LASDataError, LASHeaderError, KeyError, ValueError, IndexError, TypeError) as exc:
        # TypeError: lasio on a one-curve, one-row data section (iteration over a 0-d array)
        raise ValueError(f"{path}: not a readable LAS file: {' '.join(str(exc).split())}") from None
    if not las.curves:
        raise ValueError(f"{path}: LAS file has no curves")
    _refuse_repeated_curves(las, path)
    null = las.well["NULL"].value if "NULL" in las.well else None
    null = float(null) if isinstance(null, (int, float)) else None
    index_curve = las.curves[0]
    try:
        scale, offset = unit_conversion(index_curve.unit, "m")
        kind: IndexKind = "depth"
    except ValueError:
        try:
            scale, offset = unit_conversion(index_curve.unit, "s")
        except ValueError:
            raise ValueError(f"{path}: index curve {index_curve.mnemonic!r} has unit {index_curve.unit!r}, "
                             "expected a length (depth log) or a time") from None
        kind = "time"
    if (kind == "time") != (time_origin_s is not None):
        raise ValueError(f"{path}: a time-indexed LAS needs time_origin_s (UNIX s, UTC of index 0)"
                         if kind == "time" else f"{path}: time_origin_s is only for a time-indexed LAS")

    def column(curve) -> Column:
        data = np.asarray(curve.data)
        if data.dtype.kind in "fiu":
            return Column.from_floats(curve.mnemonic, curve.unit, data)
        return Column.from_text(curve.mnemonic, curve.unit, [str(c) for c in data],
                                () if null is None else (str(null), f"{null:g}"))

    index = column(index_curve).values * scale + offset + (time_origin_s or 0.0)
    names = [c.mnemonic for c in las.curves]
    mapping, unmapped = resolve_mnemonics(names if kind == "depth" else names[1:], mnemonics, str(path))
    units = {c.mnemonic: c.unit for c in las.curves}
    apply_channel_map(mapping, unmapped, units, load_channel_map(channels), str(path))
    metadata = {k: str(las.well[k].value) for k in ("WELL", "FLD", "COMP") if k in las.well}
    metadata["index_column"] = index_curve.mnemonic
    columns = [column(c) for c in las.curves if c.mnemonic in mapping]
    return assemble_log(source=path.name, index_kind=kind, index=index,
                        columns=[replace(c, unit=units[c.name]) for c in columns],
                        mapping=mapping, unmapped=unmapped, invalid_cells=invalid_cells, metadata=metadata,
                        collapse_repeats=kind == "depth" if collapse_repeats is None else collapse_repeats)
