"""Static set-point optimiser: the steady surface WOB and rotary speed that minimise MSE or
MSI, or maximise ROP, inside the rig's limits and the stability boundary (advisory, and the
fallback of the NMPC auto-driller).

Steady drilling of the RGD model at surface WOB W and speed Ω (thesis Eq. 3-22 to 3-24;
`physics.bit_rock.steady_state`), F = σal the contact force:

    d = (W − F)/(ξεa + C_a·Ω/2π)        depth of cut per revolution [m]
    V = dΩ/2π,  T = a²εd/2 + μγaF/2,  W_b = ξεad + F,  T_s = T + C_t·Ω
    MSE = W_b/A + Ω·T/(A·V)  (Teale at the bit, thesis Eq. 3-1),  MSI = MSE/V (Eq. 3-6)

Constraints (each reported by name, with its slack and multiplier):
- the rig: W_min <= W <= W_max, Ω_min <= Ω <= Ω_max, surface torque T_s <= T_max;
- cutting: W above the contact force F (no steady drilling below it);
- the founder point: d/n <= the per-blade depth-of-cut cap (`RGDOptions`), beyond which the
  capped model stops cutting deeper (thesis chapter 3, the DOC limit);
- stability: (1 + m)·Ω_lo(W) <= Ω <= Ω_hi(W)/(1 + m), [Ω_lo, Ω_hi] the highest band of
  speeds where steady drilling is linearly stable (`sim.stability.critical_speed`; Ω_lo is
  the critical speed Ω_c of `stability_boundary`). At high WOB the band also has a top: a
  torsional mode turns unstable as the speed rises. Outside the band the rightmost mode grows:
  stick-slip when it is torsional, bit bounce when it is axial; the constraint names say which.
  Both edges enter as piecewise-linear CasADi interpolants of a table over W, computed once per
  bit, string and options (cached), refined where an edge enters the scanned speeds.

Solved with CasADi + IPOPT on scaled variables, started from the best point of a coarse grid
(the problem has two variables, so the grid also detects an empty feasible set and names the
limits that conflict). Units SI: N, rad/s, N·m, m, m/s, Pa, Pa·s/m.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from itertools import combinations
from typing import Callable

import casadi as ca
import numpy as np

from ..config.models import RigLimits
from ..physics._checks import require_between, require_positive
from ..physics.bit_rock import BitRock, contact_wob
from ..physics.drillstring import LumpedString
from ..sim.rgd_model import RGDOptions
from ..sim.stability import critical_speed, rightmost_mode

OBJECTIVES = ("mse", "msi", "rop")


@dataclass(frozen=True)
class SetpointLimits:
    """Admissible surface set points: WOB [N], rotary speed [rad/s], surface torque [N·m]."""

    wob_min_n: float
    wob_max_n: float
    omega_min_rad_s: float
    omega_max_rad_s: float
    torque_max_nm: float

    def __post_init__(self) -> None:
        for name in ("wob_min_n", "wob_max_n", "omega_min_rad_s", "omega_max_rad_s", "torque_max_nm"):
            require_positive(f"limits.{name}", getattr(self, name))
        if self.wob_min_n >= self.wob_max_n:
            raise ValueError(f"limits: wob_min_n = {self.wob_min_n!r} N must be below "
                             f"wob_max_n = {self.wob_max_n!r} N")
        if self.omega_min_rad_s >= self.omega_max_rad_s:
            raise ValueError(f"limits: omega_min_rad_s = {self.omega_min_rad_s!r} rad/s must be below "
                             f"omega_max_rad_s = {self.omega_max_rad_s!r} rad/s")

    @classmethod
    def from_rig(cls, rig: RigLimits, *, torque_margin: float = 0.0) -> "SetpointLimits":
        """The optimiser's view of the rig's limits (config RigLimits): its WOB and speed ranges
        [N, rad/s] (min_* to max_*), its torque less torque_margin [-]."""
        return cls(rig.min_wob, rig.max_wob, rig.min_rotary_speed, rig.max_rotary_speed,
                   rig.torque_limit(torque_margin))


@dataclass(frozen=True)
class StabilityTable:
    """The stable speed band [Ω_lo(W), Ω_hi(W)] [rad/s] on a WOB grid [N] as the optimiser
    uses it (see `_band`), with the kind ('axial mode' or 'torsional mode') of the mode that
    grows just outside each edge ('none' where the band reaches the end of the scanned range,
    'unstable' where there is no band)."""

    wob_n: np.ndarray
    omega_lo_rad_s: np.ndarray
    omega_hi_rad_s: np.ndarray
    kinds_lo: tuple[str, ...]
    kinds_hi: tuple[str, ...]


def _critical(bit, string, wob_n, options, omega_range):
    """critical_speed with 20 collocation nodes, 40 where 20 do not converge."""
    try:
        return critical_speed(bit, string, wob_n, options, omega_range, n_scan=16, n_nodes=20), 20
    except RuntimeError:
        return critical_speed(bit, string, wob_n, options, omega_range, n_scan=16, n_nodes=40), 40


def _band(bit, string, wob_n, options, omega_range) -> tuple[float, float, str, str]:
    """The highest stable speed interval at W in the scanned range: (Ω_lo, Ω_hi, kind below
    Ω_lo, kind above Ω_hi).

    Stability alternates across the crossings and is known at the top of the range, so the
    intervals' states follow; lower stable pockets are ignored (conservative). An edge outside
    the range is put at the range's end (the interval reaches it), so that an edge entering the
    range as W changes moves continuously; with no stable interval Ω_lo = top, Ω_hi = bottom."""
    crit, nodes = _critical(bit, string, wob_n, options, omega_range)
    edges = (omega_range[0], *crit.crossings_rad_s, omega_range[1])
    top = len(edges) - 2
    stable = [crit.stable_at_top == ((top - k) % 2 == 0) for k in range(top + 1)]
    if not any(stable):
        return omega_range[1], omega_range[0], "unstable", "unstable"
    k = max(i for i, ok in enumerate(stable) if ok)

    def kind(omega: float) -> str:
        return rightmost_mode(bit, string, wob_n, omega, options, nodes).kind + " mode"

    return (edges[k], edges[k + 1], kind(0.98 * edges[k]) if k > 0 else "none",
            kind(1.02 * edges[k + 1]) if k < top else "none")


def _shape(band: tuple[float, float, str, str]) -> tuple[str, str]:
    """Which edges a band has inside the range: the table is refined where this changes."""
    return band[2] == "none", band[3] == "none"


@functools.lru_cache(maxsize=32)
def _stability_table(bit: BitRock, string: LumpedString, options: RGDOptions, wobs: tuple[float, ...],
                     omega_range: tuple[float, float]) -> StabilityTable:
    table = {w: _band(bit, string, w, options, omega_range) for w in wobs}
    tol = 1e-3 * (wobs[-1] - wobs[0])
    for lo, hi in zip(wobs[:-1], wobs[1:]):  # locate where an edge enters or leaves the range
        while hi - lo > tol and _shape(table[lo]) != _shape(table[hi]):
            mid = 0.5 * (lo + hi)
            table[mid] = _band(bit, string, mid, options, omega_range)
            if _shape(table[mid]) != _shape(table[lo]):
                hi = mid
            else:
                lo = mid
    w = sorted(table)
    lo_, hi_, k_lo, k_hi = zip(*(table[x] for x in w))
    return StabilityTable(np.array(w), np.array(lo_), np.array(hi_), k_lo, k_hi)


def stability_table(bit: BitRock, string: LumpedString, limits: SetpointLimits,
                    options: RGDOptions = RGDOptions(), n_wob: int = 13) -> StabilityTable:
    """The stable speed band on n_wob WOBs evenly from just above the contact force (or W_min)
    to W_max, refined by bisection where a band edge enters the scanned speeds [Ω_min/2,
    2·Ω_max] (wide enough for any margin <= 1); cached per (bit, string, options, grid)."""
    if not 2 <= n_wob <= 200:
        raise ValueError(f"n_wob = {n_wob!r}: valid range is 2..200")
    lo = max(limits.wob_min_n, 1.001 * contact_wob(bit))
    if lo >= limits.wob_max_n:
        raise InfeasibleSetpoint(f"the contact force σal = {contact_wob(bit):.6g} N is at or above rig max WOB = "
                                 f"{limits.wob_max_n:.6g} N: no WOB drills", ("cutting", "rig max WOB"))
    wobs = tuple(float(w) for w in np.linspace(lo, limits.wob_max_n, n_wob))
    speeds = (0.5 * limits.omega_min_rad_s, 2.0 * limits.omega_max_rad_s)
    return _stability_table(bit, string, options, wobs, speeds)


class InfeasibleSetpoint(ValueError):
    """No set point satisfies every limit; `conflicts` names the limits that cannot hold together."""

    def __init__(self, message: str, conflicts: tuple[str, ...]):
        super().__init__(message)
        self.conflicts = conflicts


@dataclass(frozen=True)
class Constraint:
    """One limit at the optimum: value and limit in `unit`, slack = distance inside the limit
    (>= 0), multiplier = improvement of the objective per unit the limit is relaxed (objective
    unit per `unit`; 0 when inactive), active when the optimum lies on it."""

    name: str
    unit: str
    value: float
    limit: float
    slack: float
    multiplier: float
    active: bool


@dataclass(frozen=True)
class SetpointOptimum:
    """The optimum set point and the steady drilling there (SI; see the module docstring)."""

    objective: str
    objective_unit: str
    objective_value: float
    wob_n: float
    omega_rad_s: float
    rop_m_s: float
    mse_pa: float
    msi_pa_s_m: float
    torque_on_bit_nm: float
    surface_torque_nm: float
    depth_of_cut_m: float
    depth_of_cut_per_blade_m: float
    stable_band_lo_rad_s: float
    stable_band_hi_rad_s: float
    margin: float
    constraints: tuple[Constraint, ...]
    solver_status: str
    table: StabilityTable = field(repr=False)

    @property
    def active(self) -> tuple[str, ...]:
        """Names of the active constraints."""
        return tuple(c.name for c in self.constraints if c.active)

    def to_dict(self) -> dict:
        out = {k: getattr(self, k) for k in self.__dataclass_fields__ if k not in ("constraints", "table")}
        out["constraints"] = [c.__dict__ for c in self.constraints]
        out["active"] = list(self.active)
        return out


def steady_indicators(bit: BitRock, c_axial_ns_m: float, c_torsion_nms: float, wob_n, omega_rad_s) -> dict:
    """Steady drilling at surface W [N] and Ω [rad/s] (numbers, numpy arrays or CasADi
    expressions): d [m/rev], rop [m/s], tob and surface_torque [N·m], mse [Pa], msi [Pa·s/m]."""
    a, f = bit.radius_m, contact_wob(bit)
    d = (wob_n - f) / (bit.xi * bit.epsilon_pa * a + c_axial_ns_m * omega_rad_s / (2 * math.pi))
    rop = d * omega_rad_s / (2 * math.pi)
    tob = 0.5 * a * a * bit.epsilon_pa * d + 0.5 * bit.mu * bit.gamma * a * f
    area = math.pi * a * a
    mse = (bit.xi * bit.epsilon_pa * a * d + f) / area + 2 * math.pi * tob / (area * d)
    return {"d": d, "rop": rop, "tob": tob, "surface_torque": tob + c_torsion_nms * omega_rad_s,
            "mse": mse, "msi": mse / rop}


@dataclass(frozen=True)
class _Limit:
    """A constraint value(W, Ω, steady indicators, Ω_lo, Ω_hi) <= limit, in unit, scaled by scale
    for the solver."""

    name: str
    unit: str
    scale: float
    limit: float
    value: Callable


def _limits(bit: BitRock, limits: SetpointLimits, options: RGDOptions, margin: float,
            kinds: tuple[str, str] | None = None) -> list[_Limit]:
    """The general constraints; the stability ones are named with their mode kinds when given.
    Their value functions take (W, Ω, steady indicators, Ω_lo(W), Ω_hi(W))."""
    out = [_Limit("rig max torque (surface)", "N*m", limits.torque_max_nm, limits.torque_max_nm,
                  lambda w, o, s, lo, hi: s["surface_torque"])]
    if options.doc_cap_per_blade_m is not None:
        cap = options.doc_cap_per_blade_m
        out.append(_Limit("founder point (depth of cut per blade)", "m", cap, cap,
                          lambda w, o, s, lo, hi: s["d"] / bit.blades))
    k_lo, k_hi = (f" ({k})" for k in kinds) if kinds else ("", "")
    scale = limits.omega_max_rad_s
    out.append(_Limit(f"stability: lower speed limit{k_lo}", "rad/s", scale, 0.0,
                      lambda w, o, s, lo, hi: (1 + margin) * lo(w) - o))
    out.append(_Limit(f"stability: upper speed limit{k_hi}", "rad/s", scale, 0.0,
                      lambda w, o, s, lo, hi: o - hi(w) / (1 + margin)))
    return out


def _objective(objective: str) -> tuple[str, str, float]:
    """(indicator key, unit, sign): the solver minimises sign·indicator."""
    return {"mse": ("mse", "Pa", 1.0), "msi": ("msi", "Pa*s/m", 1.0), "rop": ("rop", "m/s", -1.0)}[objective]


def _bounds(bit: BitRock, limits: SetpointLimits) -> list[tuple[str, int, float, float]]:
    """(name, variable index, bound, +1 upper / −1 lower) of the box."""
    f = 1.001 * contact_wob(bit)
    w_lo_name = "cutting (WOB above the contact force σal)" if f > limits.wob_min_n else "min WOB"
    return [(w_lo_name, 0, max(f, limits.wob_min_n), -1.0), ("rig max WOB", 0, limits.wob_max_n, 1.0),
            ("min rotary speed", 1, limits.omega_min_rad_s, -1.0),
            ("rig max rotary speed", 1, limits.omega_max_rad_s, 1.0)]


def _conflicts(grid_ok: dict[str, np.ndarray], limits: SetpointLimits, bounds) -> InfeasibleSetpoint:
    box = (f"WOB {bounds[0][2]:.6g}..{bounds[1][2]:.6g} N, speed {limits.omega_min_rad_s:.6g}.."
           f"{limits.omega_max_rad_s:.6g} rad/s")
    alone = [n for n, ok in grid_ok.items() if not ok.any()]
    if alone:
        return InfeasibleSetpoint(f"no set point within {box} meets {', '.join(alone)}", tuple(alone))
    pairs = [(a, b) for a, b in combinations(grid_ok, 2) if not (grid_ok[a] & grid_ok[b]).any()]
    if pairs:
        names = tuple(sorted({n for p in pairs for n in p}))
        text = "; ".join(f"{a} conflicts with {b}" for a, b in pairs)
        return InfeasibleSetpoint(f"no set point within {box}: {text}", names)
    return InfeasibleSetpoint(f"no set point within {box} meets all of {', '.join(grid_ok)} together",
                              tuple(grid_ok))


def optimize_setpoint(bit: BitRock, string: LumpedString, limits: SetpointLimits, objective: str = "mse",
                      margin: float = 0.1, options: RGDOptions = RGDOptions(), n_grid: int = 61,
                      table: StabilityTable | None = None, tie_break: float = 1e-4) -> SetpointOptimum:
    """The steady set point that minimises MSE or MSI, or maximises ROP, for the rock and bit
    in `bit` (ε, σ, l, μ, ...) and the lumped string, inside `limits`, the founder point and
    the stable band with `margin` [-] (0..1). table: a precomputed stability table (default:
    `stability_table`). MSE hardly depends on Ω (not at all in thesis Eq. 3-5; here only through
    C_a, by ~1e-7 over the speed range), so for 'mse' tie_break·ROP/ROP_ref is subtracted from
    MSE/MSE_ref: of the set points of least MSE the fastest is taken (its MSE is above the
    minimum by a relative O(tie_break²)); the multipliers are those of this objective.
    Raises InfeasibleSetpoint naming the conflicting limits when nothing is admissible."""
    if objective not in OBJECTIVES:
        raise ValueError(f"objective = {objective!r}: valid are {', '.join(OBJECTIVES)}")
    require_between("margin", margin, 0.0, 1.0)
    require_between("tie_break", tie_break, 0.0, 1e-2)
    c_a = string.c_axial_ns_m + options.extra_c_axial_ns_m
    c_t = string.c_torsion_nms + options.extra_c_torsion_nms
    table = table or stability_table(bit, string, limits, options)
    key, unit, sign = _objective(objective)
    bounds = _bounds(bit, limits)

    # coarse grid: feasibility, conflicting limits, starting point
    w_grid, o_grid = np.meshgrid(np.linspace(bounds[0][2], limits.wob_max_n, n_grid),
                                 np.linspace(limits.omega_min_rad_s, limits.omega_max_rad_s, n_grid), indexing="ij")
    band = [functools.partial(np.interp, xp=table.wob_n, fp=fp)
            for fp in (table.omega_lo_rad_s, table.omega_hi_rad_s)]
    ind = steady_indicators(bit, c_a, c_t, w_grid, o_grid)
    cons = _limits(bit, limits, options, margin)
    ok = {c.name: c.value(w_grid, o_grid, ind, *band) - c.limit <= 0 for c in cons}
    feasible = np.logical_and.reduce(list(ok.values()))
    if not feasible.any():
        raise _conflicts(ok, limits, bounds)
    tie = tie_break if objective == "mse" else 0.0
    rop_ref = float(np.max(ind["rop"]))
    score = np.where(feasible, sign * ind[key] / np.abs(ind[key]).max() - tie * ind["rop"] / rop_ref, np.inf)
    i, j = np.unravel_index(np.argmin(score), score.shape)

    # IPOPT on scaled variables x = (W/W_max, Ω/Ω_max)
    w_ref, o_ref = limits.wob_max_n, limits.omega_max_rad_s
    f_ref = abs(float(ind[key][i, j]))
    x = ca.SX.sym("x", 2)
    w, o = x[0] * w_ref, x[1] * o_ref
    band_ca = [ca.interpolant(name, "linear", [table.wob_n], fp)
               for name, fp in (("omega_lo", table.omega_lo_rad_s), ("omega_hi", table.omega_hi_rad_s))]
    sx = steady_indicators(bit, c_a, c_t, w, o)
    g = ca.vertcat(*[(c.value(w, o, sx, *band_ca) - c.limit) / c.scale for c in cons])
    nlp = {"x": x, "f": sign * sx[key] / f_ref - tie * sx["rop"] / rop_ref, "g": g}
    solver = ca.nlpsol("setpoint", "ipopt", nlp,
                       {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.tol": 1e-10,
                        # no bound relaxation: the optimum must lie inside the rig limits, which
                        # the safety envelope enforces to 1e-9 relative
                        "ipopt.bound_relax_factor": 0.0})
    lbx = [bounds[0][2] / w_ref, limits.omega_min_rad_s / o_ref]
    ubx = [1.0, 1.0]
    sol = solver(x0=[w_grid[i, j] / w_ref, o_grid[i, j] / o_ref], lbx=lbx, ubx=ubx, lbg=-np.inf, ubg=0.0)
    status = solver.stats()["return_status"]
    if not solver.stats()["success"]:
        raise RuntimeError(f"IPOPT did not converge ({status}) from the grid point W = {w_grid[i, j]:.6g} N, "
                           f"Ω = {o_grid[i, j]:.6g} rad/s")
    xs = np.array(sol["x"]).ravel()
    w_opt, o_opt = float(xs[0] * w_ref), float(xs[1] * o_ref)
    at = {k: float(v) for k, v in steady_indicators(bit, c_a, c_t, w_opt, o_opt).items()}
    nearest = int(np.argmin(np.abs(table.wob_n - w_opt)))
    cons = _limits(bit, limits, options, margin, (table.kinds_lo[nearest], table.kinds_hi[nearest]))
    lam_g, lam_x = np.array(sol["lam_g"]).ravel(), np.array(sol["lam_x"]).ravel()
    report = []
    for c, lam in zip(cons, lam_g):
        value = float(c.value(w_opt, o_opt, at, *band))
        slack = c.limit - value
        active = slack <= 1e-6 * c.scale
        report.append(Constraint(c.name, c.unit, value, c.limit, slack,
                                 max(float(lam), 0.0) * f_ref / c.scale if active else 0.0, active))
    refs = (w_ref, o_ref)
    for name, idx, bound, side in bounds:
        value = (w_opt, o_opt)[idx]
        slack = side * (bound - value)
        active = slack <= 1e-6 * refs[idx]
        lam = max(float(lam_x[idx]) * side, 0.0) * f_ref / refs[idx]
        report.append(Constraint(name, ("N", "rad/s")[idx], value, bound, slack, lam if active else 0.0, active))
    return SetpointOptimum(objective, unit, at[key], w_opt, o_opt, at["rop"], at["mse"], at["msi"], at["tob"],
                           at["surface_torque"], at["d"], at["d"] / bit.blades, float(band[0](w_opt)),
                           float(band[1](w_opt)), margin, tuple(report), status, table)
