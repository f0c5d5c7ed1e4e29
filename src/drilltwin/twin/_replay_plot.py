"""The replay figure (matplotlib PNG). A time log gets time tracks stacked over a common clock:
hole and bit depth, ROP, hook load, WOB, rotary speed, torque, standpipe pressure, flows, pits,
trip tank and the rig-state colour band. A depth log gets depth tracks: ROP, MSE in rotary drilling,
rock strength, the E–S friction-line slope, the pressure window and the rig-state band.

Every panel shows data or says in the panel why it has none (`panel_status` gives the same
verdicts without drawing). Lines break at gaps (a step longer than GAP_FACTOR × the median
step); axes are scaled to the 1st–99th percentile of what they show (ROP from 0, MSE on a log
axis), never to a spike. Display units: m, m/h, kN, rpm, kN·m, bar, L/min, m³, MPa, sg.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.patches import Patch

from .._mpl import plt, save, spanned
from ..estimate.rig_state import GAP_FACTOR, RigState, gaps
from ..io.store import Store

MPA = 1e6
SG = 1000.0
"""kg/m³ per unit of specific gravity."""
STATE_COLOURS = {
    RigState.UNKNOWN: "#ffffff", RigState.ROTARY_DRILLING: "#1a9850", RigState.SLIDING: "#91cf60",
    RigState.DRILLING: "#006837", RigState.REAMING: "#fdae61", RigState.BACK_REAMING: "#f46d43",
    RigState.ROTATING_OFF_BOTTOM: "#fee08b", RigState.CIRCULATING: "#74add1", RigState.IN_SLIPS: "#d73027",
    RigState.TRIPPING_IN: "#8073ac", RigState.TRIPPING_OUT: "#542788", RigState.STATIC: "#bdbdbd",
    RigState.OFF_BOTTOM: "#e0e0e0",
}


@dataclass(frozen=True)
class Line:
    """One curve of a panel: store track, legend label, factor SI -> display unit."""

    track: str
    label: str
    scale: float = 1.0


@dataclass(frozen=True)
class Panel:
    """A panel: title with its display unit, its curves, how its axis is scaled ("range":
    1–99 %, "from0": 0..99 %, "log": log axis over 1–99 %), the smallest span of its axis in
    display units (a flat sensor offset is not blown up to fill the panel) and an inverted
    (depth) axis."""

    title: str
    lines: tuple[Line, ...]
    scaling: str = "range"
    min_span: float = 0.0
    inverted: bool = False


RPM_PER_RAD_S = 60 / (2 * np.pi)
TIME_PANELS = (
    Panel("depth [m MD]", (Line("hole_depth", "hole depth"), Line("bit_depth", "bit depth")), "range", 10.0, True),
    Panel("ROP [m/h]", (Line("rop", "ROP", 3600.0),), "from0", 5.0),
    Panel("hook load [kN]", (Line("hook_load", "hook load", 1e-3),), "from0", 100.0),
    Panel("WOB [kN]", (Line("wob", "WOB (surface)", 1e-3),), "range", 20.0),
    Panel("rotary speed [rpm]", (Line("rotary_speed", "surface RPM", RPM_PER_RAD_S),), "from0", 20.0),
    Panel("torque [kN·m]", (Line("surface_torque", "surface torque", 1e-3),), "from0", 5.0),
    Panel("standpipe pressure [bar]", (Line("standpipe_pressure", "SPP", 1e-5),), "from0", 10.0),
    Panel("flow [L/min]", (Line("flow_in", "flow in", 6e4), Line("flow_out", "flow out", 6e4)), "from0", 500.0),
    Panel("active pits [m³]", (Line("pit_volume", "pit volume"),), "range", 5.0),
    Panel("pit gain/loss [m³]", (Line("pit_gain", "gain (+) / loss (−)"),), "range", 2.0),
    Panel("trip tank [m³]", (Line("trip_tank", "trip tank"),), "range", 1.0),
)
DEPTH_PANELS = (
    Panel("ROP [m/h]", (Line("rop", "ROP", 3600.0),), "from0", 5.0),
    Panel("MSE in rotary drilling [MPa]\n(surface WOB and torque)",
          (Line("mse", "MSE", 1e-6), Line("hmse", "HMSE", 1e-6)), "log"),
    Panel("WOB [kN]", (Line("wob", "WOB (surface)", 1e-3),), "from0", 20.0),
    Panel("rotary speed [rpm]", (Line("rotary_speed", "surface RPM", RPM_PER_RAD_S),), "from0", 20.0),
    Panel("torque [kN·m]", (Line("surface_torque", "surface torque", 1e-3),), "from0", 5.0),
    Panel("equivalent density [sg], shale only\n(dc: an indicator)",
          (Line("pore_density", "pore (Eaton, dc)", 1 / SG), Line("fracture_density", "fracture (Eaton 1969)", 1 / SG),
           Line("ecd", "ECD", 1 / SG)), "range", 0.2),
)
ROCK_PANEL = "rock strength ε [MPa]\nE–S bounds per window (band), ε with ζ (red)"
SLOPE_PANEL = "friction-line slope μγ [-] per window"
STATE_PANEL = "rig state"
ROTARY_ONLY = {"mse", "hmse"}
"""Tracks drawn only at rows in ROTARY_DRILLING (MSE means nothing off bottom or sliding)."""


def _series(store: Store, well: str, name: str) -> tuple[np.ndarray, np.ndarray]:
    t = store.samples(well, name)[name]
    return t.index, t.values


def _broken(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x, y with a NaN after each step of x (time, or depth) longer than GAP_FACTOR × the median
    step (no bridging of gaps, nor of rows left out, e.g. MSE outside rotary drilling)."""
    if x.size < 3:
        return x, y
    step = np.diff(x)
    cut = np.flatnonzero(step > GAP_FACTOR * np.median(step)) + 1
    return np.insert(x.astype(float), cut, np.nan), np.insert(y.astype(float), cut, np.nan)


