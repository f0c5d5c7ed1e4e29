"""Lumped torsional chain of the whole string for the plant, sized so that its first two
natural frequencies follow the exact distributed string.

The sections (listed from the bit upward) are cut into equal segments with `segments.segment_chain`
(half of each segment's rotary inertia at each end). The number of segments of a section is
chosen from its wave travel time τ_s = L_s·√(ρ/G): every segment's phase at the exact second
frequency, ω₂·τ_s/n_s, stays below `max_phase_rad`. A lumped chain of uniform segments of
phase θ = ωl/c has ω_lumped = (2c/l)·sin(θ/2), relative error ≈ θ²/24 (the dispersion of a
mass-spring lattice, Brillouin, "Wave Propagation in Periodic Structures", ch. 1), so
θ ≤ 0.4 rad gives ≈ 0.7 % on the second mode. The exact frequencies come from
`distributed.string_frequencies` (transfer matrices, top fixed, bit free or carrying a
rigid end inertia): the chain is compared under the same boundary, its top node fixed
(`exact_frequencies`). By default the BHA is rigid (the RGD model's bit lump) and only the
pipe is cut; the series stiffness then leaves out the BHA's own compliance (≈ 2 % of the
thesis string's).

Damping: a damper to ground at every node, c_i = 2ζ ω₁ J_i (mass-proportional), which gives the
first mode exactly the damping ratio ζ (higher modes ζ ω₁/ω_k).
Units: kg·m², N·m/rad, N·m·s/rad, rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from drilltwin.physics._checks import require_between, require_nonnegative, require_positive
from drilltwin.physics.distributed import string_frequencies
from drilltwin.physics.drillstring import Section, SectionKind
from drilltwin.physics.segments import Chain, MassLumping, Motion, Top, eigen_analysis, segment_chain, state_space


@dataclass(frozen=True, eq=False)
class TorsionalString:
    """Torsional chain from the bit (node 0) upward; element i joins node i and node i+1, node n
    being the top boundary (imposed speed or the top drive's rotor).

    inertia_kg_m2 (n,): node inertias, the bit's (BHA end) first; stiffness_nm_rad (n,);
    damping_nms (n,): dampers to ground; top_inertia_kg_m2: the half segment that sits on the
    top node (it rides on the top drive's rotor)."""

    inertia_kg_m2: np.ndarray
    stiffness_nm_rad: np.ndarray
    damping_nms: np.ndarray
    top_inertia_kg_m2: float

    def __post_init__(self) -> None:
        n = np.asarray(self.inertia_kg_m2).size
        for name in ("inertia_kg_m2", "stiffness_nm_rad", "damping_nms"):
            values = np.asarray(getattr(self, name), float)
            if values.ndim != 1 or values.size != n or n == 0:
                raise ValueError(f"TorsionalString.{name}: need one value per node ({n} nodes), got shape {values.shape}")
        require_positive("TorsionalString.inertia_kg_m2", self.inertia_kg_m2)
        require_positive("TorsionalString.stiffness_nm_rad", self.stiffness_nm_rad)
        require_nonnegative("TorsionalString.damping_nms", self.damping_nms)
        require_nonnegative("TorsionalString.top_inertia_kg_m2", self.top_inertia_kg_m2)

    @property
    def nodes(self) -> int:
        return int(np.asarray(self.inertia_kg_m2).size)

    @property
    def series_stiffness_nm_rad(self) -> float:
        """Stiffness of the whole string, 1/Σ(1/k_i) [N·m/rad] (the lumped K_t)."""
        return float(1.0 / np.sum(1.0 / np.asarray(self.stiffness_nm_rad)))

    def frequencies_rad_s(self, count: int = 2) -> np.ndarray:
        """First undamped natural frequencies with the top fixed [rad/s]."""
        return chain_frequencies(self, count)


def characteristic_impedance_nms(section: Section) -> float:
    """Torsional characteristic impedance Z = J_p·√(G·ρ) = G·J_p/c [N·m·s/rad]: the ratio of
    torque to angular velocity in a travelling torsional wave (c = √(G/ρ))."""
    return section.polar_moment_m4 * math.sqrt(section.shear_pa * section.density_kg_m3)


def _bit_up(chain: Chain) -> tuple[np.ndarray, np.ndarray, float]:
    """segment_chain runs from the top (node 0) to the bit: node inertias from the bit upward
    without the top node, element stiffnesses from the bit upward, and the top node's inertia."""
    return chain.node_inertia[:0:-1].copy(), chain.stiffness[::-1].copy(), float(chain.node_inertia[0])


def chain_frequencies(string: TorsionalString, count: int = 2) -> np.ndarray:
    """First `count` undamped natural frequencies [rad/s] of the chain with its top node fixed."""
    if not isinstance(count, int) or not 1 <= count <= string.nodes:
        raise ValueError(f"count = {count!r}: valid range is 1 to {string.nodes} (the number of nodes)")
    inertia = np.concatenate([[0.0], np.asarray(string.inertia_kg_m2)[::-1]])
    chain = Chain(inertia, np.zeros(inertia.size), np.asarray(string.stiffness_nm_rad)[::-1], np.zeros(string.nodes))
    poles = [p.frequency_rad_s for p in eigen_analysis(state_space(chain, Top.FIXED)) if p.kind == "resonance"]
    return np.array(poles[:count])


def exact_frequencies(sections: Sequence[Section], count: int = 2, rigid_bha: bool = True) -> np.ndarray:
    """The distributed string's first torsional frequencies [rad/s] under the chain's model:
    top fixed; with rigid_bha the BHA (every section that is not pipe) is a rigid end inertia
    at the bit and only the pipe is elastic (`distributed.string_frequencies`)."""
    elastic, end = _split(sections, rigid_bha)
    return string_frequencies(elastic, Motion.TORSIONAL, count=count, end_inertia=end)


def _split(sections: Sequence[Section], rigid_bha: bool) -> tuple[list[Section], float]:
    """(elastic sections, rigid end inertia at the bit [kg·m²])."""
    if not sections:
        raise ValueError("sections: the string needs at least one section")
    if not rigid_bha:
        return list(sections), 0.0
    pipe = [s for s in sections if s.kind is SectionKind.PIPE]
    if not pipe:
        raise ValueError("sections: a rigid BHA needs at least one pipe section above it")
    return pipe, sum(s.rotary_inertia_kg_m2 for s in sections if s.kind is not SectionKind.PIPE)


def torsional_string(sections: Sequence[Section], damping_ratio: float, *, rigid_bha: bool = True,
                     max_phase_rad: float = 0.4) -> TorsionalString:
    """The chain of the sections (from the bit upward), segments per section from max_phase_rad
    (see the module docstring, 0 < θ <= 1 rad), first-mode damping ratio ζ [-].

    rigid_bha: the BHA (collars, HWDP) is one rigid inertia at the bit, as the RGD model's bit
    lump, and the pipe above it is cut into segments; otherwise every section is cut."""
    require_between("damping_ratio", damping_ratio, 0.0, 0.999)
    require_between("max_phase_rad", max_phase_rad, 1e-3, 1.0)
    sections, end_inertia_kg_m2 = _split(sections, rigid_bha)
    omega2 = float(string_frequencies(sections, Motion.TORSIONAL, count=2, end_inertia=end_inertia_kg_m2)[1])
    travel = [s.length_m * math.sqrt(s.density_kg_m3 / s.shear_pa) for s in sections]
    counts = [max(1, math.ceil(omega2 * tau / max_phase_rad)) for tau in travel]
    inertia, stiffness, top = _bit_up(segment_chain(sections, counts, Motion.TORSIONAL, lumping=MassLumping.NODES))
    inertia[0] += end_inertia_kg_m2
    omega1 = float(chain_frequencies(TorsionalString(inertia, stiffness, np.zeros(inertia.size), top), 1)[0])
    return TorsionalString(inertia, stiffness, 2.0 * damping_ratio * omega1 * inertia, top)
