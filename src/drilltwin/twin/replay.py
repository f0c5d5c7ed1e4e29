"""Replay a recorded well through the twin's pipeline: a WITS0 capture, a WITSML log, a CSV
(columns recognised by name, or a preset / a `channels` mapping file) or a LAS file, as fast as
possible or at a set multiple of real time, into a store; then the whole interval's tracks, the
rig states and their breakdown, and rock strength.

    result = run_replay("USROP_A_1_N-S_F-7d.csv", Path("out/replay"))   # tracks.csv, replay.png

The frames go through `Twin.ingest` like a live feed's (store, derived tracks, estimator when a
scenario is given, hub), with no rig and no controller. A depth log is replayed in its
drilling time (ChannelLog.replay_time: each interval at its logged ROP). Frames with the same
time stamp (WITS0 records 01, 11, 12 of one second) are merged into one, in time order.

Rock strength over the whole interval comes from the E–S diagram (drilltwin.estimate.
es_diagram; Detournay & Defourny 1992): the points E = 2T/(a²d), S = W/(ad) of the drilling
rows (surface torque and WOB: upper bounds of the bit's), and a friction line per depth window
of `window_m`, with the bounds E0 < ε <= E_low that need no bit constant, and ε = E0/(1 − μγζ)
when ζ is given (with a scenario: its bit's ξ, since the RGD bit cuts with W_c = ξεad, S_c = ξε).
With a scenario the EKF's ε track is stored and plotted too; it assumes that scenario's bit and
string.

Every frame gets a rig state (drilltwin.estimate.rig_state), stored as the `rig_state` track;
the result carries the breakdown (time or rows/metres per state, connections, flat time). The
well is named from the file (WITSML wellbore / well, LAS WELL), the bit size comes from the
file, the scenario or `bit_size_m`; without one, the notes say which estimates were skipped.
"""

from __future__ import annotations

import asyncio
import csv
import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..config import Scenario
from ..display import in_system
from ..estimate.rig_state import RigState, RigStateSettings, breakdown, classify_rig_states
from ..io.channels import CHANNELS, DERIVED, EKF, RIG_STATE, TRACKS, WELL_OPS, Frame
from ..io.read import read_log
from ..io.store import Store, open_store
from ..io.wits0 import ParseReport, parse_lines, read_capture_lines
from ._replay_rock import RockWindow, rock_strength
from .hub import TwinHub
from .runtime import Twin, TwinSettings, TwinSummary
from ..io.folders import output_folder

REPLAY_FLUSH_FRAMES = 2000
"""Frames per store flush in a replay (a live feed flushes more often, see TwinSettings)."""
FORMATS = ("auto", "wits0", "witsml", "csv", "las")
_SUFFIXES = {".wits": "wits0", ".wits0": "wits0", ".xml": "witsml", ".csv": "csv", ".las": "las"}
TRACK_COLUMNS = ("hole_depth", "bit_depth", "rop", "wob", "rotary_speed", "surface_torque",
                 *(n for n, c in TRACKS.items() if c.producer in (DERIVED, EKF, RIG_STATE, WELL_OPS)))
"""The columns of tracks.csv: the drilling channels and every track the replay derives (the registry's)."""
RIG_STATE_INPUTS = {"hole_depth": "hole_depth_m", "bit_depth": "bit_depth_m", "block_position": "block_position_m",
                    "hook_load": "hook_load_n", "rotary_speed": "rotary_speed_rad_s", "flow_in": "flow_in_m3_s",
                    "standpipe_pressure": "standpipe_pressure_pa", "wob": "wob_n", "rop": "rop_m_s"}
"""Frame channel -> argument of classify_rig_states."""
HOLE_DEPTH_DROP_M = 1.0
"""A hole depth that falls further than this below its running maximum is reported (a hole
never gets shallower): as depth corrections (the depth re-set back, e.g. to the pipe tally at
a connection) while it stays within DEPTH_CORRECTION_M of its running maximum, else as a
channel that is probably a bit depth."""
DEPTH_CORRECTION_M = 5.0