def _limits(values: np.ndarray, panel: Panel) -> tuple[float, float] | None:
    """Axis limits: the 1st–99th percentile (from 0 for "from0", ×/÷ 1.5 on a log axis),
    widened about its middle to the panel's min_span, padded 5 %."""
    v = values[np.isfinite(values)]
    if panel.scaling == "log":
        v = v[v > 0]
    if v.size == 0:
        return None
    lo, hi = (float(x) for x in np.percentile(v, [1, 99]))
    if panel.scaling == "log":
        return lo / 1.5, hi * 1.5
    if panel.scaling == "from0":
        lo = min(0.0, lo)
        hi = max(hi, lo + panel.min_span)
    else:
        lo, hi = spanned(lo, hi, panel.min_span)
    pad = 0.05 * (hi - lo) if hi > lo else max(abs(hi) * 0.05, 1e-3)
    return lo - pad, hi + pad


class _Data:
    """The store's tracks for one well, on demand; `index` is the time or hole depth axis."""

    def __init__(self, store: Store, well: str, index_kind: str):
        self.store, self.well, self.index_kind = store, well, index_kind
        self.known = set(store.channels())
        self._cache: dict[str, tuple[np.ndarray, np.ndarray]] = {}

    def get(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        if name not in self._cache:
            self._cache[name] = (_series(self.store, self.well, name) if name in self.known
                                 else (np.zeros(0), np.zeros(0)))
        return self._cache[name]

    def states_at(self, index: np.ndarray) -> np.ndarray:
        t, codes = self.get("rig_state")
        out = np.full(index.shape, int(RigState.UNKNOWN))
        _, i, j = np.intersect1d(index, t, assume_unique=True, return_indices=True)
        out[i] = codes[j]
        return out

    def line(self, line: Line) -> tuple[np.ndarray, np.ndarray]:
        """(axis, display values) of a line: time [s] for a time log, hole depth [m] for a depth log."""
        t, v = self.get(line.track)
        if line.track in ROTARY_ONLY:
            keep = self.states_at(t) == RigState.ROTARY_DRILLING
            t, v = t[keep], v[keep]
        if self.index_kind == "time":
            return t, v * line.scale
        depth_t, depth = self.get("hole_depth")
        _, i, j = np.intersect1d(depth_t, t, assume_unique=True, return_indices=True)
        return depth[i], v[j] * line.scale


def _why_empty(data: _Data, panel: Panel) -> str:
    tracks = [ln.track for ln in panel.lines]
    raw = [data.get(t)[0].size for t in tracks]
    if any(raw) and set(tracks) & ROTARY_ONLY:
        return "no samples in rotary drilling"
    if set(tracks) & {"mse", "hmse", "pore_density"} and data.get("bit_diameter")[0].size == 0:
        return "not computed: no bit size (give --bit-size)"
    if set(tracks) & {"mse", "hmse"}:
        return "not computed: needs WOB, torque, RPM and ROP > 0"
    if set(tracks) & {"pore_density", "fracture_density", "ecd"}:
        return "no pressure estimate: needs drilling rows in shale (dc), a bit size and mud density"
    names = " / ".join(ln.label for ln in panel.lines)
    return f"no {names} channel in this file"


def _rock_status(rock: Sequence) -> tuple[str | None, str | None]:
    """(rock-strength panel, slope panel): None when they show windows, else why not."""
    if not rock:
        return ("no E–S window: needs ≥ 30 rotary-drilling rows with WOB, torque, RPM, ROP and a bit size",) * 2
    valid = [w for w in rock if w.consistent]
    return (None if valid else "every E–S window refused: outside the physical bounds (see rock[].refused)"), None


def panel_status(store: Store, well: str, rock: Sequence, index_kind: str) -> dict[str, str | None]:
    """Each panel of the figure: None when it shows data, else the note it carries instead."""
    return _status(_Data(store, well, index_kind), rock)


def _status(data: _Data, rock: Sequence) -> dict[str, str | None]:
    panels = TIME_PANELS if data.index_kind == "time" else DEPTH_PANELS
    status = {p.title: None if any(data.line(ln)[1].size for ln in p.lines) else _why_empty(data, p) for p in panels}
    if data.index_kind == "depth":
        status[ROCK_PANEL], status[SLOPE_PANEL] = _rock_status(rock)
    status[STATE_PANEL] = None if data.get("rig_state")[0].size else "no rig states stored"
    return status


def _note(ax, text: str) -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", wrap=True, fontsize=9,
            color="0.3", bbox={"boxstyle": "round", "fc": "0.95", "ec": "0.7"})


