"""The validated well plan: a section to drill, its formation prognosis, candidate bits and
strings, rig, mud, costs, the parameter policy, string-design factors, the trip window, the
verification runs and the uncertain inputs of the Monte Carlo.

Quantities are numbers (SI) or strings with units, stored as SI floats (m, N, Pa, Pa/m, rad/s,
kg/m³, s); money is a bare number in `costs.currency`. `load_plan(path)` reads YAML and raises
`ConfigError` naming the file, the field and the reason. A plan is refused when its layers
overlap or leave gaps, a bit is larger than the hole, a string does not fit the hole or
reach the section, the string buckles at the planned WOB (the neutral point leaves the BHA),
or it exceeds its tensile limit or the rig's hook load at the section's base.

String design (API RP 7G, "Drill Stem Design and Operating Limits"): buoyancy-factor method,
the buoyed BHA (collars and HWDP) weight must be at least bha_design_factor × WOB so that the
neutral point stays in the BHA and the drill pipe is never in compression (thin-walled pipe
buckles at a few kN: Lubinski 1950); allowable tension = allowable_tension_fraction × tube
yield load (API RP 7G: P_a = 0.9 P_t), less the margin of overpull. Buoyed weight per length:
m·g·(1 − ρ_mud/ρ_steel) (Archimedes, as `control.sensors.string_weight_in_mud_n`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, ValidationError, field_validator, model_validator

from drilltwin.config import (
    BitConfig,
    ConfigError,
    DrillStringConfig,
    Formation,
    FormationLayer,
    MudConfig,
    RigLimits,
    StringSectionConfig,
)
from drilltwin.config.loading import read_yaml
from drilltwin.config.types import (
    ConfigModel,
    Depth,
    DepthInterval,
    Duration,
    FormationGradient,
    HoleDiameter,
    Modulus,
    NonNegativeHookLoad,
    RotarySpeed,
    TimeStep,
    Wob,
    quantity,
    with_field_unit,
)
from drilltwin.physics.buckling import STANDARD_GRAVITY_M_S2
from drilltwin.physics.drillstring import Lumping, SectionKind
from drilltwin.physics.drillstring import Section as PhysicsSection
from drilltwin.units import QuantityError, shown

__all__ = ["Costs", "Design", "Parameters", "Plan", "PlanBit", "PlanLayer", "PlanString", "Prognosis",
           "Section", "SimulationSettings", "StrengthLog", "TripWindow", "Uncertainty", "load_plan"]

DensityMargin = quantity("density", allow_zero=True, high=500.0, unit="sg")
MAX_PRICE = 1e9
"""Highest price or day rate of a plan [currency] (the money fields are bare numbers)."""
POLICIES = ("road-map", "fixed", "static", "nmpc")
CLOSED_LOOP = ("static", "nmpc")


class Section(ConfigModel):
    """The hole section to plan: measured depths from top to base [m] and hole size [m]."""

    top: Depth = Field(description="Section top (casing shoe drilled out) [m]")
    base: DepthInterval = Field(description="Section total depth [m], > top")
    hole_size: HoleDiameter = Field(description="Hole (bit) size [m]")

    @model_validator(mode="after")
    def _base_below_top(self) -> Section:
        if self.base <= self.top:
            raise ValueError(f"section.base {self.base:g} m must be deeper than section.top {self.top:g} m")
        return self

    @property
    def length_m(self) -> float:
        return self.base - self.top


class PlanLayer(FormationLayer):
    """A prognosed layer; mu overrides the bit's bit-rock friction in this layer."""

    mu: float | None = Field(None, strict=True, ge=0, le=2, description="Bit-rock friction μ in this layer [-], 0..2 "
                                                                        "(default: the bit's)")


