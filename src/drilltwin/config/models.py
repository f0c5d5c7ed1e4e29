"""Scenario models: bit, drill string, well and mud, rig limits, simulation set point.

Quantities are given as numbers (SI) or strings with units and stored as SI floats:
m, N, Pa, Pa/m, rad/s, kg/m³, kg/m, Pa·s, N·m, s. Conversions to the physics value
objects: Scenario.bit_rock, DrillStringConfig.sections_si, Scenario.lumped_string.
"""

from __future__ import annotations

from pydantic import Field, ValidationInfo, field_validator, model_validator

from drilltwin.config.catalogue import Tubular, catalogue, check_id_below_od
from drilltwin.config.formation import Formation
from drilltwin.config.types import (
    IN, AngularAcceleration, BitRadius, ConfigModel, Depth, DepthInterval, Duration, ForceRate, HoleDiameter, HookLoad,
    Modulus, MudDensity, NonNegativeWob, PlasticViscosity, RotarySpeed, SurfaceTorque, TimeStep, TubeDiameter,
    TubeWeight, WearFlat, Wob, YieldPoint, with_field_unit,
)
from drilltwin.physics.bit_rock import BitRock
from drilltwin.physics.drillstring import Lumping, LumpedString, Section, SectionKind, lump_string

__all__ = [
    "BitConfig", "DrillStringConfig", "MudConfig", "RigLimits", "RollerConeConfig", "Scenario",
    "SimulationConfig", "StringSectionConfig", "SurveyConfig", "WellConfig",
]


class RollerConeConfig(ConfigModel):
    """Constants of Maurer's roller-cone ROP model."""

    k: float = Field(strict=True, gt=0, le=1e3,
                     description="Maurer's dimensionless drillability constant K [-], 0 < K <= 1000")
    threshold_wob: NonNegativeWob = Field(description="Threshold WOB below which the bit does not drill [N]")


class BitConfig(ConfigModel):
    """A drag (PDC) bit in the Detournay model; give its diameter or its radius."""

    diameter: HoleDiameter | None = Field(None, description="Bit diameter [m], <= hole size")
    radius: BitRadius | None = Field(None, description="Bit radius a [m], >= 1.5 in and <= hole size / 2")
    blades: int = Field(ge=1, le=20, strict=True, description="Number of blades n [-], an integer 1..20")
    wear_flat: WearFlat = Field(description="Total wear-flat length l [m]")
    xi: float = Field(strict=True, gt=0, le=2, description="Inclination of the cutting force ξ [-], 0 < ξ <= 2")
    gamma: float = Field(strict=True, gt=0, le=2, description="Cutter orientation coefficient γ [-], 0 < γ <= 2")
    mu: float = Field(strict=True, ge=0, le=2, description="Bit-rock friction coefficient μ [-], 0 <= μ <= 2")
    roller_cone: RollerConeConfig | None = Field(None, description="Maurer constants, for roller-cone ROP")

    @model_validator(mode="after")
    def _one_size(self) -> BitConfig:
        if (self.diameter is None) == (self.radius is None):
            raise ValueError("give exactly one of diameter or radius")
        if self.diameter_m < 3 * IN:
            raise ValueError(f"bit diameter {with_field_unit(self.diameter_m, 'm', 'in')} is below 3 in; "
                             "valid range: 3 in <= bit diameter <= hole size")
        return self

    @property
    def radius_m(self) -> float:
        """Bit radius a [m]."""
        return self.radius if self.radius is not None else self.diameter / 2

    @property
    def diameter_m(self) -> float:
        """Bit diameter 2a [m]."""
        return 2 * self.radius_m


def _first(*values: float | None) -> float:
    """The first value that is not None (section override, string override, catalogue)."""
    return next(v for v in values if v is not None)


