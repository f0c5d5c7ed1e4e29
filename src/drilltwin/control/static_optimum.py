"""The static optimum for a live rig: the set-point optimiser (drilltwin.control.setpoint)
re-solved for the estimated rock off the control path, behind the policy contract
(drilltwin.control.policy). The live twin's "static" policy (offline runs, whose clock is the
simulation's, use policies.AdvisoryPolicy, which solves in step with it).

StaticController: the optimum of `optimize_setpoint` (least MSE by default, inside the rig
limits, the founder point and the stability band) for the rock of the latest estimate. Because
the stability band takes ~1-2 s to tabulate for a new rock, the optimisation runs in a worker
process, off the control path, and only when the estimate has moved by more than
`resolve_rel` (ε or the contact force σ·l) or a formation change was detected. While a new
optimum is being computed the target is provisional: the last optimum's speed and depth of cut
per revolution d at the new rock, W = σal + d·(ξεa + C_a·Ω/2π) (the steady axial balance,
thesis Eq. 3-22 to 3-24), so that a softer layer does not take the bit past the founder point
while the optimiser works (and never more than FOUNDER_SHARE of the founder depth of cut; before
the first optimum the current command is held unless it cuts deeper than that). Each proposal
steps from the current command toward the target at 95 % of the envelope's ramp rates, so that
the envelope's ramp limit does not refuse it.
After each optimum the worker also classifies a small WOB × speed grid by simulation
(drilltwin.sim.stability_map.classify_point) for the dashboard, with the optimiser's lower
stable-speed edge Ω_c(W) as the boundary (`stability_map`).
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import logging
import math
import multiprocessing
from dataclasses import dataclass
from ..estimate.ekf import Estimate
from ..physics.bit_rock import BitRock
from ..physics.drillstring import LumpedString
from ..sim.rgd_model import RGDOptions
from .envelope import Command
from .policy import BasePolicy, Proposal
from .sensors import Reading

log = logging.getLogger(__name__)

RAMP_SHARE = 0.95
"""Share of the envelope's ramp rates a proposal uses [-]."""
FOUNDER_SHARE = 0.8
"""Without an optimum for the estimated rock, a WOB that would cut deeper than this share of the
founder depth of cut (blades × RGDOptions.doc_cap_per_blade_m) is brought down to it [-]."""
MAP_POINTS, MAP_DURATION_S = 7, 20.0
"""The dashboard's regime map: points per axis [-] and simulated time per point [s]."""


@dataclass(frozen=True)
class Optimum:
    """A static optimum: set point (WOB [N], rotary speed [rad/s]), steady ROP [m/s], MSE [Pa]
    and depth of cut per revolution [m] there, the active limits, the solve time [s], and the
    rock it was solved for (ε [Pa], contact force σal [N])."""

    wob_n: float
    omega_rad_s: float
    rop_m_s: float
    mse_pa: float
    depth_of_cut_m: float
    active: tuple[str, ...]
    solve_time_s: float
    epsilon_pa: float
    contact_force_n: float


def _contact_force(bit: BitRock) -> float:
    """σal [N]."""
    return bit.sigma_pa * bit.radius_m * bit.wear_flat_m


def solve_optimum(bit: BitRock, string: LumpedString, limits, objective: str, margin: float,
                  options: RGDOptions) -> Optimum:
    """optimize_setpoint for `bit` (runs in the worker process); see drilltwin.control.setpoint."""
    import time

    from ..control.setpoint import optimize_setpoint

    t0 = time.perf_counter()
    opt = optimize_setpoint(bit, string, limits, objective, margin, options)
    return Optimum(opt.wob_n, opt.omega_rad_s, opt.rop_m_s, opt.mse_pa, opt.depth_of_cut_m, opt.active,
                   time.perf_counter() - t0, bit.epsilon_pa, _contact_force(bit))


def regime_map(bit: BitRock, string: LumpedString, limits, options: RGDOptions, points: int = MAP_POINTS):
    """(StabilityMap over points × points set points inside `limits`, from just above the
    contact force; boundary (W [N], Ω_c [rad/s]) from the optimiser's stability table). Runs in
    the worker process; the table is the one the optimum just used (cached there)."""
    import numpy as np

    from ..control.setpoint import stability_table
    from ..sim.stability_map import MapCase, StabilityMap, classify_point

    wobs = np.linspace(max(limits.wob_min_n, 1.2 * _contact_force(bit)), limits.wob_max_n, points)
    omegas = np.linspace(limits.omega_min_rad_s, limits.omega_max_rad_s, points)
    case = MapCase(bit, string, options, duration_s=MAP_DURATION_S)
    grid = np.array([[classify_point(case, float(w), float(o)) for o in omegas] for w in wobs])
    table = stability_table(bit, string, limits, options)
    smap = StabilityMap(wobs, omegas, grid[..., 0].astype(int), grid[..., 1], grid[..., 2], grid[..., 3], grid[..., 4])
    return smap, (table.wob_n, table.omega_lo_rad_s)


