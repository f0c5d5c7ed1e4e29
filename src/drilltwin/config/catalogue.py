"""The tubular catalogue shipped as data (config/data/tubulars.yaml): collars, HWDP, pipe."""

from __future__ import annotations

import functools
from importlib import resources

import yaml
from pydantic import Field, ValidationInfo, field_validator

from drilltwin.config.types import (
    ConfigModel, MaterialDensity, Modulus, TubeDiameter, TubeWeight, YieldStrength, with_field_unit,
)
from drilltwin.physics.drillstring import SectionKind

__all__ = ["Catalogue", "Material", "Tubular", "catalogue", "check_id_below_od"]


def check_id_below_od(id_m: float | None, info: ValidationInfo) -> float | None:
    """Field validator for an inner diameter: it must be less than the od validated before it."""
    od_m = info.data.get("od")
    if id_m is not None and od_m is not None and id_m >= od_m:
        raise ValueError(f"id {with_field_unit(id_m, 'm', 'in')} must be less than "
                         f"od {with_field_unit(od_m, 'm', 'in')}")
    return id_m


class Material(ConfigModel):
    """Elastic constants and density of a tubular's material."""

    youngs_modulus: Modulus = Field(description="Young's modulus E [Pa] (steel 206.8 GPa)")
    shear_modulus: Modulus = Field(description="Shear modulus G [Pa] (steel 79.3 GPa)")
    density: MaterialDensity = Field(description="Density ρ [kg/m³] (steel 7850 kg/m³)")


class Tubular(ConfigModel):
    """One catalogue item: a drill collar, heavy-weight pipe or drill pipe size."""

    name: str = Field(min_length=1, max_length=100, description="Catalogue name, e.g. 'DP 5 19.5 S-135'")
    kind: SectionKind = Field(description="collar, hwdp or pipe")
    od: TubeDiameter = Field(description="Outer diameter [m]")
    id: TubeDiameter = Field(description="Inner diameter [m], < od")
    nominal_weight: TubeWeight = Field(description="Nominal linear weight as linear mass [kg/m]")
    material: Material
    grade: str | None = Field(None, max_length=20, description="Steel grade, e.g. 'S-135' (pipe)")
    yield_strength: YieldStrength | None = Field(None, description="Minimum yield strength [Pa] (pipe)")

    _id_below_od = field_validator("id")(check_id_below_od)


class Catalogue(ConfigModel):
    """The catalogue file: where its numbers come from, materials and tubulars."""

    source: str
    materials: dict[str, Material]
    tubulars: list[Tubular]

    @field_validator("tubulars")
    @classmethod
    def _unique_names(cls, tubulars: list[Tubular]) -> list[Tubular]:
        names = [t.name for t in tubulars]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ValueError(f"duplicate tubular names {duplicates}")
        return tubulars

    def get(self, name: str) -> Tubular:
        """The tubular called name; KeyError listing the known names otherwise."""
        for item in self.tubulars:
            if item.name == name:
                return item
        raise KeyError(f"{name!r} is not in the tubular catalogue; known items: "
                       f"{', '.join(repr(t.name) for t in self.tubulars)}")


@functools.cache
def catalogue() -> Catalogue:
    """The shipped tubular catalogue, validated once and cached."""
    text = resources.files("drilltwin.config").joinpath("data/tubulars.yaml").read_text(encoding="utf-8")
    return Catalogue.model_validate(yaml.safe_load(text))