class StringSectionConfig(ConfigModel):
    """One uniform section: a catalogue item, or explicit kind, od, id and nominal weight
    (steel assumed). E and G may be overridden for this section."""

    length: DepthInterval = Field(description="Section length [m]")
    item: str | None = Field(None, max_length=100, description="Name of a tubular catalogue item")
    kind: SectionKind | None = Field(None, description="collar, hwdp or pipe (explicit section)")
    od: TubeDiameter | None = Field(None, description="Outer diameter [m] (explicit section)")
    id: TubeDiameter | None = Field(None, description="Inner diameter [m], < od (explicit section)")
    nominal_weight: TubeWeight | None = Field(None, description="Nominal linear weight as linear mass [kg/m] "
                                                                "(explicit section)")
    youngs_modulus: Modulus | None = Field(None, description="Young's modulus E override [Pa]")
    shear_modulus: Modulus | None = Field(None, description="Shear modulus G override [Pa]")

    _id_below_od = field_validator("id")(check_id_below_od)

    @field_validator("item")
    @classmethod
    def _known_item(cls, name: str | None) -> str | None:
        if name is not None:
            try:
                catalogue().get(name)
            except KeyError as exc:
                raise ValueError(exc.args[0]) from None
        return name

    @model_validator(mode="after")
    def _item_or_geometry(self) -> StringSectionConfig:
        explicit = {"kind": self.kind, "od": self.od, "id": self.id, "nominal_weight": self.nominal_weight}
        given = [key for key, value in explicit.items() if value is not None]
        if self.item is not None and given:
            raise ValueError(f"item {self.item!r} comes with its own geometry; remove {', '.join(given)}")
        if self.item is None and len(given) < len(explicit):
            missing = [key for key in explicit if key not in given]
            raise ValueError(f"missing {', '.join(missing)}: give a catalogue item or all of "
                             f"{', '.join(explicit)}")
        return self

    def tubular(self) -> Tubular:
        """The catalogue item, or the explicit geometry in steel."""
        if self.item is not None:
            return catalogue().get(self.item)
        return Tubular(name="explicit", kind=self.kind, od=self.od, id=self.id,
                       nominal_weight=self.nominal_weight, material=catalogue().materials["steel"])

    def section_si(self, youngs_pa: float | None = None, shear_pa: float | None = None) -> Section:
        """The SI Section; E and G: this section's override, else youngs_pa/shear_pa, else the
        material's [Pa]."""
        t = self.tubular()
        return Section(t.kind, self.length, t.od, t.id, t.nominal_weight,
                       _first(self.youngs_modulus, youngs_pa, t.material.youngs_modulus),
                       _first(self.shear_modulus, shear_pa, t.material.shear_modulus),
                       t.material.density)


class DrillStringConfig(ConfigModel):
    """The string, sections listed from the bit upward, and how it is lumped."""

    sections: list[StringSectionConfig] = Field(min_length=1, max_length=100, description="Sections from the "
                                                                                       "bit upward")
    damping_ratio: float = Field(strict=True, ge=0, lt=1, description="Structural damping ratio ζ [-], 0 <= ζ < 1")
    lumping: Lumping = Field(Lumping.BHA_THIRD_PIPE, description="Inertia at the bit: 'bha' or "
                                                                 "'bha+third-pipe' (default)")
    youngs_modulus: Modulus | None = Field(None, description="Young's modulus E for all sections [Pa]")
    shear_modulus: Modulus | None = Field(None, description="Shear modulus G for all sections [Pa]")

    @property
    def length_m(self) -> float:
        """Total string length [m]."""
        return sum(s.length for s in self.sections)

    def sections_si(self) -> list[Section]:
        """The sections as physics Sections (SI), from the bit upward."""
        return [s.section_si(self.youngs_modulus, self.shear_modulus) for s in self.sections]

    def lumped(self) -> LumpedString:
        """The two-degree-of-freedom lumped string (drilltwin.physics.drillstring.lump_string)."""
        return lump_string(self.sections_si(), self.damping_ratio, self.lumping)


