"""The built-in drillers behind the one policy contract (`control.policy`: start, propose ->
Proposal, applied, report, close), registered by name, and their wiring to a scenario (`Setup`).

Every policy keeps its proposals inside the operating limits and ramp rates (`nmpc.Limits`,
derived from the scenario's rig limits like the envelope's, the optimiser's and the closed
loop's check), so that nothing it proposes is refused for a bound or a ramp. The policies see only the rig sensors (`sensors.Reading`).

1. "fixed": the thesis's starting set point, held (`HoldPolicy`).
2. "best-fixed": the best set point that violates nothing and shows no stick-slip or bit
   bounce, found by an automated drill-off scan on the plant through the sensors
   (`_drill_off.drill_off_scan`), approached at the ramp limits and held (`HoldPolicy`).
3. "static": a driller who follows the static optimiser's advice (`setpoint.optimize_setpoint`,
   the thesis's MSI objective, Eq. 3-6) every advice period (5 min), computed for the online
   estimator's ε, σ, μ (`estimate.ekf.RockBitEKF`), never the true rock (`AdvisoryPolicy`).
4. "nmpc": the NMPC auto-driller (`nmpc.NMPC`) on its state observer (`observer.EKF`), with
   the rock from the same online estimator; its fallback hold goes to the static advice
   (`NMPCPolicy`).
"""

from __future__ import annotations

import concurrent.futures
import logging
import math
import multiprocessing
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Callable

import numpy as np

from ..config import Scenario
from ..estimate.ekf import RockBitEKF
from ..io.channels import Frame
from ..physics.bit_rock import BitRock
from ..physics.drillstring import LumpedString
from ..physics.torsional_chain import TorsionalString
from ..sim.closed_loop import ClosedLoopResult, LoopSettings, Mismatch, plant_physics, run_closed_loop
from ..sim.rgd import Layers, RGDSimulator
from ..sim.rgd_model import RGDOptions
from ..sim.top_drive import TopDrive, drive_on_string
from ._drill_off import DrillOffScan, drill_off_scan
from .envelope import Command, EnvelopeLimits, SafetyEnvelope
from .nmpc import NMPC, Limits, NMPCOptions, Weights
from .observer import EKF
from .ocp_model import I_DEPTH, ControlModel, Rock
from .policy import BasePolicy, Proposal, policy_factory, register
from .static_optimum import DashboardMap
from .sensors import Reading, RigSensors, SensorSpec, string_weight_in_mud_n
from .stick_slip_guard import StickSlipGuard
from .setpoint import InfeasibleSetpoint, SetpointLimits, StabilityTable, optimize_setpoint, stability_table

if TYPE_CHECKING:  # the application layer's case (drilltwin.app.build_case); no import at run time
    from ..app import Case

log = logging.getLogger(__name__)


AUTODRILL_WEIGHTS = Weights(vibration=0.5)
"""The NMPC's cost weights here: its defaults with half the weight on the bit's departure from
steady drilling. With the default weight the WOB takes ~2 min to build up after the start
(the thesis stand was drilled 1 % slower than the best fixed set point); of 1, 0.5 and 0.25
tried on the thesis stand and the hard-to-soft layer change of examples/section_300m.yaml,
0.5 drilled both faster without sticking, 0.25 stuck briefly at the layer change."""


class _Ramp:
    """Moves the last applied command toward a target inside the limits and ramp rates."""

    def __init__(self, limits: Limits):
        self.limits = limits
        self.last = np.zeros(2)
        self.last_t = 0.0

    def start(self, now: float, command: Command) -> None:
        self.last, self.last_t = np.array([command.wob_n, command.rotary_speed_rad_s]), now

    def toward(self, now: float, target) -> Command:
        u = self.limits.clip_input(target, self.last, max(now - self.last_t, 0.0))
        return Command(float(u[0]), float(u[1]))

    def applied(self, now: float, command: Command) -> None:
        self.start(now, command)


