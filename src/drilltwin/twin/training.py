"""Training runs: the virtual rig with scripted events, and a score (`drilltwin train`).

A training scenario is a scenario YAML (as examples/demo_well.yaml) with a `training:` section:

    training:
      target_depth: 1008 m      # the run ends there (default: well.depth) ...
      time_limit: 12 min        # ... or after this much rig time from its start
      par_time: 10 min          # an expert's time to the target: the time score is 1 at or below it
      scoring: {stop_wob: 20 kN, kick_response_limit: 2 min, refusal_limit: 10, weights: {...}}
      events:                   # each at a rig time `at` from the start, or when the hole reaches `depth`
        - {type: formation, depth: 1003 m, layer: 0, epsilon: 190 MPa, sigma: 700 MPa}
        - {type: stick_slip, at: 2 min, mu: 0.5, damping_factor: 0.2}
        - {type: kick, at: 4 min, rate: 300 L/min, duration: 5 min}
        - {type: washout, at: 6 min, diameter: 0.5 in}
        - {type: bit_wear, at: 1 min, wear_flat: 1.3 mm, over: 3 min}

formation: the rock (ε, σ) of one of the scenario's layers (index from 0) changes; stick_slip:
the plant's bit-rock friction μ and/or its torsional damping (× damping_factor); kick: a
formation influx at `rate` (for `duration`, default until the end); washout: a hole of
`diameter` in the string (less standpipe pressure and bit hydraulic power); bit_wear: the wear
flat grows to `wear_flat` (linearly over `over`, default at once). The twin is never told.

The score (see SCORE_DEFINITIONS, written into score.json with the weights): each part in
[0, 1], the total 100 × Σ wᵢ sᵢ / Σ wᵢ over the parts that apply (the kick part only if a kick
was scripted and the twin raised its alarm). Figures come from the plant's own account
(VirtualRig.truth), never from the twin's estimates; alarms and set points from the twin's hub.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, ValidationError, model_validator

from ..config import Scenario
from ..config.loading import ConfigError, describe_error, read_mapping
from ..config.types import ConfigModel, Force, Length, NonNegativeLength, Pressure, Time, quantity

Time0 = quantity("time", allow_zero=True)
FlowRate = quantity("flow_rate")
MPA = 1e6
RPM = 60 / (2 * math.pi)
KICK_CODES = ("KICK", "ADVISOR_KICK")
"""The twin's kick alarms: its kick detector's and its expert-system advisor's (twin.well_ops)."""
SAMPLE_EVERY_S = 1.0
"""Rig time between two points of the timeline [s]."""
T_TOL_S = 1e-6
"""A time is reached this close to it [s] (the rig's clock sums steps)."""


# --- the training section ---------------------------------------------------------------------

class _Event(ConfigModel):
    at: Time0 | None = Field(None, description="Rig time from the start of the run [s], >= 0")
    depth: Length | None = Field(None, description="Hole depth at which it happens [m], > 0")

    @model_validator(mode="after")
    def _one_trigger(self):
        if (self.at is None) == (self.depth is None):
            raise ValueError("give exactly one of at (a rig time) or depth (a hole depth)")
        return self


class FormationEvent(_Event):
    type: Literal["formation"]
    layer: int = Field(ge=0, description="Index of the scenario's formation layer, from 0")
    epsilon: Pressure = Field(description="Its new intrinsic specific energy ε [Pa], > 0")
    sigma: Pressure = Field(description="Its new contact strength σ [Pa], > 0")


class StickSlipEvent(_Event):
    type: Literal["stick_slip"]
    mu: float | None = Field(None, ge=0, le=2, description="New bit-rock friction μ [-], 0..2")
    damping_factor: float | None = Field(None, ge=0, lt=1, description="Torsional damping × this [-], 0 <= f < 1")

    @model_validator(mode="after")
    def _something(self):
        if self.mu is None and self.damping_factor is None:
            raise ValueError("give mu and/or damping_factor")
        return self


class KickEvent(_Event):
    type: Literal["kick"]
    rate: FlowRate = Field(description="Influx from the formation [m³/s], > 0")
    duration: Time0 | None = Field(None, description="How long it flows [s] (default: to the end)")


class WashoutEvent(_Event):
    type: Literal["washout"]
    diameter: Length = Field(description="Diameter of the hole in the string [m], > 0")