class MudConfig(ConfigModel):
    """Drilling fluid: density and Bingham (PV, YP) and/or power-law (n, K) rheology."""

    density: MudDensity = Field(description="Mud density [kg/m³]")
    plastic_viscosity: PlasticViscosity | None = Field(None, description="Bingham plastic viscosity [Pa·s]")
    yield_point: YieldPoint | None = Field(None, description="Bingham yield point [Pa]")
    flow_index: float | None = Field(None, strict=True, ge=0.05, le=1,
                                     description="Power-law flow index n [-], 0.05 <= n <= 1")
    consistency_index: float | None = Field(None, strict=True, ge=1e-4, le=100,
                                            description="Power-law consistency index K [Pa·sⁿ], 1e-4 <= K <= 100 "
                                                        "(a number, SI)")

    @model_validator(mode="after")
    def _complete_models(self) -> MudConfig:
        pairs = {"Bingham": ("plastic_viscosity", "yield_point"),
                 "power-law": ("flow_index", "consistency_index")}
        complete = 0
        for model, keys in pairs.items():
            given = [k for k in keys if getattr(self, k) is not None]
            if len(given) == 1:
                raise ValueError(f"the {model} model needs both {' and '.join(keys)}; got only {given[0]}")
            complete += len(given) == 2
        if not complete:
            raise ValueError("give a rheology: plastic_viscosity + yield_point and/or "
                             "flow_index + consistency_index")
        return self


class SurveyConfig(ConfigModel):
    """The well path as stations of measured depth and true vertical depth from surface, and the
    string-hole friction factor of the soft-string torque-and-drag model
    (drilltwin.physics.torque_drag; azimuth is taken constant: the model needs the inclination)."""

    md: list[Depth] = Field(min_length=2, max_length=10_000, description="Measured depth of each station [m], "
                                                                         "from 0 (surface), strictly increasing")
    tvd: list[Depth] = Field(min_length=2, max_length=10_000, description="True vertical depth of each station "
                                                                          "[m], from 0; |ΔTVD| <= ΔMD")
    friction_factor: float = Field(strict=True, ge=0, le=1,
                                   description="Johancsik string-hole friction factor μ [-], 0..1")

    @model_validator(mode="after")
    def _a_path_from_surface(self) -> SurveyConfig:
        if len(self.md) != len(self.tvd):
            raise ValueError(f"md has {len(self.md)} stations and tvd {len(self.tvd)}: give one tvd per md")
        if self.md[0] != 0.0 or self.tvd[0] != 0.0:
            raise ValueError(f"the first station must be the surface, md 0 m and tvd 0 m (got {self.md[0]:g} m, "
                             f"{self.tvd[0]:g} m)")
        for i in range(1, len(self.md)):
            d_md, d_tvd = self.md[i] - self.md[i - 1], self.tvd[i] - self.tvd[i - 1]
            if not d_md > 0 or abs(d_tvd) > d_md:
                raise ValueError(f"stations {i - 1} and {i} (md {self.md[i - 1]:g} -> {self.md[i]:g} m, tvd "
                                 f"{self.tvd[i - 1]:g} -> {self.tvd[i]:g} m): md must increase and |ΔTVD| <= ΔMD")
        return self


class WellConfig(ConfigModel):
    """The well section being drilled."""

    depth: DepthInterval = Field(description="Planned total depth of the section [m]")
    hole_size: HoleDiameter = Field(description="Hole (bit) size [m]")
    mud: MudConfig
    survey: SurveyConfig | None = Field(None, description="Well path and friction factor (none: a vertical "
                                                          "well, no string friction)")

    @model_validator(mode="after")
    def _survey_reaches_td(self) -> WellConfig:
        if self.survey is not None and self.survey.md[-1] < self.depth:
            raise ValueError(f"survey: the last station (md {self.survey.md[-1]:g} m) is above well.depth "
                             f"{self.depth:g} m; extend the survey to the total depth")
        return self


MAX_WOB_RAMP_N_S = 1e6
"""Upper end of the valid WOB ramp [N/s] (1 MN/s: the whole WOB range in well under a second;
anything faster is a unit slip)."""
MAX_ROTARY_RAMP_RAD_S2 = 100.0
"""Upper end of the valid rotary ramp [rad/s²] (about 950 rpm/s, beyond any top drive turning a
string; anything faster is a unit slip)."""