@dataclass(frozen=True)
class Recording:
    """Frames of a recorded well in time order (SI), the source's index kind ("time" or
    "depth"), the file, its format, how its rows were accounted for, and the well's name from
    the file (its stem when the file names none)."""

    frames: list[Frame]
    index_kind: str
    path: Path
    format: str
    report: str
    well: str = ""


def _format(path: Path, fmt: str) -> str:
    if fmt not in FORMATS:
        raise ValueError(f"format = {fmt!r}: valid {', '.join(FORMATS)}")
    if fmt != "auto":
        return fmt
    try:
        return _SUFFIXES[path.suffix.lower()]
    except KeyError:
        raise ValueError(f"{path}: cannot tell the format from the suffix {path.suffix!r} (known: "
                         f"{', '.join(_SUFFIXES)}); give the format") from None


def _merged(frames) -> list[Frame]:
    """Frames in time order, those with equal time stamps merged into one (later values win).
    The records of a WITS0 stream each keep their own clock, so their frames interleave."""
    by_time: dict[float, Frame] = {}
    for f in frames:
        have = by_time.get(f.time_s)
        by_time[f.time_s] = Frame(f.time_s, dict(f.values) if have is None else have.values | f.values,
                                  f.source if have is None else have.source)
    return [by_time[t] for t in sorted(by_time)]


def read_recording(path: str | Path, fmt: str = "auto", *, csv_preset: str | None = None,
                   channels: str | Path | None = None, time_origin_s: float | None = None) -> Recording:
    """Read a recording: fmt one of FORMATS (auto: by suffix); csv_preset: a name in
    drilltwin.io.logs.CSV_PRESETS (None: columns recognised by name); channels: a user mapping
    YAML (see drilltwin.io.read.read_log); time_origin_s: UNIX time of index 0 of a
    time-indexed LAS."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"recording not found: {path}")
    fmt = _format(path, fmt)
    if fmt == "wits0":
        report = ParseReport()
        frames = _merged(parse_lines(read_capture_lines(path, report), report=report, source=path.name))
        return Recording(frames, "time", path, fmt, f"WITS0 parse report: {report.as_dict()}", path.stem)
    log = read_log(path, fmt=fmt, channels=channels, preset=csv_preset, time_origin_s=time_origin_s)
    return Recording(_merged(log.frames()), log.index_kind, path, fmt, log.report.summary(), log.well_name)


def _with_bit_size(recording: Recording, bit_size_m: float | None) -> tuple[Recording, str | None]:
    """The recording with bit_diameter = bit_size_m [m] in every frame when the file logs no bit
    size, and a note on where the bit size came from (None: there is none)."""
    if any("bit_diameter" in f.values for f in recording.frames):
        return recording, "bit size from the file's bit-diameter channel"
    if bit_size_m is None:
        return recording, None
    low, high = CHANNELS["bit_diameter"].low, CHANNELS["bit_diameter"].high
    if not (math.isfinite(bit_size_m) and low <= bit_size_m <= high):
        raise ValueError(f"bit size = {bit_size_m!r} m: valid range {low:g}..{high:g} m (e.g. '8.5 in')")
    frames = [Frame(f.time_s, {**f.values, "bit_diameter": bit_size_m}, f.source) for f in recording.frames]
    return replace(recording, frames=frames), f"bit size {bit_size_m * 1e3:.1f} mm as given (the file logs none)"


def rig_state_inputs(recording: Recording) -> dict[str, np.ndarray | None]:
    """The classify_rig_states arguments from the frames: one value per frame (NaN where a frame
    lacks the channel), None for a channel no frame has; time_s None for a depth log."""
    args: dict[str, np.ndarray | None] = {}
    for ch, arg in RIG_STATE_INPUTS.items():
        column = np.array([f.values.get(ch, np.nan) for f in recording.frames], dtype=float)
        args[arg] = column if np.any(np.isfinite(column)) else None
    args["time_s"] = (np.array([f.time_s for f in recording.frames]) if recording.index_kind == "time" else None)
    return args


def _rig_state_notes(args: dict[str, np.ndarray | None], index_kind: str, settings: RigStateSettings) -> list[str]:
    """What the log's channels let the rig-state classifier tell, in words."""
    if index_kind == "depth":
        return ["rig states of a depth log (no clock): drilling at every row with ROP > 0, rotary or sliding "
                "by the rotary speed; other rows unknown; the breakdown counts rows and metres, not hours"]
    have = {k for k, v in args.items() if v is not None}
    notes = []
    if "hole_depth_m" not in have:
        notes.append("rig states: no hole-depth channel, so on bottom cannot be told: no row is classed as drilling")
    if "rotary_speed_rad_s" not in have:
        notes.append("rig states: no rotary-speed channel: drilling is 'drilling' (rotary or sliding cannot be "
                     "told), reaming cannot be told from tripping, off bottom counts as not rotating")
    if "hook_load_n" not in have:
        zone = settings.connection_zone_m
        notes.append(f"rig states: no hook-load channel: in slips is taken as a pumps-off stop with the bit still "
                     f"within {zone:g} m of bottom" if {"bit_depth_m", "hole_depth_m"} <= have else
                     "rig states: no hook-load channel: in slips cannot be told")
    if not have & {"bit_depth_m", "block_position_m"}:
        notes.append("rig states: no bit depth nor block position: what the rig does off bottom cannot be told "
                     "('off_bottom')")
    if not have & {"flow_in_m3_s", "standpipe_pressure_pa"}:
        notes.append("rig states: no flow-in nor standpipe-pressure channel: circulation cannot be told")
    return notes


