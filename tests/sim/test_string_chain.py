"""The torsional chain of the plant against the exact distributed string, and the RGD plant
with the chain under an imposed top speed."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from drilltwin.config import load_scenario
from drilltwin.physics.bit_rock import steady_state
from drilltwin.physics.drillstring import Lumping, lump_string
from drilltwin.physics.torsional_chain import (TorsionalString, characteristic_impedance_nms, exact_frequencies,
                                               torsional_string)
from drilltwin.sim.rgd import RGDSimulator
from drilltwin.sim.rgd_chain import torsional_modes

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "thesis_8.5in.yaml"


def thesis_sections():
    """The thesis string (examples/thesis_8.5in.yaml): 250 m of 6.5-in collars, 1750 m of 5-in pipe."""
    return load_scenario(EXAMPLE).drill_string.sections_si()


def _sections(length_m):
    collars, pipe = thesis_sections()
    return [collars, replace(pipe, length_m=length_m - collars.length_m)]


@pytest.mark.parametrize("rigid_bha", [True, False])
@pytest.mark.parametrize("length_m", [1000.0, 2000.0, 3500.0, 5000.0, 6000.0])
def test_first_two_frequencies_within_2_percent(length_m, rigid_bha):
    """Issue 13: the first two torsional frequencies of the chain (top fixed) are within 2 % of
    the exact distributed string's: `distributed.string_frequencies`, transfer matrices of the
    wave equation (Pestel & Leckie) with the tip-mass frequency equation β tan β = m_pipe/M
    (Rao, "Mechanical Vibrations", ch. 8). Measured: 0.02-0.8 %, from 9-12 nodes."""
    sections = _sections(length_m)
    chain = torsional_string(sections, 0.05, rigid_bha=rigid_bha)
    exact = exact_frequencies(sections, 2, rigid_bha=rigid_bha)
    assert np.max(np.abs(chain.frequencies_rad_s(2) / exact - 1)) < 0.02


def test_rigid_bha_is_the_tip_mass_of_the_bar():
    """With one pipe section and a rigid BHA the reference is the closed form ω = βc/L with
    β tan β = ρJL/I_BHA (distributed.tip_mass_frequencies): the chain is within 2 % of it."""
    from drilltwin.physics.distributed import tip_mass_frequencies

    collars, pipe = _sections(4000.0)
    chain = torsional_string([collars, pipe], 0.05)
    closed = tip_mass_frequencies(pipe.length_m, pipe.shear_pa, pipe.density_kg_m3, pipe.polar_moment_m4,
                                  collars.rotary_inertia_kg_m2, count=2)
    assert np.max(np.abs(chain.frequencies_rad_s(2) / closed - 1)) < 0.02


def test_series_stiffness_and_first_mode_damping():
    """The distributed chain keeps the lumped string's K_t (1/Σ l/GJ, exact to rounding) and
    its mass-proportional dampers give the first mode the damping ratio asked for (0.05),
    read from the linearised kernel with the top fixed (tolerance 1e-3)."""
    sections = thesis_sections()
    chain = torsional_string(sections, 0.05, rigid_bha=False)
    assert chain.series_stiffness_nm_rad == pytest.approx(lump_string(sections, 0.05).k_torsion_nm_rad, rel=1e-12)
    first = torsional_modes(chain, None, 10.0)[0]
    assert first[0] == pytest.approx(chain.frequencies_rad_s(1)[0], rel=1e-3)
    assert first[1] == pytest.approx(0.05, abs=1e-3)


def test_characteristic_impedance_of_5in_pipe():
    """Z = J_p·√(Gρ): 5 in × 4.276 in pipe, J_p = π/32 (D⁴ − d⁴) = 1.1879e-5 m⁴, G = 79.3 GPa,
    ρ = 7850 kg/m³ give 296.4 N·m·s/rad (hand computation, 0.1 %)."""
    assert characteristic_impedance_nms(thesis_sections()[1]) == pytest.approx(296.4, rel=1e-3)


def test_chain_plant_holds_the_steady_state(thesis_bit, thesis_string):
    """The plant with the chain under an imposed speed starts in, and holds, steady drilling at
    a stable set point (150 kN, 15 rad/s): ROP and TOB of Eq. 3-22 to 3-24 within 0.1 % over
    20 s, every node turning at Ω0."""
    chain = torsional_string(thesis_sections(), 0.05)
    string = replace(thesis_string, k_torsion_nm_rad=chain.series_stiffness_nm_rad)
    ss = steady_state(thesis_bit, 150e3, 15.0, string.c_axial_ns_m, string.c_torsion_nms, string.k_torsion_nm_rad)
    sim = RGDSimulator(thesis_bit, string, 150e3, 15.0, dt_s=2e-3, chain=chain)
    r = sim.run(20.0)
    assert np.max(np.abs(r.rop_m_s / ss.rop_m_s - 1)) < 1e-3
    assert np.max(np.abs(r.tob_nm / ss.torque_on_bit_nm - 1)) < 1e-3
    assert np.allclose(sim.state[10::2], 15.0, rtol=1e-6)
    assert sim.y.shape == (6,) and sim.y[5] == pytest.approx(15.0 * sim.t_s)


def test_default_plant_state_is_the_thesis_state(thesis_bit, thesis_string):
    """Without a chain the kernel state is the thesis's six entries and y is all of it."""
    sim = RGDSimulator(thesis_bit, thesis_string, 150e3, 15.0)
    assert sim.state.shape == (6,) and np.shares_memory(sim.y, sim.state) and sim.chain is None


def test_bad_chains_are_refused(thesis_bit, thesis_string):
    sections = thesis_sections()
    with pytest.raises(ValueError, match="sections"):
        torsional_string([], 0.05)
    with pytest.raises(ValueError, match="rigid BHA"):
        torsional_string(sections[:1], 0.05)
    with pytest.raises(ValueError, match="max_phase_rad"):
        torsional_string(sections, 0.05, max_phase_rad=2.0)
    with pytest.raises(ValueError, match="damping_ratio"):
        torsional_string(sections, 1.5)
    with pytest.raises(ValueError, match="one value per node"):
        TorsionalString(np.ones(3), np.ones(2), np.zeros(3), 0.0)
    with pytest.raises(ValueError, match="inertia_kg_m2"):
        TorsionalString(np.array([1.0, -1.0]), np.ones(2), np.zeros(2), 0.0)
    with pytest.raises(ValueError, match="count"):
        torsional_string(sections, 0.05).frequencies_rad_s(100)
    chain = torsional_string(sections, 0.05)  # rigid BHA: K_t without the collars' compliance
    with pytest.raises(ValueError, match="series stiffness"):
        RGDSimulator(thesis_bit, lump_string(sections, 0.05, Lumping.BHA_THIRD_PIPE), 150e3, 15.0, chain=chain)