def _draw_lines(ax, data: _Data, panel: Panel, vertical: bool, axis: Callable = lambda x: x) -> None:
    """The panel's curves; axis maps the index (s or m) to the plotted axis."""
    shown = []
    for ln in panel.lines:
        x, v = data.line(ln)
        if not v.size:
            continue
        x, v = _broken(x, v)
        x = axis(x)
        (ax.plot(v, x, lw=0.6, label=ln.label) if vertical else ax.plot(x, v, lw=0.6, label=ln.label))
        shown.append(v)
    limits = _limits(np.concatenate(shown), panel)
    if limits is not None:
        (ax.set_xlim if vertical else ax.set_ylim)(*limits)
    if panel.scaling == "log":
        (ax.set_xscale if vertical else ax.set_yscale)("log")
    if panel.inverted:
        ax.invert_yaxis()
    if len(panel.lines) > 1:
        ax.legend(loc="best", fontsize=7)


def _state_band(ax, data: _Data, vertical: bool, axis: Callable = lambda x: x) -> None:
    """The rig state as a colour band over the index (each sample up to the next, blank over a
    gap: rig_state.gaps), with a legend of the states present."""
    index, codes = data.get("rig_state")
    if data.index_kind == "depth":
        depth_t, depth = data.get("hole_depth")
        _, i, j = np.intersect1d(depth_t, index, assume_unique=True, return_indices=True)
        index, codes = depth[i], codes[j]
    index = axis(index)
    cmap = ListedColormap([STATE_COLOURS[s] for s in RigState])
    norm = BoundaryNorm(np.arange(len(RigState) + 1) - 0.5, len(RigState))
    edges = np.concatenate([index, [index[-1] + (index[-1] - index[-2] if index.size > 1 else 1.0)]])
    cells = np.ma.masked_array(codes, mask=gaps(edges, depth=data.index_kind == "depth"))
    grid = cells.reshape(-1, 1) if vertical else cells.reshape(1, -1)
    x, y = ([0, 1], edges) if vertical else (edges, [0, 1])
    ax.pcolormesh(x, y, grid, cmap=cmap, norm=norm, shading="flat")
    present = [s for s in RigState if np.any(codes == s)]
    ax.legend(handles=[Patch(color=STATE_COLOURS[s], label=s.label) for s in present],
              loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    (ax.set_xticks if vertical else ax.set_yticks)([])


def plot_replay(store: Store, well: str, rock: Sequence, path: Path, title: str, index_kind: str = "depth") -> Path:
    """Draw the figure for a time or depth log (module docstring) to path (PNG)."""
    data = _Data(store, well, index_kind)
    status = _status(data, rock)
    fig = _plot_time(data, status) if index_kind == "time" else _plot_depth(data, rock, status)
    fig.suptitle(title)
    return save(fig, path, dpi=100, tight=False)


def _plot_time(data: _Data, status: dict[str, str | None]):
    panels = TIME_PANELS
    fig, axes = plt.subplots(len(panels) + 1, 1, figsize=(14, 1.8 * (len(panels) + 1)), sharex=True,
                             gridspec_kw={"height_ratios": [1.6] + [1] * (len(panels) - 1) + [0.5]})
    fig.subplots_adjust(left=0.07, right=0.86, top=0.97, bottom=0.04, hspace=0.12)
    stamps = data.get("rig_state")[0]
    t0 = stamps[0] if stamps.size else 0.0
    span_s = stamps[-1] - t0 if stamps.size else 0.0
    unit, per = ("hours", 3600.0) if span_s > 2 * 3600 else ("minutes", 60.0)

    def clock(t):
        return (t - t0) / per

    for ax, panel in zip(axes, panels):
        ax.set_ylabel(panel.title, fontsize=8)
        ax.grid(alpha=0.3)
        if status[panel.title] is None:
            _draw_lines(ax, data, panel, vertical=False, axis=clock)
        else:
            _note(ax, status[panel.title])
    if status[STATE_PANEL] is None:
        _state_band(axes[-1], data, vertical=False, axis=clock)
    else:
        _note(axes[-1], status[STATE_PANEL])
    axes[-1].set_ylabel(STATE_PANEL, fontsize=8)
    axes[-1].set_xlabel(f"{unit} since {np.datetime64(int(t0), 's')} UTC")
    return fig


def _plot_depth(data: _Data, rock: Sequence, status: dict[str, str | None]):
    fig, ax = plt.subplots(1, len(DEPTH_PANELS) + 3, figsize=(24, 10), sharey=True,
                           gridspec_kw={"width_ratios": [1] * (len(DEPTH_PANELS) + 2) + [0.25]})
    fig.subplots_adjust(left=0.04, right=0.93, top=0.93, bottom=0.1, wspace=0.15)
    for a, panel in zip(ax, DEPTH_PANELS):
        a.set_xlabel(panel.title, fontsize=8)
        if status[panel.title] is None:
            _draw_lines(a, data, panel, vertical=True)
        else:
            _note(a, status[panel.title])
    rock_ax, slope_ax, state_ax = ax[len(DEPTH_PANELS):]
    rock_ax.set_xlabel(ROCK_PANEL, fontsize=8)
    slope_ax.set_xlabel(SLOPE_PANEL, fontsize=8)
    if status[ROCK_PANEL] is None:
        for w in (w for w in rock if w.consistent):
            rock_ax.fill_betweenx([w.top_m, w.base_m], max(w.epsilon_low_bound_pa, 0.0) / MPA,
                                  w.epsilon_high_bound_pa / MPA, color="tab:orange", alpha=0.3, lw=0)
            if w.epsilon_pa is not None:
                rock_ax.plot([w.epsilon_pa / MPA] * 2, [w.top_m, w.base_m], color="tab:red", lw=2)
        d, v = data.line(Line("epsilon", "EKF ε", 1e-6))
        if v.size:
            rock_ax.plot(v, d, color="tab:blue", lw=0.8, label="EKF ε")
            rock_ax.legend(loc="lower right", fontsize=7)
    else:
        _note(rock_ax, status[ROCK_PANEL])
    if status[SLOPE_PANEL] is None:
        labels = {True: "valid window", False: "refused (outside the bounds)"}
        for w in rock:
            style = {"color": "k", "lw": 2} if w.consistent else {"color": "0.6", "lw": 1.5, "ls": ":"}
            slope_ax.plot([w.mu_gamma] * 2, [w.top_m, w.base_m], label=labels.pop(w.consistent, None), **style)
        slope_ax.legend(loc="lower right", fontsize=7)
    else:
        _note(slope_ax, status[SLOPE_PANEL])
    if status[STATE_PANEL] is None:
        _state_band(state_ax, data, vertical=True)
    else:
        _note(state_ax, status[STATE_PANEL])
    state_ax.set_xlabel(STATE_PANEL, fontsize=8)
    ax[0].set_ylabel("hole depth [m MD]")
    ax[0].invert_yaxis()
    for a in ax:
        a.grid(alpha=0.3)
    return fig