def hole_depth_summary(hole: np.ndarray | None, time_s: np.ndarray) -> tuple[dict | None, list[str]]:
    """First and deepest hole depth, metres drilled (deepest - first, never negative) [m], the
    depth corrections (steps back by more than HOLE_DEPTH_DROP_M: replay time [s], depth before
    [m], size [m]) and a note when the hole depth falls below its running maximum (see
    HOLE_DEPTH_DROP_M)."""
    if hole is None:
        return None, []
    ok = np.isfinite(hole)
    depth, at = hole[ok], time_s[ok]
    drop = float(np.max(np.maximum.accumulate(depth) - depth))
    steps = np.flatnonzero(np.diff(depth) < -HOLE_DEPTH_DROP_M) + 1
    corrections = [(float(at[i]), float(depth[i - 1]), float(depth[i - 1] - depth[i])) for i in steps]
    summary = {"first_m": float(depth[0]), "deepest_m": float(depth.max()),
               "metres_drilled": float(depth.max() - depth[0]), "largest_fall_m": drop,
               "depth_corrections": corrections if drop <= DEPTH_CORRECTION_M else []}
    if drop <= HOLE_DEPTH_DROP_M:
        return summary, []
    if drop <= DEPTH_CORRECTION_M:
        listed = ", ".join(f"{size:.1f} m at {before:.1f} m" for _, before, size in corrections)
        return summary, [f"hole depth re-set back {len(corrections)} time(s) ({listed}): depth corrections, kept "
                         "as logged; metres drilled count from the first depth to the deepest"]
    return summary, [f"hole depth falls {drop:.1f} m below its running maximum: a hole never gets shallower, so "
                     "this channel is probably a bit depth (map it with --channels)"]


def store_rig_states(store: Store, well: str, recording: Recording, codes: np.ndarray) -> None:
    """The rig state of every frame as the track `rig_state` (RigState code, unit 1)."""
    store.define_channel("rig_state")
    store.append(well, [Frame(f.time_s, {"rig_state": float(c)}) for f, c in zip(recording.frames, codes)])
    store.flush()


