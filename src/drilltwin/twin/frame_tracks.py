"""What the twin derives from each frame before it stores it: the derived drilling tracks
(twin.derived), the stick-slip indicator, the rock-strength estimate (estimate.ekf) and the
well-operations tracks (twin.well_ops), with the advisories they raise. SI in, SI out;
nothing here does I/O: the runtime stores the tracks and publishes the notices.
"""

from __future__ import annotations

import logging
import math
from collections import Counter
from dataclasses import dataclass, field

from ..app import Case
from ..config import Scenario
from ..estimate.ekf import Estimate, RockBitEKF
from ..io.channels import EKF, Frame, produced_by
from ..io.store import Store
from .derived import PRODUCER, DerivedSettings, DerivedTracks, StickSlipMonitor
from .string_friction import StringFriction
from .well_ops import PRODUCER as WELL_OPS_PRODUCER
from .well_ops import Notice, WellOps

log = logging.getLogger(__name__)

STICK_SLIP_REPEAT_S = 300.0
"""A stick-slip advisory is not raised again within this time of the last one [s of the feed's
clock]: the monitor re-flags at every oscillation that crosses its threshold, and a driller
wants one advisory for an episode, not one a minute."""

STICK_SLIP_CERTAINTY = 0.7
"""Certainty factor given to a stick-slip advisory [-]: a judgement, not a measured rate (the
indicator reads sampled surface torque; see twin.derived.StickSlipMonitor)."""

@dataclass
class FrameResult:
    """The tracks derived from one frame [SI], the notices to publish, and the stick-slip time
    it adds [s]."""

    tracks: dict[str, float] = field(default_factory=dict)
    notices: list[Notice] = field(default_factory=list)
    stuck_s: float = 0.0


