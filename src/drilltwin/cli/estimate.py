"""`drilltwin estimate`: the E–S diagram (Detournay) of a drilling log, by depth window, with a
depth plot and the diagram.

Any log drilltwin.io.read.read_log reads. Only rotary-drilling rows are used (rig states,
drilltwin.estimate.rig_state), with the bit's WOB and torque separated from the string's
friction (drilltwin.estimate.bit_loads: downhole channels, off-bottom torque, or the Johancsik
soft-string model along the MD/TVD path). Windows that break the physical bounds
(drilltwin.estimate.es_diagram.refusal) are kept with their reason, never reported as valid.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.console import Console

from ..estimate.bit_loads import DEFAULT_FRICTION_FACTOR, BitLoadMethod, bit_loads_from_channels
from ..estimate.es_diagram import SEDIMENTARY, DepthWindowFit, es_points, fit_by_depth
from ..estimate.rig_state import RigState, classify_rig_states
from ..io.read import read_log
from ..plan.report import json_safe
from .common import cli, error, escape, grid, json_record, quantity, said
from ..io.folders import output_folder

NEEDED = ("wob", "surface_torque", "rop", "rotary_speed")
STATE_INPUTS = {"hole_depth": "hole_depth_m", "bit_depth": "bit_depth_m", "block_position": "block_position_m",
                "hook_load": "hook_load_n", "rotary_speed": "rotary_speed_rad_s", "flow_in": "flow_in_m3_s",
                "standpipe_pressure": "standpipe_pressure_pa", "wob": "wob_n", "rop": "rop_m_s"}


def read_drilling_rows(path: Path, bit_diameter_m: float | None = None,
                       friction_factor: float = DEFAULT_FRICTION_FACTOR):
    """The rotary-drilling rows of a drilling log with the bit's loads, SI, sorted by depth: a
    DataFrame of depth_m, wob_n and torque_nm (the bit's), friction_torque_nm (taken off the
    surface torque), rop_m_s, omega_rad_s, diameter_m and method (BitLoadMethod code per row),
    and a dict of counts and notes. bit_diameter_m [m] where the log has no bit size. ValueError
    (one line, naming the file) when a channel is missing or no row can be used."""
    import pandas as pd

    path = Path(path)
    log = read_log(path)
    missing = [name for name in NEEDED if name not in log.values]
    if missing:
        raise ValueError(f"{path}: no {', '.join(missing)} channel (has: {', '.join(log.channels)}); the E–S "
                         "diagram needs WOB, surface torque, ROP and rotary speed")
    ch = {name: np.where(log.valid[name], log.values[name], np.nan) for name in log.channels}
    if log.index_kind == "depth":
        ch["hole_depth"] = np.asarray(log.index, float)
    if "hole_depth" not in ch:
        raise ValueError(f"{path}: no hole_depth channel (has: {', '.join(log.channels)}); E–S windows are by depth")
    if not np.isfinite(ch.get("bit_diameter", np.nan)).any():
        if bit_diameter_m is None:
            raise ValueError(f"{path}: the log has no bit size; give it with --bit-size (e.g. --bit-size '8.5 in')")
        ch["bit_diameter"] = np.full(len(log), bit_diameter_m)
    codes = classify_rig_states(time_s=log.index if log.index_kind == "time" else None,
                                **{arg: ch[name] for name, arg in STATE_INPUTS.items() if name in ch})
    loads = bit_loads_from_channels(ch, off_bottom_rotating=codes == RigState.ROTATING_OFF_BOTTOM,
                                    friction_factor=friction_factor)
    drilling = codes == RigState.ROTARY_DRILLING
    with np.errstate(invalid="ignore"):
        keep = drilling & loads.usable & (ch["rop"] > 0) & np.isfinite(ch["hole_depth"]) & (ch["bit_diameter"] > 0)
    methods, n = np.unique(loads.method[keep], return_counts=True)
    counts = {"rows_read": log.report.rows, "rows_in_log": len(log), "rows_rotary_drilling": int(drilling.sum()),
              "rows_used": int(keep.sum()),
              "rows_drilling_without_bit_loads": int((drilling & ~loads.usable).sum()),
              "bit_load_methods": {BitLoadMethod(m).name.lower(): int(k) for m, k in zip(methods, n)},
              "bit_load_notes": list(loads.notes)}
    if not keep.any():
        raise ValueError(f"{path}: no usable rows: {len(log)} rows, {counts['rows_rotary_drilling']} in rotary "
                         "drilling, none with bit WOB, bit torque, ROP and rotary speed > 0")
    order = np.argsort(ch["hole_depth"][keep], kind="stable")
    data = pd.DataFrame({"depth_m": ch["hole_depth"][keep], "wob_n": loads.wob_n[keep],
                         "torque_nm": loads.torque_nm[keep], "friction_torque_nm": loads.friction_torque_nm[keep],
                         "rop_m_s": ch["rop"][keep],
                         "omega_rad_s": ch["rotary_speed"][keep], "diameter_m": ch["bit_diameter"][keep],
                         "method": loads.method[keep]})
    return data.iloc[order].reset_index(drop=True), counts


def _interval(value: float | None, ci, scale: float = 1.0) -> tuple[float, float, float] | None:
    """A table cell: (value, interval low, high) times scale; None when there is no value."""
    return None if value is None else (value * scale, ci[0] * scale, ci[1] * scale)


def _shown(digits: int):
    """The formatter of an _interval cell: '12.3 [10.1, 14.0]', '—' for None."""
    return lambda v: "—" if v is None else f"{v[0]:.{digits}f} [{v[1]:.{digits}f}, {v[2]:.{digits}f}]"


def _range(values: np.ndarray, tail: float = 0.005) -> tuple[float, float]:
    """The quantiles tail and 1 − tail of the finite values: axis limits that leave out the
    extremes (points at a near-zero depth of cut have huge E and S)."""
    lo, hi = np.quantile(values[np.isfinite(values)], [tail, 1 - tail])
    return float(lo), float(hi)


def _plot(fits: list[DepthWindowFit], depth, e, s, out: Path, title: str, zeta: float | None) -> tuple[Path, Path]:
    """The depth plot (E, S; ε, μγ and η of the windows within the physical bounds) and the
    E–S diagram with each window's friction line (refused windows grey, dashed)."""
    from .._mpl import plt, save

    mpa = 1e-6
    valid = [f for f in fits if f.refused is None]
    mid = np.array([0.5 * (f.top_m + f.base_m) for f in valid])
    fig, ax = plt.subplots(1, 4, figsize=(14, 10), sharey=True)
    ax[0].plot(e * mpa, depth, ",", alpha=0.4, label="E")
    ax[0].plot(s * mpa, depth, ",", alpha=0.4, label="S")
    ax[0].set_xscale("log")
    lo_es, hi_es = _range(np.concatenate([e, s]) * mpa)
    ax[0].set_xlim(lo_es / 1.5, hi_es * 1.5)
    ax[0].set_xlabel("E, S [MPa] (bit loads)")
    ax[0].legend(markerscale=20)
    if valid:
        hi = np.array([f.line.epsilon_bounds_pa[1] for f in valid]) * mpa
        for k, f in enumerate(valid):                  # one band per window: refused ones stay blank
            span = [f.top_m, f.base_m]
            ax[1].fill_betweenx(span, f.line.epsilon_bounds_pa[0] * mpa, f.line.epsilon_bounds_pa[1] * mpa,
                                color="C0", alpha=0.3, label="E0 < ε ≤ E (5 %)" if k == 0 else None)
            ax[3].fill_betweenx(span, *f.line.efficiency_bounds, color="C0", alpha=0.3,
                                label="E0/E .. E(5 %)/E" if k == 0 else None)
        cut = [(m, f.line) for m, f in zip(mid, valid) if f.line.epsilon_pa is not None]
        if cut:
            eps = np.array([line.epsilon_pa for _, line in cut]) * mpa
            ci = np.array([line.epsilon_ci for _, line in cut]) * mpa
            ax[1].errorbar(eps, [m for m, _ in cut], xerr=np.abs(ci.T - eps), fmt="o", ms=3,
                           label=f"ε, cutting point (ζ = {zeta:g})")
            ax[3].plot([line.efficiency for _, line in cut], [m for m, _ in cut], "o", ms=3, label="ε/E")
        ax[1].set_xlim(0.0, 1.2 * float(np.quantile(hi, 0.9)))
        ax[1].legend(fontsize=8)
        mg = np.array([f.line.mu_gamma for f in valid])
        mg_ci = np.array([f.line.mu_gamma_ci for f in valid])
        ax[2].errorbar(mg, mid, xerr=np.abs(mg_ci.T - mg), fmt="o", ms=3)
        ax[3].legend(fontsize=8)
    else:
        for a in ax[1:]:
            a.text(0.5, 0.5, f"all {len(fits)} windows refused\n(outside the physical bounds)", ha="center",
                   va="center", transform=a.transAxes)
    ax[1].set_xlabel("ε [MPa]")
    ax[2].set_xlim(0.0, 2.2)
    ax[2].set_xlabel("μγ (slope of the friction line) [-]")
    ax[3].set_xlim(0.0, 1.5)
    ax[3].set_xlabel("drilling efficiency η (median) [-]")
    ax[0].invert_yaxis()
    ax[0].set_ylabel("measured depth [m]")
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle(f"{title}: {len(valid)} of {len(fits)} windows within the physical bounds")
    depth_png = save(fig, out / "es_depth.png")

    fig, ax = plt.subplots(figsize=(8, 7))
    sc = ax.scatter(s * mpa, e * mpa, c=depth, s=2, cmap="viridis", alpha=0.5)
    for f in fits:
        x = s[(depth >= f.top_m) & (depth < f.base_m)]
        xs = np.array([x.min(), x.max()])
        style = dict(color="0.6", ls="--") if f.refused else dict(color="k", ls="-")
        ax.plot(xs * mpa, (f.line.e0_pa + f.line.mu_gamma * xs) * mpa, lw=0.8, **style)
    ax.set_xlim(0.0, 1.1 * _range(s * mpa)[1])
    ax.set_ylim(0.0, 1.1 * _range(e * mpa)[1])
    fig.colorbar(sc, label="measured depth [m]")
    ax.set_xlabel("drilling strength S = W/(ad) [MPa]")
    ax.set_ylabel("specific energy E = 2T/(a²d) [MPa]")
    ax.set_title(f"{title}: E–S diagram, friction lines per window (grey dashed: refused)")
    ax.grid(alpha=0.3)
    return depth_png, save(fig, out / "es_diagram.png")


