"""The virtual rig: the RGD drilling simulator dressed as a rig that reports surface channels.

    rig = VirtualRig(load_scenario("examples/thesis_8.5in.yaml"))
    rig.set_point(wob_n=180e3)          # ramps at the rig's rate limit
    frame = rig.advance(1.0)            # a drilltwin.io.channels.Frame, SI canonical channels

What is reported, and from what (SI):
- bit depth: start depth + bit displacement U; hole depth: the deepest bit depth so far;
- ROP: the bit advance over the last `advance` interval divided by its length;
- surface WOB (the hook-load reading) W0 + K_a (Z − U), the slack-off the hook gives; hook
  load: the axial force at surface of the rotating string (the travelling block's weight not
  included): the string's weight in mud (buoyancy factor 1 − ρ_mud/ρ_steel) along the well's
  vertical minus that WOB;
- block position: it moves down a stand of `stand_length_m` from `block_top_m` and comes back
  up at each connection (connections take no time: the rig is not modelled off bottom);
- surface rotary speed: the top drive's speed; surface torque: the string twist K_t (θs − Φ)
  plus, along the scenario's survey, the string's friction torque against the hole
  (Johancsik soft-string model, drilltwin.physics.torque_drag, rotating: no axial drag) at the
  bit depth and WOB of the moment: a torque the top drive delivers and the bit never sees (the
  RGD model's bit and string dynamics are left as they are); without a survey the well is
  vertical and has none;
- standpipe pressure: Bingham-plastic losses of the scenario's mud through the string and up
  the annulus plus the bit nozzles (drilltwin.physics.hydraulics, Bourgoyne et al. 1986 ch. 4);
- flow in: the pump rate; flow out: flow in less the new hole volume not taken by steel,
  (A_hole − A_steel,top) ROP, plus a formation influx once `start_influx` is called (a kick:
  the flow out and the pits gain what the formation gives); pit volume and pit gain: the mud
  that fills the new hole, and the influx;
- mud density in and out: the scenario's mud.

The string and its hydraulics are the scenario's (connections add no pipe to the model).
Sensor noise is Gaussian, seeded; a dropped value is absent from the Frame, never zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

import numpy as np

from ..app import build_case
from ..config import Scenario
from ..io.channels import CHANNELS, Frame
from ..physics.buckling import STANDARD_GRAVITY_M_S2
from ..physics.hydraulics import BinghamMud, circulating_pressure
from ..sim.rgd import Layers, RGDSimulator
from ..sim.rgd_kernel import P_CT as _P_CT
from ..sim.rgd_kernel import P_L as _P_L
from ..sim.rgd_kernel import P_MU as _P_MU
from .string_friction import StringFriction

# State layout of the RGD simulator (drilltwin.sim.rgd_kernel): U, V, Φ, ω, Z, θs.
_U, _PHI, _Z, _THETA = 0, 2, 4, 5

REPORTED = ("hole_depth", "bit_depth", "block_position", "rop", "wob", "hook_load", "rotary_speed",
            "surface_torque", "standpipe_pressure", "flow_in", "flow_out", "pit_volume", "pit_gain",
            "mud_density_in", "mud_density_out")
"""The canonical channels the virtual rig reports, in the order noise is drawn."""

DEFAULT_NOISE = MappingProxyType({
    "hole_depth": 0.0, "bit_depth": 0.0, "block_position": 0.005, "rop": 1e-4, "wob": 2e3,
    "hook_load": 2e3, "rotary_speed": 0.05, "surface_torque": 150.0, "standpipe_pressure": 1e5,
    "flow_in": 1e-4, "flow_out": 5e-4,  # flow in: pump-stroke counter, as sim.kick_scenarios
    "pit_volume": 0.02, "pit_gain": 0.02,
    "mud_density_in": 2.0, "mud_density_out": 2.0,
})
"""One standard deviation of each sensor's noise [SI unit of the channel]."""


def _require(name: str, value: float, ok: bool, valid: str) -> None:
    if not (math.isfinite(value) and ok):
        raise ValueError(f"{name} = {value!r}: valid range {valid}")