class HoldPolicy(BasePolicy):
    """Go to `target` at the ramp limits and hold it (policies 1 and 2)."""

    def __init__(self, name: str, target: Command, limits: Limits, info: dict | None = None):
        super().__init__()
        self.name, self.target, self._ramp = name, target, _Ramp(limits)
        self._info = info or {}
        self._now = 0.0

    def start(self, now: float, reading: Reading, command: Command) -> None:
        self._ramp.start(now, command)

    def propose(self, now: float, reading: Reading) -> Proposal:
        self._now = now
        cmd = self._ramp.toward(now, (self.target.wob_n, self.target.rotary_speed_rad_s))
        return Proposal(cmd, f"{self.name}: holding W = {self.target.wob_n / 1e3:.1f} kN, "
                             f"{self.target.rotary_speed_rad_s * 30 / math.pi:.0f} rpm")

    def applied(self, command: Command, accepted: bool) -> None:
        self._ramp.applied(self._now, command)

    def report(self) -> dict:
        return {"target_wob_n": self.target.wob_n, "target_speed_rad_s": self.target.rotary_speed_rad_s} | self._info


def rock_estimate(estimator: RockBitEKF, wear_flat_m: float) -> Rock:
    """The estimator's current (ε, σ, μ) for a model whose wear flat is wear_flat_m [m]: only
    the contact force σ·l is observable, so σ is returned as σ̂·l̂/wear_flat_m."""
    eps, sig, mu, wear = np.exp(estimator.z)
    return Rock(float(eps), float(sig * wear / wear_flat_m), float(mu))


@dataclass(frozen=True)
class StaticAdvisor:
    """The static optimiser for a rock: bit geometry and string of the controller's model,
    limits, the operating founder limit per blade [m] and the objective."""

    bit: BitRock
    string: LumpedString
    limits: SetpointLimits
    options: RGDOptions
    founder_doc_per_blade_m: float
    objective: str = "msi"
    margin: float = 0.1

    def __call__(self, rock: Rock) -> Command:
        bit = replace(self.bit, epsilon_pa=rock.epsilon_pa, sigma_pa=rock.sigma_pa, mu=rock.mu)
        # the stability band is the model's (its cap); the founder limit is the operating one
        table = stability_table(bit, self.string, self.limits, self.options)
        opt = optimize_setpoint(bit, self.string, self.limits, self.objective, self.margin,
                                replace(self.options, doc_cap_per_blade_m=self.founder_doc_per_blade_m), table=table)
        return Command(opt.wob_n, opt.omega_rad_s)


class _Advice:
    """Advice from the advisor for the estimator's rock, renewed every period_s [s]. With an
    executor (live rigs), the advisor runs there and its answer is taken when it is ready, so that
    a solve of seconds never holds up a control step; without one, in step with the caller."""

    def __init__(self, advisor: Callable[[Rock], Command], estimator: RockBitEKF, wear_flat_m: float,
                 period_s: float, executor: concurrent.futures.Executor | None = None):
        if not (math.isfinite(period_s) and period_s > 0):
            raise ValueError(f"period_s = {period_s!r}: must be a finite number > 0 s")
        self.advisor, self.estimator, self.wear, self.period_s = advisor, estimator, wear_flat_m, period_s
        self.executor = executor
        self._job: tuple[float, Rock, concurrent.futures.Future] | None = None
        self.command: Command | None = None
        self.next_t = -math.inf
        self.history: list[tuple[float, float, float, float]] = []

    def feed(self, reading: Reading) -> None:
        if reading.fresh:
            self.estimator.add(reading.t_s, reading.wob_n, reading.torque_nm, reading.rotary_speed_rad_s,
                               reading.rop_m_s)

    def due(self, now: float) -> bool:
        """True when a new advice has just been taken (self.command)."""
        if self._job is not None:
            return self._collect()
        if now < self.next_t:
            return False
        self.next_t = now + self.period_s
        rock = rock_estimate(self.estimator, self.wear)
        if self.executor is not None:
            self._job = (now, rock, self.executor.submit(self.advisor, rock))
            return False
        try:
            command = self.advisor(rock)
        except InfeasibleSetpoint as exc:  # keep the last advice; say why
            log.warning("static advice at t = %.1f s infeasible for %s: %s", now, rock, exc)
            return False
        return self._take(now, rock, command)

    def _collect(self) -> bool:
        asked, rock, job = self._job
        if not job.done():
            return False
        self._job = None
        try:
            command = job.result()
        except Exception as exc:  # infeasible, or the worker died: keep the last advice; say why
            log.warning("static advice asked at t = %.1f s for %s failed: %s: %s", asked, rock, type(exc).__name__,
                        exc)
            return False
        return self._take(asked, rock, command)

    def _take(self, now: float, rock: Rock, command: Command) -> bool:
        self.command = command
        self.history.append((now, rock.epsilon_pa, command.wob_n, command.rotary_speed_rad_s))
        return True

    def report(self) -> dict:
        return {"advice": [dict(zip(("t_s", "epsilon_pa", "wob_n", "omega_rad_s"), h)) for h in self.history]}

    def close(self) -> None:
        if self.executor is not None:
            self.executor.shutdown(wait=False, cancel_futures=True)