@cli.command("estimate")
def estimate_cmd(
    file: Path = typer.Argument(..., help="Drilling log (CSV, LAS, WITSML), e.g. USROP_A_1_N-S_F-7d.csv."),
    out: Path = typer.Option(Path("out/estimate"), help="Folder for the plots and the JSON."),
    window: str = typer.Option("20 m", help="Depth window of each friction-line fit."),
    zeta: Optional[float] = typer.Option(None, min=0.01, max=5.0,
                                         help="ζ of the bit, for the cutting-point ε = E0/(1 − μγζ); "
                                              "without it only the bounds E0 < ε ≤ E are given."),
    block: str = typer.Option("1 m", help="Bootstrap block length along depth (correlation length of the log)."),
    n_boot: int = typer.Option(200, min=50, max=5000, help="Bootstrap resamples per window."),
    bit_size: Optional[str] = typer.Option(None, "--bit-size", help="Bit diameter when the log has none, e.g. '8.5 in'."),
    friction_factor: float = typer.Option(DEFAULT_FRICTION_FACTOR, min=0.0, max=1.0,
                                          help="Soft-string friction factor, where the string friction comes "
                                               "from the Johancsik model (Johancsik et al. 1984: 0.25-0.40 in "
                                               "water-base mud)."),
    as_json: bool = typer.Option(False, "--json", help="Print the results as JSON on stdout."),
) -> None:
    """E–S diagram (Detournay et al. 2008) of a drilling log: E = 2T/(a²d), S = W/(ad) per
    rotary-drilling point with the bit's loads, a robust friction line E = E0 + μγS per depth
    window with bootstrap intervals, ε and the drilling efficiency; windows outside the
    physical bounds are refused with their reason."""
    window_m = quantity(window, "length", "--window", 0.0)
    block_m = quantity(block, "length", "--block", 0.0)
    bit_m = quantity(bit_size, "length", "--bit-size", None)
    if not (window_m > 0 and block_m > 0):
        error(f"--window and --block must be > 0 m (got {window_m:g} m, {block_m:g} m)")
    try:
        data, counts = read_drilling_rows(file, bit_m, friction_factor)
        depth = data["depth_m"].to_numpy()
        e, s, _ = es_points(data["wob_n"], data["torque_nm"], data["rop_m_s"], data["omega_rad_s"], data["diameter_m"])
        spacing = float(np.median(np.diff(depth))) if depth.size > 1 else block_m
        fits = fit_by_depth(depth, e, s, window_m, zeta, block=max(1, round(block_m / max(spacing, 1e-6))),
                            n_boot=n_boot)
    except (ValueError, FileNotFoundError) as exc:
        error(str(exc))
    if not fits:
        error(f"{file}: no depth window of {window_m:g} m holds 30 or more usable drilling points "
              f"({depth.size} points in all); try a longer --window")
    output_folder(out)
    title = file.stem
    depth_png, diagram_png = _plot(fits, depth, e, s, out, title, zeta)
    valid = [f for f in fits if f.refused is None]
    report = {
        "file": str(file), **counts, "window_m": window_m, "zeta": zeta, "friction_factor": friction_factor,
        "bounds": {"e0_pa": [0.0, None], "mu_gamma": list(SEDIMENTARY.mu_gamma),
                   "epsilon_pa": list(SEDIMENTARY.epsilon_pa)},
        "windows_valid": len(valid), "windows_refused": len(fits) - len(valid),
        "windows": [{"top_m": f.top_m, "base_m": f.base_m, "refused": f.refused} | json_safe(f.line.to_dict())
                    for f in fits],
        "files": {"depth_plot": str(depth_png), "diagram": str(diagram_png), "json": str(out / "estimate.json")},
    }
    (out / "estimate.json").write_text(json.dumps(report, indent=2))
    if as_json:
        typer.echo(json.dumps(json_record(report), indent=2))
        return
    def span(digits: int):
        return lambda v: f"{v[0]:.{digits}f}..{v[1]:.{digits}f}"

    table = grid(f"{title}: friction line per {said(window_m, 'm', 'm')}, bit loads ({fits[0].line.level:.0%} "
                 "intervals)", {"depth (m)": lambda v: f"{v[0]:.0f}-{v[1]:.0f}", "E0 (MPa)": _shown(1),
                                "μγ": _shown(2), "E0 < ε ≤ E5% (MPa)": span(1),
                                "ε, cutting point (MPa)": _shown(1),
                                "η": lambda v: span(2)(v) if len(v) == 2 else _shown(2)(v), "points": None,
                                "refused": None},
                 [((f.top_m, f.base_m), _interval(f.line.e0_pa, f.line.e0_ci, 1e-6),
                   _interval(f.line.mu_gamma, f.line.mu_gamma_ci),
                   tuple(b / 1e6 for b in f.line.epsilon_bounds_pa),
                   _interval(f.line.epsilon_pa, f.line.epsilon_ci, 1e-6),
                   _interval(f.line.efficiency, f.line.efficiency_ci) or tuple(f.line.efficiency_bounds),
                   f.line.n_points, f.refused or "—") for f in fits],
                 ["dim" if f.refused else None for f in fits])
    c = Console()
    c.print(table)
    methods = ", ".join(f"{n} {m}" for m, n in counts["bit_load_methods"].items())
    c.print(f"{counts['rows_used']} of {counts['rows_in_log']} rows used (rotary drilling, bit loads > 0; "
            f"{counts['rows_read']} rows in the file); bit loads: {methods}. {len(valid)} of {len(fits)} windows "
            "within the physical bounds; refused windows are listed with their reason and are not estimates.")
    for note in counts["bit_load_notes"]:
        c.print(escape(f"  {note}"))
    c.print(escape(f"wrote {depth_png}, {diagram_png}, {out / 'estimate.json'}"))
