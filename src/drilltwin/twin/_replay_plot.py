"""The replay figure: ROP, MSE, rock strength, the E–S friction-line slope and the pressure
window (dc-exponent pore and fracture pressure, ECD) against depth over the whole interval
(matplotlib PNG; display units m/h, MPa, specific gravity, depth in m downward)."""

from __future__ import annotations

from pathlib import Path
from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..io.store import Store  # noqa: E402

MPA = 1e6
SG = 1000.0
"""kg/m³ per unit of specific gravity."""


def _track(store: Store, well: str, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(hole depth [m], values) of track `name` at the indices where both have a sample."""
    tracks = store.samples(well, ["hole_depth", name])
    depth, values = tracks["hole_depth"], tracks[name]
    _, i, j = np.intersect1d(depth.index, values.index, assume_unique=True, return_indices=True)
    return depth.values[i], values.values[j]


def plot_replay(store: Store, well: str, rock: Sequence, path: Path, title: str) -> Path:
    """Five depth tracks (ROP; MSE and HMSE; rock strength: E–S bounds per window, ε with ζ, the
    EKF's ε; the friction-line slope μγ per window; pore, fracture and ECD densities)."""
    fig, ax = plt.subplots(1, 5, figsize=(18, 10), sharey=True)
    depth, rop = _track(store, well, "rop")
    ax[0].plot(rop * 3600, depth, lw=0.5)
    ax[0].set_xlabel("ROP [m/h]")
    for name, style in (("mse", "-"), ("hmse", "--")):
        d, v = _track(store, well, name)
        if v.size:
            ax[1].plot(v / MPA, d, lw=0.5, ls=style, label=name.upper())
    ax[1].set_xlabel("specific energy [MPa]\n(surface WOB and torque)")
    d, v = _track(store, well, "mse")
    if v.size:
        ax[1].set_xlim(0, 4 * np.median(v) / MPA)     # near-zero ROP spikes are clipped from view
        ax[1].legend(loc="lower right")
    for w in (w for w in rock if w.consistent):
        ax[2].fill_betweenx([w.top_m, w.base_m], max(w.epsilon_low_bound_pa, 0.0) / MPA, w.epsilon_high_bound_pa / MPA,
                            color="tab:orange", alpha=0.3, lw=0)
        if w.epsilon_pa is not None:
            ax[2].plot([w.epsilon_pa / MPA] * 2, [w.top_m, w.base_m], color="tab:red", lw=2)
    d, v = _track(store, well, "epsilon")
    if v.size:
        ax[2].plot(v / MPA, d, color="tab:blue", lw=0.8, label="EKF ε")
        ax[2].legend(loc="lower right")
    ax[2].set_xlabel("rock strength ε [MPa]\nE–S bounds E0 < ε ≤ E_low (band, consistent\nwindows only), ε with ζ (red)")
    for w in rock:
        ax[3].plot([w.mu_gamma] * 2, [w.top_m, w.base_m], color="k", lw=2)
    ax[3].set_xlabel("friction-line slope μγ [-] per window")
    for name, colour, label in (("pore_density", "tab:blue", "pore (Eaton, dc)"),
                                ("fracture_density", "tab:red", "fracture (Eaton 1969)"), ("ecd", "k", "ECD")):
        d, v = _track(store, well, name)
        if v.size:
            ax[4].plot(v / SG, d, color=colour, lw=0.6, label=label)
    ax[4].set_xlabel("equivalent density [sg], shale only\n(dc answers to lithology too:\nan indicator)")
    if ax[4].lines:
        ax[4].legend(loc="lower right")
    ax[0].set_ylabel("hole depth [m MD]")
    ax[0].invert_yaxis()
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
