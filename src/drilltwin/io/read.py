"""One entry point for drilling-log files: `read_log` picks the reader (CSV, LAS, WITSML) from
the file suffix, or from `fmt`, and returns a `ChannelLog` (SI, canonical channels) that has
at least one usable row, with the bit size taken from the data or from `bit_size_m`. WITS0
captures are streams, not logs: `drilltwin.twin.replay` reads them.

Metadata keys set here: "bit_size_m" (the bit size used, m, as text; absent if none is known)
and "bit_size_source" ("data (COLUMN)", "bit_size_m argument", "data (COLUMN); bit_size_m
argument where the data has none", or "none"). The readers set "index_column", for CSV
"time_zone" / "time_zone_source" (time logs) and "preset" (when one was given), for WITSML
"well", "wellbore", "name", "uid", "service_company"; `ChannelLog.well_name` reads them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path

import numpy as np

from drilltwin.io.channels import CHANNELS
from drilltwin.io.logs import ChannelLog, CsvPreset, InvalidCells, read_csv, read_las
from drilltwin.io.witsml import read_witsml

__all__ = ["LOG_FORMATS", "read_log"]

LOG_FORMATS = {".csv": "csv", ".txt": "csv", ".las": "las", ".xml": "witsml", ".witsml": "witsml"}
_SNIFF_BYTES = 65_536


def _format(path: Path, fmt: str) -> str:
    kinds = ", ".join(sorted(set(LOG_FORMATS.values())))
    if fmt == "auto":
        try:
            return LOG_FORMATS[path.suffix.lower()]
        except KeyError:
            raise ValueError(f"{path}: cannot tell the format from the suffix {path.suffix!r}; "
                             f"pass fmt= one of {kinds}") from None
    if fmt not in LOG_FORMATS.values():
        raise ValueError(f"fmt = {fmt!r}: expected 'auto' or one of {kinds}")
    return fmt


def _regular_file(path: Path) -> None:
    """FileNotFoundError for a missing path; ValueError for a directory, a device or a pipe
    (/dev/zero would be read for ever)."""
    if not path.exists():
        raise FileNotFoundError(f"log file not found: {path}")
    if not path.is_file():
        kind = "a directory" if path.is_dir() else "a device or pipe"
        raise ValueError(f"{path}: not a regular file ({kind}); give the path of a CSV, LAS or WITSML log")


def _refuse_binary(path: Path) -> None:
    """ValueError for a file whose first bytes hold a NUL: binary, or UTF-16 text."""
    with path.open("rb") as f:
        head = f.read(_SNIFF_BYTES)
    nul = head.find(b"\0")
    if nul >= 0:
        raise ValueError(f"{path}: a binary file (NUL byte at offset {nul}), not a text log; "
                         "expected CSV, LAS or WITSML text in UTF-8 (re-save UTF-16 text as UTF-8)")


def _require_rows(log: ChannelLog, path: Path) -> None:
    """ValueError naming the file and its index column when the log has no usable row."""
    if len(log):
        return
    r = log.report
    if r.rows == 0:
        raise ValueError(f"{path}: no data rows after the header; nothing to read")
    reasons = ", ".join(f"{n} {why}" for why, n in r.rejected.items() if n)
    example = next((m for ms in r.examples.values() for m in ms), "")
    raise ValueError(f"{path}: none of its {r.rows} data rows is usable ({reasons}; e.g. {example}); check "
                     f"the index column {log.metadata.get('index_column', '')!r} (the time or depth of each row)")


def _with_bit_size(log: ChannelLog, bit_size_m: float | None) -> ChannelLog:
    """The log with bit_diameter from its data where present, else `bit_size_m` [m]; the
    source recorded in metadata (module docstring) and a disagreement noted in the report."""
    low, high = CHANNELS["bit_diameter"].low, CHANNELS["bit_diameter"].high
    if bit_size_m is not None and not (math.isfinite(bit_size_m) and low <= bit_size_m <= high):
        raise ValueError(f"bit_size_m = {bit_size_m!r}: expected a bit diameter in [{low:g}, {high:g}] m, "
                         "e.g. 0.2159 for an 8.5-in bit")
    present = "bit_diameter" in log.values and bool(log.valid["bit_diameter"].any())
    column = log.source_names.get("bit_diameter", "")
    metadata, notes = dict(log.metadata), list(log.report.notes)
    if present:
        data = log.values["bit_diameter"][log.valid["bit_diameter"]]
        metadata["bit_size_source"] = f"data ({column})"
        if bit_size_m is not None and np.any(np.abs(data - bit_size_m) > 1e-3):
            notes.append(f"bit_size_m = {bit_size_m:g} m differs from the data's {column!r} "
                         f"({np.min(data):.4g}..{np.max(data):.4g} m); the data are used where present")
    if bit_size_m is None or (present and log.valid["bit_diameter"].all()):
        if present:
            metadata["bit_size_m"] = f"{float(np.median(data)):.4f}"
        else:
            metadata["bit_size_source"] = "none"
        return replace(log, metadata=metadata, report=replace(log.report, notes=tuple(notes)))
    valid = log.valid.get("bit_diameter", np.zeros(len(log), bool))
    values = np.where(valid, log.values.get("bit_diameter", np.nan), bit_size_m)
    metadata["bit_size_source"] = (f"data ({column}); bit_size_m argument where the data has none" if present
                                   else "bit_size_m argument")
    metadata["bit_size_m"] = f"{bit_size_m:.4f}"
    return replace(log, values={**log.values, "bit_diameter": values},
                   valid={**log.valid, "bit_diameter": np.ones(len(log), bool)},
                   source_names={**log.source_names, "bit_diameter": column or "bit_size_m argument"},
                   source_units={**log.source_units, "bit_diameter": log.source_units.get("bit_diameter", "m")},
                   metadata=metadata, report=replace(log.report, notes=tuple(notes)))


def read_log(path: str | Path, *, fmt: str = "auto", channels: str | Path | Mapping | None = None,
             preset: str | CsvPreset | None = None, time_origin_s: float | None = None,
             time_zone: str | None = None, bit_size_m: float | None = None,
             collapse_repeats: bool | None = None, invalid_cells: InvalidCells = "mask") -> ChannelLog:
    """Read a drilling log file into a ChannelLog with at least one usable row.

    fmt: "auto" (by suffix), "csv", "las" or "witsml"; channels: a user's channel map (YAML
    path or dict, `drilltwin.io.channel_map`) that overrides recognition; preset: a CSV preset
    (CSV_PRESETS name or CsvPreset), also an override; time_origin_s: UNIX time [s] of index 0
    of a time-indexed LAS; time_zone: IANA zone of a CSV's naive times; bit_size_m: bit
    diameter [m] where the data has none; collapse_repeats: collapse forward-filled rows of a
    depth log (default True; False keeps the raw rows, as the USROP benchmark protocols use).
    FileNotFoundError for a missing file; a one-line ValueError naming the file for one that
    cannot be used (a directory or device too)."""
    path = Path(path)
    _regular_file(path)
    kind = _format(path, fmt)
    if preset is not None and kind != "csv":
        raise ValueError(f"{path}: preset= is for CSV files; this is {kind}")
    _refuse_binary(path)
    if kind == "witsml":
        log = read_witsml(path, channels=channels, collapse_repeats=collapse_repeats, invalid_cells=invalid_cells)
    elif kind == "las":
        log = read_las(path, time_origin_s=time_origin_s, channels=channels, collapse_repeats=collapse_repeats,
                       invalid_cells=invalid_cells)
    else:
        log = read_csv(path, preset, time_zone=time_zone, channels=channels, collapse_repeats=collapse_repeats,
                       invalid_cells=invalid_cells)
    _require_rows(log, path)
    return _with_bit_size(log, bit_size_m)