class AdvisoryPolicy(BasePolicy):
    """Policy 3: every period_s [s], the static optimum for the estimated rock; ramp to it."""

    name = "static"

    def __init__(self, advice: _Advice, limits: Limits):
        super().__init__()
        self._advice, self._ramp = advice, _Ramp(limits)
        self._now = 0.0

    def start(self, now: float, reading: Reading, command: Command) -> None:
        self._ramp.start(now, command)
        self._advice.feed(reading)
        self._advice.due(now)

    def propose(self, now: float, reading: Reading) -> Proposal:
        self._now = now
        self._advice.feed(reading)
        self._advice.due(now)
        advice = self._advice.command
        target = advice or Command(*self._ramp.last)
        why = ("static advice for the estimated rock: W = {:.1f} kN, {:.0f} rpm".format(
            advice.wob_n / 1e3, advice.rotary_speed_rad_s * 30 / math.pi) if advice else "no static advice yet: holding")
        return Proposal(self._ramp.toward(now, (target.wob_n, target.rotary_speed_rad_s)), why)

    def applied(self, command: Command, accepted: bool) -> None:
        self._ramp.applied(self._now, command)

    def report(self) -> dict:
        return self._advice.report()

    def close(self) -> None:
        self._advice.close()


class NMPCPolicy(BasePolicy):
    """Policy 4: the NMPC from the observer's estimate toward the current stand's bottom; a new
    stand is added when the estimated bit is within renew_m [m] of it (no stop at connections).
    It needs a fresh sample every control interval (10 Hz). guard: a stick-slip supervisor
    whose WOB ceiling the plan keeps to (control.stick_slip_guard; None: none)."""

    name = "nmpc"
    sample_rate_hz = 10.0

    def __init__(self, nmpc: NMPC, make_observer: Callable[[np.ndarray], EKF], advice: _Advice, stand_m: float,
                 renew_m: float = 0.5, guard: StickSlipGuard | None = None):
        super().__init__()
        self.nmpc, self._make_observer, self._advice, self.guard = nmpc, make_observer, advice, guard
        self.stand_m, self.renew_m = stand_m, renew_m
        self._u = np.zeros(2)
        self.target_m = math.nan
        self.observer: EKF | None = None
        self.observer_resets = 0
        self._map = DashboardMap("NMPC")

    def _rock(self) -> Rock:
        return rock_estimate(self._advice.estimator, self._advice.wear)

    def _restart_observer(self, reading: Reading, rock: Rock) -> np.ndarray:
        """A new observer at steady drilling at the applied command and the measured depth (for
        the model's own rock if the estimated one gives no steady cutting there, e.g. a diverged
        contact-force estimate)."""
        u, depth = (float(self._u[0]), float(self._u[1])), reading.block_depth_m
        try:
            q0 = self.nmpc.model.steady_state(*u, rock, depth_m=depth)
        except ValueError as exc:
            log.warning("NMPC observer restart: %s for the estimated rock %s; starting from the model's rock", exc,
                        rock)
            q0 = self.nmpc.model.steady_state(*u, None, depth_m=depth)
        self.observer = self._make_observer(q0)
        return self.observer.step(reading.surface_measurement(), self._u, rock)

    def _estimate(self, reading: Reading) -> np.ndarray:
        self._advice.feed(reading)
        rock = self._rock()
        if self.observer is None:
            return self._restart_observer(reading, rock)
        try:
            with np.errstate(invalid="ignore", over="ignore"):
                if reading.fresh:
                    q = self.observer.step(reading.surface_measurement(), self._u, rock)
                else:
                    self.observer.predict(self._u, rock)
                    q = self.observer.q.copy()
        except np.linalg.LinAlgError:  # a diverged covariance (singular innovation covariance)
            q = np.full(self.nmpc.model.nq, np.nan)
        if not np.all(np.isfinite(q)):  # the estimator's watchdog: never plan from a non-finite state
            self.observer_resets += 1
            log.error("NMPC observer diverged at t = %.2f s (estimate %s); restarted at the applied command",
                      reading.t_s, q)
            q = self._restart_observer(reading, rock)
        return q

    def start(self, now: float, reading: Reading, command: Command) -> None:
        self._u = np.array([command.wob_n, command.rotary_speed_rad_s])
        q = self._estimate(reading)
        self.target_m = q[I_DEPTH] + self.stand_m
        if self._advice.due(now):
            self.nmpc.safe_point = (self._advice.command.wob_n, self._advice.command.rotary_speed_rad_s)
        self.nmpc.reset(tuple(self._u))
        self.nmpc.warm_up(q, self.target_m, self._rock())

    def propose(self, now: float, reading: Reading) -> Proposal:
        q = self._estimate(reading)
        if self.guard is not None and reading.fresh and reading.t_s > self.guard.last_t_s:  # a repeat: no news
            self.guard.update(reading.t_s, reading.torque_nm, float(self._u[1]), float(self._u[0]),
                              self.observer_resets)
            self.nmpc.wob_ceiling_n = self.guard.ceiling_n
        if self._advice.due(now):
            self.nmpc.safe_point = (self._advice.command.wob_n, self._advice.command.rotary_speed_rad_s)
            self._map_for_the_dashboard()
        self.stability_map = self._map.poll()
        if q[I_DEPTH] > self.target_m - self.renew_m:
            self.target_m += self.stand_m
        plan = self.nmpc.step(q, self.target_m, self._rock())
        self.solve_time_s, self.status = plan.solve_time_s, plan.status
        self.plan = plan.path(now, self.nmpc.model.dt_s)
        return Proposal(Command(*plan.u0), f"NMPC ({plan.status}, {plan.solve_time_s * 1e3:.0f} ms) toward "
                                           f"{self.target_m:.1f} m")

    def _map_for_the_dashboard(self) -> None:
        """Live (the advice has a worker): a regime map of the estimated rock for the dashboard's
        stability map, renewed with each advice."""
        if self._advice.executor is None:
            return
        a, rock = self._advice.advisor, self._rock()
        bit = replace(a.bit, epsilon_pa=rock.epsilon_pa, sigma_pa=rock.sigma_pa, mu=rock.mu)
        self._map.submit(self._advice.executor, bit, a.string, a.limits, a.options)

    def applied(self, command: Command, accepted: bool) -> None:
        self._u = np.array([command.wob_n, command.rotary_speed_rad_s])
        if not accepted:  # the rig holds another command than the plan's: rate limits start from it
            self.nmpc.note_applied(tuple(self._u))

    @property
    def fallbacks(self) -> int:
        return self.nmpc.stats.shifted + self.nmpc.stats.held

    def report(self) -> dict:
        return ({"solver": self.nmpc.stats.summary(), "startup_s": self.nmpc.startup_s,
                 "observer_resets": self.observer_resets} | self._advice.report()
                | (self.guard.report() if self.guard is not None else {}))

    def close(self) -> None:
        self._advice.close()


