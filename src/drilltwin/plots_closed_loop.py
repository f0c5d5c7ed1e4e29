"""Figures of closed-loop auto-driller runs (`sim.closed_loop.ClosedLoopResult`): set points, bit
speed, ROP and MSE over time and over depth, and each run's path on the stability map.

Display units on the axes (kN, rpm, m/h, MPa); SI everywhere else. ROP and MSE are the
scoring windows' values (drilled depth over the window, energy at the bit per volume).
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from ._mpl import plt, save
from .control.setpoint import StabilityTable
from .plots import KN, RPM
from .sim.closed_loop import ClosedLoopResult

COLOURS = {"fixed": "#e53935", "best-fixed": "#1e88e5", "static": "#ffb300", "nmpc": "#2e7d32"}


def _colour(name: str, i: int) -> str:
    return COLOURS.get(name, f"C{i}")


def _mse_view_mpa(runs: Sequence[ClosedLoopResult]) -> float:
    """Top of the MSE axis [MPa]: 3 × the largest of the runs' median window MSE (windows in
    which the bit hardly advances, e.g. stuck, reach far higher and are clipped from view)."""
    medians = [np.nanmedian(r.windows["mse_pa"]) for r in runs if np.isfinite(r.windows["mse_pa"]).any()]
    return 3e-6 * max(medians) if medians else 1.0


def plot_time(runs: Sequence[ClosedLoopResult], path: Path, title: str) -> Path:
    """Applied WOB, applied surface speed and bit speed, ROP and MSE against time."""
    fig, ax = plt.subplots(5, 1, figsize=(11, 13), sharex=True)
    for i, r in enumerate(runs):
        c, log, win = _colour(r.name, i), r.log, r.windows
        t_min = log["t_s"] / 60
        ax[0].plot(t_min, log["wob_applied_n"] * KN, color=c, lw=1.2, label=r.name)
        ax[1].plot(t_min, log["speed_applied_rad_s"] * RPM, color=c, lw=1.2, label=r.name)
        ax[2].plot(t_min, log["bit_speed_rad_s"] * RPM, color=c, lw=0.5, alpha=0.8, label=r.name)
        ax[3].step(win["t_end_s"] / 60, win["rop_m_s"] * 3600, where="pre", color=c, lw=1.2, label=r.name)
        ax[4].step(win["t_end_s"] / 60, win["mse_pa"] / 1e6, where="pre", color=c, lw=1.2, label=r.name)
    for a, label in zip(ax, ("surface WOB set point [kN]", "surface speed set point [rpm]",
                             "bit speed [rpm]", "ROP [m/h]", "MSE at the bit [MPa]")):
        a.set_ylabel(label)
        a.grid(alpha=0.3)
    ax[0].legend(loc="best", fontsize=8)
    ax[4].set_ylim(0, _mse_view_mpa(runs))
    ax[-1].set_xlabel("time [min]")
    fig.suptitle(title)
    return save(fig, path)


def plot_depth(runs: Sequence[ClosedLoopResult], path: Path, title: str,
               layer_tops_m: Sequence[float] = ()) -> Path:
    """ROP and MSE (per scoring window) against depth, with the layer tops."""
    fig, ax = plt.subplots(1, 2, figsize=(10, 9), sharey=True)
    for i, r in enumerate(runs):
        c, win = _colour(r.name, i), r.windows
        ax[0].plot(win["rop_m_s"] * 3600, win["depth_end_m"], color=c, lw=1.2, label=r.name)
        ax[1].plot(win["mse_pa"] / 1e6, win["depth_end_m"], color=c, lw=1.2, label=r.name)
    for a, label in zip(ax, ("ROP [m/h]", "MSE at the bit [MPa]")):
        for top in layer_tops_m:
            a.axhline(top, color="k", lw=0.8, ls=":")
        a.set_xlabel(label)
        a.grid(alpha=0.3)
    ax[1].set_xlim(0, _mse_view_mpa(runs))
    ax[0].set_ylabel("bit depth [m]")
    ax[0].invert_yaxis()
    ax[0].legend(loc="best", fontsize=8)
    fig.suptitle(title)
    return save(fig, path)


def plot_stability_path(runs: Sequence[ClosedLoopResult], bands: Sequence[tuple[str, StabilityTable]],
                        path: Path, title: str) -> Path:
    """Each run's applied set points (speed against WOB) over the stable speed band
    Ω_lo(W)..Ω_hi(W) of each labelled table (e.g. one per layer)."""
    fig, ax = plt.subplots(figsize=(9, 6.5))
    styles = ("-", "--", ":", "-.")
    speeds = [r.log["speed_applied_rad_s"] for r in runs] + [t.omega_lo_rad_s[t.omega_lo_rad_s < t.omega_hi_rad_s]
                                                             for _, t in bands]
    top_rpm = 1.1 * max([float(np.max(s)) for s in speeds if s.size] + [1.0]) * RPM
    for k, (label, table) in enumerate(bands):
        wob_kn = table.wob_n * KN
        ls = styles[k % len(styles)]
        for edge, kinds, colour, name in ((table.omega_lo_rad_s, table.kinds_lo, "k", "lower"),
                                          (table.omega_hi_rad_s, table.kinds_hi, "grey", "upper")):
            inside = np.array([kind not in ("none", "unstable") for kind in kinds])  # edges inside the scan
            if np.any(inside & (edge * RPM <= top_rpm)):                           # and inside the view
                ax.plot(np.where(inside, edge * RPM, np.nan), wob_kn, color=colour, ls=ls, lw=1.5,
                        label=f"{label}: {name} stability edge")
    for i, r in enumerate(runs):
        c, log = _colour(r.name, i), r.log
        x, y = log["speed_applied_rad_s"] * RPM, log["wob_applied_n"] * KN
        ax.plot(x, y, color=c, lw=1.0, alpha=0.8, label=r.name)
        if x.size:
            ax.plot(x[0], y[0], "o", color=c, ms=6)
            ax.plot(x[-1], y[-1], "s", color=c, ms=7)
    ax.set_xlim(0, top_rpm)
    ax.set_xlabel("surface rotary speed [rpm] (o start, ■ end)")
    ax.set_ylabel("surface WOB [kN]")
    ax.set_title(title)
    ax.legend(loc="best", fontsize=7, framealpha=0.9)
    ax.grid(alpha=0.3)
    return save(fig, path)