class DashboardMap:
    """A regime map (`regime_map`) for the dashboard, computed in a worker: `submit` starts one
    unless one is pending; `poll` takes a finished one and returns the latest (None before the
    first). The map is for the dashboard only: a failure is logged and drilling goes on."""

    def __init__(self, who: str):
        self.who, self._job, self.latest = who, None, None

    def submit(self, executor: concurrent.futures.Executor, bit: BitRock, string: LumpedString, limits,
               options: RGDOptions) -> None:
        if self._job is not None:
            return
        try:
            self._job = executor.submit(regime_map, bit, string, limits, options)
        except (concurrent.futures.BrokenExecutor, RuntimeError) as exc:
            log.warning("%s: no regime map: %s", self.who, exc)

    def poll(self) -> tuple | None:
        job = self._job
        if job is not None and job.done():
            self._job = None
            try:
                self.latest = job.result()
            except Exception as exc:
                log.warning("%s: no regime map: %s: %s", self.who, type(exc).__name__, exc)
        return self.latest


def _rock_bit(bit: BitRock, estimate: Estimate | None) -> BitRock:
    if estimate is None:
        return bit
    return dataclasses.replace(bit, epsilon_pa=estimate.epsilon_pa, sigma_pa=estimate.sigma_pa, mu=estimate.mu,
                               wear_flat_m=estimate.wear_flat_m)