class StrengthLog(ConfigModel):
    """A LAS depth log of rock strength (a UCS curve) or of sonic slowness turned into UCS by a
    correlation (see `drilltwin.plan._prognosis`), binned into layers of layer_thickness; the
    Detournay ε and σ of a layer are the stated multiples of its median UCS."""

    path: str = Field(min_length=1, max_length=1000, description="LAS file, relative to the plan file")
    curve: str = Field(min_length=1, max_length=100, description="Mnemonic of the UCS or sonic (DT) curve")
    kind: Literal["ucs", "sonic"] = Field(description="'ucs' (a pressure) or 'sonic' (slowness, us/ft or us/m)")
    correlation: Literal["horsrud-2001", "mcnally-1987", "gamma-switch"] | None = Field(
        None, description="Sonic-to-UCS correlation (sonic logs only)")
    gamma_curve: str | None = Field(None, max_length=100, description="Gamma-ray mnemonic (gamma-switch only)")
    gamma_clean: float | None = Field(None, strict=True, ge=0, le=1000,
                                      description="GR of clean sand [gAPI], 0..1000 (gamma-switch only)")
    gamma_shale: float | None = Field(None, strict=True, gt=0, le=1000,
                                      description="GR of pure shale [gAPI], 0 < GR <= 1000 (gamma-switch only)")
    layer_thickness: DepthInterval = Field(description="Thickness of the layers the log is binned into [m]")
    epsilon_per_ucs: float = Field(strict=True, gt=0, le=100,
                                   description="ε / UCS [-], 0 < ratio <= 100 (Richard et al. 2012 find ε ≈ UCS in "
                                               "scratch tests)")
    sigma_per_ucs: float = Field(strict=True, gt=0, le=100, description="σ / UCS [-], 0 < ratio <= 100")

    @model_validator(mode="after")
    def _consistent(self) -> StrengthLog:
        if (self.kind == "sonic") != (self.correlation is not None):
            raise ValueError("correlation: required for kind 'sonic' and not used for kind 'ucs'")
        switch = self.correlation == "gamma-switch"
        given = [k for k in ("gamma_curve", "gamma_clean", "gamma_shale") if getattr(self, k) is not None]
        if switch and len(given) < 3:
            raise ValueError("correlation 'gamma-switch' needs gamma_curve, gamma_clean and gamma_shale")
        if not switch and given:
            raise ValueError(f"{', '.join(given)}: only for correlation 'gamma-switch'")
        if switch and self.gamma_shale <= self.gamma_clean:
            raise ValueError(f"gamma_shale {self.gamma_shale:g} gAPI must exceed gamma_clean {self.gamma_clean:g} gAPI")
        return self


class Prognosis(ConfigModel):
    """The formation ahead of the bit: contiguous layers, or a strength log."""

    layers: list[PlanLayer] | None = Field(None, min_length=1, max_length=10_000, description="Layers from the "
                                                                                             "top down, each top "
                                                                                             "equal to the base "
                                                                                             "above")
    log: StrengthLog | None = Field(None, description="A LAS strength or sonic log instead of layers")

    @field_validator("layers")
    @classmethod
    def _contiguous(cls, layers: list[PlanLayer] | None) -> list[PlanLayer] | None:
        if layers is not None:
            try:
                Formation(layers=layers)  # the scenario formation's contiguity rule
            except ValidationError as exc:
                reasons = (str(e.get("ctx", {}).get("error", e["msg"])) for e in exc.errors())
                raise ValueError("; ".join(reasons)) from None
        return layers

    @model_validator(mode="after")
    def _one_source(self) -> Prognosis:
        if (self.layers is None) == (self.log is None):
            raise ValueError("give exactly one of prognosis.layers or prognosis.log")
        return self


class PlanBit(BitConfig):
    """A candidate bit: the Detournay bit, its price and its life on bottom."""

    name: str = Field(min_length=1, max_length=200, description="Bit name")
    price: float = Field(strict=True, gt=0, le=MAX_PRICE, description="Price of one bit [currency], 0 < price <= 1e9")
    life: Duration | None = Field(None, description="Time on bottom before it is pulled [s] (default: it drills "
                                                    "the section)")


class PipeToSurface(StringSectionConfig):
    """The pipe from the top of the BHA to surface: its length follows the bit depth."""

    length: DepthInterval | None = Field(None, description="Not given: set from the bit depth")

    @field_validator("length")
    @classmethod
    def _no_length(cls, length: float | None) -> None:
        if length is not None:
            raise ValueError("the pipe runs to surface: its length is set from the bit depth, do not give it")


def _buoyed(sections: list[PhysicsSection], mud_density_kg_m3: float) -> np.ndarray:
    """m·g·(1 − ρ_mud/ρ_steel) of each section [N]."""
    return np.array([s.mass_kg * STANDARD_GRAVITY_M_S2 * (1.0 - mud_density_kg_m3 / s.density_kg_m3)
                     for s in sections])