class BitWearEvent(_Event):
    type: Literal["bit_wear"]
    wear_flat: NonNegativeLength = Field(description="Wear flat it grows to [m], >= the scenario's")
    over: Time0 = Field(0.0, description="Over how much rig time it grows [s] (0: at once)")


Event = Annotated[FormationEvent | StickSlipEvent | KickEvent | WashoutEvent | BitWearEvent,
                  Field(discriminator="type")]


class Weights(ConfigModel):
    """Weights of the score's parts [-], >= 0, not all 0."""

    time_to_depth: float = Field(0.35, ge=0)
    mse: float = Field(0.2, ge=0)
    dysfunction: float = Field(0.25, ge=0)
    kick_response: float = Field(0.1, ge=0)
    refusals: float = Field(0.1, ge=0)

    @model_validator(mode="after")
    def _not_all_zero(self):
        if sum(self.model_dump().values()) <= 0:
            raise ValueError("at least one weight must be > 0")
        return self


class Scoring(ConfigModel):
    """How the run is scored (see SCORE_DEFINITIONS)."""

    weights: Weights = Weights()
    stop_wob: Force = Field(20e3, description="Drilling counts as stopped (kick response) at or below this "
                                              "active WOB set point [N], > 0")
    kick_response_limit: Time = Field(120.0, description="Response to the kick alarm that scores 0 [s]")
    refusal_limit: int = Field(10, ge=1, description="Envelope refusals that score 0 [-], >= 1")


class Training(ConfigModel):
    """The `training:` section (see the module docstring)."""

    target_depth: Length | None = Field(None, description="Hole depth that ends the run [m] (default: well.depth)")
    time_limit: Time = Field(description="Rig time that ends the run [s], > 0")
    par_time: Time = Field(description="An expert's time to the target depth [s], > 0")
    scoring: Scoring = Scoring()
    events: list[Event] = Field(default_factory=list)

    def target_m(self, scenario: Scenario) -> float:
        return scenario.well.depth if self.target_depth is None else self.target_depth

    def problems(self, scenario: Scenario) -> list[str]:
        """What does not fit the scenario, one 'training.path: why' per problem."""
        start, target = scenario.simulation.start_depth, self.target_m(scenario)
        out = []
        if not start < target <= scenario.well.depth:
            out.append(f"training.target_depth = {target:g} m: valid range {start:g} m (simulation.start_depth) "
                       f"< target <= {scenario.well.depth:g} m (well.depth)")
        if not self.scoring.stop_wob < scenario.rig.max_wob:
            out.append(f"training.scoring.stop_wob = {self.scoring.stop_wob:g} N: valid range 0 < stop_wob < "
                       f"{scenario.rig.max_wob:g} N (rig.max_wob)")
        layers = len(scenario.formation.layers)
        bore = min(s.id_m for s in scenario.drill_string.sections_si())
        for i, e in enumerate(self.events):
            where = f"training.events[{i}] ({e.type})"
            if e.at is not None and e.at > self.time_limit:
                out.append(f"{where}.at = {e.at:g} s: valid range 0 <= at <= time_limit {self.time_limit:g} s")
            if e.depth is not None and not start < e.depth <= target:
                out.append(f"{where}.depth = {e.depth:g} m: valid range {start:g} < depth <= {target:g} m "
                           "(start depth to target depth)")
            if isinstance(e, FormationEvent) and e.layer >= layers:
                out.append(f"{where}.layer = {e.layer}: valid range 0 <= layer < {layers} (formation.layers)")
            if isinstance(e, WashoutEvent) and e.diameter >= bore:
                out.append(f"{where}.diameter = {e.diameter:g} m: valid range 0 < diameter < {bore:g} m "
                           "(the string's smallest bore)")
            if isinstance(e, BitWearEvent) and not scenario.bit.wear_flat <= e.wear_flat <= scenario.bit.radius_m:
                out.append(f"{where}.wear_flat = {e.wear_flat:g} m: valid range {scenario.bit.wear_flat:g} m "
                           f"(bit.wear_flat) <= l <= {scenario.bit.radius_m:g} m (bit radius)")
        return out


