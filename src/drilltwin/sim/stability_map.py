"""Stability maps by simulation: classify a WOB × surface-speed grid into the drilling
regimes of the thesis's Figure 3-6/3-13, and measure growth rates of small perturbations.

Regimes (by the second half of a run started at steady drilling with a bit-speed kick):
- "stick-slip": the bit comes to rest (stuck time > 0);
- "bit-bounce": the bit leaves the bottom (off-bottom time > 0) without sticking;
- "torsional-oscillation": neither, but the kick does not die out (bit-speed swing grows);
- "stable": the kick dies out.
Sweeps run in parallel: on local processes by default, on a dask.distributed cluster when a
scheduler address is given. The same inputs give the same map either way.
"""

from __future__ import annotations

import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ..physics.bit_rock import BitRock, steady_state
from ..physics.drillstring import LumpedString
from .rgd import RGDSimulator
from .rgd_model import RGDOptions

REGIMES = ("stable", "torsional-oscillation", "bit-bounce", "stick-slip")


@dataclass(frozen=True)
class MapCase:
    """Everything one grid point needs (picklable, sent to workers)."""

    bit: BitRock
    string: LumpedString
    options: RGDOptions
    duration_s: float = 30.0
    dt_s: float = 5e-3
    perturbation: float = 0.05


@dataclass(frozen=True)
class StabilityMap:
    """A classified grid: regime[i, j] at wob_n[i] and omega_rad_s[j], plus indicators."""

    wob_n: np.ndarray
    omega_rad_s: np.ndarray
    regime: np.ndarray  # int codes into REGIMES
    severity: np.ndarray
    stuck_fraction: np.ndarray
    off_bottom_fraction: np.ndarray
    mean_rop_m_s: np.ndarray

    def regime_name(self, i: int, j: int) -> str:
        return REGIMES[int(self.regime[i, j])]

    def to_dict(self) -> dict:
        return {
            "wob_n": self.wob_n.tolist(), "omega_rad_s": self.omega_rad_s.tolist(), "regimes": list(REGIMES),
            "regime": self.regime.tolist(), "severity": self.severity.tolist(),
            "stuck_fraction": self.stuck_fraction.tolist(), "off_bottom_fraction": self.off_bottom_fraction.tolist(),
            "mean_rop_m_s": self.mean_rop_m_s.tolist(),
        }


def classify_point(case: MapCase, wob_n: float, omega_rad_s: float) -> tuple[int, float, float, float, float]:
    """(regime code, severity, stuck fraction, off-bottom fraction, mean ROP) at one point."""
    half = 0.5 * case.duration_s
    sim = RGDSimulator(case.bit, case.string, wob_n, omega_rad_s, dt_s=case.dt_s, options=case.options,
                       perturbation=case.perturbation, settle_s=half, record_every=10)
    r = sim.run(case.duration_s)
    window = 0.2 * case.duration_s
    early = np.ptp(r.bit_speed_rad_s[r.t_s <= window])
    late = np.ptp(r.bit_speed_rad_s[r.t_s >= case.duration_s - window])
    if r.stuck_fraction > 0:
        code = 3
    elif r.off_bottom_fraction > 0:
        code = 2
    elif late >= early:
        code = 1
    else:
        code = 0
    return code, r.stick_slip_severity, r.stuck_fraction, r.off_bottom_fraction, r.mean_rop_m_s


def _row(case: MapCase, wob_n: float, omegas: Sequence[float]) -> list[tuple]:
    return [classify_point(case, wob_n, float(o)) for o in omegas]


