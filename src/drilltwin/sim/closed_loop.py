"""Closed-loop drilling experiments: a driller policy against the full RGD delay plant (never a
controller's own model), through rig sensors and a safety envelope, scored from the plant.

The four roles are separate objects passed in (do-mpc's model/simulator/estimator/controller):
- plant: an `RGDSimulator` (build it with `plant_physics` for model mismatch);
- sensors: `read()` returns the noisy sample a controller sees (with .t_s, .fresh, .frame());
- envelope: `check(proposal, now, frame)` returns a decision with .accepted, .command (the
  command to apply: the proposal, or the last safe one), .status and .reasons;
- policy: the one contract of drilltwin.control.policy (start, propose -> Proposal with a
  .command of .wob_n [N] and .rotary_speed_rad_s [rad/s], applied, report), as in the live twin.

Every control interval: read the sensors, ask the policy, pass the proposal through the
envelope, apply what the envelope allows (the plant holds it to the next interval) and log
both. At t = 0 the rig runs at the initial command; the policy is asked from the first
interval on. The run ends when the bit reaches the target depth (time to drill) or at
max_duration_s.

Scores (`ClosedLoopResult.metrics`), from the plant's recorded state at every step (SI):
- time to drill [s] and mean ROP = drilled / time [m/s];
- mean MSE at the bit = ∫(W·V + T·ω) dt / (A·∫V dt) [Pa]: the energy delivered at the bit per
  volume drilled (Teale 1965's definition, thesis Eq. 3-1 integrated over the run);
- after the first torsional period 2π√(I/K_t) (the start transient): stuck time and its
  fraction, off-bottom (bit-bounce) time and fraction, and the stick-slip severity per
  window, (max − min)(ω − Ω0)/(2·mean Ω0) (the usual (max − min)/(2·mean) of the bit speed,
  with the set point's own ramps removed), as window mean and maximum;
- from the command log (`count_violations`, against the scenario's rig limits): commands
  outside the rig's input box, changes faster than the rig's ramps (both for proposals and
  for applied commands), proposals the envelope refused, watchdog trips; from the plant:
  time with the true surface torque above the rig's limit and the largest depth of cut per
  blade.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from ..physics.bit_rock import BitRock
from ..physics.drillstring import LumpedString
from .rgd import RGDSimulator

if TYPE_CHECKING:  # the scenario's rig limits, read by attribute only
    from ..config.models import RigLimits

LOG_COLUMNS = ("t_s", "wob_proposed_n", "speed_proposed_rad_s", "wob_applied_n", "speed_applied_rad_s",
               "accepted", "bit_depth_m", "bit_speed_rad_s", "surface_torque_nm", "read_t_s", "wob_read_n",
               "hook_load_read_n", "torque_read_nm", "speed_read_rad_s", "rop_read_m_s")
WINDOW_COLUMNS = ("t_end_s", "depth_end_m", "rop_m_s", "mse_pa", "severity", "stuck_s", "off_bottom_s")


@dataclass(frozen=True)
class Mismatch:
    """Relative error of the controller's model: the plant's friction μ is (1 + friction) and
    its axial and torsional damping (1 + damping) times the model's [-], each > −1."""

    friction: float = 0.0
    damping: float = 0.0

    def __post_init__(self) -> None:
        for name in ("friction", "damping"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > -1.0):
                raise ValueError(f"Mismatch.{name} = {value!r}: valid range is > -1 (a relative change)")


def plant_physics(bit: BitRock, string: LumpedString, mismatch: Mismatch) -> tuple[BitRock, LumpedString]:
    """The plant's bit and string: the model's with the mismatch applied."""
    k = 1.0 + mismatch.damping
    return (replace(bit, mu=bit.mu * (1.0 + mismatch.friction)),
            replace(string, c_axial_ns_m=string.c_axial_ns_m * k, c_torsion_nms=string.c_torsion_nms * k))