class PlanString(ConfigModel):
    """A candidate string: the BHA from the bit upward, then pipe to surface."""

    name: str = Field(min_length=1, max_length=200, description="String name")
    bha: list[StringSectionConfig] = Field(min_length=1, max_length=100, description="BHA sections from the bit "
                                                                                     "upward")
    pipe: PipeToSurface = Field(description="Pipe to surface (item or geometry, no length)")
    damping_ratio: float = Field(strict=True, ge=0, lt=1, description="Structural damping ratio ζ [-], 0 <= ζ < 1")
    lumping: Lumping = Field(Lumping.BHA_THIRD_PIPE, description="Inertia at the bit: 'bha' or 'bha+third-pipe'")
    youngs_modulus: Modulus | None = Field(None, description="Young's modulus E for all sections [Pa]")
    shear_modulus: Modulus | None = Field(None, description="Shear modulus G for all sections [Pa]")

    @property
    def bha_length_m(self) -> float:
        return sum(s.length for s in self.bha)

    def at_depth(self, bit_depth_m: float) -> DrillStringConfig:
        """The string with the bit at bit_depth_m [m]: the pipe fills the rest to surface."""
        pipe_m = bit_depth_m - self.bha_length_m
        if not pipe_m > 0:
            raise ValueError(f"strings {self.name!r}: the BHA ({self.bha_length_m:g} m) does not fit above the "
                             f"bit at {bit_depth_m:g} m")
        return DrillStringConfig(sections=[*self.bha, self.pipe.model_copy(update={"length": pipe_m})],
                                 damping_ratio=self.damping_ratio, lumping=self.lumping,
                                 youngs_modulus=self.youngs_modulus, shear_modulus=self.shear_modulus)

    def buoyed_weights_n(self, bit_depth_m: float, mud_density_kg_m3: float) -> np.ndarray:
        """Buoyed weight of each section with the bit at bit_depth_m [m], from the bit upward [N]."""
        return _buoyed(self.at_depth(bit_depth_m).sections_si(), mud_density_kg_m3)

    def bha_weight_n(self, mud_density_kg_m3: float) -> float:
        """Buoyed weight of the collars and HWDP below the first drill pipe [N]."""
        below = []
        for s in self.bha:
            if s.tubular().kind is SectionKind.PIPE:
                break
            below.append(s.section_si(self.youngs_modulus, self.shear_modulus))
        return float(_buoyed(below, mud_density_kg_m3).sum())

    def allowable_tension_n(self, fraction: float) -> list[float | None]:
        """fraction × tube yield load of each section, bha then pipe [N] (None: no yield strength)."""
        out = []
        for s in [*self.bha, self.pipe]:
            t = s.tubular()
            out.append(None if t.yield_strength is None else
                       fraction * t.yield_strength * math.pi / 4 * (t.od ** 2 - t.id ** 2))
        return out


class Costs(ConfigModel):
    """Rig rate and trip time (Bourgoyne et al. 1986, Applied Drilling Engineering, Eq. 1.16:
    cost = bits + rig rate × (drilling + trip time))."""

    currency: str = Field("USD", min_length=1, max_length=10, description="Currency of the money fields")
    rig_day_rate: float = Field(strict=True, gt=0, le=MAX_PRICE,
                                description="Spread rate of the rig [currency per day], 0 < rate <= 1e9")
    trip_time_per_1000m: Duration = Field(description="Round-trip time per 1000 m of bit depth [s]")


class Parameters(ConfigModel):
    """How the set points are chosen: 'road-map' (static optimiser per layer), 'fixed' (one set
    point held), or the closed-loop drillers 'static' and 'nmpc' of `control.policies`, run over
    a stand at the top of each layer from the start set point."""

    policy: Literal["road-map", "fixed", "static", "nmpc"] = Field("road-map", description=", ".join(POLICIES))
    objective: Literal["mse", "msi", "rop"] = Field("mse", description="Road-map objective: least MSE or MSI, "
                                                                       "or most ROP")
    margin: float = Field(0.1, strict=True, ge=0, le=1, description="Stability margin m of the road map [-], 0..1")
    max_wob: Wob | None = Field(None, description="Highest planned WOB [N], <= rig.max_wob (default: it)")
    min_wob: Wob = Field(10e3, description="Lowest WOB to consider [N]")
    min_rotary_speed: RotarySpeed = Field(40 * math.pi / 30, description="Lowest rotary speed [rad/s]")
    wob: Wob | None = Field(None, description="Held (fixed) or start (static, nmpc) WOB [N]")
    rotary_speed: RotarySpeed | None = Field(None, description="Held or start rotary speed [rad/s]")
    stand: DepthInterval | None = Field(None, description="Length drilled in closed loop per layer [m] "
                                                          "(static, nmpc)")

    @model_validator(mode="after")
    def _policy_inputs(self) -> Parameters:
        held = {"wob": self.wob, "rotary_speed": self.rotary_speed}
        if self.policy == "road-map" and any(v is not None for v in (*held.values(), self.stand)):
            raise ValueError("wob, rotary_speed and stand are not used by policy 'road-map' (the optimiser "
                             "chooses); remove them")
        if self.policy != "road-map" and any(v is None for v in held.values()):
            raise ValueError(f"policy {self.policy!r} needs wob and rotary_speed")
        if (self.policy in CLOSED_LOOP) != (self.stand is not None):
            raise ValueError(f"stand: required for policies {', '.join(CLOSED_LOOP)} and only for them")
        return self


