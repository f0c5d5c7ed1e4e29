"""Figures and files for the lab experiments: one PNG per experiment (display units on the axes:
kN, mm, mm/s, rpm, MPa), the record as CSV and the summary as JSON. The drill-off figure draws
both fits the summary scores, Maurer's quadratic and the straight line, and names the better."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .._mpl import plt
from .._mpl import save as save_png
from .experiments import Experiment

RPM = 60 / (2 * math.pi)


def _tracks(ax, t, rows):
    for a, (label, series) in zip(ax, rows):
        for name, y, style in series:
            a.plot(t, y, style, lw=0.7, label=name)
        a.set_ylabel(label)
        a.grid(alpha=0.3)
        if len(series) > 1:
            a.legend(loc="upper right", fontsize=8)
    ax[-1].set_xlabel("time [s]")


def plot(experiment: Experiment, path: Path) -> Path:
    """The experiment's figure as PNG at path."""
    rec, s = experiment.record, experiment.summary
    t = rec.t_s
    if experiment.name == "drill-off test":
        fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
        w, rop, fit = experiment.extra["wob_n"], experiment.extra["rop_m_s"], experiment.extra["fit"]
        grid = np.linspace(0, w.max() * 1.05, 200)
        r2 = {"maurer": fit.r_squared, "line": s["straight_line_r_squared"]}
        better = max(r2, key=r2.get)
        mark = {k: " (better fit)" if k == better else "" for k in r2}
        ax[0].plot(w / 1e3, rop * 1e3, "o", label="virtual rig")
        ax[0].plot(grid / 1e3, fit.predict(grid) * 1e3, "-", lw=2.0 if better == "maurer" else 1.0,
                   label=f"Maurer fit, R² = {r2['maurer']:.3f}{mark['maurer']}")
        line = np.polyval(np.polyfit(w, rop, 1), grid)          # the summary's straight line over the points
        shown = line >= 0
        ax[0].plot(grid[shown] / 1e3, line[shown] * 1e3, "--", lw=2.0 if better == "line" else 1.0,
                   label=f"straight line, R² = {r2['line']:.3f}{mark['line']}")
        ax[0].set(xlabel="WOB (load cell) [kN]", ylabel="ROP [mm/s]", title=f"drill-off test in {s['rock']}")
        ax[0].legend()
        ax[1].plot(t, rec["wob_sensor"] / 1e3, lw=0.5)
        ax[1].set(xlabel="time [s]", ylabel="WOB [kN]")
        for a in ax:
            a.grid(alpha=0.3)
    elif experiment.name == "bit bounce":
        fig, ax = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
        _tracks(ax, t, [("WOB [kN]", [("load cell", rec["wob_sensor"] / 1e3, "-"),
                                      ("set point", np.full(t.size, s["wob_set_n"] / 1e3), "--")]),
                        ("torque [N·m]", [("VFD", rec["torque_sensor"], "-")]),
                        ("rotary speed [rpm]", [("encoder", rec["rotary_speed_sensor"] * RPM, "-")])])
        verdict = "bit bounce" if s["bouncing"] else "no bounce"
        fig.suptitle(f"{s['rock']}, {s['rpm']:.0f} rpm, {s['wob_set_n'] / 1e3:g} kN: {verdict} "
                     f"(off bottom {100 * s['off_bottom_fraction']:.0f} %)")
    elif experiment.name == "heave superposition":
        fig, ax = plt.subplots(3, 1, figsize=(11, 8), sharex=True)
        _tracks(ax, t, [("bit position [mm]", [("MDT", rec["bit_position_sensor"] * 1e3, "-")]),
                        ("hydraulic force [kN]", [("", rec["hydraulic_force_n"] / 1e3, "-")]),
                        ("chamber pressure [bar]", [("advance", rec["advance_pa"] / 1e5, "-"),
                                                    ("retract", rec["retract_pa"] / 1e5, "-")])])
        fig.suptitle(f"heave superposition: air spring {s['air_spring_n_m'] / 1e3:.0f} kN/m "
                     f"(isothermal {s['air_spring_isothermal_n_m'] / 1e3:.0f}, adiabatic "
                     f"{s['air_spring_adiabatic_n_m'] / 1e3:.0f})")
    elif experiment.name == "kick experiment":
        fig, ax = plt.subplots(5, 1, figsize=(11, 11), sharex=True)
        _tracks(ax, t, [("bit depth [mm]", [("", (rec["bit_position_m"] - rec["bit_position_m"][0]) * 1e3, "-")]),
                        ("downhole pressure [MPa]", [("", rec["cell_pressure_sensor"] / 1e6, "-")]),
                        ("flow out [L/min]", [("", rec["flow_out_sensor"] * 6e4, "-")]),
                        ("density out [kg/m³]", [("", rec["density_out_sensor"], "-")]),
                        ("conductivity [S/m]", [("", rec["conductivity_sensor"], "-")])])
        if s["breach_s"] is not None:
            for a in ax:
                a.axvline(s["breach_s"], color="r", ls=":", lw=1)
        fig.suptitle(f"kick experiment: all four indicators {'seen' if s['all_four_detected'] else 'NOT all seen'}")
    else:                                                          # HIL string drive
        fig, ax = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
        e = experiment.extra
        ax[0].plot(e["t_s"], e["synthetic_wob_n"] / 1e3, lw=0.5)
        ax[0].set_ylabel("synthetic WOB [kN]")
        ax[1].plot(e["t_s"], e["string_bit_position_m"] * 1e3, lw=1.0, label="500 m string model")
        ax[1].plot(t - t[0], (rec["bit_position_sensor"] - rec["bit_position_sensor"][0]) * 1e3, lw=0.7,
                   label="virtual rig bit (MDT)")
        ax[1].set(ylabel="bit displacement [mm]", xlabel="time [s]")
        ax[1].legend()
        for a in ax:
            a.grid(alpha=0.3)
    return save_png(fig, path)


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    return value


def save(experiment: Experiment, out: Path, stem: str) -> dict:
    """Write <stem>.png, <stem>.csv (the record) and <stem>.json (summary and file names)."""
    out.mkdir(parents=True, exist_ok=True)
    files = {"plot": str(plot(experiment, out / f"{stem}.png")), "csv": str(out / f"{stem}.csv"),
             "summary": str(out / f"{stem}.json")}
    experiment.record.to_frame().to_csv(files["csv"], index=False)
    report = {"experiment": experiment.name, **_plain(experiment.summary), "files": files}
    Path(files["summary"]).write_text(json.dumps(report, indent=2))
    return report