def load_training(path: str | Path) -> tuple[Scenario, Training]:
    """The scenario and its training section from a YAML file; ConfigError naming the file and
    every field path that is wrong."""
    source = str(path)
    data = read_mapping(path)
    section = data.pop("training", None)
    if not isinstance(section, dict):
        raise ConfigError(source, ["training: a mapping is required (target_depth, time_limit, par_time, "
                                   "scoring, events); see drilltwin.twin.training"])
    problems, scenario, training = [], None, None
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as exc:
        problems += [describe_error(e) for e in exc.errors()]
    try:
        training = Training.model_validate(section)
    except ValidationError as exc:
        problems += [describe_error(e | {"loc": ("training", *e["loc"])}) for e in exc.errors()]
    if scenario is not None and training is not None:
        problems += training.problems(scenario)
    if problems:
        raise ConfigError(source, problems)
    return scenario, training


# --- the run ----------------------------------------------------------------------------------

@dataclass
class Mark:
    """An event or an alarm on the timeline: rig time from the start [s], hole depth [m], what."""

    t_s: float
    depth_m: float
    kind: str
    text: str


@dataclass
class Account:
    """The plant's account of a run (SI): rig time, drilled metres, bit work [J], ε·metres
    [Pa·m] of the rock drilled, stuck and off-bottom (bit bounce) time, the kick's times, the
    timeline, events and alarms, set points published per source."""

    start_depth_m: float
    target_depth_m: float
    t_s: float = 0.0
    drilled_m: float = 0.0
    bit_work_j: float = 0.0
    epsilon_m: float = 0.0
    stuck_s: float = 0.0
    off_bottom_s: float = 0.0
    time_to_depth_s: float | None = None
    kick_start_s: float | None = None
    kick_alarm_s: float | None = None
    kick_stop_s: float | None = None
    false_kick_alarms: int = 0
    timeline: dict[str, list[float]] = field(default_factory=lambda: {
        k: [] for k in ("t_s", "hole_depth_m", "wob_n", "wob_setpoint_n", "rotary_speed_rad_s",
                        "standpipe_pressure_pa", "pit_gain_m3")})
    events: list[Mark] = field(default_factory=list)
    alarms: list[Mark] = field(default_factory=list)
    set_points_by: dict[str, int] = field(default_factory=dict)