class Design(ConfigModel):
    """String-design factors (API RP 7G; see the module docstring)."""

    bha_design_factor: float = Field(1.15, strict=True, ge=1, le=2,
                                     description="Buoyed BHA weight / WOB [-], 1..2 (buoyancy-factor method, "
                                                 "1.1-1.15 usual)")
    allowable_tension_fraction: float = Field(0.9, strict=True, gt=0, le=1,
                                              description="Allowable tension / tube yield load [-], 0..1 "
                                                          "(API RP 7G: 0.9)")
    margin_of_overpull: NonNegativeHookLoad = Field(0.0, description="Overpull kept in reserve [N]")


class TripWindow(ConfigModel):
    """The open hole below the casing shoe and its pressure window, for the trip-speed envelope."""

    casing_inner_diameter: HoleDiameter = Field(description="Casing inner diameter above the shoe [m], "
                                                            ">= hole size")
    shoe: Depth | None = Field(None, description="Casing shoe depth [m] (default: section.top)")
    pore_pressure_gradient: FormationGradient = Field(description="Pore-pressure gradient [Pa/m]")
    fracture_gradient: FormationGradient = Field(description="Fracture gradient [Pa/m], > pore gradient")
    margin: DensityMargin = Field(0.0, description="Equivalent-density margin kept to both [kg/m³]")
    open_end: bool = Field(False, description="Mud may rise inside the string (no float)")
    depths: int = Field(6, strict=True, ge=2, le=50, description="Bit depths of the envelope [-], 2..50")


class SimulationSettings(ConfigModel):
    """Each layer's verification run of the full RGD simulator."""

    time_step: TimeStep = Field(5e-3, description="Integration step [s] (8 ms converged)")
    duration: Duration = Field(60.0, description="Simulated time per layer [s], > settle")
    settle: Duration = Field(20.0, description="Start-up left out of the averages [s]")
    perturbation: float = Field(0.05, strict=True, ge=0, lt=1, description="Bit-speed kick at t = 0 [-], 0 <= p < 1")

    @model_validator(mode="after")
    def _ordered(self) -> SimulationSettings:
        if not self.time_step < self.settle < self.duration:
            raise ValueError(f"need time_step ({self.time_step:g} s) < settle ({self.settle:g} s) "
                             f"< duration ({self.duration:g} s)")
        return self


class LogNormal(ConfigModel):
    """Factor with mean 1 and coefficient of variation cv: ln X ~ N(−s²/2, s²), s² = ln(1 + cv²)."""

    distribution: Literal["lognormal"]
    cv: float = Field(strict=True, gt=0, le=2, description="Coefficient of variation [-], 0 < cv <= 2")

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        s = math.sqrt(math.log1p(self.cv ** 2))
        return rng.lognormal(-0.5 * s * s, s, size)


class Uniform(ConfigModel):
    """Factor uniform on [low, high], 0 < low < high."""

    distribution: Literal["uniform"]
    low: float = Field(strict=True, gt=0, le=10, description="Lowest factor [-], 0 < low <= 10")
    high: float = Field(strict=True, gt=0, le=10, description="Highest factor [-], low < high <= 10")

    @model_validator(mode="after")
    def _ordered(self) -> Uniform:
        if not self.low < self.high:
            raise ValueError(f"low {self.low:g} must be below high {self.high:g}")
        return self

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        return rng.uniform(self.low, self.high, size)