# --- wiring to a scenario -------------------------------------------------------------------
@dataclass(frozen=True)
class Setup:
    """Everything a closed-loop run of a scenario needs (SI).

    model: the controllers' case (the scenario's bit with the rock at the start depth, its
    string); plant_bit/plant_string: the plant's (with the model mismatch); layers: the true
    formation (never given to a controller); start_depth_m, stand_m: the interval drilled;
    start: the command at t = 0; limits: operating limits and ramps of every policy (the NMPC's
    view of scenario.rig, its torque less torque_margin [-], which the static advice also
    plans to); weight_in_mud_n: the string's buoyed weight [N] (for the hook load);
    sensors: sensor noise and rate; settings: of the closed loop; dt_s: plant step [s]; perturbation:
    the bit-speed kick at t = 0 [-]; advice_period_s: of the static advice [s]; nmpc_options,
    nmpc_weights: the NMPC's solver options and cost weights; live: the policies drive a live
    rig (the twin) on its clock, so that work taking seconds must run off the control path;
    torque_margin: how far below the rig's torque the controllers plan [-] (the envelope holds
    the rig's own)."""

    scenario: Scenario
    model: Case
    plant_bit: BitRock
    plant_string: LumpedString
    layers: Layers
    start_depth_m: float
    stand_m: float
    start: Command
    limits: Limits
    weight_in_mud_n: float
    sensors: SensorSpec = SensorSpec()
    settings: LoopSettings = LoopSettings()
    dt_s: float = 5e-3
    perturbation: float = 0.0
    advice_period_s: float = 300.0
    nmpc_options: NMPCOptions = NMPCOptions()
    nmpc_weights: Weights = AUTODRILL_WEIGHTS
    live: bool = False
    chain: TorsionalString | None = None
    top_drive: TopDrive | None = None
    torque_margin: float = 0.1

    @classmethod
    def create(cls, scenario: Scenario, case: Case, *, stand_m: float, start_depth_m: float | None = None,
               start: Command | None = None, mismatch: Mismatch = Mismatch(), torque_margin: float = 0.1,
               **kw) -> "Setup":
        """From a scenario: operating limits = `Limits.from_rig` of scenario.rig (its WOB and
        speed ranges and ramps, its torque less torque_margin [-]); interval [start_depth_m,
        + stand_m] inside the formation; the bit's rock in the model is the layer's at the start depth; the plant
        step dt_s and the kick perturbation default to the scenario's simulation settings
        (the step must divide the control interval)."""
        depth = scenario.simulation.start_depth if start_depth_m is None else float(start_depth_m)
        base = scenario.formation.base_m
        if not (math.isfinite(stand_m) and stand_m > 0):
            raise ValueError(f"stand_m = {stand_m!r}: must be a length > 0 m")
        if depth + stand_m > base + 1e-9 or depth < scenario.formation.top_m:
            raise ValueError(f"the interval {depth:g}-{depth + stand_m:g} m leaves the formation "
                             f"({scenario.formation.top_m:g}-{base:g} m); valid: start depth + stand <= {base:g} m")
        model = replace(case, bit=scenario.bit_rock(depth))
        plant_bit, plant_string = plant_physics(model.bit, case.string, mismatch)
        limits = Limits.from_rig(scenario.rig, torque_margin=torque_margin)
        sim = scenario.simulation
        start = start or Command(sim.wob, sim.rotary_speed)
        kw.setdefault("dt_s", sim.time_step)
        kw.setdefault("perturbation", sim.perturbation)
        interval = kw.get("settings", LoopSettings()).control_interval_s
        if abs(interval / kw["dt_s"] - round(interval / kw["dt_s"])) > 1e-9 * interval / kw["dt_s"]:
            raise ValueError(f"dt_s = {kw['dt_s']!r} s: must divide the control interval {interval!r} s")
        return cls(scenario, model, plant_bit, plant_string, case.layers, depth, float(stand_m), start, limits,
                   string_weight_in_mud_n(scenario), torque_margin=torque_margin, **kw)

    @property
    def target_depth_m(self) -> float:
        return self.start_depth_m + self.stand_m

    def plant(self, wob_n: float, omega_rad_s: float, layers: Layers | None = None,
              depth_m: float | None = None) -> RGDSimulator:
        """The plant, steady at (W0, Ω0) with the bit-speed kick, at depth_m (default: start)."""
        return RGDSimulator(self.plant_bit, self.plant_string, wob_n, omega_rad_s, dt_s=self.dt_s,
                            options=self.model.options, layers=layers or self.layers,
                            start_depth_m=self.start_depth_m if depth_m is None else depth_m,
                            perturbation=self.perturbation, chain=self.chain, top_drive=self.top_drive)

    def with_drive(self, kind: str) -> "Setup":
        """This setup with a top drive of `kind` ("stiff" speed PI, "soft" SoftSpeed, "ztorque"
        impedance matching) on the string's torsional chain in the plant (sim.top_drive); the
        policies set the drive's speed set point as before."""
        sc = self.scenario
        chain, drive = drive_on_string(kind, sc.drill_string.sections_si(), sc.drill_string.damping_ratio,
                                       sc.rig.max_torque)
        string = replace(self.plant_string, k_torsion_nm_rad=chain.series_stiffness_nm_rad)
        return replace(self, plant_string=string, chain=chain, top_drive=drive)

    def rig_sensors(self, plant: RGDSimulator, seed_offset: int = 0) -> RigSensors:
        return RigSensors(plant, self.weight_in_mud_n, replace(self.sensors, seed=self.sensors.seed + seed_offset))

    def interval_layers(self) -> list[tuple[float, float, float]]:
        """(thickness [m], ε [Pa], σ [Pa]) of each layer the interval crosses."""
        lo, hi = self.start_depth_m, self.target_depth_m
        tops = list(self.layers.tops_m) + [math.inf]
        out = []
        for i in range(len(self.layers.tops_m)):
            h = min(hi, tops[i + 1]) - max(lo, tops[i])
            if h > 1e-9:
                out.append((h, float(self.layers.epsilon_pa[i]), float(self.layers.sigma_pa[i])))
        return out

    def advisor(self) -> StaticAdvisor:
        return StaticAdvisor(self.model.bit, self.model.string,
                             SetpointLimits.from_rig(self.scenario.rig, torque_margin=self.torque_margin),
                             self.model.options, self.limits.doc_max_m)

    def stability_bands(self) -> list[tuple[str, StabilityTable]]:
        """The plant's stable speed band over WOB in each layer of the interval (for plots)."""
        limits = self.advisor().limits
        return [(f"{eps / 1e6:.0f} MPa", stability_table(self.plant_bit.with_rock(eps, sig), self.plant_string, limits,
                                                         self.model.options))
                for _, eps, sig in self.interval_layers()]

    def advice(self) -> _Advice:
        """The static advice on the online estimator; live, solved in a worker process."""
        est = RockBitEKF(self.model.bit, self.model.string, self.sensors.noise, options=self.model.options)
        executor = (concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"))
                    if self.live else None)
        return _Advice(self.advisor(), est, self.model.bit.wear_flat_m, self.advice_period_s, executor)

    def scan(self, wobs_n, speeds_rad_s, hold_s: float = 60.0, progress=None) -> DrillOffScan:
        """The drill-off scan of every layer in the interval (plant copies holding each layer's rock)."""
        rocks = self.interval_layers()

        def make_plant(i: int, wob: float, omega: float) -> RGDSimulator:
            _, eps, sig = rocks[i]
            uniform = Layers(np.array([-math.inf]), np.array([eps]), np.array([sig]))
            return self.plant(wob, omega, layers=uniform)

        return drill_off_scan(make_plant, lambda p: self.rig_sensors(p, seed_offset=1000), [r[0] for r in rocks],
                              self.limits, wobs_n, speeds_rad_s, hold_s=hold_s,
                              control_interval_s=self.settings.control_interval_s, progress=progress)