class Recorder:
    """Called after every step of the rig (VirtualRig.add_observer): applies the due events,
    keeps the Account, drains the twin hub's queue (alarms, set points: stamped at the rig time
    they reach us), and ends the run at the target depth or the time limit (`done`)."""

    def __init__(self, scenario: Scenario, training: Training, rig, queue, t0_s: float):
        self.scenario, self.training, self.queue, self.t0 = scenario, training, queue, t0_s
        self.account = Account(rig.hole_depth_m, training.target_m(scenario))
        arrays = scenario.formation.as_arrays()
        self._tops, self._eps = arrays.tops_m, arrays.epsilon_pa.copy()
        self._pending = list(enumerate(training.events))
        self._wear: tuple[float, float, float, float] | None = None   # (t0, l0, l1, over)
        self._kick_end: float | None = None
        self._truth = dict(rig.truth)
        self._last_t = 0.0
        self._next_sample = 0.0
        self.done, self.ended, self.error = False, "", None

    def __call__(self, rig, frame) -> None:
        if self.done:
            return
        try:
            t = rig.time_s - self.t0
            self._drain(t, rig)
            self._fire(t, rig)
            self._keep(t, rig)
        except Exception as exc:   # the rig's update loop would only log it: end the run with it
            self.error, self.done = exc, True
            raise

    def _drain(self, t: float, rig) -> None:
        a = self.account
        while not self.queue.empty():
            msg = self.queue.get_nowait()
            if msg.get("type") == "setpoints":
                a.set_points_by[msg["source"]] = a.set_points_by.get(msg["source"], 0) + 1
            elif msg.get("type") == "advisory" and msg["severity"] == "alarm":
                a.alarms.append(Mark(t, rig.hole_depth_m, msg["code"], msg["message"]))
                if msg["code"] in KICK_CODES:
                    if a.kick_start_s is None:
                        a.false_kick_alarms += 1
                    elif a.kick_alarm_s is None:
                        a.kick_alarm_s = t

    def _fire(self, t: float, rig) -> None:
        depth = rig.hole_depth_m
        due = [(i, e) for i, e in self._pending if (e.at is not None and t >= e.at - T_TOL_S)
               or (e.depth is not None and depth >= e.depth)]
        for i, e in due:
            self._pending.remove((i, e))
            self.account.events.append(Mark(t, depth, e.type, self._apply(e, t, rig)))
        if self._wear is not None:
            t0, l0, l1, over = self._wear
            share = 1.0 if over <= 0 else min(1.0, (t - t0) / over)
            rig.set_bit_rock(wear_flat_m=l0 + (l1 - l0) * share)
            if share >= 1.0:
                self._wear = None
        if self._kick_end is not None and t >= self._kick_end - T_TOL_S:
            rig.start_influx(0.0)
            self._kick_end = None
            self.account.events.append(Mark(t, depth, "kick", "influx stopped"))

    def _apply(self, e, t: float, rig) -> str:
        """Change the plant; a line saying how."""
        if isinstance(e, FormationEvent):
            rig.set_layer_rock(e.layer, e.epsilon, e.sigma)
            self._eps[e.layer] = e.epsilon
            return f"layer {e.layer}: ε {e.epsilon / MPA:.0f} MPa, σ {e.sigma / MPA:.0f} MPa"
        if isinstance(e, StickSlipEvent):
            said = []
            if e.mu is not None:
                rig.set_bit_rock(mu=e.mu)
                said.append(f"μ {e.mu:g}")
            if e.damping_factor is not None:
                rig.set_torsional_damping(rig.torsional_damping_nms * e.damping_factor)
                said.append(f"torsional damping × {e.damping_factor:g}")
            return ", ".join(said)
        if isinstance(e, KickEvent):
            rig.start_influx(e.rate)
            if self.account.kick_start_s is None:
                self.account.kick_start_s = t
            if e.duration is not None:
                self._kick_end = t + e.duration
            return f"influx {e.rate * 60e3:.0f} L/min"
        if isinstance(e, WashoutEvent):
            before = rig.hydraulics.total_pa
            rig.set_washout(math.pi / 4 * e.diameter ** 2)
            return (f"washout {e.diameter / 0.0254:.2g} in: standpipe {before / 1e5:.0f} -> "
                    f"{rig.hydraulics.total_pa / 1e5:.0f} bar, bit {rig.bit_hydraulic_power_w / 1e3:.0f} kW")
        if isinstance(e, BitWearEvent):
            self._wear = (t, rig.bit_rock[1], e.wear_flat, e.over)
            return f"wear flat {rig.bit_rock[1] * 1e3:.2g} -> {e.wear_flat * 1e3:.2g} mm over {e.over:g} s"
        raise TypeError(f"unknown event {e!r}")

    def _keep(self, t: float, rig) -> None:
        a, truth, before = self.account, rig.truth, self._truth
        elapsed = t - self._last_t
        drilled = truth["drilled_m"] - before["drilled_m"]
        i = max(int(np.searchsorted(self._tops, rig.hole_depth_m, side="right")) - 1, 0)
        a.t_s, a.drilled_m = t, a.drilled_m + drilled
        a.bit_work_j += truth["bit_work_j"] - before["bit_work_j"]
        a.epsilon_m += self._eps[i] * drilled
        a.stuck_s += truth["stuck_s"] - before["stuck_s"]
        a.off_bottom_s += max(0.0, elapsed - (truth["on_bottom_s"] - before["on_bottom_s"]))  # no round-off below 0
        self._truth, self._last_t = dict(truth), t
        if a.kick_start_s is not None and a.kick_stop_s is None and rig.active[0] <= self.training.scoring.stop_wob:
            a.kick_stop_s = t
        if t >= self._next_sample - T_TOL_S:
            self._next_sample += SAMPLE_EVERY_S
            v = rig.true_values()
            for key, value in (("t_s", t), ("hole_depth_m", rig.hole_depth_m), ("wob_n", v["wob"]),
                               ("wob_setpoint_n", rig.active[0]), ("rotary_speed_rad_s", rig.active[1]),
                               ("standpipe_pressure_pa", v["standpipe_pressure"]), ("pit_gain_m3", v["pit_gain"])):
                a.timeline[key].append(float(value))
        if rig.hole_depth_m >= a.target_depth_m:
            a.time_to_depth_s, self.done, self.ended = t, True, "target depth reached"
        elif t >= self.training.time_limit - T_TOL_S:
            self.done, self.ended = True, "time limit reached"


# --- the score --------------------------------------------------------------------------------