@dataclass
class ReplayResult:
    """What a replay produced: the twin's summary, the depth interval [m], the files written,
    the rock-strength windows, the E–S points used, the wall time [s], the reader's row report,
    notes (what was skipped or assumed, and why), the rig-state breakdown
    (drilltwin.estimate.rig_state.breakdown), the rig state of every frame (RigState codes,
    also the store's `rig_state` track) and the hole-depth summary (hole_depth_summary)."""

    source: str
    format: str
    summary: TwinSummary
    depth_range_m: tuple[float, float] | None
    tracks_csv: Path
    plot_png: Path | None
    rock: list[RockWindow]
    es_points: int
    wall_s: float
    parse_report: str = ""
    notes: list[str] = field(default_factory=list)
    rig_states: dict = field(default_factory=dict)
    rig_state_codes: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    hole_depth: dict | None = None

    def to_dict(self) -> dict:
        return {"source": self.source, "format": self.format, "summary": self.summary.to_dict(),
                "depth_range_m": self.depth_range_m, "tracks_csv": str(self.tracks_csv),
                "plot_png": None if self.plot_png is None else str(self.plot_png),
                "rock": [w.__dict__ for w in self.rock], "es_points": self.es_points, "wall_s": self.wall_s,
                "parse_report": self.parse_report, "notes": self.notes, "rig_states": self.rig_states,
                "rig_state_legend": {s.name.lower(): int(s) for s in RigState},
                "rig_state_per_frame": self.rig_state_codes.tolist(), "hole_depth": self.hole_depth}


async def play(recording: Recording, twin: Twin, pace: float | None = None) -> None:
    """Feed the recording to twin.ingest; pace: multiple of real time (None: as fast as possible)."""
    if pace is not None and not (math.isfinite(pace) and pace > 0):
        raise ValueError(f"pace = {pace!r}: valid range > 0 (or None: as fast as possible)")
    loop = asyncio.get_running_loop()
    start_wall = loop.time()
    t0 = recording.frames[0].time_s if recording.frames else 0.0
    for i, frame in enumerate(recording.frames):
        if pace is not None:
            wait = start_wall + (frame.time_s - t0) / pace - loop.time()
            if wait > 0:
                await asyncio.sleep(wait)
        elif i % 500 == 0:
            await asyncio.sleep(0)          # let the hub's viewers and the timers run
        twin.ingest(frame)
    twin.flush()


def write_tracks(store: Store, well: str, path: Path, units: str = "si") -> Path:
    """The stored tracks (TRACK_COLUMNS present in the store) as CSV, one row per time stamp
    (UNIX s; for a depth log the replayed drilling time), in SI or, with units="field", in
    oilfield units (drilltwin.display.in_system); each header names its unit."""
    tracks = store.samples(well, [c for c in TRACK_COLUMNS if c in store.channels()])
    present = {k: t for k, t in tracks.items() if t.index.size}
    index = np.unique(np.concatenate([t.index for t in present.values()])) if present else np.array([])
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        shown = {k: in_system(t.unit, units) for k, t in present.items()}
        w.writerow(["time [s]"] + [f"{k} [{shown[k][0]}]" for k in present])
        columns = []
        for k, t in present.items():
            col = np.full(index.shape, np.nan)
            col[np.searchsorted(index, t.index)] = t.values * shown[k][1]
            columns.append(col)
        for i, x in enumerate(index):
            w.writerow([repr(float(x))] + ["" if math.isnan(c[i]) else repr(float(c[i])) for c in columns])
    return path


NO_BIT_SIZE_NOTE = ("no bit size in the file, the scenario or --bit-size: MSE, HMSE, MSI, depth of cut, the E–S "
                     "rock strength and the dc exponent / pore pressure were skipped (give e.g. --bit-size '8.5 in')")