@dataclass(frozen=True)
class LoopSettings:
    """control_interval_s: policy period [s]; window_s: scoring window, also the chunk the
    plant is run in [s] (a whole number of control intervals); max_duration_s: the run stops
    here if the target is not reached [s]; settle_s: start transient left out of the
    stick-slip and bit-bounce figures [s] (None: the string's first torsional period)."""

    control_interval_s: float = 0.1
    window_s: float = 10.0
    max_duration_s: float = 4 * 3600.0
    settle_s: float | None = None

    def __post_init__(self) -> None:
        for name in ("control_interval_s", "window_s", "max_duration_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"LoopSettings.{name} = {value!r}: must be a finite number > 0 s")
        ratio = self.window_s / self.control_interval_s
        if abs(ratio - round(ratio)) > 1e-9 * ratio:
            raise ValueError(f"LoopSettings.window_s = {self.window_s!r}: must be a whole number of control "
                             f"intervals ({self.control_interval_s!r} s)")
        if self.settle_s is not None and not (math.isfinite(self.settle_s) and self.settle_s >= 0):
            raise ValueError(f"LoopSettings.settle_s = {self.settle_s!r}: must be a finite number >= 0 s")


@dataclass(frozen=True)
class ClosedLoopResult:
    """One policy's run. log: one row per control interval (LOG_COLUMNS, SI: the proposal, the
    applied command, accepted 1/0, the plant's true bit depth, bit speed and surface torque,
    and the sensor reading the policy saw);
    statuses: the envelope's word per row; windows: per scoring window (WINDOW_COLUMNS);
    metrics: the scores (see the module docstring); policy: the policy's own report."""

    name: str
    start_depth_m: float
    target_depth_m: float
    log: dict[str, np.ndarray]
    statuses: tuple[str, ...]
    windows: dict[str, np.ndarray]
    metrics: dict[str, float]
    policy: dict[str, Any] = field(default_factory=dict)


def count_violations(log: dict[str, np.ndarray], start: tuple[float, float], rig: RigLimits) -> dict[str, int]:
    """Rows whose command is outside the rig's (0, max_wob] × (0, max_rotary_speed], and rows
    whose command changes faster than the rig's ramps from the command applied at the row
    before (`start` before the first): for the proposals (the change the policy asked of the
    rig as it ran) and the applied commands."""
    t = np.concatenate([[0.0], log["t_s"]])
    dt = np.diff(t)
    tol = 1e-9
    before = (np.concatenate([[start[0]], log["wob_applied_n"][:-1]]),
              np.concatenate([[start[1]], log["speed_applied_rad_s"][:-1]]))
    out = {}
    for kind in ("proposed", "applied"):
        wob, speed = log[f"wob_{kind}_n"], log[f"speed_{kind}_rad_s"]
        box = ((wob <= 0) | (wob > rig.max_wob * (1 + tol))
               | (speed <= 0) | (speed > rig.max_rotary_speed * (1 + tol)))
        fast = ((np.abs(wob - before[0]) > rig.wob_ramp * dt * (1 + tol) + tol * rig.max_wob)
                | (np.abs(speed - before[1]) > rig.rotary_ramp * dt * (1 + tol) + tol * rig.max_rotary_speed))
        out[f"input_violations_{kind}"] = int(box.sum())
        out[f"rate_violations_{kind}"] = int(fast.sum())
    return out


class _Score:
    """Integrals over the plant's recorded steps, per scoring window and in total."""

    def __init__(self, plant: RGDSimulator, settle_s: float, target_m: float):
        self.area = math.pi * plant.bit.radius_m ** 2
        self.blades = plant.bit.blades
        self.settle_s, self.target_m = settle_s, target_m
        self.windows: list[tuple[float, ...]] = []
        self.energy = self.drilled_by_v = self.stuck = self.off = self.after = 0.0
        self.max_doc = 0.0
        self.reached_at: float | None = None

    def add(self, r, dt: float) -> None:
        """One chunk's RGDResult; rows past the target depth are left out."""
        keep = np.ones(r.t_s.size, bool)
        hit = np.flatnonzero(r.depth_m >= self.target_m)
        if hit.size:
            keep[hit[0] + 1:] = False
            self.reached_at = float(r.t_s[hit[0]])
        v, w = r.rop_m_s[keep], r.bit_speed_rad_s[keep]
        energy = float(np.sum(r.wob_n[keep] * v + r.tob_nm[keep] * w) * dt)
        advance = float(np.sum(v) * dt)
        late = keep & (r.t_s > self.settle_s)
        stuck = float(np.count_nonzero(r.bit_speed_rad_s[late] == 0.0) * dt)
        off = float(np.count_nonzero(r.depth_of_cut_m[late] == 0.0) * dt)
        slip = r.bit_speed_rad_s[late] - r.surface_speed_rad_s[late]
        severity = float(np.ptp(slip) / (2 * np.mean(r.surface_speed_rad_s[late]))) if slip.size else math.nan
        self.energy += energy
        self.drilled_by_v += advance
        self.stuck += stuck
        self.off += off
        self.after += float(np.count_nonzero(late) * dt)
        if np.any(keep):
            self.max_doc = max(self.max_doc, float(np.max(r.depth_of_cut_m[keep])) / self.blades)
            span = float(np.count_nonzero(keep) * dt)
            self.windows.append((float(r.t_s[keep][-1]), float(r.depth_m[keep][-1]), advance / span,
                                 energy / (self.area * advance) if advance > 0 else math.nan,
                                 severity, stuck, off))

    def metrics(self, start_m: float, t_end: float, reached: bool) -> dict[str, float]:
        w = np.array(self.windows) if self.windows else np.full((0, len(WINDOW_COLUMNS)), math.nan)
        drilled = (w[-1, 1] if w.size else start_m) - start_m
        sev = w[:, 4][np.isfinite(w[:, 4])] if w.size else np.array([])
        return {
            "reached": float(reached), "time_to_drill_s": t_end if reached else math.nan, "duration_s": t_end,
            "drilled_m": float(drilled), "mean_rop_m_s": float(drilled / t_end) if t_end > 0 else math.nan,
            "mean_mse_pa": self.energy / (self.area * self.drilled_by_v) if self.drilled_by_v > 0 else math.nan,
            "settle_s": self.settle_s, "stuck_s": self.stuck,
            "stuck_fraction": self.stuck / self.after if self.after > 0 else math.nan,
            "bit_bounce_s": self.off, "bit_bounce_fraction": self.off / self.after if self.after > 0 else math.nan,
            "severity_mean": float(np.mean(sev)) if sev.size else math.nan,
            "severity_max": float(np.max(sev)) if sev.size else math.nan,
            "max_doc_per_blade_m": self.max_doc,
        }


def run_closed_loop(plant: RGDSimulator, sensors, envelope, policy, target_depth_m: float,
                    rig: RigLimits, settings: LoopSettings = LoopSettings(), name: str | None = None,
                    progress: Callable[[float], None] | None = None) -> ClosedLoopResult:
    """Drill from the plant's current depth to target_depth_m [m] with `policy` (see the
    module docstring), the command log checked against the scenario's rig limits `rig` (config
    RigLimits: max WOB, rotary speed and torque, ramps); progress is called with the fraction
    of the interval drilled."""
    start_m = plant.measurement().depth_m
    if not (math.isfinite(target_depth_m) and target_depth_m > start_m):
        raise ValueError(f"target_depth_m = {target_depth_m!r}: must be below the bit at {start_m:.6g} m")
    settle = settings.settle_s
    if settle is None:
        settle = 2 * math.pi / plant.string.torsional_frequency_rad_s
    start_cmd = envelope.last_safe
    start = (start_cmd.wob_n, start_cmd.rotary_speed_rad_s)
    rows: list[tuple] = []
    statuses: list[str] = []
    k_t = plant.string.k_torsion_nm_rad
    state = {"first": True}

    def control(_m) -> tuple[float, float]:
        now = plant.t_s
        reading = sensors.read()
        if state["first"]:
            state["first"] = False
            policy.start(now, reading, start_cmd)
            return start
        proposal = policy.propose(now, reading).command
        decision = envelope.check(proposal, now, reading.frame())
        cmd = decision.command
        policy.applied(cmd, decision.accepted)
        y = plant.y
        rows.append((now, proposal.wob_n, proposal.rotary_speed_rad_s, cmd.wob_n, cmd.rotary_speed_rad_s,
                     float(decision.accepted), start_m + y[0], y[3], k_t * (y[5] - y[2]), reading.t_s,
                     reading.wob_n, reading.hook_load_n, reading.torque_nm, reading.rotary_speed_rad_s,
                     reading.rop_m_s))
        statuses.append(str(getattr(decision.status, "value", decision.status)))
        return cmd.wob_n, cmd.rotary_speed_rad_s

    score = _Score(plant, plant.t_s + settle, target_depth_m)
    t0 = plant.t_s
    wall = time.perf_counter()
    while score.reached_at is None and plant.t_s - t0 < settings.max_duration_s - 1e-9:
        chunk = min(settings.window_s, settings.max_duration_s - (plant.t_s - t0))
        r = plant.run(chunk, controller=control, control_interval_s=settings.control_interval_s)
        score.add(r, plant.dt_s * plant.record_every)
        if progress:
            progress(min((plant.measurement().depth_m - start_m) / (target_depth_m - start_m), 1.0))
    wall = time.perf_counter() - wall
    reached = score.reached_at is not None
    t_end = (score.reached_at if reached else plant.t_s) - t0
    log = {c: np.array([r[i] for r in rows], float) for i, c in enumerate(LOG_COLUMNS)}
    if reached:  # commands after the bit reached the target are not part of the run
        keep = log["t_s"] <= score.reached_at + 1e-12
        log = {c: v[keep] for c, v in log.items()}
        statuses = statuses[:int(keep.sum())]
    metrics = score.metrics(start_m, t_end, reached)
    metrics |= count_violations(log, start, rig)
    metrics["envelope_refusals"] = statuses.count("refused")
    metrics["envelope_modified"] = statuses.count("modified")
    metrics["envelope_halts"] = statuses.count("tripped") + statuses.count("disengaged")
    over = log["surface_torque_nm"] > rig.max_torque
    metrics["torque_over_limit_s"] = float(over.sum() * settings.control_interval_s)
    metrics["max_surface_torque_nm"] = float(log["surface_torque_nm"].max()) if over.size else math.nan
    metrics["control_steps"] = int(log["t_s"].size)
    metrics["wall_s"] = wall
    metrics["x_real_time"] = (plant.t_s - t0) / wall if wall > 0 else math.nan
    windows = np.array(score.windows) if score.windows else np.full((0, len(WINDOW_COLUMNS)), math.nan)
    return ClosedLoopResult(name or getattr(policy, "name", "policy"), start_m, float(target_depth_m), log,
                            tuple(statuses), {c: windows[:, i] for i, c in enumerate(WINDOW_COLUMNS)},
                            metrics, policy.report())