class Triangular(ConfigModel):
    """Factor triangular on [low, high] with the given mode, 0 < low <= mode <= high, low < high."""

    distribution: Literal["triangular"]
    low: float = Field(strict=True, gt=0, le=10, description="Lowest factor [-], 0 < low <= 10")
    mode: float = Field(strict=True, gt=0, le=10, description="Most likely factor [-], low..high")
    high: float = Field(strict=True, gt=0, le=10, description="Highest factor [-], low < high <= 10")

    @model_validator(mode="after")
    def _ordered(self) -> Triangular:
        if not (self.low <= self.mode <= self.high and self.low < self.high):
            raise ValueError(f"need low <= mode <= high and low < high (got {self.low:g}, {self.mode:g}, "
                             f"{self.high:g})")
        return self

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        return rng.triangular(self.low, self.mode, self.high, size)


Distribution = Annotated[LogNormal | Uniform | Triangular, Field(discriminator="distribution")]


class Uncertainty(ConfigModel):
    """Multiplicative factors drawn independently for every layer: strength on ε and σ
    together, friction on μ."""

    strength: Distribution | None = Field(None, description="Factor on the layer's ε and σ")
    friction: Distribution | None = Field(None, description="Factor on the layer's bit-rock friction μ")

    @model_validator(mode="after")
    def _something(self) -> Uncertainty:
        if self.strength is None and self.friction is None:
            raise ValueError("give strength and/or friction (or leave uncertainty out)")
        return self


