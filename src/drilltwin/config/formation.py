"""Formation: contiguous rock layers with bit-rock (ε, σ) and strength parameters, SI."""

from __future__ import annotations

import math
from itertools import pairwise
from typing import NamedTuple

import numpy as np
from pydantic import Field, ValidationInfo, field_validator

from drilltwin.config.types import ConfigModel, Depth, DepthInterval, FormationGradient, RockStrength

__all__ = ["Formation", "FormationArrays", "FormationLayer"]


class FormationLayer(ConfigModel):
    """A rock layer between two depths, with its bit-rock and strength parameters."""

    name: str | None = Field(None, max_length=200, description="Layer name, e.g. 'shale'")
    top: Depth = Field(description="Top depth [m]")
    base: DepthInterval = Field(description="Base depth [m], > top")
    epsilon: RockStrength = Field(description="Intrinsic specific energy ε [Pa]")
    sigma: RockStrength = Field(description="Bit-rock contact strength σ [Pa]")
    ucs: RockStrength = Field(description="Unconfined compressive strength [Pa]")
    ccs: RockStrength | None = Field(None, description="Confined compressive strength [Pa]")
    pore_pressure_gradient: FormationGradient | None = Field(None, description="Pore-pressure gradient [Pa/m]")

    @field_validator("base")
    @classmethod
    def _base_below_top(cls, base: float, info: ValidationInfo) -> float:
        top = info.data.get("top")
        if top is not None and base <= top:
            raise ValueError(f"base {base:g} m must be deeper than top {top:g} m")
        return base


class FormationArrays(NamedTuple):
    """Layer arrays for a compiled simulator: depths [m], ε and σ [Pa]."""

    tops_m: np.ndarray
    bases_m: np.ndarray
    epsilon_pa: np.ndarray
    sigma_pa: np.ndarray


def _label(layers: list[FormationLayer], i: int) -> str:
    layer = layers[i]
    name = f" {layer.name!r}" if layer.name else ""
    return f"layers[{i}]{name} ({layer.top:g}-{layer.base:g} m)"


class Formation(ConfigModel):
    """Contiguous rock layers from the top down."""

    layers: list[FormationLayer] = Field(min_length=1, max_length=10_000, description="Layers from the top "
                                                                                       "down, each top equal to "
                                                                                       "the base above")

    @field_validator("layers")
    @classmethod
    def _contiguous(cls, layers: list[FormationLayer]) -> list[FormationLayer]:
        for i, (upper, lower) in enumerate(pairwise(layers)):
            if not math.isclose(lower.top, upper.base, rel_tol=0.0, abs_tol=1e-6):
                what = "gap" if lower.top > upper.base else "overlap"
                raise ValueError(f"{what} between {_label(layers, i)} and {_label(layers, i + 1)}: "
                                 "each layer's top must equal the base of the layer above")
        return layers

    @property
    def top_m(self) -> float:
        return self.layers[0].top

    @property
    def base_m(self) -> float:
        return self.layers[-1].base

    def layer_at(self, depth_m: float) -> FormationLayer:
        """The layer containing depth_m [m] (top inclusive, base exclusive but for the last)."""
        if not self.top_m <= depth_m <= self.base_m:
            raise ValueError(f"depth_m = {depth_m!r}: outside the formation, "
                             f"{self.top_m:g}-{self.base_m:g} m")
        return next(layer for layer in self.layers if depth_m < layer.base or layer is self.layers[-1])

    def as_arrays(self) -> FormationArrays:
        """(tops_m, bases_m, epsilon_pa, sigma_pa) as float64 arrays, one entry per layer."""
        columns = zip(*((layer.top, layer.base, layer.epsilon, layer.sigma) for layer in self.layers))
        return FormationArrays(*(np.array(c, dtype=np.float64) for c in columns))