class FrameTracks:
    """The per-frame derivations of one well. case, scenario: the well (None: only what needs
    no bit or string); estimator, stick_slip, well_ops: "default" (from the case), None (none)
    or one given; derived: settings of the derived tracks (default: the case's bit diameter);
    epsilon_level: probability of the ε interval [-]."""

    def __init__(self, case: Case | None, scenario: Scenario | None, *, estimator: RockBitEKF | None | str,
                 stick_slip: StickSlipMonitor | None | str, derived: DerivedSettings | None,
                 well_ops: WellOps | None | str, epsilon_level: float):
        if estimator == "default":
            estimator = None if case is None else RockBitEKF(case.bit, case.string, options=case.options)
        if stick_slip == "default":
            stick_slip = None if case is None else StickSlipMonitor(case.string.k_torsion_nm_rad,
                                                                      case.string.inertia_kg_m2)
        if derived is None:
            derived = DerivedSettings() if case is None else DerivedSettings(bit_diameter_m=2 * case.bit.radius_m)
        self.estimator, self.stick_slip, self.epsilon_level = estimator, stick_slip, epsilon_level
        self.derived = DerivedTracks(derived)
        self.well_ops = WellOps(scenario) if well_ops == "default" else well_ops
        self.string_friction = (None if scenario is None
                                else StringFriction.of(scenario, scenario.drill_string.sections_si()))
        self.estimate: Estimate | None = None
        self.skipped: Counter = Counter()
        self._stick_slip_said_s = -math.inf

    def define_channels(self, store: Store) -> None:
        """Every track this may derive in the store (units and ranges: the track registry)."""
        for producer in (PRODUCER, EKF, *((WELL_OPS_PRODUCER,) if self.well_ops is not None else ())):
            for name in produced_by(producer):
                store.define_channel(name)

    def __call__(self, frame: Frame, last_time_s: float | None) -> FrameResult:
        """The derivations of one frame; last_time_s: the previous frame's time [s] (None: first)."""
        out = FrameResult(self.derived(frame))
        swing = self._stick_slip(frame, last_time_s, out)
        if swing is not None:
            out.tracks["bit_speed_swing"] = swing
        out.tracks |= self._estimate_tracks(frame, out)
        self._well_ops(frame, out)
        return out

    def all_skipped(self) -> Counter:
        """Per 'track: reason', the frames where a track could not be derived."""
        ops = self.well_ops
        out = self.skipped | self.derived.skipped
        if ops is None:
            return out
        kick = Counter() if ops.kick is None else Counter({f"kick detector restarted: {k}": n
                                                           for k, n in ops.kick.restarts.items()})
        pore = Counter({f"pore pressure: {k}": n for k, n in ops.pore.refusals.items()})
        return out | ops.skipped | ops.advisor.skipped | kick | pore

    def _stick_slip(self, frame: Frame, last_time_s: float | None, out: FrameResult) -> float | None:
        v, monitor = frame.values, self.stick_slip
        if monitor is None or "surface_torque" not in v or "rotary_speed" not in v:
            return None
        was_stuck = monitor.stuck
        swing = monitor.add(frame.time_s, v["surface_torque"], v["rotary_speed"])
        if monitor.stuck and was_stuck and last_time_s is not None:
            out.stuck_s = frame.time_s - last_time_s
        if monitor.stuck and not was_stuck and frame.time_s - self._stick_slip_said_s >= STICK_SLIP_REPEAT_S:
            self._stick_slip_said_s = frame.time_s
            out.notices.append(Notice(
                "warning", "STICK_SLIP",
                f"stick-slip: the bit-speed swing estimated from surface torque, {swing:.3g} rad/s, is "
                f"{swing / v['rotary_speed']:.2f} of the rotary speed {v['rotary_speed']:.3g} rad/s "
                f"(flagged from {monitor.threshold:g})", STICK_SLIP_CERTAINTY,
                ((f"torque range over the last {monitor.window_s:.3g} s; first torsional period "
                  f"{monitor.period_s:.3g} s"), "sparse torque samples underestimate the swing")))
        return swing

    def _well_ops(self, frame: Frame, out: FrameResult) -> None:
        if self.well_ops is None:
            return
        try:
            update = self.well_ops.update(frame, out.tracks)
        except ValueError as exc:
            self.skipped["well operations refused the frame"] += 1
            log.warning("well operations: %s", exc)
            return
        out.tracks |= update.tracks
        out.notices += update.notices

    def at_the_bit(self, frame: Frame) -> Frame:
        """The frame with the string's friction torque (soft-string, along the scenario's survey)
        taken off the surface torque, as the estimator's model has no string friction."""
        v = frame.values
        depth = v.get("bit_depth", v.get("hole_depth"))
        if self.string_friction is None or depth is None:
            return frame
        friction, _ = self.string_friction.loads(depth, v["wob"])
        return Frame(frame.time_s, v | {"surface_torque": v["surface_torque"] - friction}, frame.source)

    def _estimate_tracks(self, frame: Frame, out: FrameResult) -> dict[str, float]:
        """The estimator's ε and interval [Pa] when this frame closes a window; {} otherwise."""
        if self.estimator is None:
            return {}
        missing = [k for k in ("wob", "surface_torque", "rotary_speed", "rop") if k not in frame.values]
        if missing:
            self.skipped[f"estimator: no {', '.join(missing)}"] += 1
            return {}
        try:
            est = self.estimator.add_frame(self.at_the_bit(frame))
        except ValueError as exc:
            self.skipped["estimator refused the sample"] += 1
            log.warning("estimator: %s", exc)
            return {}
        if est is None:
            return {}
        self.estimate = est
        low, high = est.interval("epsilon_pa", self.epsilon_level)
        if est.jump:
            alpha = self.estimator.settings.jump_alpha
            out.notices.append(Notice(
                "info", "FORMATION_CHANGE", f"formation change: ε now {est.epsilon_pa / 1e6:.0f} MPa "
                f"({low / 1e6:.0f}-{high / 1e6:.0f} MPa)", 1.0 - alpha,
                (f"normalised innovation {est.nis:.3g} above the χ²(2) quantile of {1 - alpha:g}",)))
        return {"epsilon": est.epsilon_pa, "epsilon_low": low, "epsilon_high": high}