@dataclass(frozen=True)
class RigSettings:
    """What the scenario does not say about the rig [SI] (its limits and ramps are the
    scenario's rig limits).

    flow_rate_m3_s: pump rate [m³/s]; nozzle_area_m2: total flow area of the
    bit nozzles [m²]; stand_length_m, block_top_m: stand drilled between connections and block
    height at the start of a stand [m]; pit_volume_m3: active pit volume at the start [m³];
    noise: one standard deviation per channel [SI] (channels not named keep DEFAULT_NOISE);
    dropout_probability: chance that a channel
    is missing from a frame [-]; seed: of the noise and dropouts; epoch_s: UNIX time of the
    simulation's t = 0 [s] (frames are stamped epoch_s + simulated time).
    """

    flow_rate_m3_s: float = 0.0315
    nozzle_area_m2: float = 5.0e-4
    stand_length_m: float = 28.0
    block_top_m: float = 30.0
    pit_volume_m3: float = 60.0
    noise: Mapping[str, float] = field(default_factory=lambda: DEFAULT_NOISE)
    dropout_probability: float = 0.0
    seed: int = 0
    epoch_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("flow_rate_m3_s", "nozzle_area_m2", "stand_length_m", "pit_volume_m3"):
            value = getattr(self, name)
            _require(name, value, value > 0, "> 0")
        high = CHANNELS["block_position"].high
        _require("block_top_m", self.block_top_m, self.stand_length_m <= self.block_top_m <= high,
                 f"stand_length_m <= block_top_m <= {high:g} m")
        _require("dropout_probability", self.dropout_probability, 0.0 <= self.dropout_probability < 1.0,
                 "0 <= p < 1")
        _require("epoch_s", self.epoch_s, True, "a finite number")
        unknown = sorted(set(self.noise) - set(REPORTED))
        if unknown:
            raise ValueError(f"noise: unknown channels {unknown}; the rig reports {', '.join(REPORTED)}")
        for name, std in self.noise.items():
            _require(f"noise[{name!r}]", std, std >= 0, ">= 0")


