"""The E–S diagram of drag-bit drilling: rock and bit from batches of (W, T, ROP, RPM) data.

Per revolution, with d = 2π·ROP/Ω the depth of cut [m] and a the bit radius [m]
(Detournay & Defourny 1992, IJRMMS 29(1) 13-23; Detournay, Richard & Shepherd 2008, IJRMMS
45, 1347-1360):

    E = 2T/(a²d)   specific energy [Pa]          S = W/(ad)   drilling strength [Pa]

With a cutting part (E_c = ε, S_c = ζε) and a frictional part (E_f = μγ·S_f) every point lies
on or above the cutting point (ζε, ε), and when the contact is fully mobilised on the friction
line E = E0 + μγ·S with E0 = (1 − μγζ)ε. Hence

- μγ is the slope of the line and E0 < ε its intercept;
- ε ≤ E for every point: the lowest E seen bounds ε from above;
- with ζ of the bit, the cutting point gives ε = E0/(1 − μγζ);
- the drilling efficiency of a point is η = ε/E ≤ 1.

The line is fitted by Huber's M-estimator (IRLS, tuning 1.345, scale from the median absolute residual; Huber
1981, Robust Statistics, Wiley) and its confidence intervals come from a circular block
bootstrap (Politis & Romano 1992), blocks of consecutive points so that depth-correlated
logs are not treated as independent. With surface torque, E includes the drill string's
friction torque: it is an upper bound on the bit's E (drilltwin.estimate.bit_loads takes it off).

A window is REFUSED (kept, with its reason, never reported as valid) when its line breaks the
physics (PhysicalBounds): E0 < 0 (E0 = (1 − μγζ)ε ≥ 0 since μγζ < 1 on a drag bit); μγ outside
0.1-2 or its interval holding 0 (Detournay, Richard & Shepherd 2008 measured μγ of about 0.5-1.2
on PDC bits in the laboratory and the field; the range leaves room for field scatter); no ε with
E0 < ε ≤ E_low; ε (or its bounds) outside 5-400 MPa. That ε range is sedimentary rock: ε is close
to the uniaxial compressive strength (Richard, Dagrain, Poyol & Detournay 2012, "Rock strength
determination from scratch tests", Eng. Geol. 147-148, 91-100), and sedimentary UCS runs from a
few MPa (weak shale, chalk, shallow unconsolidated sands) to about 300 MPa (the strongest quartzitic
sandstones and dolomites).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..physics._checks import require_between, require_finite, require_positive

HUBER_C = 1.345
LOW_QUANTILE = 0.05


def es_points(wob_n: ArrayLike, torque_nm: ArrayLike, rop_m_s: ArrayLike, omega_rad_s: ArrayLike,
              diameter_m: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(E [Pa], S [Pa], d [m/rev]) per point from WOB [N], torque [N·m], ROP [m/s], rotary speed
    [rad/s] and bit diameter [m]; every input must be finite and > 0 (filter off-bottom rows
    first)."""
    for name, value in (("wob_n", wob_n), ("torque_nm", torque_nm), ("rop_m_s", rop_m_s),
                        ("omega_rad_s", omega_rad_s), ("diameter_m", diameter_m)):
        require_positive(name, value)
    a = 0.5 * np.asarray(diameter_m, float)
    d = 2 * math.pi * np.asarray(rop_m_s, float) / np.asarray(omega_rad_s, float)
    return 2 * np.asarray(torque_nm, float) / (a * a * d), np.asarray(wob_n, float) / (a * d), d


