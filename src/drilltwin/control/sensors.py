"""Noisy rig sensors on the RGD plant: what a controller may see of the simulated rig.

Channels (SI), read from the plant's state (U, V, Φ, ω, Z, θs) by
`control.observer.surface_measurement`:
- surface WOB, the hook-load reading W0 − K_a (U − Z) [N], and the hook load, the string's
  weight in mud minus it [N];
- surface torque K_t (θs − Φ) [N·m]; surface rotary speed, the top drive's Ω0 [rad/s];
- block depth, start depth + Z [m], and ROP, the block's travel over the last sample
  interval divided by its length [m/s] (rigs measure ROP at the drawworks).
The bit's speed, depth of cut and forces are never reported: they are downhole.

Each sample adds independent seeded Gaussian noise (`SensorNoise` of the rock/bit estimator,
plus a block-depth noise). With sample_interval_s set (1.0 for a 1 Hz rig) a new sample is
taken only when it is due; between samples the last one is returned with fresh=False.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..config import Scenario
from ..estimate.ekf import Estimate, SensorNoise
from ..io.channels import Frame
from ..physics._checks import require_nonnegative, require_positive
from ..physics.buckling import STANDARD_GRAVITY_M_S2
from ..sim.rgd import RGDSimulator
from .observer import SurfaceMeasurement, surface_measurement


def string_weight_in_mud_n(scenario: Scenario) -> float:
    """Buoyed weight of the scenario's string [N]: Σ m g (1 − ρ_mud/ρ_steel) (Archimedes)."""
    mud = scenario.well.mud.density
    return sum(s.mass_kg * STANDARD_GRAVITY_M_S2 * (1.0 - mud / s.density_kg_m3)
               for s in scenario.drill_string.sections_si())


@dataclass(frozen=True)
class SensorSpec:
    """noise: standard deviations of surface WOB [N], torque [N·m], rotary speed [rad/s] and
    ROP [m/s]; block_depth_std_m [m]; sample_interval_s: time between samples [s] (None:
    a fresh sample at every read); seed of the noise."""

    noise: SensorNoise = SensorNoise()
    block_depth_std_m: float = 1e-3
    sample_interval_s: float | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        require_nonnegative("SensorSpec.block_depth_std_m", self.block_depth_std_m)
        if self.sample_interval_s is not None:
            require_positive("SensorSpec.sample_interval_s", self.sample_interval_s)

    def stds(self) -> np.ndarray:
        """(WOB [N], torque [N·m], rotary speed [rad/s], ROP [m/s], block depth [m])."""
        n = self.noise
        return np.array([n.wob_n, n.torque_nm, n.omega_rad_s, n.rop_m_s, self.block_depth_std_m])


@dataclass(frozen=True)
class Reading:
    """One sample of the rig sensors taken at t_s [s] (SI); fresh: taken at this read;
    estimate: the loop's rock estimate at that time (the live twin's; None offline, where the
    policies estimate for themselves)."""

    t_s: float
    wob_n: float
    hook_load_n: float
    torque_nm: float
    rotary_speed_rad_s: float
    rop_m_s: float
    block_depth_m: float
    fresh: bool = True
    estimate: Estimate | None = None

    def frame(self) -> Frame:
        """The canonical channels of this sample (for the safety envelope)."""
        return Frame(self.t_s, {"wob": self.wob_n, "hook_load": self.hook_load_n, "surface_torque": self.torque_nm,
                                "rop": self.rop_m_s, "rotary_speed": self.rotary_speed_rad_s},
                     source="rig-sensors")

    def surface_measurement(self) -> SurfaceMeasurement:
        """This sample as the NMPC observer's measurement (block speed = ROP)."""
        return SurfaceMeasurement(self.t_s, self.wob_n, self.torque_nm, self.block_depth_m,
                                  self.rotary_speed_rad_s, self.rop_m_s)


class RigSensors:
    """The sensors of one plant. `read()` every control step; `truth()` is the same sample
    without noise (for scoring, never for a controller)."""

    def __init__(self, plant: RGDSimulator, weight_in_mud_n: float, spec: SensorSpec = SensorSpec()):
        self.plant, self.spec = plant, spec
        self.weight_in_mud_n = float(require_positive("weight_in_mud_n", weight_in_mud_n))
        self._rng = np.random.default_rng(spec.seed)
        self._stds = spec.stds()
        self._block = (plant.t_s, surface_measurement(plant).block_depth_m)
        self._last: Reading | None = None

    def truth(self) -> Reading:
        """The noise-free channels now; ROP is the block's speed since the last sample
        (at the first read: the bit's ROP, which equals the block's at a steady start)."""
        m = surface_measurement(self.plant)
        t0, z0 = self._block
        rop = (m.block_depth_m - z0) / (m.t_s - t0) if m.t_s > t0 else float(self.plant.y[1])
        return Reading(m.t_s, m.hook_wob_n, self.weight_in_mud_n - m.hook_wob_n, m.surface_torque_nm,
                       m.surface_speed_rad_s, rop, m.block_depth_m)

    def read(self) -> Reading:
        """A new noisy sample if one is due, else the last one with fresh=False."""
        t = self.plant.t_s
        interval = self.spec.sample_interval_s
        if self._last is not None and interval is not None and t < self._last.t_s + interval - 1e-9:
            return replace(self._last, fresh=False)
        true = self.truth()
        e = self._rng.normal(size=5) * self._stds
        wob = true.wob_n + e[0]
        reading = Reading(true.t_s, wob, self.weight_in_mud_n - wob, true.torque_nm + e[1],
                          true.rotary_speed_rad_s + e[2], true.rop_m_s + e[3], true.block_depth_m + e[4])
        if not all(math.isfinite(v) for v in (wob, reading.torque_nm, reading.rop_m_s, reading.block_depth_m)):
            raise FloatingPointError(f"non-finite sensor reading at t = {t:.6g} s: {reading}")
        self._block = (true.t_s, true.block_depth_m)
        self._last = reading
        return reading