SCORE_DEFINITIONS = {
    "time_to_depth": "par_time / time to the target depth (rig time from the start of the run), at most 1; "
                     "short of the target, the time projected at the run's mean ROP",
    "mse": "drilling efficiency: mean ε of the rock drilled / mean MSE, at most 1. Mean MSE is the plant's "
           "work at the bit ∫(WOB·ROP + TOB·ω) dt over the volume drilled (Teale 1965, energy-weighted)",
    "dysfunction": "1 − time in dysfunction / run time; dysfunction: the bit stuck (stick-slip, plant truth) or "
                   "off bottom (bit bounce)",
    "kick_response": "1 − response / kick_response_limit, at least 0; response: from the twin's first kick alarm "
                     "(KICK or ADVISOR_KICK, as it reached the hub) to the first moment after the kick's start with "
                     "the rig's active WOB set point at or below stop_wob (0 if that came before the alarm); never: 0. "
                     "Only if a kick was scripted and the alarm came",
    "refusals": "1 − set points refused by the safety envelope (or the rig) / refusal_limit, at least 0",
    "total": "100 × Σ weight × part / Σ weight, over the parts that apply",
}


def _finite_or_none(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def score_run(account: Account, training: Training, scenario: Scenario, refusals: int) -> dict:
    """The figures, the parts and the total of a run (see SCORE_DEFINITIONS)."""
    a, s = account, training.scoring
    if not all(math.isfinite(x) for x in (a.bit_work_j, a.drilled_m, a.epsilon_m, a.stuck_s, a.off_bottom_s)):
        raise ValueError(f"the plant's account is not finite: {a.bit_work_j=}, {a.drilled_m=}, {a.epsilon_m=}, "
                         f"{a.stuck_s=}, {a.off_bottom_s=}")
    interval = a.target_depth_m - a.start_depth_m
    area = math.pi * scenario.bit.radius_m ** 2
    mse = a.bit_work_j / (area * a.drilled_m) if a.drilled_m > 0 else math.nan
    eps = a.epsilon_m / a.drilled_m if a.drilled_m > 0 else math.nan
    projected = a.time_to_depth_s if a.time_to_depth_s is not None else (
        a.t_s * interval / a.drilled_m if a.drilled_m > 0 else math.inf)
    dysfunction = a.stuck_s + a.off_bottom_s
    parts = {"time_to_depth": min(1.0, training.par_time / projected) if projected > 0 else 1.0,
             "mse": min(1.0, eps / mse) if math.isfinite(mse) and mse > 0 else 0.0,
             "dysfunction": max(0.0, 1.0 - dysfunction / a.t_s) if a.t_s > 0 else 0.0,
             "refusals": max(0.0, 1.0 - refusals / s.refusal_limit)}
    kick = None
    if a.kick_start_s is not None:
        response = None
        if a.kick_alarm_s is not None and a.kick_stop_s is not None:
            response = max(0.0, a.kick_stop_s - a.kick_alarm_s)
        kick = {"started_s": a.kick_start_s, "alarm_s": a.kick_alarm_s, "stopped_s": a.kick_stop_s,
                "detection_s": None if a.kick_alarm_s is None else a.kick_alarm_s - a.kick_start_s,
                "response_s": response, "false_alarms_before": a.false_kick_alarms}
        if a.kick_alarm_s is not None:
            parts["kick_response"] = 0.0 if response is None else max(0.0, 1.0 - response / s.kick_response_limit)
    weights = s.weights.model_dump()
    used = {k: w for k, w in weights.items() if k in parts}
    total = 100.0 * sum(w * parts[k] for k, w in used.items()) / sum(used.values()) if sum(used.values()) > 0 else 0.0
    return {
        "metrics": {
            "rig_time_s": a.t_s, "drilled_m": a.drilled_m,
            "time_to_depth_min": None if a.time_to_depth_s is None else a.time_to_depth_s / 60,
            "projected_time_to_depth_min": _finite_or_none(projected / 60),
            "mean_rop_m_h": a.drilled_m / a.t_s * 3600 if a.t_s > 0 else None,
            "mean_mse_mpa": _finite_or_none(mse / MPA), "mean_epsilon_mpa": _finite_or_none(eps / MPA),
            "dysfunction_s": dysfunction, "dysfunction_percent": 100 * dysfunction / a.t_s if a.t_s > 0 else None,
            "stick_slip_s": a.stuck_s, "bit_bounce_s": a.off_bottom_s, "kick": kick, "envelope_refusals": refusals},
        "score": {"total": total, "parts": parts, "weights": weights, "weights_used": used,
                  "limits": {"par_time_s": training.par_time, "stop_wob_n": s.stop_wob,
                             "kick_response_limit_s": s.kick_response_limit, "refusal_limit": s.refusal_limit},
                  "definitions": SCORE_DEFINITIONS},
    }


# --- the report -------------------------------------------------------------------------------

def training_report(recorder: Recorder, summary: dict, scenario: Scenario, training: Training) -> dict:
    """score.json's content: the run, who drove it, the figures and score, events, alarms and
    timeline; summary: the live demo's (drilltwin.live.DemoTwin.summary)."""
    a, policy = recorder.account, summary["policy"]
    return {"scenario": scenario.name, "ended": recorder.ended, "speedup": summary["speedup"],
            "start_depth_m": a.start_depth_m, "target_depth_m": a.target_depth_m,
            "driven_by": {"mode": "by hand" if policy is None else "controller", "policy": policy,
                          "policy_note": summary["policy_note"], "set_points_by": a.set_points_by},
            **score_run(a, training, scenario, summary["refused"]),
            "events": [asdict(m) for m in a.events], "alarms": [asdict(m) for m in a.alarms],
            "twin": {k: summary[k] for k in ("frames", "accepted", "refused", "advisories")},
            "timeline": a.timeline}


def write_score(result: dict, out: Path) -> tuple[Path, Path]:
    """out/score.json and out/score.png."""
    out.mkdir(parents=True, exist_ok=True)
    score_json, plot_png = out / "score.json", out / "score.png"
    score_json.write_text(_json(result), encoding="utf-8")
    plot_score(result, plot_png)
    return score_json, plot_png


def _json(result: dict) -> str:
    import json

    from ..plan.report import json_safe

    return json.dumps(json_safe(result), indent=1)


def plot_score(result: dict, path: Path) -> Path:
    """The run's timeline: hole depth, WOB (surface and set point), rotary speed, standpipe
    pressure and pit gain over rig time, events (dashed) and alarms (red)."""
    from .._mpl import plt, save

    tl = {k: np.asarray(v) for k, v in result["timeline"].items()}
    t = tl["t_s"] / 60
    fig, axes = plt.subplots(4, 1, figsize=(10, 9), sharex=True)
    axes[0].plot(t, tl["hole_depth_m"], color="k")
    axes[0].set_ylabel("hole depth [m]")
    axes[0].invert_yaxis()
    axes[1].plot(t, tl["wob_n"] / 1e3, label="surface WOB", lw=0.8)
    axes[1].plot(t, tl["wob_setpoint_n"] / 1e3, label="set point", color="C1")
    axes[1].set_ylabel("WOB [kN]")
    axes[1].legend(loc="lower right", fontsize=8)
    axes[2].plot(t, tl["rotary_speed_rad_s"] * RPM, color="C2")
    axes[2].set_ylabel("rotary speed [rpm]")
    axes[3].plot(t, tl["standpipe_pressure_pa"] / 1e5, color="C4", label="standpipe [bar]")
    twin = axes[3].twinx()
    twin.plot(t, tl["pit_gain_m3"], color="C5", label="pit gain [m³]")
    twin.set_ylabel("pit gain [m³]")
    axes[3].set_ylabel("standpipe pressure [bar]")
    axes[3].set_xlabel("rig time from the start [min]")
    for mark in result["events"]:
        for ax in axes:
            ax.axvline(mark["t_s"] / 60, color="0.4", ls="--", lw=0.8)
        axes[0].annotate(mark["kind"], (mark["t_s"] / 60, 1.0), xycoords=("data", "axes fraction"),
                         rotation=90, va="top", ha="right", fontsize=7)
    for mark in result["alarms"]:
        for ax in axes:
            ax.axvline(mark["t_s"] / 60, color="r", lw=0.8)
        axes[1].annotate(mark["kind"], (mark["t_s"] / 60, 0.02), xycoords=("data", "axes fraction"),
                         rotation=90, va="bottom", ha="right", fontsize=7, color="r")
    by = result["driven_by"]
    who = by["policy"] or "by hand"
    fig.suptitle(f"{result['scenario']}: {who}, score {result['score']['total']:.0f}/100 ({result['ended']})",
                 fontsize=10)
    return save(fig, path)