DEFAULT_SCAN_WOBS_N = tuple(np.arange(60e3, 300e3 + 1, 20e3))
DEFAULT_SCAN_SPEEDS_RPM = (100, 120, 140, 160, 180, 200)


@register("fixed")
def fixed_policy(setup: Setup) -> HoldPolicy:
    """The start set point, held."""
    return HoldPolicy("fixed", setup.start, setup.limits)


def best_fixed_policy(setup: Setup, scan: DrillOffScan | None = None, progress=None) -> HoldPolicy:
    """The best set point of a drill-off scan (default grid: 60-300 kN by 20 kN at 100-200 rpm,
    capped at the rig's limits), held."""
    lim = setup.limits
    if scan is None:
        rpm = 2 * math.pi / 60
        speeds = [s * rpm for s in DEFAULT_SCAN_SPEEDS_RPM if s * rpm <= lim.speed_max_rad_s * (1 + 1e-9)]
        wobs = [w for w in DEFAULT_SCAN_WOBS_N if w <= lim.wob_max_n]
        scan = setup.scan(wobs, speeds, progress=progress)
    target, rop = scan.best()
    return HoldPolicy("best-fixed", target, lim, {"scan_rop_m_s": rop, "scan_points": len(scan.points)})


register("best-fixed")(best_fixed_policy)