class Plan(ConfigModel):
    """A complete well plan (see the module docstring)."""

    name: str = Field(min_length=1, max_length=200, description="Plan name")
    section: Section
    prognosis: Prognosis
    bits: list[PlanBit] = Field(min_length=1, max_length=100, description="Candidate bits")
    strings: list[PlanString] = Field(min_length=1, max_length=100, description="Candidate strings")
    rig: RigLimits
    mud: MudConfig
    costs: Costs
    parameters: Parameters = Parameters()
    design: Design = Design()
    trip: TripWindow | None = Field(None, description="Pressure window for the trip-speed envelope")
    simulation: SimulationSettings = SimulationSettings()
    uncertainty: Uncertainty | None = Field(None, description="Uncertain inputs of the Monte Carlo")

    @property
    def max_wob_n(self) -> float:
        """The planned WOB ceiling [N]: parameters.max_wob, else the rig's."""
        return self.parameters.max_wob if self.parameters.max_wob is not None else self.rig.max_wob

    def layers(self) -> list[PlanLayer]:
        """The prognosed layers clipped to the section, from the top down."""
        top, base = self.section.top, self.section.base
        return [layer.model_copy(update={"top": max(layer.top, top), "base": min(layer.base, base)})
                for layer in self.prognosis.layers if layer.base > top and layer.top < base]

    @model_validator(mode="after")
    def _consistent(self) -> Plan:
        problems = self._check_section() + self._check_parameters() + self._check_strings() + self._check_trip()
        if problems:
            raise ValueError("\n".join(problems))  # each names its field; load_plan lists them apart
        return self

    def _check_section(self) -> list[str]:
        out, hole = [], self.section.hole_size
        for kind, items in (("bits", self.bits), ("strings", self.strings)):
            names = [item.name for item in items]
            if len(set(names)) < len(names):
                out.append(f"{kind}: names must be distinct (they identify the candidates); got {names}")
        for i, bit in enumerate(self.bits):
            if bit.diameter_m > hole:
                out.append(f"bits[{i}] {bit.name!r}: diameter {with_field_unit(bit.diameter_m, 'm', 'in')} is larger "
                           f"than section.hole_size {with_field_unit(hole, 'm', 'in')}; "
                           "valid: bit diameter <= hole size")
        layers = self.prognosis.layers
        if layers is not None and (layers[0].top > self.section.top or layers[-1].base < self.section.base):
            out.append(f"prognosis.layers cover {layers[0].top:g}-{layers[-1].base:g} m; they must cover the section "
                       f"{self.section.top:g}-{self.section.base:g} m")
        return out

    def _check_parameters(self) -> list[str]:
        p, rig, out = self.parameters, self.rig, []
        if p.max_wob is not None and p.max_wob > rig.max_wob:
            out.append(f"parameters.max_wob {with_field_unit(p.max_wob, 'N', 'kN')} exceeds rig.max_wob "
                       f"{with_field_unit(rig.max_wob, 'N', 'kN')}")
        if p.min_wob >= self.max_wob_n:
            out.append(f"parameters.min_wob {p.min_wob:g} N must be below the planned WOB ceiling {self.max_wob_n:g} N")
        if p.min_rotary_speed >= rig.max_rotary_speed:
            out.append(f"parameters.min_rotary_speed {p.min_rotary_speed:g} rad/s must be below rig.max_rotary_speed "
                       f"{rig.max_rotary_speed:g} rad/s")
        if p.wob is not None and not p.min_wob <= p.wob <= self.max_wob_n:
            out.append(f"parameters.wob {with_field_unit(p.wob, 'N', 'kN')}: valid range parameters.min_wob .. "
                       f"{with_field_unit(self.max_wob_n, 'N', 'kN')} (the WOB ceiling)")
        if p.rotary_speed is not None and not p.min_rotary_speed <= p.rotary_speed <= rig.max_rotary_speed:
            out.append(f"parameters.rotary_speed {with_field_unit(p.rotary_speed, 'rad/s', 'rpm')}: valid range "
                       f"parameters.min_rotary_speed .. rig.max_rotary_speed "
                       f"{with_field_unit(rig.max_rotary_speed, 'rad/s', 'rpm')}")
        if p.stand is not None and self.prognosis.layers is not None:
            thinnest = min((layer.base - layer.top for layer in self.layers()), default=math.inf)
            if p.stand > thinnest:
                out.append(f"parameters.stand {p.stand:g} m is longer than the thinnest layer ({thinnest:g} m)")
        return out

    def _check_strings(self) -> list[str]:
        out, hole, rho = [], self.section.hole_size, self.mud.density
        d = self.design
        for i, s in enumerate(self.strings):
            label = f"strings[{i}] {s.name!r}"
            for j, sec in enumerate([*s.bha, s.pipe]):
                od = sec.tubular().od
                if od >= hole:
                    where = f"bha[{j}]" if j < len(s.bha) else "pipe"
                    out.append(f"{label}.{where}: od {with_field_unit(od, 'm', 'in')} does not fit the hole "
                               f"{with_field_unit(hole, 'm', 'in')}")
            if s.bha_length_m >= self.section.top:
                out.append(f"{label}: the BHA ({s.bha_length_m:g} m) is longer than the depth of section.top "
                           f"({self.section.top:g} m); the pipe must reach surface")
                continue
            need = d.bha_design_factor * self.max_wob_n
            bha = s.bha_weight_n(rho)
            if bha < need:
                out.append(f"{label}: buckles at the planned WOB: buoyed BHA weight {bha / 1e3:.4g} kN < "
                           f"bha_design_factor {d.bha_design_factor:g} × WOB {self.max_wob_n / 1e3:.4g} kN = "
                           f"{need / 1e3:.4g} kN (the neutral point leaves the BHA and the pipe is in compression); "
                           f"lower parameters.max_wob to <= {bha / d.bha_design_factor / 1e3:.4g} kN "
                           "or lengthen the BHA")
            out += self._tension_problems(label, s)
        return out

    def _tension_problems(self, label: str, s: PlanString) -> list[str]:
        """Off bottom at section.base (the largest tension): each section's top and the hook."""
        d, out = self.design, []
        weights = s.buoyed_weights_n(self.section.base, self.mud.density)
        tension = np.cumsum(weights)  # at the top of each section
        names = [f"bha[{j}]" for j in range(len(s.bha))] + ["pipe"]
        for name, t, allowed in zip(names, tension, s.allowable_tension_n(d.allowable_tension_fraction)):
            if allowed is not None and t + d.margin_of_overpull > allowed:
                out.append(f"{label}.{name}: exceeds its tensile limit at section.base {self.section.base:g} m: "
                           f"tension {t / 1e3:.4g} kN + overpull {d.margin_of_overpull / 1e3:.4g} kN > allowable "
                           f"{allowed / 1e3:.4g} kN ({d.allowable_tension_fraction:g} × yield load)")
        if tension[-1] > self.rig.max_hook_load:
            out.append(f"{label}: hook load off bottom at section.base {tension[-1] / 1e3:.4g} kN exceeds "
                       f"rig.max_hook_load {self.rig.max_hook_load / 1e3:.4g} kN")
        return out

    def _check_trip(self) -> list[str]:
        t, out = self.trip, []
        if t is None:
            return out
        if t.casing_inner_diameter < self.section.hole_size:
            out.append(f"trip.casing_inner_diameter {with_field_unit(t.casing_inner_diameter, 'm', 'in')} is below "
                       f"section.hole_size {with_field_unit(self.section.hole_size, 'm', 'in')}: the bit cannot pass")
        shoe = self.section.top if t.shoe is None else t.shoe
        if not shoe < self.section.base:
            out.append(f"trip.shoe {shoe:g} m must be above section.base {self.section.base:g} m")
        g = STANDARD_GRAVITY_M_S2
        mud = self.mud.density * g
        if not t.pore_pressure_gradient + t.margin * g <= mud <= t.fracture_gradient - t.margin * g:
            out.append(f"mud.density {self.mud.density:g} kg/m³ is outside the trip window: pore "
                       f"{t.pore_pressure_gradient / g:.5g} + margin {t.margin:g} .. fracture "
                       f"{t.fracture_gradient / g:.5g} − margin kg/m³ (equivalent densities)")
        return out


