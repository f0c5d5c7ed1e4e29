"""Figures for people: simulation time series and stability maps (matplotlib PNG, plotly HTML).

Oilfield display units are used on the axes (m/h, rpm, kN, kN·m, mm, MPa), SI everywhere else;
WOB is in kN on every figure. Saved through `_mpl.save` (plain ticks, smallest axis spans).
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.patches import Patch

from ._mpl import plt, save
from .sim.rgd import RGDResult
from .sim.stability_map import REGIMES, StabilityMap

RPM = 60.0 / (2.0 * np.pi)
KN = 1e-3
"""kN per N: the one WOB unit of every figure."""
MSE_WINDOW_S = 1.0
"""Window of the plotted MSE [s]: energy at the bit over the window per volume drilled in it."""
REGIME_COLOURS = ("#4caf50", "#ffb300", "#1e88e5", "#e53935")
# the thesis's three set points (Figure 3-13): (WOB [N], surface speed [rad/s], label)
THESIS_POINTS = ((150e3, 15.0, "1"), (150e3, 10.0, "2"), (100e3, 15.0, "3"))


def windowed_mse_pa(result: RGDResult, window_s: float = MSE_WINDOW_S) -> np.ndarray:
    """MSE at the bit over a centred window [Pa]: energy at the bit per volume drilled,
    (∫W·v dt + ∫ω·T dt) / (A·∫v dt) with v the rate at which the hole deepens; NaN where the
    hole does not deepen over the window. (Teale's instantaneous W/A + ωT/(A·v) has no bound
    as v → 0 and swings with every axial vibration of the bit.)"""
    if result.t_s.size < 2:
        return np.full(result.t_s.shape, np.nan)
    n = min(result.t_s.size, max(1, int(round(window_s / np.median(np.diff(result.t_s))))))   # a run shorter than the window: its whole length
    kernel = np.ones(n) / n
    v = np.gradient(np.maximum.accumulate(result.depth_m), result.t_s)
    energy = np.convolve(result.wob_n * v + result.bit_speed_rad_s * result.tob_nm, kernel, "same")
    advance = np.convolve(v, kernel, "same")
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(advance > 0, energy / (result.bit_area_m2 * advance), np.nan)


def plot_time_series(result: RGDResult, path: Path, title: str) -> Path:
    """Six stacked tracks against time: speeds, ROP, depth of cut, WOB, TOB and the MSE over
    MSE_WINDOW_S (windowed_mse_pa)."""
    fig, ax = plt.subplots(6, 1, figsize=(11, 13), sharex=True)
    t = result.t_s
    ax[0].plot(t, result.bit_speed_rad_s * RPM, lw=0.7, label="bit")
    ax[0].plot(t, result.surface_speed_rad_s * RPM, lw=1.2, ls="--", label="surface")
    ax[0].set_ylabel("rotary speed [rpm]")
    ax[0].legend(loc="upper right")
    ax[1].plot(t, result.rop_m_s * 3600, lw=0.7)
    ax[1].set_ylabel("ROP [m/h]")
    ax[2].plot(t, result.depth_of_cut_m * 1e3, lw=0.7)
    ax[2].set_ylabel("depth of cut [mm/rev]")
    ax[3].plot(t, result.wob_n * KN, lw=0.7, label="at bit")
    ax[3].plot(t, result.surface_wob_n * KN, lw=1.2, ls="--", label="surface")
    ax[3].set_ylabel("WOB [kN]")
    ax[3].legend(loc="upper right")
    ax[4].plot(t, result.tob_nm / 1e3, lw=0.7)
    ax[4].set_ylabel("TOB [kN·m]")
    mse_mpa = windowed_mse_pa(result) / 1e6
    ax[5].plot(t, mse_mpa, lw=0.7)
    ax[5].set_ylabel(f"MSE at the bit [MPa]\n({MSE_WINDOW_S:g} s window)")
    ax[5].set_xlabel("time [s]")
    finite = mse_mpa[np.isfinite(mse_mpa)]
    if finite.size:
        ax[5].set_ylim(0, 3 * np.median(finite))  # windows in which the hole barely deepens go far higher
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle(title)
    return save(fig, path)


def plot_stability_map(smap: StabilityMap, path_png: Path, path_html: Path, title: str,
                       boundary: Sequence[tuple[float, float]] = ()) -> tuple[Path, Path]:
    """The classified grid with the thesis's set points and, if given, the linear-stability
    boundary [(WOB N, Ω_c rad/s), ...] drawn over it; the legend names the regimes present."""
    wob_kn = smap.wob_n * KN
    rpm = smap.omega_rad_s * RPM
    fig, ax = plt.subplots(figsize=(9, 6.5))
    cmap = ListedColormap(REGIME_COLOURS)
    ax.pcolormesh(rpm, wob_kn, smap.regime, cmap=cmap, vmin=-0.5, vmax=len(REGIMES) - 0.5, shading="nearest")
    handles = [Patch(color=REGIME_COLOURS[code], label=name) for code, name in enumerate(REGIMES)
               if np.any(smap.regime == code)]
    if boundary:
        b = np.array([(w * KN, o * RPM) for w, o in boundary if np.isfinite(o)])
        if b.size:
            handles += ax.plot(b[:, 1], b[:, 0], "k-", lw=2, label="linear stability boundary")
    handles += ax.plot([o * RPM for _, o, _ in THESIS_POINTS], [w * KN for w, _, _ in THESIS_POINTS], "kX", ms=10,
                       ls="none", label="thesis set points (Figure 3-13)")
    for w, o, label in THESIS_POINTS:
        ax.annotate(label, (o * RPM, w * KN), xytext=(6, 6), textcoords="offset points", fontsize=12)
    ax.set_xlabel("surface rotary speed [rpm]")
    ax.set_ylabel("surface WOB [kN]")
    ax.set_title(title)
    ax.legend(handles=handles, loc="upper right", fontsize=8, framealpha=0.9)
    save(fig, path_png)

    import plotly.graph_objects as go

    hover = np.vectorize(lambda c: REGIMES[int(c)])(smap.regime)
    figure = go.Figure(go.Heatmap(
        x=rpm, y=wob_kn, z=smap.regime, zmin=-0.5, zmax=len(REGIMES) - 0.5,
        colorscale=[[i / len(REGIMES), c] for i, c in enumerate(REGIME_COLOURS) for _ in (0, 1)][1:] + [[1.0, REGIME_COLOURS[-1]]],
        customdata=np.dstack([hover, smap.severity, smap.mean_rop_m_s * 3600]),
        hovertemplate="%{x:.0f} rpm, %{y:.0f} kN<br>%{customdata[0]}<br>severity %{customdata[1]:.2f}"
                      "<br>ROP %{customdata[2]:.1f} m/h<extra></extra>",
        colorbar=dict(tickvals=list(range(len(REGIMES))), ticktext=list(REGIMES))))
    figure.add_scatter(x=[o * RPM for _, o, _ in THESIS_POINTS], y=[w * KN for w, _, _ in THESIS_POINTS],
                       mode="markers+text", text=[lab for *_, lab in THESIS_POINTS], textposition="top right",
                       marker=dict(symbol="x", size=12, color="black"), name="thesis set points")
    if boundary:
        figure.add_scatter(x=[o * RPM for _, o in boundary], y=[w * KN for w, _ in boundary],
                           mode="lines", line=dict(color="black", width=3), name="linear stability boundary")
    figure.update_layout(title=title, xaxis_title="surface rotary speed [rpm]", yaxis_title="surface WOB [kN]")
    figure.write_html(path_html, include_plotlyjs=True)
    return path_png, path_html


def plot_road_map(plan: dict, path: Path) -> Path:
    """A plan's road map over depth from its plan.json entry (`plan.report.report_data`,
    ["plans"][k]): the chosen candidate's surface WOB, rotary speed and the ROP of the full RGD
    verification run per layer, each layer labelled with its name and ε."""
    chosen = plan["candidates"][plan["best"]]
    layers = chosen["layers"]
    values = np.array([(layer["wob_n"] * KN, layer["omega_rad_s"] * RPM, layer["rop_m_s"] * 3600)
                       for layer in layers])
    fig, ax = plt.subplots(1, 3, figsize=(11, 5), sharey=True)
    for layer, row in zip(layers, values):
        z = [layer["top_m"], layer["base_m"]]
        for a, value in zip(ax, row):
            a.plot([value] * 2, z, color="C0", lw=3, solid_capstyle="butt")
        ax[2].annotate(f"{layer['name']} ({layer['epsilon_pa'] / 1e6:.0f} MPa)", (row[2], 0.5 * sum(z)),
                       xytext=(6, 0), textcoords="offset points", fontsize=7, va="center")
    for a, label, top, room in zip(ax, ("surface WOB [kN]", "surface rotary speed [rpm]",
                                        "ROP from the RGD simulator [m/h]"), values.max(axis=0), (1.25, 1.25, 1.7)):
        a.set_xlabel(label)
        a.set_xlim(0, room * top)                       # the ROP panel leaves room for the layer names
        a.grid(alpha=0.3)
    ax[0].set_ylabel("measured depth [m]")
    ax[0].invert_yaxis()
    fig.suptitle(f"{plan['name']}: chosen candidate {chosen['bit']} + {chosen['string']}", fontsize=10)
    return save(fig, path)