@register("static")
def static_policy(setup: Setup):
    """The static optimum for the rock estimate: offline renewed every advice period in step
    with the simulation (AdvisoryPolicy); live re-solved in a worker whenever the twin's
    estimate moves (static_optimum.StaticController)."""
    if setup.live:
        from .static_optimum import StaticController

        return StaticController(setup.model.bit, setup.model.string, setup.advisor().limits,
                                (setup.limits.wob_rate_n_s, setup.limits.speed_rate_rad_s2), options=setup.model.options)
    return AdvisoryPolicy(setup.advice(), setup.limits)


@register("nmpc")
def nmpc_policy(setup: Setup) -> NMPCPolicy:
    """The NMPC auto-driller on its state observer, the static advice as its safe point, under
    the stick-slip guard (on the model's string, the NMPC's WOB range, the rig's torque limit,
    the torque sensor's noise)."""
    model = ControlModel(setup.model.bit, setup.model.string, setup.model.options,
                         dt_s=setup.settings.control_interval_s)
    nmpc = NMPC(model, setup.limits, setup.nmpc_options, setup.nmpc_weights,
                u_start=(setup.start.wob_n, setup.start.rotary_speed_rad_s))
    n = setup.sensors.noise
    std = (n.wob_n, n.torque_nm, setup.sensors.block_depth_std_m)
    guard = StickSlipGuard(setup.model.string, setup.limits, setup.scenario.rig.max_torque, n.torque_nm)
    return NMPCPolicy(nmpc, lambda q0: EKF(model, q0, measurement_std=std), setup.advice(), setup.stand_m,
                      guard=guard)