class StaticController(BasePolicy):
    """The static optimiser as the auto-driller (see the module docstring).

    bit, string, options: the case's (the estimate replaces ε, σ, μ and l of `bit`); limits:
    drilltwin.control.setpoint.SetpointLimits; ramp_rates: the rig's (WOB [N/s], speed [rad/s²]);
    objective, margin: of optimize_setpoint; resolve_rel: relative change of ε or σ·l that
    triggers a new optimisation [-]; executor: where optimisations run (default: one spawned
    worker process, shut down by close; a given one is the caller's to shut down)."""

    name = "static"

    def __init__(self, bit: BitRock, string: LumpedString, limits, ramp_rates: tuple[float, float], *,
                 objective: str = "mse", margin: float = 0.1, options: RGDOptions = RGDOptions(),
                 resolve_rel: float = 0.1, executor: concurrent.futures.Executor | None = None):
        if not (math.isfinite(resolve_rel) and resolve_rel > 0):
            raise ValueError(f"resolve_rel = {resolve_rel!r}: valid range > 0")
        super().__init__()
        self.bit, self.string, self.limits, self.options = bit, string, limits, options
        self.objective, self.margin, self.resolve_rel = objective, margin, resolve_rel
        self.rates = (RAMP_SHARE * ramp_rates[0], RAMP_SHARE * ramp_rates[1])
        self._own_executor = executor is None
        self.executor = executor or concurrent.futures.ProcessPoolExecutor(
            max_workers=1, mp_context=multiprocessing.get_context("spawn"))
        self.optimum: Optimum | None = None
        self.optimisations = 0
        self.status = "starting"
        self._current: Command | None = None
        self._map = DashboardMap("static optimiser")
        self._job: concurrent.futures.Future | None = None
        self._job_rock: tuple[float, float] | None = None
        self._last_time: float | None = None      # of the last accepted proposal [s]
        self._proposed_at: float | None = None
        self._submit(bit)

    def _submit(self, bit: BitRock) -> None:
        self._job_bit, self._job_rock = bit, (bit.epsilon_pa, _contact_force(bit))
        try:
            self._job = self.executor.submit(solve_optimum, bit, self.string, self.limits, self.objective,
                                             self.margin, self.options)
        except (concurrent.futures.BrokenExecutor, RuntimeError) as exc:  # the worker died: hold from now on
            self._job, self.optimum = None, None
            self.status = f"optimiser unavailable: {type(exc).__name__}: {exc}"
            log.error("static optimiser: %s", self.status)

    def _collect(self) -> None:
        self.stability_map = self._map.poll()
        job = self._job
        if job is None or not job.done():
            return
        self._job = None
        try:
            self.optimum = job.result()
        except Exception as exc:  # InfeasibleSetpoint, a solver failure: hold, and say why
            self.optimum = None
            self.status = f"no optimum: {type(exc).__name__}: {exc}"
            log.warning("static optimiser: %s", self.status)
            return
        self.optimisations += 1
        self.solve_time_s = self.optimum.solve_time_s
        self.status = "ok"
        self._map.submit(self.executor, self._job_bit, self.string, self.limits, self.options)

    def _moved(self, estimate: Estimate) -> bool:
        if estimate.jump:
            return True
        ref = self._job_rock
        bit = _rock_bit(self.bit, estimate)
        return any(abs(math.log(new / old)) > math.log1p(self.resolve_rel)
                   for new, old in ((bit.epsilon_pa, ref[0]), (_contact_force(bit), ref[1])))

    def start(self, now: float, reading: Reading, command: Command) -> None:
        self._current, self._last_time, self._proposed_at = command, now, now

    def applied(self, command: Command, accepted: bool) -> None:
        """The rig runs `command`; the ramp counts from the last accepted proposal, so that after
        refusals (e.g. a torque bound far below the held WOB) the next step may be larger, as the
        envelope's own ramp allowance is."""
        self._current = command
        if accepted:
            self._last_time = self._proposed_at

    def report(self) -> dict:
        return {"optimisations": self.optimisations, "status": self.status}

    def propose(self, now: float, reading: Reading) -> Proposal:
        """Toward the optimum for reading.estimate (None before the first) from the applied command."""
        current, estimate = self._current, reading.estimate
        if current is None:
            raise RuntimeError("StaticController.propose before start")
        self._collect()
        if estimate is not None and self._job is None and self._moved(estimate):
            self._submit(_rock_bit(self.bit, estimate))
        dt = 0.0 if self._last_time is None else max(now - self._last_time, 0.0)
        self._proposed_at = now
        target = self._target(current, estimate)
        if target is None:
            why = "optimum being computed" if self._job is not None else self.status
            return Proposal(current, f"holding the current set point: {why}")
        (wob_t, speed_t), why = target
        wob = _toward(current.wob_n, wob_t, self.rates[0] * dt)
        speed = _toward(current.rotary_speed_rad_s, speed_t, self.rates[1] * dt)
        where = "at" if (wob, speed) == (wob_t, speed_t) else "ramping toward"
        return Proposal(Command(wob, speed), f"{why}: W = {wob_t / 1e3:.1f} kN, Ω = {speed_t:.2f} rad/s; {where} it")

    def _wob_for(self, bit: BitRock, depth_of_cut_m: float, omega_rad_s: float) -> float:
        """The steady WOB [N] that cuts depth_of_cut_m per revolution at Ω (Eq. 3-23 solved for
        W), inside the WOB limits."""
        c_a = self.string.c_axial_ns_m + self.options.extra_c_axial_ns_m
        wob = _contact_force(bit) + depth_of_cut_m * (bit.xi * bit.epsilon_pa * bit.radius_m
                                                       + c_a * omega_rad_s / (2 * math.pi))
        return min(max(wob, self.limits.wob_min_n), self.limits.wob_max_n)

    def _target(self, current: Command, estimate: Estimate | None) -> tuple[tuple[float, float], str] | None:
        """((W [N], Ω [rad/s]), why) the proposals head for; None: hold the current command."""
        opt, bit = self.optimum, _rock_bit(self.bit, estimate)
        cap = self.options.doc_cap_per_blade_m
        founder = None if cap is None or estimate is None else \
            self._wob_for(bit, FOUNDER_SHARE * cap * bit.blades, current.rotary_speed_rad_s)
        if opt is None:
            if founder is None or current.wob_n <= founder:
                return None
            return (founder, current.rotary_speed_rad_s), (
                f"no optimum yet ({self.status}); the current WOB would cut past the founder point at "
                f"ε = {bit.epsilon_pa / 1e6:.0f} MPa: down to {FOUNDER_SHARE:.0%} of its depth of cut")
        if self._job is None or estimate is None:
            solved = (f"static optimum (least {self.objective.upper()}; steady ROP {opt.rop_m_s * 3600:.0f} m/h, "
                      f"MSE {opt.mse_pa / 1e6:.0f} MPa; active limits: {', '.join(opt.active) or 'none'}) for "
                      f"ε = {opt.epsilon_pa / 1e6:.0f} MPa, σal = {opt.contact_force_n / 1e3:.1f} kN")
            return (opt.wob_n, opt.omega_rad_s), solved
        wob = self._wob_for(bit, opt.depth_of_cut_m, opt.omega_rad_s)
        if founder is not None:
            wob = min(wob, founder)
        return (wob, opt.omega_rad_s), (f"provisional, while the optimum for ε = {bit.epsilon_pa / 1e6:.0f} MPa is "
                                        f"computed: the depth of cut {opt.depth_of_cut_m * 1e3:.1f} mm/rev of the last "
                                        f"optimum at the new rock")

    def close(self) -> None:
        if self._own_executor:
            self.executor.shutdown(wait=False, cancel_futures=True)


def _toward(value: float, target: float, step: float) -> float:
    """value moved toward target by at most step."""
    return target if abs(target - value) <= step else value + math.copysign(step, target - value)