class VirtualRig:
    """A rig drilling the scenario's well with the RGD simulator, advanced in chunks.

    Set points go through the rig's own limits: the scenario's rig limits (hard), the operator's
    high limits (`set_limit_high`, at most the hard ones) and the rig limits' ramps.
    Remote (auto-driller) set points are taken only while the auto-driller is engaged.
    """

    def __init__(self, scenario: Scenario, settings: RigSettings = RigSettings()):
        mud = scenario.well.mud
        if mud.plastic_viscosity is None:
            raise ValueError("well.mud: the virtual rig's hydraulics need the Bingham rheology "
                             "(plastic_viscosity and yield_point)")
        self.scenario, self.settings = scenario, settings
        self.hard_limits = scenario.rig
        case = build_case(scenario)
        sim = scenario.simulation
        self._sim = RGDSimulator(case.bit, case.string, sim.wob, sim.rotary_speed, dt_s=sim.time_step,
                                 options=case.options, layers=case.layers, start_depth_m=sim.start_depth)
        self._k_axial, self._k_torsion = case.string.k_axial_n_m, case.string.k_torsion_nm_rad
        sections = scenario.drill_string.sections_si()
        self.string_weight_in_mud_n = sum(
            s.mass_kg * STANDARD_GRAVITY_M_S2 * (1.0 - mud.density / s.density_kg_m3) for s in sections)
        self._friction = StringFriction.of(scenario, sections)
        hole = scenario.well.hole_size
        top = sections[-1]
        self._fill_area_m2 = math.pi / 4 * hole ** 2 - top.area_m2  # new hole not taken by steel
        self.set_washout(0.0)   # the intact string: self.hydraulics
        self._rng = np.random.default_rng(settings.seed)
        self._noise = np.array([settings.noise.get(name, DEFAULT_NOISE[name]) for name in REPORTED])
        self.limit_high = {"wob": scenario.rig.max_wob, "rotary_speed": scenario.rig.max_rotary_speed,
                           "torque": scenario.rig.max_torque}
        self._target = [sim.wob, sim.rotary_speed]
        self._active = [sim.wob, sim.rotary_speed]
        self._start_depth = sim.start_depth
        self.hole_depth_m = sim.start_depth
        self.pit_volume_m3 = settings.pit_volume_m3
        self._rop = 0.0
        self.influx_m3_s = 0.0
        self.auto_driller_enabled = False
        self.disengage_reason = "not engaged yet"
        self.truth = {"on_bottom_s": 0.0, "stuck_s": 0.0, "drilled_m": 0.0, "bit_work_j": 0.0}
        """The plant's own account (never sent to the twin) [s, m, J]: time with the bit on bottom,
        time stuck (bit at rest, on bottom), hole drilled and the work done at the bit
        (∫ WOB·ROP + TOB·ω dt), for scoring a run."""
        self._observers: list = []

    # --- set points -------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        """Simulated time since the start [s]."""
        return self._sim.t_s

    @property
    def target(self) -> tuple[float, float]:
        """The set point the rig is moving to: (WOB [N], surface rotary speed [rad/s])."""
        return self._target[0], self._target[1]

    @property
    def active(self) -> tuple[float, float]:
        """The set point the rig applies now (ramping to the target): (WOB [N], speed [rad/s])."""
        return self._active[0], self._active[1]

    @property
    def ramp_rates(self) -> tuple[float, float]:
        """How fast the active set point follows the target: (WOB [N/s], speed [rad/s²])."""
        return self.hard_limits.wob_ramp, self.hard_limits.rotary_ramp

    def set_point(self, wob_n: float | None = None, rotary_speed_rad_s: float | None = None, *,
                  remote: bool = False) -> None:
        """New target WOB [N] and/or surface rotary speed [rad/s]; the rig ramps to it.

        Raises ValueError outside (0, high limit], PermissionError for a remote set point
        while the auto-driller is disengaged. Nothing changes when either value is refused."""
        if remote and not self.auto_driller_enabled:
            raise PermissionError(f"remote set point refused: the auto-driller is disengaged "
                                  f"({self.disengage_reason})")
        new = list(self._target)
        for i, (name, key, value) in enumerate((("wob_n", "wob", wob_n),
                                                ("rotary_speed_rad_s", "rotary_speed", rotary_speed_rad_s))):
            if value is not None:
                high = self.limit_high[key]
                _require(name, value, 0.0 < value <= high, f"0 < {name} <= {high:.6g} (the rig's {key} limit)")
                new[i] = float(value)
        self._target = new

    def set_limit_high(self, key: str, value: float) -> None:
        """Operator high limit for 'wob' [N], 'rotary_speed' [rad/s] or 'torque' [N·m]: above 0,
        at most the scenario's hard limit, and not below the current target."""
        hard = {"wob": self.hard_limits.max_wob, "rotary_speed": self.hard_limits.max_rotary_speed,
                "torque": self.hard_limits.max_torque}
        if key not in hard:
            raise KeyError(f"unknown limit {key!r}; valid: {', '.join(hard)}")
        _require(f"{key} limit", value, 0.0 < value <= hard[key], f"0 < limit <= {hard[key]:.6g} (rig hard limit)")
        index = {"wob": 0, "rotary_speed": 1}.get(key)
        if index is not None and value < self._target[index]:
            raise ValueError(f"{key} limit = {value:.6g} is below the current target {self._target[index]:.6g}; "
                             "lower the set point first")
        self.limit_high[key] = float(value)

    def engage_auto_driller(self) -> None:
        """Let remote set points through (the driller hands over)."""
        self.auto_driller_enabled = True
        self.disengage_reason = ""

    def disengage_auto_driller(self, reason: str) -> None:
        """Refuse remote set points from now on; the rig holds its current target."""
        self.auto_driller_enabled = False
        self.disengage_reason = reason

    def driller_override(self) -> None:
        """The driller takes over at once: the auto-driller is disengaged, the target is held."""
        self.disengage_auto_driller("driller override")

    # --- time -------------------------------------------------------------------------------
    def advance(self, dt_s: float) -> Frame:
        """Drill on for dt_s [s] of simulated time (rounded to whole simulator steps) and return
        what the rig's sensors report at the end."""
        _require("dt_s", dt_s, dt_s >= self._sim.dt_s, f">= the simulator step {self._sim.dt_s:g} s")
        t0 = self._sim.t_s
        depth0 = self._bit_depth()
        ramps = [_ramp(a, b, r, t0) for a, b, r in zip(self._active, self._target, self.ramp_rates, strict=True)]
        run = self._sim.run(dt_s, wob_n=ramps[0], omega_rad_s=ramps[1])
        elapsed = self._sim.t_s - t0
        on_bottom = elapsed * (1.0 - run.off_bottom_fraction)
        self.truth["on_bottom_s"] += on_bottom
        self.truth["stuck_s"] += elapsed * run.stuck_fraction
        bit_power = run.wob_n * run.rop_m_s + run.tob_nm * run.bit_speed_rad_s
        self.truth["bit_work_j"] += float(np.sum(bit_power)) * self._sim.dt_s
        self._active = [float(ramp(np.array([self._sim.t_s]))[0]) for ramp in ramps]
        drilled = self._bit_depth() - depth0
        self.truth["drilled_m"] += drilled
        self._rop = drilled / elapsed
        self.hole_depth_m = max(self.hole_depth_m, self._bit_depth())
        self.pit_volume_m3 += self.influx_m3_s * elapsed - self._fill_area_m2 * drilled
        frame = self._frame()
        for observer in self._observers:
            observer(self, frame)
        return frame

    def start_influx(self, rate_m3_s: float) -> None:
        """A kick from now on: the formation gives rate_m3_s [m³/s] into the well (0 stops it)."""
        _require("rate_m3_s", rate_m3_s, rate_m3_s >= 0, ">= 0")
        self.influx_m3_s = rate_m3_s

    # --- plant changes (training events) ---------------------------------------------------
    def add_observer(self, observer) -> None:
        """Call observer(rig, frame) after every `advance` (the frame it returns)."""
        self._observers.append(observer)

    def remove_observer(self, observer) -> None:
        self._observers.remove(observer)

    @property
    def bit_rock(self) -> tuple[float, float]:
        """The plant's bit-rock friction coefficient μ [-] and wear-flat length l [m] now."""
        p = self._sim.params
        return float(p[_P_MU]), float(p[_P_L])

    def set_bit_rock(self, mu: float | None = None, wear_flat_m: float | None = None) -> None:
        """Change the plant's bit-rock friction μ [-] (0..2) and/or wear flat l [m] (0..bit radius)
        from now on (a worn or balled bit); the twin is not told."""
        if mu is not None:
            _require("mu", mu, 0.0 <= mu <= 2.0, "0 <= mu <= 2")
            self._sim.params[_P_MU] = mu
        if wear_flat_m is not None:
            radius = self._sim.bit.radius_m
            _require("wear_flat_m", wear_flat_m, 0.0 <= wear_flat_m <= radius, f"0 <= l <= {radius:.6g} m (bit radius)")
            self._sim.params[_P_L] = wear_flat_m

    @property
    def torsional_damping_nms(self) -> float:
        """The plant's torsional damping of the string C_t [N·m·s/rad] now."""
        return float(self._sim.params[_P_CT])

    def set_torsional_damping(self, c_nms: float) -> None:
        """Change the string's torsional damping C_t [N·m·s/rad] (>= 0) from now on."""
        _require("c_nms", c_nms, c_nms >= 0.0, ">= 0")
        self._sim.params[_P_CT] = c_nms

    def set_layer_rock(self, index: int, epsilon_pa: float, sigma_pa: float) -> None:
        """The rock of formation layer `index` (of the scenario's layers) becomes (ε, σ) [Pa]."""
        layers = self._sim.layers
        n = layers.tops_m.size
        if not (isinstance(index, int) and 0 <= index < n):
            raise ValueError(f"index = {index!r}: valid range 0 <= index < {n} (the scenario's layers)")
        _require("epsilon_pa", epsilon_pa, epsilon_pa > 0, "> 0")
        _require("sigma_pa", sigma_pa, sigma_pa > 0, "> 0")
        eps, sig = layers.epsilon_pa.copy(), layers.sigma_pa.copy()
        eps[index], sig[index] = epsilon_pa, sigma_pa
        self._sim.layers = Layers(layers.tops_m, eps, sig)

    def set_washout(self, area_m2: float) -> None:
        """A hole of flow area area_m2 [m²] in the string (0: none): it passes mud in parallel with
        the bit nozzles (same discharge coefficient, so the areas add), the standpipe pressure
        and the bit's share of the flow drop. The bore and annulus losses below the hole are
        taken at the full flow (small beside the nozzles')."""
        _require("area_m2", area_m2, area_m2 >= 0, ">= 0")
        mud, s = self.scenario.well.mud, self.settings
        self.washout_area_m2 = float(area_m2)
        self.hydraulics = circulating_pressure(
            BinghamMud(mud.density, mud.plastic_viscosity, mud.yield_point), s.flow_rate_m3_s,
            self.scenario.well.hole_size, self.scenario.drill_string.sections_si(), s.nozzle_area_m2 + area_m2)

    @property
    def bit_hydraulic_power_w(self) -> float:
        """Hydraulic power spent at the bit nozzles [W]: their pressure drop times the flow
        through them (the flow less what a washout passes)."""
        nozzles = self.settings.nozzle_area_m2
        share = nozzles / (nozzles + self.washout_area_m2)
        return self.hydraulics.bit_pa * self.settings.flow_rate_m3_s * share

    def _bit_depth(self) -> float:
        return self._start_depth + float(self._sim.y[_U])

    def true_values(self) -> dict[str, float]:
        """The channels without noise or dropouts [SI], at the current time."""
        y = self._sim.y
        surface_wob = self._active[0] + self._k_axial * float(y[_Z] - y[_U])
        bit_depth = self._bit_depth()
        if self._friction is None:
            friction_nm, hook_load = 0.0, self.string_weight_in_mud_n - surface_wob
        else:
            friction_nm, hook_load = self._friction.loads(bit_depth, surface_wob)
        flow = self.settings.flow_rate_m3_s
        density = self.scenario.well.mud.density
        return {
            "hole_depth": self.hole_depth_m,
            "bit_depth": bit_depth,
            "block_position": self.settings.block_top_m
            - (bit_depth - self._start_depth) % self.settings.stand_length_m,
            "rop": self._rop,
            "wob": surface_wob,
            "hook_load": hook_load,
            "rotary_speed": self._active[1],
            "surface_torque": self._k_torsion * float(y[_THETA] - y[_PHI]) + friction_nm,
            "standpipe_pressure": self.hydraulics.total_pa,
            "flow_in": flow,
            "flow_out": flow - self._fill_area_m2 * self._rop + self.influx_m3_s,
            "pit_volume": self.pit_volume_m3,
            "pit_gain": self.pit_volume_m3 - self.settings.pit_volume_m3,
            "mud_density_in": density,
            "mud_density_out": density,
        }

    @property
    def alarms(self) -> tuple[str, ...]:
        """Limits the rig exceeds now (noise-free values)."""
        values = self.true_values()
        out = []
        if values["surface_torque"] > self.limit_high["torque"]:
            out.append(f"surface torque {values['surface_torque']:.6g} N·m above its limit "
                       f"{self.limit_high['torque']:.6g} N·m")
        if values["hook_load"] > self.hard_limits.max_hook_load:
            out.append(f"hook load {values['hook_load']:.6g} N above the rig's {self.hard_limits.max_hook_load:.6g} N")
        return tuple(out)

    def _frame(self) -> Frame:
        truth = self.true_values()
        noise = self._rng.normal(size=len(REPORTED)) * self._noise
        kept = self._rng.random(len(REPORTED)) >= self.settings.dropout_probability
        values = {name: truth[name] + float(e) for name, e, keep in zip(REPORTED, noise, kept, strict=True) if keep}
        return Frame(self.settings.epoch_s + self._sim.t_s, values, source="virtual-rig")


def _ramp(start: float, target: float, rate: float, t0: float):
    """start → target at rate [unit/s] from time t0 [s], then held: a schedule of time arrays."""
    step = target - start

    def schedule(t: np.ndarray) -> np.ndarray:
        return start + math.copysign(1.0, step) * np.clip(rate * (t - t0), 0.0, abs(step))

    return schedule