def _path(loc: tuple[str | int, ...]) -> str:
    text = ""
    for part in loc:
        text += f"[{part}]" if isinstance(part, int) else f".{part}" if text else str(part)
    return text or "(top level)"


def _describe(error: dict) -> str:
    """One pydantic error as 'path = value: reason' (the plan's field paths); the plan-level
    checks name their fields themselves, one per line."""
    path, cause = _path(error["loc"]), error.get("ctx", {}).get("error")
    if not error["loc"] and cause is not None:
        return str(cause)
    if isinstance(cause, QuantityError):
        return f"{path} = {shown(cause.value)}: {cause.reason}"
    if cause is not None:
        return f"{path}: {cause}"
    if error["type"] == "missing":
        return f"{path}: required field is missing"
    if error["type"] == "extra_forbidden":
        return f"{path}: unknown field"
    value = error["input"]
    given = "" if isinstance(value, (dict, list)) else f" = {shown(value)}"
    return f"{path}{given}: {error['msg']}"


def _merge(base: dict, over: dict) -> dict:
    """over on top of base: mappings merged key by key, anything else replaced."""
    out = dict(base)
    for key, value in over.items():
        out[key] = _merge(base[key], value) if isinstance(value, dict) and isinstance(base.get(key), dict) else value
    return out


def _read(path: Path, source: str, seen: frozenset = frozenset()) -> dict:
    """The YAML mapping of a plan file, on top of the file it `extends` (relative to it)."""
    try:
        data = read_yaml(path)
    except ConfigError as exc:
        raise ConfigError(source, [f"{path.name}: {p}" for p in exc.problems]) from None
    if not isinstance(data, dict):
        raise ConfigError(source, [f"{path.name}: expected a mapping of plan fields, got {type(data).__name__}"])
    parent = data.pop("extends", None)
    if parent is None:
        return data
    if not isinstance(parent, str) or not parent:
        raise ConfigError(source, [f"extends = {parent!r}: expected the file name of the plan this one modifies"])
    base = (path.parent / parent).resolve()
    if base in seen | {path.resolve()}:
        raise ConfigError(source, [f"extends = {parent!r}: the plans extend each other in a cycle"])
    return _merge(_read(base, source, seen | {path.resolve()}), data)


def load_plan(path: str | Path) -> Plan:
    """Read and validate a plan YAML file (with `extends: other.yaml`, the other plan's fields
    with this file's on top); a strength log is read (path relative to this file) and binned
    into layers. ConfigError naming the file and each problem's field."""
    from ._prognosis import layers_from_log

    source, path = str(path), Path(path)
    data = _read(path, source)
    try:
        plan = Plan.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(source, [p for e in exc.errors() for p in _describe(e).split("\n")]) from exc
    log = plan.prognosis.log
    if log is None:
        return plan
    try:
        layers = layers_from_log(log, path.parent / log.path, plan.section.top, plan.section.base)
    except (ValueError, FileNotFoundError) as exc:
        raise ConfigError(source, [f"prognosis.log: {exc}"]) from None
    data["prognosis"] = {"layers": [layer.model_dump() for layer in layers]}
    try:
        resolved = Plan.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(source, [f"with the layers of prognosis.log: {_describe(e)}" for e in exc.errors()]) from exc
    prognosis = Prognosis.model_construct(layers=resolved.prognosis.layers, log=log)  # the layers, and their source
    return resolved.model_copy(update={"prognosis": prognosis})