def stability_map(case: MapCase, wob_n: Sequence[float], omega_rad_s: Sequence[float], *,
                  scheduler: str | None = None, workers: int | None = None,
                  progress: Callable[[int, int], None] | None = None) -> StabilityMap:
    """Classify the grid, one task per WOB row; scheduler: a dask address ('tcp://host:port')."""
    wobs = np.asarray(wob_n, float)
    omegas = np.asarray(omega_rad_s, float)
    rows: list[list[tuple] | None] = [None] * wobs.size
    if scheduler:
        from dask.distributed import as_completed

        from .cluster import dask_client

        with dask_client(scheduler) as client:
            futures = {client.submit(_row, case, float(w), omegas.tolist(), pure=False): i for i, w in enumerate(wobs)}
            for k, fut in enumerate(as_completed(futures), 1):
                rows[futures[fut]] = fut.result()
                if progress:
                    progress(k, wobs.size)
    else:
        with ProcessPoolExecutor(max_workers=workers or os.cpu_count() or 1) as pool:
            futures = [pool.submit(_row, case, float(w), omegas.tolist()) for w in wobs]
            for k, fut in enumerate(futures, 1):
                rows[k - 1] = fut.result()
                if progress:
                    progress(k, wobs.size)
    grid = np.array(rows, dtype=float)  # (n_wob, n_omega, 5)
    return StabilityMap(wobs, omegas, grid[..., 0].astype(int), grid[..., 1], grid[..., 2], grid[..., 3], grid[..., 4])


def simulated_growth_rate(bit: BitRock, string: LumpedString, wob_n: float, omega_rad_s: float,
                          options: RGDOptions = RGDOptions(), *, perturbation: float = 1e-9,
                          duration_s: float = 40.0, dt_s: float = 2.5e-3) -> float:
    """Growth rate [1/s] of a small bit-speed kick, from the simulated depth of cut.

    The envelope max|d − d0| over 0.5-s windows is fitted by an exponential after the first
    2 s (the kick's transient); the kick is small enough that the motion stays linear, and
    the fit stops where the deviation reaches 1 % of d0."""
    ss = steady_state(bit, wob_n, omega_rad_s, string.c_axial_ns_m + options.extra_c_axial_ns_m,
                      string.c_torsion_nms + options.extra_c_torsion_nms, string.k_torsion_nm_rad)
    sim = RGDSimulator(bit, string, wob_n, omega_rad_s, dt_s=dt_s, options=options, perturbation=perturbation)
    r = sim.run(duration_s)
    dev = np.abs(r.depth_of_cut_m - ss.depth_of_cut_m)
    edges = np.arange(2.0, duration_s + 1e-9, 0.5)
    t_mid, env = [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        peak = dev[(r.t_s >= lo) & (r.t_s < hi)].max()
        if peak > 0.01 * ss.depth_of_cut_m:
            break
        t_mid.append(0.5 * (lo + hi))
        env.append(peak)
    if len(env) < 3:
        raise ValueError(f"omega_rad_s = {omega_rad_s!r}: the kick grew non-linear too fast to fit a growth rate")
    return float(np.polyfit(t_mid, np.log(env), 1)[0])


def simulated_critical_speed(bit: BitRock, string: LumpedString, wob_n: float, lo_rad_s: float, hi_rad_s: float,
                             options: RGDOptions = RGDOptions(), tol_rad_s: float = 0.02) -> float:
    """Surface speed [rad/s] in [lo, hi] where the simulated growth rate changes sign (bisection;
    unstable at lo, stable at hi)."""
    g_lo = simulated_growth_rate(bit, string, wob_n, lo_rad_s, options)
    g_hi = simulated_growth_rate(bit, string, wob_n, hi_rad_s, options)
    if not (g_lo > 0 > g_hi):
        raise ValueError(f"no sign change of the growth rate between {lo_rad_s} and {hi_rad_s} rad/s "
                         f"({g_lo:.4g} and {g_hi:.4g} 1/s)")
    while hi_rad_s - lo_rad_s > tol_rad_s:
        mid = 0.5 * (lo_rad_s + hi_rad_s)
        if simulated_growth_rate(bit, string, wob_n, mid, options) > 0:
            lo_rad_s = mid
        else:
            hi_rad_s = mid
    return 0.5 * (lo_rad_s + hi_rad_s)