class RigLimits(ConfigModel):
    """What the rig can deliver, and the one copy of its numbers: the safety envelope
    (`EnvelopeLimits.from_scenario`), the NMPC (`nmpc.Limits.from_rig`), the set-point optimiser
    (`SetpointLimits.from_rig`), the closed loop's check and the virtual rig all take theirs
    from here. The ramps bound how fast a set point may change; min_wob and min_rotary_speed
    are the floor of the auto-driller's operating range (below them it does not drill)."""

    max_hook_load: HookLoad = Field(description="Maximum hook load [N]")
    max_wob: Wob = Field(description="Maximum weight on bit [N]")
    max_rotary_speed: RotarySpeed = Field(description="Maximum surface rotary speed [rad/s]")
    max_torque: SurfaceTorque = Field(description="Maximum surface torque [N·m]")
    wob_ramp: ForceRate = Field(20e3, description="Fastest change of the WOB set point [N/s], "
                                                  "0 < ramp <= 1 MN/s (default 20 kN/s)")
    rotary_ramp: AngularAcceleration = Field(2.0, description="Fastest change of the rotary-speed set point "
                                                              "[rad/s²], 0 < ramp <= 100 rad/s² (default 2 "
                                                              "rad/s², 19 rpm/s)")
    min_wob: Wob = Field(50e3, description="Lowest WOB the auto-driller sets [N], 0 < min_wob < max_wob "
                                           "(default 50 kN)")
    min_rotary_speed: RotarySpeed = Field(5.0, description="Lowest rotary speed the auto-driller sets "
                                                            "[rad/s], 0 < min < max_rotary_speed "
                                                            "(default 5 rad/s, 48 rpm)")

    @model_validator(mode="after")
    def _ranges(self) -> RigLimits:
        if self.wob_ramp > MAX_WOB_RAMP_N_S:
            raise ValueError(f"wob_ramp {with_field_unit(self.wob_ramp, 'N/s', 'kN/s')} is out of range; "
                             f"valid range 0 < wob_ramp <= {MAX_WOB_RAMP_N_S:g} N/s")
        if self.rotary_ramp > MAX_ROTARY_RAMP_RAD_S2:
            raise ValueError(f"rotary_ramp {with_field_unit(self.rotary_ramp, 'rad/s**2', 'rpm/s')} is out of "
                             f"range; valid range 0 < rotary_ramp <= {MAX_ROTARY_RAMP_RAD_S2:g} rad/s²")
        if self.min_wob >= self.max_wob:
            raise ValueError(f"min_wob {with_field_unit(self.min_wob, 'N', 'kN')} must be below max_wob "
                             f"{with_field_unit(self.max_wob, 'N', 'kN')}; valid range 0 < min_wob < max_wob")
        if self.min_rotary_speed >= self.max_rotary_speed:
            raise ValueError(f"min_rotary_speed {with_field_unit(self.min_rotary_speed, 'rad/s', 'rpm')} must "
                             f"be below max_rotary_speed {with_field_unit(self.max_rotary_speed, 'rad/s', 'rpm')}; "
                             "valid range 0 < min_rotary_speed < max_rotary_speed")
        return self

    def with_values(self, **changes: float | str) -> RigLimits:
        """A validated copy with the given fields changed (SI numbers or strings with units)."""
        return RigLimits.model_validate(self.model_dump() | changes)

    def torque_limit(self, margin: float = 0.0) -> float:
        """The surface torque a controller plans to [N·m]: max_torque less `margin` [-],
        0 <= margin < 1 (the envelope itself holds max_torque)."""
        if not (isinstance(margin, (int, float)) and 0 <= margin < 1):
            raise ValueError(f"torque_margin = {margin!r}: valid range 0 <= margin < 1")
        return self.max_torque * (1 - margin)


