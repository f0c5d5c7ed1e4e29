"""`drilltwin estimate`: the E–S diagram (Detournay) of a depth-based drilling log, by depth
window, with a depth plot and the diagram.

The Volve USROP CSV is read with the project's log reader (drilltwin.io.logs). Its torque is
the surface torque: it includes the drill string's friction, so E, and ε derived from it, are upper bounds on the bit's values.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from ..estimate.es_diagram import DepthWindowFit, es_points, fit_by_depth
from ..io.logs import read_csv
from ..plan.report import json_safe
from .common import cli, console, quantity

ES_CHANNELS = {"wob": "wob_n", "surface_torque": "torque_nm", "rop": "rop_m_s",
               "rotary_speed": "omega_rad_s", "bit_diameter": "diameter_m"}


def read_depth_log(path: Path):
    """The channels E–S needs from a Volve USROP depth file, in SI (depth m, WOB N, torque N·m,
    ROP m/s, speed rad/s, bit diameter m), through the project's log reader
    (drilltwin.io.logs, preset "volve-usrop"); the rows kept are those with every channel
    valid and > 0 (on bottom, rotating). Returns (DataFrame, rows read)."""
    import pandas as pd

    log = read_csv(path, "volve-usrop")
    keep = np.ones(len(log), bool)
    for name in ES_CHANNELS:
        keep &= log.valid[name] & (np.where(log.valid[name], log.values[name], 0.0) > 0)
    data = {"depth_m": log.index[keep]} | {si: log.values[name][keep] for name, si in ES_CHANNELS.items()}
    return pd.DataFrame(data), log.report.rows


def _range(values: np.ndarray, tail: float = 0.005) -> tuple[float, float]:
    """The quantiles tail and 1 − tail of the finite values: axis limits that leave out the
    extremes (points at a near-zero depth of cut have huge E and S)."""
    lo, hi = np.quantile(values[np.isfinite(values)], [tail, 1 - tail])
    return float(lo), float(hi)


def _plot(fits: list[DepthWindowFit], depth, e, s, out: Path, title: str, zeta: float | None) -> tuple[Path, Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    mpa = 1e-6
    mid = np.array([0.5 * (f.top_m + f.base_m) for f in fits])
    fig, ax = plt.subplots(1, 4, figsize=(14, 10), sharey=True)
    ax[0].plot(e * mpa, depth, ",", alpha=0.4, label="E")
    ax[0].plot(s * mpa, depth, ",", alpha=0.4, label="S")
    ax[0].set_xscale("log")
    lo_es, hi_es = _range(np.concatenate([e, s]) * mpa)
    ax[0].set_xlim(lo_es / 1.5, hi_es * 1.5)
    ax[0].set_xlabel("E, S [MPa] (surface torque)")
    ax[0].legend(markerscale=20)
    lo = np.array([f.line.epsilon_bounds_pa[0] for f in fits]) * mpa
    hi = np.array([f.line.epsilon_bounds_pa[1] for f in fits]) * mpa
    ax[1].fill_betweenx(mid, lo, hi, alpha=0.3, step="mid", label="E0 < ε ≤ E (5 %)")
    cut = [(m, f.line) for m, f in zip(mid, fits) if f.line.epsilon_pa is not None]
    if cut:
        eps = np.array([line.epsilon_pa for _, line in cut]) * mpa
        ci = np.array([line.epsilon_ci for _, line in cut]) * mpa
        ax[1].errorbar(eps, [m for m, _ in cut], xerr=np.abs(ci.T - eps), fmt="o", ms=3,
                       label=f"ε, cutting point (ζ = {zeta:g})")
    ax[1].set_xlim(0.0, 1.2 * np.nanquantile(hi, 0.9))
    ax[1].set_xlabel("ε [MPa]")
    ax[1].legend(fontsize=8)
    mg = np.array([f.line.mu_gamma for f in fits])
    mg_ci = np.array([f.line.mu_gamma_ci for f in fits])
    ax[2].errorbar(mg, mid, xerr=np.abs(mg_ci.T - mg), fmt="o", ms=3)
    lo_mg, hi_mg = _range(mg, 0.05)
    ax[2].set_xlim(lo_mg - 0.2 * (hi_mg - lo_mg), hi_mg + 0.2 * (hi_mg - lo_mg))
    ax[2].set_xlabel("μγ (slope of the friction line) [-]")
    eff = np.array([f.line.efficiency_bounds for f in fits])
    ax[3].fill_betweenx(mid, eff[:, 0], eff[:, 1], alpha=0.3, step="mid", label="E0/E .. E(5 %)/E")
    if cut:
        ax[3].plot([line.efficiency for _, line in cut], [m for m, _ in cut], "o", ms=3, label="ε/E")
    ax[3].set_xlim(0.0, 1.5)
    ax[3].set_xlabel("drilling efficiency η (median) [-]")
    ax[3].legend(fontsize=8)
    ax[0].invert_yaxis()
    ax[0].set_ylabel("measured depth [m]")
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    depth_png = out / "es_depth.png"
    fig.savefig(depth_png, dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 7))
    sc = ax.scatter(s * mpa, e * mpa, c=depth, s=2, cmap="viridis", alpha=0.5)
    for f in fits:
        x = s[(depth >= f.top_m) & (depth < f.base_m)]
        xs = np.array([x.min(), x.max()])
        ax.plot(xs * mpa, (f.line.e0_pa + f.line.mu_gamma * xs) * mpa, "k-", lw=0.8)
    ax.set_xlim(0.0, 1.1 * _range(s * mpa)[1])
    ax.set_ylim(0.0, 1.1 * _range(e * mpa)[1])
    fig.colorbar(sc, label="measured depth [m]")
    ax.set_xlabel("drilling strength S = W/(ad) [MPa]")
    ax.set_ylabel("specific energy E = 2T/(a²d) [MPa]")
    ax.set_title(f"{title}: E–S diagram, friction lines per window")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    diagram_png = out / "es_diagram.png"
    fig.savefig(diagram_png, dpi=110)
    plt.close(fig)
    return depth_png, diagram_png


@cli.command("estimate")
def estimate_cmd(
    file: Path = typer.Argument(..., help="Volve USROP depth CSV, e.g. USROP_A_1_N-S_F-7d.csv."),
    out: Path = typer.Option(Path("out/estimate"), help="Folder for the plots and the JSON."),
    window: str = typer.Option("20 m", help="Depth window of each friction-line fit."),
    zeta: Optional[float] = typer.Option(None, min=0.01, max=5.0,
                                         help="ζ of the bit, for the cutting-point ε = E0/(1 − μγζ); "
                                              "without it only the bounds E0 < ε ≤ E are given."),
    block: str = typer.Option("1 m", help="Bootstrap block length along depth (correlation length of the log)."),
    n_boot: int = typer.Option(200, min=50, max=5000, help="Bootstrap resamples per window."),
    as_json: bool = typer.Option(False, "--json", help="Print the results as JSON on stdout."),
) -> None:
    """E–S diagram (Detournay et al. 2008) of a depth log: E = 2T/(a²d), S = W/(ad) per point,
    a robust friction line E = E0 + μγS per depth window with bootstrap intervals, ε and the
    drilling efficiency. Surface torque includes string friction: E is an upper bound."""
    window_m = quantity(window, "length", "--window", 0.0)
    block_m = quantity(block, "length", "--block", 0.0)
    if not (window_m > 0 and block_m > 0):
        console.print(f"[red]error:[/red] --window and --block must be > 0 m (got {window_m:g} m, {block_m:g} m)")
        raise typer.Exit(2)
    try:
        data, n_read = read_depth_log(file)
        depth = data["depth_m"].to_numpy()
        e, s, _ = es_points(data["wob_n"], data["torque_nm"], data["rop_m_s"], data["omega_rad_s"], data["diameter_m"])
        spacing = float(np.median(np.diff(depth))) if depth.size > 1 else block_m
        fits = fit_by_depth(depth, e, s, window_m, zeta, block=max(1, round(block_m / spacing)), n_boot=n_boot)
    except (ValueError, FileNotFoundError) as exc:
        console.print(f"[red]error:[/red] {exc}")
        raise typer.Exit(2)
    if not fits:
        console.print(f"[red]error:[/red] no depth window of {window_m:g} m holds enough drilling points")
        raise typer.Exit(2)
    out.mkdir(parents=True, exist_ok=True)
    title = file.stem
    depth_png, diagram_png = _plot(fits, depth, e, s, out, title, zeta)
    report = {
        "file": str(file), "rows_read": n_read, "rows_used": int(depth.size), "window_m": window_m, "zeta": zeta,
        "note": "surface torque includes drill-string friction: E and epsilon are upper bounds on the bit's",
        "windows": [{"top_m": f.top_m, "base_m": f.base_m} | json_safe(f.line.to_dict()) for f in fits],
        "files": {"depth_plot": str(depth_png), "diagram": str(diagram_png), "json": str(out / "estimate.json")},
    }
    (out / "estimate.json").write_text(json.dumps(report, indent=2))
    if as_json:
        typer.echo(json.dumps(report, indent=2))
        return
    table = Table(title=f"{title}: friction line per {window_m:g} m (MPa; {fits[0].line.level:.0%} intervals)")
    for col in ("depth (m)", "E0", "μγ", "E0 < ε ≤ E5%", "ε (cutting point)", "η", "points", "line?"):
        table.add_column(col)
    for f in fits:
        line = f.line
        eps = "—" if line.epsilon_pa is None else \
            f"{line.epsilon_pa / 1e6:.1f} [{line.epsilon_ci[0] / 1e6:.1f}, {line.epsilon_ci[1] / 1e6:.1f}]"
        eta = f"{line.efficiency:.2f}" if line.efficiency is not None else \
            f"{line.efficiency_bounds[0]:.2f}..{line.efficiency_bounds[1]:.2f}"
        table.add_row(f"{f.top_m:.0f}-{f.base_m:.0f}",
                      f"{line.e0_pa / 1e6:.1f} [{line.e0_ci[0] / 1e6:.1f}, {line.e0_ci[1] / 1e6:.1f}]",
                      f"{line.mu_gamma:.2f} [{line.mu_gamma_ci[0]:.2f}, {line.mu_gamma_ci[1]:.2f}]",
                      f"{line.epsilon_bounds_pa[0] / 1e6:.1f}..{line.epsilon_bounds_pa[1] / 1e6:.1f}", eps, eta,
                      str(line.n_points), "yes" if line.consistent else "no")
    c = Console()
    c.print(table)
    c.print(f"{depth.size} of {n_read} rows used (on bottom, rotating); {sum(f.line.consistent for f in fits)} of "
            f"{len(fits)} windows look like a friction line (μγ > 0, E0 < E5%). Surface torque includes string "
            "friction: E and ε are upper bounds on the bit's.")
    c.print(f"wrote {depth_png}, {diagram_png}, {out / 'estimate.json'}")