def make_policy(kind: str, setup: Setup, *, scan: DrillOffScan | None = None, progress=None):
    """The registered policy `kind` (control.policy.policy_names()) for the setup; best-fixed
    takes a drill-off scan (run here unless one is given)."""
    if kind == "best-fixed":
        return best_fixed_policy(setup, scan, progress)
    return policy_factory(kind)(setup)


def envelope_violations(result: ClosedLoopResult, limits: EnvelopeLimits, start: Command) -> int:
    """Applied commands of a run's log that a fresh envelope, fed the same sensor readings,
    does not accept: every row's applied command is checked in turn (the log's own record
    that nothing outside the envelope reached the rig)."""
    log = result.log
    env = SafetyEnvelope(limits, start, now=0.0)
    bad = 0
    for i in range(log["t_s"].size):
        frame = Frame(float(log["read_t_s"][i]), {
            "wob": float(log["wob_read_n"][i]), "hook_load": float(log["hook_load_read_n"][i]),
            "surface_torque": float(log["torque_read_nm"][i]), "rop": float(log["rop_read_m_s"][i]),
            "rotary_speed": float(log["speed_read_rad_s"][i])})
        applied = Command(float(log["wob_applied_n"][i]), float(log["speed_applied_rad_s"][i]))
        decision = env.check(applied, float(log["t_s"][i]), frame)
        bad += not decision.accepted
        if not decision.accepted:  # go on from what was applied
            env.rearm(float(log["t_s"][i]), applied)
    return bad


def drill(setup: Setup, policy, progress: Callable[[float], None] | None = None,
          clamp: bool = True) -> ClosedLoopResult:
    """Run `policy` on a fresh plant of the setup from its start command to the interval's end;
    the metrics get `envelope_violations` from a replay of the log.

    clamp: the envelope's clamp mode (default): a proposal outside a bound is moved to the
    nearest value inside every bound (and counted as modified) instead of refused with the
    last safe command held. Holding is unsafe when the state moves: a held WOB that the
    torque bound excluded a moment later stays applied."""
    plant = setup.plant(setup.start.wob_n, setup.start.rotary_speed_rad_s)
    limits = EnvelopeLimits.from_scenario(setup.scenario, options=setup.model.options)
    envelope = SafetyEnvelope(limits, setup.start, now=plant.t_s, clamp=clamp)
    result = run_closed_loop(plant, setup.rig_sensors(plant), envelope, policy, setup.target_depth_m,
                             setup.scenario.rig, setup.settings, progress=progress)
    result.metrics["envelope_violations"] = envelope_violations(result, limits, setup.start)
    return result