class SimulationConfig(ConfigModel):
    """Set point and time grid of a simulation run."""

    wob: Wob = Field(description="Surface weight-on-bit set point W0 [N], <= rig max_wob")
    rotary_speed: RotarySpeed = Field(description="Rotary speed set point Ω0 [rad/s], <= rig max_rotary_speed")
    duration: Duration = Field(description="Simulated time [s]")
    time_step: TimeStep = Field(1e-3, description="Integration step [s], < duration")
    start_depth: Depth = Field(description="Bit depth at the start [m], <= well depth")
    perturbation: float = Field(0.0, strict=True, ge=0, lt=1, description="Initial perturbation as a fraction of the "
                                                                          "bit speed [-], 0 <= p < 1")

    @model_validator(mode="after")
    def _step_below_duration(self) -> SimulationConfig:
        if self.time_step >= self.duration:
            raise ValueError(f"time_step {self.time_step:g} s must be less than duration {self.duration:g} s")
        return self


class Scenario(ConfigModel):
    """A complete drilling scenario: well, rig, bit, string, set point and formation."""

    name: str = Field(min_length=1, max_length=200, description="Scenario name")
    well: WellConfig
    rig: RigLimits
    bit: BitConfig
    drill_string: DrillStringConfig
    simulation: SimulationConfig
    formation: Formation

    @field_validator("bit")
    @classmethod
    def _bit_fits_hole(cls, bit: BitConfig, info: ValidationInfo) -> BitConfig:
        well = info.data.get("well")
        if well is not None and bit.diameter_m > well.hole_size:
            raise ValueError(f"bit diameter {with_field_unit(bit.diameter_m, 'm', 'in')} is larger than "
                             f"well.hole_size {with_field_unit(well.hole_size, 'm', 'in')}; "
                             "valid range: bit diameter <= hole size")
        return bit

    @field_validator("simulation")
    @classmethod
    def _within_well_and_rig(cls, sim: SimulationConfig, info: ValidationInfo) -> SimulationConfig:
        well, rig = info.data.get("well"), info.data.get("rig")
        if well is not None and sim.start_depth > well.depth:
            raise ValueError(f"start_depth {sim.start_depth:g} m is below well.depth {well.depth:g} m")
        if rig is not None and sim.wob > rig.max_wob:
            raise ValueError(f"wob {with_field_unit(sim.wob, 'N', 'kN')} exceeds rig.max_wob "
                             f"{with_field_unit(rig.max_wob, 'N', 'kN')}")
        if rig is not None and sim.rotary_speed > rig.max_rotary_speed:
            raise ValueError(f"rotary_speed {with_field_unit(sim.rotary_speed, 'rad/s', 'rpm')} exceeds "
                             f"rig.max_rotary_speed {with_field_unit(rig.max_rotary_speed, 'rad/s', 'rpm')}")
        return sim

    @field_validator("formation")
    @classmethod
    def _covers_well(cls, formation: Formation, info: ValidationInfo) -> Formation:
        well, sim = info.data.get("well"), info.data.get("simulation")
        if sim is not None and formation.top_m > sim.start_depth:
            raise ValueError(f"the first layer's top {formation.top_m:g} m is below "
                             f"simulation.start_depth {sim.start_depth:g} m")
        if well is not None and formation.base_m < well.depth:
            raise ValueError(f"the last layer's base {formation.base_m:g} m is above "
                             f"well.depth {well.depth:g} m")
        return formation

    def bit_rock(self, depth_m: float) -> BitRock:
        """The Detournay bit-rock parameters with the rock of the layer at depth_m [m]."""
        layer = self.formation.layer_at(depth_m)
        bit = self.bit
        return BitRock(bit.radius_m, bit.blades, bit.wear_flat, bit.xi, bit.gamma, bit.mu,
                       layer.epsilon, layer.sigma)

    def lumped_string(self) -> LumpedString:
        """The lumped string of the RGD model (M, I, K_a, K_t, C_a, C_t), SI."""
        return self.drill_string.lumped()