def _weighted_line(x: np.ndarray, y: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Weighted least-squares (intercept, slope) of each row of y on the same row of x."""
    sw = w.sum(axis=-1)
    mx, my = (w * x).sum(axis=-1) / sw, (w * y).sum(axis=-1) / sw
    dx = x - mx[..., None]
    with np.errstate(divide="ignore", invalid="ignore"):  # a resample without spread of x: NaN slope
        slope = (w * dx * (y - my[..., None])).sum(axis=-1) / (w * dx * dx).sum(axis=-1)
    return my - slope * mx, slope


def _huber_lines(x: np.ndarray, y: np.ndarray, iterations: int = 100) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Huber M-estimates (intercept, slope, weights) of y = b0 + b1·x for each row of the 2-D
    arrays x, y, by iteratively reweighted least squares."""
    w = np.ones_like(x)
    b0, b1 = _weighted_line(x, y, w)
    floor = 1e-12 * np.median(np.abs(y), axis=1, keepdims=True)  # a majority fitted exactly: scale 0
    for _ in range(iterations):
        r = y - b0[:, None] - b1[:, None] * x
        scale = np.maximum(1.4826 * np.median(np.abs(r), axis=1, keepdims=True), floor)  # MAD about the fit
        w = np.minimum(1.0, HUBER_C * scale / np.maximum(np.abs(r), 1e-300))
        n0, n1 = _weighted_line(x, y, w)
        done = np.all(np.abs(n1 - b1) <= 1e-8 * np.abs(b1)) and np.all(np.abs(n0 - b0) <= 1e-8 * np.abs(b0))
        b0, b1 = n0, n1
        if done:
            break
    return b0, b1, w


@dataclass(frozen=True)
class FrictionLine:
    """The friction line of a batch of E–S points and what follows from it (Pa, -).

    e0_pa, mu_gamma: intercept E0 and slope μγ, each with its confidence interval (*_ci);
    epsilon_pa / epsilon_ci: the cutting-point ε = E0/(1 − μγζ) (None without ζ, or when
    μγζ >= 1: the fitted line then never meets the cutting locus E = S/ζ; the interval's upper
    end is inf when bootstrap lines do not);
    epsilon_bounds_pa: (E0, E_low), the bounds E0 < ε ≤ E that hold without ζ, E_low the 5 %
    quantile of E; efficiency: median ε/E (None without ε) and its interval (medians of the ε
    interval's ends over E); efficiency_bounds: the medians of E0/E and E_low/E; n_points,
    n_outliers (Huber weight < 1/2); level of the intervals; zeta: ζ used (None: bounds only).
    """

    e0_pa: float
    e0_ci: tuple[float, float]
    mu_gamma: float
    mu_gamma_ci: tuple[float, float]
    epsilon_pa: float | None
    epsilon_ci: tuple[float, float] | None
    epsilon_bounds_pa: tuple[float, float]
    efficiency: float | None
    efficiency_ci: tuple[float, float] | None
    efficiency_bounds: tuple[float, float]
    n_points: int
    n_outliers: int
    level: float
    zeta: float | None

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class PhysicalBounds:
    """Physical ranges a friction line must respect (see the module docstring for the sources):
    μγ [-] and ε [Pa], closed intervals. E0 >= 0 always."""

    mu_gamma: tuple[float, float] = (0.1, 2.0)
    epsilon_pa: tuple[float, float] = (5e6, 400e6)


SEDIMENTARY = PhysicalBounds()


def refusal(line: FrictionLine, bounds: PhysicalBounds = SEDIMENTARY) -> str | None:
    """Why the line cannot describe a drag bit in rock within bounds; None when it can."""
    mpa = 1e-6
    (mg_lo, mg_hi), (eps_lo, eps_hi) = bounds.mu_gamma, bounds.epsilon_pa
    e0, e_low = line.epsilon_bounds_pa
    reasons = []
    if line.e0_pa < 0:
        reasons.append(f"E0 = {line.e0_pa * mpa:.1f} MPa < 0")
    if not mg_lo <= line.mu_gamma <= mg_hi:
        reasons.append(f"μγ = {line.mu_gamma:.2f} outside [{mg_lo:g}, {mg_hi:g}]")
    elif line.mu_gamma_ci[0] <= 0:
        reasons.append(f"μγ interval [{line.mu_gamma_ci[0]:.2f}, {line.mu_gamma_ci[1]:.2f}] holds 0: no friction line")
    if e0 >= e_low:
        reasons.append(f"E0 = {e0 * mpa:.1f} MPa >= E(5 %) = {e_low * mpa:.1f} MPa: no ε with E0 < ε <= E")
    if line.epsilon_pa is not None:
        if not eps_lo <= line.epsilon_pa <= eps_hi:
            reasons.append(f"ε = {line.epsilon_pa * mpa:.1f} MPa outside [{eps_lo * mpa:g}, {eps_hi * mpa:g}] MPa")
    elif line.zeta is not None:
        reasons.append(f"μγζ = {line.mu_gamma * line.zeta:.2f} >= 1: the line never meets the cutting locus")
    elif e0 < e_low and (e_low < eps_lo or e0 > eps_hi):
        reasons.append(f"ε bounds {e0 * mpa:.1f}..{e_low * mpa:.1f} MPa outside [{eps_lo * mpa:g}, {eps_hi * mpa:g}] MPa")
    return "; ".join(reasons) or None


def _cutting_point(e0: np.ndarray, slope: np.ndarray, zeta: float) -> np.ndarray:
    """ε = E0/(1 − μγζ) of each line; +inf where μγζ >= 1 (the line never meets the cutting
    locus E = S/ζ: ε is unbounded by it)."""
    denom = 1.0 - slope * zeta
    return np.where(denom > 0, e0 / np.where(denom > 0, denom, 1.0), np.inf)


def _block_indices(n: int, block: int, rng: np.random.Generator) -> np.ndarray:
    starts = rng.integers(0, n, size=-(-n // block))
    return ((starts[:, None] + np.arange(block)) % n).ravel()[:n]


def fit_friction_line(e_pa: ArrayLike, s_pa: ArrayLike, zeta: float | None = None, level: float = 0.95,
                      n_boot: int = 300, block: int = 1, seed: int = 0) -> FrictionLine:
    """Fit E = E0 + μγ·S to points E [Pa], S [Pa] (in acquisition order, e.g. by depth).

    zeta: ζ of the bit [-] for the cutting point (None: bounds only); level: of the intervals;
    n_boot: bootstrap resamples; block: bootstrap block length [points] (1 for independent
    points; about the correlation length of a log); seed: of the bootstrap.
    """
    e, s = np.asarray(e_pa, float).ravel(), np.asarray(s_pa, float).ravel()
    require_finite("e_pa", e)
    require_finite("s_pa", s)
    if e.shape != s.shape or e.size < 10:
        raise ValueError(f"e_pa, s_pa: need two arrays of the same length >= 10 (got {e.size} and {s.size})")
    if zeta is not None:
        require_positive("zeta", zeta)
    require_between("level", level, 0.5, 0.999)
    if not (isinstance(n_boot, int) and n_boot >= 50):
        raise ValueError(f"n_boot = {n_boot!r}: at least 50 bootstrap resamples are needed")
    if not (isinstance(block, int) and 1 <= block <= e.size):
        raise ValueError(f"block = {block!r}: valid range is 1..{e.size} points")
    if np.ptp(s) <= 1e-9 * np.abs(s).max():
        raise ValueError("s_pa: all points have the same S; the friction line needs a spread of S")
    (e0,), (slope,), (w,) = _huber_lines(s[None, :], e[None, :])
    rng = np.random.default_rng(seed)
    rows = np.array([_block_indices(e.size, block, rng) for _ in range(n_boot)])
    boot = np.column_stack(_huber_lines(s[rows], e[rows])[:2])
    boot = boot[np.all(np.isfinite(boot), axis=1)]  # resamples that drew points of a single S
    if len(boot) < 0.9 * n_boot:
        raise ValueError(f"s_pa: {n_boot - len(boot)} of {n_boot} bootstrap resamples have no spread of S; "
                         "the batch holds too few distinct S values (or use a shorter block)")
    e0, slope = float(e0), float(slope)
    tails = 100 * np.array([0.5 - 0.5 * level, 0.5 + 0.5 * level])

    def ci(values):
        lo, hi = np.percentile(values, tails, method="inverted_cdf")  # no interpolation: ends may be inf
        return float(lo), float(hi)

    e_low = float(np.quantile(e, LOW_QUANTILE))
    eps = eps_ci = eff = eff_ci = None
    if zeta is not None and slope * zeta < 1.0:
        eps = float(e0 / (1.0 - slope * zeta))
        eps_ci = ci(_cutting_point(boot[:, 0], boot[:, 1], zeta))
        eff = float(np.median(eps / e))
        eff_ci = (float(np.median(eps_ci[0] / e)), float(np.median(eps_ci[1] / e)))
    return FrictionLine(e0, ci(boot[:, 0]), slope, ci(boot[:, 1]), eps, eps_ci, (e0, e_low), eff, eff_ci,
                        (float(np.median(e0 / e)), float(np.median(e_low / e))), int(e.size),
                        int(np.sum(w < 0.5)), level, zeta)


@dataclass(frozen=True)
class DepthWindowFit:
    """The friction line of the points with top_m <= depth < base_m [m]; refused: why the line
    breaks the physical bounds (None: a valid window)."""

    top_m: float
    base_m: float
    line: FrictionLine
    refused: str | None


def fit_by_depth(depth_m: ArrayLike, e_pa: ArrayLike, s_pa: ArrayLike, window_m: float,
                 zeta: float | None = None, min_points: int = 30, block: int = 1,
                 bounds: PhysicalBounds = SEDIMENTARY, **fit_options) -> list[DepthWindowFit]:
    """Friction lines over consecutive depth windows of window_m [m] (points sorted by depth
    [m], at least one; ValueError otherwise); windows with fewer than min_points points, or no
    spread of S, are left out. block: bootstrap block [points], at most a window's points;
    each window is checked against bounds (`refusal`); fit_options go to `fit_friction_line`."""
    depth = np.asarray(depth_m, float)
    e, s = np.asarray(e_pa, float), np.asarray(s_pa, float)
    if not (isinstance(min_points, int) and min_points >= 10):
        raise ValueError(f"min_points = {min_points!r}: must be an integer >= 10")
    if not depth.size == e.size == s.size:
        raise ValueError(f"depth_m, e_pa, s_pa: {depth.size}, {e.size} and {s.size} points; one per point each")
    if depth.size == 0:
        raise ValueError(f"depth_m: no points; the E–S windows need at least min_points = {min_points} each")
    require_finite("depth_m", depth)
    require_positive("window_m", window_m)
    if np.any(np.diff(depth) < 0):
        raise ValueError("depth_m: the points must be sorted by depth")
    fits = []
    for top in np.arange(depth[0], depth[-1], window_m):
        inside = (depth >= top) & (depth < top + window_m)
        if inside.sum() < min_points or np.ptp(s[inside]) <= 1e-9 * np.abs(s[inside]).max():
            continue
        line = fit_friction_line(e[inside], s[inside], zeta, block=min(block, int(inside.sum())), **fit_options)
        fits.append(DepthWindowFit(float(top), float(top + window_m), line, refusal(line, bounds)))
    return fits
