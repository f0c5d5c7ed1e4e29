"""Figures of the well-operations commands (matplotlib PNG): pore-pressure window, trip envelope,
MPD demo. Display units on the axes: specific gravity (sg = g/cm³ equivalent density), m/min, bar."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._mpl import plt, save
from ..physics.pore_pressure import G0, PorePressureProfile


def sg(pressure_pa: np.ndarray, depth_m: np.ndarray) -> np.ndarray:
    """Equivalent density [sg] of a pressure at a depth."""
    return np.asarray(pressure_pa) / (1000.0 * G0 * np.asarray(depth_m))


def plot_pore_pressure(p: PorePressureProfile, mud_sg: np.ndarray, path: Path, title: str) -> Path:
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 8), sharey=True)
    ax1.semilogx(p.dc, p.depth_m, ".", ms=3, label="dc (bin medians)")
    ax1.semilogx(p.trend.value(p.depth_m), p.depth_m, "k--", label="normal trend")
    ax1.axhspan(p.trend.top_m, p.trend.base_m, color="0.9", label="normal interval")
    ax1.set_xlabel("corrected d-exponent dc [-]")
    ax1.set_ylabel("true vertical depth [m]")
    ax1.invert_yaxis()
    ax1.legend(loc="lower left")
    z = p.depth_m
    ax2.plot(sg(p.normal_pa, z), z, color="0.6", label="normal pore pressure")
    ax2.plot(sg(p.pore_pa, z), z, "b", label="pore pressure (Eaton, dc)")
    if p.hmse_pore_pa is not None:
        ax2.plot(sg(p.hmse_pore_pa, z), z, "c", lw=0.8, label="pore pressure (HMSE trend)")
    ax2.plot(sg(p.frac_pa, z), z, "r", label="fracture (Eaton 1969)")
    ax2.plot(sg(p.overburden_pa, z), z, "k", label="overburden")
    ax2.plot(mud_sg, z, "g", drawstyle="steps-post", label="mud density")
    ax2.set_xlabel("equivalent density [sg]")
    ax2.legend(loc="lower left", fontsize=8)
    fig.suptitle(title)
    return save(fig, path)


def plot_trip_envelope(data: dict, path: Path, title: str) -> Path:
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 7), sharey=True)
    bits = np.asarray(data["bit_depth_m"])
    for key, colour, label in (("pull", "b", "pulling out (swab vs pore)"), ("run", "r", "running in (surge vs fracture)")):
        speed = np.array([np.nan if v is None else v for v in data[key]["max_speed_m_s"]]) * 60.0
        ax1.plot(speed, bits, colour, label=label)
        if data[key]["td_only_speed_m_s"] is not None:
            ax1.axvline(data[key]["td_only_speed_m_s"] * 60.0, color=colour, ls=":",
                        label=f"{label.split(' (')[0]}: bottom-hole-only calculation")
    ax1.set_xlabel("largest steady pipe speed [m/min]")
    ax1.set_ylabel("bit depth [m]")
    ax1.invert_yaxis()
    ax1.legend(fontsize=8, loc="lower right")
    z = np.asarray(data["profile"]["depth_m"])
    ax2.plot(np.asarray(data["profile"]["pore_sg"]), z, "b", label="pore pressure")
    ax2.plot(np.asarray(data["profile"]["frac_sg"]), z, "r", label="fracture pressure")
    ax2.plot(np.asarray(data["profile"]["swab_sg"]), z, "b--", label="equivalent density, pulling at the safe speed")
    ax2.plot(np.asarray(data["profile"]["surge_sg"]), z, "r--", label="equivalent density, running at the safe speed")
    ax2.axvline(data["mud_sg"], color="g", label="static mud")
    ax2.axhline(data["shoe_m"], color="0.5", ls="-.", label="casing shoe")
    ax2.set_xlabel("equivalent density [sg], bit at total depth")
    ax2.legend(fontsize=8, loc="lower left")
    fig.suptitle(title)
    return save(fig, path)


def plot_mpd(connection, uncontrolled, kick, target_pa: float, pore_pa: float, path: Path, title: str) -> Path:
    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=False)
    ax = axes[0]
    ax.plot(connection.time_s / 60, (connection.bottomhole_pa - target_pa) / 1e5, "b", label="choke controller")
    ax.plot(uncontrolled.time_s / 60, (uncontrolled.bottomhole_pa - target_pa) / 1e5, "0.5", label="fixed choke")
    ax2 = ax.twinx()
    ax2.plot(connection.time_s / 60, connection.pump_m3_s * 60e3, "k:", lw=0.8)
    ax2.set_ylabel("pump rate [L/min]")
    ax.set_ylabel("BHP − target [bar]")
    ax.set_title("connection: pumps down, off, up")
    ax.legend(fontsize=8)
    ax = axes[1]
    ax.plot(kick.time_s / 60, kick.bottomhole_pa / 1e5, "b", label="bottom-hole pressure")
    ax.axhline(pore_pa / 1e5, color="r", ls="--", label="kick-zone pore pressure")
    ax.axhline(target_pa / 1e5, color="0.5", ls=":", label="initial target")
    ax.set_ylabel("pressure [bar]")
    ax.set_title("kick: the controller raises the target until the influx stops")
    ax.legend(fontsize=8)
    ax = axes[2]
    ax.plot(kick.time_s / 60, kick.influx_m3_s * 60e3, "r", label="influx rate [L/min]")
    ax.set_ylabel("influx rate [L/min]")
    ax.set_xlabel("time [min]")
    ax3 = ax.twinx()
    ax3.plot(kick.time_s / 60, kick.influx_m3, "k", label="influx volume")
    ax3.set_ylabel("influx volume [m³]")
    fig.suptitle(title)
    return save(fig, path)