def run_replay(path: str | Path, out_dir: Path, *, fmt: str = "auto", pace: float | None = None,
               scenario: Scenario | None = None, store_url: str | None = None, well: str | None = None,
               window_m: float = 25.0, csv_preset: str | None = None, channels: str | Path | None = None,
               bit_size_m: float | None = None, max_frames: int | None = None,
               rig_state_settings: RigStateSettings = RigStateSettings(), plot: bool = True,
               units: str = "si") -> ReplayResult:
    """Replay `path` into the store (default a SQLite file twin.db in out_dir) and write
    tracks.csv and replay.png in out_dir; bit_size_m [m] is used when the file logs no bit size;
    max_frames: replay only the first so many frames (a quick look; the notes say so);
    rig_state_settings: the classifier's thresholds; units: of tracks.csv, si or field; see the
    module docstring."""
    if not (math.isfinite(window_m) and window_m > 0):
        raise ValueError(f"window_m = {window_m!r}: valid range > 0 m")
    if max_frames is not None and not (isinstance(max_frames, int) and max_frames >= 2):
        raise ValueError(f"max_frames = {max_frames!r}: valid range integer >= 2, or None (every frame)")
    out_dir = Path(out_dir)
    output_folder(out_dir)
    t0 = time.perf_counter()
    recording = read_recording(path, fmt, csv_preset=csv_preset, channels=channels)
    if not recording.frames:
        raise ValueError(f"{recording.path}: no frames to replay ({recording.report})")
    cut = [] if max_frames is None or len(recording.frames) <= max_frames else [
        f"only the first {max_frames} of {len(recording.frames)} frames replayed (max_frames)"]
    if cut:
        recording = replace(recording, frames=recording.frames[:max_frames])
    name = well or recording.well or recording.path.stem
    if scenario is not None and bit_size_m is None:
        bit_size_m = scenario.bit.diameter_m
    recording, bit_note = _with_bit_size(recording, bit_size_m)
    args = rig_state_inputs(recording)
    codes = classify_rig_states(**args, settings=rig_state_settings)
    times = np.array([f.time_s for f in recording.frames])
    states = (breakdown(codes, time_s=times) if recording.index_kind == "time"
              else breakdown(codes, depth_m=args["hole_depth_m"]))
    hole, hole_notes = hole_depth_summary(args["hole_depth_m"], times)
    if store_url is None:
        db = (out_dir / "twin.db").absolute()
        for old in (db, db.with_name("twin.db-wal"), db.with_name("twin.db-shm")):
            old.unlink(missing_ok=True)       # a replay's own store starts empty
        store_url = f"sqlite:///{db}"
    store = open_store(store_url)
    with store:
        settings = TwinSettings(name, flush_every=REPLAY_FLUSH_FRAMES, description=f"replay of {recording.path.name}",
                                live_feed=False)
        twin = Twin(scenario, store, TwinHub(), settings)
        asyncio.run(play(recording, twin, pace))
        store_rig_states(store, name, recording, codes)
        zeta = None if scenario is None else scenario.bit.xi
        rock, n_points = rock_strength(store, name, bit_size_m, window_m, zeta)
        tracks = write_tracks(store, name, out_dir / "tracks.csv", units)
        depth = store.samples(name, "hole_depth")["hole_depth"].values
        depth_range = (float(depth.min()), float(depth.max())) if depth.size else None
        notes = [*cut, NO_BIT_SIZE_NOTE if bit_note is None else bit_note, *hole_notes,
                 *_rig_state_notes(args, recording.index_kind, rig_state_settings)]
        if scenario is None:
            notes.append("no scenario: no EKF estimate or stick-slip indicator (they need the well's bit and string); "
                         "rock strength from the E–S diagram only")
        png = None
        if plot:
            from ._replay_plot import plot_replay
            png = plot_replay(store, name, rock, out_dir / "replay.png",
                              f"replay of {recording.path.name} (well {name})", recording.index_kind)
    return ReplayResult(str(recording.path), recording.format, twin.summary(), depth_range, tracks, png, rock,
                        n_points, time.perf_counter() - t0, recording.report, notes, states, codes, hole)
